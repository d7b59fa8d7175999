//! Item 1 of issue 11: 1 100 silent TCP connections must not take the service down. The
//! built binary is started with the usual soft open-file limit of 1024 (as a shell or
//! systemd gives it); before the fix `accept` then failed with "Too many open files" and
//! `/healthz` timed out. The service now raises its soft limit, caps connections below it
//! and closes silent ones after the header timeout.

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const IDLE: usize = 1100;

#[test]
fn healthz_answers_with_1100_idle_connections_open() {
    // This process holds the client ends: it needs more than 1024 descriptors itself.
    let (_, hard) = rlimit::getrlimit(rlimit::Resource::NOFILE).expect("read RLIMIT_NOFILE");
    if hard < (IDLE as u64) * 2 + 256 {
        println!("skipped: the hard open-file limit ({hard}) is too low to open {IDLE} connections and serve them");
        return;
    }
    rlimit::increase_nofile_limit(IDLE as u64 * 2 + 256).expect("raise this test's open-file limit");

    let dir = tempfile::tempdir().unwrap();
    let db = format!("sqlite://{}", dir.path().join("accrete.db").display());
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -Sn 1024 && exec \"$0\" serve --bind 127.0.0.1:0 --workers 0 --database-url \"$1\"")
        .arg(env!("CARGO_BIN_EXE_accrete"))
        .arg(&db)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start accrete serve");
    let stdout = child.stdout.take().unwrap();
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line).expect("the listening line");
    let addr = line.trim().rsplit("http://").next().expect("an address").to_string();

    let mut idle = Vec::with_capacity(IDLE);
    for _ in 0..IDLE {
        idle.push(TcpStream::connect(&addr).expect("connect an idle client"));
    }
    let answer = probe::healthz(&addr);
    let _ = child.kill();
    let _ = child.wait();
    drop(idle);
    let (status, elapsed) = answer.expect("/healthz answers while 1100 connections sit idle");
    assert_eq!(status, 200);
    println!("/healthz answered in {:.1} ms with {IDLE} idle connections open", elapsed.as_secs_f64() * 1e3);
}

/// GET /healthz on a fresh connection, with a generous bound so a loaded machine does not
/// fail the test (the figure is printed, not asserted).
mod probe {
    use super::*;

    pub fn healthz(addr: &str) -> Result<(u16, Duration), String> {
        let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        runtime.block_on(async {
            let client = reqwest::Client::builder().timeout(Duration::from_secs(20)).build().unwrap();
            let started = Instant::now();
            let r = client.get(format!("http://{addr}/healthz")).send().await.map_err(|e| e.to_string())?;
            Ok((r.status().as_u16(), started.elapsed()))
        })
    }
}
