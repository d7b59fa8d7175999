//! A sweep request: its fields, validation and expansion into grid points. Everything is
//! checked here, before anything is stored; every error names the offending request field.

use accrete_runner::profiles::Profile;
use accrete_runner::Scenario;
use accrete_sph::StopRule;
use serde::Deserialize;

use super::axis::Axis;
use super::bounds::{self, RunLimits};
use super::refinement::{RefineRequest, RefineSpec};
use super::{whole, PlanError};
use crate::numbers::show;

/// The body of `POST /api/v1/sweeps`.
// Its schema in the OpenAPI document is derived from these fields (the doc comments are the
// descriptions); its bounds are the checks of `SweepRequest::plan` (a test in
// `api::openapi` compares them).
#[derive(Clone, Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(examples(json!({
    "name": "study series 1 at low resolution: speed × impact parameter",
    "base": { "preset": "study-v20-b0", "particles": 1000, "t_end": 0.05 },
    "axes": [{ "name": "v", "values": [10, 20, 30] }, { "name": "b", "linear": { "start": 0.0, "stop": 0.8, "count": 3 } }]
})))]
pub struct SweepRequest {
    /// A name for people. Counted in characters after trimming surrounding white space; no
    /// control characters
    #[schema(min_length = 1, max_length = 200, pattern = r"^[^\u0000-\u001f\u007f]+$")]
    pub name: String,
    /// The scenario every grid point starts from.
    pub base: BaseSpec,
    /// The grid is their cartesian product, first axis slowest; at most --max-points points
    #[schema(min_items = 1)]
    pub axes: Vec<AxisSpec>,
    /// Attempts per run before a crash, panic or lost lease is final; null or absent: the
    /// server default (--max-attempts). Whole numbers such as 9.0 count as integers
    #[serde(default, deserialize_with = "whole::option")]
    #[schema(minimum = 1, maximum = 20)]
    pub max_attempts: Option<u32>,
    /// Adaptive refinement over some of the axes.
    #[serde(default)]
    pub refine: Option<RefineRequest>,
}

/// The base scenario: a preset (as `accrete run` knows them) or a full scenario, with
/// optional resolution and end-time overrides.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// A preset name (`accrete presets` lists them).
    #[serde(default)]
    pub preset: Option<String>,
    /// A full scenario instead of a preset.
    #[serde(default)]
    pub scenario: Option<Box<Scenario>>,
    /// Particles in the larger body (replaces the preset's resolution).
    #[serde(default, deserialize_with = "whole::option")]
    pub particles: Option<u64>,
    /// Simulated time after first contact [s].
    #[serde(default)]
    pub t_end: Option<f64>,
    /// Run profile applied to every point (`full`, `skips`, `screening`).
    #[serde(default)]
    pub profile: Option<Profile>,
    /// When each run ends (the scenario's `stop`), e.g. `{"when": "settled"}`.
    #[serde(default, deserialize_with = "stop_rule")]
    pub stop: Option<StopRule>,
}

/// One axis of the grid: its values, listed or as a linear or logarithmic range.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// `sigma0`, `t0`, `b`, `v`, `particles` or a dotted scenario path.
    pub name: String,
    /// The values, in order.
    #[serde(default)]
    pub values: Option<Vec<f64>>,
    /// Evenly spaced values.
    #[serde(default)]
    pub linear: Option<RangeSpec>,
    /// Evenly spaced in the logarithm.
    #[serde(default)]
    pub log: Option<RangeSpec>,
}

/// A range of `count` values from `start` to `stop`, both included.
#[derive(Clone, Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = Range)]
pub struct RangeSpec {
    /// The first value.
    pub start: f64,
    /// The last value. Must differ from start when count > 1; both > 0 for a log range
    pub stop: f64,
    /// How many values. At most --max-points
    #[serde(deserialize_with = "whole::required")]
    #[schema(minimum = 1)]
    pub count: u32,
}

/// The stop rule, refusing fields next to `"when": "end_time"` (serde ignores them for a
/// variant without fields, so the schema's "no other fields" would not hold).
fn stop_rule<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<StopRule>, D::Error> {
    use serde::de::Error;
    let Some(value) = Option::<serde_json::Value>::deserialize(d)? else { return Ok(None) };
    if value.get("when").and_then(|w| w.as_str()) == Some("end_time") {
        if let Some(extra) = value.as_object().and_then(|o| o.keys().find(|k| *k != "when")) {
            return Err(D::Error::custom(format!("unknown field `{extra}`: `end_time` takes no other fields")));
        }
    }
    serde_json::from_value(value).map(Some).map_err(D::Error::custom)
}

