//! Export and import of whole sweeps (the statements; the `transfer` module above storage is the file format).
//!
//! An import matches a sweep by what identifies it everywhere: its request hash and its
//! submission time. Runs are matched by lattice key on sweeps with refinement, else by grid
//! index; results by scenario hash. Nothing stored is ever overwritten, except that a run
//! still without a result takes the imported one, so imports from several machines that
//! computed parts of one map merge, and importing a file twice changes nothing.

use sqlx::{ColumnIndex, Executor, IntoArguments};

use super::{Column, Dialect, SqlStore};
use crate::storage::*;

const SWEEP_RECORD: &str = "SELECT name, request_json, request_hash, base_json, axes_json, idempotency_key, \
    max_attempts, created_at, cancelled_at, refine_json, refined_at FROM sweeps";

const RUN_RECORD: &str = "SELECT r.point_index, r.params_json, r.scenario_json, r.scenario_hash, r.state, \
    r.reused, r.finished_at, r.error_kind, r.error_message, r.error_json, r.level, r.point_key, \
    x.code_version, x.class, x.q, x.fragment_count, x.largest_remnant_mass_fraction, \
    x.largest_remnant_density, x.wall_seconds, x.particle_steps_per_second, x.result_json, \
    x.sub_label, x.settled, r.result_id FROM runs r LEFT JOIN results x ON x.id = r.result_id";

