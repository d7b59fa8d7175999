//! Workers: claim a run, compute it on a blocking thread (the kernel's own rayon pool,
//! never the async runtime's threads), heartbeat meanwhile, and write the outcome fenced
//! by the claim's attempt.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{watch, Notify};
use tracing::Instrument;

use super::artifacts::ArtifactSettings;
use super::engine::{self, Executed, ProgressCell};
use super::queue::{self, Heartbeat, RetryPolicy, RunControl, StopReason};
use super::refinement_step;
use crate::storage::{
    now_millis, Claim, Completion, DynStore, FailureKind, FailureRecord, Lease, Millis, NewArtifact, ResultRecord,
    StoreError, StoreResult,
};

/// What every worker of this process shares.
#[derive(Clone)]
pub struct WorkerContext {
    /// The queue.
    pub store: DynStore,
    /// This machine's name in worker ids.
    pub node_id: String,
    /// Threads each run computes with.
    pub threads_per_run: usize,
    /// How long a claim holds a run without a heartbeat.
    pub lease: Duration,
    /// Time between heartbeats.
    pub heartbeat: Duration,
    /// How long an idle worker waits before looking again.
    pub poll: Duration,
    /// How failed attempts are retried.
    pub policy: RetryPolicy,
    /// Poked when work may have appeared (a submission, a retry, a rescue).
    pub wake: Arc<Notify>,
    /// Turns true when the process shuts down.
    pub shutdown: watch::Receiver<bool>,
    /// This process's counters for `/metrics`.
    pub stats: Arc<crate::metrics::WorkerStats>,
    /// Which files to render and where to keep them.
    pub artifacts: Arc<ArtifactSettings>,
}

/// One worker: runs one simulation at a time until shutdown.
pub async fn run_worker(ctx: WorkerContext, index: usize) {
    let worker_id = format!("{}:{}:{index}", ctx.node_id, std::process::id());
    let mut shutdown = ctx.shutdown.clone();
    loop {
        if *shutdown.borrow() {
            return;
        }
        // Register for wake-ups before looking, so a submission in between is not missed.
        let woken = ctx.wake.notified();
        tokio::pin!(woken);
        woken.as_mut().enable();
        match queue::claim(&ctx.store, &worker_id, ctx.lease, now_millis()).await {
            Ok(Some(claim)) => {
                let span = tracing::info_span!("run", run = claim.run_id, attempt = claim.attempt);
                let sweep_id = claim.sweep_id;
                if let Err(e) = process(&ctx, claim).instrument(span).await {
                    tracing::error!(worker = %worker_id, "storage error while finishing a run: {e}");
                    tokio::time::sleep(ctx.poll).await;
                }
                // The sweep's last run may have ended: its refinement's next step.
                match refinement_step::advance(&ctx.store, sweep_id).await {
                    Ok(0) => {}
                    Ok(_) => ctx.wake.notify_waiters(),
                    Err(e) => tracing::warn!(sweep = sweep_id, "refinement step failed: {e}"),
                }
                continue;
            }
            Ok(None) => {}
            Err(e) => tracing::warn!(worker = %worker_id, "claim failed: {e}"),
        }
        tokio::select! {
            _ = &mut woken => {}
            _ = tokio::time::sleep(ctx.poll) => {}
            _ = shutdown.wait_for(|s| *s) => return,
        }
    }
}

