//! The output directory of `accrete run`: refusing to mix two runs' files. What goes in
//! it is written by `accrete_runner::files`, as the service's workers write it.

use std::path::Path;

use super::CliError;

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
