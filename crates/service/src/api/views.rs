//! JSON views of stored rows (what the API returns).

use serde_json::{json, Value};

use crate::spec::Axis;
use crate::storage::{now_millis, Millis, RunRow, RunState, SweepRow};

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

fn time(ms: Option<Millis>) -> Value {
    ms.map_or(Value::Null, |m| Value::String(iso8601(m)))
}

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
    match (row.cancelled_at.is_some(), active) {
        (true, 0) => "cancelled",
        (true, _) if c.pending == 0 => "cancelling",
        (_, 0) if c.failed > 0 => "failed",
        (_, 0) => "succeeded",
        _ if c.running == 0 && c.succeeded + c.failed + c.cancelled == 0 => "queued",
        _ => "running",
    }
}

pub fn sweep(row: &SweepRow, detail: bool) -> Value {
    let c = row.counts;
    let active_total = c.total() - c.failed - c.cancelled;
    let fraction = if active_total == 0 { 1.0 } else { (1.0 - row.work_left / active_total as f64).clamp(0.0, 1.0) };
    let now = now_millis();
    let finished = c.pending + c.running == 0;
    let end = if finished { row.last_finished_at.unwrap_or(now).max(row.created_at) } else { now };
    let elapsed = (end - row.created_at) as f64 / 1000.0;
    // Rate of simulated work since the first run started; ETA is the rest at that rate.
    let eta = match (finished, row.first_started_at) {
        (true, _) => Some(0.0),
        (false, Some(started)) if row.work_done > 0.0 => {
            let computing = (now - started).max(1) as f64 / 1000.0;
            Some(row.work_left * computing / row.work_done)
        }
        _ => None,
    };
    let mut v = json!({
        "id": row.id,
        "name": row.name,
        "status": sweep_status(row),
        "created_at": iso8601(row.created_at),
        "cancelled_at": time(row.cancelled_at),
        "max_attempts": row.max_attempts,
        "axes": axes(row),
        "runs": c.total(),
        "counts": c,
        "progress": fraction,
        "elapsed_seconds": elapsed,
        "eta_seconds": eta,
    });
    if detail {
        v["base"] = parse_json(&row.base_json);
    }
    v
}

pub fn run(row: &RunRow, detail: bool) -> Value {
    let mut v = json!({
        "id": row.id,
        "sweep_id": row.sweep_id,
        "point_index": row.point_index,
        "params": parse_json(&row.params_json),
        "state": row.state,
        "attempt": row.attempt,
        "failures": row.failures,
        "max_attempts": row.max_attempts,
        "progress": if row.state == RunState::Succeeded { 1.0 } else { row.progress },
        "scenario_hash": row.scenario_hash,
        "reused": row.reused,
        "worker_id": row.worker_id,
        "cancel_requested": row.cancel_requested,
        "available_at": iso8601(row.available_at),
        "lease_until": time(row.lease_until),
        "heartbeat_at": time(row.heartbeat_at),
        "started_at": time(row.started_at),
        "finished_at": time(row.finished_at),
        "result": Value::Null,
        "error": Value::Null,
    });
    if let Some(stored) = &row.result {
        let r = &stored.record;
        let mut result = json!({
            "class": r.class,
            "q": r.q,
            "fragment_count": r.fragment_count,
            "largest_remnant_mass_fraction": r.largest_remnant_mass_fraction,
            "largest_remnant_density": r.largest_remnant_density,
            "wall_seconds": r.wall_seconds,
            "particle_steps_per_second": r.particle_steps_per_second,
            "code_version": r.code_version,
            "computed_by": { "run_id": stored.run_id, "attempt": stored.attempt },
        });
        if detail {
            let full = parse_json(&r.result_json);
            for key in
                ["outcome", "fragment_counts", "remnants", "fragments", "restitution", "impact_speed", "diagnostics"]
            {
                result[key] = full.get(key).cloned().unwrap_or(Value::Null);
            }
        }
        v["result"] = result;
    }
    if let Some(kind) = &row.error_kind {
        v["error"] = json!({
            "kind": kind,
            "message": row.error_message,
            "diagnostics": row.error_json.as_deref().map(parse_json),
        });
    }
    if detail {
        v["scenario"] = parse_json(&row.scenario_json);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(iso8601(951_782_400_000 + 1), "2000-02-29T00:00:00.001Z");
        assert_eq!(iso8601(1_767_225_599_999), "2025-12-31T23:59:59.999Z");
    }
}
