//! Stability stress cases, each measured rather than merely passed: a sphere at rest, a
//! gentle contact followed for many steps, a freely spinning sphere over several
//! revolutions (both momentum forms), jittered lattices, and a grid of extreme inputs.
//! The fast versions run as `cargo test` (crates/bench/tests); the long ones through
//! `accrete bench stability`, with the numbers in `docs/benchmarks/stability.md`.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use accrete_runner::RunOptions;
pub use accrete_sph::builders::{collision, elastic, sirono};
use accrete_sph::scenario::MaterialSpec;
use accrete_sph::{builders, Scenario, Simulation};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

mod table;

pub use table::markdown;

/// Sizes of the long cases.
#[derive(Clone, Debug)]
pub struct StabilityOptions {
    /// Particles in the spinning sphere.
    pub particles: u64,
    /// Turns the spinning sphere is followed for.
    pub revolutions: f64,
    /// Steps each quiet case (rest, gentle contact) is followed for.
    pub rest_steps: u64,
    /// Particles in the larger body of the extreme-input grid and of the quiet cases.
    pub grid_particles: u64,
    /// Whether to run the extreme-input grid (32 runs).
    pub grid: bool,
}

/// One unit sphere with angular velocity ω about z, its lattice jittered by `jitter`
/// spacings.
pub fn sphere(material: MaterialSpec, particles: u64, omega: f64, jitter: f64, t_end: f64) -> Scenario {
    let mut scenario = builders::spinning_sphere(material, particles, omega, t_end);
    scenario.name = "stability-sphere".into();
    scenario.resolution.jitter = jitter;
    scenario
}

/// Smallest distance between two particles over the lattice spacing (clumping: the
/// tensile instability pulls pairs together well below one spacing).
pub fn min_pair_distance(positions: &[Vector3<f64>], spacing: f64) -> f64 {
    // O(N²) is fine at the stress tests' sizes (a few thousand particles).
    let mut best = f64::INFINITY;
    for (i, a) in positions.iter().enumerate() {
        for b in &positions[i + 1..] {
            best = best.min((a - b).norm_squared());
        }
    }
    best.sqrt() / spacing
}

/// A quiet case followed step by step: what noise it reached.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct QuietCase {
    /// What the case is, e.g. `Sirono sphere at rest, jitter 0.1`.
    pub name: String,
    /// Particles simulated (0 when the scenario was rejected).
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached [s].
    pub simulated_seconds: f64,
    /// Wall time of the case [s].
    pub wall_seconds: f64,
    /// Largest particle speed reached [m/s] (for the gentle contact: over the impact speed).
    pub max_speed: f64,
    /// Largest ‖S‖ reached [Pa].
    pub max_stress: f64,
    /// Largest |ρ/ρ₀ − 1| reached.
    pub max_density_deviation: f64,
    /// Smallest pair distance over the spacing at the start.
    pub min_pair_distance_start: f64,
    /// The same at the end: a drop means particles clumped.
    pub min_pair_distance_end: f64,
    /// |P(end)| over Σ m |v| (start) (or over the total mass × 1 m/s at rest).
    pub momentum_drift: f64,
    /// Why the scenario was rejected or the run stopped early, if it did.
    pub failure: Option<String>,
}

/// Run `scenario` for `steps` steps (or to its end), tracking the noise.
pub fn quiet_case(name: &str, scenario: &Scenario, steps: u64) -> QuietCase {
    let started = Instant::now();
    let mut sim = match Simulation::new(scenario) {
        Ok(s) => s,
        Err(e) => {
            return QuietCase {
                name: name.into(),
                particles: 0,
                steps: 0,
                simulated_seconds: 0.0,
                wall_seconds: 0.0,
                max_speed: f64::NAN,
                max_stress: f64::NAN,
                max_density_deviation: f64::NAN,
                min_pair_distance_start: f64::NAN,
                min_pair_distance_end: f64::NAN,
                momentum_drift: f64::NAN,
                failure: Some(e.to_string()),
            }
        }
    };
    let rho0 = scenario.material.initial_density();
    let d = sim.spacing();
    let p0 = sim.particles();
    let scale = p0.mass.iter().zip(&p0.velocity).map(|(m, v)| m * v.norm()).sum::<f64>().max(p0.mass.iter().sum());
    let start_distance = min_pair_distance(&p0.position, d);
    let (mut max_speed, mut max_stress, mut max_rho) = (0.0f64, 0.0f64, 0.0f64);
    let mut failure = None;
    while sim.step_count() < steps && !sim.is_finished() {
        if let Err(e) = sim.step() {
            failure = Some(e.to_string());
            break;
        }
        let dg = sim.diagnostics();
        max_stress = max_stress.max(dg.deviatoric_stress_max);
        max_rho = max_rho.max((dg.density_max / rho0 - 1.0).abs()).max((dg.density_min / rho0 - 1.0).abs());
        max_speed = max_speed.max(sim.particles().velocity.iter().map(|v| v.norm()).fold(0.0, f64::max));
    }
    let p = sim.particles();
    let momentum: Vector3<f64> = p.mass.iter().zip(&p.velocity).map(|(m, v)| *m * v).sum();
    QuietCase {
        name: name.into(),
        particles: p.len(),
        steps: sim.step_count(),
        simulated_seconds: sim.time(),
        wall_seconds: started.elapsed().as_secs_f64(),
        max_speed,
        max_stress,
        max_density_deviation: max_rho,
        min_pair_distance_start: start_distance,
        min_pair_distance_end: min_pair_distance(&p.position, d),
        momentum_drift: momentum.norm() / scale,
        failure,
    }
}

