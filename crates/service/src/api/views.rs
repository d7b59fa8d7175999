//! What the API returns for sweeps and runs: views of the stored rows, serialised as they
//! are declared; the schemas `Sweep`, `Run` and `RunResultSummary` of the OpenAPI document
//! are derived from them (the doc comments are the descriptions).

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use super::schemas;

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

/// Where a sweep is, derived from its runs' states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SweepStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelling,
    Cancelled,
}

/// Derived status of a sweep from its run counts.
pub fn sweep_status(row: &SweepRow) -> SweepStatus {
    let c = &row.counts;
    let active = c.pending + c.running;
    // Refinement still to look at the finished runs: more may come.
    let refining = row.refine_json.is_some() && row.refined_at.is_none();
    match (row.cancelled_at.is_some(), active) {
        (true, 0) => SweepStatus::Cancelled,
        (false, 0) if refining => SweepStatus::Running,
        (true, _) if c.pending == 0 => SweepStatus::Cancelling,
        (_, 0) if c.failed > 0 => SweepStatus::Failed,
        (_, 0) => SweepStatus::Succeeded,
        _ if c.running == 0 && c.succeeded + c.failed + c.cancelled == 0 => SweepStatus::Queued,
        _ => SweepStatus::Running,
    }
}

/// A sweep: `GET /api/v1/sweeps/{id}` and the entries of `GET /api/v1/sweeps`.
#[derive(Debug, Serialize, ToSchema)]
#[schema(as = Sweep)]
pub struct SweepView {
    pub id: i64,
    pub name: String,
    #[schema(inline)]
    pub status: SweepStatus,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime, required)]
    pub cancelled_at: Option<String>,
    pub max_attempts: u32,
    pub axes: Vec<Axis>,
    pub runs: u64,
    #[schema(inline)]
    pub counts: StateCounts,
    /// Share of the sweep's runs computed (running runs count by their progress; failed and
    /// cancelled runs as not done)
    pub progress: f64,
    pub elapsed_seconds: f64,
    #[schema(required)]
    pub eta_seconds: Option<f64>,
    /// The resolved base scenario (single sweep only)
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub base: Option<Value>,
}

/// A page of sweeps, newest first, and the cursor of the next page.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepPage {
    pub sweeps: Vec<SweepView>,
    #[schema(required)]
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
#[derive(Debug, Serialize, ToSchema)]
#[schema(as = Run)]
pub struct RunView {
    pub id: i64,
    pub sweep_id: i64,
    pub point_index: i64,
    /// Refinement level: 0 for the initial grid
    #[schema(minimum = 0)]
    pub level: i64,
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: Value,
    pub state: RunState,
    /// Claims so far (the fencing token)
    pub attempt: i64,
    pub failures: i64,
    pub max_attempts: i64,
    pub progress: f64,
    pub scenario_hash: String,
    pub reused: bool,
    #[schema(required)]
    pub worker_id: Option<String>,
    pub cancel_requested: bool,
    #[schema(format = DateTime)]
    pub available_at: String,
    #[schema(format = DateTime, required)]
    pub lease_until: Option<String>,
    #[schema(format = DateTime, required)]
    pub heartbeat_at: Option<String>,
    #[schema(format = DateTime, required)]
    pub started_at: Option<String>,
    #[schema(format = DateTime, required)]
    pub finished_at: Option<String>,
    #[schema(required)]
    pub result: Option<ResultView>,
    #[schema(inline, required)]
    pub error: Option<RunErrorView>,
    /// The scenario run (single run only)
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub scenario: Option<Value>,
}

/// A page of runs in id order, and the cursor of the next page.
#[derive(Debug, Serialize, ToSchema)]
pub struct RunPage {
    pub runs: Vec<RunView>,
    #[schema(required)]
    pub next_after: Option<i64>,
}

/// The result of a run: its typed columns, and for the single run the parts of
/// `result.json` a reader wants next (absent from the runs of a list; `null` where the
/// result has none).
#[derive(Debug, Serialize, ToSchema)]
#[schema(as = RunResultSummary)]
pub struct ResultView {
    #[schema(schema_with = schemas::outcome_class)]
    pub class: String,
    /// `null` where Q is not a finite number.
    #[schema(value_type = Option<f64>, required)]
    pub q: f64,
    /// Resolved fragments
    pub fragment_count: i64,
    pub largest_remnant_mass_fraction: f64,
    pub largest_remnant_density: f64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub code_version: String,
    #[schema(inline)]
    pub computed_by: ComputedBy,
    /// Class, sub-label, reason and evidence (single run only)
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub outcome: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub fragment_counts: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Vec<Value>)]
    pub remnants: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Vec<Value>)]
    pub fragments: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<f64>)]
    pub restitution: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<f64>)]
    pub impact_speed: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub diagnostics: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = schemas::run_end)]
    pub ended: Option<Value>,
}

/// The attempt of the run that computed a result (another run's, when it was reused).
#[derive(Debug, Serialize, ToSchema)]
pub struct ComputedBy {
    pub run_id: i64,
    pub attempt: i64,
}

/// The parts of `result.json` shown with a single run; each is `null` when absent.
#[derive(Debug, Default, Deserialize)]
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
#[derive(Debug, Serialize, ToSchema)]
pub struct RunErrorView {
    #[schema(schema_with = schemas::failure_kind)]
    pub kind: String,
    #[schema(required)]
    pub message: Option<String>,
    #[schema(value_type = Value, required)]
    pub diagnostics: Option<Value>,
}

impl ResultView {
    /// With the parts of `result.json` that a single run shows.
    fn with_detail(self, d: ResultDetail) -> ResultView {
        ResultView {
            outcome: Some(d.outcome),
            fragment_counts: Some(d.fragment_counts),
            remnants: Some(d.remnants),
            fragments: Some(d.fragments),
            restitution: Some(d.restitution),
            impact_speed: Some(d.impact_speed),
            diagnostics: Some(d.diagnostics),
            ended: Some(d.ended),
            ..self
        }
    }
}

impl RunView {
    pub fn new(row: &RunRow, detail: bool) -> RunView {
        let result = row.result.as_ref().map(|stored| {
            let r = &stored.record;
            let view = ResultView {
                class: r.class.clone(),
                q: r.q,
                fragment_count: r.fragment_count,
                largest_remnant_mass_fraction: r.largest_remnant_mass_fraction,
                largest_remnant_density: r.largest_remnant_density,
                wall_seconds: r.wall_seconds,
                particle_steps_per_second: r.particle_steps_per_second,
                code_version: r.code_version.clone(),
                computed_by: ComputedBy { run_id: stored.run_id, attempt: stored.attempt },
                outcome: None,
                fragment_counts: None,
                remnants: None,
                fragments: None,
                restitution: None,
                impact_speed: None,
                diagnostics: None,
                ended: None,
            };
            if detail {
                view.with_detail(serde_json::from_str(&r.result_json).unwrap_or_default())
            } else {
                view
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
