//! What `server` (`accrete serve`) and `node` (`accrete work`) share to start and stop: why
//! a start failed, start-up recovery with this process's workers, rescuer and refinement
//! sweep-up, waiting for SIGINT or SIGTERM, and draining the tasks at shutdown.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{watch, Notify};
use tokio::task::JoinSet;

use crate::config::WorkConfig;
use crate::metrics::WorkerStats;
use crate::storage::{self, DynStore, StoreError};
use crate::work::artifacts::ArtifactSettings;
use crate::work::queue::{self, Rescuer, RetryPolicy};
use crate::work::refinement_step::SweepUp;
use crate::work::worker::{self, WorkerContext};

/// Why the service did not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// A setting is out of range or contradicts another.
    #[error("configuration: {0}")]
    Config(String),
    /// The database could not be opened or migrated.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// A file given to `--import` could not be read or stored.
    #[error("import: {0}")]
    Import(String),
    /// The listening address is taken or not ours.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address from `--bind`.
        addr: SocketAddr,
        /// What the operating system said.
        source: std::io::Error,
    },
}

/// Re-queue the runs a previous process of this node left running, then spawn
/// `config.workers` workers, the rescuer and the refinement sweep-up into `tasks`. They stop
/// when `shutdown` turns true (a running run gives its claim back first).
pub(crate) async fn spawn_workers(
    config: &WorkConfig,
    store: &DynStore,
    wake: Arc<Notify>,
    stats: Arc<WorkerStats>,
    artifacts: Arc<ArtifactSettings>,
    shutdown: watch::Receiver<bool>,
    tasks: &mut JoinSet<()>,
) -> Result<(), StartError> {
    if config.workers > 0 {
        artifacts.check_writable().map_err(StartError::Config)?;
    }
    let policy = RetryPolicy {
        base: Duration::from_secs_f64(config.retry_base_seconds),
        cap: Duration::from_secs_f64(config.retry_max_seconds),
    };
    let node_id = config.node_id();
    let recovered = queue::recover_node(store, &policy, &node_id, storage::now_millis()).await?;
    if recovered > 0 {
        tracing::warn!(recovered, node = %node_id, "re-queued runs a previous process left running");
    }
    let ctx = WorkerContext {
        store: store.clone(),
        node_id,
        threads_per_run: config.threads_per_run(),
        lease: config.lease(),
        heartbeat: config.heartbeat(),
        poll: config.poll(),
        policy,
        wake: wake.clone(),
        shutdown: shutdown.clone(),
        stats: stats.clone(),
        artifacts,
    };
    stats.workers.store(config.workers, Ordering::Relaxed);
    for index in 0..config.workers {
        tasks.spawn(worker::run_worker(ctx.clone(), index));
    }
    // Every process rescues and sweeps up: expired leases are re-queued, and refinement
    // steps taken, even when no API node is up.
    let rescuer = Rescuer { store: store.clone(), policy, interval: config.rescue_interval() };
    tasks.spawn(rescuer.run(wake.clone(), shutdown.clone()));
    let sweep_up = SweepUp { store: store.clone(), interval: config.rescue_interval() };
    tasks.spawn(sweep_up.run(wake, shutdown));
    Ok(())
}

/// Wait for `tasks` to finish, at most `grace`; then abandon them (their leases expire and
/// start-up recovery or a rescuer takes over).
pub(crate) async fn drain(tasks: &mut JoinSet<()>, grace: Duration) {
    let all = async { while tasks.join_next().await.is_some() {} };
    if tokio::time::timeout(grace, all).await.is_err() {
        tracing::warn!("shutdown grace period over; abandoning running tasks");
        tasks.abort_all();
    }
}

/// Until SIGINT or SIGTERM.
pub(crate) async fn wait_for_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = term => {}
    }
}