/// The freely spinning sphere, sampled once per tenth of a revolution.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpinCase {
    /// Resolution, momentum form, Courant factor and jitter, e.g. `spin N=2000 study momentum C=0.3`.
    pub name: String,
    /// Particles simulated.
    pub particles: usize,
    /// Whether the momentum equation used the corrected (energy-consistent) gradients.
    pub corrected_momentum: bool,
    /// Courant factor of the run.
    pub courant: f64,
    /// Lattice jitter as a fraction of the spacing (0: perfect lattice).
    pub jitter: f64,
    /// Steps taken.
    pub steps: u64,
    /// Revolutions reached (fewer than asked for when the run failed).
    pub revolutions: f64,
    /// Wall time of the case [s].
    pub wall_seconds: f64,
    /// Largest |L_z(t) − L_z(0)| / L_z(0).
    pub max_angular_momentum_drift: f64,
    /// Non-rigid kinetic energy (E_kin − ½ ω·L with ω = I⁻¹L) over the rigid one, sampled
    /// every tenth of a revolution.
    pub non_rigid_fraction: Vec<f64>,
    /// Largest particle distance from the centre of mass over the initial one, at the end.
    pub radius_ratio_end: f64,
    /// Largest ‖S‖ in the last revolution over the centrifugal scale ρω²R².
    pub stress_over_centrifugal: f64,
    /// e-folding time of the non-rigid energy from a log-linear fit over the last
    /// revolution [s] (None when it does not grow: the fitted rate ≤ 0).
    pub e_folding_seconds: Option<f64>,
    /// Why the scenario was rejected or the run stopped early, if it did.
    pub failure: Option<String>,
}

/// Kinetic energy split into the rigid rotation (½ ω·L, ω = I⁻¹L) and the rest.
fn rigid_split(sim: &Simulation) -> (f64, f64, f64) {
    let p = sim.particles();
    let m_tot: f64 = p.mass.iter().sum();
    let x_cm: Vector3<f64> = p.position.iter().zip(&p.mass).map(|(x, m)| x * *m).sum::<Vector3<f64>>() / m_tot;
    let v_cm: Vector3<f64> = p.velocity.iter().zip(&p.mass).map(|(v, m)| v * *m).sum::<Vector3<f64>>() / m_tot;
    let (mut l, mut inertia, mut ke, mut r_max) = (Vector3::zeros(), Matrix3::zeros(), 0.0, 0.0f64);
    for i in 0..p.len() {
        let r = p.position[i] - x_cm;
        let v = p.velocity[i] - v_cm;
        let m = p.mass[i];
        l += m * r.cross(&v);
        inertia += m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
        ke += 0.5 * m * v.norm_squared();
        r_max = r_max.max(r.norm());
    }
    let omega = inertia.try_inverse().map_or(Vector3::zeros(), |inv| inv * l);
    let rigid = 0.5 * omega.dot(&l);
    (rigid, (ke - rigid).max(0.0), r_max)
}