/// One grid point: the axis values (in axis order) and the scenario to run.
#[derive(Clone, Debug)]
pub struct Point {
    /// One per axis.
    pub values: Vec<f64>,
    /// The base with the axis values applied.
    pub scenario: Scenario,
    /// Its content hash.
    pub hash: String,
}

/// A validated sweep.
#[derive(Clone, Debug)]
pub struct Plan {
    /// As requested.
    pub name: String,
    /// The resolved base scenario.
    pub base: Scenario,
    /// The expanded axes.
    pub axes: Vec<Axis>,
    /// Every grid point, the last axis varying fastest.
    pub points: Vec<Point>,
    /// Attempts per run.
    pub max_attempts: u32,
    /// The validated refinement, if one was asked for.
    pub refine: Option<RefineSpec>,
}

/// What a sweep may ask for: limits that protect the service from requests it cannot serve.
#[derive(Clone, Copy, Debug)]
pub struct SweepLimits {
    /// Grid points a sweep may have.
    pub max_points: u64,
    /// Particles a run may have.
    pub max_particles_per_run: u64,
    /// Time steps a run may take (estimated).
    pub max_steps_per_run: u64,
    /// Particles × time steps a run may take (estimated).
    pub max_particle_steps_per_run: u64,
    /// Attempts per run when the request gives none.
    pub default_max_attempts: u32,
}

/// Most attempts a request may ask for per run.
pub const MAX_ATTEMPTS_LIMIT: u32 = 20;
/// Characters of a sweep's name at most.
pub const MAX_NAME_LEN: usize = 200;

impl SweepRequest {
    /// Check everything and expand the grid.
    pub fn plan(&self, limits: &SweepLimits) -> Result<Plan, PlanError> {
        let name = self.name.trim();
        // Characters, not bytes (as the OpenAPI document's maxLength counts them); control
        // characters (a NUL, a newline) make a name no one can read or type.
        if name.is_empty() || name.chars().count() > MAX_NAME_LEN {
            return Err(PlanError::new("name", format!("must be 1 to {MAX_NAME_LEN} characters")));
        }
        if name.chars().any(char::is_control) {
            return Err(PlanError::new("name", "must not contain control characters"));
        }
        let max_attempts = self.max_attempts.unwrap_or(limits.default_max_attempts);
        if !(1..=MAX_ATTEMPTS_LIMIT).contains(&max_attempts) {
            return Err(PlanError::new("max_attempts", format!("must be 1 to {MAX_ATTEMPTS_LIMIT}")));
        }
        let base = self.base.resolve()?;
        let axes = self.expand_axes(limits)?;
        // A name that sets nothing is the name's fault, not a value's.
        for (k, axis) in axes.iter().enumerate() {
            accrete_runner::axes::check_name(&base, &axis.name)
                .map_err(|e| PlanError::new(format!("axes[{k}].name"), format!("{}: {}", e.field, e.problem)))?;
        }
        let mut points = Vec::new();
        for values in grid(&axes) {
            let mut scenario = base.clone();
            for (k, (axis, &value)) in axes.iter().zip(&values).enumerate() {
                accrete_runner::axes::apply(&mut scenario, &axis.name, value).map_err(|e| {
                    PlanError::new(
                        self.value_field(k, &axes[k], value),
                        format!("{} = {}: {}: {}", axis.name, show(value), e.field, e.problem),
                    )
                })?;
            }
            let run_limits = RunLimits {
                max_particles: limits.max_particles_per_run,
                max_steps: limits.max_steps_per_run,
                max_particle_steps: limits.max_particle_steps_per_run as f64,
            };
            if let Err(p) = bounds::check(&scenario, &run_limits) {
                // Name the axis that set the field, or where the base sets it.
                let field = axes
                    .iter()
                    .position(|a| axis_field(&a.name) == p.field)
                    .map_or_else(|| base_field(&self.base, &p.field), |k| self.value_field(k, &axes[k], values[k]));
                let message = if axes.len() == 1 && field.starts_with("base") {
                    format!("{}: {}", p.field, p.problem)
                } else {
                    format!("grid point {}: {}: {}", describe(&axes, &values), p.field, p.problem)
                };
                return Err(PlanError::new(field, message));
            }
            let hash = accrete_runner::scenario_hash(&scenario);
            points.push(Point { values, scenario, hash });
        }
        let refine = match &self.refine {
            Some(r) => Some(r.validate(&axes, points.len() as u64, limits.max_points)?),
            None => None,
        };
        Ok(Plan { name: name.to_string(), base, axes, points, max_attempts, refine })
    }

