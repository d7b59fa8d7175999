//! Worker-only mode with the real binary on PostgreSQL: one `accrete serve --workers 0`
//! (the API, computing nothing) and two `accrete work` processes (workers with no HTTP
//! listener, as on two cluster nodes) share one database. They complete a small sweep;
//! then one worker is sent SIGTERM in the middle of a run: it gives the claim back before it
//! exits, so the other worker takes the run over at once (no failure counted, long before
//! the lease could expire) and the run completes exactly once. Needs the local PostgreSQL
//! server (see `service_support::pg`) and fails, saying so, when it is not reachable.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::service_support::pg::ScratchDb;
use crate::service_support::*;
use serde_json::{json, Value};

/// A child process that is killed when the test ends, also when it fails.
struct Proc {
    child: Child,
    first_line: String,
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Proc {
    fn sigterm(&mut self) -> std::process::ExitStatus {
        let pid = self.child.id().to_string();
        let sent = Command::new("kill").args(["-TERM", &pid]).status().expect("kill -TERM");
        assert!(sent.success());
        self.child.wait().expect("wait for the process")
    }
}

/// Start `accrete ARGS…` and wait for its first line on stdout (printed once it runs).
fn spawn(args: &[&str], db: &ScratchDb) -> Proc {
    let mut child = Command::new(env!("CARGO_BIN_EXE_accrete"))
        .args(args)
        .args(["--database-url", &db.url, "--threads-per-run", "1"])
        // Fast heartbeats and polls; a lease far longer than any wait in this test, so a
        // takeover within it can only come from the claim being given back.
        .args(["--heartbeat-seconds", "0.2", "--poll-seconds", "0.2", "--lease-seconds", "120"])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("the accrete binary starts");
    let mut first_line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first_line).expect("read stdout");
    let mut proc = Proc { child, first_line: first_line.trim().to_string() };
    if proc.first_line.is_empty() {
        let status = proc.child.wait().ok();
        panic!(
            "`accrete {}` did not start ({status:?}, see its stderr above); is the local PostgreSQL \
             server up? (`bash .ci/run` starts it, ACCRETE_TEST_PG_URL names another)",
            args.join(" ")
        );
    }
    proc
}

