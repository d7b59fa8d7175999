//! What a run produces: the serialisable [`RunResult`] (`result.json`, the service's stored
//! result) and [`RunFailure`].

use accrete_analysis::{AnalysisParams, Fragment, FragmentCounts, MotionSample, Outcome, Restitution};
use accrete_sph::Scenario;
use serde::{Deserialize, Serialize};

/// A finished run: the scenario as run, its identity, the science and the diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The scenario after defaults (every field written out).
    pub scenario: Scenario,
    /// The code that ran it (crate version and git commit).
    pub code_version: String,
    /// The model code that ran it ([`crate::model_version`]); empty in results stored
    /// before it was recorded (their hash covers the commit instead).
    #[serde(default)]
    pub model_version: String,
    /// Content hash of the scenario and the model version.
    pub scenario_hash: String,
    /// Q = E_kin(end) / E_kin(start) in the centre-of-mass frame; NaN (`null` in JSON) when
    /// nothing moved at the start.
    #[serde(with = "nan_as_null")]
    pub q: f64,
    /// The outcome class, its sub-label, whether it had settled, and the evidence.
    pub outcome: Outcome,
    /// The largest fragments, most massive first: every fragment of at least
    /// `AnalysisOptions::listed_fragment_min_particles` particles, at most
    /// `AnalysisOptions::max_listed_fragments` of them. `fragment_counts` covers all.
    pub fragments: Vec<Fragment>,
    /// How many fragments of each size there were.
    pub fragment_counts: FragmentCounts,
    /// The resolved remnants (fragments with at least `analysis.large_fragment_min_particles`
    /// particles, at most four), with their densities to show compaction.
    pub remnants: Vec<Remnant>,
    /// Mass of the largest fragment over the total mass.
    pub largest_remnant_mass_fraction: f64,
    /// Mean (mass-weighted) density of the largest fragment [kg/m³].
    pub largest_remnant_density: f64,
    /// |v₁ − v₂| / v_impact of the two largest fragments, when both are resolved.
    pub restitution: Option<f64>,
    /// The same with its normal (signed, + separating) and tangential parts.
    pub restitution_components: Option<Restitution>,
    /// Relative speed of the two bodies' centres of mass at the start [m/s].
    pub impact_speed: Option<f64>,
    /// The collision sampled at 21 fixed times after contact (0, t_end/20, …, t_end): the
    /// main parts' relative motion, the two largest fragments, the kinetic energy and the
    /// force across the interface (+ tension) — the evidence behind `outcome.settled`.
    #[serde(default)]
    pub motion_history: Vec<MotionSample>,
    /// When the run ended and why: at `t_end`, or earlier because the outcome had settled
    /// (`stop = { when = "settled" }`).
    #[serde(default)]
    pub ended: RunEnd,
    /// The analysis parameters used (linking length, thresholds).
    pub analysis: AnalysisParams,
    /// How the run went numerically.
    pub diagnostics: RunDiagnostics,
}

/// Why the run ended where it did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunEnd {
    /// `end_time` (reached `t_end` after contact, or the no-contact deadline) or `settled`.
    pub reason: EndReason,
    /// Simulated time after first contact at the end [s] (none without contact).
    pub time_after_contact: Option<f64>,
    /// The scenario's `t_end` [s].
    pub planned_time_after_contact: f64,
}

/// See [`RunEnd`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Ran to `t_end` after contact (or to the no-contact deadline).
    #[default]
    EndTime,
    /// Stopped early: the outcome had settled.
    Settled,
}

/// Densities and composition of one remnant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Remnant {
    /// 1 for the largest fragment.
    pub rank: usize,
    /// Particles in the remnant.
    pub particles: usize,
    /// Its mass [kg].
    pub mass: f64,
    /// Its mass over the total mass.
    pub mass_fraction: f64,
    /// Its mass from each initial body [kg].
    pub mass_by_body: Vec<f64>,
    /// Mass-weighted mean of the particle densities [kg/m³].
    pub mean_density: f64,
    /// Mass over the volume of its particles [kg/m³].
    pub bulk_density: f64,
    /// Lowest particle density [kg/m³].
    pub min_density: f64,
    /// Highest particle density [kg/m³].
    pub max_density: f64,
    /// Mean porosity 1 − ρ/ρ_solid (porous material only).
    pub mean_porosity: Option<f64>,
    /// bulk_density / ρ₀: above 1 the remnant was compacted, below 1 dilated.
    pub compaction: f64,
    /// Shape: the inertia ellipsoid's b/a and c/a.
    pub axis_ratios: [f64; 2],
}

