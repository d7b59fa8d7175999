//! Schemas of the OpenAPI document that a derive cannot state, built with utoipa's builders
//! from the service's own rules and names: the base scenario and an axis of a sweep
//! request (exactly one of several fields), the stop rule and the run profiles of the kernel
//! and runner crates (which stay free of utoipa), and the names a result's columns take
//! (outcome classes, failure kinds, end reasons) from the types that define them. Numeric
//! bounds are the submission's own checks (`plan::ranges::RANGES`), so the document and the
//! validation cannot disagree.

use std::borrow::Cow;

use accrete_analysis::OutcomeClass;
use accrete_runner::profiles::Profile;
use accrete_runner::EndReason;
use accrete_sph::{SettledStop, StopRule};
use serde_json::{json, Value};
use utoipa::openapi::path::{Parameter, ParameterBuilder, ParameterIn, ParameterStyle};
use utoipa::openapi::schema::{
    AdditionalProperties, ArrayBuilder, KnownFormat, ObjectBuilder, OneOfBuilder, Schema, SchemaFormat, SchemaType,
    Type,
};
use utoipa::openapi::{Ref, RefOr, Required};
use utoipa::{PartialSchema, ToSchema};

use crate::plan::ranges::{Range, RANGES};
use crate::plan::sweep::{AxisSpec, BaseSpec, RangeSpec};
use crate::storage::FailureKind;

/// A schema of one type.
pub fn typed(t: Type) -> ObjectBuilder {
    ObjectBuilder::new().schema_type(t)
}

/// A schema of one type or `null`.
pub fn nullable(t: Type) -> ObjectBuilder {
    ObjectBuilder::new().schema_type([t, Type::Null].into_iter().collect::<SchemaType>())
}

fn null() -> ObjectBuilder {
    typed(Type::Null)
}

/// An object that takes the listed properties only.
fn closed_object() -> ObjectBuilder {
    typed(Type::Object).additional_properties(Some(AdditionalProperties::<Schema>::FreeForm(false)))
}

/// A file's bytes, as a response body (`type: string, format: binary`).
pub struct BinaryFile;

impl PartialSchema for BinaryFile {
    fn schema() -> RefOr<Schema> {
        typed(Type::String).format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary))).into()
    }
}

impl ToSchema for BinaryFile {}

/// An optional query parameter.
pub fn query_param(name: &str, schema: impl Into<RefOr<Schema>>, description: Option<&str>) -> Parameter {
    ParameterBuilder::new()
        .name(name)
        .parameter_in(ParameterIn::Query)
        .required(Required::False)
        .schema(Some(schema))
        .description(description)
        .build()
}

/// The query parameter of an outcome map that fixes the other axes: `?AXIS=VALUE`.
pub fn fixed_axes_param() -> Parameter {
    let mut p = query_param(
        "fixed",
        typed(Type::Object).additional_properties(Some(typed(Type::Number))),
        Some("Any other axis name with a value of that axis, e.g. `sigma0=600` (default: its first value)"),
    );
    p.style = Some(ParameterStyle::Form);
    p.explode = Some(true);
    p
}

/// The row of the physical-range table for `field`; every bounded request field has one.
fn range(field: &str) -> &'static Range {
    RANGES.iter().find(|r| r.field == field).unwrap_or_else(|| panic!("no range for {field} in plan::ranges"))
}

/// The serde names of some values (so the document spells them as the API does).
fn names<T: serde::Serialize>(values: impl IntoIterator<Item = T>) -> Vec<Value> {
    values.into_iter().map(|v| serde_json::to_value(v).expect("a name")).collect()
}

/// `class` of a result: the outcome classes, in the order figures list them.
pub fn outcome_class() -> ObjectBuilder {
    typed(Type::String).enum_values(Some(OutcomeClass::ALL.iter().map(|c| c.as_str())))
}

