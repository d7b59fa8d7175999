//! Individual (block) time steps (`numerics.time_bins`): with every particle in one bin they
//! are the global leapfrog; with the bins spread they keep mass exactly, momentum to the
//! accuracy of the prediction, the collision's energy budget close to the global step's,
//! and the same bits on any number of threads.

use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;

use accrete_sph::scenario::{IntegratorKind, TimeBinning};
use accrete_sph::{builders, Scenario, Simulation};

fn with_bins(mut scenario: Scenario, max_level: u32) -> Scenario {
    scenario.numerics.time_bins = TimeBinning { max_level, limiter_levels: 1, pair_signal: false };
    scenario
}

/// [`with_bins`] with each bin capped at the neighbours' wave bins.
fn with_pair_signal(scenario: Scenario, max_level: u32) -> Scenario {
    let mut scenario = with_bins(scenario, max_level);
    scenario.numerics.time_bins.pair_signal = true;
    scenario
}

/// Σ m |v| at the start: the scale momentum errors are measured against.
fn momentum_scale(sim: &Simulation) -> f64 {
    sim.particles().mass.iter().zip(&sim.particles().velocity).map(|(m, v)| m * v.norm()).sum()
}

/// A `dt_max` below every particle's own step puts all of them in bin 0, so each cycle is
/// one global leapfrog step. The drift is summed in two half steps instead of one, so the
/// two agree to round-off, not bit for bit: 1e-12 m on a 0.2 m spacing after 60 steps.
#[test]
fn one_bin_is_the_global_leapfrog() {
    let mut scenario = builders::collision(builders::sirono(600.0, 6000.0), 200, [1.0, 1.0], 20.0, 0.4, 0.01);
    scenario.numerics.dt_max = 2e-5;
    let mut global = Simulation::new(&scenario).unwrap();
    let mut blocks = Simulation::new(&with_bins(scenario, 3)).unwrap();
    for _ in 0..60 {
        let a = global.step().unwrap().dt;
        let b = blocks.step().unwrap().dt;
        assert_eq!(a, b, "the cycle is one global step");
    }
    assert!(global.contact_time().is_some(), "the bodies must be in contact by then");
    let (g, b) = (global.particles(), blocks.particles());
    let worst = g.position.iter().zip(&b.position).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "positions differ by {worst:e} m");
    let worst_rho = g.density.iter().zip(&b.density).map(|(x, y)| (x - y).abs() / x).fold(0.0, f64::max);
    assert!(worst_rho < 1e-12, "densities differ by {worst_rho:e} (relative)");
}

/// What a run gives: the summary, momentum and angular-momentum drift (relative to Σ m|v|
/// and |L₀|), and the kinetic energy kept.
struct Outcome {
    summary: accrete_sph::RunSummary,
    momentum_drift: f64,
    angular_momentum_drift: f64,
    energy_kept: f64,
}

fn run(scenario: &Scenario) -> Outcome {
    let mut sim = Simulation::new(scenario).unwrap();
    let scale = momentum_scale(&sim);
    let summary = sim.run(&mut (), &AtomicBool::new(false)).unwrap();
    let d = |a: [f64; 3], b: [f64; 3]| (Vector3::from(a) - Vector3::from(b)).norm();
    let momentum_drift = d(summary.last.momentum, summary.initial.momentum) / scale;
    let l0 = Vector3::from(summary.initial.angular_momentum).norm().max(f64::MIN_POSITIVE);
    let angular_momentum_drift = d(summary.last.angular_momentum, summary.initial.angular_momentum) / l0;
    let energy_kept = summary.last.kinetic_energy / summary.initial.kinetic_energy;
    Outcome { summary, momentum_drift, angular_momentum_drift, energy_kept }
}

/// The oblique 20 m/s collision of `time_bins.rs`, whose compacted contact sets a step
/// well below the rest's, with unequal bodies (so no symmetry hides a momentum error), run
/// to 0.05 s after contact with bins up to 2^3 and with the global step.
///
/// Measured (300 + 103 particles): the bins do 59 % of the global step's particle steps;
/// kinetic energy kept 0.671 against 0.661, where the global step itself moves to 0.637
/// when its Courant factor is halved; momentum drift 3e-4 of Σ m|v| (the global step:
/// 1e-15), angular momentum 4e-4 (global 2e-4). So the bins' error is asserted to stay
/// inside the global step's own time-step error, and the drifts below 2e-3: a lost or
/// doubled half kick of the contact particles would show as an O(1e-2) drift.
#[test]
fn spread_bins_keep_the_collision() {
    let scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 0.7], 20.0, 0.4, 0.05);
    let global = run(&scenario);
    let blocks = run(&with_bins(scenario.clone(), 3));
    let mut finer = scenario.clone();
    finer.numerics.courant *= 0.5;
    let finer = run(&finer);

    let work = blocks.summary.timings.particle_steps as f64 / global.summary.timings.particle_steps as f64;
    assert!(work < 0.75, "the bins should skip a quarter of the work at least, did {work:.2} of it");
    assert!(blocks.summary.steps * 2 < global.summary.steps, "cycles cover several global steps");
    assert_eq!(blocks.summary.last.total_mass, blocks.summary.initial.total_mass, "mass is exact");
    let time_step_error = (finer.energy_kept - global.energy_kept).abs();
    let bins_error = (blocks.energy_kept - global.energy_kept).abs();
    assert!(
        bins_error < time_step_error,
        "bins move the kinetic energy kept by {bins_error:.4}, more than halving the step does ({time_step_error:.4})"
    );
    let (g_rho, b_rho) = (global.summary.last.density_max, blocks.summary.last.density_max);
    assert!((b_rho - g_rho).abs() < 0.01 * g_rho, "compaction: ρ_max {b_rho:.1} against {g_rho:.1}");
    assert!(blocks.momentum_drift < 2e-3, "momentum drift {:e}", blocks.momentum_drift);
    assert!(blocks.angular_momentum_drift < 2e-3, "angular momentum drift {:e}", blocks.angular_momentum_drift);
    assert!(global.momentum_drift < 1e-12, "the global step conserves momentum to round-off");
}

