//! Results that travel: a refined sweep computed by one service is exported (API route and
//! `accrete export`), imported into fresh databases (SQLite and PostgreSQL, `accrete import`
//! and `serve --import`), shown there as it was, imported again without any change, and
//! resumed: re-submitting the sweep reuses every imported point and computes only the
//! missing ones, which come out as the original service computed them (determinism). Cut-off
//! and foreign files are refused with a message and leave the database as it was.

use std::path::Path;
use std::process::Command;

use crate::service_support::pg::ScratchDb;
use crate::service_support::*;
use serde_json::{json, Value};

/// 2 × 2 grid of tiny runs; refinement with room for one level (5 points).
fn sweep_request() -> Value {
    json!({
        "name": "export v-b",
        "base": { "preset": "study-v20-b0", "particles": 100, "t_end": 0.01 },
        "axes": [{ "name": "v", "values": [10, 40] }, { "name": "b", "values": [0, 0.8] }],
        "refine": { "axes": ["v", "b"], "budget": 5, "max_depth": 3, "scale": { "v": "log" } },
    })
}

fn finished(sweep: &Value) -> bool {
    sweep["status"] == "succeeded" || sweep["status"] == "failed"
}

/// Every run's (params, level, class, Q, scenario hash), in point order: what a map shows.
async fn points(server: &TestServer, sweep: i64) -> Vec<(String, i64, Value, Value, Value)> {
    let mut all: Vec<_> = runs(&server.client, &server.base, sweep)
        .await
        .iter()
        .map(|r| {
            (
                r["params"].to_string(),
                r["level"].as_i64().unwrap(),
                r["result"]["class"].clone(),
                r["result"]["q"].clone(),
                r["scenario_hash"].clone(),
            )
        })
        .collect();
    all.sort_by(|a, b| a.0.cmp(&b.0));
    all
}

async fn export_text(server: &TestServer, sweep: i64) -> String {
    let r = server.client.get(server.url(&format!("/api/v1/sweeps/{sweep}/export"))).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 200);
    assert_eq!(r.headers()["content-type"], "application/x-ndjson");
    assert!(r.headers()["content-disposition"].to_str().unwrap().contains(&format!("sweep-{sweep}.jsonl")));
    r.text().await.unwrap()
}

fn accrete(args: &[&str], db_url: &str) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_accrete"))
        .args(args)
        .arg("--database-url")
        .arg(db_url)
        .output()
        .expect("the accrete binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// The file as an export taken after the initial grid, before refinement: without the
/// refined points (level > 0), refinement not finished, and the header's count to match.
fn initial_grid_only(text: &str) -> (String, usize) {
    let mut lines = text.lines();
    let mut header: Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    let kept: Vec<&str> =
        lines.filter(|l| serde_json::from_str::<Value>(l).unwrap()["level"].as_i64() == Some(0)).collect();
    header["runs"] = json!(kept.len());
    header["sweep"]["refined_at"] = Value::Null;
    (format!("{header}\n{}\n", kept.join("\n")), kept.len())
}

/// The run lines of two exports agree field by field (the header's time may differ).
fn same_runs(a: &str, b: &str) {
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().skip(1).collect(), b.lines().skip(1).collect());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let (x, y): (Value, Value) = (serde_json::from_str(x).unwrap(), serde_json::from_str(y).unwrap());
        for (key, value) in x.as_object().unwrap() {
            assert_eq!(value, &y[key], "field {key} of run {} differs", x["point_index"]);
        }
        assert_eq!(x.as_object().unwrap().len(), y.as_object().unwrap().len());
    }
}

async fn sweep_count(server: &TestServer) -> usize {
    let (status, list) = server.get("/api/v1/sweeps").await;
    assert_eq!(status, 200);
    list["sweeps"].as_array().unwrap().len()
}

/// Start a service on `db_url` (a fresh database) with `adjust` applied.
async fn start_on(db_url: &str, adjust: impl FnOnce(&mut accrete_service::Config)) -> TestServer {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut config = test_config(dir.path());
    config.work.database_url = db_url.to_string();
    adjust(&mut config);
    let service = accrete_service::Service::start(config)
        .await
        .unwrap_or_else(|e| panic!("service on {db_url} did not start: {e}; is the database up?"));
    TestServer { base: format!("http://{}", service.addr()), service, client: reqwest::Client::new(), dir }
}

