//! Bad requests are refused with a 4xx naming the field and store nothing; mutating
//! endpoints need the token when one is configured; submissions are idempotent by key.

use crate::service_support::*;
use serde_json::{json, Value};

/// A full scenario (the preset, resolved), to break one field of.
fn full_scenario() -> Value {
    let s = accrete_runner::presets::resolve("study-v20-b0", Some(300), Some(0.01)).unwrap();
    serde_json::to_value(s).unwrap()
}

async fn post_raw(server: &TestServer, body: &str) -> (u16, Value) {
    let r = server
        .client
        .post(server.url("/api/v1/sweeps"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap_or(Value::Null))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invalid_bodies_name_the_field_and_store_nothing() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.max_points = 100;
        c.max_particles_per_run = 5000;
    })
    .await;
    let v_axis = json!([{ "name": "v", "values": [10, 20] }]);
    let mut negative_radius = full_scenario();
    negative_radius["setup"]["radii"][0] = json!(-1.0);
    let mut unknown_nested = full_scenario();
    unknown_nested["setup"]["colour"] = json!("blue");
    let many: Vec<f64> = (0..11).map(f64::from).collect();

    // (body, expected field, a word the message must contain)
    let cases: Vec<(String, &str, &str)> = vec![
        (
            json!({ "name": "x", "base": { "preset": "study-v20-b0" }, "axes": v_axis, "colour": 1 }).to_string(),
            "",
            "colour",
        ),
        (
            json!({ "name": "x", "base": { "scenario": unknown_nested }, "axes": v_axis }).to_string(),
            "base.scenario.setup",
            "colour",
        ),
        (
            r#"{"name":"x","base":{"preset":"study-v20-b0","particles":300},"axes":[{"name":"v","values":[10,NaN]}]}"#
                .to_string(),
            "axes[0].values[1]",
            "",
        ),
        (
            json!({ "name": "x", "base": { "scenario": negative_radius }, "axes": v_axis }).to_string(),
            "base.scenario.setup.radii[0]",
            "> 0",
        ),
        (tiny_sweep("x", 0.01, json!([{ "name": "v", "values": [] }])).to_string(), "axes[0].values", "empty"),
        (
            tiny_sweep("x", 0.01, json!([{ "name": "v", "values": many }, { "name": "b", "values": many }]))
                .to_string(),
            "axes",
            "limit",
        ),
        (tiny_sweep("x", 0.01, json!([])).to_string(), "axes", "at least one"),
        (
            tiny_sweep(
                "x",
                0.01,
                json!([{ "name": "v", "values": [1], "log": { "start": 1, "stop": 2, "count": 2 } }]),
            )
            .to_string(),
            "axes[0]",
            "exactly one",
        ),
        (
            tiny_sweep("x", 0.01, json!([{ "name": "v", "log": { "start": 0, "stop": 2, "count": 2 } }])).to_string(),
            "axes[0].log.start",
            "> 0",
        ),
        (tiny_sweep("x", 0.01, json!([{ "name": "v", "values": [10, 10] }])).to_string(), "axes[0].values[1]", "twice"),
        (
            tiny_sweep("x", 0.01, json!([{ "name": "no.such.field", "values": [1] }])).to_string(),
            "axes[0].name",
            "no such field",
        ),
        (
            tiny_sweep("x", 0.01, json!([{ "name": "v", "values": [10, -5] }])).to_string(),
            "axes[0].values[1]",
            "relative_speed",
        ),
        (tiny_sweep("x", -1.0, v_axis.clone()).to_string(), "base.t_end", "> 0"),
        (tiny_sweep(" ", 0.01, v_axis.clone()).to_string(), "name", "characters"),
        (
            json!({ "name": "x", "base": { "preset": "nope" }, "axes": v_axis }).to_string(),
            "base.preset",
            "unknown preset",
        ),
        (
            json!({ "name": "x", "base": { "preset": "study-v20-b0", "particles": 100000 }, "axes": v_axis })
                .to_string(),
            "base.particles",
            "limit",
        ),
        (json!({ "name": "x", "base": {}, "axes": v_axis }).to_string(), "base", "preset"),
        (
            json!({ "name": "x", "base": { "preset": "study-v20-b0" }, "axes": v_axis, "max_attempts": 0 }).to_string(),
            "max_attempts",
            "1 to",
        ),
        ("{\"name\": \"x\", ".to_string(), "", "malformed"),
        (
            json!({ "name": "x", "base": { "preset": "study-v20-b0", "profile": "fast" }, "axes": v_axis }).to_string(),
            "base.profile",
            "screening",
        ),
        (
            json!({ "name": "x", "base": { "preset": "study-v20-b0",
                    "stop": { "when": "settled", "window_fraction": 0.9 } }, "axes": v_axis })
            .to_string(),
            "base.stop.window_fraction",
            "(0, 0.5]",
        ),
    ];
    for (body, field, word) in &cases {
        let (status, err) = post_raw(&server, body).await;
        assert!((400..500).contains(&status), "{body} gave {status}: {err}");
        let message = err["message"].as_str().unwrap_or_default();
        if !field.is_empty() {
            assert_eq!(err["field"], *field, "{body}: {err}");
            assert!(message.contains(field), "the message names the field: {err}");
        }
        assert!(message.contains(word), "{body}: message {message:?} should mention {word:?}");
    }

    let (_, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(list["sweeps"], json!([]), "nothing was stored");
    let metrics = server.client.get(server.url("/metrics")).send().await.unwrap().text().await.unwrap();
    for state in ["pending", "running", "succeeded", "failed", "cancelled"] {
        assert!(metrics.contains(&format!("accrete_runs{{state=\"{state}\"}} 0\n")), "{metrics}");
    }
    let (status, err) = server.get("/api/v1/sweeps/12345").await;
    assert_eq!((status, err["error"].as_str()), (404, Some("not_found")));
    let (status, _) = server.get("/api/v1/sweeps/abc/runs").await;
    assert_eq!(status, 404);
    server.service.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn token_guards_mutations_and_idempotency_key_returns_the_same_sweep() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.token = Some("s3cret".into());
    })
    .await;
    let body = tiny_sweep("auth", 0.01, json!([{ "name": "v", "values": [10, 20] }]));
    let url = server.url("/api/v1/sweeps");

    let r = server.client.post(&url).json(&body).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 401);
    assert_eq!(r.headers()["www-authenticate"], "Bearer");
    let r = server.client.post(&url).bearer_auth("wrong").json(&body).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 401);
    // Reads stay open.
    let (status, _) = server.get("/api/v1/sweeps").await;
    assert_eq!(status, 200);
    let (_, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(list["sweeps"], json!([]), "refused requests stored nothing");

    let submit = |key: &'static str, body: Value| {
        let req = server.client.post(&url).bearer_auth("s3cret").header("Idempotency-Key", key).json(&body);
        async move {
            let r = req.send().await.unwrap();
            let status = r.status().as_u16();
            (status, r.json::<Value>().await.unwrap())
        }
    };
    let (status, first) = submit("key-1", body.clone()).await;
    assert_eq!(status, 201, "{first}");
    let (status, replay) = submit("key-1", body.clone()).await;
    assert_eq!(status, 200, "{replay}");
    assert_eq!(replay["id"], first["id"]);
    assert_eq!(replay["replayed"], true);
    assert_eq!(replay["runs"], 2);
    let mut other = body.clone();
    other["name"] = json!("something else");
    let (status, conflict) = submit("key-1", other).await;
    assert_eq!(status, 409, "{conflict}");
    assert_eq!(conflict["field"], "Idempotency-Key");
    let (_, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(list["sweeps"].as_array().unwrap().len(), 1, "one sweep for one key");

    let id = first["id"].as_i64().unwrap();
    let cancel = server.url(&format!("/api/v1/sweeps/{id}/cancel"));
    assert_eq!(server.client.post(&cancel).send().await.unwrap().status().as_u16(), 401);
    let r = server.client.post(&cancel).bearer_auth("s3cret").send().await.unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let (_, sweep) = server.get(&format!("/api/v1/sweeps/{id}")).await;
    assert_eq!(sweep["status"], "cancelled");
    assert_eq!(sweep["counts"]["cancelled"], 2);
    server.service.shutdown().await;
}

