//! Claiming: take the oldest available pending run under a fresh lease.

use std::time::Duration;

use crate::storage::{Claim, DynStore, Millis, StoreResult};

/// Claim one run for `worker_id` at `now`, leased for `lease`. The store does it in a single
/// `UPDATE … RETURNING`, which also increments the attempt counter: the claim's attempt is
/// the fencing token every later write of this worker must present.
pub async fn claim(store: &DynStore, worker_id: &str, lease: Duration, now: Millis) -> StoreResult<Option<Claim>> {
    store.claim(worker_id, now, now + lease.as_millis() as i64).await
}
