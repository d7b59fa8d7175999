//! Load shedding with the pools held directly (no sockets, no timing): a full pool answers
//! 503 with `Retry-After` at once, `/healthz` is never shed, and the heavy routes have a
//! pool of their own, so a flood of outcome maps leaves writes and small reads served.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use tower::ServiceExt;

use crate::config::Config;

fn app() -> (axum::Router, super::AppState) {
    let mut config = Config::from_args(["--workers", "0"]).unwrap();
    config.max_concurrent_requests = 3;
    config.max_concurrent_heavy_requests = 2;
    let runtime = tokio::runtime::Handle::current();
    let store = tokio::task::block_in_place(|| runtime.block_on(crate::storage::connect("sqlite::memory:")))
        .expect("in-memory database");
    let state = super::AppState::new(&config, store, Arc::default(), Arc::default());
    (super::router(state.clone()), state)
}

async fn status(app: &axum::Router, method: &str, uri: &str, body: &str) -> (StatusCode, Option<String>) {
    let request = Request::builder()
        .method(method)
        .uri(uri)
        .header("content-type", "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    let response = app.clone().oneshot(request).await.unwrap();
    let retry = response.headers().get("retry-after").map(|v| v.to_str().unwrap().to_string());
    (response.status(), retry)
}

const SWEEP: &str = r#"{"name": "s", "base": {"preset": "study-v20-b0", "particles": 300, "t_end": 0.01},
    "axes": [{"name": "v", "values": [10]}]}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_pool_is_shed_at_once_but_healthz_answers() {
    let (app, state) = app();
    let held = state.requests.in_flight.clone().acquire_many_owned(3).await.unwrap();
    assert_eq!(status(&app, "GET", "/api/v1/sweeps", "").await, (StatusCode::SERVICE_UNAVAILABLE, Some("1".into())));
    assert_eq!(status(&app, "POST", "/api/v1/sweeps", SWEEP).await.0, StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(status(&app, "GET", "/healthz", "").await.0, StatusCode::OK, "liveness is never shed");
    drop(held);
    assert_eq!(status(&app, "GET", "/api/v1/sweeps", "").await.0, StatusCode::OK, "permits come back");
}

/// Issue 19, item 10: with every heavy slot taken (150 clients on a large map), writes
/// and small reads are still served; only further heavy reads are shed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_of_heavy_reads_leaves_writes_and_small_reads_served() {
    let (app, state) = app();
    assert_eq!(status(&app, "POST", "/api/v1/sweeps", SWEEP).await.0, StatusCode::CREATED);
    let held = state.requests.heavy.clone().acquire_many_owned(2).await.unwrap();
    for uri in ["/api/v1/sweeps/1/outcomes", "/api/v1/sweeps/1/outcomes.png", "/api/v1/runs/1/artifacts/final.vtu"] {
        assert_eq!(status(&app, "GET", uri, "").await.0, StatusCode::SERVICE_UNAVAILABLE, "{uri}");
    }
    for _ in 0..5 {
        assert_eq!(status(&app, "POST", "/api/v1/sweeps", SWEEP).await.0, StatusCode::CREATED);
        assert_eq!(status(&app, "GET", "/api/v1/sweeps/1", "").await.0, StatusCode::OK);
        assert_eq!(status(&app, "GET", "/api/v1/sweeps/1/runs", "").await.0, StatusCode::OK);
    }
    drop(held);
    assert_eq!(status(&app, "GET", "/api/v1/sweeps/1/outcomes", "").await.0, StatusCode::OK);
}
