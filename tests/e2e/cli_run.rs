//! End to end: the built `accrete` binary runs a preset at tiny resolution and writes every
//! output file; a bad scenario file fails with a message naming the file and the field.

use std::path::{Path, PathBuf};

use crate::cli_support::{accrete, stderr};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("accrete-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

#[test]
fn run_preset_writes_result_snapshots_figures_and_series() {
    let dir = temp_dir("preset");
    let out = dir.join("out");
    let o = accrete(&[
        "run",
        "--preset",
        "study-v20-b0",
        "--particles",
        "300",
        "--t-end",
        "0.01",
        "--snapshot-every",
        "0.004",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "accrete run failed:\n{}", stderr(&o));
    // Not a terminal: plain log lines instead of a bar, and a summary table on stdout.
    assert!(stderr(&o).contains("step"), "log lines on stderr:\n{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("Q = E_kin(end)/E_kin(start)") && table.contains("outcome"), "summary:\n{table}");

    let text = std::fs::read_to_string(out.join("result.json")).expect("result.json written");
    let v: serde_json::Value = serde_json::from_str(&text).expect("result.json is JSON");
    let q = v["q"].as_f64().expect("q is a number");
    assert!(q > 0.0 && q <= 1.05, "q = {q}");
    assert!(v["outcome"]["class"].is_string(), "outcome.class in {v}");
    assert!(v["fragments"].is_array(), "fragments in {v}");
    let d = &v["diagnostics"];
    assert!(d["steps"].as_u64().is_some_and(|s| s > 0), "diagnostics.steps in {d}");
    assert!(d["wall_seconds"].as_f64().is_some_and(|s| s > 0.0), "diagnostics.wall_seconds in {d}");
    assert!(d["particle_steps_per_second"].as_f64().is_some_and(|s| s > 0.0), "particle_steps_per_second in {d}");

    for png in ["final_density.png", "final_density_y.png", "final_density_x.png", "energy.png"] {
        assert!(is_png(&out.join(png)), "{png} is a PNG");
    }

    // The collection lists snapshots that exist, at increasing times.
    let pvd = std::fs::read_to_string(out.join("snapshot.pvd")).expect("snapshot.pvd written");
    let files: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap()).collect();
    assert!(files.len() >= 3, "at least start, one cadence point and the end: {pvd}");
    for f in &files {
        let vtu = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(vtu.contains("<VTKFile type=\"UnstructuredGrid\"") && vtu.contains("Name=\"density\""));
    }
    let times: Vec<f64> =
        pvd.split("timestep=\"").skip(1).map(|s| s.split('"').next().unwrap().parse().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "times increase: {times:?}");

    let csv = std::fs::read_to_string(out.join("timeseries.csv")).expect("timeseries.csv written");
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("step,time_s,time_after_contact_s,dt_s,kinetic_energy_J,q,"));
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() >= 2, "rows: {}", rows.len());
    let last_q: f64 = rows.last().unwrap().split(',').nth(5).unwrap().parse().unwrap();
    assert!((last_q - q).abs() <= 1e-6 * q.max(1e-12) + 1e-9, "series ends at the result's Q: {last_q} vs {q}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A run the skips profile stops as settled still ends with its final density figures
/// (at 300 particles per body the b = 1.2 m case settles after about 0.23 s of 0.662 s).
#[test]
fn a_run_stopped_as_settled_writes_its_final_figures() {
    let dir = temp_dir("settled");
    let out = dir.join("out");
    let o = accrete(&[
        "run",
        "--preset",
        "study-v20-b1.2",
        "--particles",
        "300",
        "--profile",
        "skips",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(result["ended"]["reason"], "settled", "{}", result["ended"]);
    for name in ["final_density.png", "final_density_y.png", "final_density.svg"] {
        assert!(out.join(name).exists(), "{name} missing after a settled stop");
    }
    assert!(is_png(&out.join("final_density.png")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_scenario_file_names_the_file_and_the_field() {
    let dir = temp_dir("bad");
    let good = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/study-v20-b0.toml")).unwrap();

    let negative = dir.join("negative-radius.toml");
    std::fs::write(&negative, good.replace("radii = [1.0, 1.0]", "radii = [-1.0, 1.0]")).unwrap();
    let o = accrete(&["run", negative.to_str().unwrap(), "--out", dir.join("o1").to_str().unwrap()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("negative-radius.toml") && e.contains("setup.radii[0]") && e.contains("> 0"), "{e}");

    let typo = dir.join("typo.toml");
    std::fs::write(&typo, good.replace("relative_speed", "relative_sped")).unwrap();
    let o = accrete(&["run", typo.to_str().unwrap(), "--out", dir.join("o2").to_str().unwrap()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("typo.toml") && e.contains("relative_sped"), "{e}");

    let o = accrete(&["run", dir.join("missing.toml").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing.toml"), "{}", stderr(&o));

    // Overrides are validated too.
    let o = accrete(&["run", "--preset", "study-v20-b0", "--t-end=-1", "--out", dir.join("o3").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("t_end"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn presets_lists_the_study_runs_and_sironos_reference() {
    let o = accrete(&["presets"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    for name in ["study-v20-b0", "study-v20-b1.2", "study-v10-s60000-t60000", "sirono-3to10"] {
        assert!(s.contains(name), "{name} missing from\n{s}");
    }
    let o = accrete(&["run", "--preset", "no-such-preset"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no-such-preset"), "{}", stderr(&o));
}
