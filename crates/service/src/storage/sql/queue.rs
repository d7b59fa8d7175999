//! The job queue's statements: claim, heartbeat, outcome, rescue, and the artifacts of a
//! computed result.

use sqlx::{ColumnIndex, Encode, Executor, IntoArguments, Type};

use super::{Column, Dialect, RowsAffected, SqlStore};
use crate::storage::*;

#[async_trait::async_trait]
impl<DB: Dialect> QueueStore for SqlStore<DB>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'r> &'r str: ColumnIndex<DB::Row>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    f64: Column<DB>,
    bool: Column<DB>,
    String: Column<DB>,
    Option<i64>: Column<DB>,
    Option<String>: Column<DB>,
    Option<bool>: Column<DB>,
    for<'a> Option<&'a [u8]>: Encode<'a, DB> + Type<DB>,
{
    async fn claim(&self, worker_id: &str, now: Millis, lease_until: Millis) -> StoreResult<Option<Claim>> {
        // One statement: choosing and taking the run cannot be split by another claimer.
        let sql = format!(
            "UPDATE runs SET state = 'running', attempt = attempt + 1, worker_id = $1, \
             lease_until = $2, heartbeat_at = $3, started_at = $3, progress = 0 \
             WHERE id = (SELECT id FROM runs WHERE state = 'pending' AND available_at <= $3 \
                         AND cancel_requested = FALSE \
                         ORDER BY available_at, id {} LIMIT 1) \
             RETURNING id AS run_id, sweep_id, attempt, failures, max_attempts, scenario_json, scenario_hash",
            DB::CLAIM_LOCK
        );
        Ok(sqlx::query_as(&sql)
            .bind(worker_id.to_owned())
            .bind(lease_until)
            .bind(now)
            .fetch_optional(&self.writer)
            .await?)
    }

    async fn heartbeat(
        &self,
        lease: Lease,
        now: Millis,
        lease_until: Millis,
        progress: f64,
    ) -> StoreResult<HeartbeatReply> {
        let cancel_requested: Option<bool> = sqlx::query_scalar(
            "UPDATE runs SET lease_until = $1, heartbeat_at = $2, progress = $3 \
             WHERE id = $4 AND attempt = $5 AND state = 'running' RETURNING cancel_requested",
        )
        .bind(lease_until)
        .bind(now)
        .bind(progress.clamp(0.0, 1.0))
        .bind(lease.run_id)
        .bind(lease.attempt)
        .fetch_optional(&self.writer)
        .await?;
        Ok(cancel_requested.map_or(HeartbeatReply::Lost, |cancel_requested| HeartbeatReply::Held { cancel_requested }))
    }

    async fn find_result(&self, scenario_hash: &str) -> StoreResult<Option<i64>> {
        Ok(sqlx::query_scalar("SELECT id FROM results WHERE scenario_hash = $1")
            .bind(scenario_hash.to_owned())
            .fetch_optional(&self.reader)
            .await?)
    }

    async fn complete(&self, lease: Lease, now: Millis, outcome: Completion) -> StoreResult<bool> {
        let mut tx = self.begin_write().await?;
        // On PostgreSQL the fenced update locks the run's row until commit: a rescuer or a
        // newer attempt waits for us, or we see its change and write nothing.
        let fenced = sqlx::query(
            "UPDATE runs SET state = 'succeeded', finished_at = $1, lease_until = NULL, progress = 1.0, \
             error_kind = NULL, error_message = NULL, error_json = NULL \
             WHERE id = $2 AND attempt = $3 AND state = 'running'",
        )
        .bind(now)
        .bind(lease.run_id)
        .bind(lease.attempt)
        .execute(&mut *tx)
        .await?;
        if fenced.rows_affected() == 0 {
            return Ok(false);
        }
        let (result_id, reused) = match outcome {
            Completion::Reused { result_id } => (result_id, true),
            Completion::Computed(r) => {
                let inserted: Option<i64> = sqlx::query_scalar(
                    "INSERT INTO results (scenario_hash, code_version, class, q, fragment_count, \
                     largest_remnant_mass_fraction, largest_remnant_density, wall_seconds, \
                     particle_steps_per_second, result_json, run_id, attempt, created_at, sub_label, settled) \
                     VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15) \
                     ON CONFLICT (scenario_hash) DO NOTHING RETURNING id",
                )
                .bind(&r.scenario_hash)
                .bind(&r.code_version)
                .bind(&r.class)
                .bind(r.q)
                .bind(r.fragment_count)
                .bind(r.largest_remnant_mass_fraction)
                .bind(r.largest_remnant_density)
                .bind(r.wall_seconds)
                .bind(r.particle_steps_per_second)
                .bind(&r.result_json)
                .bind(lease.run_id)
                .bind(lease.attempt)
                .bind(now)
                .bind(&r.sub_label)
                .bind(r.settled)
                .fetch_optional(&mut *tx)
                .await?;
                match inserted {
                    Some(id) => (id, false),
                    // Another run computed the same scenario meanwhile (its insert committed
                    // before ours could): keep the first result.
                    None => {
                        let id: i64 = sqlx::query_scalar("SELECT id FROM results WHERE scenario_hash = $1")
                            .bind(&r.scenario_hash)
                            .fetch_one(&mut *tx)
                            .await?;
                        (id, true)
                    }
                }
            }
        };
        sqlx::query("UPDATE runs SET result_id = $1, reused = $2 WHERE id = $3")
            .bind(result_id)
            .bind(reused)
            .bind(lease.run_id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn fail(
        &self,
        lease: Lease,
        now: Millis,
        failure: &FailureRecord,
        retry_at: Option<Millis>,
    ) -> StoreResult<bool> {
        // The cast types a NULL `retry_at` for PostgreSQL. A run whose cancellation was
        // asked for is never queued again, whoever calls this (worker, rescuer, recovery).
        let done = sqlx::query(
            "UPDATE runs SET state = CASE WHEN CAST($1 AS BIGINT) IS NULL THEN 'failed' \
             WHEN cancel_requested THEN 'cancelled' ELSE 'pending' END, \
             failures = failures + 1, available_at = COALESCE($1, available_at), \
             finished_at = CASE WHEN CAST($1 AS BIGINT) IS NULL OR cancel_requested THEN $2 ELSE NULL END, \
             lease_until = NULL, \
             worker_id = CASE WHEN CAST($1 AS BIGINT) IS NULL OR cancel_requested THEN worker_id ELSE NULL END, \
             error_kind = $3, error_message = $4, error_json = $5 \
             WHERE id = $6 AND attempt = $7 AND state = 'running'",
        )
        .bind(retry_at)
        .bind(now)
        .bind(failure.kind.as_str().to_owned())
        .bind(&failure.message)
        .bind(&failure.diagnostics_json)
        .bind(lease.run_id)
        .bind(lease.attempt)
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn mark_cancelled(&self, lease: Lease, now: Millis) -> StoreResult<bool> {
        let done = sqlx::query(
            "UPDATE runs SET state = 'cancelled', finished_at = $1, lease_until = NULL \
             WHERE id = $2 AND attempt = $3 AND state = 'running'",
        )
        .bind(now)
        .bind(lease.run_id)
        .bind(lease.attempt)
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn release(&self, lease: Lease, now: Millis) -> StoreResult<bool> {
        // A cancellation that arrived while shutting down still wins.
        let done = sqlx::query(
            "UPDATE runs SET state = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'pending' END, \
             finished_at = CASE WHEN cancel_requested THEN $1 ELSE NULL END, available_at = $1, \
             lease_until = NULL, worker_id = NULL, progress = 0 \
             WHERE id = $2 AND attempt = $3 AND state = 'running'",
        )
        .bind(now)
        .bind(lease.run_id)
        .bind(lease.attempt)
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn expired_leases(&self, now: Millis) -> StoreResult<Vec<LeaseInfo>> {
        Ok(sqlx::query_as(
            "SELECT id AS run_id, attempt, failures, max_attempts, worker_id FROM runs \
             WHERE state = 'running' AND lease_until < $1 ORDER BY id",
        )
        .bind(now)
        .fetch_all(&self.reader)
        .await?)
    }

    async fn leases_of(&self, worker_prefix: &str) -> StoreResult<Vec<LeaseInfo>> {
        Ok(sqlx::query_as(
            "SELECT id AS run_id, attempt, failures, max_attempts, worker_id FROM runs \
             WHERE state = 'running' AND substr(worker_id, 1, length($1)) = $1 ORDER BY id",
        )
        .bind(worker_prefix.to_owned())
        .fetch_all(&self.reader)
        .await?)
    }

    async fn put_artifacts(&self, lease: Lease, artifacts: &[NewArtifact], now: Millis) -> StoreResult<u64> {
        let mut tx = self.begin_write().await?;
        // Only the attempt that wrote the result attaches files to it.
        let result_id: Option<i64> = sqlx::query_scalar("SELECT id FROM results WHERE run_id = $1 AND attempt = $2")
            .bind(lease.run_id)
            .bind(lease.attempt)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(result_id) = result_id else { return Ok(0) };
        let mut stored = 0;
        for a in artifacts {
            let (data, path) = match &a.body {
                ArtifactBody::Bytes(b) => (Some(b.as_slice()), None),
                ArtifactBody::File { path, .. } => (None, Some(path.clone())),
            };
            stored += sqlx::query(
                "INSERT INTO artifacts (result_id, name, content_type, content_encoding, size, data, path, created_at) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8) ON CONFLICT (result_id, name) DO NOTHING",
            )
            .bind(result_id)
            .bind(&a.name)
            .bind(&a.content_type)
            .bind(&a.content_encoding)
            .bind(a.size() as i64)
            .bind(data)
            .bind(path)
            .bind(now)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        }
        tx.commit().await?;
        Ok(stored)
    }
}
