//! A sweep request: parsing, validation and expansion into grid points. Everything is
//! checked here, before anything is stored; every error names the offending field.

use accrete_runner::profiles::Profile;
use accrete_runner::Scenario;
use accrete_sph::StopRule;
use serde::{Deserialize, Serialize};

use crate::bounds::{self, RunLimits};
use crate::engine;
use crate::error::ApiError;
use crate::numbers::show;

/// The body of `POST /api/v1/sweeps`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    /// A name for people.
    pub name: String,
    /// The scenario every grid point starts from.
    pub base: BaseSpec,
    /// The grid: every combination of the axes' values is one run.
    pub axes: Vec<AxisSpec>,
    /// Attempts per run before a crash or panic is final (default: the server's setting).
    #[serde(default, deserialize_with = "whole::option")]
    pub max_attempts: Option<u32>,
    /// Adaptive refinement over some of the axes (`crate::refine`).
    #[serde(default)]
    pub refine: Option<crate::refine::RefineRequest>,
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
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// The first value.
    pub start: f64,
    /// The last value.
    pub stop: f64,
    /// How many values.
    #[serde(deserialize_with = "whole::required")]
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

/// Integer fields take any JSON number with no fractional part (`9` and `9.0`), as JSON
/// Schema's `integer` (and so the OpenAPI document) defines them; `null` is "not given".
pub(crate) mod whole {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    fn convert<T: TryFrom<u64>, E: Error>(x: f64) -> Result<T, E> {
        if x.fract() != 0.0 || x < 0.0 || x > u64::MAX as f64 {
            return Err(E::custom(format!("expected a whole non-negative number, got {x}")));
        }
        T::try_from(x as u64).map_err(|_| E::custom(format!("{x} is too large")))
    }

    pub fn required<'de, D: Deserializer<'de>, T: TryFrom<u64>>(d: D) -> Result<T, D::Error> {
        convert(f64::deserialize(d)?)
    }

    pub fn option<'de, D: Deserializer<'de>, T: TryFrom<u64>>(d: D) -> Result<Option<T>, D::Error> {
        Option::<f64>::deserialize(d)?.map(convert).transpose()
    }
}

/// An axis after expansion: its name and its values in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// As requested.
    pub name: String,
    /// In order.
    pub values: Vec<f64>,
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
    pub refine: Option<crate::refine::RefineSpec>,
}

/// Limits that protect the service from requests it cannot serve.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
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

const MAX_ATTEMPTS_LIMIT: u32 = 20;
const MAX_NAME_LEN: usize = 200;

/// Parse the body; errors name the JSON path of the problem.
pub fn parse(body: &[u8]) -> Result<SweepRequest, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(body);
    let parsed: Result<SweepRequest, _> = serde_path_to_error::deserialize(&mut *de);
    let request = parsed.map_err(|e| {
        let path = e.path().to_string();
        let inner = e.inner();
        // `?`: where reading stopped has no path (the text is not JSON there).
        let field = if path == "." || path == "?" || path.is_empty() { "body".to_string() } else { path };
        if inner.is_syntax() || inner.is_eof() {
            let place = format!("line {}, column {}", inner.line(), inner.column());
            ApiError::bad_json(field, format!("malformed JSON: the body is not valid JSON at {place}"))
        } else {
            ApiError::invalid(field, crate::words::plain(&inner.to_string()))
        }
    })?;
    // One JSON document: `{...}{}` or `{...} x` is not a request.
    de.end().map_err(|_| ApiError::bad_json("body", "the body has more after the request object"))?;
    Ok(request)
}

