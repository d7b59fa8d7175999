//! Prometheus text exposition. Two kinds of series:
//! - this process's own counters and histogram (runs it finished by outcome, failures by
//!   kind, HTTP responses by status, run durations): every node exports its own, and
//!   Prometheus sums them;
//! - database-wide gauges (runs by state, queue depth), the same whichever node is asked:
//!   exported only where `--database-metrics` is on (turn it off on all nodes but one, or
//!   sums over nodes count every run once per node).
//!
//! Written by hand (a few dozen lines) rather than with a metrics crate: the exposition
//! format is simple and the series are few.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::storage::{FailureKind, MetricsSnapshot, RunState};

/// Upper bounds of the run-duration histogram [s].
const DURATION_BUCKETS: &[f64] = &[1.0, 5.0, 15.0, 60.0, 300.0, 900.0, 3600.0, 4.0 * 3600.0, 24.0 * 3600.0];

/// In-process worker occupancy and counters.
#[derive(Default)]
pub struct WorkerStats {
    /// Workers this process runs.
    pub workers: AtomicUsize,
    busy: AtomicUsize,
    counters: Mutex<Counters>,
}

#[derive(Default)]
struct Counters {
    /// Runs this process computed, by outcome class.
    finished: BTreeMap<String, u64>,
    /// Failed attempts of this process, by failure kind.
    failures: BTreeMap<&'static str, u64>,
    /// HTTP responses, by status code.
    http: BTreeMap<u16, u64>,
    /// Counts of computed runs per duration bucket (not cumulative; the last is +Inf).
    duration_buckets: Vec<u64>,
    duration_sum: f64,
    duration_count: u64,
    particle_steps: f64,
}

/// Marks a worker busy while alive.
pub struct Busy<'a>(&'a AtomicUsize);

impl Drop for Busy<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

impl WorkerStats {
    /// Count a worker as busy until the guard is dropped.
    pub fn busy(&self) -> Busy<'_> {
        self.busy.fetch_add(1, Ordering::Relaxed);
        Busy(&self.busy)
    }
    /// Workers computing a run now.
    pub fn busy_now(&self) -> usize {
        self.busy.load(Ordering::Relaxed)
    }

    fn with<R>(&self, f: impl FnOnce(&mut Counters) -> R) -> R {
        let mut guard = self.counters.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut guard)
    }

    /// A run computed here finished with outcome `class` after `seconds` of wall time.
    pub fn run_finished(&self, class: &str, seconds: f64, particle_steps_per_second: f64) {
        self.with(|c| {
            *c.finished.entry(class.to_string()).or_default() += 1;
            if c.duration_buckets.is_empty() {
                c.duration_buckets = vec![0; DURATION_BUCKETS.len() + 1];
            }
            let k = DURATION_BUCKETS.iter().position(|&le| seconds <= le).unwrap_or(DURATION_BUCKETS.len());
            c.duration_buckets[k] += 1;
            if seconds.is_finite() {
                c.duration_sum += seconds;
                if particle_steps_per_second.is_finite() {
                    c.particle_steps += particle_steps_per_second * seconds;
                }
            }
            c.duration_count += 1;
        });
    }

    /// Count a failed attempt of this process.
    pub fn run_failed(&self, kind: FailureKind) {
        self.with(|c| *c.failures.entry(kind.as_str()).or_default() += 1);
    }

    /// Count a response by status.
    pub fn http_response(&self, status: u16) {
        self.with(|c| *c.http.entry(status).or_default() += 1);
    }
}

/// A label value with `\`, `"` and newlines escaped, as the exposition format wants.
fn label(value: &str) -> String {
    value.replace('\\', "\\\\").replace('"', "\\\"").replace('\n', "\\n")
}

