//! Cancelling a running sweep, and retrying failed runs, with the real kernel.

use crate::service_support::*;
use serde_json::json;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_the_running_run_and_drops_pending_ones() {
    let server = TestServer::start().await;
    // Long enough in simulated time that the first run is still computing when cancelled.
    let body = tiny_sweep("to cancel", 20.0, json!([{ "name": "v", "values": [10, 15, 20] }]));
    let (status, created) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();

    let running = wait_running(&server.client, &server.base, id).await;
    let (status, cancel) = server.post(&format!("/api/v1/sweeps/{id}/cancel"), &json!({})).await;
    assert_eq!(status, 200, "{cancel}");
    assert_eq!(cancel["stopping"], 1);
    assert_eq!(cancel["cancelled"], 2);

    let sweep = server.wait_sweep(id, |s| s["status"] == "cancelled").await;
    assert_eq!(sweep["counts"]["cancelled"], 3, "{sweep}");
    for run in runs(&server.client, &server.base, id).await {
        assert_eq!(run["state"], "cancelled", "{run}");
        assert!(run["result"].is_null());
    }
    let (_, stopped) = server.get(&format!("/api/v1/runs/{}", running["id"])).await;
    assert!(stopped["progress"].as_f64().unwrap() < 1.0, "stopped before its end: {stopped}");

    // A cancelled run can be retried; it runs again under a new attempt.
    let (status, _) = server.post(&format!("/api/v1/runs/{}/retry", running["id"]), &json!({})).await;
    assert_eq!(status, 200);
    let (_, requeued) = server.get(&format!("/api/v1/runs/{}", running["id"])).await;
    assert!(["pending", "running"].contains(&requeued["state"].as_str().unwrap()), "{requeued}");
    server.post(&format!("/api/v1/sweeps/{id}/cancel"), &json!({})).await;
    server.wait_sweep(id, |s| s["status"] == "cancelled").await;
    server.service.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn failed_runs_are_reported_and_can_be_retried() {
    let server = TestServer::start().await;
    // A density limit barely above the initial density: compaction at contact trips the
    // kernel's runaway-density check, a deterministic failure (not retried automatically).
    let body =
        tiny_sweep("failing", 0.01, json!([{ "name": "numerics.density_runaway_factor", "values": [1.001, 50] }]));
    let (status, created) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    let sweep = server.wait_sweep(id, is_terminal).await;
    assert_eq!(sweep["status"], "failed", "{sweep}");
    assert_eq!(sweep["counts"]["failed"], 1);
    assert_eq!(sweep["counts"]["succeeded"], 1);

    let all = runs(&server.client, &server.base, id).await;
    let failed = all.iter().find(|r| r["state"] == "failed").unwrap().clone();
    assert_eq!(failed["error"]["kind"], "runaway_density", "{failed}");
    assert!(failed["error"]["diagnostics"].is_object(), "failure keeps its diagnostics: {failed}");
    assert_eq!(failed["attempt"], 1, "deterministic failures are not retried on their own");

    // Retrying a succeeded run is refused; retry-failed re-queues exactly the failed one.
    let ok = all.iter().find(|r| r["state"] == "succeeded").unwrap();
    let (status, _) = server.post(&format!("/api/v1/runs/{}/retry", ok["id"]), &json!({})).await;
    assert_eq!(status, 409);
    let (status, retried) = server.post(&format!("/api/v1/sweeps/{id}/retry-failed"), &json!({})).await;
    assert_eq!(status, 200);
    assert_eq!(retried["requeued"], 1);

    let sweep = server.wait_sweep(id, |s| is_terminal(s) && s["counts"]["failed"] == 1).await;
    assert_eq!(sweep["counts"]["succeeded"], 1);
    let (_, again) = server.get(&format!("/api/v1/runs/{}", failed["id"])).await;
    assert_eq!(again["state"], "failed");
    assert_eq!(again["attempt"], 2, "ran a second time: {again}");
    assert_eq!(again["error"]["kind"], "runaway_density");
    server.service.shutdown().await;
}
