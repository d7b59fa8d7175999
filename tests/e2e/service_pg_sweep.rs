//! End to end on PostgreSQL: two `accrete serve` services (two nodes, as on two machines)
//! share one PostgreSQL database; a small sweep submitted to one is computed by the
//! workers of both and read back through the other. Needs the local PostgreSQL server
//! (trust auth; `ACCRETE_TEST_PG_URL` overrides `postgres://postgres@127.0.0.1:5432/test`)
//! and fails, saying so, when it is not reachable. The test's database is created by the
//! service and dropped at the end, also when the test fails.

use crate::service_support::pg::ScratchDb;
use crate::service_support::*;
use serde_json::json;

async fn start_node(db: &ScratchDb, node: &str) -> TestServer {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut config = test_config(dir.path());
    config.work.database_url = db.url.clone();
    config.work.node_id = Some(node.into());
    match accrete_service::Service::start(config).await {
        Ok(service) => {
            let base = format!("http://{}", service.addr());
            TestServer { service, base, client: reqwest::Client::new(), dir }
        }
        Err(e) => panic!(
            "accrete serve on PostgreSQL did not start ({}: {e}); is the local PostgreSQL server \
             up? (`bash .ci/run` starts it, ACCRETE_TEST_PG_URL names another)",
            db.url
        ),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_nodes_on_one_postgres_database_run_a_sweep_once() {
    let db = ScratchDb::new("e2e");
    let a = start_node(&db, "pg-node-a").await;
    let b = start_node(&db, "pg-node-b").await;
    let (status, ready) = b.get("/readyz").await;
    assert_eq!(status, 200, "{ready}");

    let body = tiny_sweep(
        "pg v-b map",
        0.01,
        json!([{ "name": "v", "values": [10, 20] }, { "name": "b", "values": [0, 0.5] }]),
    );
    let created = a.client.post(a.url("/api/v1/sweeps")).header("Idempotency-Key", "pg-1").json(&body).send().await;
    let created: serde_json::Value = created.expect("POST").json().await.expect("JSON");
    assert_eq!(created["runs"], 4, "{created}");
    let id = created["id"].as_i64().unwrap();
    // The key is known to the other node too: same sweep, nothing new stored.
    let again = b.client.post(b.url("/api/v1/sweeps")).header("Idempotency-Key", "pg-1").json(&body).send().await;
    let again: serde_json::Value = again.expect("POST").json().await.expect("JSON");
    assert_eq!((again["id"].as_i64(), again["replayed"].as_bool()), (Some(id), Some(true)), "{again}");

    let sweep = b.wait_sweep(id, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    assert_eq!(sweep["counts"]["succeeded"], 4);
    assert_eq!(sweep["progress"], 1.0);

    // Every point computed exactly once, by its first attempt, on one of the two nodes.
    let all = runs(&a.client, &a.base, id).await;
    assert_eq!(all.len(), 4);
    for run in &all {
        assert_eq!(run["state"], "succeeded", "{run}");
        assert_eq!(run["attempt"], 1, "{run}");
        assert_eq!(run["result"]["computed_by"]["run_id"], run["id"], "{run}");
        let worker = run["worker_id"].as_str().unwrap_or_default();
        assert!(worker.starts_with("pg-node-a") || worker.starts_with("pg-node-b"), "{run}");
        assert!(run["result"]["q"].as_f64().unwrap().is_finite());
    }

    // The outcome map, read through the node that did not take the submission.
    let (status, map) = b.get(&format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b")).await;
    assert_eq!(status, 200, "{map}");
    let cells = map["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    for cell in cells {
        let run = all.iter().find(|r| r["id"] == cell["run_id"]).unwrap();
        assert_eq!(cell["class"], run["result"]["class"]);
        assert_eq!(cell["q"], run["result"]["q"]);
    }
    let metrics = b.client.get(b.url("/metrics")).send().await.unwrap().text().await.unwrap();
    assert!(metrics.contains("succeeded"), "{metrics}");

    a.service.shutdown().await;
    b.service.shutdown().await;
}
