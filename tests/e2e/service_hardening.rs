//! The findings of the fuzzing and new-user passes (issue 11), each checked the way a
//! client meets it: on a real server on a loopback port.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use crate::service_support::*;
use serde_json::{json, Value};

async fn post_with(server: &TestServer, path: &str, headers: &[(&str, &str)], body: &str) -> (u16, Value) {
    let mut request = server.client.post(server.url(path)).body(body.to_string());
    for (k, v) in headers {
        request = request.header(*k, *v);
    }
    let r = request.send().await.unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap_or(Value::Null))
}

fn json_header() -> (&'static str, &'static str) {
    ("content-type", "application/json")
}

/// Item 2: values that overflow or make an estimate NaN are refused naming the field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn absurd_physical_values_are_422_naming_the_field() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let scenario = |edit: &dyn Fn(&mut Value)| {
        let mut s =
            serde_json::to_value(accrete_runner::presets::resolve("study-v20-b0", Some(300), Some(0.01)).unwrap())
                .unwrap();
        edit(&mut s);
        s
    };
    let one_axis = json!([{ "name": "b", "values": [0.0] }]);
    let cases: Vec<(Value, &str)> = vec![
        // The case: inf / inf = NaN particles slipped past `NaN > limit`.
        (
            json!({ "name": "x", "base": { "preset": "study-v20-b0" },
                    "axes": [{ "name": "setup.radii[0]", "values": [1e103] },
                             { "name": "setup.radii[1]", "values": [1e103] },
                             { "name": "particles", "values": [1e9] }] }),
            "axes[0].values[0]",
        ),
        (tiny_sweep("x", 1e308, one_axis.clone()), "base.t_end"),
        (tiny_sweep("x", 0.01, json!([{ "name": "v", "values": [10, 1e103] }])), "axes[0].values[1]"),
        (tiny_sweep("x", 0.01, json!([{ "name": "numerics.courant", "values": [1e-300] }])), "axes[0].values[0]"),
        (
            json!({ "name": "x", "base": { "scenario": scenario(&|s| s["resolution"]["spacing"] = json!(1e103)) },
                    "axes": one_axis }),
            "base.scenario.resolution.spacing",
        ),
        (
            json!({ "name": "x", "base": { "scenario": scenario(&|s| s["numerics"]["courant"] = json!(1e-300)) },
                    "axes": one_axis }),
            "base.scenario.numerics.courant",
        ),
    ];
    for (body, field) in cases {
        let (status, err) = server.post("/api/v1/sweeps", &body).await;
        assert_eq!(status, 422, "{body} gave {status}: {err}");
        assert_eq!(err["field"], field, "{body}: {err}");
    }
    let (_, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(list["sweeps"], json!([]), "nothing stored");
    server.service.shutdown().await;
}

/// Items 4, 5 and 6: content type, foreign origins, trailing bytes, aliasing axes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn browser_posts_trailing_bytes_and_aliasing_axes_are_refused() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.allowed_origins = vec!["https://dashboard.example".into()];
    })
    .await;
    let body = tiny_sweep("csrf", 0.01, json!([{ "name": "v", "values": [10] }])).to_string();

    let (status, err) = post_with(&server, "/api/v1/sweeps", &[("content-type", "text/plain")], &body).await;
    assert_eq!((status, err["error"].as_str()), (415, Some("unsupported_media_type")), "{err}");
    let (status, err) = post_with(&server, "/api/v1/sweeps", &[], &body).await;
    assert_eq!(status, 415, "no content type: {err}");
    let foreign = [json_header(), ("origin", "https://evil.example")];
    let (status, err) = post_with(&server, "/api/v1/sweeps", &foreign, &body).await;
    assert_eq!((status, err["field"].as_str()), (403, Some("Origin")), "{err}");
    let host = server.base.trim_start_matches("http://").to_string();
    let own = format!("http://{host}");
    let (status, created) =
        post_with(&server, "/api/v1/sweeps", &[json_header(), ("origin", own.as_str())], &body).await;
    assert_eq!(status, 201, "same origin: {created}");
    let allowed = [json_header(), ("origin", "https://dashboard.example")];
    let (status, replay) = post_with(&server, "/api/v1/sweeps", &allowed, &body).await;
    assert_eq!(status, 201, "configured origin: {replay}");
    let id = created["id"].as_i64().unwrap();
    let (status, err) =
        post_with(&server, &format!("/api/v1/sweeps/{id}/cancel"), &[("origin", "https://evil.example")], "").await;
    assert_eq!(status, 403, "cancel from a foreign page: {err}");
    let (_, sweep) = server.get(&format!("/api/v1/sweeps/{id}")).await;
    assert!(sweep["cancelled_at"].is_null(), "nothing cancelled: {sweep}");

    let (status, err) = post_with(&server, "/api/v1/sweeps", &[json_header()], &format!("{body}{{}}")).await;
    assert_eq!((status, err["error"].as_str()), (400, Some("malformed_json")), "{err}");

    for (axes, field) in [
        (json!([{ "name": "v", "values": [10] }, { "name": "setup.relative_speed", "values": [20] }]), "axes[1].name"),
        (
            json!([{ "name": "setup.radii[0]", "values": [1] }, { "name": "setup.radii.0", "values": [0.5] }]),
            "axes[1].name",
        ),
        (
            json!([{ "name": "particles", "values": [300] }, { "name": "resolution.spacing", "values": [0.1] }]),
            "axes[1].name",
        ),
    ] {
        let (status, err) = server.post("/api/v1/sweeps", &tiny_sweep("alias", 0.01, axes.clone())).await;
        assert_eq!((status, err["field"].as_str()), (422, Some(field)), "{axes}: {err}");
    }
    server.service.shutdown().await;
}

