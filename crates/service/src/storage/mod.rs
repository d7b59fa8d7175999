//! Storage: every SQL statement of the service lives under this module, behind the
//! [`Store`] trait, so the API and the workers never see a database type. SQLite is the
//! default backend (one machine); PostgreSQL serves workers on many machines sharing one
//! database. Both run the same statements (`sql/`, one [`SqlStore`] generic over the
//! backend); `sqlite.rs` and `postgres.rs` only open the pools. [`connect`] picks one by
//! URL scheme.

mod attempts;
mod model;
pub mod postgres;
mod records;
mod sql;
pub mod sqlite;

use std::sync::Arc;

pub use attempts::*;
pub use model::*;
pub use records::*;
pub use sql::{Dialect, SqlStore};

/// Why a storage operation failed. Only database trouble: "not found" and state conflicts
/// are ordinary return values.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database refused or failed a statement.
    #[error("database: {0}")]
    Database(#[from] sqlx::Error),
    /// The schema could not be brought up to date.
    #[error("migration: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A stored value is not one the schema allows.
    #[error("stored data is corrupt: {0}")]
    Corrupt(String),
    /// The URL names neither SQLite nor PostgreSQL.
    #[error("unsupported database URL {0} (use sqlite://PATH or postgres://USER@HOST/DB)")]
    UnsupportedUrl(String),
    /// The database could not be opened or reached; the message names the file or host.
    #[error("{0}")]
    Open(String),
}

/// What storage operations return.
pub type StoreResult<T> = Result<T, StoreError>;

/// The storage interface of the service: [`SweepStore`] for what the API reads and changes,
/// [`QueueStore`] for what workers and the rescuer do. Queue operations that act on a
/// claimed run take a [`Lease`]: they only change the run while its attempt counter still
/// equals the lease's attempt, so a stale worker can never overwrite the outcome of a newer
/// attempt.
pub trait Store: SweepStore + QueueStore {}

impl<T: SweepStore + QueueStore> Store for T {}

/// Sweeps, runs, results and artifacts as the API sees them.
#[async_trait::async_trait]
pub trait SweepStore: Send + Sync + 'static {
    /// Cheap round trip, for readiness checks.
    async fn ping(&self) -> StoreResult<()>;

    /// Store a sweep and all its runs in one transaction. Runs whose scenario hash already
    /// has a result are stored as succeeded with that result. An idempotency key that is
    /// already known returns the existing sweep instead.
    async fn create_sweep(&self, sweep: NewSweep) -> StoreResult<Created>;
    /// Newest first; `before` is a sweep id cursor.
    async fn list_sweeps(&self, limit: u32, before: Option<i64>) -> StoreResult<Vec<SweepRow>>;
    /// One sweep; `None` if there is no such sweep.
    async fn get_sweep(&self, id: i64) -> StoreResult<Option<SweepRow>>;
    /// In id order; `after` is a run id cursor.
    async fn list_runs(
        &self,
        sweep_id: i64,
        state: Option<RunState>,
        limit: u32,
        after: Option<i64>,
    ) -> StoreResult<Vec<RunRow>>;
    /// One run with its result; `None` if there is no such run.
    async fn get_run(&self, id: i64) -> StoreResult<Option<RunRow>>;
    /// Every run of the sweep with the typed result columns, for outcome maps.
    async fn outcome_cells(&self, sweep_id: i64) -> StoreResult<Vec<OutcomeCell>>;
    /// Pending runs become cancelled; running runs are flagged and stop at their next step.
    async fn cancel_sweep(&self, id: i64, now: Millis) -> StoreResult<Option<CancelCounts>>;
    /// A failed or cancelled run goes back to the queue with a fresh retry budget.
    async fn retry_run(&self, id: i64, now: Millis) -> StoreResult<RetryOutcome>;
    /// Every failed run of the sweep goes back to the queue; `None` if no such sweep.
    async fn retry_failed(&self, sweep_id: i64, now: Millis) -> StoreResult<Option<u64>>;

    /// Sweeps whose refinement may take its next step: asked for, not finished, not
    /// cancelled, and none of their runs pending or running.
    async fn refinable_sweeps(&self) -> StoreResult<Vec<i64>>;
    /// One refinement step, in one transaction: store `runs` (or, when there are none, mark
    /// refinement finished) only if the sweep still has exactly `expected_runs` runs, none
    /// of them pending or running, and refinement is neither finished nor cancelled. Points
    /// already stored (by lattice key) are skipped, so repeating a step is harmless.
    async fn add_refined_points(
        &self,
        sweep_id: i64,
        expected_runs: u64,
        runs: &[NewRun],
        now: Millis,
    ) -> StoreResult<RefineWrite>;

    /// The database-wide gauges: runs per state, queue depth, results.
    async fn metrics(&self) -> StoreResult<MetricsSnapshot>;

    /// The sweep and all its runs with their results, as stored, in grid order; `None` if
    /// there is no such sweep.
    async fn export_sweep(&self, id: i64) -> StoreResult<Option<(SweepRecord, Vec<RunRecord>)>>;
    /// Store an exported sweep, in one transaction, merging with what is here: the sweep
    /// (matched by request hash and submission time), its results (by scenario hash) and
    /// its runs (by lattice key or grid index). Nothing stored is overwritten except a run
    /// without a result, which takes the imported one. Importing twice changes nothing.
    async fn import_sweep(&self, sweep: &SweepRecord, runs: &[RunRecord], now: Millis) -> StoreResult<ImportReport>;

    /// The artifacts of a result, by name.
    async fn list_artifacts(&self, result_id: i64) -> StoreResult<Vec<ArtifactInfo>>;
    /// One artifact of a result, with its bytes when they are in the database.
    async fn get_artifact(&self, result_id: i64, name: &str) -> StoreResult<Option<Artifact>>;
}