/// Spin an elastic unit sphere at ω = 2 rad/s for `revolutions` turns.
pub fn spin_case(particles: u64, revolutions: f64, corrected_momentum: bool, courant: f64, jitter: f64) -> SpinCase {
    let omega = 2.0;
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut scenario = sphere(elastic(), particles, omega, jitter, revolutions * period);
    scenario.numerics.corrected_momentum = corrected_momentum;
    scenario.numerics.courant = courant;
    let started = Instant::now();
    let name = format!(
        "spin N={particles} {} C={courant}{}",
        if corrected_momentum { "corrected momentum" } else { "study momentum" },
        if jitter > 0.0 { format!(" jitter {jitter}") } else { String::new() }
    );
    let mut case = SpinCase {
        name,
        particles: 0,
        corrected_momentum,
        courant,
        jitter,
        steps: 0,
        revolutions: 0.0,
        wall_seconds: 0.0,
        max_angular_momentum_drift: 0.0,
        non_rigid_fraction: Vec::new(),
        radius_ratio_end: f64::NAN,
        stress_over_centrifugal: f64::NAN,
        e_folding_seconds: None,
        failure: None,
    };
    let mut sim = match Simulation::new(&scenario) {
        Ok(s) => s,
        Err(e) => {
            case.failure = Some(e.to_string());
            return case;
        }
    };
    case.particles = sim.particles().len();
    let l0 = sim.initial_diagnostics().angular_momentum[2];
    let (rigid0, _, r0) = rigid_split(&sim);
    let sample_every = period / 10.0;
    let mut next_sample = 0.0;
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut last_rev_stress = 0.0f64;
    while !sim.is_finished() {
        if let Err(e) = sim.step() {
            case.failure = Some(e.to_string());
            break;
        }
        let d = sim.diagnostics();
        case.max_angular_momentum_drift = case.max_angular_momentum_drift.max((d.angular_momentum[2] - l0).abs() / l0);
        if sim.time() >= scenario.t_end - period {
            last_rev_stress = last_rev_stress.max(d.deviatoric_stress_max);
        }
        if sim.time() >= next_sample {
            let (_, non_rigid, _) = rigid_split(&sim);
            case.non_rigid_fraction.push(non_rigid / rigid0);
            samples.push((sim.time(), non_rigid));
            next_sample += sample_every;
        }
    }
    let (_, _, r_end) = rigid_split(&sim);
    case.steps = sim.step_count();
    case.revolutions = sim.time() / period;
    case.wall_seconds = started.elapsed().as_secs_f64();
    case.radius_ratio_end = r_end / r0;
    case.stress_over_centrifugal = last_rev_stress / (100.0 * omega * omega);
    let tail: Vec<(f64, f64)> = samples
        .iter()
        .copied()
        .filter(|(t, e)| *t >= sim.time() - period && *e > 0.0)
        .map(|(t, e)| (t, e.ln()))
        .collect();
    if tail.len() >= 4 {
        let n = tail.len() as f64;
        let (st, se) = tail.iter().fold((0.0, 0.0), |a, (t, e)| (a.0 + t, a.1 + e));
        let (mt, me) = (st / n, se / n);
        let (num, den) = tail.iter().fold((0.0, 0.0), |a, (t, e)| (a.0 + (t - mt) * (e - me), a.1 + (t - mt).powi(2)));
        let rate = num / den;
        // Energy grows as amplitude squared: the amplitude e-folds in 2/rate.
        case.e_folding_seconds = (rate > 0.0).then(|| 2.0 / rate);
    }
    case
}

/// One run of the extreme-input grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GridCase {
    /// Compressive strength Σ₀ of both bodies [Pa].
    pub compressive_strength: f64,
    /// Tensile strength T₀ of both bodies [Pa].
    pub tensile_strength: f64,
    /// Relative speed of approach [m/s].
    pub speed: f64,
    /// Impact parameter b [m] (0: head-on; r₀ + r₁: grazing).
    pub impact_parameter: f64,
    /// Projectile radius over the target's (1 m).
    pub radius_ratio: f64,
    /// Particles simulated (0 for a failed run).
    pub particles: usize,
    /// Steps taken (0 for a failed run).
    pub steps: u64,
    /// Wall time of the run [s].
    pub wall_seconds: f64,
    /// `result` (with the outcome class), or the typed failure kind.
    pub ended_with: String,
    /// Non-finite numbers found in a result (must be empty).
    pub non_finite: Vec<String>,
}

/// The corners of the ranges: Σ₀, T₀ ∈ {1, 10⁶} Pa, v ∈ {0.1, 100} m/s, radius
/// ratio ∈ {1, 0.1}, b ∈ {0, r₀ + r₁}; each scenario with its axes [Σ₀, T₀, v, b, r₀/r₁].
pub fn grid_scenarios(particles: u64, t_end: f64) -> Vec<(Scenario, [f64; 5])> {
    let mut out = Vec::new();
    for sigma in [1.0, 1e6] {
        for t0 in [1.0, 1e6] {
            for v in [0.1, 100.0] {
                for ratio in [1.0, 0.1] {
                    let radii = [ratio, 1.0];
                    for b in [0.0, radii[0] + radii[1]] {
                        let s = collision(sirono(sigma, t0), particles, radii, v, b, t_end);
                        out.push((s, [sigma, t0, v, b, ratio]));
                    }
                }
            }
        }
    }
    out
}

