//! The job queue's statements, one for one those of the SQLite backend. Every statement on
//! a claimed run is fenced by `id = $n AND attempt = $m AND state = 'running'`.

use sqlx::Row;

use super::rows;
use super::PgStore;
use crate::storage::*;

impl PgStore {
    pub(super) async fn claim_impl(
        &self,
        worker_id: &str,
        now: Millis,
        lease_until: Millis,
    ) -> StoreResult<Option<Claim>> {
        // One statement: the subquery locks the chosen row and skips rows other claimers
        // hold locked, so concurrent claimers (any process, any machine) never wait on each
        // other and never take the same run.
        let found = sqlx::query(
            "UPDATE runs SET state = 'running', attempt = attempt + 1, worker_id = $1, \
             lease_until = $2, heartbeat_at = $3, started_at = $3, progress = 0, cancel_requested = FALSE \
             WHERE id = (SELECT id FROM runs WHERE state = 'pending' AND available_at <= $3 \
                         ORDER BY available_at, id FOR UPDATE SKIP LOCKED LIMIT 1) \
             RETURNING id, sweep_id, attempt, failures, max_attempts, scenario_json, scenario_hash",
        )
        .bind(worker_id)
        .bind(lease_until)
        .bind(now)
        .fetch_optional(&self.pool)
        .await?;
        found.as_ref().map(rows::claim).transpose()
    }

    pub(super) async fn heartbeat_impl(
        &self,
        lease: Lease,
        now: Millis,
        lease_until: Millis,
        progress: f64,
    ) -> StoreResult<HeartbeatReply> {
        let found = sqlx::query(
            "UPDATE runs SET lease_until = $1, heartbeat_at = $2, progress = $3 \
             WHERE id = $4 AND attempt = $5 AND state = 'running' RETURNING cancel_requested",
        )
        .bind(lease_until)
        .bind(now)
        .bind(progress.clamp(0.0, 1.0))
        .bind(lease.run_id)
        .bind(lease.attempt)
        .fetch_optional(&self.pool)
        .await?;
        Ok(match found {
            None => HeartbeatReply::Lost,
            Some(row) => HeartbeatReply::Held { cancel_requested: row.try_get::<bool, _>(0)? },
        })
    }

    pub(super) async fn find_result_impl(&self, scenario_hash: &str) -> StoreResult<Option<i64>> {
        Ok(sqlx::query_scalar("SELECT id FROM results WHERE scenario_hash = $1")
            .bind(scenario_hash)
            .fetch_optional(&self.pool)
            .await?)
    }

    pub(super) async fn complete_impl(&self, lease: Lease, now: Millis, outcome: Completion) -> StoreResult<bool> {
        let mut tx = self.pool.begin().await?;
        // The fenced update locks the run's row until commit: a rescuer or a newer attempt
        // waits for us, or we see its change and write nothing.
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

    pub(super) async fn fail_impl(
        &self,
        lease: Lease,
        now: Millis,
        failure: &FailureRecord,
        retry_at: Option<Millis>,
    ) -> StoreResult<bool> {
        let done = sqlx::query(
            "UPDATE runs SET state = CASE WHEN $1::BIGINT IS NULL THEN 'failed' ELSE 'pending' END, \
             failures = failures + 1, available_at = COALESCE($1, available_at), \
             finished_at = CASE WHEN $1::BIGINT IS NULL THEN $2 ELSE NULL END, \
             lease_until = NULL, worker_id = CASE WHEN $1::BIGINT IS NULL THEN worker_id ELSE NULL END, \
             error_kind = $3, error_message = $4, error_json = $5 \
             WHERE id = $6 AND attempt = $7 AND state = 'running'",
        )
        .bind(retry_at)
        .bind(now)
        .bind(&failure.kind)
        .bind(&failure.message)
        .bind(&failure.diagnostics_json)
        .bind(lease.run_id)
        .bind(lease.attempt)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(super) async fn mark_cancelled_impl(&self, lease: Lease, now: Millis) -> StoreResult<bool> {
        let done = sqlx::query(
            "UPDATE runs SET state = 'cancelled', finished_at = $1, lease_until = NULL \
             WHERE id = $2 AND attempt = $3 AND state = 'running'",
        )
        .bind(now)
        .bind(lease.run_id)
        .bind(lease.attempt)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(super) async fn release_impl(&self, lease: Lease, now: Millis) -> StoreResult<bool> {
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
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(super) async fn expired_leases_impl(&self, now: Millis) -> StoreResult<Vec<LeaseInfo>> {
        let found = sqlx::query(
            "SELECT id, attempt, failures, max_attempts, worker_id FROM runs \
             WHERE state = 'running' AND lease_until < $1 ORDER BY id",
        )
        .bind(now)
        .fetch_all(&self.pool)
        .await?;
        found.iter().map(rows::lease_info).collect()
    }

    pub(super) async fn leases_of_impl(&self, worker_prefix: &str) -> StoreResult<Vec<LeaseInfo>> {
        let found = sqlx::query(
            "SELECT id, attempt, failures, max_attempts, worker_id FROM runs \
             WHERE state = 'running' AND substr(worker_id, 1, length($1)) = $1 ORDER BY id",
        )
        .bind(worker_prefix)
        .fetch_all(&self.pool)
        .await?;
        found.iter().map(rows::lease_info).collect()
    }

    pub(super) async fn metrics_impl(&self) -> StoreResult<MetricsSnapshot> {
        let mut snapshot = MetricsSnapshot::default();
        let by_state =
            sqlx::query("SELECT state, COUNT(*) AS n FROM runs GROUP BY state").fetch_all(&self.pool).await?;
        for row in &by_state {
            let n = row.try_get::<i64, _>("n")?.max(0) as u64;
            match RunState::parse(&row.try_get::<String, _>("state")?) {
                Some(RunState::Pending) => snapshot.counts.pending = n,
                Some(RunState::Running) => snapshot.counts.running = n,
                Some(RunState::Succeeded) => snapshot.counts.succeeded = n,
                Some(RunState::Failed) => snapshot.counts.failed = n,
                Some(RunState::Cancelled) => snapshot.counts.cancelled = n,
                None => return Err(StoreError::Corrupt("unknown run state".into())),
            }
        }
        let depth: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM runs WHERE state = 'pending' AND available_at <= $1")
            .bind(now_millis())
            .fetch_one(&self.pool)
            .await?;
        snapshot.queue_depth = depth.max(0) as u64;
        let results: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM results").fetch_one(&self.pool).await?;
        snapshot.results = results.max(0) as u64;
        Ok(snapshot)
    }
}