impl<DB: Dialect> SqlStore<DB>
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
    Option<f64>: Column<DB>,
    Option<bool>: Column<DB>,
    Option<String>: Column<DB>,
{
    pub(super) async fn export(&self, id: i64) -> StoreResult<Option<(SweepRecord, Vec<RunRecord>)>> {
        // One read transaction: the sweep and its runs as of one moment.
        let mut tx = self.reader.begin().await?;
        let sql = format!("{SWEEP_RECORD} WHERE id = $1");
        let Some(sweep): Option<SweepRecord> = sqlx::query_as(&sql).bind(id).fetch_optional(&mut *tx).await? else {
            return Ok(None);
        };
        let sql = format!("{RUN_RECORD} WHERE r.sweep_id = $1 ORDER BY r.point_index");
        let rows = sqlx::query(&sql).bind(id).fetch_all(&mut *tx).await?;
        let mut runs = Vec::with_capacity(rows.len());
        for row in &rows {
            use sqlx::{FromRow, Row};
            let mut run = RunRecord::from_row(row)?;
            let result_id: Option<i64> = row.try_get("result_id")?;
            if result_id.is_some() {
                let q: Option<f64> = row.try_get("q")?;
                run.result = Some(ResultRecord {
                    scenario_hash: run.scenario_hash.clone(),
                    code_version: row.try_get("code_version")?,
                    class: row.try_get("class")?,
                    q: q.unwrap_or(f64::NAN),
                    fragment_count: row.try_get("fragment_count")?,
                    largest_remnant_mass_fraction: row.try_get("largest_remnant_mass_fraction")?,
                    largest_remnant_density: row.try_get("largest_remnant_density")?,
                    wall_seconds: row.try_get("wall_seconds")?,
                    particle_steps_per_second: row.try_get("particle_steps_per_second")?,
                    result_json: row.try_get("result_json")?,
                    sub_label: row.try_get("sub_label")?,
                    settled: row.try_get("settled")?,
                });
            }
            runs.push(run);
        }
        tx.commit().await?;
        Ok(Some((sweep, runs)))
    }

    pub(super) async fn import(
        &self,
        sweep: &SweepRecord,
        runs: &[RunRecord],
        now: Millis,
    ) -> StoreResult<ImportReport> {
        let mut tx = self.begin_write().await?;
        let (sweep_id, created) = find_or_insert_sweep(&mut tx, sweep).await?;
        let mut report = ImportReport { sweep_id, created, ..ImportReport::default() };
        for run in runs {
            import_run(&mut tx, sweep_id, sweep.max_attempts, run, now, &mut report).await?;
        }
        // A result that completed a run may want more points: refinement looks again.
        if report.runs_completed > 0 {
            sqlx::query("UPDATE sweeps SET refined_at = NULL WHERE id = $1 AND refine_json IS NOT NULL")
                .bind(sweep_id)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(report)
    }
}

/// The sweep here that `sweep` is (same request hash and submission time), or a new one;
/// `true`: created now.
async fn find_or_insert_sweep<DB: Dialect>(
    tx: &mut sqlx::Transaction<'static, DB>,
    sweep: &SweepRecord,
) -> StoreResult<(i64, bool)>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    f64: Column<DB>,
    bool: Column<DB>,
    String: Column<DB>,
    Option<i64>: Column<DB>,
    Option<bool>: Column<DB>,
    Option<String>: Column<DB>,
{
    let known: Option<i64> = sqlx::query_scalar("SELECT id FROM sweeps WHERE request_hash = $1 AND created_at = $2")
        .bind(&sweep.request_hash)
        .bind(sweep.created_at)
        .fetch_optional(&mut **tx)
        .await?;
    if let Some(id) = known {
        return Ok((id, false));
    }
    // The key travels with the sweep unless this database already uses it.
    let key_taken = match &sweep.idempotency_key {
        Some(key) => sqlx::query_scalar::<_, i64>("SELECT id FROM sweeps WHERE idempotency_key = $1")
            .bind(key)
            .fetch_optional(&mut **tx)
            .await?
            .is_some(),
        None => false,
    };
    let id = sqlx::query_scalar(
        "INSERT INTO sweeps (name, request_json, base_json, axes_json, idempotency_key, request_hash, \
         max_attempts, created_at, cancelled_at, refine_json, refined_at) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) RETURNING id",
    )
    .bind(&sweep.name)
    .bind(&sweep.request_json)
    .bind(&sweep.base_json)
    .bind(&sweep.axes_json)
    .bind(if key_taken { None } else { sweep.idempotency_key.clone() })
    .bind(&sweep.request_hash)
    .bind(sweep.max_attempts as i64)
    .bind(sweep.created_at)
    .bind(sweep.cancelled_at)
    .bind(&sweep.refine_json)
    .bind(sweep.refined_at)
    .fetch_one(&mut **tx)
    .await?;
    Ok((id, true))
}

/// One run of an import: matched to the stored run at its point, which takes its result
/// when it has none, or stored as new; counted in `report`.
async fn import_run<DB: Dialect>(
    tx: &mut sqlx::Transaction<'static, DB>,
    sweep_id: i64,
    max_attempts: u32,
    run: &RunRecord,
    now: Millis,
    report: &mut ImportReport,
) -> StoreResult<()>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    f64: Column<DB>,
    bool: Column<DB>,
    String: Column<DB>,
    Option<i64>: Column<DB>,
    Option<bool>: Column<DB>,
    Option<String>: Column<DB>,
{
    let (result_id, fresh) = match &run.result {
        Some(r) => {
            let (id, fresh) = store_result(tx, r, now).await?;
            report.results_added += fresh as u64;
            (Some(id), fresh)
        }
        None => (None, false),
    };
    let existing = stored_run_at(tx, sweep_id, run).await?;
    let owner = match (existing, result_id) {
        (Some((id, None)), Some(result_id)) => {
            // Computed elsewhere: the run here (pending, failed, cancelled, or even
            // running, whose worker will find its lease gone) takes the result.
            sqlx::query(
                "UPDATE runs SET state = 'succeeded', result_id = $1, reused = $2, progress = 1.0, \
                 finished_at = $3, lease_until = NULL, error_kind = NULL, error_message = NULL, \
                 error_json = NULL, attempt = attempt + 1 WHERE id = $4",
            )
            .bind(result_id)
            .bind(!fresh)
            .bind(now)
            .bind(id)
            .execute(&mut **tx)
            .await?;
            report.runs_completed += 1;
            Some(id)
        }
        (Some(_), _) => {
            report.runs_unchanged += 1;
            None
        }
        (None, _) => {
            report.runs_added += 1;
            Some(insert_imported_run(tx, sweep_id, max_attempts, run, result_id, fresh, now).await?)
        }
    };
    // A result new to this database is credited to the run that brought it, with
    // attempt 0: "computed elsewhere, imported".
    if let (true, Some(result_id), Some(run_id)) = (fresh, result_id, owner) {
        sqlx::query("UPDATE results SET run_id = $1, attempt = 0 WHERE id = $2")
            .bind(run_id)
            .bind(result_id)
            .execute(&mut **tx)
            .await?;
    }
    Ok(())
}

/// The stored run at the point of `run`, if any (its id and result): by lattice key where
/// there is one, else by grid index.
async fn stored_run_at<DB: Dialect>(
    tx: &mut sqlx::Transaction<'static, DB>,
    sweep_id: i64,
    run: &RunRecord,
) -> StoreResult<Option<(i64, Option<i64>)>>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    String: Column<DB>,
    Option<i64>: Column<DB>,
{
    let found = match &run.point_key {
        Some(key) => {
            sqlx::query_as("SELECT id, result_id FROM runs WHERE sweep_id = $1 AND point_key = $2")
                .bind(sweep_id)
                .bind(key)
                .fetch_optional(&mut **tx)
                .await?
        }
        None => {
            sqlx::query_as("SELECT id, result_id FROM runs WHERE sweep_id = $1 AND point_index = $2")
                .bind(sweep_id)
                .bind(run.point_index)
                .fetch_optional(&mut **tx)
                .await?
        }
    };
    Ok(found)
}

/// The id of the result for `r.scenario_hash`, storing `r` if the database has none
/// (`true`: stored now).
async fn store_result<DB: Dialect>(
    tx: &mut sqlx::Transaction<'static, DB>,
    r: &ResultRecord,
    now: Millis,
) -> StoreResult<(i64, bool)>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    f64: Column<DB>,
    String: Column<DB>,
    Option<bool>: Column<DB>,
    Option<String>: Column<DB>,
{
    let known: Option<i64> = sqlx::query_scalar("SELECT id FROM results WHERE scenario_hash = $1")
        .bind(&r.scenario_hash)
        .fetch_optional(&mut **tx)
        .await?;
    if let Some(id) = known {
        return Ok((id, false));
    }
    // run_id 0 until the run that brings it is stored (the file's run ids are not ours).
    let id = sqlx::query_scalar(
        "INSERT INTO results (scenario_hash, code_version, class, q, fragment_count, \
         largest_remnant_mass_fraction, largest_remnant_density, wall_seconds, \
         particle_steps_per_second, result_json, run_id, attempt, created_at, sub_label, settled) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, 0, 0, $11, $12, $13) RETURNING id",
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
    .bind(now)
    .bind(&r.sub_label)
    .bind(r.settled)
    .fetch_one(&mut **tx)
    .await?;
    Ok((id, true))
}

/// A run as exported, returning its id here; `running` becomes `pending` (its lease is not
/// valid here), and the grid index moves to the end when another point of a refined sweep
/// already holds it. `owns_result`: its result is new to this database (not reused).
async fn insert_imported_run<DB: Dialect>(
    tx: &mut sqlx::Transaction<'static, DB>,
    sweep_id: i64,
    max_attempts: u32,
    run: &RunRecord,
    result_id: Option<i64>,
    owns_result: bool,
    now: Millis,
) -> StoreResult<i64>
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    usize: ColumnIndex<DB::Row>,
    i64: Column<DB>,
    f64: Column<DB>,
    bool: Column<DB>,
    String: Column<DB>,
    Option<i64>: Column<DB>,
    Option<String>: Column<DB>,
{
    let taken: Option<i64> = sqlx::query_scalar("SELECT id FROM runs WHERE sweep_id = $1 AND point_index = $2")
        .bind(sweep_id)
        .bind(run.point_index)
        .fetch_optional(&mut **tx)
        .await?;
    let point_index = match taken {
        None => run.point_index,
        Some(_) => {
            sqlx::query_scalar::<_, i64>("SELECT COALESCE(MAX(point_index), -1) + 1 FROM runs WHERE sweep_id = $1")
                .bind(sweep_id)
                .fetch_one(&mut **tx)
                .await?
        }
    };
    let state = match (result_id, run.state) {
        (Some(_), _) => RunState::Succeeded,
        (None, RunState::Running | RunState::Succeeded) => RunState::Pending,
        (None, s) => s,
    };
    let done = state != RunState::Pending;
    let id = sqlx::query_scalar(
        "INSERT INTO runs (sweep_id, point_index, params_json, scenario_json, scenario_hash, state, \
         max_attempts, available_at, progress, finished_at, result_id, reused, error_kind, error_message, \
         error_json, level, point_key) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17) RETURNING id",
    )
    .bind(sweep_id)
    .bind(point_index)
    .bind(&run.params_json)
    .bind(&run.scenario_json)
    .bind(&run.scenario_hash)
    .bind(state.as_str().to_owned())
    .bind(max_attempts as i64)
    .bind(now)
    .bind(if state == RunState::Succeeded { 1.0_f64 } else { 0.0_f64 })
    .bind(if done { run.finished_at.or(Some(now)) } else { None })
    .bind(result_id)
    .bind(result_id.is_some() && !owns_result)
    .bind(if done { run.error_kind.clone() } else { None })
    .bind(if done { run.error_message.clone() } else { None })
    .bind(if done { run.error_json.clone() } else { None })
    .bind(run.level)
    .bind(&run.point_key)
    .fetch_one(&mut **tx)
    .await?;
    Ok(id)
}
