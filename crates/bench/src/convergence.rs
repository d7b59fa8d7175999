//! Run time against error: a resolution ladder of one scenario, and numerics variations
//! at a fixed resolution.
//!
//! Every run goes through [`accrete_runner::run`] (the production path), so wall time and
//! particle-steps/s are what a sweep pays. Errors are relative differences against a
//! reference run — the finest of the ladder — which is itself only an approximation of the
//! converged answer; the Richardson estimate from the three finest runs says how far the
//! reference may still be from it.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use accrete_runner::{scenario_hash, RunOptions, RunResult};
use accrete_sph::scenario::IntegratorKind;
use accrete_sph::{Observer, Progress, Scenario};
use serde::{Deserialize, Serialize};

use crate::richardson::{extrapolate, Extrapolation};

/// One run to make: a label, the particle count per body it was asked for, the scenario.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// Row name in the tables and file name in the cache, e.g. `N=4000` or `rk2`.
    pub label: String,
    /// Particles asked for in the larger body (`resolution.particles`).
    pub particles_per_body: u64,
    /// The scenario to run.
    pub scenario: Scenario,
}

/// What one run cost and produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// The run's [`RunSpec::label`].
    pub label: String,
    /// [`scenario_hash`] of the scenario and model version: a cached run with it ran the same physics.
    pub scenario_hash: String,
    /// Particles asked for in the larger body.
    pub particles_per_body: u64,
    /// Particles simulated (0 for a failed run).
    pub particles: usize,
    /// Lattice spacing [m].
    pub spacing: f64,
    /// Time steps taken.
    pub steps: u64,
    /// Setup, stepping and analysis [s].
    pub wall_seconds: f64,
    /// Throughput of the time stepping: particles × steps / wall time [1/s].
    pub particle_steps_per_second: f64,
    /// Threads of the kernel's pool.
    pub threads: usize,
    /// Simulated time after first contact at the end (shorter than t_end when settled).
    pub time_after_contact: f64,
    /// Q = E_kin(end) / E_kin(start) in the centre-of-mass frame (NaN for a failed run).
    pub q: f64,
    /// Outcome class as the API names it (`failed` for a failed run).
    pub outcome: String,
    /// Whether the classifier found the outcome settled (`None`: a failed run, or a
    /// measurement stored before this was recorded).
    #[serde(default)]
    pub settled: Option<bool>,
    /// M₁ / M_total: mass fraction of the largest fragment.
    pub largest_fraction: f64,
    /// M₂ / M_total: mass fraction of the second largest fragment.
    pub second_fraction: f64,
    /// Mean density of the largest remnant [kg/m³].
    pub remnant_density: f64,
    /// |ΔP| / Σ m|v|(start): relative drift of the linear momentum over the run.
    pub momentum_drift: f64,
    /// |ΔL| / Σ m|r × v|(start): relative drift of the angular momentum about the centre of mass.
    pub angular_momentum_drift: f64,
    /// Single-particle fragments at the end (the "free debris" a skip could exclude).
    #[serde(default)]
    pub single_particles: usize,
    /// Kernel wall time per stage [s]: neighbour search, rate passes, integration, diagnostics.
    #[serde(default)]
    pub stage_seconds: [f64; 4],
    /// Typed failure of the run (kind: message), if it produced no result.
    pub failure: Option<String>,
}

impl Measurement {
    fn from_result(spec: &RunSpec, hash: String, r: &RunResult) -> Self {
        let d = &r.diagnostics;
        Measurement {
            label: spec.label.clone(),
            scenario_hash: hash,
            particles_per_body: spec.particles_per_body,
            particles: d.particles,
            spacing: r.analysis.spacing,
            steps: d.steps,
            wall_seconds: d.wall_seconds,
            particle_steps_per_second: d.particle_steps_per_second,
            threads: d.threads,
            time_after_contact: d.final_time - d.contact_time.unwrap_or(0.0),
            q: r.q,
            // The class as the API and result.json name it (`at_rest_without_sticking`).
            outcome: serde_json::to_value(r.outcome.class)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_else(|| format!("{:?}", r.outcome.class)),
            settled: r.outcome.settled,
            largest_fraction: r.outcome.evidence.largest_fraction,
            second_fraction: r.outcome.evidence.second_fraction,
            remnant_density: r.largest_remnant_density,
            momentum_drift: d.momentum_drift_relative,
            angular_momentum_drift: d.angular_momentum_drift_relative,
            single_particles: r.fragment_counts.single_particle,
            stage_seconds: ["neighbours", "rates", "integration", "diagnostics"]
                .map(|k| d.stage_timings.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN)),
            failure: None,
        }
    }

    /// The value of a compared quantity.
    pub fn value(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Q => self.q,
            Quantity::LargestFraction => self.largest_fraction,
            Quantity::RemnantDensity => self.remnant_density,
        }
    }
}

