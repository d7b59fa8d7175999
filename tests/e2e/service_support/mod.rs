//! Shared helpers of the service end-to-end tests: a real server on a random loopback
//! port with a fresh SQLite file, and polling helpers (bounded by a count of polls, never
//! asserting on durations).
#![allow(dead_code)]

pub mod pg;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use accrete_service::{Config, Service};
use serde_json::{json, Value};

/// Upper bound on polls (every 100 ms) before a test gives up waiting: generous, for a
/// loaded two-core machine; a healthy run takes a small fraction of it.
const MAX_POLLS: usize = 6000;

pub struct TestServer {
    pub service: Service,
    pub base: String,
    pub client: reqwest::Client,
    pub dir: tempfile::TempDir,
}

/// Settings for tests: fast heartbeats and polls, one worker on one thread.
pub fn test_config(dir: &std::path::Path) -> Config {
    let mut config = Config::from_args(["--bind", "127.0.0.1:0", "--workers", "1", "--threads-per-run", "1"])
        .expect("test flags parse");
    config.work.database_url = format!("sqlite://{}", dir.join("accrete.db").display());
    config.work.node_id = Some("test-node".into());
    config.work.heartbeat_seconds = 0.2;
    config.work.poll_seconds = 0.2;
    config.work.rescue_seconds = 0.5;
    config.work.lease_seconds = 10.0;
    config.work.retry_base_seconds = 0.1;
    config.work.retry_max_seconds = 0.5;
    config.token = None;
    config
}

impl TestServer {
    pub async fn start() -> TestServer {
        Self::start_with(|_| {}).await
    }

    pub async fn start_with(adjust: impl FnOnce(&mut Config)) -> TestServer {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut config = test_config(dir.path());
        adjust(&mut config);
        let service = Service::start(config).await.expect("service starts");
        let base = format!("http://{}", service.addr());
        TestServer { service, base, client: reqwest::Client::new(), dir }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub async fn get(&self, path: &str) -> (u16, Value) {
        let r = self.client.get(self.url(path)).send().await.expect("GET");
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    pub async fn post(&self, path: &str, body: &Value) -> (u16, Value) {
        let r = self.client.post(self.url(path)).json(body).send().await.expect("POST");
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// Poll the sweep until `done` holds; returns the last sweep document.
    pub async fn wait_sweep(&self, id: i64, done: impl Fn(&Value) -> bool) -> Value {
        wait_sweep(&self.client, &self.base, id, done).await
    }
}

pub async fn wait_sweep(client: &reqwest::Client, base: &str, id: i64, done: impl Fn(&Value) -> bool) -> Value {
    let mut last = Value::Null;
    for _ in 0..MAX_POLLS {
        if let Ok(r) = client.get(format!("{base}/api/v1/sweeps/{id}")).send().await {
            last = r.json().await.unwrap_or(Value::Null);
            if done(&last) {
                return last;
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("sweep {id} never reached the expected state; last seen: {last}");
}

/// All runs of a sweep (one page is enough for test sweeps).
pub async fn runs(client: &reqwest::Client, base: &str, sweep: i64) -> Vec<Value> {
    let r = client.get(format!("{base}/api/v1/sweeps/{sweep}/runs?limit=1000")).send().await.expect("runs");
    let body: Value = r.json().await.expect("runs JSON");
    body["runs"].as_array().expect("runs array").clone()
}

/// Poll until some run of the sweep is running and has reported progress.
pub async fn wait_running(client: &reqwest::Client, base: &str, sweep: i64) -> Value {
    for _ in 0..MAX_POLLS {
        let all = runs(client, base, sweep).await;
        if let Some(r) = all.iter().find(|r| r["state"] == "running" && r["progress"].as_f64().unwrap_or(0.0) > 0.0) {
            return r.clone();
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("no run of sweep {sweep} ever ran");
}

/// A small sweep on the study's head-on preset at tiny resolution.
pub fn tiny_sweep(name: &str, t_end: f64, axes: Value) -> Value {
    json!({
        "name": name,
        "base": { "preset": "study-v20-b0", "particles": 300, "t_end": t_end },
        "axes": axes,
    })
}

pub fn is_terminal(sweep: &Value) -> bool {
    let c = &sweep["counts"];
    c["pending"] == 0 && c["running"] == 0 && sweep["runs"].as_u64().unwrap_or(0) > 0
}

/// `accrete serve` as a child process on a random loopback port with the SQLite file `db`,
/// fast heartbeats and polls, one worker (unless `extra` sets `--workers`), and `extra`
/// flags; returns it with its base URL (the address it prints first).
pub fn spawn_serve(db: &Path, extra: &[&str], rust_log: &str) -> (Child, String) {
    let workers: &[&str] = if extra.contains(&"--workers") { &[] } else { &["--workers", "1"] };
    let mut child = Command::new(env!("CARGO_BIN_EXE_accrete"))
        .args(["serve", "--bind", "127.0.0.1:0"])
        .args(workers)
        .args(["--heartbeat-seconds", "0.2", "--poll-seconds", "0.2"])
        .args(extra)
        .arg("--database-url")
        .arg(format!("sqlite://{}", db.display()))
        .env("RUST_LOG", rust_log)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("the accrete binary starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).expect("server prints its address");
    let base = line.trim().rsplit(' ').next().expect("address on the line").to_string();
    assert!(base.starts_with("http://127.0.0.1:"), "unexpected first line {line:?}");
    (child, base)
}
