//! Queue mechanics against a real SQLite file, through the `Store` trait only (the checks
//! live in `queue_checks/`, shared with the PostgreSQL backend's tests).

use crate::queue_checks;
use accrete_service::storage::*;

async fn store() -> (tempfile::TempDir, DynStore) {
    let dir = tempfile::tempdir().unwrap();
    let s = connect(&url(&dir)).await.unwrap();
    (dir, s)
}

fn url(dir: &tempfile::TempDir) -> String {
    format!("sqlite://{}", dir.path().join("q.db").display())
}

#[tokio::test]
async fn claims_are_exclusive_and_a_stale_attempt_cannot_write() {
    let (_dir, s) = store().await;
    queue_checks::claims_are_exclusive_and_a_stale_attempt_cannot_write(&s).await;
}

#[tokio::test]
async fn retry_budget_release_and_startup_recovery() {
    let (_dir, s) = store().await;
    queue_checks::retry_budget_release_and_startup_recovery(&s).await;
}

#[tokio::test]
async fn known_hashes_are_reused_and_idempotency_keys_dedupe() {
    let (_dir, s) = store().await;
    queue_checks::known_hashes_are_reused_and_idempotency_keys_dedupe(&s).await;
}

#[tokio::test]
async fn a_cancelled_run_is_never_claimed_again() {
    let (_dir, s) = store().await;
    queue_checks::a_cancelled_run_is_never_claimed_again(&s).await;
}

#[tokio::test]
async fn artifacts_are_kept_per_result() {
    let (_dir, s) = store().await;
    queue_checks::artifacts_are_kept_per_result(&s).await;
}

/// Several stores on one file stand for several processes on one machine.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn concurrent_claimers_never_share_a_run() {
    let (dir, first) = store().await;
    let mut stores = vec![first];
    for _ in 1..3 {
        stores.push(connect(&url(&dir)).await.unwrap());
    }
    queue_checks::concurrent_claimers_never_share_a_run(&stores).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn stale_attempts_racing_newer_ones_never_overwrite_them() {
    let (dir, a) = store().await;
    let b = connect(&url(&dir)).await.unwrap();
    queue_checks::stale_attempts_racing_newer_ones_never_overwrite_them(&a, &b).await;
}
