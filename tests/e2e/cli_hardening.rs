//! `accrete run` and `accrete serve` as a new user meets them (issue 11, items 9 to 13):
//! result.json's schema, a non-empty output directory, a clean stop on SIGTERM, and the
//! messages of common mistakes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use crate::cli_support::{accrete, stderr};

fn tiny_run(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "--preset",
        "study-v20-b0",
        "--particles",
        "300",
        "--t-end",
        "0.01",
        "--snapshot-every",
        "0.005",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    accrete(&args)
}

fn read_json(path: PathBuf) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

#[test]
fn result_json_has_a_schema_units_and_no_fake_spin_and_figures_are_vector_too() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = tiny_run(&out, &["--density-range", "0.1,0.3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = read_json(out.join("result.json"));
    assert_eq!(v["schema_version"], 3, "schema version in {v}");
    assert_eq!(v["units"]["largest_remnant_density"], "kg/m^3");
    assert_eq!(v["units"]["fragments[].spin_period"], "s");
    assert!(v["stopped_early"].is_null());
    // A head-on collision of equal bodies does not spin: no period of 1e16 s.
    let largest = &v["fragments"][0];
    assert!(largest["spin_period"].is_null(), "spin_period of a non-spinning body: {largest}");

    for svg in ["final_density.svg", "energy.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap_or_else(|e| panic!("{svg}: {e}"));
        assert!(text.contains("<svg") && text.contains("</svg>"), "{svg} is an SVG document");
    }
    // The fixed range is the colour bar's: its end labels are 0.1 and 0.3 g/cm³.
    let bar = std::fs::read_to_string(out.join("final_density.svg")).unwrap();
    let labels: Vec<&str> = bar.lines().map(str::trim).collect();
    assert!(labels.contains(&"0.10") && labels.contains(&"0.30"), "colour bar labels of --density-range");
    assert!(!labels.contains(&"0.32"), "the bar ends at the fixed range");

    // VTU for ParaView's SPH tools: mass, smoothing length, fragment ids at the end, and t = 0.
    let pvd = std::fs::read_to_string(out.join("snapshot.pvd")).unwrap();
    let first_time: f64 = pvd.split("timestep=\"").nth(1).and_then(|s| s.split('"').next()).unwrap().parse().unwrap();
    assert_eq!(first_time, 0.0, "a t = 0 snapshot: {pvd}");
    let files: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap()).collect();
    let first = std::fs::read_to_string(out.join(files[0])).unwrap();
    let last = std::fs::read_to_string(out.join(files.last().unwrap())).unwrap();
    for name in ["mass", "smoothing_length"] {
        assert!(first.contains(&format!("Name=\"{name}\"")), "{name} in the first snapshot");
        assert!(last.contains(&format!("Name=\"{name}\"")), "{name} in the last snapshot");
    }
    assert!(last.contains("Name=\"fragment\""), "fragment ids in the final snapshot");
}

#[test]
fn a_non_empty_out_is_refused_unless_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("result.json"), "{\"old\": true}").unwrap();
    let o = tiny_run(&out, &[]);
    assert!(!o.status.success(), "an old result.json must not sit beside a new run's files");
    let e = stderr(&o);
    assert!(e.contains("not empty") && e.contains("--overwrite") && e.contains("result.json"), "{e}");
    assert_eq!(std::fs::read_to_string(out.join("result.json")).unwrap(), "{\"old\": true}", "nothing touched");

    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = tiny_run(&out, &["--overwrite"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(read_json(out.join("result.json"))["schema_version"].is_number(), "a new result");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine", "other files are kept");
}

#[cfg(unix)]
#[test]
fn sigterm_stops_cleanly_with_the_state_reached() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // Long enough that the signal comes mid-run: 2000 particles for 10 simulated seconds.
    let mut child = Command::new(env!("CARGO_BIN_EXE_accrete"))
        .args(["run", "--preset", "study-v20-b0", "--particles", "2000", "--t-end", "10", "--threads", "1"])
        .args(["--snapshot-every", "0.001", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait (bounded) for the run to be stepping: its snapshots appear.
    let mut stepping = false;
    for _ in 0..600 {
        if out.join("snapshot_00002.vtu").exists() {
            stepping = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(stepping, "the run started stepping");
    let kill = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "a stopped run says so in its exit status");
    let v = read_json(out.join("result.json"));
    assert_eq!(v["stopped_early"]["signal"], "SIGTERM", "{}", v["stopped_early"]);
    let reached = v["stopped_early"]["time"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 10.0, "stopped at t = {reached}");
    assert_eq!(v["diagnostics"]["final_time"].as_f64(), Some(reached), "the result is of the state reached");
    assert!(!out.join("failure.json").exists());
    assert!(out.join("timeseries.csv").exists() && out.join("final_density.png").exists());
}

#[test]
fn messages_of_common_mistakes_say_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    // A negative number is a value, not a flag: the message is about t_end, not `-- -1`.
    let o =
        accrete(&["run", "--preset", "study-v20-b0", "--t-end", "-1", "--out", dir.path().join("a").to_str().unwrap()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("t_end") && !e.contains("-- -1"), "{e}");
    // Nothing to run: both ways are named.
    let o = accrete(&["run"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--preset") && e.contains("scenario"), "{e}");
    // A SQLite database in a directory that does not exist: the path is named.
    let missing = dir.path().join("no-such-dir").join("accrete.db");
    let o = accrete(&["serve", "--bind", "127.0.0.1:0", "--database-url", &format!("sqlite://{}", missing.display())]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains(&dir.path().join("no-such-dir").display().to_string()), "{e}");
    // An unreachable PostgreSQL: the host is named, well before the pool's 30 s.
    let started = std::time::Instant::now();
    let o = accrete(&["serve", "--bind", "127.0.0.1:0", "--database-url", "postgres://nobody@127.0.0.1:1/none"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("127.0.0.1:1") && !e.contains("pool timed out"), "{e}");
    println!("unreachable PostgreSQL reported after {:.1} s", started.elapsed().as_secs_f64());
    // The log written to a file has no colour escapes.
    assert!(!e.contains('\u{1b}'), "escape codes in a redirected log: {e:?}");
}

/// `accrete check` and `accrete run` read scenario files alike (`Scenario::from_path`): JSON
/// by a `.json` extension in any case, TOML otherwise; an unreadable file is named.
#[test]
fn check_reads_a_scenario_file_as_run_does() {
    let dir = tempfile::tempdir().unwrap();
    let toml_text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/study-v20-b0.toml"))
        .expect("the study scenario");
    let value: toml::Value = toml::from_str(&toml_text).unwrap();
    let json_path = dir.path().join("study.JSON");
    std::fs::write(&json_path, serde_json::to_string(&value).unwrap()).unwrap();
    let from_json = accrete(&["check", json_path.to_str().unwrap()]);
    assert!(from_json.status.success(), "{}", stderr(&from_json));
    let toml_path = dir.path().join("study.toml");
    std::fs::write(&toml_path, &toml_text).unwrap();
    let from_toml = accrete(&["check", toml_path.to_str().unwrap()]);
    assert!(from_toml.status.success(), "{}", stderr(&from_toml));
    assert_eq!(from_json.stdout, from_toml.stdout, "the same scenario either way");

    let missing = dir.path().join("missing.toml");
    let o = accrete(&["check", missing.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains(&missing.display().to_string()), "{}", stderr(&o));
}