/// `kind` of a run's error.
pub fn failure_kind() -> ObjectBuilder {
    typed(Type::String).enum_values(Some(FailureKind::all().map(FailureKind::as_str))).description(Some(
        "Retried (up to max_attempts): panic, lease_expired, worker_lost. Final at once: the kernel's failures, \
         invalid_scenario, and invalid_result (the run finished but its result cannot be stored, e.g. Q undefined)",
    ))
}

/// `ended` of a single run's result (the runner's `RunEnd`).
pub fn run_end() -> ObjectBuilder {
    nullable(Type::Object)
        .description(Some(
            "Single run only: when the run ended and why: `reason` (`end_time` or `settled`, with `stop = {when = \
             \"settled\"}`), `time_after_contact` and `planned_time_after_contact` [s].",
        ))
        .property("reason", typed(Type::String).enum_values(Some(names([EndReason::EndTime, EndReason::Settled]))))
        .property("time_after_contact", nullable(Type::Number))
        .property("planned_time_after_contact", typed(Type::Number))
}

/// `stop` of a base: `null`, or the kernel's stop rule with each tolerance bounded as the
/// submission checks it (the variants and their fields read from the rule's serde form).
fn stop_rule() -> OneOfBuilder {
    let mut fields = Vec::new();
    let mut one_of = OneOfBuilder::new().item(null());
    for rule in [StopRule::EndTime, StopRule::Settled(SettledStop::default())] {
        let Value::Object(map) = serde_json::to_value(&rule).expect("a stop rule serialises") else { continue };
        let mut variant = closed_object().required("when");
        for (key, value) in &map {
            if key == "when" {
                variant = variant.property("when", typed(Type::String).enum_values(Some([value.clone()])));
            } else {
                let r = range(&format!("stop.{key}"));
                variant = variant.property(key, typed(Type::Number).minimum(Some(r.min)).maximum(Some(r.max)));
                fields.push(format!("`{key}`"));
            }
        }
        one_of = one_of.item(variant);
    }
    one_of.description(Some(format!(
        "When each run ends, as the scenario's `stop`: `{{\"when\": \"end_time\"}}` (default) or `{{\"when\": \
         \"settled\"}}` with optional tolerances {}.",
        fields.join(", ")
    )))
}

/// The fields a preset and a full scenario share, then `own` and the other one as `null`.
fn base_variant(description: &str, own: &str, own_schema: ObjectBuilder, other: &str) -> ObjectBuilder {
    let particles = range("resolution.particles");
    let t_end = range("t_end");
    let profiles = Profile::ALL.iter().map(|p| Value::from(p.name())).chain([Value::Null]);
    closed_object()
        .required(own)
        .property(
            "particles",
            nullable(Type::Integer).minimum(Some(particles.min)).maximum(Some(particles.max)).description(Some(
                "Particles in the larger body (replaces the preset's resolution); every body needs at least 10, and \
                 the estimated total is limited by --max-particles. null or absent: the preset's or scenario's own. \
                 Whole numbers such as 300.0 count as integers",
            )),
        )
        .property(
            "t_end",
            nullable(Type::Number).minimum(Some(t_end.min)).maximum(Some(t_end.max)).description(Some(
                "Simulated time after first contact [s]; the work limit per run (--max-particle-steps-per-run) also \
                 applies. null or absent: the preset's or scenario's own",
            )),
        )
        .property(
            "profile",
            nullable(Type::String).enum_values(Some(profiles)).description(Some(
                "Run profile applied to every point: `full` (the scenario as written), `skips` (mirror symmetry \
                 where exact, stop when settled) or `screening` (the skips, Courant 0.6 and individual time steps up to \
                 2^3 global steps). Recorded in each run's scenario, so in its hash; what each costs in accuracy is \
                 in docs/benchmarks.md.",
            )),
        )
        .property("stop", stop_rule())
        .property(own, own_schema)
        .property(other, null().description(Some("Only one of `preset` and `scenario`")))
        .description(Some(description))
}

