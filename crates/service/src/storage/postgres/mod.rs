//! PostgreSQL backend: the path for workers on many machines sharing one database. The
//! statements mirror the SQLite backend's one for one (same columns, same lease, fencing,
//! heartbeat, rescue and retry semantics); what differs is how concurrency is handled:
//!
//! - a claim is one `UPDATE … WHERE id = (SELECT … FOR UPDATE SKIP LOCKED LIMIT 1)
//!   RETURNING …`, so any number of claimers in any number of processes each take a
//!   different run without waiting on each other;
//! - every write on a claimed run is fenced by `id AND attempt AND state = 'running'`;
//!   under READ COMMITTED a fenced `UPDATE` that waited on a concurrent one re-checks its
//!   condition on the newest row version, so a stale attempt never lands;
//! - the pool has several connections (no single-writer path is needed); multi-statement
//!   writes are transactions, and the idempotency key is taken with `ON CONFLICT`.
//!
//! The database named by the URL is created if it does not exist (like SQLite's file) and
//! migrated from `migrations/postgres/`; sqlx holds an advisory lock while migrating, so
//! several processes may start at once.

mod artifacts;
mod queue;
mod rows;
mod sweeps;

use std::str::FromStr;
use std::time::Duration;

use sqlx::migrate::MigrateDatabase;
use sqlx::postgres::{PgConnectOptions, PgPool, PgPoolOptions};
use sqlx::Postgres;

use super::*;

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/postgres");

/// SQLSTATE of "database does not exist" and "database already exists"; two concurrent
/// `CREATE DATABASE` of one name can also fail on the catalog's unique index instead.
const INVALID_CATALOG_NAME: &str = "3D000";
const DUPLICATE_DATABASE: &str = "42P04";
const UNIQUE_VIOLATION: &str = "23505";

pub struct PgStore {
    pool: PgPool,
}

/// How long the first connection may take before start-up gives up.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

impl PgStore {
    pub async fn connect(url: &str) -> StoreResult<Self> {
        let options = PgConnectOptions::from_str(url)?;
        let pool_options = || {
            PgPoolOptions::new()
                .max_connections(8)
                .acquire_timeout(Duration::from_secs(30))
                .idle_timeout(Some(Duration::from_secs(600)))
                .max_lifetime(Some(Duration::from_secs(3600)))
        };
        // One plain connection first: a pool retries until its acquire timeout and then
        // only says "pool timed out"; this gives the real reason (refused, unknown host,
        // password) within a few seconds, with the host in the message.
        let target = format!("{}:{}/{}", options.get_host(), options.get_port(), options.get_database().unwrap_or(""));
        let probe =
            tokio::time::timeout(CONNECT_TIMEOUT, <sqlx::PgConnection as sqlx::Connection>::connect_with(&options))
                .await;
        let unreachable = |why: String| StoreError::Open(format!("cannot connect to PostgreSQL at {target}: {why}"));
        match probe {
            Err(_) => return Err(unreachable(format!("no answer within {} s", CONNECT_TIMEOUT.as_secs()))),
            Ok(Err(e)) if sqlstate(&e).as_deref() == Some(INVALID_CATALOG_NAME) => create_database(url).await?,
            Ok(Err(e)) => return Err(unreachable(e.to_string())),
            Ok(Ok(conn)) => {
                let _ = sqlx::Connection::close(conn).await;
            }
        }
        let pool = pool_options().connect_with(options).await?;
        MIGRATOR.run(&pool).await?;
        Ok(PgStore { pool })
    }
}

fn sqlstate(e: &sqlx::Error) -> Option<String> {
    match e {
        sqlx::Error::Database(d) => d.code().map(|c| c.into_owned()),
        _ => None,
    }
}

/// Create the database named by `url` (through the server's `postgres` maintenance
/// database); a concurrent creation by another process is not an error.
pub async fn create_database(url: &str) -> StoreResult<()> {
    match Postgres::create_database(url).await {
        Ok(()) => Ok(()),
        Err(e) if matches!(sqlstate(&e).as_deref(), Some(DUPLICATE_DATABASE | UNIQUE_VIOLATION)) => Ok(()),
        Err(e) => Err(e.into()),
    }
}

/// Drop the database named by `url`, closing other sessions on it (`WITH (FORCE)`); no
/// error if it does not exist. For tests and tear-down tooling, never called by the service.
pub async fn drop_database(url: &str) -> StoreResult<()> {
    Ok(Postgres::force_drop_database(url).await?)
}

#[async_trait::async_trait]
impl Store for PgStore {
    async fn ping(&self) -> StoreResult<()> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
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
