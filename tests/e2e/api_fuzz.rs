//! Issue 19, item 13: schemathesis (`--checks all`) against a fresh `accrete serve`, so that
//! the OpenAPI document and the server stay one: no 5xx, no response off its schema, no
//! schema-violating request accepted and no schema-valid request refused (except where a
//! rule cannot be written in JSON Schema: `api/schemathesis.toml` says which). Bounded in
//! cases and time (`--max-examples`, `--max-time`) so the suite stays quick.
//!
//! Needs schemathesis in the virtual environment `.ci/run` makes (`target/py-venv`, or
//! `ACCRETE_PY_VENV`). Without it the test prints "skipped: …" and passes, except in CI.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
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

const TOKEN: &str = "fuzz-token";

#[test]
fn schemathesis_finds_the_server_and_its_document_agree() {
    let st = venv().join("bin/schemathesis");
    if !st.exists() {
        skipped(format!("no schemathesis at {} (`.ci/run` installs it)", st.display()));
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    // API only: the fuzzer's sweeps are stored, never computed.
    let mut server = Command::new(env!("CARGO_BIN_EXE_accrete"))
        .args(["serve", "--bind", "127.0.0.1:0", "--workers", "0", "--max-points", "50"])
        .args(["--max-concurrent-requests", "256", "--token", TOKEN, "--database-url"])
        .arg(format!("sqlite://{}", dir.path().join("fuzz.db").display()))
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .spawn()
        .expect("the accrete binary starts");
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap()).read_line(&mut line).expect("server prints its address");
    let base = line.trim().rsplit(' ').next().expect("address on the line").to_string();
    // With the token (so that requests without it, or with a wrong one, must get 401), one
    // worker and a fixed seed: the same cases on every run.
    let log_path = dir.path().join("schemathesis.log");
    let log = std::fs::File::create(&log_path).unwrap();
    let mut fuzz = Command::new(&st)
        .arg("--config-file")
        .arg(root.join("api/schemathesis.toml"))
        .arg("run")
        .arg(root.join("api/openapi.json"))
        .args(["--url", &base, "--header", &format!("Authorization: Bearer {TOKEN}")])
        .args(["--checks", "all", "--max-examples", "40", "--max-time", "90"])
        .args(["--workers", "1", "--request-timeout", "20", "--seed", "19", "--no-color"])
        .args(["--suppress-health-check", "all", "--generation-database", "none"])
        .current_dir(dir.path())
        // To a file, not a pipe: a long report would fill a pipe nobody reads while waiting.
        .stdout(Stdio::from(log.try_clone().unwrap()))
        .stderr(Stdio::from(log))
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
    let _ = fuzz.wait();
    let _ = server.kill();
    let _ = server.wait();
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    let tail: String =
        text.lines().rev().take(200).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n");
    assert!(status.is_some(), "schemathesis did not finish within {KILL_AFTER:?}:\n{tail}");
    assert!(status.unwrap().success(), "schemathesis found disagreements:\n{tail}");
}
