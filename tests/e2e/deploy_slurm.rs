//! The Slurm job-array script `deploy/slurm/accrete-work.sbatch`, with the real `accrete`
//! binary on a SQLite database shared with an API-only service:
//!
//! - without Slurm: bash runs it with the environment Slurm gives an array task
//!   (`SLURM_ARRAY_JOB_ID`, `SLURM_ARRAY_TASK_ID`, `SLURM_CPUS_PER_TASK`), and the test sends
//!   the script the SIGTERM that `--signal=B:TERM@…` delivers before the time limit;
//! - with Slurm (a one-node cluster that `deploy/slurm/single-node.sh` sets up; `.ci/run`
//!   runs it): the real `sbatch` runs the script as an array task with a short time limit,
//!   and Slurm's own signal makes the worker give its claim back before the limit. Where no
//!   Slurm answers, that test prints "skipped: …".

use std::io::{Read, Write};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use crate::service_support::*;
use serde_json::{json, Value};

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/deploy/slurm/accrete-work.sbatch");

struct Task(Child);

impl Drop for Task {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One array task of job 4242 on a node with `cpus` CPUs for the task.
fn task(db_url: &str, index: u32, cpus: u32) -> Task {
    let child = Command::new("bash")
        .arg(SCRIPT)
        .env("ACCRETE_DATABASE_URL", db_url)
        .env("ACCRETE_BIN", env!("CARGO_BIN_EXE_accrete"))
        .env("SLURM_JOB_ID", "4250")
        .env("SLURM_ARRAY_JOB_ID", "4242")
        .env("SLURM_ARRAY_TASK_ID", index.to_string())
        .env("SLURM_CPUS_PER_TASK", cpus.to_string())
        .env("ACCRETE_HEARTBEAT_SECONDS", "0.2")
        .env("ACCRETE_POLL_SECONDS", "0.2")
        // A lease far longer than the test: a takeover can only come from a give-back.
        .env("ACCRETE_LEASE_SECONDS", "120")
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("bash runs the script");
    Task(child)
}

/// SIGTERM to the batch shell (what `--signal=B:TERM@…` does); returns its exit code and
/// everything it printed.
fn terminate(task: &mut Task) -> (Option<i32>, String) {
    let pid = task.0.id().to_string();
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let status = task.0.wait().unwrap();
    let mut out = String::new();
    task.0.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    (status.code(), out)
}

#[test]
fn the_script_is_valid_bash_with_the_directives_it_relies_on() {
    let check = Command::new("bash").args(["-n", SCRIPT]).status().unwrap();
    assert!(check.success(), "bash -n {SCRIPT}");
    let text = std::fs::read_to_string(SCRIPT).unwrap();
    for directive in ["#SBATCH --array=", "#SBATCH --cpus-per-task=", "#SBATCH --signal=B:TERM@", "#SBATCH --time="] {
        assert!(text.lines().any(|l| l.starts_with(directive)), "missing {directive}");
    }
}

#[test]
fn without_a_database_url_the_task_fails_saying_so() {
    let out = Command::new("bash")
        .arg(SCRIPT)
        .env_remove("ACCRETE_DATABASE_URL")
        .env("ACCRETE_BIN", env!("CARGO_BIN_EXE_accrete"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("set ACCRETE_DATABASE_URL"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_array_task_computes_and_gives_its_claim_back_on_sigterm() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let db_url = format!("sqlite://{}", server.dir.path().join("accrete.db").display());
    let body = tiny_sweep("slurm", 0.6, json!([{ "name": "v", "values": [15] }]));
    let (status, created) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();

    let mut first = task(&db_url, 3, 2);
    let running = wait_running(&server.client, &server.base, id).await;
    assert!(
        running["worker_id"].as_str().unwrap().starts_with("slurm-4242-3:"),
        "node id from job and task: {running}"
    );
    let (code, out) = terminate(&mut first);
    assert_eq!(code, Some(0), "a graceful stop: {out}");
    assert!(out.contains("node slurm-4242-3 on "), "{out}");
    assert!(out.contains("1 worker(s) x 2 thread(s)"), "threads from SLURM_CPUS_PER_TASK: {out}");
    assert!(out.contains("SIGTERM received"), "{out}");
    assert!(out.contains("worker exited with status 0"), "{out}");

    // Given back before the script exited: queued again, no failure counted.
    let (_, run) = server.get(&format!("/api/v1/runs/{}", running["id"])).await;
    assert_eq!(run["state"], "pending", "{run}");
    assert_eq!((run["attempt"].as_i64(), run["failures"].as_i64()), (Some(1), Some(0)), "{run}");
    assert_eq!(run["error"], Value::Null);

    // The next task takes it and completes it.
    let mut second = task(&db_url, 4, 1);
    let sweep = server.wait_sweep(id, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    let (_, run) = server.get(&format!("/api/v1/runs/{}", running["id"])).await;
    assert!(run["worker_id"].as_str().unwrap().starts_with("slurm-4242-4:"), "{run}");
    assert_eq!(run["result"]["computed_by"]["attempt"], 2, "{run}");
    let (code, out) = terminate(&mut second);
    assert_eq!(code, Some(0), "{out}");
    server.service.shutdown().await;
}

/// Whether a Slurm controller answers with a usable node, and it is the one-node test
/// cluster of `single-node.sh` (never submit test jobs to a real cluster from its login
/// node, unless asked to with `ACCRETE_TEST_SLURM=1`).
fn slurm_is_up() -> Result<(), String> {
    let conf = std::env::var("SLURM_CONF").unwrap_or_else(|_| "/etc/slurm/slurm.conf".into());
    let ours =
        std::fs::read_to_string(&conf).is_ok_and(|t| t.contains("written by accrete deploy/slurm/single-node.sh"));
    if !ours && std::env::var_os("ACCRETE_TEST_SLURM").is_none() {
        return Err(format!(
            "{conf} is not the one-node test cluster of deploy/slurm/single-node.sh (ACCRETE_TEST_SLURM=1 uses this Slurm anyway)"
        ));
    }
    let out = Command::new("sinfo").args(["-h", "-o", "%t"]).output().map_err(|e| format!("no sinfo ({e})"))?;
    let states = String::from_utf8_lossy(&out.stdout).to_string();
    if out.status.success() && states.lines().any(|s| matches!(s.trim(), "idle" | "mix" | "alloc")) {
        Ok(())
    } else {
        Err(format!("no Slurm node is up (sinfo: {:?}; `bash deploy/slurm/single-node.sh` makes one)", states.trim()))
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sbatch_array_task_gives_its_claim_back_before_the_time_limit() {
    if let Err(why) = slurm_is_up() {
        let _ = writeln!(std::io::stderr(), "deploy_slurm: skipped: {why}");
        return;
    }
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let db_url = format!("sqlite://{}", server.dir.path().join("accrete.db").display());
    // Far longer than the job may live: the run can only leave the worker by a give-back.
    let body = tiny_sweep("sbatch", 30.0, json!([{ "name": "v", "values": [15] }]));
    let (status, created) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();

    // A 2-minute limit with the signal due 90 s before it; Slurm may send it up to a minute
    // early, so it arrives between the start and 30 s in. `--wait` returns with the job.
    let logs = server.dir.path().to_path_buf();
    let sbatch = Command::new("sbatch")
        .args(["--wait", "--array=0", "--cpus-per-task=1", "--time=2", "--signal=B:TERM@90", "--parsable"])
        .arg(format!("--chdir={}", logs.display()))
        .arg(SCRIPT)
        .env("ACCRETE_DATABASE_URL", &db_url)
        .env("ACCRETE_BIN", env!("CARGO_BIN_EXE_accrete"))
        .env("ACCRETE_HEARTBEAT_SECONDS", "0.2")
        .env("ACCRETE_POLL_SECONDS", "0.2")
        .env("ACCRETE_LEASE_SECONDS", "300")
        .env("RUST_LOG", "info,sqlx=warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sbatch runs");
    let done = tokio::task::spawn_blocking(move || sbatch.wait_with_output().unwrap());
    let out =
        tokio::time::timeout(Duration::from_secs(300), done).await.expect("the job ends by its time limit").unwrap();
    let job = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let log_path = logs.join(format!("accrete-work-{job}_0.log"));
    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
    assert!(out.status.success(), "sbatch --wait reports the task's exit status: {out:?}\n{log}");
    assert!(log.contains(&format!("node slurm-{job}-0 on ")), "{log}");
    assert!(log.contains("SIGTERM received"), "Slurm's --signal reached the script: {log}");
    assert!(log.contains("worker exited with status 0"), "{log}");

    eprintln!("sbatch job {job}, its log:\n{log}");
    let all = runs(&server.client, &server.base, id).await;
    assert_eq!(all.len(), 1);
    let run = &all[0];
    if run["attempt"] == 0 {
        // The signal came before the worker's first claim: nothing to give back.
        assert_eq!(run["state"], "pending", "{run}");
        let _ = writeln!(std::io::stderr(), "deploy_slurm: Slurm signalled the task before it claimed the run");
    } else {
        assert!(log.contains("claim given back for shutdown"), "{log}");
        assert_eq!((run["state"].as_str(), run["failures"].as_i64()), (Some("pending"), Some(0)), "{run}");
        assert_eq!(run["error"], Value::Null, "{run}");
    }
    let (status, _) = server.post(&format!("/api/v1/sweeps/{id}/cancel"), &json!({})).await;
    assert_eq!(status, 200);
    server.service.shutdown().await;
}
