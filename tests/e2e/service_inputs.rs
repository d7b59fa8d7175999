//! Issue 19, the inputs that made runs that can never finish or mean nothing: v = 0
//! (item 1), values outside any physical range (item 11), runs of unbounded work (item
//! 12), and messages in words (the Rough list).

use crate::service_support::*;
use accrete_service::storage::{now_millis, Created, NewRun, NewSweep};
use serde_json::{json, Value};

fn full_scenario() -> Value {
    serde_json::to_value(accrete_runner::presets::resolve("study-v20-b0", Some(300), Some(0.01)).unwrap()).unwrap()
}

fn with_scenario(edit: impl Fn(&mut Value)) -> Value {
    let mut s = full_scenario();
    edit(&mut s);
    json!({ "name": "x", "base": { "scenario": s }, "axes": [{ "name": "b", "values": [0] }] })
}

/// Item 1: v = 0 is refused naming the field; and a stored run whose result cannot be
/// stored (such a scenario, from before this check) fails at once with the real reason,
/// after one attempt, instead of holding its lease and failing as `lease_expired`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_whose_result_is_undefined_fails_at_once_with_the_reason() {
    let server = TestServer::start().await;
    let (status, err) =
        server.post("/api/v1/sweeps", &tiny_sweep("v0", 0.01, json!([{"name": "v", "values": [0]}]))).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("axes[0].values[0]")), "{err}");
    assert!(err["message"].as_str().unwrap().contains("Q"), "{err}");

    let mut scenario = full_scenario();
    scenario["setup"]["relative_speed"] = json!(0.0);
    let sweep = NewSweep {
        name: "stored before the check".into(),
        request_json: "{}".into(),
        base_json: scenario.to_string(),
        axes_json: r#"[{"name":"v","values":[0]}]"#.into(),
        idempotency_key: None,
        request_hash: "h".into(),
        max_attempts: 3,
        created_at: now_millis(),
        runs: vec![NewRun {
            point_index: 0,
            params_json: r#"{"v":0}"#.into(),
            scenario_json: scenario.to_string(),
            scenario_hash: "v-zero".into(),
            level: 0,
            point_key: None,
        }],
        refine_json: None,
    };
    let Created::New { sweep_id, .. } = server.service.store().create_sweep(sweep).await.unwrap() else { panic!() };
    server.wait_sweep(sweep_id, is_terminal).await;
    let run = &runs(&server.client, &server.base, sweep_id).await[0];
    assert_eq!(run["state"], "failed", "{run}");
    assert_eq!(run["error"]["kind"], "invalid_result", "{run}");
    assert_eq!(run["attempt"], 1, "not retried: {run}");
    let message = run["error"]["message"].as_str().unwrap();
    assert!(message.contains("q is NaN"), "{message}");
    server.service.shutdown().await;
}

/// Item 11: every numeric field has a physical range, checked at submission with the
/// field named; every body needs enough particles.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn values_outside_their_physical_range_are_422_naming_the_field() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let cases: Vec<(Value, &str, &str)> = vec![
        (with_scenario(|s| s["setup"]["radii"][0] = json!(1e-103)), "base.scenario.setup.radii[0]", "between"),
        (with_scenario(|s| s["setup"]["radii"][0] = json!(0.05)), "base.scenario.setup.radii[0]", "particles"),
        (
            with_scenario(|s| s["numerics"]["artificial_viscosity"]["alpha"] = json!(1e300)),
            "base.scenario.numerics.artificial_viscosity.alpha",
            "1e300",
        ),
        (with_scenario(|s| s["numerics"]["dt_max"] = json!(1e300)), "base.scenario.numerics.dt_max", "between"),
        (
            with_scenario(|s| s["numerics"]["acceleration_factor"] = json!(1e300)),
            "base.scenario.numerics.acceleration_factor",
            "between",
        ),
        (
            with_scenario(|s| s["numerics"]["rate_factor"] = json!(1e300)),
            "base.scenario.numerics.rate_factor",
            "between",
        ),
        (
            with_scenario(|s| s["numerics"]["density_runaway_factor"] = json!(1e300)),
            "base.scenario.numerics.density_runaway_factor",
            "between",
        ),
        (
            tiny_sweep("x", 0.01, json!([{"name": "setup.radii[0]", "values": [1e-300]}])),
            "axes[0].values[0]",
            "between",
        ),
    ];
    for (body, field, words) in cases {
        let (status, err) = server.post("/api/v1/sweeps", &body).await;
        assert_eq!((status, err["field"].as_str()), (422, Some(field)), "{err}");
        let message = err["message"].as_str().unwrap();
        assert!(message.contains(words), "{message}");
        assert!(!message.contains("NaN"), "{message}");
    }
    server.service.shutdown().await;
}

/// Item 12: a run's estimated work (particles × steps) is bounded, and the bound is a
/// setting.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_work_of_one_run_is_bounded() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let long = json!({ "name": "long", "base": { "preset": "study-v20-b0", "particles": 200, "t_end": 1000 },
                       "axes": [{ "name": "v", "values": [10] }] });
    let (status, err) = server.post("/api/v1/sweeps", &long).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("base.t_end")), "{err}");
    assert!(err["message"].as_str().unwrap().contains("particle-steps"), "{err}");
    server.service.shutdown().await;

    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.max_particle_steps_per_run = 1000;
    })
    .await;
    let (status, err) =
        server.post("/api/v1/sweeps", &tiny_sweep("x", 0.01, json!([{"name": "v", "values": [10]}]))).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("base.t_end")), "the limit is configurable: {err}");
    server.service.shutdown().await;
}

/// Rough: messages name the field and the problem in words, with no parser positions,
/// and numbers in a readable form.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn messages_are_in_words() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let mut body = tiny_sweep("x", 0.01, json!([{"name": "v", "values": [10]}]));
    body["base"]["t_end"] = Value::Null;
    body["axes"][0]["values"][0] = Value::Null;
    let (status, err) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("axes[0].values[0]")), "{err}");
    let message = err["message"].as_str().unwrap();
    assert!(!message.contains("line 1") && !message.contains("f64"), "{message}");
    assert!(message.contains("must be a number"), "{message}");

    let (status, err) =
        server.post("/api/v1/sweeps", &tiny_sweep("x", 1e308, json!([{"name": "v", "values": [10]}]))).await;
    assert_eq!(status, 422);
    let message = err["message"].as_str().unwrap();
    assert!(message.contains("1e308") && !message.contains("00000000"), "{message}");
    server.service.shutdown().await;
}