/// The quantities whose error is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Quantity {
    /// Q = E_kin(end)/E_kin(start).
    Q,
    /// M₁ / M_total.
    LargestFraction,
    /// Mean density of the largest remnant [kg/m³].
    RemnantDensity,
}

impl Quantity {
    /// Every quantity, in the order of the error columns and of `ErrorTable::errors`.
    pub const ALL: [Quantity; 3] = [Quantity::Q, Quantity::LargestFraction, Quantity::RemnantDensity];

    /// Column heading in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Q => "Q",
            Quantity::LargestFraction => "M1/M",
            Quantity::RemnantDensity => "rho_remnant",
        }
    }
}

/// |x / reference − 1|, NaN where either is missing.
pub fn relative_error(x: f64, reference: f64) -> f64 {
    if x.is_finite() && reference.is_finite() && reference != 0.0 {
        (x / reference - 1.0).abs()
    } else {
        f64::NAN
    }
}

/// Log lines on stderr every tenth of the run, so a long ladder shows it is alive.
struct Heartbeat {
    label: String,
    next: f64,
    started: Instant,
}

impl Observer for Heartbeat {
    fn on_progress(&mut self, p: &Progress) {
        if p.fraction >= self.next {
            eprintln!(
                "  [{}] {:>3.0} %  step {}  t = {:.4} s  ({:.0} s wall)",
                self.label,
                100.0 * p.fraction,
                p.step,
                p.time,
                self.started.elapsed().as_secs_f64()
            );
            self.next += 0.1;
        }
    }
}

/// Which stored measurements [`measure_run`] may reuse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reuse {
    /// Only one made by the same code version from the same scenario (the hash).
    SameHash,
    /// Any one stored under the label (the scenario hash includes the code version, so a
    /// commit that does not touch the physics would otherwise force a re-run).
    SameLabel,
}

/// Run one spec. With `cache`, a measurement stored there is reused per `reuse` instead
/// of re-running (long ladders survive an interruption). Skips such as stopping when
/// settled are the scenario's own (`stop`, `numerics.symmetry`), as in the product.
pub fn measure_run(spec: &RunSpec, threads: Option<usize>, cache: Option<&Path>, reuse: Reuse) -> Measurement {
    let hash = scenario_hash(&spec.scenario);
    let file = cache.map(|dir| dir.join(format!("{}.json", sanitize(&spec.label))));
    if let Some(f) = &file {
        if let Some(m) = std::fs::read_to_string(f).ok().and_then(|t| serde_json::from_str::<Measurement>(&t).ok()) {
            if m.scenario_hash == hash || reuse == Reuse::SameLabel {
                eprintln!("  [{}] reused {}", spec.label, f.display());
                return m;
            }
        }
    }
    let mut beat = Heartbeat { label: spec.label.clone(), next: 0.0, started: Instant::now() };
    let cancel = AtomicBool::new(false);
    let result = accrete_runner::run(&spec.scenario, &RunOptions { threads }, &mut beat, &cancel);
    let m = match result {
        Ok(r) => Measurement::from_result(spec, hash, &r),
        Err(failure) => Measurement {
            label: spec.label.clone(),
            scenario_hash: hash,
            particles_per_body: spec.particles_per_body,
            particles: 0,
            spacing: accrete_sph::setup::scenario_spacing(&spec.scenario),
            steps: 0,
            wall_seconds: 0.0,
            particle_steps_per_second: 0.0,
            threads: threads.unwrap_or(0),
            time_after_contact: 0.0,
            q: f64::NAN,
            outcome: "failed".into(),
            settled: None,
            largest_fraction: f64::NAN,
            second_fraction: f64::NAN,
            remnant_density: f64::NAN,
            momentum_drift: f64::NAN,
            angular_momentum_drift: f64::NAN,
            single_particles: 0,
            stage_seconds: [f64::NAN; 4],
            failure: Some(failure.to_string()),
        },
    };
    if let Some(f) = &file {
        if let Ok(text) = serde_json::to_string_pretty(&m) {
            let _ = std::fs::write(f, text);
        }
    }
    m
}