/// How the run went numerically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunDiagnostics {
    /// Time steps taken.
    pub steps: u64,
    /// Wall time of setup, time stepping and analysis [s].
    pub wall_seconds: f64,
    /// Integrated particles × steps / wall time of the time stepping alone (with mirror
    /// symmetry the simulated half or quarter: the work done, not the system's size).
    pub particle_steps_per_second: f64,
    /// Particles simulated.
    pub particles: usize,
    /// Threads of the kernel's pool.
    pub threads: usize,
    /// Simulated time of first contact [s].
    pub contact_time: Option<f64>,
    /// Simulated time at the end [s].
    pub final_time: f64,
    /// Σm(end) / Σm(start) − 1.
    pub mass_drift: f64,
    /// P(end) − P(start) [kg m/s].
    pub momentum_drift: [f64; 3],
    /// |ΔP| / Σ m|v|(start): the drift against the momentum the particles carried.
    pub momentum_drift_relative: f64,
    /// L(end) − L(start) about the centre of mass [kg m²/s].
    pub angular_momentum_drift: [f64; 3],
    /// |ΔL| / Σ m|r × v|(start), r and v relative to the centre of mass.
    pub angular_momentum_drift_relative: f64,
    /// Kinetic energy at the start and the end.
    pub energy: EnergyBudget,
    /// Density range at the end [kg/m³].
    pub density_min: f64,
    /// The highest particle density at the end [kg/m³].
    pub density_max: f64,
    /// Mean number of neighbours per particle at the end.
    pub neighbours_mean: f64,
    /// The kernel's wall time per stage.
    pub stage_timings: serde_json::Value,
}

/// Centre-of-mass kinetic energy at the start and the end [J]. The model has no energy
/// equation (docs/model.md §1), so what is missing went into plastic work and
/// artificial viscosity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// At the start [J].
    pub initial_kinetic_energy: f64,
    /// At the end [J].
    pub final_kinetic_energy: f64,
    /// The difference [J].
    pub dissipated: f64,
}

/// Why a run produced no result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFailure {
    /// What kind of failure.
    pub kind: FailureKind,
    /// What went wrong, for a person.
    pub message: String,
    /// For kernel failures: step, time and the diagnostics of the last state.
    pub diagnostics: Option<serde_json::Value>,
}

impl RunFailure {
    /// A failure without diagnostics.
    pub fn new(kind: FailureKind, message: impl Into<String>) -> Self {
        RunFailure { kind, message: message.into(), diagnostics: None }
    }
}

/// The kinds of failure of a run. Written as their snake_case names (`result.json`; the
/// service stores them under the same names, beside the kinds only its queue produces).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The scenario does not validate, or a setting contradicts it.
    InvalidScenario,
    /// A value of the kernel (or of the analysis) became NaN or infinite.
    NonFinite,
    /// The adaptive time step fell below its floor.
    TimeStepCollapse,
    /// A density grew without bound.
    RunawayDensity,
    /// The kinetic energy grew past the energy put in: a numerical instability.
    EnergyGain,
    /// The run was asked to stop.
    Cancelled,
    /// The run's code panicked, or its thread pool could not be built.
    Panic,
}

impl FailureKind {
    /// Every kind.
    pub const ALL: [FailureKind; 7] = [
        FailureKind::InvalidScenario,
        FailureKind::NonFinite,
        FailureKind::TimeStepCollapse,
        FailureKind::RunawayDensity,
        FailureKind::EnergyGain,
        FailureKind::Cancelled,
        FailureKind::Panic,
    ];

    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureKind::InvalidScenario => "invalid_scenario",
            FailureKind::NonFinite => "non_finite",
            FailureKind::TimeStepCollapse => "time_step_collapse",
            FailureKind::RunawayDensity => "runaway_density",
            FailureKind::EnergyGain => "energy_gain",
            FailureKind::Cancelled => "cancelled",
            FailureKind::Panic => "panic",
        }
    }

    /// The kind of a name, if it is one.
    pub fn parse(s: &str) -> Option<FailureKind> {
        FailureKind::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

impl std::fmt::Display for FailureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.kind, self.message)
    }
}

impl std::error::Error for RunFailure {}

/// JSON has no NaN: write it as `null` and read `null` back as NaN.
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}
