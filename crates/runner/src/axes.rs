//! Sweep axes: setting one number in a scenario by a short name or a dotted path, and
//! [`AXES`], the one table of the study's axes (name, path, label, unit) that the API
//! serves (`GET /api/v1/vocabulary`) and the figures, the dashboard and the clients read.
//!
//! Short names for the study's parameters: `sigma0` (Σ₀, `material.compressive_strength`),
//! `t0` (T₀, `material.tensile_strength`), `b` (`setup.impact_parameter`), `v`
//! (`setup.relative_speed`), `particles` (`resolution.particles`, clearing any explicit
//! spacing so that the count takes effect). Anything else is a dotted path into the
//! scenario as serialised, with `[k]` or `.k` for array elements, e.g. `t_end`,
//! `material.bulk_modulus`, `setup.radii[0]`, `numerics.artificial_viscosity.alpha`.

use accrete_sph::scenario::{MaterialSpec, Setup};
use accrete_sph::{Scenario, ScenarioError};
use serde::Serialize;
use serde_json::Value;

/// One named axis: what a sweep calls it, the scenario field it sets, and how figures
/// label it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct AxisInfo {
    /// The name a sweep gives (`v`); for an axis without a short name, its path.
    pub name: &'static str,
    /// The dotted scenario path it sets.
    pub path: &'static str,
    /// What it is, without the unit (`impact speed v`).
    pub label: &'static str,
    /// Its SI unit (`m/s`); empty for a count.
    pub unit: &'static str,
}

impl AxisInfo {
    /// The label with its unit, as axes of figures show it: `impact speed v [m/s]`.
    pub fn label_with_unit(&self) -> String {
        if self.unit.is_empty() {
            self.label.to_string()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }
}

/// The study's axes, in the order the dashboard offers them.
pub const AXES: &[AxisInfo] = &[
    AxisInfo { name: "v", path: "setup.relative_speed", label: "impact speed v", unit: "m/s" },
    AxisInfo { name: "b", path: "setup.impact_parameter", label: "impact parameter b", unit: "m" },
    AxisInfo { name: "sigma0", path: "material.compressive_strength", label: "compressive strength Σ₀", unit: "Pa" },
    AxisInfo { name: "t0", path: "material.tensile_strength", label: "tensile strength T₀", unit: "Pa" },
    AxisInfo { name: "particles", path: "resolution.particles", label: "particles in the larger body", unit: "" },
    AxisInfo { name: "t_end", path: "t_end", label: "simulated time after contact t_end", unit: "s" },
];

/// The table's entry for `axis`, by its name or its path.
pub fn info(axis: &str) -> Option<&'static AxisInfo> {
    AXES.iter().find(|a| a.name == axis).or_else(|| AXES.iter().find(|a| a.path == axis))
}

/// The label of an axis with its unit; an axis outside the table is shown as named.
pub fn axis_label(axis: &str) -> String {
    info(axis).map_or_else(|| axis.to_string(), AxisInfo::label_with_unit)
}

/// The dotted path a short name stands for; anything else is a path already.
fn path_of(axis: &str) -> &str {
    AXES.iter().find(|a| a.name == axis).map_or(axis, |a| a.path)
}

/// Set axis `axis` of `scenario` to `value` and re-validate. On error the scenario is left
/// unchanged and the error names the field.
pub fn apply(scenario: &mut Scenario, axis: &str, value: f64) -> Result<(), ScenarioError> {
    let path = path_of(axis);
    check_short_name_applies(scenario, axis, path)?;
    if !value.is_finite() {
        return Err(ScenarioError::new(path, format!("must be a finite number, got {value}")));
    }
    let mut doc = serde_json::to_value(&*scenario).expect("a scenario always serialises");
    let slot = lookup(&mut doc, path)?;
    *slot = number_like(slot, value).map_err(|problem| ScenarioError::new(path, problem))?;
    if path == "resolution.particles" {
        doc["resolution"]["spacing"] = Value::Null;
    }
    let updated: Scenario = serde_json::from_value(doc).map_err(|e| ScenarioError::new(path, e.to_string()))?;
    updated.validate()?;
    *scenario = updated;
    Ok(())
}

/// Whether `axis` names a settable number of `scenario` at all, whatever the value: a
/// known short name that applies to its kinds, or a dotted path that exists.
pub fn check_name(scenario: &Scenario, axis: &str) -> Result<(), ScenarioError> {
    let path = path_of(axis);
    check_short_name_applies(scenario, axis, path)?;
    let mut doc = serde_json::to_value(scenario).expect("a scenario always serialises");
    lookup(&mut doc, path).map(|_| ())
}

