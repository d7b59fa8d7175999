//! Property-based fuzzing of `POST /api/v1/sweeps` in process (the router called with
//! `oneshot`, no sockets): sweep bodies built from valid pieces and absurd ones (NaN-like
//! magnitudes, 1e308, negative counts, aliasing axes, control characters), and raw byte
//! mutations of valid bodies (truncation, trailing bytes, inserted bytes). Whatever comes
//! in, the answer is never a 5xx, and a 4xx always carries the JSON error body.

use std::sync::{Arc, OnceLock};

use accrete_service::{router, storage, Config};
use axum::body::Body;
use axum::http::{Request, StatusCode};
use proptest::prelude::*;
use serde_json::{json, Value};
use tower::ServiceExt;

struct App {
    runtime: tokio::runtime::Runtime,
    router: axum::Router,
}

/// One in-memory database and router for all cases: grids are kept small by the limits so
/// that accepted bodies stay cheap to store.
fn app() -> &'static App {
    static APP: OnceLock<App> = OnceLock::new();
    APP.get_or_init(|| {
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
        let mut config = Config::from_args(["--workers", "0"]).unwrap();
        config.max_points = 20;
        config.max_particles_per_run = 5000;
        config.max_concurrent_requests = 1000;
        let store = runtime.block_on(storage::connect("sqlite::memory:")).expect("in-memory database");
        let router = router(&config, store, Arc::default(), Arc::default());
        App { runtime, router }
    })
}

fn post(body: Vec<u8>) -> (StatusCode, Value) {
    let app = app();
    let request =
        Request::post("/api/v1/sweeps").header("content-type", "application/json").body(Body::from(body)).unwrap();
    app.runtime.block_on(async {
        let response = app.router.clone().oneshot(request).await.unwrap();
        let status = response.status();
        let bytes = axum::body::to_bytes(response.into_body(), 1 << 20).await.unwrap();
        (status, serde_json::from_slice(&bytes).unwrap_or(Value::Null))
    })
}

/// Numbers from ordinary to absurd.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0..100.0f64,
        1 => Just(0.0),
        1 => Just(1e308),
        1 => Just(-1e308),
        1 => Just(1e103),
        1 => Just(1e-300),
        1 => Just(5e-324),
        1 => Just(1e9),
        1 => Just(9.0),
        1 => Just(4294967296.0),
        1 => any::<f64>().prop_filter("JSON numbers are finite", |x| x.is_finite()),
    ]
}

fn json_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        6 => number().prop_map(|x| json!(x)),
        1 => Just(Value::Null),
        1 => Just(json!("12")),
        1 => Just(json!(-1)),
        1 => Just(json!([1])),
        1 => Just(json!(u64::MAX)),
    ]
}

/// Mostly a plausible value `typical`, sometimes anything.
fn mostly(typical: Value) -> impl Strategy<Value = Value> {
    prop_oneof![9 => Just(typical), 1 => json_number()]
}

fn axis_name() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("v".to_string()),
        Just("b".to_string()),
        Just("sigma0".to_string()),
        Just("t0".to_string()),
        Just("particles".to_string()),
        Just("t_end".to_string()),
        Just("setup.relative_speed".to_string()),
        Just("setup.radii[0]".to_string()),
        Just("setup.radii.1".to_string()),
        Just("setup.radii[9]".to_string()),
        Just("numerics.courant".to_string()),
        Just("numerics.dt_max".to_string()),
        Just("resolution.spacing".to_string()),
        Just("resolution.jitter".to_string()),
        Just("material.bulk_modulus".to_string()),
        Just("numerics.mirror_symmetry".to_string()),
        Just("setup".to_string()),
        Just("x[".to_string()),
        Just("".to_string()),
        "[a-z_.\\[\\]0-9]{0,24}",
    ]
}

fn axis() -> impl Strategy<Value = Value> {
    let range = || {
        let count = prop_oneof![3 => (1u32..4).prop_map(|n| json!(n)), 1 => json_number()];
        (mostly(json!(0.5)), json_number(), count)
            .prop_map(|(start, stop, count)| json!({ "start": start, "stop": stop, "count": count }))
    };
    prop_oneof![
        3 => (axis_name(), prop::collection::vec(number(), 1..4)).prop_map(|(n, v)| json!({ "name": n, "values": v })),
        1 => (axis_name(), range()).prop_map(|(n, r)| json!({ "name": n, "linear": r })),
        1 => (axis_name(), range()).prop_map(|(n, r)| json!({ "name": n, "log": r })),
        1 => (axis_name(), json_number()).prop_map(|(n, v)| json!({ "name": n, "values": v })),
        6 => (prop::sample::select(vec!["v", "b", "sigma0", "t0", "particles"]), prop::collection::vec(1.0..40.0f64, 1..3))
            .prop_map(|(n, v)| json!({ "name": n, "values": v })),
    ]
}

