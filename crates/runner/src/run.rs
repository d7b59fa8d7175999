//! Running one scenario through the kernel on its own thread pool and analysing the end
//! state.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use accrete_analysis::{
    analyse, assess_settledness, energy_ratio, friends_of_friends, main_parts_motion, Analysis, AnalysisError,
    AnalysisParams, ClassificationThresholds, CollisionContext, ContactProbe, Fragment, MotionSample, ParticleState,
};
use accrete_sph::scenario::MaterialSpec;
use accrete_sph::{
    FailureKind as KernelFailure, Observer, Particles, RunSummary, Scenario, Simulation, SimulationError,
};
use nalgebra::Vector3;

use crate::evidence::{self, Sampler, SettleCheck};
use crate::result::{EndReason, EnergyBudget, FailureKind, Remnant, RunDiagnostics, RunEnd, RunFailure, RunResult};

/// The support of the kernel's cubic spline in units of h (docs/model.md §3).
const KERNEL_SUPPORT: f64 = 2.0;
/// A fragment whose spin period exceeds this many times the simulated time has not turned
/// measurably: round-off leaves |ω| ~ 1e-16 rad/s (a "period" of ~1e16 s) on a body that
/// does not spin, so its period is reported as none rather than as a number.
const NO_SPIN_PERIODS: f64 = 1e6;
/// Remnants listed with their densities.
const MAX_REMNANTS: usize = 4;

/// How to run; `RunOptions::default()` is the production setting.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Worker threads of the run's own rayon pool; `None` (or 0) for one per core. The
    /// kernel's results do not depend on it.
    pub threads: Option<usize>,
}

/// How to analyse the final state; `AnalysisOptions::default()` is the standard analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// Friends-of-friends linking length over the lattice spacing (default 1.5, see
    /// [`AnalysisParams::linking_factor`]).
    pub linking_factor: Option<f64>,
    /// Outcome thresholds (default: [`ClassificationThresholds::default`]).
    pub thresholds: Option<ClassificationThresholds>,
    /// Fragments below this particle count are only counted, not listed (default 2: single
    /// particles are summarised in the counts).
    pub listed_fragment_min_particles: usize,
    /// At most this many fragments are listed in the result (default 1000).
    pub max_listed_fragments: usize,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            linking_factor: None,
            thresholds: None,
            listed_fragment_min_particles: 2,
            max_listed_fragments: 1000,
        }
    }
}

/// Run `scenario` to its end time and analyse the final state with the standard analysis.
///
/// The kernel runs inside a rayon pool of `options.threads` workers; `observer` sees every
/// step (progress, snapshots) and `cancel` is checked before every step. A panic anywhere in
/// the kernel or the analysis is caught and returned as kind `panic`, so a worker that
/// calls this survives any scenario. The observer must be `Send` because the run executes
/// on a worker thread of the pool while the calling thread waits.
pub fn run(
    scenario: &Scenario,
    options: &RunOptions,
    observer: &mut (dyn Observer + Send),
    cancel: &AtomicBool,
) -> Result<RunResult, RunFailure> {
    run_with_analysis(scenario, options, &AnalysisOptions::default(), observer, cancel)
}

/// [`run`] with non-default analysis options.
pub fn run_with_analysis(
    scenario: &Scenario,
    options: &RunOptions,
    analysis: &AnalysisOptions,
    observer: &mut (dyn Observer + Send),
    cancel: &AtomicBool,
) -> Result<RunResult, RunFailure> {
    let started = Instant::now();
    scenario.validate().map_err(|e| RunFailure::new(FailureKind::InvalidScenario, e.to_string()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads.unwrap_or(0))
        .build()
        .map_err(|e| RunFailure::new(FailureKind::Panic, format!("cannot build a thread pool: {e}")))?;
    let threads = pool.current_num_threads();
    let caught = pool.install(|| {
        catch_unwind(AssertUnwindSafe(|| simulate(scenario, analysis, observer, cancel, threads, started)))
    });
    caught.unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_string());
        Err(RunFailure::new(FailureKind::Panic, message))
    })
}

/// Conservation scales of the initial state, against which drifts are judged.
struct InitialState {
    impact_speed: Option<f64>,
    momentum_scale: f64,
    angular_momentum_scale: f64,
}