impl PartialSchema for BaseSpec {
    fn schema() -> RefOr<Schema> {
        let presets = accrete_runner::presets::list().into_iter().map(|p| p.name);
        let preset = typed(Type::String).enum_values(Some(presets)).description(Some("A name from /api/v1/presets"));
        let scenario = typed(Type::Object)
            .description(Some("A full scenario as `accrete check` prints it (JSON); unknown fields are rejected"));
        OneOfBuilder::new()
            .item(base_variant("A preset", "preset", preset, "scenario"))
            .item(base_variant("A full scenario", "scenario", scenario, "preset"))
            .description(Some(
                "Exactly one of `preset` and `scenario` (the other absent or null), with optional overrides. Every \
                 numeric field of the resulting scenario must lie in its physical range (crates/service/README.md \
                 lists them); 422 names the field otherwise.",
            ))
            .examples([json!({ "preset": "study-v20-b0", "particles": 1000, "t_end": 0.05 })])
            .into()
    }
}

impl ToSchema for BaseSpec {
    fn name() -> Cow<'static, str> {
        "BaseSpec".into()
    }
}

/// The ways an axis gives its values: listed, or as a linear or logarithmic range.
const AXIS_VALUES: [&str; 3] = ["values", "linear", "log"];

impl PartialSchema for AxisSpec {
    fn schema() -> RefOr<Schema> {
        let name = || {
            typed(Type::String).min_length(Some(1)).pattern(Some(r"\S")).description(Some(
            "sigma0, t0, b, v, particles, or a dotted scenario path such as material.bulk_modulus; an axis sets one \
             field (two axes may not set the same one)",
        ))
        };
        let mut one_of = OneOfBuilder::new();
        for own in AXIS_VALUES {
            let mut variant = closed_object().required("name").required(own).property("name", name());
            for field in AXIS_VALUES {
                let schema: RefOr<Schema> = match field {
                    _ if field != own => null().into(),
                    "values" => {
                        ArrayBuilder::new().items(typed(Type::Number)).min_items(Some(1)).unique_items(true).into()
                    }
                    _ => Ref::from_schema_name(RangeSpec::name()).into(),
                };
                variant = variant.property(field, schema);
            }
            one_of = one_of.item(variant);
        }
        one_of
            .description(Some("Exactly one of `values`, `linear`, `log` (the others absent or null)"))
            .examples([json!({ "name": "v", "values": [10, 20, 30] })])
            .into()
    }
}

impl ToSchema for AxisSpec {
    fn name() -> Cow<'static, str> {
        "AxisSpec".into()
    }

    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        schemas.push((RangeSpec::name().into(), RangeSpec::schema()));
        <RangeSpec as ToSchema>::schemas(schemas);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every property of every variant of `schema`, as JSON.
    fn properties<T: PartialSchema>() -> Vec<String> {
        let schema = serde_json::to_value(T::schema()).unwrap();
        let variants = schema["oneOf"].as_array().unwrap().clone();
        variants.iter().flat_map(|v| v["properties"].as_object().unwrap().keys().cloned().collect::<Vec<_>>()).collect()
    }

    /// The hand-built schemas name the structs' fields: each property is a field (the
    /// structs refuse unknown fields), and a new field fails to compile here until it is
    /// described.
    #[test]
    fn the_built_schemas_are_the_structs_fields() {
        let mut base = json!({});
        for name in properties::<BaseSpec>() {
            base[name] = Value::Null;
        }
        let BaseSpec { preset: _, scenario: _, particles: _, t_end: _, profile: _, stop: _ } =
            serde_json::from_value(base).expect("every property of BaseSpec is a field");
        let mut axis = json!({});
        for name in properties::<AxisSpec>() {
            axis[name] = Value::Null;
        }
        axis["name"] = json!("v");
        let AxisSpec { name: _, values: _, linear: _, log: _ } =
            serde_json::from_value(axis).expect("every property of AxisSpec is a field");
    }
}