fn sanitize(label: &str) -> String {
    label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' }).collect()
}

/// The ladder: `base` at each particle count per body (larger body).
pub fn ladder(base: &Scenario, particles: &[u64]) -> Vec<RunSpec> {
    particles
        .iter()
        .map(|&n| {
            let mut s = base.clone();
            s.resolution.particles = Some(n);
            s.resolution.spacing = None;
            RunSpec { label: format!("N={n}"), particles_per_body: n, scenario: s }
        })
        .collect()
}

/// Numerics variations of `base` at its resolution: the baseline first, then one change
/// each (Courant factor, h/spacing, artificial viscosity, correction tensor, momentum form,
/// integrator).
pub fn numerics_variations(base: &Scenario, particles: u64) -> Vec<RunSpec> {
    let mut base = base.clone();
    base.resolution.particles = Some(particles);
    base.resolution.spacing = None;
    let n0 = base.numerics.clone();
    let mut out = vec![RunSpec { label: "baseline".into(), particles_per_body: particles, scenario: base.clone() }];
    let mut add = |label: String, f: &dyn Fn(&mut Scenario)| {
        let mut s = base.clone();
        f(&mut s);
        out.push(RunSpec { label, particles_per_body: particles, scenario: s });
    };
    add(format!("courant {}", n0.courant / 2.0), &|s| s.numerics.courant = n0.courant / 2.0);
    add(format!("courant {}", (n0.courant * 2.0).min(1.0)), &|s| s.numerics.courant = (n0.courant * 2.0).min(1.0));
    add("h/spacing 1.3".into(), &|s| s.numerics.smoothing_length_factor = 1.3);
    add("h/spacing 1.5".into(), &|s| s.numerics.smoothing_length_factor = 1.5);
    add("AV off".into(), &|s| s.numerics.artificial_viscosity.enabled = false);
    add("AV without Sirono switch".into(), &|s| s.numerics.artificial_viscosity.sirono_switch = false);
    add("no correction tensor".into(), &|s| s.numerics.correction_tensor = false);
    add("corrected momentum".into(), &|s| s.numerics.corrected_momentum = true);
    add("rk2".into(), &|s| s.numerics.integrator = IntegratorKind::Rk2);
    out
}

/// Error of every run against a reference, per quantity, and the Richardson estimates.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ErrorTable {
    /// Label of the reference run (the finest of a ladder, or the baseline).
    pub reference: String,
    /// errors[k][q]: run k, quantity `Quantity::ALL[q]`.
    pub errors: Vec<[f64; 3]>,
    /// Per quantity, from the three finest successful runs (ladders only).
    pub richardson: [Option<Extrapolation>; 3],
}

/// Errors of `runs` against `reference`; with `ladder`, also the Richardson estimates.
pub fn errors_against(runs: &[Measurement], reference: &Measurement, ladder: bool) -> ErrorTable {
    let errors = runs.iter().map(|m| Quantity::ALL.map(|q| relative_error(m.value(q), reference.value(q)))).collect();
    let richardson = Quantity::ALL.map(|q| {
        if !ladder {
            return None;
        }
        let mut ok: Vec<&Measurement> = runs.iter().filter(|m| m.failure.is_none() && m.value(q).is_finite()).collect();
        ok.sort_by(|a, b| a.spacing.total_cmp(&b.spacing));
        (ok.len() >= 3).then(|| extrapolate([0, 1, 2].map(|k| (ok[k].spacing, ok[k].value(q))))).flatten()
    });
    ErrorTable { reference: reference.label.clone(), errors, richardson }
}

/// The finest successful run of a ladder (smallest spacing).
pub fn finest(runs: &[Measurement]) -> Option<&Measurement> {
    runs.iter().filter(|m| m.failure.is_none()).min_by(|a, b| a.spacing.total_cmp(&b.spacing))
}