async fn process(ctx: &WorkerContext, claim: Claim) -> StoreResult<()> {
    let lease = claim.lease();
    // Another sweep may have computed this scenario since this run was queued.
    if let Some(result_id) = ctx.store.find_result(&claim.scenario_hash).await? {
        ctx.store.complete(lease, now_millis(), Completion::Reused { result_id }).await?;
        return Ok(());
    }
    let scenario: accrete_runner::Scenario = match serde_json::from_str(&claim.scenario_json) {
        Ok(s) => s,
        Err(e) => {
            let failure = FailureRecord {
                kind: FailureKind::InvalidScenario,
                message: format!("stored scenario does not parse: {e}"),
                diagnostics_json: None,
            };
            ctx.store.fail(lease, now_millis(), &failure, None).await?;
            return Ok(());
        }
    };
    let (Executed { outcome, artifacts }, control) = compute(ctx, lease, scenario).await;
    let now = now_millis();
    match outcome {
        Ok(result) => store_result(ctx, lease, now, result, artifacts).await,
        Err(failure) if failure.kind == FailureKind::Cancelled => {
            match control.reason() {
                StopReason::Cancelled => {
                    ctx.store.mark_cancelled(lease, now).await?;
                    tracing::info!("cancelled");
                }
                StopReason::LeaseLost => tracing::info!("stopped: another attempt owns the run"),
                StopReason::Shutdown | StopReason::None => {
                    ctx.store.release(lease, now).await?;
                    tracing::info!("claim given back for shutdown");
                }
            }
            Ok(())
        }
        Err(failure) => {
            let retry_at = ctx.policy.next_attempt(failure.kind, claim.failures, claim.max_attempts, now);
            ctx.store.fail(lease, now, &failure, retry_at).await?;
            ctx.stats.run_failed(failure.kind);
            tracing::warn!(kind = %failure.kind, retry = retry_at.is_some(), "failed: {}", failure.message);
            if retry_at.is_some() {
                ctx.wake.notify_waiters();
            }
            Ok(())
        }
    }
}

/// Run the simulation on a blocking thread while a heartbeat keeps the lease; returns its
/// outcome and the stop flag (why it stopped, if it was stopped).
async fn compute(ctx: &WorkerContext, lease: Lease, scenario: accrete_runner::Scenario) -> (Executed, Arc<RunControl>) {
    let progress = Arc::new(ProgressCell::default());
    let control = Arc::new(RunControl::default());
    let (finished_tx, finished_rx) = watch::channel(false);
    let beat = Heartbeat {
        store: ctx.store.clone(),
        lease,
        interval: ctx.heartbeat,
        lease_length: ctx.lease,
        progress: progress.clone(),
        control: control.clone(),
    };
    let heartbeat = tokio::spawn(beat.run(finished_rx, ctx.shutdown.clone()));

    tracing::info!("started");
    let _busy = ctx.stats.busy();
    let threads = ctx.threads_per_run;
    let (p, c, settings) = (progress, control.clone(), ctx.artifacts.clone());
    let executed =
        tokio::task::spawn_blocking(move || engine::execute(&scenario, threads, p, &c.cancel, &settings)).await;
    let _ = finished_tx.send(true);
    let _ = heartbeat.await;
    let executed = executed.unwrap_or_else(|join| Executed {
        outcome: Err(FailureRecord {
            kind: FailureKind::Panic,
            message: format!("the run's thread died: {join}"),
            diagnostics_json: None,
        }),
        artifacts: Vec::new(),
    });
    (executed, control)
}

/// Store a computed result, then its artifacts.
async fn store_result(
    ctx: &WorkerContext,
    lease: Lease,
    now: Millis,
    result: ResultRecord,
    artifacts: Vec<NewArtifact>,
) -> StoreResult<()> {
    let seconds = result.wall_seconds;
    let (class, rate) = (result.class.clone(), result.particle_steps_per_second);
    let stored = match ctx.store.complete(lease, now, Completion::Computed(result)).await {
        Err(StoreError::Database(sqlx::Error::Database(refused))) => {
            // The database refused the result itself: every attempt would, so fail
            // now with the real reason instead of holding the run until its lease ends.
            let failure = FailureRecord {
                kind: FailureKind::InvalidResult,
                message: format!("the database refused the run's result: {refused}"),
                diagnostics_json: None,
            };
            ctx.store.fail(lease, now_millis(), &failure, None).await?;
            ctx.stats.run_failed(failure.kind);
            tracing::warn!("failed: {}", failure.message);
            return Ok(());
        }
        other => other?,
    };
    if !stored {
        tracing::warn!("finished, but the lease was lost meanwhile: result discarded");
        return Ok(());
    }
    ctx.stats.run_finished(&class, seconds, rate);
    tracing::info!(seconds, "succeeded");
    // After the result, not with it: a result never waits on (or is lost with) its
    // figures. Only the attempt that wrote the result attaches them.
    if !artifacts.is_empty() {
        let bytes: u64 = artifacts.iter().map(|a| a.size()).sum();
        let stored = ctx.store.put_artifacts(lease, &artifacts, now_millis()).await?;
        tracing::info!(stored, bytes, "artifacts kept");
    }
    Ok(())
}