/// The same collision with `pair_signal`: no particle sleeps beside a neighbour whose wave
/// speed it cannot follow. Measured (300 + 103 particles, 0.05 s): the pair signal does
/// 0.79 of the global step's particle steps (the plain bins 0.59) and keeps 0.66140 of the
/// kinetic energy against the global step's 0.66136 (plain bins 0.67079, Courant halved
/// 0.63660); momentum drift 2e-5. So its error is asserted below the plain bins' (270
/// times apart here) and the time step's, with some work still skipped.
#[test]
fn pair_signal_keeps_the_collision() {
    let scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 0.7], 20.0, 0.4, 0.05);
    let global = run(&scenario);
    let plain = run(&with_bins(scenario.clone(), 3));
    let signal = run(&with_pair_signal(scenario.clone(), 3));
    let mut finer = scenario.clone();
    finer.numerics.courant *= 0.5;
    let finer = run(&finer);

    let work = |o: &Outcome| o.summary.timings.particle_steps as f64 / global.summary.timings.particle_steps as f64;
    assert!(work(&signal) < 0.9, "the pair signal left no work to skip ({:.2})", work(&signal));
    assert!(work(&signal) > work(&plain), "the pair signal can only lower bins");
    let error = |o: &Outcome| (o.energy_kept - global.energy_kept).abs();
    assert!(
        error(&signal) < error(&plain),
        "pair signal {:.5} against plain bins {:.5}",
        error(&signal),
        error(&plain)
    );
    assert!(
        error(&signal) < error(&finer),
        "pair signal {:.5} against halving the step {:.5}",
        error(&signal),
        error(&finer)
    );
    let (g_rho, s_rho) = (global.summary.last.density_max, signal.summary.last.density_max);
    assert!((s_rho - g_rho).abs() < 0.01 * g_rho, "compaction: ρ_max {s_rho:.1} against {g_rho:.1}");
    assert!(signal.momentum_drift < 2e-3, "momentum drift {:e}", signal.momentum_drift);
}

/// Head-on with mirror symmetry (the presets' `symmetry = "auto"`): the ghosts of sleeping
/// particles carry their predicted state, and the run keeps the global step's energy
/// budget within the global step's own time-step error (as above).
#[test]
fn bins_work_with_mirror_symmetry() {
    let mut scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.0, 0.05);
    scenario.numerics.mirror_symmetry = true;
    let global = run(&scenario);
    let blocks = run(&with_bins(scenario.clone(), 3));
    let mut finer = scenario.clone();
    finer.numerics.courant *= 0.5;
    let finer = run(&finer);
    assert!(blocks.summary.timings.particle_steps < global.summary.timings.particle_steps);
    let time_step_error = (finer.energy_kept - global.energy_kept).abs();
    let bins_error = (blocks.energy_kept - global.energy_kept).abs();
    assert!(bins_error < time_step_error, "bins {bins_error:.4} against halving the step {time_step_error:.4}");
    // The pair signal reads a ghost's wave bin from its real particle. Measured: energy
    // kept 0.75095 against the global step's 0.75076 (plain bins 0.75955, Courant halved
    // 0.73514), at 0.74 of the global step's particle steps (plain bins 0.54).
    let signal = run(&with_pair_signal(scenario.clone(), 3));
    let signal_error = (signal.energy_kept - global.energy_kept).abs();
    assert!(
        signal_error < time_step_error,
        "pair signal {signal_error:.4} against halving the step {time_step_error:.4}"
    );
}

/// Cycles on 1 and 2 threads give the same bits.
#[test]
fn block_steps_do_not_depend_on_thread_count() {
    let scenario = with_bins(builders::collision(builders::sirono(600.0, 6000.0), 200, [1.0, 1.0], 20.0, 0.4, 0.01), 3);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = Simulation::new(&scenario).unwrap();
            sim.run(&mut (), &AtomicBool::new(false)).unwrap();
            (sim.particles().position.clone(), sim.diagnostics().clone())
        })
    };
    let (x1, d1) = run(1);
    let (x2, d2) = run(2);
    assert_eq!(d1, d2);
    assert!(x1.iter().zip(&x2).all(|(a, b)| a.x.to_bits() == b.x.to_bits() && a.z.to_bits() == b.z.to_bits()));
}

/// Bins need the leapfrog, and a bounded level: both refused with the field named.
#[test]
fn invalid_bins_are_refused() {
    let base = builders::collision(builders::sirono(600.0, 6000.0), 100, [1.0, 1.0], 20.0, 0.0, 0.01);
    let mut rk2 = with_bins(base.clone(), 2);
    rk2.numerics.integrator = IntegratorKind::Rk2;
    assert_eq!(rk2.validate().unwrap_err().field, "numerics.time_bins.max_level");
    let high = with_bins(base.clone(), 11);
    assert_eq!(high.validate().unwrap_err().field, "numerics.time_bins.max_level");
    let mut no_limiter = with_bins(base, 2);
    no_limiter.numerics.time_bins.limiter_levels = 0;
    assert_eq!(no_limiter.validate().unwrap_err().field, "numerics.time_bins.limiter_levels");
}
