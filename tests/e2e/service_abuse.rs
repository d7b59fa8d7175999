//! Issue 19, the fuzzer's network findings, each on a real server on a loopback port: slow
//! bodies (item 8), DNS rebinding (item 9), idle connections at the cap (item 14), and
//! workers that cannot write their figures (item 3). No assertion is on a duration: every
//! wait is bounded by a limit many times what a healthy server needs.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use crate::service_support::*;
use serde_json::{json, Value};

/// Headers and the first byte of a body that announces 1000: the rest never comes.
fn drip(addr: SocketAddr, extra: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "POST /api/v1/sweeps HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n{extra}Content-Length: 1000\r\n\r\n{{"
    )
    .unwrap();
    s
}

fn answer(s: &mut TcpStream) -> String {
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let mut buf = [0u8; 1024];
    let n = s.read(&mut buf).unwrap_or(0);
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

/// Item 8: bodies that drip hold no request slot, and are cut off by the body deadline
/// long before the request timeout.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_bodies_do_not_lock_anyone_out() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.max_concurrent_requests = 2;
        c.request_timeout_seconds = 600.0;
        c.body_timeout_seconds = 2.0;
    })
    .await;
    let addr = server.service.addr();
    let mut slow: Vec<TcpStream> = (0..8).map(|_| drip(addr, "")).collect();
    // Let the server read their headers (not a measurement: the checks below hold however
    // long this takes).
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (status, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(status, 200, "a small read while 8 bodies drip: {list}");
    let (status, created) =
        server.post("/api/v1/sweeps", &tiny_sweep("s", 0.01, json!([{"name": "v", "values": [10]}]))).await;
    assert_eq!(status, 201, "a write while 8 bodies drip: {created}");
    // The deadline answers them 408 (the request timeout is 10 minutes).
    for s in slow.iter_mut() {
        let text = answer(s);
        assert!(text.starts_with("HTTP/1.1 408"), "{text}");
        assert!(text.contains("body"), "the message says what was late: {text}");
    }
    server.service.shutdown().await;
}

/// Item 8, with a token: a body without it is refused before it is read.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_without_the_token_are_not_read() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.token = Some("s3cret".into());
        c.body_timeout_seconds = 300.0;
        c.request_timeout_seconds = 600.0;
    })
    .await;
    let mut s = drip(server.service.addr(), "");
    let text = answer(&mut s);
    assert!(text.starts_with("HTTP/1.1 401"), "{text}");
    server.service.shutdown().await;
}

async fn cancel_with(server: &TestServer, id: i64, host: &str, origin: &str) -> (u16, Value) {
    let r = server
        .client
        .post(server.url(&format!("/api/v1/sweeps/{id}/cancel")))
        .header("host", host)
        .header("origin", origin)
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap_or(Value::Null))
}

/// Item 9: a page on a name rebound to this address is refused though its `Origin`
/// matches the `Host` it sent; so is the right host with the wrong scheme.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dns_rebinding_and_foreign_schemes_are_refused() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let (_, created) =
        server.post("/api/v1/sweeps", &tiny_sweep("r", 0.01, json!([{"name": "v", "values": [10]}]))).await;
    let id = created["id"].as_i64().unwrap();
    let port = server.service.addr().port();
    let evil = format!("rebind.evil.example:{port}");
    let (status, err) = cancel_with(&server, id, &evil, &format!("http://{evil}")).await;
    assert_eq!((status, err["field"].as_str()), (403, Some("Origin")), "rebinding: {err}");
    let own = format!("127.0.0.1:{port}");
    let (status, err) = cancel_with(&server, id, &own, &format!("https://{own}")).await;
    assert_eq!(status, 403, "https origin on an http service: {err}");
    let (_, sweep) = server.get(&format!("/api/v1/sweeps/{id}")).await;
    assert!(sweep["cancelled_at"].is_null(), "nothing cancelled: {sweep}");
    let (status, err) = cancel_with(&server, id, &own, &format!("http://{own}")).await;
    assert_eq!(status, 200, "the service's own page: {err}");
    server.service.shutdown().await;
}

/// Item 14: at the connection cap a new client is served at once; the longest-idle
/// connection is closed for it (idle ones would otherwise hold their places for the
/// whole header timeout, here 10 minutes).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_new_client_is_served_at_the_connection_cap() {
    let server = TestServer::start_with(|c| {
        c.work.workers = 0;
        c.max_connections = 20;
        c.header_timeout_seconds = 600.0;
    })
    .await;
    let addr = server.service.addr();
    let idle: Vec<TcpStream> = (0..40).map(|_| TcpStream::connect(addr).unwrap()).collect();
    let client = reqwest::Client::builder().timeout(Duration::from_secs(60)).build().unwrap();
    let r = client.get(server.url("/healthz")).send().await;
    let status = r.map(|r| r.status().as_u16()).map_err(|e| e.to_string());
    assert_eq!(status, Ok(200), "/healthz with 40 idle connections against a cap of 20");
    drop(idle);
    server.service.shutdown().await;
}

/// Item 3: a worker that cannot write its scratch directory does not start (it would
/// keep no figures of any run).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn workers_refuse_to_start_without_a_writable_scratch_directory() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-directory");
    std::fs::write(&file, b"x").unwrap();
    let mut config = test_config(dir.path());
    config.work.scratch_dir = Some(file.join("scratch"));
    let err = accrete_service::Service::start(config.clone()).await.err().expect("refused");
    let text = err.to_string();
    assert!(text.contains("scratch") && text.contains("not-a-directory"), "{text}");
    // Without workers, or keeping no files, nothing is drawn: it starts.
    config.work.workers = 0;
    accrete_service::Service::start(config.clone()).await.expect("API only").shutdown().await;
    config.work.workers = 1;
    config.work.artifact_max_bytes = 0;
    accrete_service::Service::start(config).await.expect("no artifacts").shutdown().await;
}
