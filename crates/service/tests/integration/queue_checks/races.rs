//! Races between stores standing for separate processes (or machines): many claimers at
//! once, and stale attempts writing while newer attempts of the same runs complete.

use std::collections::{HashMap, HashSet};

use accrete_service::storage::*;
use accrete_service::work::queue;

use super::{result, sweep, POLICY};

/// Claim everything with several claimers on each store at once: every run is handed out
/// exactly once, each at its first attempt.
pub async fn concurrent_claimers_never_share_a_run(stores: &[DynStore]) {
    const RUNS: u32 = 120;
    stores[0].create_sweep(sweep(RUNS, "race")).await.unwrap();
    let mut tasks = tokio::task::JoinSet::new();
    for (i, s) in stores.iter().enumerate() {
        for j in 0..4 {
            let s = s.clone();
            tasks.spawn(async move {
                let worker = format!("n{i}:1:{j}");
                let mut got = Vec::new();
                loop {
                    let now = now_millis();
                    match s.claim(&worker, now, now + 60_000).await.unwrap() {
                        Some(c) => got.push((c.run_id, c.attempt, worker.clone())),
                        None => return got,
                    }
                }
            });
        }
    }
    let mut claimed = Vec::new();
    while let Some(got) = tasks.join_next().await {
        claimed.extend(got.unwrap());
    }
    let ids: HashSet<i64> = claimed.iter().map(|c| c.0).collect();
    assert_eq!(claimed.len(), RUNS as usize, "every run claimed once: {claimed:?}");
    assert_eq!(ids.len(), RUNS as usize, "no run claimed twice");
    assert!(claimed.iter().all(|c| c.1 == 1), "first attempts only");
    // The database agrees: every run is running under the worker that claimed it.
    let workers: HashSet<&str> = claimed.iter().map(|c| c.2.as_str()).collect();
    assert!(workers.len() > 1, "the claims were spread over several claimers");
    for (run_id, attempt, worker) in claimed.iter().step_by(7) {
        let run = stores[0].get_run(*run_id).await.unwrap().unwrap();
        assert_eq!((run.state, run.attempt), (RunState::Running, *attempt));
        assert_eq!(run.worker_id.as_deref(), Some(worker.as_str()));
    }
    assert_eq!(stores[0].metrics().await.unwrap().counts.running, RUNS as u64);
}

/// Every run is claimed under a lease that has already run out. On `stale`, the old
/// attempts try to complete while, on `fresh`, the rescuer re-queues them and newer
/// attempts claim and complete them. Whatever the interleaving, each run gets exactly one
/// successful completion, and the stored result is that of the attempt that made it.
pub async fn stale_attempts_racing_newer_ones_never_overwrite_them(stale: &DynStore, fresh: &DynStore) {
    const RUNS: u32 = 40;
    stale.create_sweep(sweep(RUNS, "stale")).await.unwrap();
    let now = now_millis();
    let mut old = Vec::new();
    while let Some(c) = stale.claim("old:1:0", now, now - 1).await.unwrap() {
        old.push(c);
    }
    assert_eq!(old.len(), RUNS as usize);

    let stale_task = {
        let s = stale.clone();
        let old = old.clone();
        tokio::spawn(async move {
            let mut wins = Vec::new();
            for c in old {
                let mut r = result(&c.scenario_hash);
                r.class = "stale".into();
                if s.complete(c.lease(), now_millis(), Completion::Computed(r)).await.unwrap() {
                    wins.push((c.run_id, c.attempt));
                }
                tokio::task::yield_now().await;
            }
            wins
        })
    };
    let fresh_task = {
        let s = fresh.clone();
        tokio::spawn(async move {
            let mut wins = Vec::new();
            loop {
                queue::rescue_expired(&s, &POLICY, now_millis()).await.unwrap();
                let now = now_millis();
                while let Some(c) = s.claim("new:1:0", now, now + 60_000).await.unwrap() {
                    let mut r = result(&c.scenario_hash);
                    r.class = "fresh".into();
                    if s.complete(c.lease(), now_millis(), Completion::Computed(r)).await.unwrap() {
                        wins.push((c.run_id, c.attempt));
                    }
                }
                let counts = s.metrics().await.unwrap().counts;
                if counts.pending == 0 && counts.running == 0 {
                    return wins;
                }
            }
        })
    };
    let stale_wins = stale_task.await.unwrap();
    let fresh_wins = fresh_task.await.unwrap();

    let mut winner: HashMap<i64, i64> = HashMap::new();
    for (run_id, attempt) in stale_wins.iter().chain(&fresh_wins) {
        assert!(winner.insert(*run_id, *attempt).is_none(), "run {run_id} completed twice");
    }
    assert_eq!(winner.len(), RUNS as usize, "every run completed once");
    assert!(stale_wins.iter().all(|w| w.1 == 1) && fresh_wins.iter().all(|w| w.1 >= 2));
    for c in &old {
        let run = stale.get_run(c.run_id).await.unwrap().unwrap();
        assert_eq!(run.state, RunState::Succeeded);
        let r = run.result.expect("a result");
        let attempt = winner[&c.run_id];
        assert_eq!((r.run_id, r.attempt), (c.run_id, attempt), "the result is the winner's");
        assert_eq!(r.record.class, if attempt == 1 { "stale" } else { "fresh" });
        // A run whose old attempt lost was rescued: that lost lease counted once.
        assert_eq!(run.failures, if attempt == 1 { 0 } else { 1 });
    }
    let m = stale.metrics().await.unwrap();
    assert_eq!((m.counts.succeeded, m.results), (RUNS as u64, RUNS as u64), "one result per run");
}