    /// The request field that gave axis `k` the value `value`: the element of `values`
    /// when the axis lists them, else the range.
    fn value_field(&self, k: usize, axis: &Axis, value: f64) -> String {
        let spec = &self.axes[k];
        match (&spec.values, axis.values.iter().position(|&v| v == value)) {
            (Some(_), Some(i)) => format!("axes[{k}].values[{i}]"),
            _ if spec.linear.is_some() => format!("axes[{k}].linear"),
            _ if spec.log.is_some() => format!("axes[{k}].log"),
            _ => format!("axes[{k}]"),
        }
    }

    fn expand_axes(&self, limits: &SweepLimits) -> Result<Vec<Axis>, PlanError> {
        if self.axes.is_empty() {
            return Err(PlanError::new("axes", "must list at least one axis"));
        }
        let mut axes: Vec<Axis> = Vec::with_capacity(self.axes.len());
        let mut points: u64 = 1;
        for (k, spec) in self.axes.iter().enumerate() {
            let axis = spec.expand(&format!("axes[{k}]"), limits.max_points)?;
            // Two names for one field (`v` and `setup.relative_speed`, `setup.radii.0` and
            // `setup.radii[0]`) would give runs with one scenario but different labels.
            let field = axis_field(&axis.name);
            if let Some(j) = axes.iter().position(|a| aliases(&axis_field(&a.name), &field)) {
                let same = if axes[j].name == axis.name {
                    format!("axis `{}` is listed twice", axis.name)
                } else {
                    format!("axis `{}` sets the same field as axes[{j}] (`{}`): `{field}`", axis.name, axes[j].name)
                };
                return Err(PlanError::new(format!("axes[{k}].name"), same));
            }
            points = points.saturating_mul(axis.values.len() as u64);
            if points > limits.max_points {
                return Err(PlanError::new(
                    "axes",
                    format!("the grid has more than {} points (the limit per sweep)", limits.max_points),
                ));
            }
            axes.push(axis);
        }
        Ok(axes)
    }
}

impl BaseSpec {
    fn resolve(&self) -> Result<Scenario, PlanError> {
        let prefixed =
            |prefix: &str, e: accrete_sph::ScenarioError| PlanError::new(format!("{prefix}.{}", e.field), e.problem);
        let mut scenario = match (&self.preset, &self.scenario) {
            (Some(_), Some(_)) => return Err(PlanError::new("base", "give either `preset` or `scenario`, not both")),
            (None, None) => return Err(PlanError::new("base", "give a `preset` name or a full `scenario`")),
            (Some(name), None) => {
                accrete_runner::presets::resolve(name, self.particles, self.t_end).map_err(|e| prefixed("base", e))?
            }
            (None, Some(s)) => {
                let mut s = (**s).clone();
                s.validate().map_err(|e| prefixed("base.scenario", e))?;
                if let Some(n) = self.particles {
                    accrete_runner::axes::apply(&mut s, "particles", n as f64)
                        .map_err(|e| PlanError::new("base.particles", e.problem))?;
                }
                if let Some(t) = self.t_end {
                    accrete_runner::axes::apply(&mut s, "t_end", t)
                        .map_err(|e| PlanError::new("base.t_end", e.problem))?;
                }
                s
            }
        };
        if let Some(profile) = self.profile {
            profile.apply(&mut scenario);
        }
        if let Some(stop) = &self.stop {
            scenario.stop = stop.clone();
        }
        // The preset path validates too; this keeps one final check for both.
        scenario.validate().map_err(|e| prefixed("base", e))?;
        if scenario.name.is_empty() {
            scenario.name = "sweep".into();
        }
        Ok(scenario)
    }
}

