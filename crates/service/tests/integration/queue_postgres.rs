//! Queue mechanics on the PostgreSQL backend: the same checks as `queue_sqlite.rs`
//! (`queue_checks/`), each test on a database of its own on the local server, plus races
//! between several stores standing for worker processes on several machines. These tests
//! fail, saying why, when PostgreSQL is not reachable.

use crate::queue_checks;
use crate::queue_checks::pg::ScratchDb;

#[tokio::test]
async fn claims_are_exclusive_and_a_stale_attempt_cannot_write() {
    let db = ScratchDb::new();
    let s = db.store().await;
    queue_checks::claims_are_exclusive_and_a_stale_attempt_cannot_write(&s).await;
}

#[tokio::test]
async fn retry_budget_release_and_startup_recovery() {
    let db = ScratchDb::new();
    let s = db.store().await;
    queue_checks::retry_budget_release_and_startup_recovery(&s).await;
}

#[tokio::test]
async fn known_hashes_are_reused_and_idempotency_keys_dedupe() {
    let db = ScratchDb::new();
    let s = db.store().await;
    queue_checks::known_hashes_are_reused_and_idempotency_keys_dedupe(&s).await;
}

#[tokio::test]
async fn a_cancelled_run_is_never_claimed_again() {
    let db = ScratchDb::new();
    let s = db.store().await;
    queue_checks::a_cancelled_run_is_never_claimed_again(&s).await;
}

#[tokio::test]
async fn artifacts_are_kept_per_result() {
    let db = ScratchDb::new();
    let s = db.store().await;
    queue_checks::artifacts_are_kept_per_result(&s).await;
}

/// Four stores (four connection pools) stand for four machines, four claimers each.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn concurrent_claimers_never_share_a_run() {
    let db = ScratchDb::new();
    let mut stores = Vec::new();
    for _ in 0..4 {
        stores.push(db.store().await);
    }
    queue_checks::concurrent_claimers_never_share_a_run(&stores).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn stale_attempts_racing_newer_ones_never_overwrite_them() {
    let db = ScratchDb::new();
    let (a, b) = (db.store().await, db.store().await);
    queue_checks::stale_attempts_racing_newer_ones_never_overwrite_them(&a, &b).await;
}

/// Concurrent submissions with one idempotency key from several processes make one sweep.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn one_idempotency_key_submitted_at_once_makes_one_sweep() {
    use accrete_service::storage::Created;
    let db = ScratchDb::new();
    let mut tasks = tokio::task::JoinSet::new();
    for _ in 0..4 {
        let s = db.store().await;
        tasks.spawn(async move {
            let mut keyed = queue_checks::sweep(3, "k");
            keyed.idempotency_key = Some("same".into());
            s.create_sweep(keyed).await.unwrap()
        });
    }
    let mut created = Vec::new();
    while let Some(c) = tasks.join_next().await {
        created.push(c.unwrap());
    }
    let new: Vec<i64> = created
        .iter()
        .filter_map(|c| if let Created::New { sweep_id, .. } = c { Some(*sweep_id) } else { None })
        .collect();
    assert_eq!(new.len(), 1, "{created:?}");
    assert!(created.iter().all(|c| matches!(c, Created::New { .. }) || *c == Created::Existing { sweep_id: new[0] }));
    let s = db.store().await;
    assert_eq!(s.list_sweeps(10, None).await.unwrap().len(), 1);
    assert_eq!(s.metrics().await.unwrap().counts.pending, 3);
}

/// Processes starting together on a fresh database: one creates it, sqlx's migration lock
/// serialises the schema, and every process connects.
#[tokio::test(flavor = "multi_thread", worker_threads = 3)]
async fn several_processes_create_and_migrate_one_database_at_once() {
    let db = ScratchDb::new();
    let starts: Vec<_> = (0..3)
        .map(|_| {
            let url = db.url.clone();
            tokio::spawn(async move { accrete_service::storage::connect(&url).await })
        })
        .collect();
    for start in starts {
        let s = start.await.unwrap().expect("each process connects and migrates");
        s.ping().await.unwrap();
    }
}
