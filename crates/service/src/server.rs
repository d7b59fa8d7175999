//! Starting and stopping the service (`accrete serve`): database, imports, start-up
//! recovery and this process's workers (`lifecycle`), and the HTTP server, with an orderly
//! shutdown that gives running claims back.

use std::net::SocketAddr;
use std::sync::Arc;

use tokio::net::TcpListener;
use tokio::sync::{watch, Notify};
use tokio::task::JoinSet;

use crate::api::{self, AppState};
use crate::config::Config;
use crate::http::{self, ConnectionLimits};
use crate::lifecycle::{drain, spawn_workers, wait_for_signal, StartError};
use crate::metrics::WorkerStats;
use crate::storage::{self, DynStore};
use crate::work::artifacts::ArtifactSettings;

/// A running service.
pub struct Service {
    addr: SocketAddr,
    store: DynStore,
    shutdown: watch::Sender<bool>,
    tasks: JoinSet<()>,
    grace: std::time::Duration,
}

impl Service {
    /// Connect and migrate the database, recover this node's abandoned runs, and start the
    /// workers, the rescuer and the HTTP server (port 0 picks a free port: see [`addr`]).
    ///
    /// [`addr`]: Service::addr
    pub async fn start(config: Config) -> Result<Service, StartError> {
        config.check().map_err(StartError::Config)?;
        let store = storage::connect(&config.database_url()).await?;
        import_all(&store, &config.import).await?;
        let listener =
            TcpListener::bind(config.bind).await.map_err(|source| StartError::Bind { addr: config.bind, source })?;
        let addr = listener.local_addr().map_err(|source| StartError::Bind { addr: config.bind, source })?;

        let (shutdown, shutdown_rx) = watch::channel(false);
        let wake = Arc::new(Notify::new());
        let stats = Arc::new(WorkerStats::default());
        let mut tasks = JoinSet::new();
        let artifacts = Arc::new(ArtifactSettings::of(&config.work));

        spawn_workers(
            &config.work,
            &store,
            wake.clone(),
            stats.clone(),
            artifacts.clone(),
            shutdown_rx.clone(),
            &mut tasks,
        )
        .await?;

        let app = router(&config, store.clone(), wake, stats);
        let open_files = http::raise_open_file_limit();
        let limits = ConnectionLimits {
            max_connections: http::connection_cap(config.max_connections, open_files),
            header_timeout: config.header_timeout(),
        };
        tracing::info!(max_connections = limits.max_connections, open_files, "connection limits");
        tasks.spawn(http::serve(listener, app, limits, shutdown_rx));
        tracing::info!(%addr, workers = config.work.workers, threads_per_run = config.threads_per_run(), "accrete service started");
        Ok(Service { addr, store, shutdown, tasks, grace: config.shutdown_grace() })
    }

    /// The address it listens on (the port chosen when `--bind` gave 0).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Its store.
    pub fn store(&self) -> &DynStore {
        &self.store
    }

    /// Stop claiming, stop running runs at their next step and give their claims back,
    /// finish open HTTP requests; waits at most the configured grace period (after that,
    /// leases expire and start-up recovery or the rescuer takes over).
    pub async fn shutdown(mut self) {
        let _ = self.shutdown.send(true);
        drain(&mut self.tasks, self.grace).await;
    }
}

/// The HTTP API on `store` with the configuration's limits, without workers or a listener:
/// what [`Service::start`] serves, and what in-process tests call with `oneshot`.
pub fn router(config: &Config, store: DynStore, wake: Arc<Notify>, stats: Arc<WorkerStats>) -> axum::Router {
    api::router(AppState::new(config, store, wake, stats))
}

/// Load every export named by `--import` (a directory: its `*.jsonl[.gz]` files).
async fn import_all(store: &DynStore, paths: &[std::path::PathBuf]) -> Result<(), StartError> {
    for path in paths {
        let files =
            crate::transfer::files_in(path).map_err(|e| StartError::Import(format!("{}: {e}", path.display())))?;
        for file in files {
            let (_, report) =
                crate::transfer::import_file(store, &file).await.map_err(|e| StartError::Import(e.to_string()))?;
            tracing::info!(
                file = %file.display(),
                sweep = report.sweep_id,
                runs_added = report.runs_added,
                results_added = report.results_added,
                "imported"
            );
        }
    }
    Ok(())
}

/// `accrete serve`: run until SIGINT or SIGTERM, then shut down gracefully.
pub async fn serve(config: Config) -> Result<(), StartError> {
    let service = Service::start(config).await?;
    // One line on stdout that scripts (and the crash tests) can wait for.
    println!("accrete service listening on http://{}", service.addr());
    wait_for_signal().await;
    tracing::info!("shutting down");
    service.shutdown().await;
    Ok(())
}
