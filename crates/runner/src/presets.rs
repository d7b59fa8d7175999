//! Named scenarios: the study's ten runs and Sirono's reference, one TOML file each under
//! `scenarios/` at the repository root (users copy and edit them), embedded at build time.

use accrete_sph::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// A preset's name and what it is.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PresetInfo {
    /// What `--preset` and the API's `base.preset` take.
    pub name: String,
    /// One line on what the preset is.
    pub description: String,
}

macro_rules! preset {
    ($name:literal, $description:literal) => {
        ($name, $description, include_str!(concat!("../../../scenarios/", $name, ".toml")))
    };
}

/// (name, description, TOML text).
const PRESETS: &[(&str, &str, &str)] = &[
    preset!("study-v20-b0", "Series 1, head-on: v = 20 m/s, b = 0, Σ₀ = 600 Pa, T₀ = 6000 Pa, 0.662 s after contact"),
    preset!("study-v20-b0.2", "Series 1: v = 20 m/s, b = 0.2 m, Σ₀ = 600 Pa, T₀ = 6000 Pa, 0.662 s after contact"),
    preset!("study-v20-b0.4", "Series 1: v = 20 m/s, b = 0.4 m, Σ₀ = 600 Pa, T₀ = 6000 Pa, 0.662 s after contact"),
    preset!("study-v20-b0.8", "Series 1: v = 20 m/s, b = 0.8 m, Σ₀ = 600 Pa, T₀ = 6000 Pa, 0.662 s after contact"),
    preset!("study-v20-b1.2", "Series 1: v = 20 m/s, b = 1.2 m, Σ₀ = 600 Pa, T₀ = 6000 Pa, 0.662 s after contact"),
    preset!("study-v10-s600-t6000", "Series 2, head-on: v = 10 m/s, Σ₀ = 600 Pa, T₀ = 6000 Pa, 0.5 s after contact"),
    preset!("study-v10-s600-t600", "Series 2, head-on: v = 10 m/s, Σ₀ = 600 Pa, T₀ = 600 Pa, 0.5 s after contact"),
    preset!("study-v10-s6000-t6000", "Series 2, head-on: v = 10 m/s, Σ₀ = 6000 Pa, T₀ = 6000 Pa, 0.5 s after contact"),
    preset!("study-v10-s60000-t6000", "Series 2, head-on: v = 10 m/s, Σ₀ = 60000 Pa, T₀ = 6000 Pa, 0.5 s after contact"),
    preset!("study-v10-s60000-t60000", "Series 2, head-on: v = 10 m/s, Σ₀ = 60000 Pa, T₀ = 60000 Pa, 0.5 s after contact"),
    preset!(
        "sirono-3to10",
        "Sirono's reference: 0.3 m sphere onto a 1 m sphere, head-on at 10 m/s, default material, 0.5 s after contact (perfect sticking expected)"
    ),
];

/// All presets, in the study's order.
pub fn list() -> Vec<PresetInfo> {
    PRESETS
        .iter()
        .map(|(name, description, _)| PresetInfo { name: name.to_string(), description: description.to_string() })
        .collect()
}

/// The TOML text of a preset, as shipped in `scenarios/NAME.toml`.
pub fn source(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|(n, _, _)| *n == name).map(|(_, _, text)| *text)
}

/// The preset `name`, parsed and validated; `None` for an unknown name.
pub fn get(name: &str) -> Option<Scenario> {
    // The presets are checked by this crate's tests, so a failure here is a packaging bug.
    source(name).map(|text| Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("preset {name} is invalid: {e}")))
}

/// The preset `name` with optional overrides: `particles` in the larger body (replaces any
/// lattice spacing) and `t_end`, the simulated time after first contact [s]; validated.
pub fn resolve(name: &str, particles: Option<u64>, t_end: Option<f64>) -> Result<Scenario, ScenarioError> {
    let mut scenario = get(name).ok_or_else(|| {
        let known: Vec<&str> = PRESETS.iter().map(|(n, _, _)| *n).collect();
        ScenarioError::new("preset", format!("unknown preset `{name}`; known presets: {}", known.join(", ")))
    })?;
    if let Some(n) = particles {
        scenario.resolution.particles = Some(n);
        scenario.resolution.spacing = None;
    }
    if let Some(t) = t_end {
        scenario.t_end = t;
    }
    scenario.validate()?;
    Ok(scenario)
}