/// The study preset as a full scenario with one numeric field replaced.
fn scenario() -> impl Strategy<Value = Value> {
    let base =
        serde_json::to_value(accrete_runner::presets::resolve("study-v20-b0", Some(300), Some(0.01)).unwrap()).unwrap();
    let fields: &[&[&str]] = &[
        &["t_end"],
        &["setup", "relative_speed"],
        &["setup", "impact_parameter"],
        &["setup", "radii"],
        &["resolution", "particles"],
        &["resolution", "spacing"],
        &["numerics", "courant"],
        &["numerics", "dt_max"],
        &["numerics", "dt_floor"],
        &["numerics", "max_particles"],
        &["material", "bulk_modulus"],
        &["material", "initial_density"],
    ];
    (0..fields.len(), json_number(), json_number()).prop_map(move |(k, a, b)| {
        let mut s = base.clone();
        let path = fields[k];
        let slot = path.iter().fold(&mut s, |node, key| &mut node[*key]);
        *slot = if path == ["setup", "radii"] { json!([a, b]) } else { a };
        s
    })
}

fn name() -> impl Strategy<Value = Value> {
    prop_oneof![
        12 => Just(json!("fuzz")),
        1 => "\\PC{0,250}".prop_map(Value::String),
        1 => Just(json!("\u{0}")),
        1 => Just(json!("é".repeat(200))),
        1 => Just(json!(42)),
    ]
}

fn base() -> impl Strategy<Value = Value> {
    prop_oneof![
        8 => (mostly(json!(300)), mostly(json!(0.01)))
            .prop_map(|(p, t)| json!({ "preset": "study-v20-b0", "particles": p, "t_end": t })),
        1 => Just(json!({ "preset": "study-v20-b0", "particles": 300, "t_end": 0.01 })),
        1 => Just(json!({ "preset": "no-such-preset" })),
        2 => scenario().prop_map(|s| json!({ "scenario": s })),
        1 => Just(json!({})),
    ]
}

fn sweep() -> impl Strategy<Value = Value> {
    let attempts = prop::option::weighted(0.2, mostly(json!(2)));
    (name(), base(), prop::collection::vec(axis(), 1..3), attempts).prop_map(|(name, base, axes, attempts)| {
        let mut body = json!({ "name": name, "base": base, "axes": axes });
        if let Some(a) = attempts {
            body["max_attempts"] = a;
        }
        body
    })
}

/// A body as bytes, possibly mutated the way a broken client or an attacker would.
fn bytes() -> impl Strategy<Value = Vec<u8>> {
    (sweep(), 0..12usize, any::<usize>(), prop::collection::vec(any::<u8>(), 0..8)).prop_map(
        |(body, mutation, at, junk)| {
            let mut b = body.to_string().into_bytes();
            let at = at % (b.len() + 1);
            match mutation {
                0 => b.truncate(at),
                1 => b.extend_from_slice(b"{}"),
                2 => b.extend_from_slice(&junk),
                3 => {
                    let tail = b.split_off(at);
                    b.extend_from_slice(&junk);
                    b.extend(tail);
                }
                _ => {}
            }
            b
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn no_sweep_body_gives_a_server_error(body in bytes()) {
        let (status, error) = post(body.clone());
        prop_assert!(!status.is_server_error(), "{status} for {:?}: {error}", String::from_utf8_lossy(&body));
        if status.is_client_error() {
            prop_assert!(error["error"].is_string() && error["message"].is_string(),
                "a 4xx carries the JSON error body: {status} {error} for {:?}", String::from_utf8_lossy(&body));
        }
    }
}

#[test]
fn the_issue_s_examples_are_client_errors() {
    let preset = |extra: Value| {
        let mut b = json!({ "name": "x", "base": { "preset": "study-v20-b0", "particles": 300, "t_end": 0.01 },
                            "axes": [{ "name": "v", "values": [10] }] });
        if let Value::Object(m) = extra {
            for (k, v) in m {
                b[k] = v;
            }
        }
        b
    };
    let mut trailing = preset(json!({})).to_string().into_bytes();
    trailing.extend_from_slice(b"{}");
    let (status, e) = post(trailing);
    assert_eq!(status, StatusCode::BAD_REQUEST, "{e}");
    assert_eq!(e["error"], "malformed_json");

    let (status, e) = post(preset(json!({ "max_attempts": 9.0 })).to_string().into_bytes());
    assert!(status.is_success(), "9.0 is a whole number: {status} {e}");
}