/// The dotted path an axis sets, in one spelling (`v` → `setup.relative_speed`,
/// `setup.radii.0` → `setup.radii[0]`), so that two names for one field can be told apart
/// from two fields. A path that does not parse is returned as given (`apply` reports it).
pub fn canonical_path(axis: &str) -> String {
    let path = path_of(axis);
    let Ok(segments) = path_segments(path) else { return path.to_string() };
    let mut out = String::new();
    for segment in segments {
        match segment {
            Segment::Key(key) if out.is_empty() => out.push_str(key),
            Segment::Key(key) => {
                out.push('.');
                out.push_str(key);
            }
            Segment::Index(k) => out.push_str(&format!("[{k}]")),
        }
    }
    out
}

/// Short names for material or setup fields only exist for the study's kinds.
fn check_short_name_applies(scenario: &Scenario, axis: &str, path: &str) -> Result<(), ScenarioError> {
    let ok = match axis {
        "sigma0" | "t0" => matches!(scenario.material, MaterialSpec::Sirono(_)),
        "b" | "v" => matches!(scenario.setup, Setup::Collision(_)),
        _ => true,
    };
    if ok {
        Ok(())
    } else {
        Err(ScenarioError::new(path, format!("axis `{axis}` needs a sirono material and a collision setup")))
    }
}

/// The value at dotted `path`, which must exist.
fn lookup<'a>(doc: &'a mut Value, path: &str) -> Result<&'a mut Value, ScenarioError> {
    let mut node = doc;
    let mut walked = String::new();
    for segment in path_segments(path).map_err(|p| ScenarioError::new(path, p))? {
        node = match segment {
            Segment::Key(key) => {
                walked = if walked.is_empty() { key.to_string() } else { format!("{walked}.{key}") };
                match node {
                    Value::Object(map) => map.get_mut(key),
                    _ => None,
                }
            }
            Segment::Index(k) => {
                walked = format!("{walked}[{k}]");
                match node {
                    Value::Array(items) => items.get_mut(k),
                    _ => None,
                }
            }
        }
        .ok_or_else(|| ScenarioError::new(path, format!("no such field `{walked}` in the scenario")))?;
    }
    Ok(node)
}

enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

fn path_segments(path: &str) -> Result<impl Iterator<Item = Segment<'_>>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            match key.parse::<usize>() {
                Ok(k) => out.push(Segment::Index(k)),
                Err(_) => out.push(Segment::Key(key)),
            }
        } else if rest.is_empty() {
            return Err("empty path segment".into());
        }
        while !rest.is_empty() {
            let (index, after) = rest.split_once(']').ok_or("unclosed `[`")?;
            out.push(Segment::Index(index.parse().map_err(|_| format!("`[{index}]` is not an array index"))?));
            rest = after.strip_prefix('[').unwrap_or(after);
            if !after.is_empty() && !after.starts_with('[') {
                return Err(format!("unexpected `{after}` after `]`"));
            }
        }
    }
    Ok(out.into_iter())
}

/// `value` in the JSON type of the field it replaces: integers stay integers (and must be
/// whole), booleans accept 0 and 1, optional numbers (`null`) take the number.
fn number_like(old: &Value, value: f64) -> Result<Value, String> {
    match old {
        Value::Bool(_) => match value {
            0.0 => Ok(Value::Bool(false)),
            1.0 => Ok(Value::Bool(true)),
            _ => Err(format!("is a switch: give 0 or 1, got {value}")),
        },
        Value::Number(n) if n.is_u64() || n.is_i64() => {
            if value.fract() != 0.0 || value < 0.0 || value > u64::MAX as f64 {
                Err(format!("must be a whole non-negative number, got {value}"))
            } else {
                Ok(Value::from(value as u64))
            }
        }
        // An unset option (`null`) may be an integer or a float field: a whole value is
        // written as an integer, which serde also accepts for floats.
        Value::Null if value.fract() == 0.0 && (0.0..=u64::MAX as f64).contains(&value) => {
            Ok(Value::from(value as u64))
        }
        Value::Number(_) | Value::Null => {
            Ok(serde_json::Number::from_f64(value).map(Value::Number).ok_or("not representable")?)
        }
        Value::String(_) | Value::Array(_) | Value::Object(_) => {
            Err("is not a number (choose a numeric field)".to_string())
        }
    }
}
