//! The physical range of every numeric scenario field, checked at submission. The kernel's
//! `Scenario::validate` only asks for signs and consistency; a value far outside what the
//! model means (an artificial viscosity of 1e300, a radius of 1e-103 m) passes it and
//! fails much later, or "succeeds" with nonsense. The table is the documentation too:
//! `crates/service/README.md` prints [`markdown_table`] (a test keeps them equal), and a
//! test checks that every numeric field of every setup and material has a row.

use serde_json::Value;

use super::PlanError;
use crate::numbers::show;

/// One row: a field pattern (`[]` stands for any index), its inclusive range, unit and why.
pub struct Range {
    /// Dotted path, indices written `[]`.
    pub field: &'static str,
    /// Smallest value allowed.
    pub min: f64,
    /// Largest value allowed.
    pub max: f64,
    /// SI unit, or "1" for a ratio or count.
    pub unit: &'static str,
    /// What the bounds stand for, shown in the error.
    pub why: &'static str,
}

const fn r(field: &'static str, min: f64, max: f64, unit: &'static str, why: &'static str) -> Range {
    Range { field, min, max, unit, why }
}

const LOW_SPEED: &str = "the model is meant for low-velocity collisions of porous bodies";
const SIZE: &str = "millimetres to ten kilometres; beyond that self-gravity (not modelled) dominates";
const DENSITY: &str = "from a fluffy aggregate to the densest rock";
const MODULUS: &str = "from loose powder to the stiffest solids";
const STRENGTH: &str = "from loose powder to the strongest solids";
const EXPONENT: &str = "power laws of the filling factor";
const FRACTION: &str = "a fraction";
const STEP: &str = "a factor of the time-step control";

