//! Runs the Python client's pytest suite (`clients/python/tests`) against the `accrete`
//! binary built for this test run. The tests start their own `accrete serve` on a random
//! loopback port with a fresh SQLite file.
//!
//! Needs a virtual environment with the client's dependencies and pytest, made by `.ci/run`:
//!
//! ```sh
//! python3 -m venv target/py-venv && target/py-venv/bin/pip install './clients/python[test]'
//! ```
//!
//! (`ACCRETE_PY_VENV` names another). Without it the test prints "skipped: …" and passes:
//! the Rust suite must stay runnable with only a Rust toolchain.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

/// Written to the process's stderr directly, past libtest's capture of `println!`, so
/// that a skip shows in a plain `cargo test` run.
/// In CI (`CI` set, as `.ci/run` runs) the environment is made before the tests, so a
/// missing one is a failure there, not a skip.
fn skipped(why: String) {
    assert!(std::env::var_os("CI").is_none(), "CI is set but the Python tests cannot run: {why}");
    let _ = writeln!(std::io::stderr(), "python_client: skipped: {why}");
}

fn venv() -> PathBuf {
    match std::env::var_os("ACCRETE_PY_VENV") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/py-venv"),
    }
}

#[test]
fn python_client_pytest_suite() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let python = venv().join("bin/python");
    if !python.exists() {
        skipped(format!("no Python virtual environment at {} (`.ci/run` makes one)", python.display()));
        return;
    }
    let probe = Command::new(&python).args(["-c", "import pytest, httpx, pandas, tqdm"]).output();
    match probe {
        Ok(out) if out.status.success() => {}
        Ok(out) => {
            skipped(format!(
                "{} lacks the client's test dependencies ({}); `pip install './clients/python[test]'`",
                python.display(),
                String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or_default()
            ));
            return;
        }
        Err(e) => {
            skipped(format!("cannot run {}: {e}", python.display()));
            return;
        }
    }
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "clients/python/tests"])
        .current_dir(&root)
        .env("ACCRETE_BIN", env!("CARGO_BIN_EXE_accrete"))
        .output()
        .expect("pytest runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    eprintln!("{stderr}");
    assert!(out.status.success(), "pytest failed ({}):\n{stdout}\n{stderr}", out.status);
    // pytest exits 0 only when tests ran and passed; make sure some did.
    assert!(stdout.contains(" passed"), "pytest ran no test:\n{stdout}");
}
