//! The queue mechanics checks, written once against the `Store` trait and run by
//! `queue_sqlite.rs` and `queue_postgres.rs` on each backend: claim, fencing by attempt,
//! heartbeats, rescue of expired leases, recovery at start-up, release on shutdown, retry
//! budget, result reuse, idempotency, and races between many claimers and stale attempts.
//! No simulation runs here: the results written are plain records, which is all these
//! mechanics look at.
// Each test target (the two backends' queue tests, the API schema test) uses a part.
#![allow(dead_code, unused_imports)]

mod artifacts;
pub mod pg;
mod races;

use std::time::Duration;

use accrete_service::storage::*;
use accrete_service::work::queue::{self, RetryPolicy};

pub use artifacts::*;
pub use races::*;

pub fn sweep(points: u32, hash_prefix: &str) -> NewSweep {
    NewSweep {
        name: "t".into(),
        request_json: "{}".into(),
        base_json: "{}".into(),
        axes_json: r#"[{"name":"v","values":[]}]"#.into(),
        idempotency_key: None,
        request_hash: "h".into(),
        max_attempts: 2,
        created_at: now_millis() - 1000,
        runs: (0..points)
            .map(|k| NewRun {
                point_index: k,
                params_json: format!(r#"{{"v":{k}}}"#),
                scenario_json: "{}".into(),
                scenario_hash: format!("{hash_prefix}{k}"),
                level: 0,
                point_key: None,
            })
            .collect(),
        refine_json: None,
    }
}

pub fn result(hash: &str) -> ResultRecord {
    ResultRecord {
        scenario_hash: hash.into(),
        code_version: "test".into(),
        class: "sticking".into(),
        q: 0.5,
        fragment_count: 1,
        largest_remnant_mass_fraction: 1.0,
        largest_remnant_density: 120.0,
        wall_seconds: 0.1,
        particle_steps_per_second: 1e6,
        result_json: "{}".into(),
        sub_label: Some("perfect_sticking".into()),
        settled: Some(true),
    }
}

pub const POLICY: RetryPolicy = RetryPolicy { base: Duration::from_millis(0), cap: Duration::from_millis(0) };

/// Two claims never get the same run; a rescued run's old attempt can write nothing.
pub async fn claims_are_exclusive_and_a_stale_attempt_cannot_write(s: &DynStore) {
    let Created::New { sweep_id, runs, .. } = s.create_sweep(sweep(2, "a")).await.unwrap() else { panic!() };
    assert_eq!(runs, 2);
    let now = now_millis();
    let a = s.claim("n:1:0", now, now + 10).await.unwrap().unwrap();
    let b = s.claim("n:1:1", now, now + 60_000).await.unwrap().unwrap();
    assert_ne!(a.run_id, b.run_id, "two claims never get the same run");
    assert!(s.claim("n:1:2", now, now + 10).await.unwrap().is_none(), "nothing left");
    assert_eq!(a.attempt, 1);

    // a's lease expires; the rescuer re-queues it and another worker claims attempt 2.
    let now = now + 20;
    assert_eq!(queue::rescue_expired(s, &POLICY, now).await.unwrap(), 1);
    let again = s.claim("n:2:0", now, now + 60_000).await.unwrap().unwrap();
    assert_eq!((again.run_id, again.attempt), (a.run_id, 2));

    // The old attempt wakes up: its heartbeat says Lost and none of its writes land.
    assert_eq!(s.heartbeat(a.lease(), now, now + 10, 0.5).await.unwrap(), HeartbeatReply::Lost);
    assert!(!s.complete(a.lease(), now, Completion::Computed(result(&a.scenario_hash))).await.unwrap());
    let f = FailureRecord { kind: FailureKind::Panic, message: "m".into(), diagnostics_json: None };
    assert!(!s.fail(a.lease(), now, &f, None).await.unwrap());
    assert!(!s.release(a.lease(), now).await.unwrap());
    assert!(s.find_result(&a.scenario_hash).await.unwrap().is_none(), "no result from the stale attempt");

    // The current attempt writes its result once.
    assert!(s.complete(again.lease(), now, Completion::Computed(result(&again.scenario_hash))).await.unwrap());
    assert!(!s.complete(again.lease(), now, Completion::Computed(result(&again.scenario_hash))).await.unwrap());
    let run = s.get_run(again.run_id).await.unwrap().unwrap();
    assert_eq!(run.state, RunState::Succeeded);
    let r = run.result.unwrap();
    assert_eq!((r.run_id, r.attempt), (again.run_id, 2));
    assert_eq!(run.failures, 1, "the lost lease counted once");
    assert_eq!(s.metrics().await.unwrap().results, 1);
    let swept = s.get_sweep(sweep_id).await.unwrap().unwrap();
    assert_eq!((swept.counts.succeeded, swept.counts.running), (1, 1));
}

/// Retry budget, manual retry, release on shutdown and start-up recovery of a node.
pub async fn retry_budget_release_and_startup_recovery(s: &DynStore) {
    s.create_sweep(sweep(1, "b")).await.unwrap();
    let f = FailureRecord { kind: FailureKind::Panic, message: "boom".into(), diagnostics_json: None };
    // max_attempts = 2: the first panic is retried, the second is final.
    let now = now_millis();
    let c1 = s.claim("n:1:0", now, now + 60_000).await.unwrap().unwrap();
    let at = POLICY.next_attempt(f.kind, c1.failures, c1.max_attempts, now);
    assert!(at.is_some());
    assert!(s.fail(c1.lease(), now, &f, at).await.unwrap());
    let c2 = s.claim("n:1:0", now, now + 60_000).await.unwrap().unwrap();
    assert_eq!((c2.attempt, c2.failures), (2, 1));
    assert_eq!(POLICY.next_attempt(f.kind, c2.failures, c2.max_attempts, now), None);
    assert!(s.fail(c2.lease(), now, &f, None).await.unwrap());
    let run = s.get_run(c2.run_id).await.unwrap().unwrap();
    assert_eq!((run.state, run.error_kind.as_deref()), (RunState::Failed, Some("panic")));

    // A manual retry gives a fresh budget; a shutdown release is not a failure.
    assert_eq!(s.retry_run(run.id, now).await.unwrap(), RetryOutcome::Requeued);
    assert_eq!(s.retry_run(run.id, now).await.unwrap(), RetryOutcome::NotRetryable(RunState::Pending));
    let c3 = s.claim("n:1:0", now, now + 60_000).await.unwrap().unwrap();
    assert!(s.release(c3.lease(), now).await.unwrap());
    let run = s.get_run(c3.run_id).await.unwrap().unwrap();
    assert_eq!((run.state, run.failures, run.attempt), (RunState::Pending, 0, 3));

    // A process of node "n" dies holding the run; at start-up "n" recovers it at once,
    // while runs of other nodes are left to their own leases.
    let c4 = s.claim("n:77:0", now, now + 60_000).await.unwrap().unwrap();
    assert_eq!(queue::recover_node(s, &POLICY, "other", now).await.unwrap(), 0);
    assert_eq!(queue::recover_node(s, &POLICY, "n", now).await.unwrap(), 1);
    let run = s.get_run(c4.run_id).await.unwrap().unwrap();
    assert_eq!((run.state, run.error_kind.as_deref()), (RunState::Pending, Some("worker_lost")));
}

/// Known scenario hashes are answered from the stored result; idempotency keys dedupe.
pub async fn known_hashes_are_reused_and_idempotency_keys_dedupe(s: &DynStore) {
    s.create_sweep(sweep(1, "c")).await.unwrap();
    let now = now_millis();
    let c = s.claim("n:1:0", now, now + 60_000).await.unwrap().unwrap();
    assert!(s.complete(c.lease(), now, Completion::Computed(result("c0"))).await.unwrap());
    // A second sweep with the same hash is answered from the stored result.
    let Created::New { reused, .. } = s.create_sweep(sweep(2, "c")).await.unwrap() else { panic!() };
    assert_eq!(reused, 1);
    assert_eq!(s.metrics().await.unwrap().counts.pending, 1);

    let mut keyed = sweep(1, "d");
    keyed.idempotency_key = Some("k".into());
    let Created::New { sweep_id, .. } = s.create_sweep(keyed.clone()).await.unwrap() else { panic!() };
    assert_eq!(s.create_sweep(keyed.clone()).await.unwrap(), Created::Existing { sweep_id });
    keyed.request_hash = "other".into();
    assert_eq!(s.create_sweep(keyed).await.unwrap(), Created::KeyConflict { sweep_id });
}

/// A cancelled run is never claimed again, whichever path puts a failed attempt back:
/// the rescuer (expired lease), start-up recovery of a node, or a retryable failure the
/// worker reports itself. Only a person's retry queues it again.
pub async fn a_cancelled_run_is_never_claimed_again(s: &DynStore) {
    let Created::New { sweep_id, .. } = s.create_sweep(sweep(3, "x")).await.unwrap() else { panic!() };
    let now = now_millis();
    let expiring = s.claim("a:1:0", now, now + 10).await.unwrap().unwrap();
    let orphaned = s.claim("n:77:0", now, now + 60_000).await.unwrap().unwrap();
    let panicking = s.claim("b:1:0", now, now + 60_000).await.unwrap().unwrap();
    let counts = s.cancel_sweep(sweep_id, now).await.unwrap().unwrap();
    assert_eq!((counts.cancelled, counts.stopping), (0, 3));

    let later = now + 20;
    assert_eq!(queue::rescue_expired(s, &POLICY, later).await.unwrap(), 1);
    assert_eq!(queue::recover_node(s, &POLICY, "n", later).await.unwrap(), 1);
    let f = FailureRecord { kind: FailureKind::Panic, message: "boom".into(), diagnostics_json: None };
    let at = POLICY.next_attempt(f.kind, panicking.failures, panicking.max_attempts, later);
    assert!(at.is_some(), "a panic would be retried");
    assert!(s.fail(panicking.lease(), later, &f, at).await.unwrap());

    assert!(s.claim("c:1:0", later + 1000, later + 60_000).await.unwrap().is_none(), "nothing to claim");
    for c in [&expiring, &orphaned, &panicking] {
        let run = s.get_run(c.run_id).await.unwrap().unwrap();
        assert_eq!(run.state, RunState::Cancelled, "run {} went back to the queue", c.run_id);
        assert!(run.finished_at.is_some());
    }
    let swept = s.get_sweep(sweep_id).await.unwrap().unwrap();
    assert_eq!((swept.counts.cancelled, swept.counts.pending, swept.counts.running), (3, 0, 0));

    // A person's retry is meant: the run runs again, and its claim is not told to stop.
    assert_eq!(s.retry_run(expiring.run_id, later).await.unwrap(), RetryOutcome::Requeued);
    let again = s.claim("c:1:0", later, later + 60_000).await.unwrap().unwrap();
    assert_eq!(again.run_id, expiring.run_id);
    let beat = s.heartbeat(again.lease(), later, later + 60_000, 0.1).await.unwrap();
    assert_eq!(beat, HeartbeatReply::Held { cancel_requested: false });
}
