//! The bridge to `accrete-runner`: the only module that calls the simulation. It turns a
//! run's outcome into what storage keeps (typed columns plus the full result JSON).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use accrete_runner::{Observer, Progress, RunFailure, RunOptions, RunResult, Scenario};

use accrete_runner::files::Collector;

use super::artifacts::{self, ArtifactSettings};
use crate::storage::{FailureKind, FailureRecord, NewArtifact, ResultRecord};

/// Latest progress fraction of a run, written by the simulation thread every step and read
/// by the heartbeat at its own (bounded) rate.
#[derive(Default)]
pub struct ProgressCell(AtomicU64);

impl ProgressCell {
    /// Record the fraction of the simulated time done.
    pub fn set(&self, fraction: f64) {
        self.0.store(fraction.clamp(0.0, 1.0).to_bits(), Ordering::Relaxed);
    }
    /// The fraction last recorded.
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

struct RunObserver {
    progress: Arc<ProgressCell>,
    collector: Option<Collector>,
}

impl Observer for RunObserver {
    fn on_progress(&mut self, p: &Progress) {
        // Only an atomic store: cheap enough for every step.
        if p.fraction.is_finite() {
            self.progress.set(p.fraction);
        }
    }
    fn on_step(&mut self, sim: &accrete_sph::Simulation) {
        if let Some(c) = self.collector.as_mut() {
            // A run ends when it reaches t_end or when a stop is requested (settled).
            c.on_step(sim, sim.is_finished() || sim.stop_was_requested());
        }
    }
}

/// A finished run: its outcome, and the artifacts rendered from it (none on failure).
pub struct Executed {
    /// The result to store, or why there is none.
    pub outcome: Result<ResultRecord, FailureRecord>,
    /// The files rendered for a computed result (empty on failure).
    pub artifacts: Vec<NewArtifact>,
}

/// Run one scenario to the end (blocking: call from a blocking thread), then render its
/// artifacts as `settings` says.
pub fn execute(
    scenario: &Scenario,
    threads: usize,
    progress: Arc<ProgressCell>,
    cancel: &AtomicBool,
    settings: &ArtifactSettings,
) -> Executed {
    let collector = (settings.max_bytes > 0).then(|| Collector::new(scenario));
    let mut observer = RunObserver { progress, collector };
    let options = RunOptions { threads: Some(threads) };
    match accrete_runner::run(scenario, &options, &mut observer, cancel) {
        Ok(result) => {
            let outcome = to_record(&result);
            let artifacts = match (&outcome, observer.collector.as_mut()) {
                (Ok(_), Some(c)) => artifacts::render(scenario, c, &result, settings),
                _ => Vec::new(),
            };
            Executed { outcome, artifacts }
        }
        Err(failure) => Executed { outcome: Err(failure_record(&failure)), artifacts: Vec::new() },
    }
}

fn to_record(result: &RunResult) -> Result<ResultRecord, FailureRecord> {
    check_storable(result)?;
    // `result.json` as `accrete run` writes it (schema version, units); a worker's run is
    // never stopped early by a signal (a shutdown gives its claim back instead).
    let document = accrete_runner::files::result_document(result, None);
    let json = document.and_then(|d| serde_json::to_string(&d)).map_err(|e| FailureRecord {
        kind: FailureKind::Panic,
        message: format!("result does not serialise: {e}"),
        diagnostics_json: None,
    })?;
    Ok(ResultRecord {
        scenario_hash: result.scenario_hash.clone(),
        code_version: result.code_version.clone(),
        // The names `result.json` holds (a runner test checks they are the serde names).
        class: result.outcome.class.as_str().to_string(),
        q: result.q,
        // Resolved fragments (at least `min_particles` particles); the full counts are in the JSON.
        fragment_count: result.fragment_counts.large as i64,
        largest_remnant_mass_fraction: result.largest_remnant_mass_fraction,
        largest_remnant_density: result.largest_remnant_density,
        wall_seconds: result.diagnostics.wall_seconds,
        particle_steps_per_second: result.diagnostics.particle_steps_per_second,
        result_json: json,
        sub_label: Some(result.outcome.sub_label.as_str().to_string()),
        settled: result.outcome.settled,
    })
}

/// The typed result columns hold numbers; an undefined one (Q of bodies that never moved
/// is 0/0) would fail every attempt to store the result, so the run fails at once instead.
fn check_storable(result: &RunResult) -> Result<(), FailureRecord> {
    let values = [
        ("q", result.q, "Q = E_kin(end) / E_kin(start) is undefined: the bodies start with no kinetic energy in the centre-of-mass frame"),
        ("largest_remnant_mass_fraction", result.largest_remnant_mass_fraction, "no remnant was found"),
        ("largest_remnant_density", result.largest_remnant_density, "no remnant was found"),
        ("diagnostics.wall_seconds", result.diagnostics.wall_seconds, "the run's clock failed"),
        ("diagnostics.particle_steps_per_second", result.diagnostics.particle_steps_per_second, "the run's clock failed"),
    ];
    match values.iter().find(|(_, v, _)| !v.is_finite()) {
        None => Ok(()),
        Some((name, v, why)) => Err(FailureRecord {
            kind: FailureKind::InvalidResult,
            message: format!("the run finished but its result cannot be stored: {name} is {v} ({why})"),
            diagnostics_json: None,
        }),
    }
}

/// A runner failure as the queue records it.
pub fn failure_record(failure: &RunFailure) -> FailureRecord {
    FailureRecord {
        kind: failure.kind.into(),
        message: failure.message.clone(),
        diagnostics_json: failure.diagnostics.as_ref().map(|d| d.to_string()),
    }
}