impl SweepRequest {
    /// Check everything and expand the grid.
    pub fn plan(&self, limits: &Limits) -> Result<Plan, ApiError> {
        let name = self.name.trim();
        // Characters, not bytes (as the OpenAPI document's maxLength counts them); control
        // characters (a NUL, a newline) make a name no one can read or type.
        if name.is_empty() || name.chars().count() > MAX_NAME_LEN {
            return Err(ApiError::invalid("name", format!("must be 1 to {MAX_NAME_LEN} characters")));
        }
        if name.chars().any(char::is_control) {
            return Err(ApiError::invalid("name", "must not contain control characters"));
        }
        let max_attempts = self.max_attempts.unwrap_or(limits.default_max_attempts);
        if !(1..=MAX_ATTEMPTS_LIMIT).contains(&max_attempts) {
            return Err(ApiError::invalid("max_attempts", format!("must be 1 to {MAX_ATTEMPTS_LIMIT}")));
        }
        let base = self.base.resolve()?;
        let axes = self.expand_axes(limits)?;
        // A name that sets nothing is the name's fault, not a value's.
        for (k, axis) in axes.iter().enumerate() {
            accrete_runner::axes::check_name(&base, &axis.name)
                .map_err(|e| ApiError::invalid(format!("axes[{k}].name"), format!("{}: {}", e.field, e.problem)))?;
        }
        let mut points = Vec::new();
        for values in grid(&axes) {
            let mut scenario = base.clone();
            for (k, (axis, &value)) in axes.iter().zip(&values).enumerate() {
                engine::apply_axis(&mut scenario, &axis.name, value).map_err(|e| {
                    ApiError::invalid(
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
                    format!("{}: {}", p.field, p.message)
                } else {
                    format!("grid point {}: {}: {}", describe(&axes, &values), p.field, p.message)
                };
                return Err(ApiError::invalid(field, message));
            }
            let hash = engine::scenario_hash(&scenario);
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

    fn expand_axes(&self, limits: &Limits) -> Result<Vec<Axis>, ApiError> {
        if self.axes.is_empty() {
            return Err(ApiError::invalid("axes", "must list at least one axis"));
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
                return Err(ApiError::invalid(format!("axes[{k}].name"), same));
            }
            points = points.saturating_mul(axis.values.len() as u64);
            if points > limits.max_points {
                return Err(ApiError::invalid(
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
    fn resolve(&self) -> Result<Scenario, ApiError> {
        let prefixed =
            |prefix: &str, e: accrete_sph::ScenarioError| ApiError::invalid(format!("{prefix}.{}", e.field), e.problem);
        let mut scenario = match (&self.preset, &self.scenario) {
            (Some(_), Some(_)) => {
                return Err(ApiError::invalid("base", "give either `preset` or `scenario`, not both"))
            }
            (None, None) => return Err(ApiError::invalid("base", "give a `preset` name or a full `scenario`")),
            (Some(name), None) => {
                engine::resolve_preset(name, self.particles, self.t_end).map_err(|e| prefixed("base", e))?
            }
            (None, Some(s)) => {
                let mut s = (**s).clone();
                s.validate().map_err(|e| prefixed("base.scenario", e))?;
                if let Some(n) = self.particles {
                    engine::apply_axis(&mut s, "particles", n as f64)
                        .map_err(|e| ApiError::invalid("base.particles", e.problem))?;
                }
                if let Some(t) = self.t_end {
                    engine::apply_axis(&mut s, "t_end", t).map_err(|e| ApiError::invalid("base.t_end", e.problem))?;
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
    fn expand(&self, field: &str, max_points: u64) -> Result<Axis, ApiError> {
        let name = self.name.trim();
        if name.is_empty() {
            return Err(ApiError::invalid(format!("{field}.name"), "must not be empty"));
        }
        let given = [self.values.is_some(), self.linear.is_some(), self.log.is_some()];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(ApiError::invalid(field, "give exactly one of `values`, `linear` or `log`"));
        }
        let values = if let Some(values) = &self.values {
            let f = format!("{field}.values");
            if values.is_empty() {
                return Err(ApiError::invalid(f, "must not be empty"));
            }
            if values.len() as u64 > max_points {
                return Err(ApiError::invalid(f, format!("has more than {max_points} values")));
            }
            for (i, v) in values.iter().enumerate() {
                if !v.is_finite() {
                    return Err(ApiError::invalid(format!("{f}[{i}]"), "must be a finite number"));
                }
                if values[..i].contains(v) {
                    return Err(ApiError::invalid(format!("{f}[{i}]"), format!("value {} is listed twice", show(*v))));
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
    fn check(&self, field: &str, max_points: u64, log: bool) -> Result<(), ApiError> {
        for (part, v) in [("start", self.start), ("stop", self.stop)] {
            if !v.is_finite() {
                return Err(ApiError::invalid(format!("{field}.{part}"), "must be a finite number"));
            }
            if log && v <= 0.0 {
                return Err(ApiError::invalid(format!("{field}.{part}"), "must be > 0 for a log range"));
            }
        }
        if self.count == 0 {
            return Err(ApiError::invalid(format!("{field}.count"), "must be at least 1"));
        }
        if self.count as u64 > max_points {
            return Err(ApiError::invalid(format!("{field}.count"), format!("must be at most {max_points}")));
        }
        if self.count > 1 && self.start == self.stop {
            return Err(ApiError::invalid(format!("{field}.stop"), "must differ from start when count > 1"));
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

/// The grid point's axis values as a JSON object.
pub fn params_json(axes: &[Axis], values: &[f64]) -> serde_json::Value {
    let map = axes.iter().zip(values).map(|(a, &v)| (a.name.clone(), serde_json::json!(v))).collect();
    serde_json::Value::Object(map)
}

#[cfg(test)]
mod tests {
    /// Found by schemathesis: a field beside `"when": "end_time"` was silently ignored.
    #[test]
    fn end_time_takes_no_other_fields() {
        let body = |stop: &str| {
            format!(
                r#"{{"name": "s", "base": {{"preset": "study-v20-b0", "stop": {stop}}}, "axes": [{{"name": "v", "values": [10]}}]}}"#
            )
        };
        let err = super::parse(body(r#"{"when": "end_time", "x": 42}"#).as_bytes()).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("base.stop"), "{err:?}");
        assert!(err.message.contains("unknown field `x`"), "{}", err.message);
        assert!(super::parse(body(r#"{"when": "end_time"}"#).as_bytes()).is_ok());
        assert!(super::parse(body(r#"{"when": "settled", "min_fraction": 0.5}"#).as_bytes()).is_ok());
        let err = super::parse(body(r#"{"when": "settled", "y": 1}"#).as_bytes()).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("base.stop"), "{err:?}");
    }
}
