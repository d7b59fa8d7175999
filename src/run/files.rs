//! The output directory of `accrete run`: refusing to mix two runs' files, and the
//! `result.json` document (schema version, units, early stop).

use std::path::Path;

use accrete_runner::RunResult;
use serde::Serialize;
use serde_json::{json, Value};

use super::CliError;

/// Version of the `result.json` layout; raised when a field changes meaning or moves.
/// 2: `schema_version`, `units` and `stopped_early` added; `spin_period` is null for a
/// fragment that does not spin.
/// 3: `outcome.evidence.shape` (the union's waist and interpenetration) added, the class
/// `unresolved` for collisions still approaching, and a group is split only when the pull
/// failed *and* the union has a waist.
pub const RESULT_SCHEMA_VERSION: u32 = 3;

/// Whether `name` is a file that `accrete run` writes.
fn is_run_output(name: &str) -> bool {
    let fixed = ["result.json", "failure.json", "timeseries.csv", "snapshot.pvd"];
    fixed.contains(&name)
        || (name.starts_with("snapshot_") && name.ends_with(".vtu"))
        || ((name.starts_with("final_density") || name.starts_with("energy"))
            && (name.ends_with(".png") || name.ends_with(".svg")))
}

/// Create `out`, or check that it holds nothing: an old `result.json` beside a new
/// `failure.json` would describe a run that never happened. With `overwrite`, the earlier
/// run's files are deleted first (other files are left alone).
pub fn prepare_out(out: &Path, overwrite: bool) -> Result<(), CliError> {
    std::fs::create_dir_all(out).map_err(|e| CliError(format!("cannot create {}: {e}", out.display())))?;
    let entries = std::fs::read_dir(out).map_err(|e| CliError(format!("cannot read {}: {e}", out.display())))?;
    let mut others = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| CliError(format!("cannot read {}: {e}", out.display())))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if overwrite && is_run_output(&name) {
            std::fs::remove_file(entry.path())
                .map_err(|e| CliError(format!("cannot delete {}: {e}", entry.path().display())))?;
        } else if !overwrite {
            others.push(name);
        }
    }
    if !others.is_empty() {
        others.sort();
        let shown: Vec<&str> = others.iter().take(3).map(String::as_str).collect();
        let more = if others.len() > 3 { format!(" and {} more", others.len() - 3) } else { String::new() };
        return Err(CliError(format!(
            "the output directory {} is not empty ({}{more}); give another --out, or --overwrite to \
             delete an earlier run's files",
            out.display(),
            shown.join(", ")
        )));
    }
    Ok(())
}

/// Why a run ended before its end time.
#[derive(Clone, Debug, Serialize)]
pub struct StoppedEarly {
    /// The signal that asked for the stop (`SIGTERM`, `SIGINT`).
    pub signal: String,
    /// Simulated time reached [s], against the time the run was meant to reach.
    pub time: f64,
    pub planned_time: Option<f64>,
}

/// `result.json`: the run result with its schema version, the units of its fields, and
/// whether it stopped early (then it describes the state reached, not the planned end).
pub fn result_document(result: &RunResult, stopped: Option<&StoppedEarly>) -> Result<Value, CliError> {
    let mut body = serde_json::to_value(result)?;
    let Value::Object(fields) = &mut body else { return Err(CliError("a result is a JSON object".into())) };
    let mut doc = serde_json::Map::new();
    doc.insert("schema_version".into(), json!(RESULT_SCHEMA_VERSION));
    doc.insert("units".into(), units());
    doc.insert("stopped_early".into(), serde_json::to_value(stopped)?);
    doc.append(fields);
    Ok(Value::Object(doc))
}

/// Units of the result's fields, by JSON path (`[]`: every element). SI throughout.
fn units() -> Value {
    json!({
        "scenario": "SI: m, s, kg, Pa, kg/m^3",
        "q": "1 (ratio of kinetic energies)",
        "largest_remnant_mass_fraction": "1",
        "largest_remnant_density": "kg/m^3",
        "restitution": "1",
        "impact_speed": "m/s",
        "fragments[].mass": "kg",
        "fragments[].mass_by_body": "kg",
        "fragments[].mean_density": "kg/m^3",
        "fragments[].bulk_density": "kg/m^3",
        "fragments[].min_density": "kg/m^3",
        "fragments[].max_density": "kg/m^3",
        "fragments[].mean_porosity": "1",
        "fragments[].position": "m",
        "fragments[].velocity": "m/s",
        "fragments[].angular_momentum": "kg m^2/s",
        "fragments[].angular_velocity": "rad/s",
        "fragments[].spin_period": "s",
        "fragments[].semi_axes": "m",
        "remnants[].mass": "kg",
        "remnants[].mass_by_body": "kg",
        "remnants[].mean_density": "kg/m^3",
        "remnants[].bulk_density": "kg/m^3",
        "remnants[].min_density": "kg/m^3",
        "remnants[].max_density": "kg/m^3",
        "remnants[].compaction": "1 (bulk density / initial density)",
        "diagnostics.wall_seconds": "s",
        "diagnostics.particle_steps_per_second": "1/s",
        "diagnostics.contact_time": "s",
        "diagnostics.final_time": "s",
        "diagnostics.mass_drift": "1",
        "diagnostics.momentum_drift": "kg m/s",
        "diagnostics.angular_momentum_drift": "kg m^2/s",
        "diagnostics.energy": "J",
        "diagnostics.density_min": "kg/m^3",
        "diagnostics.density_max": "kg/m^3",
        "diagnostics.stage_timings": "s",
        "outcome.evidence.shape.separation": "m",
        "outcome.evidence.shape.neck_area": "m^2",
        "outcome.evidence.shape.neck_position": "m",
        "outcome.evidence.shape.largest_sections": "m^2",
        "outcome.evidence.shape.neck_radius": "m",
        "outcome.evidence.shape.section_radius": "m",
        "outcome.evidence.shape.waist_depth": "m",
        "outcome.evidence.shape.waist_depth_spacings": "1 (lattice spacings)",
        "outcome.evidence.shape.interpenetration": "1 (mass fraction)",
        "stopped_early.time": "s",
        "stopped_early.planned_time": "s",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_outputs_are_recognised() {
        for name in ["result.json", "failure.json", "snapshot_0003.vtu", "final_density_x.png", "energy.svg"] {
            assert!(is_run_output(name), "{name}");
        }
        for name in ["notes.txt", "scenario.toml", "snapshot.vtu.bak"] {
            assert!(!is_run_output(name), "{name}");
        }
    }
}
