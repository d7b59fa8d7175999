//! Issue 19, item 13: schemathesis (`--checks all`) against a fresh `accrete serve`, so that
//! the OpenAPI document and the server stay one: no 5xx, no response off its schema, no
//! schema-violating request accepted and no schema-valid request refused. Bounded in cases
//! and time (`--max-examples`, `--max-time`) so the suite stays quick.
//!
//! Needs schemathesis in the virtual environment `.ci/run` makes (`target/py-venv`, or
//! `ACCRETE_PY_VENV`). Without it the test prints "skipped: …" and passes, except in CI.

mod service_support;

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

fn skipped(why: String) {
    assert!(std::env::var_os("CI").is_none(), "CI is set but schemathesis cannot run: {why}");
    let _ = writeln!(std::io::stderr(), "api_fuzz: skipped: {why}");
}

fn venv() -> PathBuf {
    match std::env::var_os("ACCRETE_PY_VENV") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/py-venv"),
    }
}

/// Hard stop for the whole run, far above `--max-time`: a hung fuzzer fails, it does not
/// hang the suite.
const KILL_AFTER: Duration = Duration::from_secs(600);

#[test]
fn schemathesis_finds_the_server_and_its_document_agree() {
    let st = venv().join("bin/schemathesis");
    if !st.exists() {
        skipped(format!("no schemathesis at {} (`.ci/run` installs it)", st.display()));
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let (mut server, base) = service_support::spawn_serve(
        &dir.path().join("fuzz.db"),
        &["--workers", "0", "--max-points", "50", "--max-concurrent-requests", "256"],
        "warn",
    );
    let mut fuzz = Command::new(&st)
        .arg("run")
        .arg(root.join("api/openapi.json"))
        .args(["--url", &base, "--checks", "all", "--max-examples", "40", "--max-time", "90"])
        .args(["--workers", "2", "--request-timeout", "20", "--seed", "19", "--no-color"])
        .args(["--suppress-health-check", "all", "--generation-database", "none"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("schemathesis starts");
    let started = Instant::now();
    let status = loop {
        if let Some(status) = fuzz.try_wait().unwrap() {
            break Some(status);
        }
        if started.elapsed() > KILL_AFTER {
            let _ = fuzz.kill();
            break None;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let out = fuzz.wait_with_output().unwrap();
    let _ = server.kill();
    let _ = server.wait();
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let tail: String = text.lines().rev().take(200).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n");
    assert!(status.is_some(), "schemathesis did not finish within {KILL_AFTER:?}:\n{tail}");
    assert!(status.unwrap().success(), "schemathesis found disagreements:\n{tail}");
}