/// The job queue: claim, heartbeat, record the outcome, rescue.
#[async_trait::async_trait]
pub trait QueueStore: Send + Sync + 'static {
    /// Claim the oldest available pending run in one statement, leasing it until
    /// `lease_until`. Increments the attempt counter (the fencing token).
    async fn claim(&self, worker_id: &str, now: Millis, lease_until: Millis) -> StoreResult<Option<Claim>>;
    /// Extend the lease and record progress. `Lost` when the lease is no longer ours.
    async fn heartbeat(
        &self,
        lease: Lease,
        now: Millis,
        lease_until: Millis,
        progress: f64,
    ) -> StoreResult<HeartbeatReply>;
    /// Id of the result computed for this scenario hash, if any.
    async fn find_result(&self, scenario_hash: &str) -> StoreResult<Option<i64>>;
    /// Record success. `false` (and nothing written) if the lease is stale.
    async fn complete(&self, lease: Lease, now: Millis, outcome: Completion) -> StoreResult<bool>;
    /// Record a failed attempt: back to pending at `retry_at`, or failed for good if `None`.
    async fn fail(
        &self,
        lease: Lease,
        now: Millis,
        failure: &FailureRecord,
        retry_at: Option<Millis>,
    ) -> StoreResult<bool>;
    /// The run stopped because its cancellation was requested.
    async fn mark_cancelled(&self, lease: Lease, now: Millis) -> StoreResult<bool>;
    /// Give the claim back without counting a failure (graceful shutdown).
    async fn release(&self, lease: Lease, now: Millis) -> StoreResult<bool>;
    /// Running runs whose lease expired before `now` (their worker died or hangs).
    async fn expired_leases(&self, now: Millis) -> StoreResult<Vec<LeaseInfo>>;
    /// Running runs held by workers whose id starts with `worker_prefix` (this node's
    /// previous process, at start-up).
    async fn leases_of(&self, worker_prefix: &str) -> StoreResult<Vec<LeaseInfo>>;

    /// Keep the artifacts of the result this lease computed (a run that completed with a
    /// result another run wrote first stores none). Returns how many were stored; names
    /// already stored for the result are kept as they are.
    async fn put_artifacts(&self, lease: Lease, artifacts: &[NewArtifact], now: Millis) -> StoreResult<u64>;
}

/// The store as the API and the workers hold it.
pub type DynStore = Arc<dyn Store>;

/// Open (creating if needed) and migrate the database named by `url`.
pub async fn connect(url: &str) -> StoreResult<DynStore> {
    if url.starts_with("postgres://") || url.starts_with("postgresql://") {
        Ok(Arc::new(postgres::connect(url).await?))
    } else if url.starts_with("sqlite:") {
        Ok(Arc::new(sqlite::connect(url).await?))
    } else {
        Err(StoreError::UnsupportedUrl(url.to_string()))
    }
}
