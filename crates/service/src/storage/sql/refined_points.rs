//! The two statements of a refinement step: which sweeps may take one, and the guarded
//! write of its points (the points themselves are chosen by `plan::refinement`).

use sqlx::{ColumnIndex, Executor, IntoArguments};

use super::sweeps::insert_run;
use super::{Column, Dialect, SqlStore};
use crate::storage::*;

impl<DB: Dialect> SqlStore<DB>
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
    pub(super) async fn refinable(&self) -> StoreResult<Vec<i64>> {
        Ok(sqlx::query_scalar(
            "SELECT s.id FROM sweeps s WHERE s.refine_json IS NOT NULL AND s.refined_at IS NULL \
             AND s.cancelled_at IS NULL AND NOT EXISTS (SELECT 1 FROM runs r WHERE r.sweep_id = s.id \
             AND r.state IN ('pending', 'running')) ORDER BY s.id",
        )
        .fetch_all(&self.reader)
        .await?)
    }

    pub(super) async fn refine_step(
        &self,
        sweep_id: i64,
        expected_runs: u64,
        runs: &[NewRun],
        now: Millis,
    ) -> StoreResult<RefineWrite> {
        let mut tx = self.begin_write().await?;
        let sql = format!(
            "SELECT max_attempts FROM sweeps WHERE id = $1 AND refine_json IS NOT NULL \
             AND refined_at IS NULL AND cancelled_at IS NULL {}",
            DB::ROW_LOCK
        );
        let Some(max_attempts): Option<i64> = sqlx::query_scalar(&sql).bind(sweep_id).fetch_optional(&mut *tx).await?
        else {
            return Ok(RefineWrite::Stale);
        };
        let (total, open): (i64, i64) = sqlx::query_as(
            "SELECT COUNT(*), CAST(COALESCE(SUM(CASE WHEN state IN ('pending', 'running') THEN 1 ELSE 0 END), 0) \
             AS BIGINT) FROM runs WHERE sweep_id = $1",
        )
        .bind(sweep_id)
        .fetch_one(&mut *tx)
        .await?;
        if total != expected_runs as i64 || open != 0 {
            return Ok(RefineWrite::Stale);
        }
        if runs.is_empty() {
            sqlx::query("UPDATE sweeps SET refined_at = $1 WHERE id = $2")
                .bind(now)
                .bind(sweep_id)
                .execute(&mut *tx)
                .await?;
            tx.commit().await?;
            return Ok(RefineWrite::Finished);
        }
        let max_attempts = u32::try_from(max_attempts).map_err(|_| StoreError::Corrupt("max_attempts".into()))?;
        let (mut stored, mut reused) = (0, 0);
        for run in runs {
            if let Some(r) = insert_run(&mut tx, sweep_id, max_attempts, now, run).await? {
                stored += 1;
                reused += r as u64;
            }
        }
        tx.commit().await?;
        Ok(RefineWrite::Added { runs: stored, reused })
    }
}
