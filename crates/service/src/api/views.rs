//! What the API returns for sweeps and runs: views of the stored rows, serialised as they
//! are declared (the schemas `Sweep`, `Run` and `RunResultSummary` of `api/openapi.json`).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::plan::Axis;
use crate::storage::{now_millis, Millis, RunRow, RunState, StateCounts, SweepRow};

/// ISO 8601 UTC with milliseconds, e.g. `2026-05-01T12:00:00.250Z`.
pub fn iso8601(ms: Millis) -> String {
    let secs = ms.div_euclid(1000);
    let millis = ms.rem_euclid(1000);
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{millis:03}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

fn time(ms: Option<Millis>) -> Option<String> {
    ms.map(iso8601)
}

/// Stored JSON text as a value (`null` if it does not parse, which the schema prevents).
fn parse_json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or(Value::Null)
}

pub fn axes(row: &SweepRow) -> Vec<Axis> {
    serde_json::from_str(&row.axes_json).unwrap_or_default()
}

/// Derived status of a sweep from its run counts.
pub fn sweep_status(row: &SweepRow) -> &'static str {
    let c = &row.counts;
    let active = c.pending + c.running;
    // Refinement still to look at the finished runs: more may come.
    let refining = row.refine_json.is_some() && row.refined_at.is_none();
    match (row.cancelled_at.is_some(), active) {
        (true, 0) => "cancelled",
        (false, 0) if refining => "running",
        (true, _) if c.pending == 0 => "cancelling",
        (_, 0) if c.failed > 0 => "failed",
        (_, 0) => "succeeded",
        _ if c.running == 0 && c.succeeded + c.failed + c.cancelled == 0 => "queued",
        _ => "running",
    }
}

/// A sweep: `GET /api/v1/sweeps/{id}` and the entries of `GET /api/v1/sweeps`.
#[derive(Debug, Serialize)]
pub struct SweepView {
    pub id: i64,
    pub name: String,
    pub status: &'static str,
    pub created_at: String,
    pub cancelled_at: Option<String>,
    pub max_attempts: u32,
    pub axes: Vec<Axis>,
    pub runs: u64,
    pub counts: StateCounts,
    pub progress: f64,
    pub elapsed_seconds: f64,
    pub eta_seconds: Option<f64>,
    /// The resolved base scenario (the single sweep only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<Value>,
}

/// A page of sweeps, newest first, and the cursor of the next page.
#[derive(Debug, Serialize)]
pub struct SweepPage {
    pub sweeps: Vec<SweepView>,
    pub next_before: Option<i64>,
}

impl SweepView {
    pub fn new(row: &SweepRow, detail: bool) -> SweepView {
        let c = row.counts;
        // The share of all runs computed: failed and cancelled runs count as not done, so
        // a sweep whose only run failed shows an empty bar, not a full one.
        let active_total = c.total() - c.failed - c.cancelled;
        let progress = if c.total() == 0 {
            0.0
        } else {
            ((active_total as f64 - row.work_left) / c.total() as f64).clamp(0.0, 1.0)
        };
        let now = now_millis();
        let finished = c.pending + c.running == 0;
        let end = if finished { row.last_finished_at.unwrap_or(now).max(row.created_at) } else { now };
        // Rate of simulated work since the first run started; ETA is the rest at that rate.
        let eta_seconds = match (finished, row.first_started_at) {
            (true, _) => Some(0.0),
            (false, Some(started)) if row.work_done > 0.0 => {
                let computing = (now - started).max(1) as f64 / 1000.0;
                Some(row.work_left * computing / row.work_done)
            }
            _ => None,
        };
        SweepView {
            id: row.id,
            name: row.name.clone(),
            status: sweep_status(row),
            created_at: iso8601(row.created_at),
            cancelled_at: time(row.cancelled_at),
            max_attempts: row.max_attempts,
            axes: axes(row),
            runs: c.total(),
            counts: c,
            progress,
            elapsed_seconds: (end - row.created_at) as f64 / 1000.0,
            eta_seconds,
            base: detail.then(|| parse_json(&row.base_json)),
        }
    }
}

/// A run: `GET /api/v1/runs/{id}` and the entries of `GET /api/v1/sweeps/{id}/runs`.
#[derive(Debug, Serialize)]
pub struct RunView {
    pub id: i64,
    pub sweep_id: i64,
    pub point_index: i64,
    /// Refinement level: 0 for the initial grid.
    pub level: i64,
    pub params: Value,
    pub state: RunState,
    pub attempt: i64,
    pub failures: i64,
    pub max_attempts: i64,
    pub progress: f64,
    pub scenario_hash: String,
    pub reused: bool,
    pub worker_id: Option<String>,
    pub cancel_requested: bool,
    pub available_at: String,
    pub lease_until: Option<String>,
    pub heartbeat_at: Option<String>,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub result: Option<ResultView>,
    pub error: Option<RunErrorView>,
    /// The run's full scenario (the single run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<Value>,
}