/// `base.profile` and `base.stop` reach every run's scenario (so its hash): the sweep's
/// base shows them and a screening sweep's run differs in hash from the full one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn profile_and_stop_rule_reach_every_run() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let axes = json!([{ "name": "v", "values": [10, 20] }]);
    let mut screening = tiny_sweep("screening", 0.01, axes.clone());
    screening["base"]["profile"] = json!("screening");
    let (status, created) = server.post("/api/v1/sweeps", &screening).await;
    assert_eq!(status, 201, "{created}");
    let (_, sweep) = server.get(&format!("/api/v1/sweeps/{}", created["id"])).await;
    let base = &sweep["base"];
    assert_eq!(base["numerics"]["courant"], 0.6, "{base}");
    assert_eq!(base["numerics"]["symmetry"], "auto");
    assert_eq!(base["stop"]["when"], "settled");
    let mut stopping = tiny_sweep("stopping", 0.01, axes.clone());
    stopping["base"]["stop"] = json!({ "when": "settled", "min_fraction": 0.5 });
    let (_, created_stop) = server.post("/api/v1/sweeps", &stopping).await;
    let (_, sweep) = server.get(&format!("/api/v1/sweeps/{}", created_stop["id"])).await;
    assert_eq!(sweep["base"]["stop"]["min_fraction"], 0.5);
    assert_eq!(sweep["base"]["numerics"]["courant"], 0.3, "a stop rule alone keeps the numerics");
    let (_, full) = server.post("/api/v1/sweeps", &tiny_sweep("full", 0.01, axes)).await;
    let hashes = |id: &Value| {
        let id = id.clone();
        let server = &server;
        async move {
            let (_, runs) = server.get(&format!("/api/v1/sweeps/{id}/runs")).await;
            runs["runs"].as_array().unwrap().iter().map(|r| r["scenario_hash"].clone()).collect::<Vec<_>>()
        }
    };
    let (a, b) = (hashes(&created["id"]).await, hashes(&full["id"]).await);
    assert_eq!(a.len(), 2);
    assert!(a.iter().all(|h| !b.contains(h)), "screening runs are other runs than full ones: {a:?} {b:?}");
    server.service.shutdown().await;
}