/// Names of the non-finite numbers in a result.
pub fn non_finite_fields(r: &accrete_runner::RunResult) -> Vec<String> {
    let mut bad = Vec::new();
    let mut check = |name: &str, x: f64| {
        if !x.is_finite() {
            bad.push(name.to_string());
        }
    };
    check("q", r.q);
    check("largest_remnant_mass_fraction", r.largest_remnant_mass_fraction);
    check("largest_remnant_density", r.largest_remnant_density);
    let d = &r.diagnostics;
    check("energy.final_kinetic_energy", d.energy.final_kinetic_energy);
    check("momentum_drift_relative", d.momentum_drift_relative);
    check("angular_momentum_drift_relative", d.angular_momentum_drift_relative);
    check("density_min", d.density_min);
    check("density_max", d.density_max);
    for (k, f) in r.fragments.iter().enumerate() {
        for (name, x) in [("mass", f.mass), ("mean_density", f.mean_density)] {
            check(&format!("fragments[{k}].{name}"), x);
        }
        for x in f.velocity {
            check(&format!("fragments[{k}].velocity"), x);
        }
    }
    bad
}

/// Run one grid scenario through the production path ([`accrete_runner::run`]); `axes`
/// as [`grid_scenarios`] gives them.
pub fn grid_case(scenario: &Scenario, axes: [f64; 5]) -> GridCase {
    let started = Instant::now();
    let [sigma, t0, v, b, ratio] = axes;
    let result = accrete_runner::run(scenario, &RunOptions { threads: None }, &mut (), &AtomicBool::new(false));
    let (ended_with, non_finite, particles, steps) = match &result {
        Ok(r) => (
            format!("result: {:?}", r.outcome.class).to_lowercase(),
            non_finite_fields(r),
            r.diagnostics.particles,
            r.diagnostics.steps,
        ),
        Err(f) => (format!("failure: {}", f.kind), Vec::new(), 0, 0),
    };
    GridCase {
        compressive_strength: sigma,
        tensile_strength: t0,
        speed: v,
        impact_parameter: b,
        radius_ratio: ratio,
        particles,
        steps,
        wall_seconds: started.elapsed().as_secs_f64(),
        ended_with,
        non_finite,
    }
}

/// Everything `accrete bench stability` measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StabilityReport {
    /// The sphere at rest (perfect and jittered lattice) and the gentle contact.
    pub quiet: Vec<QuietCase>,
    /// The spinning sphere: both momentum forms, on a perfect and a jittered lattice.
    pub spin: Vec<SpinCase>,
    /// The extreme-input grid (empty unless [`StabilityOptions::grid`]).
    pub grid: Vec<GridCase>,
}

/// Run every case on a pool of `threads` threads (`None`: one per core).
pub fn run_all(o: &StabilityOptions, threads: Option<usize>) -> Result<StabilityReport, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.unwrap_or(0)).build()?;
    Ok(pool.install(|| {
        let n = o.particles;
        // The quiet cases cost a fixed 10⁴ steps; they run at the grid's coarse size.
        let nq = o.grid_particles;
        let mut quiet = Vec::new();
        eprintln!("sphere at rest");
        quiet.push(quiet_case(
            "Sirono sphere at rest",
            &sphere(sirono(600.0, 6000.0), nq, 0.0, 0.0, 1e3),
            o.rest_steps,
        ));
        quiet.push(quiet_case(
            "Sirono sphere at rest, jitter 0.1",
            &sphere(sirono(600.0, 6000.0), nq, 0.0, 0.1, 1e3),
            o.rest_steps,
        ));
        eprintln!("gentle contact");
        quiet.push(quiet_case(
            "gentle contact v = 0.1 m/s (Sirono)",
            &collision(sirono(600.0, 6000.0), nq, [1.0, 1.0], 0.1, 0.0, 1e3),
            o.rest_steps,
        ));
        let mut spin = Vec::new();
        for (corrected, courant, jitter) in [(false, 0.3, 0.0), (true, 0.3, 0.0), (false, 0.3, 0.1), (true, 0.3, 0.1)] {
            eprintln!("spin corrected={corrected} courant={courant} jitter={jitter}");
            spin.push(spin_case(n, o.revolutions, corrected, courant, jitter));
        }
        let mut grid = Vec::new();
        if o.grid {
            for (s, axes) in grid_scenarios(o.grid_particles, 0.05) {
                eprintln!("grid {axes:?}");
                grid.push(grid_case(&s, axes));
            }
        }
        StabilityReport { quiet, spin, grid }
    }))
}