/// Every numeric scenario field. Keep in step with the scenario types (a test checks).
pub const RANGES: &[Range] = &[
    r("t_end", 1e-6, 1e3, "s", "simulated time after contact; the work limit per run also applies"),
    r("setup.radii[]", 1e-3, 1e4, "m", SIZE),
    r(
        "setup.relative_speed",
        1e-3,
        1e4,
        "m/s",
        "the bodies must approach (Q is undefined at v = 0); low velocities only",
    ),
    r("setup.impact_parameter", 0.0, 2e4, "m", "at most the sum of the radii"),
    r("setup.gap_spacings", 0.0, 10.0, "1", "lattice spacings between the surfaces at the start"),
    r("setup.bodies[].radius", 1e-3, 1e4, "m", SIZE),
    r("setup.bodies[].centre[]", -1e4, 1e4, "m", SIZE),
    r("setup.bodies[].velocity[]", -1e4, 1e4, "m/s", LOW_SPEED),
    r("setup.bodies[].angular_velocity[]", -1e4, 1e4, "rad/s", LOW_SPEED),
    r("setup.size[]", 1e-3, 1e4, "m", SIZE),
    r("setup.pulse_length", 0.0, 1e4, "m", SIZE),
    r("setup.pulse_velocity", -1e4, 1e4, "m/s", LOW_SPEED),
    r("material.initial_density", 1.0, 2e4, "kg/m^3", DENSITY),
    r("material.solid_density", 1.0, 2e4, "kg/m^3", DENSITY),
    r("material.density", 1.0, 2e4, "kg/m^3", DENSITY),
    r("material.bulk_modulus", 1.0, 1e12, "Pa", MODULUS),
    r("material.shear_modulus", 0.0, 1e12, "Pa", MODULUS),
    r("material.yield_strength", 1e-3, 1e12, "Pa", STRENGTH),
    r("material.compressive_strength", 1e-3, 1e10, "Pa", STRENGTH),
    r("material.tensile_strength", 1e-3, 1e10, "Pa", STRENGTH),
    r("material.bulk_modulus_exponent", 0.0, 20.0, "1", EXPONENT),
    r("material.compressive_strength_exponent", 0.0, 20.0, "1", EXPONENT),
    r("material.tensile_strength_exponent", 0.0, 20.0, "1", EXPONENT),
    r("material.shear_modulus_ratio", 1e-3, 10.0, "1", "shear over bulk modulus"),
    r("material.reference_density_floor", 1e-6, 1.0, "1", FRACTION),
    r("resolution.particles", 10.0, 1e9, "1", "particles in the larger body; the server's limit per run also applies"),
    r("resolution.spacing", 1e-6, 1e4, "m", "lattice spacing; the server's particle limit also applies"),
    r("resolution.jitter", 0.0, 0.3, "1", "a fraction of the spacing"),
    r("numerics.smoothing_length_factor", 0.5, 3.0, "1", "smoothing length over spacing"),
    r("numerics.courant", 1e-3, 1.0, "1", STEP),
    r("numerics.acceleration_factor", 1e-3, 10.0, "1", STEP),
    r("numerics.rate_factor", 1e-3, 10.0, "1", STEP),
    r("numerics.dt_floor", 1e-15, 1.0, "s", "the step below which a run fails (below dt_max)"),
    r("numerics.dt_max", 1e-9, 1.0, "s", "the longest step"),
    r("numerics.density_runaway_factor", 1.000001, 1e4, "1", "density over initial density at which a run fails"),
    r("numerics.artificial_viscosity.alpha", 0.0, 10.0, "1", "Monaghan-Gingold viscosity is of order 1"),
    r("numerics.artificial_viscosity.beta", 0.0, 20.0, "1", "Monaghan-Gingold viscosity is of order 1"),
    r("numerics.body_interface.tension_fraction", 0.0, 1.0, "1", FRACTION),
    r("numerics.neighbour_skin", 0.0, 1.0, "1", "a fraction of the kernel support"),
    r("numerics.reorder_interval", 1.0, 1e6, "1", "neighbour rebuilds"),
    r("numerics.time_bins.max_level", 0.0, 10.0, "1", "individual time steps up to 2^max_level global steps"),
    r("numerics.time_bins.limiter_levels", 1.0, 10.0, "1", "bins a particle may sit above a neighbour"),
    r("numerics.max_particles", 1.0, 1e9, "1", "a count"),
    r("stop.window_fraction", 1e-6, 0.5, "1", FRACTION),
    r("stop.speed_change_fraction", 1e-6, 1.0, "1", FRACTION),
    r("stop.mass_change_fraction", 1e-6, 1.0, "1", FRACTION),
    r("stop.energy_change_fraction", 1e-6, 1.0, "1", FRACTION),
    r("stop.min_fraction", 1e-6, 1.0, "1", FRACTION),
];

/// The row of a concrete path such as `setup.bodies[2].velocity[0]`.
pub fn range_of(path: &str) -> Option<&'static Range> {
    let pattern = generic(path);
    RANGES.iter().find(|r| r.field == pattern)
}

/// `a[3].b[0]` → `a[].b[]`.
fn generic(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut in_index = false;
    for c in path.chars() {
        match c {
            '[' => {
                in_index = true;
                out.push_str("[]");
            }
            ']' => in_index = false,
            _ if in_index => {}
            _ => out.push(c),
        }
    }
    out
}

/// Every numeric leaf of a JSON value with its path.
pub fn numeric_leaves(value: &Value) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    walk(value, String::new(), &mut out);
    out
}

fn walk(value: &Value, path: String, out: &mut Vec<(String, f64)>) {
    match value {
        Value::Number(n) => out.push((path, n.as_f64().unwrap_or(f64::NAN))),
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                walk(v, format!("{path}[{i}]"), out);
            }
        }
        Value::Object(map) => {
            for (k, v) in map {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                walk(v, p, out);
            }
        }
        _ => {}
    }
}

