//! What a run reports to its driver: progress after every step, the observer hooks that
//! receive it, the summary of a completed run, and the typed failure of one that stopped
//! early. Plain data (serde), so a service can store and send it as it is.

use serde::{Deserialize, Serialize};

use super::Simulation;
use crate::diagnostics::Diagnostics;

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// NaN or infinity in the state.
    NonFinite,
    /// The adaptive step fell below `numerics.dt_floor`.
    TimeStepCollapse,
    /// A density left the admissible range (≤ 0 or beyond the runaway factor).
    RunawayDensity,
    /// The kinetic energy grew past the energy put in (the initial kinetic energy and any
    /// probe's kicks) by more than [`super::ENERGY_GAIN_LIMIT`]: the bodies start
    /// unstressed, so only a numerical instability can create that energy.
    EnergyGain,
    /// The caller's cancellation flag was set.
    Cancelled,
}

/// A run that stopped early, with the diagnostics of the last state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[error("{kind:?} at step {step} (t = {time:.6e} s): {message}")]
pub struct SimulationError {
    /// What went wrong.
    pub kind: FailureKind,
    /// The detail, e.g. which field of which particle is not finite.
    pub message: String,
    /// Steps completed when the run stopped.
    pub step: u64,
    /// Simulated time when the run stopped [s].
    pub time: f64,
    /// Diagnostics of the last completed step.
    pub diagnostics: Diagnostics,
}

/// Reported after every step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time since the start [s].
    pub time: f64,
    /// Time of first contact, once it happened [s].
    pub contact_time: Option<f64>,
    /// Simulated time after contact at which the run ends [s].
    pub t_end: f64,
    /// Fraction of `t_end` done after contact (0 before contact).
    pub fraction: f64,
    /// The step just taken [s].
    pub dt: f64,
}

/// Hooks a driver passes to [`Simulation::run`]; both are called after every step.
pub trait Observer {
    /// Where the run stands (for a progress bar or a job's status).
    fn on_progress(&mut self, _progress: &Progress) {}
    /// The whole state (for snapshots, or [`Simulation::request_stop`]).
    fn on_step(&mut self, _simulation: &Simulation) {}
}

/// An observer that ignores everything.
impl Observer for () {}

/// How a completed run went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time at the end [s].
    pub final_time: f64,
    /// Time of first contact [s]; `None` when the bodies never touched.
    pub contact_time: Option<f64>,
    /// Diagnostics of the initial state, before the first step.
    pub initial: Diagnostics,
    /// Diagnostics after the last step.
    pub last: Diagnostics,
    /// Wall time per stage of the whole run.
    pub timings: StageTimings,
}

/// Wall time spent per stage [s].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    /// Building the neighbour lists, re-sorting the particles included.
    pub neighbours: f64,
    /// The pair passes (velocity gradient and force).
    pub rates: f64,
    /// Updating the state between the passes (equation of state and plasticity included).
    pub integration: f64,
    /// Measuring the diagnostics after each step.
    pub diagnostics: f64,
    /// How often the neighbour lists were built (a count, not seconds).
    pub neighbour_rebuilds: u64,
    /// Force-pass evaluations of single particles (a count): N per global step, fewer with
    /// individual time steps. The work measure of a run.
    #[serde(default)]
    pub particle_steps: u64,
}