/// The metrics text; `database` is `None` where this node does not export database-wide series.
pub fn render(database: Option<&MetricsSnapshot>, stats: &WorkerStats) -> String {
    let mut out = String::new();
    out.push_str("# HELP accrete_build_info Version of this process (always 1).\n# TYPE accrete_build_info gauge\n");
    let _ = writeln!(
        out,
        "accrete_build_info{{version=\"{}\",code_version=\"{}\"}} 1",
        env!("CARGO_PKG_VERSION"),
        label(accrete_runner::code_version())
    );
    stats.with(|c| {
        out.push_str("# HELP accrete_runs_finished_total Runs computed by this process, by outcome.\n");
        out.push_str("# TYPE accrete_runs_finished_total counter\n");
        for (class, n) in &c.finished {
            let _ = writeln!(out, "accrete_runs_finished_total{{outcome=\"{}\"}} {n}", label(class));
        }
        out.push_str("# HELP accrete_run_failures_total Failed run attempts of this process, by kind.\n");
        out.push_str("# TYPE accrete_run_failures_total counter\n");
        for (kind, n) in &c.failures {
            let _ = writeln!(out, "accrete_run_failures_total{{kind=\"{}\"}} {n}", label(kind));
        }
        out.push_str("# HELP accrete_http_requests_total HTTP requests answered by this process, by status.\n");
        out.push_str("# TYPE accrete_http_requests_total counter\n");
        for (status, n) in &c.http {
            let _ = writeln!(out, "accrete_http_requests_total{{status=\"{status}\"}} {n}");
        }
        out.push_str("# HELP accrete_run_duration_seconds Wall time of runs computed by this process.\n");
        out.push_str("# TYPE accrete_run_duration_seconds histogram\n");
        let mut cumulative = 0;
        for (k, &le) in DURATION_BUCKETS.iter().enumerate() {
            cumulative += c.duration_buckets.get(k).copied().unwrap_or(0);
            let _ = writeln!(out, "accrete_run_duration_seconds_bucket{{le=\"{le}\"}} {cumulative}");
        }
        let _ = writeln!(out, "accrete_run_duration_seconds_bucket{{le=\"+Inf\"}} {}", c.duration_count);
        let _ = writeln!(out, "accrete_run_duration_seconds_sum {}", c.duration_sum);
        let _ = writeln!(out, "accrete_run_duration_seconds_count {}", c.duration_count);
        // A counter, not an average: the rate is this over accrete_run_duration_seconds_sum.
        out.push_str("# HELP accrete_particle_steps_total Particle-steps computed by this process.\n");
        out.push_str("# TYPE accrete_particle_steps_total counter\n");
        let _ = writeln!(out, "accrete_particle_steps_total {}", c.particle_steps);
    });
    out.push_str("# HELP accrete_workers Worker tasks of this process.\n# TYPE accrete_workers gauge\n");
    let _ = writeln!(out, "accrete_workers {}", stats.workers.load(Ordering::Relaxed));
    out.push_str(
        "# HELP accrete_workers_busy Workers of this process computing a run.\n# TYPE accrete_workers_busy gauge\n",
    );
    let _ = writeln!(out, "accrete_workers_busy {}", stats.busy_now());

    if let Some(snapshot) = database {
        let c = &snapshot.counts;
        out.push_str("# HELP accrete_runs Runs in the database by state.\n# TYPE accrete_runs gauge\n");
        for state in RunState::ALL {
            let n = match state {
                RunState::Pending => c.pending,
                RunState::Running => c.running,
                RunState::Succeeded => c.succeeded,
                RunState::Failed => c.failed,
                RunState::Cancelled => c.cancelled,
            };
            let _ = writeln!(out, "accrete_runs{{state=\"{}\"}} {n}", state.as_str());
        }
        out.push_str(
            "# HELP accrete_queue_depth Pending runs available to claim now.\n# TYPE accrete_queue_depth gauge\n",
        );
        let _ = writeln!(out, "accrete_queue_depth {}", snapshot.queue_depth);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_is_cumulative_and_counters_end_in_total() {
        let stats = WorkerStats::default();
        for s in [0.5, 3.0, 20.0] {
            stats.run_finished("sticking", s, 1000.0);
        }
        stats.run_failed(FailureKind::NonFinite);
        stats.http_response(201);
        stats.http_response(201);
        let text = render(Some(&MetricsSnapshot::default()), &stats);
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"1\"} 1\n"));
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"5\"} 2\n"));
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"60\"} 3\n"));
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"+Inf\"} 3\n"));
        assert!(text.contains("accrete_run_duration_seconds_count 3\n"));
        assert!(text.contains("accrete_particle_steps_total 23500\n"));
        assert!(text.contains("accrete_runs_finished_total{outcome=\"sticking\"} 3\n"));
        assert!(text.contains("accrete_run_failures_total{kind=\"non_finite\"} 1\n"));
        assert!(text.contains("accrete_http_requests_total{status=\"201\"} 2\n"));
        assert!(text.contains("accrete_build_info{version=\""));
        assert!(text.contains("accrete_runs{state=\"pending\"} 0\n"));
        // Every counter's name ends in _total, and no gauge is an average.
        for line in text.lines().filter(|l| l.starts_with("# TYPE")) {
            let parts: Vec<&str> = line.split_whitespace().collect();
            if parts[3] == "counter" {
                assert!(parts[2].ends_with("_total"), "{line}");
            }
            assert!(!parts[2].contains("per_second"), "{line}");
        }
    }

    #[test]
    fn database_series_only_where_enabled() {
        let text = render(None, &WorkerStats::default());
        assert!(!text.contains("accrete_runs{"));
        assert!(!text.contains("accrete_queue_depth"));
        assert!(text.contains("accrete_workers "));
    }
}