/// Compute the refined sweep on a first service; returns it, the sweep id, its points and
/// its export file.
async fn computed_original() -> (TestServer, i64, Vec<(String, i64, Value, Value, Value)>, String) {
    let origin = TestServer::start().await;
    let (status, created) = origin.post("/api/v1/sweeps", &sweep_request()).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    let done = origin.wait_sweep(id, finished).await;
    assert_eq!(done["runs"], 9, "4 grid points + 5 refined: {done}");
    let expected = points(&origin, id).await;
    assert!(expected.iter().all(|p| p.2.is_string()), "every point has a class: {expected:?}");
    let text = export_text(&origin, id).await;
    (origin, id, expected, text)
}

/// Import `text` into the database behind `target` (by the CLI), check it shows the same
/// map, import again (no change), then resume from a cut-down copy in `resume_url`.
async fn check_import_and_resume(
    text: &str,
    expected: &[(String, i64, Value, Value, Value)],
    dir: &Path,
    target_url: &str,
    resume_url: &str,
) {
    let file = dir.join("map.jsonl");
    std::fs::write(&file, text).unwrap();
    let (ok, out, err) = accrete(&["import", file.to_str().unwrap()], target_url);
    assert!(ok, "import failed: {out}{err}");
    assert!(out.contains("9 runs added") && out.contains("9 results added") && out.contains("new"), "{out}");
    let (ok, out, err) = accrete(&["import", file.to_str().unwrap()], target_url);
    assert!(ok, "second import failed: {out}{err}");
    assert!(out.contains("0 runs added, 0 completed, 9 unchanged; 0 results added"), "idempotent: {out}");

    // The imported sweep is served as computed: same points, classes, Q, hashes; its map
    // and figure draw.
    let target = start_on(target_url, |c| c.work.workers = 0).await;
    assert_eq!(sweep_count(&target).await, 1, "one sweep, however often imported");
    let (_, list) = target.get("/api/v1/sweeps").await;
    let id = list["sweeps"][0]["id"].as_i64().unwrap();
    let sweep = target.wait_sweep(id, finished).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    assert_eq!(points(&target, id).await, expected);
    let (status, map) = target.get(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b")).await;
    assert_eq!(status, 200, "{map}");
    assert_eq!(map["cells"].as_array().unwrap().len(), 9);
    assert_eq!(map["refine"]["finished"], true, "{map}");
    let png = target.client.get(target.url(&format!("/api/v1/sweeps/{id}/outcomes.png"))).send().await.unwrap();
    assert!(png.bytes().await.unwrap().starts_with(b"\x89PNG"));
    // Exported again from here, the file says the same (the header's time aside).
    let again = export_text(&target, id).await;
    same_runs(&again, text);

    // Resumption: only the initial grid travelled, refinement unfinished. The imported
    // sweep refines on where it stopped, and the same sweep submitted again reuses the 4
    // imported points; between them the 5 refined points are computed once each, and both
    // maps come out as the first service's.
    let (partial, kept) = initial_grid_only(text);
    assert_eq!(kept, 4);
    let partial_file = dir.join("partial.jsonl");
    std::fs::write(&partial_file, partial).unwrap();
    let (ok, out, err) = accrete(&["import", partial_file.to_str().unwrap()], resume_url);
    assert!(ok, "{out}{err}");
    let resume = start_on(resume_url, |_| {}).await;
    let (status, created) = resume.post("/api/v1/sweeps", &sweep_request()).await;
    assert_eq!(status, 201, "{created}");
    assert_eq!(created["reused"], 4, "every imported point is reused: {created}");
    let resubmitted = created["id"].as_i64().unwrap();
    let (_, list) = resume.get("/api/v1/sweeps").await;
    assert_eq!(list["sweeps"].as_array().unwrap().len(), 2);
    let mut computed = 0;
    for sweep in list["sweeps"].as_array().unwrap() {
        let id = sweep["id"].as_i64().unwrap();
        let done = resume.wait_sweep(id, finished).await;
        assert_eq!(done["runs"], 9, "{done}");
        assert_eq!(points(&resume, id).await, expected, "resumed map = the original map (sweep {id})");
        let all = runs(&resume.client, &resume.base, id).await;
        let here = all.iter().filter(|r| r["reused"] == false && r["level"] != 0).count();
        computed += here;
        if id == resubmitted {
            assert!(all.iter().filter(|r| r["level"] == 0).all(|r| r["reused"] == true), "{all:?}");
        }
    }
    assert_eq!(computed, 5, "only the missing points are computed, once each");
    resume.service.shutdown().await;
    target.service.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sweep_travels_between_sqlite_databases_and_resumes() {
    let (origin, id, expected, text) = computed_original().await;
    let header: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(header["format"], "accrete-sweep");
    assert_eq!(header["runs"], 9);
    assert!(header["model_version"].as_str().unwrap().starts_with("m-"), "{header}");
    assert_eq!(text.lines().count(), 10);

    // `accrete export` of the origin's database file gives the same runs (gzip too).
    let dir = tempfile::tempdir().unwrap();
    let origin_db = format!("sqlite://{}", origin.dir.path().join("accrete.db").display());
    let gz = dir.path().join("origin.jsonl.gz");
    let (ok, out, err) = accrete(&["export", &id.to_string(), "--out", gz.to_str().unwrap()], &origin_db);
    assert!(ok, "{out}{err}");
    assert!(err.contains("9 runs (9 with results)"), "{err}");
    let bytes = std::fs::read(&gz).unwrap();
    assert!(bytes.starts_with(&[0x1f, 0x8b]), "gzip-compressed");
    let unzipped = accrete_service::transfer::decode(&bytes).unwrap();
    same_runs(&unzipped, &text);
    let (ok, _, err) = accrete(&["export", "999", "--out", gz.to_str().unwrap()], &origin_db);
    assert!(!ok && err.contains("no sweep with id 999"), "{err}");

    let target = format!("sqlite://{}", dir.path().join("target.db").display());
    let resume = format!("sqlite://{}", dir.path().join("resume.db").display());
    check_import_and_resume(&text, &expected, dir.path(), &target, &resume).await;

    // `serve --import` of a directory loads it at start-up (the published-maps path).
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::copy(&gz, maps.join("a.jsonl.gz")).unwrap();
    let fresh = format!("sqlite://{}", dir.path().join("fresh.db").display());
    let served = start_on(&fresh, |c| {
        c.work.workers = 0;
        c.import = vec![maps.clone()];
    })
    .await;
    assert_eq!(sweep_count(&served).await, 1);
    let (_, list) = served.get("/api/v1/sweeps").await;
    assert_eq!(points(&served, list["sweeps"][0]["id"].as_i64().unwrap()).await, expected);
    served.service.shutdown().await;
    origin.service.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sweep_travels_from_sqlite_to_postgres_and_resumes() {
    let (origin, _, expected, text) = computed_original().await;
    let dir = tempfile::tempdir().unwrap();
    let target = ScratchDb::new("import");
    let resume = ScratchDb::new("resume");
    check_import_and_resume(&text, &expected, dir.path(), &target.url, &resume.url).await;
    origin.service.shutdown().await;
}

#[tokio::test]
async fn cut_off_and_foreign_files_are_refused_and_change_nothing() {
    let (origin, _, _, text) = computed_original().await;
    let dir = tempfile::tempdir().unwrap();
    let db = format!("sqlite://{}", dir.path().join("target.db").display());
    let write = |name: &str, body: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let lines: Vec<&str> = text.lines().collect();
    // The header promises 9 runs; a transfer that stopped after 5 lines has 4.
    let cut = write("cut.jsonl", &(lines[..5].join("\n") + "\n"));
    let (ok, _, err) = accrete(&["import", &cut], &db);
    assert!(!ok && err.contains("announces 9 runs but the file has 4"), "{err}");
    let (ok, _, err) = accrete(&["import", &write("other.jsonl", "{\"hello\": 1}\n")], &db);
    assert!(!ok && err.contains("line 1: not an accrete sweep export"), "{err}");
    let mut edited: Value = serde_json::from_str(lines[0]).unwrap();
    edited["sweep"]["request"]["name"] = json!("edited");
    let forged = write("forged.jsonl", &format!("{edited}\n{}\n", lines[1..].join("\n")));
    let (ok, _, err) = accrete(&["import", &forged], &db);
    assert!(!ok && err.contains("request_hash"), "{err}");
    let mut bad_run: Value = serde_json::from_str(lines[3]).unwrap();
    bad_run["state"] = json!("exploded");
    let bad = write(
        "bad.jsonl",
        &format!("{}\n{}\n{bad_run}\n{}\n", lines[0], lines[1..3].join("\n"), lines[4..].join("\n")),
    );
    let (ok, _, err) = accrete(&["import", &bad], &db);
    assert!(!ok && err.contains("line 4") && err.contains("state"), "{err}");
    let (ok, _, err) = accrete(&["import", dir.path().join("missing.jsonl").to_str().unwrap()], &db);
    assert!(!ok && err.contains("missing.jsonl"), "{err}");

    // None of that stored anything.
    let target = start_on(&db, |c| c.work.workers = 0).await;
    assert_eq!(sweep_count(&target).await, 0);
    let (_, metrics) = target.get("/api/v1/sweeps").await;
    assert_eq!(metrics["sweeps"], json!([]));
    target.service.shutdown().await;
    origin.service.shutdown().await;
}
