//! Adaptive refinement end to end, through the HTTP API with the real kernel at low
//! resolution: a v × b sweep whose refinement adds the points of the next level, marked
//! with their level, served in the outcome map (JSON with boundaries, CSV, PNG); the
//! request is validated field by field; and the same sweep submitted again refines to the
//! very same points from the stored results (determinism). On SQLite and PostgreSQL.

use crate::service_support::pg::ScratchDb;
use crate::service_support::*;
use serde_json::{json, Value};

/// 2 × 2 grid; refinement over both axes (v in log scale) with room for exactly one level.
fn refined_sweep(name: &str) -> Value {
    json!({
        "name": name,
        "base": { "preset": "study-v20-b0", "particles": 100, "t_end": 0.01 },
        "axes": [{ "name": "v", "values": [10, 40] }, { "name": "b", "values": [0, 0.8] }],
        "refine": { "axes": ["v", "b"], "budget": 5, "max_depth": 3, "scale": { "v": "log" } },
    })
}

fn finished(sweep: &Value) -> bool {
    sweep["status"] == "succeeded" || sweep["status"] == "failed"
}

/// Submit, wait for refinement to finish, and check the points, the map and the figure.
/// Returns the runs' (params, level) in order.
async fn check_refined_sweep(server: &TestServer) -> Vec<(Value, i64)> {
    let (status, created) = server.post("/api/v1/sweeps", &refined_sweep("refined v-b")).await;
    assert_eq!(status, 201, "{created}");
    assert_eq!(created["runs"], 4, "the initial grid is stored first: {created}");
    let id = created["id"].as_i64().unwrap();
    let sweep = server.wait_sweep(id, finished).await;
    assert_eq!(sweep["runs"], 9, "4 grid points + the 5 of level 1: {sweep}");

    let all = runs(&server.client, &server.base, id).await;
    let points: Vec<(Value, i64)> = all.iter().map(|r| (r["params"].clone(), r["level"].as_i64().unwrap())).collect();
    assert_eq!(points.iter().filter(|p| p.1 == 0).count(), 4);
    assert_eq!(points.iter().filter(|p| p.1 == 1).count(), 5);
    // Level 1 bisects v in its logarithm (√(10·40) = 20) and b linearly.
    let v_mid = points.iter().filter(|p| p.1 == 1).filter_map(|p| p.0["v"].as_f64()).fold(0.0f64, f64::max);
    assert!(points.iter().any(|p| (p.0["v"].as_f64().unwrap() - 20.0).abs() < 1e-9 && p.0["b"] == 0.4), "{points:?}");
    assert!(v_mid <= 40.0);
    let mut keys: Vec<String> = points.iter().map(|p| p.0.to_string()).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 9, "no point twice");

    let (status, map) = server.get(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b")).await;
    assert_eq!(status, 200, "{map}");
    assert_eq!(map["x"]["values"].as_array().unwrap().len(), 3, "v drawn at level 1: {map}");
    assert_eq!(map["refine"]["added"], 5);
    assert_eq!(map["refine"]["finished"], true);
    assert_eq!(map["cells"].as_array().unwrap().len(), 9);
    assert!(map["cells"].as_array().unwrap().iter().all(|c| c["ix"].is_u64() && c["iy"].is_u64()));
    assert!(map["boundaries"].is_array(), "{map}");
    for b in map["boundaries"].as_array().unwrap() {
        assert_ne!(b["classes"][0], b["classes"][1], "{b}");
    }
    let csv = server.client.get(server.url(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b&format=csv"))).send().await;
    let text = csv.unwrap().text().await.unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].ends_with(",level"), "{text}");
    assert_eq!(lines.len(), 10, "one line per point: {text}");
    assert_eq!(lines[1..].iter().filter(|l| l.ends_with(",1")).count(), 5, "{text}");
    let png = server.client.get(server.url(&format!("/api/v1/sweeps/{id}/outcomes.png?x=v&y=b"))).send().await.unwrap();
    assert_eq!(png.status().as_u16(), 200);
    assert!(png.bytes().await.unwrap().starts_with(b"\x89PNG"));

    // The same sweep again: every result is stored, so refinement runs at once, from the
    // stored results, to the same points in the same order.
    let (status, again) = server.post("/api/v1/sweeps", &refined_sweep("refined v-b")).await;
    assert_eq!(status, 201, "{again}");
    let second = again["id"].as_i64().unwrap();
    server.wait_sweep(second, finished).await;
    let replay: Vec<(Value, i64)> = runs(&server.client, &server.base, second)
        .await
        .iter()
        .map(|r| {
            assert_eq!(r["reused"], true, "{r}");
            (r["params"].clone(), r["level"].as_i64().unwrap())
        })
        .collect();
    assert_eq!(replay, points, "same results, same refinement");
    points
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refined_sweep_adds_points_level_by_level_on_sqlite() {
    let server = TestServer::start().await;
    check_refined_sweep(&server).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refined_sweep_adds_points_level_by_level_on_postgres() {
    let db = ScratchDb::new("refine");
    let url = db.url.clone();
    let dir = tempfile::tempdir().expect("temp dir");
    let mut config = test_config(dir.path());
    config.work.database_url = url.clone();
    let service = accrete_service::Service::start(config)
        .await
        .unwrap_or_else(|e| panic!("accrete serve on PostgreSQL ({url}) did not start: {e}; is the local server up?"));
    let server =
        TestServer { base: format!("http://{}", service.addr()), service, client: reqwest::Client::new(), dir };
    check_refined_sweep(&server).await;
}

#[tokio::test]
async fn refinement_requests_are_validated_field_by_field() {
    let server = TestServer::start_with(|c| c.max_points = 10).await;
    let with = |refine: Value| {
        let mut body = refined_sweep("bad");
        body["refine"] = refine;
        body
    };
    let cases = [
        (json!({ "axes": ["v", "sigma0"], "budget": 5, "max_depth": 2 }), "refine.axes[1]"),
        (json!({ "axes": ["v"], "budget": 5, "max_depth": 2 }), "refine.axes"),
        (json!({ "axes": ["v", "v"], "budget": 5, "max_depth": 2 }), "refine.axes[1]"),
        (json!({ "axes": ["v", "b"], "budget": 7, "max_depth": 2 }), "refine.budget"),
        (json!({ "axes": ["v", "b"], "budget": 0, "max_depth": 2 }), "refine.budget"),
        (json!({ "axes": ["v", "b"], "budget": 5, "max_depth": 0 }), "refine.max_depth"),
        (json!({ "axes": ["v", "b"], "budget": 5, "max_depth": 2, "scale": { "b": "log" } }), "refine.scale.b"),
        (json!({ "axes": ["v", "b"], "budget": 5, "max_depth": 2, "scale": { "t0": "log" } }), "refine.scale.t0"),
        (json!({ "axes": ["v", "b"], "budget": 5, "max_depth": 2, "scale": { "v": "cubic" } }), "refine.scale.v"),
        (json!({ "axes": ["v", "b"], "budget": 5, "max_depth": 2, "depth": 2 }), "refine.depth"),
    ];
    for (refine, field) in cases {
        let (status, e) = server.post("/api/v1/sweeps", &with(refine.clone())).await;
        assert_eq!(status, 422, "{refine}: {e}");
        assert_eq!(e["field"], field, "{refine}: {e}");
    }
    // At the limit: 4 grid points + 6 = 10 is allowed.
    let (status, ok) =
        server.post("/api/v1/sweeps", &with(json!({ "axes": ["v", "b"], "budget": 6, "max_depth": 2 }))).await;
    assert_eq!(status, 201, "{ok}");
}
