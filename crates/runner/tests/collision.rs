//! Real collisions through the kernel, small enough for a test build: the plumbing (pool,
//! observer, cancellation, panics, result.json shape) and the sanity of the analysis.

use std::sync::atomic::{AtomicBool, Ordering};

use accrete_runner::{presets, run, FailureKind, RunFailure, RunOptions, RunResult};
use accrete_sph::{Observer, Progress, Simulation};

/// The study's head-on 20 m/s run at 500 particles per body, 0.1 s after contact.
fn small_head_on() -> accrete_sph::Scenario {
    presets::resolve("study-v20-b0", Some(500), Some(0.1)).unwrap()
}

#[derive(Default)]
struct Counter {
    steps: u64,
    last: Option<Progress>,
}

impl Observer for Counter {
    fn on_step(&mut self, _sim: &Simulation) {
        self.steps += 1;
    }
    fn on_progress(&mut self, p: &Progress) {
        self.last = Some(p.clone());
    }
}

#[test]
fn head_on_collision_gives_a_sane_analysis() {
    let scenario = small_head_on();
    let mut counter = Counter::default();
    let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut counter, &AtomicBool::new(false)).unwrap();
    let d = &result.diagnostics;
    eprintln!(
        "Q = {:.4}, class {:?}/{:?}: {}\nsteps {} in {:.2} s ({:.0} particle-steps/s), drifts P {:.2e} L {:.2e}",
        result.q,
        result.outcome.class,
        result.outcome.sub_label,
        result.outcome.reason,
        d.steps,
        d.wall_seconds,
        d.particle_steps_per_second,
        d.momentum_drift_relative,
        d.angular_momentum_drift_relative
    );
    assert_eq!(counter.steps, d.steps, "the observer saw every step");
    assert!((counter.last.unwrap().fraction - 1.0).abs() < 1e-9, "progress ends at 100 %");
    // Q: a 20 m/s impact of porous bodies dissipates; kinetic energy cannot grow.
    assert!(result.q > 0.0 && result.q < 1.0, "Q = {}", result.q);
    // Impact speed measured from the initial state equals the scenario's 20 m/s: the setup
    // gives the bodies ±10 m/s exactly (tolerance 1e-9 for summing ~10³ terms).
    assert!((result.impact_speed.unwrap() - 20.0).abs() < 1e-9);
    // Mass is carried by particles: exactly conserved up to summation order.
    assert!(d.mass_drift.abs() < 1e-12);
    // The symmetric momentum equation conserves momentum to rounding; the leapfrog with
    // a variable step keeps it at the 1e-10 level of Σ m|v|.
    assert!(d.momentum_drift_relative < 1e-8, "ΔP/P = {}", d.momentum_drift_relative);
    // Every particle is in exactly one fragment.
    let c = &result.fragment_counts;
    let listed: usize = result.fragments.iter().map(|f| f.particles).sum::<usize>() + c.single_particle;
    assert_eq!(listed, d.particles);
    let m_total = result.outcome.evidence.total_mass;
    let m_fragments: f64 = result.fragments.iter().map(|f| f.mass).sum::<f64>() + c.single_particle_mass;
    assert!((m_fragments / m_total - 1.0).abs() < 1e-12);
    // Remnant densities: the study finds no prominent compaction at these speeds; allow
    // anything between half and five times ρ₀ for this coarse, early state.
    let largest = &result.remnants[0];
    assert!(largest.bulk_density > 50.0 && largest.bulk_density < 500.0, "ρ = {}", largest.bulk_density);
    assert!(largest.mean_porosity.unwrap() > 0.5 && largest.mean_porosity.unwrap() < 0.95);
    assert!((result.largest_remnant_mass_fraction - largest.mass_fraction).abs() < 1e-15);
    // The contact happens at once (the bodies start one spacing apart).
    assert!(d.contact_time.unwrap() < 0.01, "contact at {:?}", d.contact_time);
    assert!((d.final_time - d.contact_time.unwrap() - 0.1).abs() < 1e-9);

    // result.json: the keys the service and the CLI rely on, and a lossless round trip.
    let json = serde_json::to_value(&result).unwrap();
    for key in
        ["q", "outcome", "fragments", "fragment_counts", "remnants", "diagnostics", "scenario_hash", "code_version"]
    {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert!(json["outcome"]["class"].is_string() && json["outcome"]["sub_label"].is_string());
    for key in ["steps", "wall_seconds", "particle_steps_per_second"] {
        assert!(json["diagnostics"][key].is_number(), "diagnostics.{key}");
    }
    // The kernel's stages and the end analysis (test pull included) are disjoint parts of
    // the run's wall time.
    let t = &json["diagnostics"]["stage_timings"];
    let end = t["end_analysis"].as_f64().expect("stage_timings.end_analysis");
    let stages: f64 =
        ["neighbours", "rates", "integration", "diagnostics"].iter().map(|k| t[k].as_f64().unwrap()).sum();
    assert!(end > 0.0 && stages > 0.0 && stages + end <= d.wall_seconds, "{stages} + {end} s of {} s", d.wall_seconds);
    let back: RunResult = serde_json::from_value(json).unwrap();
    assert_eq!(back, result);
}