/// A page of runs in id order, and the cursor of the next page.
#[derive(Debug, Serialize)]
pub struct RunPage {
    pub runs: Vec<RunView>,
    pub next_after: Option<i64>,
}

/// The result of a run: its typed columns, and for the single run the parts of
/// `result.json` a reader wants next.
#[derive(Debug, Serialize)]
pub struct ResultView {
    pub class: String,
    pub q: f64,
    pub fragment_count: i64,
    pub largest_remnant_mass_fraction: f64,
    pub largest_remnant_density: f64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub code_version: String,
    pub computed_by: ComputedBy,
    #[serde(flatten)]
    pub detail: Option<ResultDetail>,
}

/// The attempt of the run that computed a result (another run's, when it was reused).
#[derive(Debug, Serialize)]
pub struct ComputedBy {
    pub run_id: i64,
    pub attempt: i64,
}

/// The parts of `result.json` shown with a single run; each is `null` when absent.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct ResultDetail {
    pub outcome: Value,
    pub fragment_counts: Value,
    pub remnants: Value,
    pub fragments: Value,
    pub restitution: Value,
    pub impact_speed: Value,
    pub diagnostics: Value,
    /// When the run ended and why (`end_time` or `settled`).
    pub ended: Value,
}

/// Why the run's last attempt failed.
#[derive(Debug, Serialize)]
pub struct RunErrorView {
    pub kind: String,
    pub message: Option<String>,
    pub diagnostics: Option<Value>,
}

impl RunView {
    pub fn new(row: &RunRow, detail: bool) -> RunView {
        let result = row.result.as_ref().map(|stored| {
            let r = &stored.record;
            ResultView {
                class: r.class.clone(),
                q: r.q,
                fragment_count: r.fragment_count,
                largest_remnant_mass_fraction: r.largest_remnant_mass_fraction,
                largest_remnant_density: r.largest_remnant_density,
                wall_seconds: r.wall_seconds,
                particle_steps_per_second: r.particle_steps_per_second,
                code_version: r.code_version.clone(),
                computed_by: ComputedBy { run_id: stored.run_id, attempt: stored.attempt },
                detail: detail.then(|| serde_json::from_str(&r.result_json).unwrap_or_default()),
            }
        });
        let error = row.error_kind.as_ref().map(|kind| RunErrorView {
            kind: kind.clone(),
            message: row.error_message.clone(),
            diagnostics: row.error_json.as_deref().map(parse_json),
        });
        RunView {
            id: row.id,
            sweep_id: row.sweep_id,
            point_index: row.point_index,
            level: row.level,
            params: parse_json(&row.params_json),
            state: row.state,
            attempt: row.attempt,
            failures: row.failures,
            max_attempts: row.max_attempts,
            progress: if row.state == RunState::Succeeded { 1.0 } else { row.progress },
            scenario_hash: row.scenario_hash.clone(),
            reused: row.reused,
            worker_id: row.worker_id.clone(),
            cancel_requested: row.cancel_requested,
            available_at: iso8601(row.available_at),
            lease_until: time(row.lease_until),
            heartbeat_at: time(row.heartbeat_at),
            started_at: time(row.started_at),
            finished_at: time(row.finished_at),
            result,
            error,
            scenario: detail.then(|| parse_json(&row.scenario_json)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(counts: StateCounts, work_left: f64) -> SweepRow {
        SweepRow {
            id: 1,
            name: "s".into(),
            base_json: "{}".into(),
            axes_json: "[]".into(),
            max_attempts: 3,
            created_at: 0,
            cancelled_at: None,
            counts,
            work_done: 0.0,
            work_left,
            first_started_at: None,
            last_finished_at: None,
            refine_json: None,
            refined_at: None,
            refined_points: 0,
        }
    }

    /// Issue 19: a cancelled sweep whose only run failed showed a full bar.
    #[test]
    fn progress_counts_failed_and_cancelled_runs_as_not_done() {
        let only_failed = StateCounts { failed: 1, ..Default::default() };
        assert_eq!(SweepView::new(&row(only_failed, 0.0), false).progress, 0.0);
        let mixed = StateCounts { succeeded: 3, failed: 1, running: 1, ..Default::default() };
        assert_eq!(SweepView::new(&row(mixed, 0.5), false).progress, 3.5 / 5.0);
        let done = StateCounts { succeeded: 4, ..Default::default() };
        assert_eq!(SweepView::new(&row(done, 0.0), false).progress, 1.0);
    }

    #[test]
    fn iso_dates() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(iso8601(951_782_400_000 + 1), "2000-02-29T00:00:00.001Z");
        assert_eq!(iso8601(1_767_225_599_999), "2025-12-31T23:59:59.999Z");
    }
}
