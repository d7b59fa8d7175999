//! A worker node (`accrete work`): this process's workers, rescuer and refinement sweep-up
//! on the shared database, with no listener, for cluster jobs and worker pods. `accrete
//! serve` starts the same tasks beside its HTTP server; both go through
//! `lifecycle::spawn_workers`, so they share the claim, heartbeat, fencing, retry and
//! give-back code (`work`).

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{watch, Notify};
use tokio::task::JoinSet;

use crate::config::WorkConfig;
use crate::lifecycle::{drain, spawn_workers, wait_for_signal, StartError};
use crate::metrics::WorkerStats;
use crate::storage::{self, DynStore};
use crate::work::artifacts::ArtifactSettings;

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
    wait_for_signal().await;
    tracing::info!("signal received: giving running claims back");
    node.shutdown().await;
    Ok(())
}
