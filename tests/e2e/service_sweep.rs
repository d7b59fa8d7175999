//! End to end: submit a small sweep to a real server, let the worker run every point
//! through the real kernel, and read results and outcome maps.

use crate::service_support::*;
use serde_json::{json, Value};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn small_sweep_runs_every_point_and_maps_outcomes() {
    let server = TestServer::start().await;
    let body = tiny_sweep(
        "v-b map",
        0.01,
        json!([{ "name": "v", "values": [10, 20] }, { "name": "b", "linear": { "start": 0, "stop": 0.5, "count": 2 } }]),
    );
    let (status, created) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201, "{created}");
    assert_eq!(created["runs"], 4);
    let id = created["id"].as_i64().unwrap();

    let sweep = server.wait_sweep(id, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    assert_eq!(sweep["counts"]["succeeded"], 4);
    assert_eq!(sweep["progress"], 1.0);
    assert_eq!(sweep["axes"], json!([{ "name": "v", "values": [10.0, 20.0] }, { "name": "b", "values": [0.0, 0.5] }]));
    assert_eq!(sweep["base"]["resolution"]["particles"], 300);

    // Every point has a result computed by its own single attempt.
    let all = runs(&server.client, &server.base, id).await;
    assert_eq!(all.len(), 4);
    let mut seen = Vec::new();
    for run in &all {
        assert_eq!(run["state"], "succeeded", "{run}");
        assert_eq!(run["attempt"], 1);
        let result = &run["result"];
        assert!(
            ["sticking", "at_rest_without_sticking", "bouncing", "fragmentation", "unresolved"]
                .contains(&result["class"].as_str().unwrap()),
            "{result}"
        );
        assert!(result["q"].as_f64().unwrap().is_finite());
        assert!(result["fragment_count"].as_i64().unwrap() >= 1);
        let f = result["largest_remnant_mass_fraction"].as_f64().unwrap();
        assert!(f > 0.0 && f <= 1.0 + 1e-12);
        assert!(result["largest_remnant_density"].as_f64().unwrap() > 0.0);
        assert_eq!(result["computed_by"]["run_id"], run["id"]);
        seen.push((run["params"]["v"].as_f64().unwrap(), run["params"]["b"].as_f64().unwrap()));
    }
    seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(seen, [(10.0, 0.0), (10.0, 0.5), (20.0, 0.0), (20.0, 0.5)]);

    // The run document carries the full result and the scenario it ran.
    let run_id = all[0]["id"].as_i64().unwrap();
    let (status, run) = server.get(&format!("/api/v1/runs/{run_id}")).await;
    assert_eq!(status, 200);
    assert!(run["result"]["outcome"]["evidence"].is_object(), "{run}");
    assert!(run["result"]["diagnostics"]["steps"].as_u64().unwrap() > 0);
    assert_eq!(run["scenario"]["setup"]["relative_speed"], run["params"]["v"]);

    // The outcome map: x = v, y = b, one cell per grid point, values as in the runs.
    let (status, map) = server.get(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b")).await;
    assert_eq!(status, 200, "{map}");
    assert_eq!(map["x"]["name"], "v");
    assert_eq!(map["y"]["name"], "b");
    let cells = map["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    let mut indices: Vec<(i64, i64)> =
        cells.iter().map(|c| (c["ix"].as_i64().unwrap(), c["iy"].as_i64().unwrap())).collect();
    indices.sort();
    assert_eq!(indices, [(0, 0), (0, 1), (1, 0), (1, 1)]);
    for cell in cells {
        let run = all.iter().find(|r| r["id"] == cell["run_id"]).unwrap();
        assert_eq!(cell["class"], run["result"]["class"]);
        assert_eq!(cell["q"], run["result"]["q"]);
        assert_eq!(cell["fragment_count"], run["result"]["fragment_count"]);
        assert_eq!(cell["largest_remnant_density"], run["result"]["largest_remnant_density"]);
        assert_eq!(cell["params"], run["params"]);
        // Sub-label and settledness as the run's own result.json says.
        let (_, doc) = server.get(&format!("/api/v1/runs/{}", cell["run_id"])).await;
        let outcome = &doc["result"]["outcome"];
        assert_eq!(cell["sub_label"], outcome["sub_label"], "{cell}");
        assert!(cell["settled"].is_boolean(), "{cell}");
        assert_eq!(cell["settled"], outcome["settled"], "{cell}");
    }

    // The same map as CSV, by Accept header and by query parameter.
    let csv = server
        .client
        .get(server.url(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b")))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert!(csv.headers()["content-type"].to_str().unwrap().starts_with("text/csv"));
    let text = csv.text().await.unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "v,b,run_id,state,class,sub_label,settled,q,fragment_count,largest_remnant_mass_fraction,largest_remnant_density,level"
    );
    assert!(lines[1..].iter().all(|l| l.split(',').nth(6).is_some_and(|s| s == "true" || s == "false")), "{text}");
    assert_eq!(lines.len(), 5);
    let by_query = server
        .client
        .get(server.url(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b&format=csv")))
        .send()
        .await
        .unwrap();
    assert_eq!(by_query.text().await.unwrap(), text);

    // A 1-D slice fixes the other axis.
    let (_, slice) = server.get(&format!("/api/v1/sweeps/{id}/outcomes?x=v&b=0.5")).await;
    assert_eq!(slice["fixed"], json!({ "b": 0.5 }));
    assert_eq!(slice["cells"].as_array().unwrap().len(), 2);
    let (status, bad) = server.get(&format!("/api/v1/sweeps/{id}/outcomes?x=v&b=0.3")).await;
    assert_eq!(status, 422);
    assert_eq!(bad["field"], "b");
    let (status, bad) = server.get(&format!("/api/v1/sweeps/{id}/outcomes?x=sigma0")).await;
    assert_eq!(status, 422);
    assert_eq!(bad["field"], "x");

    // Identical scenarios are computed once: a resubmission reuses all four results.
    let (status, again) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201);
    assert_eq!(again["reused"], 4);
    let again_id = again["id"].as_i64().unwrap();
    let (_, second) = server.get(&format!("/api/v1/sweeps/{again_id}")).await;
    assert_eq!(second["status"], "succeeded");
    let reruns = runs(&server.client, &server.base, again_id).await;
    assert!(reruns.iter().all(|r| r["reused"] == true && r["attempt"] == 0));

    // Metrics count each computed result once.
    let metrics = server.client.get(server.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains("accrete_runs{state=\"succeeded\"} 8\n"), "{metrics}");
    assert!(metrics.contains("accrete_run_duration_seconds_count 4\n"), "{metrics}");
    assert!(metrics.contains("accrete_queue_depth 0\n"));

    let (_, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(list["sweeps"].as_array().unwrap().len(), 2);
    server.service.shutdown().await;
}

/// Every operation in `api/openapi.json` is served by the router (a request to it is not
/// answered by the router's "no route" or "method not allowed" fallbacks), and the served
/// document is the file.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn openapi_matches_the_router_and_docs_are_served() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let spec: Value = serde_json::from_str(include_str!("../../api/openapi.json")).expect("openapi.json parses");
    let (status, served) = server.get("/api/openapi.json").await;
    assert_eq!(status, 200);
    assert_eq!(served, spec, "api/openapi.json is the served (generated) document: regenerate it");
    let paths = spec["paths"].as_object().expect("paths");
    assert!(paths.len() >= 13, "every route is described");
    for (path, ops) in paths {
        let concrete = path.replace("{id}", "999999");
        for method in ops.as_object().unwrap().keys() {
            let m = reqwest::Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
            let r = server.client.request(m, server.url(&concrete)).json(&json!({})).send().await.unwrap();
            let status = r.status().as_u16();
            let body: Value = r.json().await.unwrap_or(Value::Null);
            assert_ne!(body["error"], "no_route", "{method} {path} is in the spec but not routed");
            assert_ne!(status, 405, "{method} {path} is in the spec but not routed");
        }
    }
    let page = server.client.get(server.url("/docs")).send().await.unwrap().text().await.unwrap();
    assert!(page.contains("/api/openapi.json"));
    assert!(!page.contains("http://") && !page.contains("https://"), "the docs page loads nothing from elsewhere");
    let (status, missing) = server.get("/api/v1/nothing-here").await;
    assert_eq!(status, 404);
    assert_eq!(missing["error"], "no_route");
    server.service.shutdown().await;
}