/// Item 7: every error is the JSON error body; the rules agree with the OpenAPI document.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn errors_are_json_and_the_server_agrees_with_the_document() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.token = Some("s3cret".into());
    })
    .await;
    let auth = ("authorization", "bearer s3cret");
    let big = format!("{{\"name\":\"{}\"}}", "x".repeat(3 << 20));
    let r = server.client.post(server.url("/api/v1/sweeps")).header(json_header().0, json_header().1);
    let r = r.header(auth.0, auth.1).body(big).send().await.unwrap();
    // The rest of the body is never read, so the server closes the connection and must say
    // so (else the client's pool reuses a connection that is going away).
    assert_eq!(r.headers().get("connection").map(|v| v.to_str().unwrap()), Some("close"));
    let (status, err) = (r.status().as_u16(), r.json::<Value>().await.unwrap_or(Value::Null));
    assert_eq!((status, err["error"].as_str()), (413, Some("payload_too_large")), "{err}");
    let r = server.client.get(server.url("/api/v1/sweeps/%FF")).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 400);
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("application/json"));
    let err: Value = r.json().await.unwrap();
    assert_eq!(err["error"], "bad_request", "{err}");

    let sweep = |name: Value, attempts: Value| {
        json!({ "name": name, "base": { "preset": "study-v20-b0", "particles": 300, "t_end": 0.01 },
                "axes": [{ "name": "v", "values": [10] }], "max_attempts": attempts })
    };
    let post = |body: Value| {
        let server = &server;
        async move { post_with(server, "/api/v1/sweeps", &[json_header(), auth], &body.to_string()).await }
    };
    // The scheme is case-insensitive; 9.0 is an integer; null is "the default".
    assert_eq!(post(sweep(json!("nine"), json!(9.0))).await.0, 201);
    assert_eq!(post(sweep(json!("null"), Value::Null)).await.0, 201);
    // 200 characters of two bytes each is within maxLength 200.
    assert_eq!(post(sweep(json!("é".repeat(200)), json!(3))).await.0, 201);
    let (status, err) = post(sweep(json!("\u{0}"), json!(3))).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("name")), "{err}");

    // The document: an operationId on every operation, required fields that responses have.
    let spec: Value = serde_json::from_str(&accrete_service::openapi_json()).unwrap();
    let mut ids = std::collections::HashSet::new();
    for (path, ops) in spec["paths"].as_object().unwrap() {
        for (method, op) in ops.as_object().unwrap() {
            let id = op["operationId"].as_str().unwrap_or_else(|| panic!("{method} {path} has no operationId"));
            assert!(ids.insert(id.to_string()), "operationId {id} is used twice");
        }
    }
    let (_, list) = server.get("/api/v1/sweeps").await;
    let id = list["sweeps"][0]["id"].as_i64().unwrap();
    let (_, one) = server.get(&format!("/api/v1/sweeps/{id}")).await;
    let (_, runs) = server.get(&format!("/api/v1/sweeps/{id}/runs")).await;
    for (schema, value) in [("Sweep", &one), ("Sweep", &list["sweeps"][0]), ("Run", &runs["runs"][0])] {
        let required = spec["components"]["schemas"][schema]["required"].as_array().expect("required is listed");
        assert!(!required.is_empty());
        for key in required {
            assert!(value.get(key.as_str().unwrap()).is_some(), "{schema} response lacks required {key}: {value}");
        }
    }
    let (status, err) = server.get("/api/v1/sweeps?limit=1000").await;
    assert_eq!((status, err["field"].as_str()), (422, Some("limit")), "pages of sweeps are bounded: {err}");
    server.service.shutdown().await;
}

// Item 3 (load shedding) is checked in process, with the pools held directly:
// `crates/service/src/api/shed_tests.rs`.

/// Item 1: half-sent headers are dropped after the header timeout; a half-sent body is
/// answered 408 after the request timeout.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_headers_and_bodies_time_out() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.header_timeout_seconds = 0.5;
        c.request_timeout_seconds = 0.5;
        c.body_timeout_seconds = 0.5;
    })
    .await;
    let addr = server.service.addr();
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    write!(s, "GET /healthz HTTP/1.1\r\nHost: {addr}\r\n").unwrap();
    let mut rest = Vec::new();
    let read = s.read_to_end(&mut rest);
    assert!(read.is_ok(), "the server closed the half-sent request instead of waiting: {read:?}");

    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    write!(
        s,
        "POST /api/v1/sweeps HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{{"
    )
    .unwrap();
    let mut answer = [0u8; 512];
    let n = s.read(&mut answer).expect("an answer before the client's timeout");
    let text = String::from_utf8_lossy(&answer[..n]);
    assert!(text.starts_with("HTTP/1.1 408"), "{text}");
    assert!(text.contains("request_timeout"), "{text}");
    server.service.shutdown().await;
}

/// Item 15: the metrics a Prometheus user expects.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_follow_prometheus_naming() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let _ = server.get("/api/v1/sweeps").await;
    let _ = server.get("/api/v1/nothing-here").await;
    let text = server.client.get(server.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(text.contains("accrete_build_info{version=\""), "{text}");
    assert!(text.contains("accrete_http_requests_total{status=\"200\"}"), "{text}");
    assert!(text.contains("accrete_http_requests_total{status=\"404\"} 1"), "{text}");
    assert!(!text.contains("accrete_particle_steps_per_second"), "no gauge holding an average: {text}");
    server.service.shutdown().await;
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.database_metrics = false;
    })
    .await;
    let text = server.client.get(server.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(!text.contains("accrete_runs{"), "database-wide series only where enabled: {text}");
    server.service.shutdown().await;
}
