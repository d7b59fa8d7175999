//! Sweeps and runs as the API sees them: create, read, cancel, retry.

use sqlx::Row;

use super::rows::{self, RUN_COLUMNS, SWEEP_COLUMNS};
use super::SqliteStore;
use crate::storage::*;

impl SqliteStore {
    pub(super) async fn create_sweep_impl(&self, sweep: NewSweep) -> StoreResult<Created> {
        let mut tx = self.begin_write().await?;
        if let Some(key) = &sweep.idempotency_key {
            let known = sqlx::query("SELECT id, request_hash FROM sweeps WHERE idempotency_key = ?")
                .bind(key)
                .fetch_optional(&mut *tx)
                .await?;
            if let Some(row) = known {
                let sweep_id: i64 = row.try_get("id")?;
                let hash: String = row.try_get("request_hash")?;
                return Ok(if hash == sweep.request_hash {
                    Created::Existing { sweep_id }
                } else {
                    Created::KeyConflict { sweep_id }
                });
            }
        }
        let sweep_id: i64 = sqlx::query_scalar(
            "INSERT INTO sweeps (name, request_json, base_json, axes_json, idempotency_key, \
             request_hash, max_attempts, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?) RETURNING id",
        )
        .bind(&sweep.name)
        .bind(&sweep.request_json)
        .bind(&sweep.base_json)
        .bind(&sweep.axes_json)
        .bind(&sweep.idempotency_key)
        .bind(&sweep.request_hash)
        .bind(sweep.max_attempts as i64)
        .bind(sweep.created_at)
        .fetch_one(&mut *tx)
        .await?;
        let mut reused = 0u64;
        for run in &sweep.runs {
            // A known scenario hash is answered from the stored result, never recomputed.
            let result_id: Option<i64> = sqlx::query_scalar("SELECT id FROM results WHERE scenario_hash = ?")
                .bind(&run.scenario_hash)
                .fetch_optional(&mut *tx)
                .await?;
            reused += result_id.is_some() as u64;
            sqlx::query(
                "INSERT INTO runs (sweep_id, point_index, params_json, scenario_json, scenario_hash, \
                 state, max_attempts, available_at, progress, finished_at, result_id, reused) \
                 VALUES (?1, ?2, ?3, ?4, ?5, CASE WHEN ?6 IS NULL THEN 'pending' ELSE 'succeeded' END, \
                 ?7, ?8, CASE WHEN ?6 IS NULL THEN 0.0 ELSE 1.0 END, \
                 CASE WHEN ?6 IS NULL THEN NULL ELSE ?8 END, ?6, ?6 IS NOT NULL)",
            )
            .bind(sweep_id)
            .bind(run.point_index as i64)
            .bind(&run.params_json)
            .bind(&run.scenario_json)
            .bind(&run.scenario_hash)
            .bind(result_id)
            .bind(sweep.max_attempts as i64)
            .bind(sweep.created_at)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(Created::New { sweep_id, runs: sweep.runs.len() as u64, reused })
    }

    pub(super) async fn list_sweeps_impl(&self, limit: u32, before: Option<i64>) -> StoreResult<Vec<SweepRow>> {
        let sql = format!(
            "SELECT {SWEEP_COLUMNS} FROM sweeps s LEFT JOIN runs r ON r.sweep_id = s.id \
             WHERE s.id < ? GROUP BY s.id ORDER BY s.id DESC LIMIT ?"
        );
        let found =
            sqlx::query(&sql).bind(before.unwrap_or(i64::MAX)).bind(limit as i64).fetch_all(&self.reader).await?;
        found.iter().map(rows::sweep).collect()
    }

    pub(super) async fn get_sweep_impl(&self, id: i64) -> StoreResult<Option<SweepRow>> {
        let sql = format!(
            "SELECT {SWEEP_COLUMNS} FROM sweeps s LEFT JOIN runs r ON r.sweep_id = s.id \
             WHERE s.id = ? GROUP BY s.id"
        );
        let found = sqlx::query(&sql).bind(id).fetch_optional(&self.reader).await?;
        found.as_ref().map(rows::sweep).transpose()
    }

    pub(super) async fn list_runs_impl(
        &self,
        sweep_id: i64,
        state: Option<RunState>,
        limit: u32,
        after: Option<i64>,
    ) -> StoreResult<Vec<RunRow>> {
        let sql = format!(
            "SELECT {RUN_COLUMNS} FROM runs r LEFT JOIN results x ON x.id = r.result_id \
             WHERE r.sweep_id = ?1 AND (?2 IS NULL OR r.state = ?2) AND r.id > ?3 ORDER BY r.id LIMIT ?4"
        );
        let found = sqlx::query(&sql)
            .bind(sweep_id)
            .bind(state.map(RunState::as_str))
            .bind(after.unwrap_or(0))
            .bind(limit as i64)
            .fetch_all(&self.reader)
            .await?;
        found.iter().map(rows::run).collect()
    }

    pub(super) async fn get_run_impl(&self, id: i64) -> StoreResult<Option<RunRow>> {
        let sql = format!("SELECT {RUN_COLUMNS} FROM runs r LEFT JOIN results x ON x.id = r.result_id WHERE r.id = ?");
        let found = sqlx::query(&sql).bind(id).fetch_optional(&self.reader).await?;
        found.as_ref().map(rows::run).transpose()
    }

    pub(super) async fn outcome_cells_impl(&self, sweep_id: i64) -> StoreResult<Vec<OutcomeCell>> {
        let found = sqlx::query(
            "SELECT r.id, r.point_index, r.params_json, r.state, x.class, x.q, x.fragment_count, \
             x.largest_remnant_mass_fraction, x.largest_remnant_density, x.sub_label, x.settled \
             FROM runs r LEFT JOIN results x ON x.id = r.result_id WHERE r.sweep_id = ? ORDER BY r.point_index",
        )
        .bind(sweep_id)
        .fetch_all(&self.reader)
        .await?;
        found.iter().map(rows::outcome_cell).collect()
    }

    pub(super) async fn cancel_sweep_impl(&self, id: i64, now: Millis) -> StoreResult<Option<CancelCounts>> {
        let mut tx = self.begin_write().await?;
        let found = sqlx::query("UPDATE sweeps SET cancelled_at = COALESCE(cancelled_at, ?) WHERE id = ?")
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
        if found.rows_affected() == 0 {
            return Ok(None);
        }
        let cancelled = sqlx::query(
            "UPDATE runs SET state = 'cancelled', finished_at = ? WHERE sweep_id = ? AND state = 'pending'",
        )
        .bind(now)
        .bind(id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let stopping = sqlx::query("UPDATE runs SET cancel_requested = 1 WHERE sweep_id = ? AND state = 'running'")
            .bind(id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        tx.commit().await?;
        Ok(Some(CancelCounts { cancelled, stopping }))
    }

    pub(super) async fn retry_run_impl(&self, id: i64, now: Millis) -> StoreResult<RetryOutcome> {
        let requeued = sqlx::query(&format!("{REQUEUE} WHERE id = ? AND state IN ('failed', 'cancelled')"))
            .bind(now)
            .bind(id)
            .execute(&self.writer)
            .await?
            .rows_affected();
        if requeued == 1 {
            return Ok(RetryOutcome::Requeued);
        }
        let state: Option<String> =
            sqlx::query_scalar("SELECT state FROM runs WHERE id = ?").bind(id).fetch_optional(&self.reader).await?;
        Ok(match state.as_deref().map(RunState::parse) {
            None => RetryOutcome::NotFound,
            Some(Some(s)) => RetryOutcome::NotRetryable(s),
            Some(None) => return Err(StoreError::Corrupt(format!("run {id} has an unknown state"))),
        })
    }

    pub(super) async fn retry_failed_impl(&self, sweep_id: i64, now: Millis) -> StoreResult<Option<u64>> {
        let mut tx = self.begin_write().await?;
        let exists: Option<i64> =
            sqlx::query_scalar("SELECT id FROM sweeps WHERE id = ?").bind(sweep_id).fetch_optional(&mut *tx).await?;
        if exists.is_none() {
            return Ok(None);
        }
        let n = sqlx::query(&format!("{REQUEUE} WHERE sweep_id = ? AND state = 'failed'"))
            .bind(now)
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        tx.commit().await?;
        Ok(Some(n))
    }
}

/// Back to the queue with a fresh retry budget; the attempt counter keeps growing (it is
/// the fencing token). First bind: now.
const REQUEUE: &str = "UPDATE runs SET state = 'pending', failures = 0, cancel_requested = 0, \
    available_at = ?, progress = 0, started_at = NULL, finished_at = NULL, lease_until = NULL, \
    worker_id = NULL, heartbeat_at = NULL, result_id = NULL, reused = 0, error_kind = NULL, \
    error_message = NULL, error_json = NULL";
