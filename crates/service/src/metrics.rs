//! Prometheus text exposition: run counts and queue depth from the database (so every
//! process reports the same totals), busy workers from this process.

use std::fmt::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::storage::{MetricsSnapshot, RunState};

/// Upper bounds of the run-duration histogram [s].
const DURATION_BUCKETS: &[f64] = &[1.0, 5.0, 15.0, 60.0, 300.0, 900.0, 3600.0, 4.0 * 3600.0, 24.0 * 3600.0];

/// In-process worker occupancy.
#[derive(Default)]
pub struct WorkerStats {
    pub workers: AtomicUsize,
    busy: AtomicUsize,
}

/// Marks a worker busy while alive.
pub struct Busy<'a>(&'a AtomicUsize);

impl Drop for Busy<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

impl WorkerStats {
    pub fn busy(&self) -> Busy<'_> {
        self.busy.fetch_add(1, Ordering::Relaxed);
        Busy(&self.busy)
    }
    pub fn busy_now(&self) -> usize {
        self.busy.load(Ordering::Relaxed)
    }
}

pub fn render(snapshot: &MetricsSnapshot, stats: &WorkerStats) -> String {
    let mut out = String::new();
    let c = &snapshot.counts;
    out.push_str("# HELP accrete_runs Runs by state.\n# TYPE accrete_runs gauge\n");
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
    out.push_str("# HELP accrete_queue_depth Pending runs available to claim now.\n# TYPE accrete_queue_depth gauge\n");
    let _ = writeln!(out, "accrete_queue_depth {}", snapshot.queue_depth);

    out.push_str("# HELP accrete_run_duration_seconds Wall time of computed runs.\n");
    out.push_str("# TYPE accrete_run_duration_seconds histogram\n");
    for &le in DURATION_BUCKETS {
        let n = snapshot.run_seconds.iter().filter(|&&s| s <= le).count();
        let _ = writeln!(out, "accrete_run_duration_seconds_bucket{{le=\"{le}\"}} {n}");
    }
    let total: f64 = snapshot.run_seconds.iter().sum();
    let _ = writeln!(out, "accrete_run_duration_seconds_bucket{{le=\"+Inf\"}} {}", snapshot.run_seconds.len());
    let _ = writeln!(out, "accrete_run_duration_seconds_sum {total}");
    let _ = writeln!(out, "accrete_run_duration_seconds_count {}", snapshot.run_seconds.len());

    out.push_str("# HELP accrete_particle_steps_per_second Mean particle-steps per second of computed runs.\n");
    out.push_str("# TYPE accrete_particle_steps_per_second gauge\n");
    let rates = &snapshot.particle_steps_per_second;
    let mean = if rates.is_empty() { 0.0 } else { rates.iter().sum::<f64>() / rates.len() as f64 };
    let _ = writeln!(out, "accrete_particle_steps_per_second {mean}");

    out.push_str("# HELP accrete_workers Worker tasks of this process.\n# TYPE accrete_workers gauge\n");
    let _ = writeln!(out, "accrete_workers {}", stats.workers.load(Ordering::Relaxed));
    out.push_str(
        "# HELP accrete_workers_busy Workers of this process computing a run.\n# TYPE accrete_workers_busy gauge\n",
    );
    let _ = writeln!(out, "accrete_workers_busy {}", stats.busy_now());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_is_cumulative_and_counts_match() {
        let snapshot = MetricsSnapshot { run_seconds: vec![0.5, 3.0, 20.0], ..Default::default() };
        let text = render(&snapshot, &WorkerStats::default());
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"1\"} 1\n"));
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"5\"} 2\n"));
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"60\"} 3\n"));
        assert!(text.contains("accrete_run_duration_seconds_bucket{le=\"+Inf\"} 3\n"));
        assert!(text.contains("accrete_run_duration_seconds_count 3\n"));
        assert!(text.contains("accrete_runs{state=\"pending\"} 0\n"));
    }
}
