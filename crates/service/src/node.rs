//! A worker node: this process's workers and rescuer on the shared database. `accrete
//! serve` starts them beside its HTTP server ([`spawn_workers`]); `accrete work` runs them
//! alone ([`WorkerNode`]), with no listener, for cluster jobs and worker pods. Both use the
//! same claim, heartbeat, fencing, retry and give-back code (`queue`, `worker`).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{watch, Notify};
use tokio::task::JoinSet;

use crate::artifacts::ArtifactSettings;
use crate::config::WorkConfig;
use crate::metrics::WorkerStats;
use crate::queue::{self, Rescuer, RetryPolicy};
use crate::server::StartError;
use crate::storage::{self, DynStore};
use crate::worker::{self, WorkerContext};

/// Re-queue the runs a previous process of this node left running, then spawn
/// `config.workers` workers and the rescuer into `tasks`. They stop when `shutdown` turns
/// true (a running run gives its claim back first).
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
    // Every process rescues: expired leases are re-queued even when no API node is up.
    let rescuer = Rescuer { store: store.clone(), policy, interval: config.rescue_interval() };
    tasks.spawn(rescuer.run(wake, shutdown));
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

/// A running worker-only process (`accrete work`).
pub struct WorkerNode {
    node_id: String,
    store: DynStore,
    shutdown: watch::Sender<bool>,
    tasks: JoinSet<()>,
    grace: Duration,
}

impl WorkerNode {
    /// Connect and migrate the database, recover this node's abandoned runs, and start the
    /// workers and the rescuer.
    pub async fn start(config: WorkConfig) -> Result<WorkerNode, StartError> {
        config.check().map_err(StartError::Config)?;
        if config.workers == 0 {
            return Err(StartError::Config("--workers must be at least 1 for `accrete work`".into()));
        }
        let store = storage::connect(&config.database_url()).await?;
        let (shutdown, shutdown_rx) = watch::channel(false);
        let mut tasks = JoinSet::new();
        // Nothing in this process submits work: idle workers find new runs by polling, and
        // the rescuer's wake-ups reach them through `wake`.
        let wake = Arc::new(Notify::new());
        let stats = Arc::new(WorkerStats::default());
        let artifacts = Arc::new(ArtifactSettings::of(&config));
        spawn_workers(&config, &store, wake, stats, artifacts, shutdown_rx, &mut tasks).await?;
        let node_id = config.node_id();
        tracing::info!(node = %node_id, workers = config.workers, threads_per_run = config.threads_per_run(), "accrete worker node started");
        Ok(WorkerNode { node_id, store, shutdown, tasks, grace: config.shutdown_grace() })
    }

    /// This node's name in its workers' ids.
    pub fn node_id(&self) -> &str {
        &self.node_id
    }

    /// The store the workers use.
    pub fn store(&self) -> &DynStore {
        &self.store
    }

    /// Stop claiming, stop running runs at their next step and give their claims back at
    /// once (re-queued without counting a failure); waits at most the grace period.
    pub async fn shutdown(mut self) {
        let _ = self.shutdown.send(true);
        drain(&mut self.tasks, self.grace).await;
    }
}

/// `accrete work`: run workers until SIGINT or SIGTERM, then give running claims back.
pub async fn work(config: WorkConfig) -> Result<(), StartError> {
    let workers = config.workers;
    let node = WorkerNode::start(config).await?;
    // One line on stdout that scripts (and the tests) can wait for.
    println!("accrete worker node {} running {workers} worker(s)", node.node_id());
    crate::server::wait_for_signal().await;
    tracing::info!("signal received: giving running claims back");
    node.shutdown().await;
    Ok(())
}
