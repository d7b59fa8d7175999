//! Mapping SQLite rows to the storage model. The column lists here are the single source
//! for the SELECTs in the sibling modules.

use sqlx::sqlite::SqliteRow;
use sqlx::Row;

use crate::storage::*;

pub(super) const SWEEP_COLUMNS: &str = "s.id, s.name, s.base_json, s.axes_json, s.max_attempts, \
    s.created_at, s.cancelled_at, \
    COALESCE(SUM(CASE WHEN r.state = 'pending' THEN 1 ELSE 0 END), 0) AS n_pending, \
    COALESCE(SUM(CASE WHEN r.state = 'running' THEN 1 ELSE 0 END), 0) AS n_running, \
    COALESCE(SUM(CASE WHEN r.state = 'succeeded' THEN 1 ELSE 0 END), 0) AS n_succeeded, \
    COALESCE(SUM(CASE WHEN r.state = 'failed' THEN 1 ELSE 0 END), 0) AS n_failed, \
    COALESCE(SUM(CASE WHEN r.state = 'cancelled' THEN 1 ELSE 0 END), 0) AS n_cancelled, \
    TOTAL(CASE WHEN r.reused = 0 AND r.state IN ('running', 'succeeded') THEN r.progress ELSE 0.0 END) AS work_done, \
    TOTAL(CASE WHEN r.state IN ('pending', 'running') THEN 1.0 - r.progress ELSE 0.0 END) AS work_left, \
    MIN(r.started_at) AS first_started_at, MAX(r.finished_at) AS last_finished_at";

pub(super) const RUN_COLUMNS: &str = "r.id, r.sweep_id, r.point_index, r.params_json, r.scenario_json, \
    r.scenario_hash, r.state, r.attempt, r.failures, r.max_attempts, r.available_at, r.lease_until, \
    r.worker_id, r.heartbeat_at, r.cancel_requested, r.progress, r.started_at, r.finished_at, \
    r.reused, r.error_kind, r.error_message, r.error_json, \
    x.id AS x_id, x.scenario_hash AS x_hash, x.code_version AS x_code_version, x.class AS x_class, \
    x.q AS x_q, x.fragment_count AS x_fragment_count, \
    x.largest_remnant_mass_fraction AS x_lrmf, x.largest_remnant_density AS x_lrd, \
    x.wall_seconds AS x_wall, x.particle_steps_per_second AS x_psps, x.result_json AS x_json, \
    x.run_id AS x_run_id, x.attempt AS x_attempt, x.created_at AS x_created_at";

fn state(row: &SqliteRow, column: &str) -> StoreResult<RunState> {
    let s: String = row.try_get(column)?;
    RunState::parse(&s).ok_or_else(|| StoreError::Corrupt(format!("unknown run state {s:?}")))
}

fn count(row: &SqliteRow, column: &str) -> StoreResult<u64> {
    let n: i64 = row.try_get(column)?;
    Ok(n.max(0) as u64)
}

pub(super) fn sweep(row: &SqliteRow) -> StoreResult<SweepRow> {
    Ok(SweepRow {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        base_json: row.try_get("base_json")?,
        axes_json: row.try_get("axes_json")?,
        max_attempts: row.try_get::<i64, _>("max_attempts")? as u32,
        created_at: row.try_get("created_at")?,
        cancelled_at: row.try_get("cancelled_at")?,
        counts: StateCounts {
            pending: count(row, "n_pending")?,
            running: count(row, "n_running")?,
            succeeded: count(row, "n_succeeded")?,
            failed: count(row, "n_failed")?,
            cancelled: count(row, "n_cancelled")?,
        },
        work_done: row.try_get("work_done")?,
        work_left: row.try_get("work_left")?,
        first_started_at: row.try_get("first_started_at")?,
        last_finished_at: row.try_get("last_finished_at")?,
    })
}

pub(super) fn run(row: &SqliteRow) -> StoreResult<RunRow> {
    let result_id: Option<i64> = row.try_get("x_id")?;
    let result = match result_id {
        None => None,
        Some(id) => Some(ResultRow {
            id,
            scenario_hash: row.try_get("x_hash")?,
            code_version: row.try_get("x_code_version")?,
            class: row.try_get("x_class")?,
            q: row.try_get("x_q")?,
            fragment_count: row.try_get("x_fragment_count")?,
            largest_remnant_mass_fraction: row.try_get("x_lrmf")?,
            largest_remnant_density: row.try_get("x_lrd")?,
            wall_seconds: row.try_get("x_wall")?,
            particle_steps_per_second: row.try_get("x_psps")?,
            result_json: row.try_get("x_json")?,
            run_id: row.try_get("x_run_id")?,
            attempt: row.try_get("x_attempt")?,
            created_at: row.try_get("x_created_at")?,
        }),
    };
    Ok(RunRow {
        id: row.try_get("id")?,
        sweep_id: row.try_get("sweep_id")?,
        point_index: row.try_get("point_index")?,
        params_json: row.try_get("params_json")?,
        scenario_json: row.try_get("scenario_json")?,
        scenario_hash: row.try_get("scenario_hash")?,
        state: state(row, "state")?,
        attempt: row.try_get("attempt")?,
        failures: row.try_get("failures")?,
        max_attempts: row.try_get("max_attempts")?,
        available_at: row.try_get("available_at")?,
        lease_until: row.try_get("lease_until")?,
        worker_id: row.try_get("worker_id")?,
        heartbeat_at: row.try_get("heartbeat_at")?,
        cancel_requested: row.try_get::<i64, _>("cancel_requested")? != 0,
        progress: row.try_get("progress")?,
        started_at: row.try_get("started_at")?,
        finished_at: row.try_get("finished_at")?,
        reused: row.try_get::<i64, _>("reused")? != 0,
        error_kind: row.try_get("error_kind")?,
        error_message: row.try_get("error_message")?,
        error_json: row.try_get("error_json")?,
        result,
    })
}

pub(super) fn outcome_cell(row: &SqliteRow) -> StoreResult<OutcomeCell> {
    Ok(OutcomeCell {
        run_id: row.try_get("id")?,
        point_index: row.try_get("point_index")?,
        params_json: row.try_get("params_json")?,
        state: state(row, "state")?,
        class: row.try_get("class")?,
        q: row.try_get("q")?,
        fragment_count: row.try_get("fragment_count")?,
        largest_remnant_mass_fraction: row.try_get("largest_remnant_mass_fraction")?,
        largest_remnant_density: row.try_get("largest_remnant_density")?,
        sub_label: row.try_get("sub_label")?,
        settled: row.try_get("settled")?,
    })
}

pub(super) fn lease_info(row: &SqliteRow) -> StoreResult<LeaseInfo> {
    Ok(LeaseInfo {
        lease: Lease { run_id: row.try_get("id")?, attempt: row.try_get("attempt")? },
        failures: row.try_get("failures")?,
        max_attempts: row.try_get("max_attempts")?,
        worker_id: row.try_get("worker_id")?,
    })
}

pub(super) fn claim(row: &SqliteRow) -> StoreResult<Claim> {
    Ok(Claim {
        run_id: row.try_get("id")?,
        sweep_id: row.try_get("sweep_id")?,
        attempt: row.try_get("attempt")?,
        failures: row.try_get("failures")?,
        max_attempts: row.try_get("max_attempts")?,
        scenario_json: row.try_get("scenario_json")?,
        scenario_hash: row.try_get("scenario_hash")?,
    })
}