impl InitialState {
    fn of(particles: &Particles, bodies: usize) -> Self {
        let centres = evidence::state_of(particles).body_centres(bodies);
        let impact_speed = (bodies >= 2).then(|| (centres[0].2 - centres[1].2).norm());
        let total: f64 = particles.mass.iter().sum();
        let x_cm: Vector3<f64> =
            particles.position.iter().zip(&particles.mass).map(|(x, m)| x * *m).sum::<Vector3<f64>>() / total;
        let v_cm: Vector3<f64> =
            particles.velocity.iter().zip(&particles.mass).map(|(v, m)| v * *m).sum::<Vector3<f64>>() / total;
        let mut momentum_scale = 0.0;
        let mut angular_momentum_scale = 0.0;
        for i in 0..particles.len() {
            let m = particles.mass[i];
            momentum_scale += m * particles.velocity[i].norm();
            angular_momentum_scale += m * (particles.position[i] - x_cm).cross(&(particles.velocity[i] - v_cm)).norm();
        }
        InitialState { impact_speed, momentum_scale, angular_momentum_scale }
    }
}

fn simulate(
    scenario: &Scenario,
    options: &AnalysisOptions,
    observer: &mut dyn Observer,
    cancel: &AtomicBool,
    threads: usize,
    started: Instant,
) -> Result<RunResult, RunFailure> {
    let mut sim =
        Simulation::new(scenario).map_err(|e| RunFailure::new(FailureKind::InvalidScenario, e.to_string()))?;
    let initial = InitialState::of(sim.particles(), sim.body_masses().len());
    let params = analysis_params(scenario, &sim, options);
    let stepped = step(&mut sim, scenario, &initial, &params, observer, cancel)?;
    let (particles, simulated) = (sim.particles().len(), sim.simulated_particles());
    let analysing = Instant::now();
    let analysis = analyse_end(&mut sim, scenario, &initial, &params, &stepped, cancel)?;
    let end_analysis_seconds = analysing.elapsed().as_secs_f64();
    let Stepped { summary, stepping_seconds, settled_at, motion_history } = stepped;
    let ended = RunEnd {
        reason: if settled_at.is_some() { EndReason::Settled } else { EndReason::EndTime },
        time_after_contact: summary.contact_time.map(|t| summary.final_time - t),
        planned_time_after_contact: scenario.t_end,
    };
    let q = energy_ratio(summary.initial.kinetic_energy, summary.last.kinetic_energy).unwrap_or(f64::NAN);
    let remnants = remnants(&analysis, &params, scenario.material.initial_density());
    let run = RunCost { started, stepping_seconds, end_analysis_seconds, simulated, particles, threads };
    let diagnostics = diagnostics(&summary, &initial, &run);
    let fragments = listed_fragments(&analysis, options, summary.final_time);
    Ok(RunResult {
        scenario: scenario.clone(),
        code_version: crate::code_version().to_string(),
        model_version: crate::model_version().to_string(),
        scenario_hash: crate::scenario_hash(scenario),
        q,
        largest_remnant_mass_fraction: analysis.outcome.evidence.largest_fraction,
        largest_remnant_density: analysis.fragments.first().map_or(f64::NAN, |f| f.mean_density),
        restitution: analysis.restitution.as_ref().map(|r| r.coefficient),
        restitution_components: analysis.restitution.clone(),
        impact_speed: initial.impact_speed,
        outcome: analysis.outcome,
        fragment_counts: analysis.counts,
        fragments,
        remnants,
        motion_history,
        ended,
        analysis: params,
        diagnostics,
    })
}

/// What stepping the kernel to the end gave.
struct Stepped {
    summary: RunSummary,
    stepping_seconds: f64,
    /// Time after contact at which the run stopped as settled.
    settled_at: Option<f64>,
    motion_history: Vec<MotionSample>,
}

/// Step the kernel to the end time, or until settled when the scenario's stop rule says
/// so, sampling the collision's motion on the way.
fn step(
    sim: &mut Simulation,
    scenario: &Scenario,
    initial: &InitialState,
    params: &AnalysisParams,
    observer: &mut dyn Observer,
    cancel: &AtomicBool,
) -> Result<Stepped, RunFailure> {
    let stepping = Instant::now();
    let mut sampler = Sampler::new(observer, params, scenario.t_end);
    if let Some(rule) = scenario.stop.settled() {
        sampler = sampler.stopping_when_settled(SettleCheck {
            earliest: rule.min_fraction * scenario.t_end,
            impact_speed: initial.impact_speed,
            initial_kinetic_energy: sim.initial_diagnostics().kinetic_energy,
        });
    }
    let summary = sim.run(&mut sampler, cancel).map_err(kernel_failure)?;
    Ok(Stepped {
        summary,
        stepping_seconds: stepping.elapsed().as_secs_f64(),
        settled_at: sampler.settled_at,
        motion_history: sampler.samples,
    })
}