#[test]
fn thread_count_does_not_change_the_result() {
    // The kernel promises results independent of the thread count; the analysis is serial.
    let scenario = presets::resolve("study-v20-b0.4", Some(300), Some(0.02)).unwrap();
    let one = run(&scenario, &RunOptions { threads: Some(1) }, &mut (), &AtomicBool::new(false)).unwrap();
    let two = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false)).unwrap();
    assert_eq!(one.q.to_bits(), two.q.to_bits());
    assert_eq!(one.fragments, two.fragments);
    assert_eq!((one.diagnostics.threads, two.diagnostics.threads), (1, 2));
}

/// Cancels through the flag after `after` steps.
struct CancelAfter<'a> {
    after: u64,
    flag: &'a AtomicBool,
}

impl Observer for CancelAfter<'_> {
    fn on_step(&mut self, sim: &Simulation) {
        if sim.step_count() >= self.after {
            self.flag.store(true, Ordering::Relaxed);
        }
    }
}

#[test]
fn cancellation_invalid_scenarios_and_panics_are_failures_with_a_kind() {
    let scenario = small_head_on();
    let flag = AtomicBool::new(false);
    let mut obs = CancelAfter { after: 3, flag: &flag };
    let err = run(&scenario, &RunOptions::default(), &mut obs, &flag).unwrap_err();
    assert_eq!(err.kind, FailureKind::Cancelled);
    assert_eq!(err.diagnostics.as_ref().unwrap()["step"], 3);

    let mut bad = scenario.clone();
    bad.t_end = -1.0;
    let err = run(&bad, &RunOptions::default(), &mut (), &AtomicBool::new(false)).unwrap_err();
    assert_eq!(err.kind, FailureKind::InvalidScenario);
    assert!(err.message.starts_with("t_end"), "{err}");

    struct Boom;
    impl Observer for Boom {
        fn on_step(&mut self, _sim: &Simulation) {
            panic!("observer exploded");
        }
    }
    let err = run(&scenario, &RunOptions { threads: Some(1) }, &mut Boom, &AtomicBool::new(false)).unwrap_err();
    assert_eq!(err.kind, FailureKind::Panic);
    assert_eq!(err.message, "observer exploded");
    let json = serde_json::to_string(&err).unwrap();
    let back: RunFailure = serde_json::from_str(&json).unwrap();
    assert_eq!(back, err);
}

#[test]
fn a_spinning_sphere_keeps_its_spin_through_the_kernel() {
    // One free sphere spinning at 2 rad/s about z (surface speed 2 m/s, far below the
    // 77 m/s sound speed). The kernel conserves angular momentum and the centrifugal strain
    // ρω²R²/K ≈ 7e-4 barely changes the inertia, so the analysed spin must stay 2 rad/s:
    // tolerance 1 %. Not a collision, so the outcome says so.
    let scenario = accrete_sph::Scenario::from_toml_str(
        r#"
        t_end = 0.01
        [material]
        kind = "sirono"
        [setup]
        kind = "bodies"
        bodies = [{ radius = 1.0, angular_velocity = [0.0, 0.0, 2.0] }]
        [resolution]
        particles = 400
        "#,
    )
    .unwrap();
    let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false)).unwrap();
    assert!(result.diagnostics.steps > 10, "the kernel actually stepped: {}", result.diagnostics.steps);
    assert_eq!(result.outcome.class, accrete_analysis::OutcomeClass::NotACollision);
    assert_eq!(result.fragment_counts.total, 1);
    let w = result.fragments[0].angular_velocity;
    assert!((w[2] - 2.0).abs() < 0.02 && w[0].abs() < 0.02 && w[1].abs() < 0.02, "ω = {w:?}");
    let period = result.fragments[0].spin_period.unwrap();
    assert!((period / std::f64::consts::PI - 1.0).abs() < 0.01, "P = {period} s");
    assert!(result.diagnostics.angular_momentum_drift_relative < 1e-6);
}

/// A material 1000 times stronger in tension than in compression (Σ₀ = 200 Pa, T₀ =
/// 200 kPa, the corner of the strength map) at 10 m/s head-on, 500 per body: its
/// deviatoric stress runs away and the kinetic energy grows past what the impact put in —
/// energy the bodies cannot have (they start unstressed). The run is recorded as the
/// kernel's `energy_gain` failure with the last diagnostics, not classified as a bounce.
#[test]
fn a_run_that_creates_energy_fails_as_energy_gain() {
    let mut scenario = presets::resolve("study-v10-s600-t6000", Some(500), None).unwrap();
    accrete_runner::profiles::Profile::Skips.apply(&mut scenario);
    let accrete_sph::MaterialSpec::Sirono(m) = &mut scenario.material else { panic!("a Sirono preset") };
    (m.compressive_strength, m.tensile_strength) = (200.0, 200_000.0);
    let failure: RunFailure = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false))
        .expect_err("energy is created");
    assert_eq!(failure.kind, FailureKind::EnergyGain, "{}", failure.message);
    // Two equal bodies of total mass M at 10 m/s: ½ (M/4) v² in the centre-of-mass frame.
    let last = &failure.diagnostics.as_ref().unwrap()["last"];
    let put_in = 0.5 * last["total_mass"].as_f64().unwrap() / 4.0 * 10.0f64.powi(2);
    let kinetic = last["kinetic_energy"].as_f64().unwrap();
    assert!(
        kinetic > (1.0 + accrete_sph::ENERGY_GAIN_LIMIT) * put_in * (1.0 - 1e-9),
        "{kinetic} J against {put_in} J put in"
    );
}
