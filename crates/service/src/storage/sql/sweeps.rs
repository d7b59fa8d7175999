//! Sweeps, runs, results and artifacts as the API sees them: create, read, cancel, retry.

use sqlx::{ColumnIndex, Executor, IntoArguments};

use super::rows::{self, sweep_columns, KnownKey, RUN_COLUMNS, STATE_COUNTS};
use super::{Column, Dialect, RowsAffected, SqlStore};
use crate::storage::*;

/// Back to the queue with a fresh retry budget; the attempt counter keeps growing (it is
/// the fencing token). Binds `$1`: now.
const REQUEUE: &str = "UPDATE runs SET state = 'pending', failures = 0, cancel_requested = FALSE, \
    available_at = $1, progress = 0, started_at = NULL, finished_at = NULL, lease_until = NULL, \
    worker_id = NULL, heartbeat_at = NULL, result_id = NULL, reused = FALSE, error_kind = NULL, \
    error_message = NULL, error_json = NULL";

const KNOWN_KEY: &str = "SELECT id, request_hash FROM sweeps WHERE idempotency_key = $1";

const ARTIFACT_COLUMNS: &str = "name, content_type, content_encoding, size, created_at, path";

#[async_trait::async_trait]
impl<DB: Dialect> SweepStore for SqlStore<DB>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'r> &'r str: ColumnIndex<DB::Row>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    f64: Column<DB>,
    bool: Column<DB>,
    String: Column<DB>,
    Vec<u8>: Column<DB>,
    Option<i64>: Column<DB>,
    Option<f64>: Column<DB>,
    Option<bool>: Column<DB>,
    Option<String>: Column<DB>,
{
    async fn ping(&self) -> StoreResult<()> {
        sqlx::query("SELECT 1").execute(&self.reader).await?;
        Ok(())
    }

    async fn create_sweep(&self, sweep: NewSweep) -> StoreResult<Created> {
        let mut tx = self.begin_write().await?;
        let known: Option<KnownKey> = match &sweep.idempotency_key {
            Some(key) => sqlx::query_as(KNOWN_KEY).bind(key).fetch_optional(&mut *tx).await?,
            None => None,
        };
        if let Some(known) = known {
            return Ok(known.answer(&sweep.request_hash));
        }
        // Two processes may submit the same key at once (on PostgreSQL; SQLite's writes
        // are serialised): the loser of the unique index inserts nothing and answers with
        // the winner's sweep once it has committed.
        let inserted: Option<i64> = sqlx::query_scalar(
            "INSERT INTO sweeps (name, request_json, base_json, axes_json, idempotency_key, \
             request_hash, max_attempts, created_at, refine_json) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) \
             ON CONFLICT (idempotency_key) DO NOTHING RETURNING id",
        )
        .bind(&sweep.name)
        .bind(&sweep.request_json)
        .bind(&sweep.base_json)
        .bind(&sweep.axes_json)
        .bind(&sweep.idempotency_key)
        .bind(&sweep.request_hash)
        .bind(sweep.max_attempts as i64)
        .bind(sweep.created_at)
        .bind(&sweep.refine_json)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(sweep_id) = inserted else {
            let known: KnownKey = sqlx::query_as(KNOWN_KEY).bind(&sweep.idempotency_key).fetch_one(&mut *tx).await?;
            return Ok(known.answer(&sweep.request_hash));
        };
        let mut reused = 0u64;
        for run in &sweep.runs {
            reused +=
                insert_run(&mut tx, sweep_id, sweep.max_attempts, sweep.created_at, run).await?.unwrap_or(false) as u64;
        }
        tx.commit().await?;
        Ok(Created::New { sweep_id, runs: sweep.runs.len() as u64, reused })
    }

    async fn list_sweeps(&self, limit: u32, before: Option<i64>) -> StoreResult<Vec<SweepRow>> {
        let sql = format!(
            "SELECT {} FROM sweeps s LEFT JOIN runs r ON r.sweep_id = s.id \
             WHERE s.id < $1 GROUP BY s.id ORDER BY s.id DESC LIMIT $2",
            sweep_columns()
        );
        let before = before.unwrap_or(i64::MAX);
        Ok(sqlx::query_as(&sql).bind(before).bind(limit as i64).fetch_all(&self.reader).await?)
    }

    async fn get_sweep(&self, id: i64) -> StoreResult<Option<SweepRow>> {
        let sql = format!(
            "SELECT {} FROM sweeps s LEFT JOIN runs r ON r.sweep_id = s.id WHERE s.id = $1 GROUP BY s.id",
            sweep_columns()
        );
        Ok(sqlx::query_as(&sql).bind(id).fetch_optional(&self.reader).await?)
    }

    async fn list_runs(
        &self,
        sweep_id: i64,
        state: Option<RunState>,
        limit: u32,
        after: Option<i64>,
    ) -> StoreResult<Vec<RunRow>> {
        let sql = format!(
            "SELECT {RUN_COLUMNS} FROM runs r LEFT JOIN results x ON x.id = r.result_id \
             WHERE r.sweep_id = $1 AND (CAST($2 AS TEXT) IS NULL OR r.state = $2) AND r.id > $3 \
             ORDER BY r.id LIMIT $4"
        );
        let found = sqlx::query(&sql)
            .bind(sweep_id)
            .bind(state.map(|s| s.as_str().to_owned()))
            .bind(after.unwrap_or(0))
            .bind(limit as i64)
            .fetch_all(&self.reader)
            .await?;
        Ok(found.iter().map(rows::run).collect::<sqlx::Result<_>>()?)
    }

    async fn get_run(&self, id: i64) -> StoreResult<Option<RunRow>> {
        let sql = format!("SELECT {RUN_COLUMNS} FROM runs r LEFT JOIN results x ON x.id = r.result_id WHERE r.id = $1");
        let found = sqlx::query(&sql).bind(id).fetch_optional(&self.reader).await?;
        Ok(found.as_ref().map(rows::run).transpose()?)
    }

    async fn outcome_cells(&self, sweep_id: i64) -> StoreResult<Vec<OutcomeCell>> {
        Ok(sqlx::query_as(
            "SELECT r.id AS run_id, r.point_index, r.params_json, r.state, x.class, x.q, x.fragment_count, \
             x.largest_remnant_mass_fraction, x.largest_remnant_density, x.sub_label, x.settled, \
             r.level, r.point_key FROM runs r LEFT JOIN results x ON x.id = r.result_id WHERE r.sweep_id = $1 ORDER BY r.point_index",
        )
        .bind(sweep_id)
        .fetch_all(&self.reader)
        .await?)
    }

    async fn cancel_sweep(&self, id: i64, now: Millis) -> StoreResult<Option<CancelCounts>> {
        let mut tx = self.begin_write().await?;
        let found = sqlx::query("UPDATE sweeps SET cancelled_at = COALESCE(cancelled_at, $1) WHERE id = $2")
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
        if found.rows_affected() == 0 {
            return Ok(None);
        }
        let cancelled = sqlx::query(
            "UPDATE runs SET state = 'cancelled', finished_at = $1 WHERE sweep_id = $2 AND state = 'pending'",
        )
        .bind(now)
        .bind(id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let stopping = sqlx::query("UPDATE runs SET cancel_requested = TRUE WHERE sweep_id = $1 AND state = 'running'")
            .bind(id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        tx.commit().await?;
        Ok(Some(CancelCounts { cancelled, stopping }))
    }

    async fn retry_run(&self, id: i64, now: Millis) -> StoreResult<RetryOutcome> {
        let requeued = sqlx::query(&format!("{REQUEUE} WHERE id = $2 AND state IN ('failed', 'cancelled')"))
            .bind(now)
            .bind(id)
            .execute(&self.writer)
            .await?
            .rows_affected();
        if requeued == 1 {
            // Its new result may want more points: refinement looks again once it is done.
            sqlx::query("UPDATE sweeps SET refined_at = NULL WHERE id = (SELECT sweep_id FROM runs WHERE id = $1)")
                .bind(id)
                .execute(&self.writer)
                .await?;
            return Ok(RetryOutcome::Requeued);
        }
        let state: Option<String> =
            sqlx::query_scalar("SELECT state FROM runs WHERE id = $1").bind(id).fetch_optional(&self.reader).await?;
        Ok(match state.map(RunState::try_from).transpose() {
            Ok(None) => RetryOutcome::NotFound,
            Ok(Some(s)) => RetryOutcome::NotRetryable(s),
            Err(e) => return Err(StoreError::Corrupt(e.to_string())),
        })
    }

    async fn retry_failed(&self, sweep_id: i64, now: Millis) -> StoreResult<Option<u64>> {
        let mut tx = self.begin_write().await?;
        let exists: Option<i64> =
            sqlx::query_scalar("SELECT id FROM sweeps WHERE id = $1").bind(sweep_id).fetch_optional(&mut *tx).await?;
        if exists.is_none() {
            return Ok(None);
        }
        let n = sqlx::query(&format!("{REQUEUE} WHERE sweep_id = $2 AND state = 'failed'"))
            .bind(now)
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        sqlx::query("UPDATE sweeps SET refined_at = NULL WHERE id = $1").bind(sweep_id).execute(&mut *tx).await?;
        tx.commit().await?;
        Ok(Some(n))
    }

    async fn refinable_sweeps(&self) -> StoreResult<Vec<i64>> {
        self.refinable().await
    }

    async fn add_refined_points(
        &self,
        sweep_id: i64,
        expected_runs: u64,
        runs: &[NewRun],
        now: Millis,
    ) -> StoreResult<RefineWrite> {
        self.refine_step(sweep_id, expected_runs, runs, now).await
    }

    async fn metrics(&self) -> StoreResult<MetricsSnapshot> {
        let sql = format!(
            "SELECT {STATE_COUNTS}, \
             (SELECT COUNT(*) FROM runs WHERE state = 'pending' AND available_at <= $1) AS queue_depth, \
             (SELECT COUNT(*) FROM results) AS results FROM runs r"
        );
        Ok(sqlx::query_as(&sql).bind(now_millis()).fetch_one(&self.reader).await?)
    }

    async fn export_sweep(&self, id: i64) -> StoreResult<Option<(SweepRecord, Vec<RunRecord>)>> {
        self.export(id).await
    }

    async fn import_sweep(&self, sweep: &SweepRecord, runs: &[RunRecord], now: Millis) -> StoreResult<ImportReport> {
        self.import(sweep, runs, now).await
    }

    async fn list_artifacts(&self, result_id: i64) -> StoreResult<Vec<ArtifactInfo>> {
        let sql = format!("SELECT {ARTIFACT_COLUMNS} FROM artifacts WHERE result_id = $1 ORDER BY id");
        Ok(sqlx::query_as(&sql).bind(result_id).fetch_all(&self.reader).await?)
    }

    async fn get_artifact(&self, result_id: i64, name: &str) -> StoreResult<Option<Artifact>> {
        let sql = format!("SELECT {ARTIFACT_COLUMNS}, data FROM artifacts WHERE result_id = $1 AND name = $2");
        Ok(sqlx::query_as(&sql).bind(result_id).bind(name.to_owned()).fetch_optional(&self.reader).await?)
    }
}

/// Store one run of a sweep; a known scenario hash is answered from the stored result,
/// never recomputed. `ON CONFLICT DO NOTHING`: a point already stored (its index, or its
/// lattice key) is left as it is. Returns whether the run was stored and reused a result
/// (`None`: not stored).
pub(super) async fn insert_run<DB: Dialect>(
    tx: &mut sqlx::Transaction<'static, DB>,
    sweep_id: i64,
    max_attempts: u32,
    now: Millis,
    run: &NewRun,
) -> StoreResult<Option<bool>>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    bool: Column<DB>,
    String: Column<DB>,
    Option<i64>: Column<DB>,
    Option<String>: Column<DB>,
{
    let result_id: Option<i64> = sqlx::query_scalar("SELECT id FROM results WHERE scenario_hash = $1")
        .bind(&run.scenario_hash)
        .fetch_optional(&mut **tx)
        .await?;
    let stored = sqlx::query(
        "INSERT INTO runs (sweep_id, point_index, params_json, scenario_json, scenario_hash, \
         state, max_attempts, available_at, progress, finished_at, result_id, reused, level, point_key) \
         VALUES ($1, $2, $3, $4, $5, CASE WHEN CAST($6 AS BIGINT) IS NULL THEN 'pending' ELSE 'succeeded' END, \
         $7, $8, CASE WHEN CAST($6 AS BIGINT) IS NULL THEN 0.0 ELSE 1.0 END, \
         CASE WHEN CAST($6 AS BIGINT) IS NULL THEN NULL ELSE $8 END, $6, $9, $10, $11) ON CONFLICT DO NOTHING",
    )
    .bind(sweep_id)
    .bind(run.point_index as i64)
    .bind(&run.params_json)
    .bind(&run.scenario_json)
    .bind(&run.scenario_hash)
    .bind(result_id)
    .bind(max_attempts as i64)
    .bind(now)
    .bind(result_id.is_some())
    .bind(run.level as i64)
    .bind(&run.point_key)
    .execute(&mut **tx)
    .await?
    .rows_affected();
    Ok((stored == 1).then_some(result_id.is_some()))
}