impl AxisSpec {
    fn expand(&self, field: &str, max_points: u64) -> Result<Axis, PlanError> {
        let name = self.name.trim();
        if name.is_empty() {
            return Err(PlanError::new(format!("{field}.name"), "must not be empty"));
        }
        let given = [self.values.is_some(), self.linear.is_some(), self.log.is_some()];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(PlanError::new(field, "give exactly one of `values`, `linear` or `log`"));
        }
        let values = if let Some(values) = &self.values {
            let f = format!("{field}.values");
            if values.is_empty() {
                return Err(PlanError::new(f, "must not be empty"));
            }
            if values.len() as u64 > max_points {
                return Err(PlanError::new(f, format!("has more than {max_points} values")));
            }
            for (i, v) in values.iter().enumerate() {
                if !v.is_finite() {
                    return Err(PlanError::new(format!("{f}[{i}]"), "must be a finite number"));
                }
                if values[..i].contains(v) {
                    return Err(PlanError::new(format!("{f}[{i}]"), format!("value {} is listed twice", show(*v))));
                }
            }
            values.clone()
        } else if let Some(r) = &self.linear {
            r.check(&format!("{field}.linear"), max_points, false)?;
            let n = r.count as usize;
            (0..n)
                .map(|i| if n == 1 { r.start } else { r.start + (r.stop - r.start) * i as f64 / (n - 1) as f64 })
                .collect()
        } else {
            let r = self.log.as_ref().expect("one of the three is given");
            r.check(&format!("{field}.log"), max_points, true)?;
            let n = r.count as usize;
            let (a, b) = (r.start.ln(), r.stop.ln());
            (0..n).map(|i| if n == 1 { r.start } else { (a + (b - a) * i as f64 / (n - 1) as f64).exp() }).collect()
        };
        Ok(Axis { name: name.to_string(), values })
    }
}

impl RangeSpec {
    fn check(&self, field: &str, max_points: u64, log: bool) -> Result<(), PlanError> {
        for (part, v) in [("start", self.start), ("stop", self.stop)] {
            if !v.is_finite() {
                return Err(PlanError::new(format!("{field}.{part}"), "must be a finite number"));
            }
            if log && v <= 0.0 {
                return Err(PlanError::new(format!("{field}.{part}"), "must be > 0 for a log range"));
            }
        }
        if self.count == 0 {
            return Err(PlanError::new(format!("{field}.count"), "must be at least 1"));
        }
        if self.count as u64 > max_points {
            return Err(PlanError::new(format!("{field}.count"), format!("must be at most {max_points}")));
        }
        if self.count > 1 && self.start == self.stop {
            return Err(PlanError::new(format!("{field}.stop"), "must differ from start when count > 1"));
        }
        Ok(())
    }
}

/// The scenario field an axis sets, in one spelling.
fn axis_field(name: &str) -> String {
    accrete_runner::axes::canonical_path(name)
}

/// Whether two axis fields touch the same value: equal, one inside the other
/// (`setup` and `setup.radii[0]`), or the two ways of giving the resolution (a
/// `particles` axis clears `resolution.spacing`).
fn aliases(a: &str, b: &str) -> bool {
    let inside = |outer: &str, inner: &str| {
        inner.strip_prefix(outer).is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
    };
    let resolution = |f: &str| f == "resolution.particles" || f == "resolution.spacing";
    a == b || inside(a, b) || inside(b, a) || (resolution(a) && resolution(b))
}

/// Where the base request sets `field` (for error messages that must name a request field).
fn base_field(base: &BaseSpec, field: &str) -> String {
    match field {
        "t_end" if base.t_end.is_some() => "base.t_end".into(),
        "resolution.particles" if base.particles.is_some() => "base.particles".into(),
        _ if base.scenario.is_some() => format!("base.scenario.{field}"),
        _ => format!("base.{field}"),
    }
}

/// The cartesian product, first axis slowest.
fn grid(axes: &[Axis]) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new()];
    for axis in axes {
        out = out
            .into_iter()
            .flat_map(|prefix| axis.values.iter().map(move |&v| [prefix.clone(), vec![v]].concat()))
            .collect();
    }
    out
}

fn describe(axes: &[Axis], values: &[f64]) -> String {
    let parts: Vec<String> = axes.iter().zip(values).map(|(a, v)| format!("{}={}", a.name, show(*v))).collect();
    parts.join(", ")
}