async fn get(client: &reqwest::Client, url: String) -> Value {
    client.get(url).send().await.expect("GET").json().await.expect("JSON")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_worker_processes_and_an_api_node_complete_a_sweep_and_survive_sigterm() {
    let db = ScratchDb::new("work");
    let client = reqwest::Client::new();
    // The API node first: it creates and migrates the database.
    let mut api = spawn(&["serve", "--bind", "127.0.0.1:0", "--workers", "0", "--node-id", "api"], &db);
    let base = api.first_line.rsplit(' ').next().unwrap().to_string();
    assert!(base.starts_with("http://127.0.0.1:"), "{}", api.first_line);
    let mut workers = [
        spawn(&["work", "--workers", "1", "--node-id", "work-a"], &db),
        spawn(&["work", "--workers", "1", "--node-id", "work-b"], &db),
    ];
    assert_eq!(workers[0].first_line, "accrete worker node work-a running 1 worker(s)");
    let node_of = |worker_id: &str| ["work-a", "work-b"].iter().position(|n| worker_id.starts_with(&format!("{n}:")));

    // 1. A small sweep, computed by the two worker processes only.
    let body =
        tiny_sweep("work v-b", 0.01, json!([{ "name": "v", "values": [10, 20] }, { "name": "b", "values": [0, 0.5] }]));
    let created: Value =
        client.post(format!("{base}/api/v1/sweeps")).json(&body).send().await.unwrap().json().await.unwrap();
    assert_eq!(created["runs"], 4, "{created}");
    let first = created["id"].as_i64().unwrap();
    let sweep = wait_sweep(&client, &base, first, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    for run in runs(&client, &base, first).await {
        assert_eq!((run["state"].as_str(), run["attempt"].as_i64()), (Some("succeeded"), Some(1)), "{run}");
        let worker = run["worker_id"].as_str().unwrap_or_default();
        assert!(node_of(worker).is_some(), "computed by an `accrete work` process, not the API node: {run}");
    }

    // 2. One longer run; SIGTERM the worker that holds it while it computes.
    let body = tiny_sweep("work give-back", 0.6, json!([{ "name": "v", "values": [15] }]));
    let created: Value =
        client.post(format!("{base}/api/v1/sweeps")).json(&body).send().await.unwrap().json().await.unwrap();
    let second = created["id"].as_i64().unwrap();
    let victim = wait_running(&client, &base, second).await;
    let run_id = victim["id"].as_i64().unwrap();
    let holder = node_of(victim["worker_id"].as_str().unwrap()).expect("held by a worker process");
    let other = 1 - holder;
    let signalled = Instant::now();
    let exit = workers[holder].sigterm();
    assert!(exit.success(), "SIGTERM is a graceful stop and exits 0: {exit:?}");

    // By the time the process has exited, the claim is back in the queue (or already
    // re-claimed by the other worker), with no failure counted and no error recorded.
    let run = get(&client, format!("{base}/api/v1/runs/{run_id}")).await;
    let state = run["state"].as_str().unwrap_or_default();
    let by_other = run["worker_id"].as_str().and_then(node_of) == Some(other);
    assert!(state == "pending" || (state == "running" && by_other), "given back at exit: {run}");
    assert_eq!((run["failures"].as_i64(), &run["error"]), (Some(0), &Value::Null), "{run}");

    // The other worker takes it over (it polls every 0.2 s).
    let mut taken = None;
    for _ in 0..6000 {
        let run = get(&client, format!("{base}/api/v1/runs/{run_id}")).await;
        if run["attempt"] == 2 && run["worker_id"].as_str().and_then(node_of) == Some(other) {
            taken = Some((signalled.elapsed(), run));
            break;
        }
        assert_eq!(run["attempt"], 1, "only the other worker may claim it: {run}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (after, run) = taken.expect("the other worker never claimed the run");
    assert_eq!(run["failures"], 0, "a give-back, not a lease expiry (lease: 120 s): {run}");
    eprintln!("run {run_id}: SIGTERM to the holder -> claimed by the other worker after {:.2} s", after.as_secs_f64());

    let sweep = wait_sweep(&client, &base, second, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    let run = get(&client, format!("{base}/api/v1/runs/{run_id}")).await;
    assert_eq!(run["state"], "succeeded", "{run}");
    assert_eq!((run["attempt"].as_i64(), run["failures"].as_i64()), (Some(2), Some(0)), "{run}");
    assert_eq!(run["result"]["computed_by"], json!({ "run_id": run_id, "attempt": 2 }), "{run}");
    assert!(run["result"]["q"].as_f64().is_some_and(f64::is_finite), "{run}");
    // Every run succeeded once: 4 + 1, the interrupted one by its second attempt (above:
    // `computed_by` names attempt 2, so the first attempt stored nothing). The API node
    // exports the database-wide gauges; run counters are per process (the workers').
    let metrics = client.get(format!("{base}/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains("accrete_runs{state=\"succeeded\"} 5\n"), "{metrics}");

    assert!(workers[other].sigterm().success(), "an idle worker stops cleanly");
    assert!(api.sigterm().success());
}

#[test]
fn work_rejects_settings_that_cannot_work() {
    let dir = tempfile::tempdir().unwrap();
    let db = format!("sqlite://{}", dir.path().join("w.db").display());
    for (args, needle) in [
        (vec!["--workers", "0"], "--workers must be at least 1"),
        (vec!["--heartbeat-seconds", "90"], "--heartbeat-seconds must be shorter than --lease-seconds"),
        (vec!["--poll-seconds", "0"], "--poll-seconds must be a positive number"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_accrete"))
            .args(["work", "--database-url", &db])
            .args(&args)
            .output()
            .expect("the accrete binary runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} must fail");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_accrete"))
        .args(["work", "--database-url", "mysql://x/y"])
        .output()
        .expect("the accrete binary runs");
    assert!(String::from_utf8_lossy(&out.stderr).contains("unsupported database URL"));
}
