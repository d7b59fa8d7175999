//! The column lists the SELECTs share, and the one row that decodes into two records (a
//! run joined with its result).

use sqlx::{ColumnIndex, Decode, FromRow, Row, Type};

use crate::storage::{Created, ResultRow, RunRow};

/// Runs per state over `runs r`, as the fields of `StateCounts`.
pub(super) const STATE_COUNTS: &str = "\
    CAST(COALESCE(SUM(CASE WHEN r.state = 'pending' THEN 1 ELSE 0 END), 0) AS BIGINT) AS pending, \
    CAST(COALESCE(SUM(CASE WHEN r.state = 'running' THEN 1 ELSE 0 END), 0) AS BIGINT) AS running, \
    CAST(COALESCE(SUM(CASE WHEN r.state = 'succeeded' THEN 1 ELSE 0 END), 0) AS BIGINT) AS succeeded, \
    CAST(COALESCE(SUM(CASE WHEN r.state = 'failed' THEN 1 ELSE 0 END), 0) AS BIGINT) AS failed, \
    CAST(COALESCE(SUM(CASE WHEN r.state = 'cancelled' THEN 1 ELSE 0 END), 0) AS BIGINT) AS cancelled";

/// A run `r` with its result `x` (`LEFT JOIN results x ON x.id = r.result_id`). The
/// result's columns that would clash with the run's are renamed; its scenario hash is the
/// run's (results are reused by hash).
pub(super) const RUN_COLUMNS: &str = "r.id, r.sweep_id, r.point_index, r.params_json, r.scenario_json, \
    r.scenario_hash, r.state, r.attempt, r.failures, r.max_attempts, r.available_at, r.lease_until, \
    r.worker_id, r.heartbeat_at, r.cancel_requested, r.progress, r.started_at, r.finished_at, \
    r.reused, r.error_kind, r.error_message, r.error_json, r.result_id, r.level, \
    x.code_version, x.class, x.q, x.fragment_count, x.largest_remnant_mass_fraction, \
    x.largest_remnant_density, x.wall_seconds, x.particle_steps_per_second, x.result_json, \
    x.sub_label, x.settled, x.run_id AS result_run_id, x.attempt AS result_attempt, \
    x.created_at AS result_created_at";

/// A sweep with its run counts, progress and first/last times, aggregated over
/// `runs r` (the aliases are the fields of `SweepRow`).
pub(super) fn sweep_columns() -> String {
    format!(
        "s.id, s.name, s.base_json, s.axes_json, s.max_attempts, s.created_at, s.cancelled_at, {STATE_COUNTS}, \
         CAST(COALESCE(SUM(CASE WHEN NOT r.reused AND r.state IN ('running', 'succeeded') \
                           THEN r.progress ELSE 0 END), 0) AS DOUBLE PRECISION) AS work_done, \
         CAST(COALESCE(SUM(CASE WHEN r.state IN ('pending', 'running') THEN 1 - r.progress ELSE 0 END), 0) \
           AS DOUBLE PRECISION) AS work_left, \
         MIN(r.started_at) AS first_started_at, MAX(r.finished_at) AS last_finished_at, \
         s.refine_json, s.refined_at, \
         CAST(COALESCE(SUM(CASE WHEN r.level > 0 THEN 1 ELSE 0 END), 0) AS BIGINT) AS refined_points"
    )
}

/// Decode a row selected with [`RUN_COLUMNS`]: the run, and its result when it has one.
pub(super) fn run<'r, R: Row>(row: &'r R) -> sqlx::Result<RunRow>
where
    RunRow: FromRow<'r, R>,
    ResultRow: FromRow<'r, R>,
    Option<i64>: Decode<'r, R::Database> + Type<R::Database>,
    &'static str: ColumnIndex<R>,
{
    let mut run = RunRow::from_row(row)?;
    let result_id: Option<i64> = row.try_get("result_id")?;
    run.result = result_id.map(|_| ResultRow::from_row(row)).transpose()?;
    Ok(run)
}

/// The sweep an idempotency key was first submitted with.
#[derive(sqlx::FromRow)]
pub(super) struct KnownKey {
    id: i64,
    request_hash: String,
}

impl KnownKey {
    /// The same request again is answered with its sweep; another request is a conflict.
    pub(super) fn answer(self, request_hash: &str) -> Created {
        let sweep_id = self.id;
        if self.request_hash == request_hash {
            Created::Existing { sweep_id }
        } else {
            Created::KeyConflict { sweep_id }
        }
    }
}
