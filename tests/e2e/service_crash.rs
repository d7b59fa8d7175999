//! Crash recovery with the real binary: SIGKILL the server while a run is in flight,
//! restart it on the same database, and check that every run completes exactly once.
//! Also: SIGTERM gives the running claim back without counting a failure.

use std::path::Path;
use std::process::{Child, Command};

use crate::service_support::*;
use serde_json::{json, Value};

struct Server {
    child: Child,
    base: String,
}

/// Start `accrete serve` on a free loopback port and read its address from stdout.
fn spawn_server(db: &Path) -> Server {
    let (child, base) = spawn_serve(db, &["--threads-per-run", "1", "--node-id", "crash-node"], "warn");
    Server { child, base }
}

async fn submit(client: &reqwest::Client, base: &str, body: &Value) -> i64 {
    let r = client.post(format!("{base}/api/v1/sweeps")).json(body).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 201);
    r.json::<Value>().await.unwrap()["id"].as_i64().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_mid_run_then_restart_completes_every_run_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let client = reqwest::Client::new();
    let mut first = spawn_server(&db);
    let body = tiny_sweep("crash", 0.3, json!([{ "name": "v", "values": [10, 14, 17, 20] }]));
    let id = submit(&client, &first.base, &body).await;

    let victim = wait_running(&client, &first.base, id).await;
    first.child.kill().expect("SIGKILL"); // std's kill is SIGKILL on Unix
    first.child.wait().unwrap();

    let mut second = spawn_server(&db);
    let sweep = wait_sweep(&client, &second.base, id, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    assert_eq!(sweep["counts"]["succeeded"], 4);

    let all = runs(&client, &second.base, id).await;
    let mut result_ids = Vec::new();
    for run in &all {
        assert_eq!(run["state"], "succeeded", "{run}");
        assert_eq!(run["reused"], false);
        // The stored result was written by the run's final attempt, not an earlier one.
        assert_eq!(run["result"]["computed_by"]["run_id"], run["id"]);
        assert_eq!(run["result"]["computed_by"]["attempt"], run["attempt"], "{run}");
        let detail: Value = client
            .get(format!("{}/api/v1/runs/{}", second.base, run["id"]))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        result_ids.push(detail["result"]["computed_by"].clone());
    }
    let killed = all.iter().find(|r| r["id"] == victim["id"]).unwrap();
    assert_eq!(killed["attempt"], 2, "the interrupted run ran once more: {killed}");
    assert_eq!(killed["failures"], 1, "the crash counted as one failed attempt");
    // Exactly one result row per run: the histogram counts stored results.
    let metrics = client.get(format!("{}/metrics", second.base)).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains("accrete_run_duration_seconds_count 4\n"), "{metrics}");
    assert!(metrics.contains("accrete_runs{state=\"succeeded\"} 4\n"), "{metrics}");
    result_ids.sort_by_key(|v| v.to_string());
    result_ids.dedup();
    assert_eq!(result_ids.len(), 4);

    second.child.kill().unwrap();
    second.child.wait().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_gives_the_claim_back_and_the_run_resumes_after_restart() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("term.db");
    let client = reqwest::Client::new();
    let mut first = spawn_server(&db);
    let body = tiny_sweep("graceful", 0.3, json!([{ "name": "v", "values": [10, 20] }]));
    let id = submit(&client, &first.base, &body).await;
    let running = wait_running(&client, &first.base, id).await;

    let pid = first.child.id().to_string();
    let status = Command::new("kill").args(["-TERM", &pid]).status().expect("kill -TERM");
    assert!(status.success());
    let exit = first.child.wait().unwrap();
    assert!(exit.success(), "graceful shutdown exits 0: {exit:?}");

    let mut second = spawn_server(&db);
    let sweep = wait_sweep(&client, &second.base, id, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    let run: Value = client
        .get(format!("{}/api/v1/runs/{}", second.base, running["id"]))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(run["state"], "succeeded");
    // The run was either given back (one more attempt, no failure) or had just finished.
    assert_eq!(run["failures"], 0, "a shutdown is not a failure: {run}");
    second.child.kill().unwrap();
    second.child.wait().unwrap();
}

/// A sweep whose refinement takes several levels (everything is unsettled this early, so
/// every cell wants splitting until the budget is spent).
fn refined_body() -> Value {
    json!({
        "name": "crash refine",
        "base": { "preset": "study-v20-b0", "particles": 100, "t_end": 0.05 },
        "axes": [{ "name": "v", "values": [10, 30] }, { "name": "b", "values": [0, 0.8] }],
        "refine": { "axes": ["v", "b"], "budget": 12, "max_depth": 2 },
    })
}

async fn points(client: &reqwest::Client, base: &str, id: i64) -> Vec<(Value, Value)> {
    runs(client, base, id).await.iter().map(|r| (r["params"].clone(), r["level"].clone())).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_mid_refinement_neither_loses_nor_duplicates_points() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("refine.db");
    let client = reqwest::Client::new();
    let mut first = spawn_server(&db);
    let id = submit(&client, &first.base, &refined_body()).await;
    // Kill while a point added by refinement is being computed.
    let mut seen = None;
    for _ in 0..6000 {
        let all = runs(&client, &first.base, id).await;
        if let Some(r) = all.iter().find(|r| r["level"].as_i64() >= Some(1) && r["state"] == "running") {
            seen = Some((r.clone(), all.len()));
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    let (victim, stored_then) = seen.expect("a refined point ran");
    first.child.kill().expect("SIGKILL");
    first.child.wait().unwrap();
    assert!(stored_then > 4, "refinement had added points before the kill");

    let mut second = spawn_server(&db);
    let finished = |s: &Value| s["status"] == "succeeded" || s["status"] == "failed";
    let sweep = wait_sweep(&client, &second.base, id, finished).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    let crashed = points(&client, &second.base, id).await;
    assert!(crashed.len() > stored_then && crashed.len() <= 4 + 12, "{} points", crashed.len());
    assert!(crashed.iter().any(|p| p.1 == 2), "refinement went on to level 2 after the restart");
    let mut keys: Vec<String> = crashed.iter().map(|p| p.0.to_string()).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), crashed.len(), "no point stored twice");
    let killed: Value =
        client.get(format!("{}/api/v1/runs/{}", second.base, victim["id"])).send().await.unwrap().json().await.unwrap();
    assert_eq!(killed["state"], "succeeded", "{killed}");

    // The same sweep from scratch on the same results (all reused, so refinement runs at
    // once): exactly the points the interrupted one ended with, in the same order.
    let again = submit(&client, &second.base, &refined_body()).await;
    wait_sweep(&client, &second.base, again, finished).await;
    assert_eq!(points(&client, &second.base, again).await, crashed);
    second.child.kill().unwrap();
    second.child.wait().unwrap();
}