/// Analyse the final state as it was at the end: the test pull (made first, when the
/// bodies rest in contact) changes the simulation, not the state analysed.
fn analyse_end(
    sim: &mut Simulation,
    scenario: &Scenario,
    initial: &InitialState,
    params: &AnalysisParams,
    stepped: &Stepped,
    cancel: &AtomicBool,
) -> Result<Analysis, RunFailure> {
    let p = sim.particles().clone();
    let state = ParticleState::new(&p.position, &p.velocity, &p.mass, &p.density, &p.body).map_err(analysis_failure)?;
    let contact_probe = probe_if_resting(sim, scenario, &state, params, initial.impact_speed, cancel)?;
    // A run stopped as settled is assessed as ending where it stopped: the same test on
    // the same samples, so the classifier agrees with the stop.
    let settledness = assess_settledness(
        &stepped.motion_history,
        stepped.settled_at.unwrap_or(scenario.t_end),
        initial.impact_speed,
        stepped.summary.initial.kinetic_energy,
        &params.settle,
    );
    let ctx = CollisionContext {
        body_masses: sim.body_masses().to_vec(),
        impact_speed: initial.impact_speed,
        contact_probe,
        settledness: Some(settledness),
    };
    analyse(&state, params, &ctx).map_err(analysis_failure)
}

/// The largest resolved fragments with their densities (`rho0`: the initial density).
fn remnants(analysis: &Analysis, params: &AnalysisParams, rho0: f64) -> Vec<Remnant> {
    analysis
        .fragments
        .iter()
        .take_while(|f| f.particles >= params.large_fragment_min_particles)
        .take(MAX_REMNANTS)
        .enumerate()
        .map(|(k, f)| Remnant {
            rank: k + 1,
            particles: f.particles,
            mass: f.mass,
            mass_fraction: f.mass / analysis.outcome.evidence.total_mass,
            mass_by_body: f.mass_by_body.clone(),
            mean_density: f.mean_density,
            bulk_density: f.bulk_density,
            min_density: f.min_density,
            max_density: f.max_density,
            mean_porosity: f.mean_porosity,
            compaction: f.bulk_density / rho0,
            axis_ratios: f.axis_ratios,
        })
        .collect()
}

/// What the run cost: its clock, the particles stepped and the pool it ran on.
struct RunCost {
    started: Instant,
    stepping_seconds: f64,
    /// The test pull and the analysis of the final state, after the stepping [s].
    end_analysis_seconds: f64,
    /// Particles the kernel stepped (with mirror symmetry the simulated half or quarter).
    simulated: usize,
    particles: usize,
    threads: usize,
}

