//! SQLite backend. WAL journal, busy timeout and foreign keys are set on every connection
//! (sqlx applies connect options per connection). All writes go through one pool with a
//! single connection — the one writer path — so claims, heartbeats and result writes queue
//! up in-process instead of racing for SQLite's write lock; multi-statement writes begin
//! with `BEGIN IMMEDIATE` so a second process on the same file waits (busy timeout) rather
//! than failing on a lock upgrade. Reads use a separate pool and never block on WAL.

mod artifacts;
mod queue;
mod rows;
mod sweeps;

use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous};
use sqlx::Sqlite;

use super::*;

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/sqlite");

pub struct SqliteStore {
    writer: SqlitePool,
    reader: SqlitePool,
}

impl SqliteStore {
    pub async fn connect(url: &str) -> StoreResult<Self> {
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(Duration::from_secs(30))
            .foreign_keys(true);
        let in_memory = url.contains(":memory:") || url.contains("mode=memory");
        if !in_memory {
            check_directory(options.get_filename())?;
        }
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            // An in-memory database lives only as long as its connection.
            .min_connections(if in_memory { 1 } else { 0 })
            .idle_timeout(if in_memory { None } else { Some(Duration::from_secs(600)) })
            .max_lifetime(if in_memory { None } else { Some(Duration::from_secs(3600)) })
            .connect_with(options.clone())
            .await?;
        MIGRATOR.run(&writer).await?;
        // Separate read connections would see a different in-memory database.
        let reader = if in_memory {
            writer.clone()
        } else {
            // A short acquire timeout: a read that cannot get a connection soon is better
            // answered 503 than after half a minute (the API also sheds load before this).
            SqlitePoolOptions::new()
                .max_connections(4)
                .acquire_timeout(Duration::from_secs(5))
                .connect_with(options.read_only(true))
                .await?
        };
        Ok(SqliteStore { writer, reader })
    }

    /// A write transaction that holds SQLite's write lock from its first statement.
    async fn begin_write(&self) -> StoreResult<sqlx::Transaction<'static, Sqlite>> {
        Ok(self.writer.begin_with("BEGIN IMMEDIATE").await?)
    }
}

/// SQLite creates the file but not its directory; say which directory is missing.
fn check_directory(file: &std::path::Path) -> StoreResult<()> {
    let dir = match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => return Ok(()),
    };
    if dir.is_dir() {
        Ok(())
    } else {
        Err(StoreError::Open(format!(
            "cannot create the SQLite database {}: the directory {} does not exist (create it, or give another --database-url)",
            file.display(),
            dir.display()
        )))
    }
}

#[async_trait::async_trait]
impl Store for SqliteStore {
    async fn ping(&self) -> StoreResult<()> {
        sqlx::query("SELECT 1").execute(&self.reader).await?;
        Ok(())
    }
    async fn create_sweep(&self, sweep: NewSweep) -> StoreResult<Created> {
        self.create_sweep_impl(sweep).await
    }
    async fn list_sweeps(&self, limit: u32, before: Option<i64>) -> StoreResult<Vec<SweepRow>> {
        self.list_sweeps_impl(limit, before).await
    }
    async fn get_sweep(&self, id: i64) -> StoreResult<Option<SweepRow>> {
        self.get_sweep_impl(id).await
    }
    async fn list_runs(
        &self,
        sweep_id: i64,
        state: Option<RunState>,
        limit: u32,
        after: Option<i64>,
    ) -> StoreResult<Vec<RunRow>> {
        self.list_runs_impl(sweep_id, state, limit, after).await
    }
    async fn get_run(&self, id: i64) -> StoreResult<Option<RunRow>> {
        self.get_run_impl(id).await
    }
    async fn outcome_cells(&self, sweep_id: i64) -> StoreResult<Vec<OutcomeCell>> {
        self.outcome_cells_impl(sweep_id).await
    }
    async fn cancel_sweep(&self, id: i64, now: Millis) -> StoreResult<Option<CancelCounts>> {
        self.cancel_sweep_impl(id, now).await
    }
    async fn retry_run(&self, id: i64, now: Millis) -> StoreResult<RetryOutcome> {
        self.retry_run_impl(id, now).await
    }
    async fn retry_failed(&self, sweep_id: i64, now: Millis) -> StoreResult<Option<u64>> {
        self.retry_failed_impl(sweep_id, now).await
    }
    async fn claim(&self, worker_id: &str, now: Millis, lease_until: Millis) -> StoreResult<Option<Claim>> {
        self.claim_impl(worker_id, now, lease_until).await
    }
    async fn heartbeat(
        &self,
        lease: Lease,
        now: Millis,
        lease_until: Millis,
        progress: f64,
    ) -> StoreResult<HeartbeatReply> {
        self.heartbeat_impl(lease, now, lease_until, progress).await
    }
    async fn find_result(&self, scenario_hash: &str) -> StoreResult<Option<i64>> {
        self.find_result_impl(scenario_hash).await
    }
    async fn complete(&self, lease: Lease, now: Millis, outcome: Completion) -> StoreResult<bool> {
        self.complete_impl(lease, now, outcome).await
    }
    async fn fail(
        &self,
        lease: Lease,
        now: Millis,
        failure: &FailureRecord,
        retry_at: Option<Millis>,
    ) -> StoreResult<bool> {
        self.fail_impl(lease, now, failure, retry_at).await
    }
    async fn mark_cancelled(&self, lease: Lease, now: Millis) -> StoreResult<bool> {
        self.mark_cancelled_impl(lease, now).await
    }
    async fn release(&self, lease: Lease, now: Millis) -> StoreResult<bool> {
        self.release_impl(lease, now).await
    }
    async fn expired_leases(&self, now: Millis) -> StoreResult<Vec<LeaseInfo>> {
        self.expired_leases_impl(now).await
    }
    async fn leases_of(&self, worker_prefix: &str) -> StoreResult<Vec<LeaseInfo>> {
        self.leases_of_impl(worker_prefix).await
    }
    async fn metrics(&self) -> StoreResult<MetricsSnapshot> {
        self.metrics_impl().await
    }
    async fn put_artifacts(&self, lease: Lease, artifacts: &[NewArtifact], now: Millis) -> StoreResult<u64> {
        self.put_artifacts_impl(lease, artifacts, now).await
    }
    async fn list_artifacts(&self, result_id: i64) -> StoreResult<Vec<ArtifactInfo>> {
        self.list_artifacts_impl(result_id).await
    }
    async fn get_artifact(&self, result_id: i64, name: &str) -> StoreResult<Option<Artifact>> {
        self.get_artifact_impl(result_id, name).await
    }
}