/// Check every numeric field of `scenario` (as JSON) against its range.
pub fn check(scenario: &Value) -> Result<(), PlanError> {
    for (path, v) in numeric_leaves(scenario) {
        let Some(range) = range_of(&path) else { continue };
        if !(v >= range.min && v <= range.max) {
            let unit = if range.unit == "1" { String::new() } else { format!(" {}", range.unit) };
            return Err(PlanError {
                field: path,
                problem: format!(
                    "must be between {} and {}{unit} ({}), got {}",
                    show(range.min),
                    show(range.max),
                    range.why,
                    show(v)
                ),
            });
        }
    }
    Ok(())
}

/// The table as the service README prints it.
pub fn markdown_table() -> String {
    let mut out = String::from("| field | from | to | unit |\n|---|---|---|---|\n");
    for r in RANGES {
        out.push_str(&format!("| `{}` | {} | {} | {} |\n", r.field, show(r.min), show(r.max), r.unit));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_match_their_pattern() {
        assert_eq!(generic("setup.bodies[12].velocity[0]"), "setup.bodies[].velocity[]");
        assert_eq!(range_of("setup.radii[1]").unwrap().unit, "m");
        assert!(range_of("name").is_none());
    }

    #[test]
    fn out_of_range_values_name_the_field() {
        let s = serde_json::json!({ "t_end": 0.1, "numerics": { "artificial_viscosity": { "alpha": 1e300 } } });
        let p = check(&s).unwrap_err();
        assert_eq!(p.field, "numerics.artificial_viscosity.alpha");
        assert!(p.problem.contains("between 0 and 10"), "{}", p.problem);
        assert!(p.problem.contains("got 1e300"), "{}", p.problem);
        assert!(check(&serde_json::json!({ "setup": { "radii": [1.0, 1e-103] } })).is_err());
    }
}

#[cfg(test)]
mod documented {
    /// The service README prints the table as it is here.
    #[test]
    fn the_readme_lists_every_range() {
        let readme = include_str!("../../README.md");
        assert!(
            readme.contains(&super::markdown_table()),
            "crates/service/README.md lacks the current table:\n{}",
            super::markdown_table()
        );
    }

    /// Every numeric field of every setup, material, interface and stop rule has a range.
    #[test]
    fn every_numeric_field_has_a_range() {
        let mut scenarios: Vec<serde_json::Value> = accrete_runner::presets::list()
            .iter()
            .map(|p| serde_json::to_value(accrete_runner::presets::resolve(&p.name, None, None).unwrap()).unwrap())
            .collect();
        let base = scenarios[0].clone();
        let variant = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut s = base.clone();
            edit(&mut s);
            let parsed: accrete_runner::Scenario = serde_json::from_value(s).expect("a scenario");
            serde_json::to_value(parsed).unwrap()
        };
        scenarios.push(variant(&|s| {
            s["setup"] = serde_json::json!({ "kind": "bodies", "bodies": [{ "radius": 1.0, "velocity": [1, 0, 0], "angular_velocity": [0, 0, 1] }] })
        }));
        scenarios.push(variant(&|s| {
            s["setup"] = serde_json::json!({ "kind": "bar", "size": [1, 0.1, 0.1], "pulse_length": 0.1, "pulse_velocity": 1 })
        }));
        scenarios.push(variant(&|s| {
            s["material"] = serde_json::json!({ "kind": "elastic", "density": 1000, "bulk_modulus": 1e9, "shear_modulus": 1e9, "yield_strength": 1e6 });
            s["resolution"]["spacing"] = serde_json::json!(0.05);
            s["resolution"]["jitter"] = serde_json::json!(0.1);
            s["numerics"]["body_interface"] = serde_json::json!({ "kind": "limited_tension", "tension_fraction": 0.5 });
            s["numerics"]["time_bins"] = serde_json::json!({ "max_level": 3, "limiter_levels": 1 });
            s["stop"] = serde_json::json!({ "when": "settled" });
        }));
        for s in &scenarios {
            for (path, _) in super::numeric_leaves(s) {
                assert!(super::range_of(&path).is_some(), "{path} has no physical range in ranges.rs");
            }
        }
    }
}