/// Conservation drifts, energy budget and cost of the run.
fn diagnostics(summary: &RunSummary, initial: &InitialState, run: &RunCost) -> RunDiagnostics {
    let (first, last) = (&summary.initial, &summary.last);
    let delta = |a: [f64; 3], b: [f64; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let momentum_drift = delta(first.momentum, last.momentum);
    let angular_momentum_drift = delta(first.angular_momentum, last.angular_momentum);
    let relative = |d: [f64; 3], scale: f64| if scale > 0.0 { Vector3::from(d).norm() / scale } else { 0.0 };
    RunDiagnostics {
        steps: summary.steps,
        wall_seconds: run.started.elapsed().as_secs_f64(),
        particle_steps_per_second: run.simulated as f64 * summary.steps as f64 / run.stepping_seconds.max(1e-9),
        particles: run.particles,
        threads: run.threads,
        contact_time: summary.contact_time,
        final_time: summary.final_time,
        mass_drift: last.total_mass / first.total_mass - 1.0,
        momentum_drift,
        momentum_drift_relative: relative(momentum_drift, initial.momentum_scale),
        angular_momentum_drift,
        angular_momentum_drift_relative: relative(angular_momentum_drift, initial.angular_momentum_scale),
        energy: EnergyBudget {
            initial_kinetic_energy: first.kinetic_energy,
            final_kinetic_energy: last.kinetic_energy,
            dissipated: first.kinetic_energy - last.kinetic_energy,
        },
        density_min: last.density_min,
        density_max: last.density_max,
        neighbours_mean: last.neighbours_mean,
        stage_timings: stage_timings(summary, run),
    }
}

/// The kernel's stages to the end of the stepping, and `end_analysis`: the test pull (a
/// continuation of the run, often a tenth of its steps) and the analysis of the final
/// state, which the kernel's own timings do not see.
fn stage_timings(summary: &RunSummary, run: &RunCost) -> serde_json::Value {
    let mut timings = serde_json::to_value(&summary.timings).unwrap_or_default();
    if let Some(map) = timings.as_object_mut() {
        map.insert("end_analysis".into(), run.end_analysis_seconds.into());
    }
    timings
}

/// The fragments listed in the result; a spin period too long to have been measured in
/// the simulated time is none.
fn listed_fragments(analysis: &Analysis, options: &AnalysisOptions, final_time: f64) -> Vec<Fragment> {
    analysis
        .fragments
        .iter()
        .filter(|f| f.particles >= options.listed_fragment_min_particles)
        .take(options.max_listed_fragments)
        .cloned()
        .map(|mut f| {
            if f.spin_period.is_some_and(|p| p > NO_SPIN_PERIODS * final_time.max(f64::MIN_POSITIVE)) {
                f.spin_period = None;
            }
            f
        })
        .collect()
}

/// The test pull, made when the two largest bodies' main parts end in one fragment at
/// rest along their line of centres (|v_n| ≤ f_rest · v_impact): only then can touching be
/// mistaken for sticking. Approaching or separating parts are classified by their motion.
fn probe_if_resting(
    sim: &mut Simulation,
    scenario: &Scenario,
    state: &ParticleState,
    params: &AnalysisParams,
    impact_speed: Option<f64>,
    cancel: &AtomicBool,
) -> Result<Option<ContactProbe>, RunFailure> {
    let Some(v) = impact_speed.filter(|v| *v > 0.0) else { return Ok(None) };
    let groups = friends_of_friends(state.position, params.linking_length());
    let range = params.interaction_range();
    let Some((motion, a, b)) = main_parts_motion(state, &groups, sim.body_masses(), range) else { return Ok(None) };
    if !motion.same_fragment || motion.normal_speed.abs() > params.thresholds.rest_speed_fraction * v {
        return Ok(None);
    }
    evidence::test_pull(sim, scenario, &a, &b, params.pull_speed_fraction * v, range, cancel)
        .map(Some)
        .map_err(kernel_failure)
}

/// Analysis defaults tied to this run: the lattice spacing, the kernel support 2h as the
/// touching range, and the solid density of a porous material.
fn analysis_params(scenario: &Scenario, sim: &Simulation, options: &AnalysisOptions) -> AnalysisParams {
    let spacing = sim.spacing();
    let mut params = AnalysisParams::for_spacing(spacing);
    params.interaction_range_factor = KERNEL_SUPPORT * sim.smoothing_length() / spacing;
    params.solid_density = match &scenario.material {
        MaterialSpec::Sirono(m) => Some(m.solid_density),
        MaterialSpec::Elastic(_) => None,
    };
    if let Some(f) = options.linking_factor {
        params.linking_factor = f;
    }
    if let Some(t) = &options.thresholds {
        params.thresholds = t.clone();
    }
    if let Some(rule) = scenario.stop.settled() {
        // The run's stop rule and its classification share one settledness test.
        params.settle = crate::profiles::Profile::settle_thresholds(rule);
    }
    params
}

fn kernel_failure(e: SimulationError) -> RunFailure {
    let kind = match e.kind {
        KernelFailure::NonFinite => FailureKind::NonFinite,
        KernelFailure::TimeStepCollapse => FailureKind::TimeStepCollapse,
        KernelFailure::RunawayDensity => FailureKind::RunawayDensity,
        KernelFailure::EnergyGain => FailureKind::EnergyGain,
        KernelFailure::Cancelled => FailureKind::Cancelled,
    };
    RunFailure {
        kind,
        message: e.message.clone(),
        diagnostics: Some(serde_json::json!({ "step": e.step, "time": e.time, "last": e.diagnostics })),
    }
}

fn analysis_failure(e: AnalysisError) -> RunFailure {
    let kind = match e {
        AnalysisError::BadValue { .. } => FailureKind::NonFinite,
        _ => FailureKind::Panic,
    };
    RunFailure::new(kind, format!("analysis of the final state: {e}"))
}
