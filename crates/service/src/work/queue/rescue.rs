//! Rescue: runs whose lease expired (their worker or the whole process died) go back to
//! the queue, counted as a failed attempt, or fail for good when the attempts are used up.
//! At start-up the runs this node left running are recovered at once instead of waiting
//! for their leases to run out.

use std::time::Duration;

use tokio::sync::watch;

use super::RetryPolicy;
use crate::storage::{now_millis, DynStore, FailureKind, FailureRecord, LeaseInfo, Millis, StoreResult};

async fn requeue(
    store: &DynStore,
    policy: &RetryPolicy,
    leases: Vec<LeaseInfo>,
    failure: FailureRecord,
    now: Millis,
    immediately: bool,
) -> StoreResult<usize> {
    let mut n = 0;
    for info in leases {
        let retry_at = policy.next_attempt(failure.kind, info.failures, info.max_attempts, now).map(|at| {
            if immediately {
                now
            } else {
                at
            }
        });
        // Fenced by the attempt we saw: if the worker came back meanwhile, nothing changes.
        if store.fail(info.lease, now, &failure, retry_at).await? {
            tracing::warn!(run = info.lease.run_id, attempt = info.lease.attempt, worker = ?info.worker_id, kind = %failure.kind, requeued = retry_at.is_some(), "rescued run");
            n += 1;
        }
    }
    Ok(n)
}

/// Re-queue every run whose lease expired before `now`. Returns how many were rescued.
pub async fn rescue_expired(store: &DynStore, policy: &RetryPolicy, now: Millis) -> StoreResult<usize> {
    let expired = store.expired_leases(now).await?;
    let failure = FailureRecord {
        kind: FailureKind::LeaseExpired,
        message: "the worker stopped heartbeating before its lease ran out".into(),
        diagnostics_json: None,
    };
    requeue(store, policy, expired, failure, now, false).await
}

/// Re-queue the runs that workers of `node_id` (a previous process of this node) left
/// running, available at once (at `now`).
pub async fn recover_node(store: &DynStore, policy: &RetryPolicy, node_id: &str, now: Millis) -> StoreResult<usize> {
    let left = store.leases_of(&format!("{node_id}:")).await?;
    let failure = FailureRecord {
        kind: FailureKind::WorkerLost,
        message: format!("the process on node {node_id} running this attempt stopped without finishing it"),
        diagnostics_json: None,
    };
    requeue(store, policy, left, failure, now, true).await
}

/// The periodic rescuer task.
pub struct Rescuer {
    /// Where the leases are kept.
    pub store: DynStore,
    /// How rescued runs are retried.
    pub policy: RetryPolicy,
    /// Time between looks.
    pub interval: Duration,
}

impl Rescuer {
    /// Look for expired leases every `interval` until shutdown; wake the workers when runs
    /// were put back.
    pub async fn run(self, wake: std::sync::Arc<tokio::sync::Notify>, mut shutdown: watch::Receiver<bool>) {
        loop {
            tokio::select! {
                _ = tokio::time::sleep(self.interval) => {}
                _ = shutdown.wait_for(|s| *s) => return,
            }
            match rescue_expired(&self.store, &self.policy, now_millis()).await {
                Ok(0) => {}
                Ok(_) => wake.notify_waiters(),
                Err(e) => tracing::warn!("rescuer: {e}"),
            }
        }
    }
}
