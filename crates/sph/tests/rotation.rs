//! A freely rotating elastic sphere conserves angular momentum and grows no spurious stress.

use std::sync::atomic::AtomicBool;

use accrete_sph::builders;
use accrete_sph::{Observer, Simulation};

struct Track {
    stress_first_half: f64,
    stress_second_half: f64,
    half_time: f64,
    worst_drift: f64,
    l0: f64,
}

impl Observer for Track {
    fn on_step(&mut self, sim: &Simulation) {
        let d = sim.diagnostics();
        if d.time < self.half_time {
            self.stress_first_half = self.stress_first_half.max(d.deviatoric_stress_max);
        } else {
            self.stress_second_half = self.stress_second_half.max(d.deviatoric_stress_max);
        }
        self.worst_drift = self.worst_drift.max((d.angular_momentum[2] - self.l0).abs() / self.l0);
    }
}

/// One full revolution (ω = 2 rad/s, period π s, ~4100 steps) of a 1 m sphere of ~500
/// particles. Measured: |ΔL|/L at most 9e-5, oscillating (the same with RK2 and with half
/// the Courant factor, so it is spatial: the deviatoric pair force of the study's momentum
/// equation is not central); ‖S‖ stays at the centrifugal scale ρω²R² = 400 Pa.
/// Tolerances: 3e-4 drift; stress below 3 ρω²R² and no growth of more than 50 % from the
/// first to the second half revolution.
#[test]
fn spinning_sphere_conserves_angular_momentum() {
    let omega = 2.0;
    let period = 2.0 * std::f64::consts::PI / omega;
    let scenario = builders::spinning_sphere(builders::elastic(), 500, omega, period);
    let mut sim = Simulation::new(&scenario).unwrap();
    let l0 = sim.initial_diagnostics().angular_momentum[2];
    let mut track =
        Track { stress_first_half: 0.0, stress_second_half: 0.0, half_time: period / 2.0, worst_drift: 0.0, l0 };
    let summary = sim.run(&mut track, &AtomicBool::new(false)).unwrap();
    let scale = 100.0 * omega * omega;
    eprintln!(
        "steps {} drift {:.3e}, stress {:.1} / {:.1} Pa (scale {scale})",
        summary.steps, track.worst_drift, track.stress_first_half, track.stress_second_half
    );
    assert!(track.worst_drift < 3e-4, "angular momentum drift {:e}", track.worst_drift);
    assert!(track.stress_second_half < 3.0 * scale, "stress {} Pa", track.stress_second_half);
    assert!(track.stress_second_half < 1.5 * track.stress_first_half.max(0.1 * scale));
    // Linear momentum stays zero to round-off (sum of ~500 terms of m·v ≈ 0.4 kg m/s).
    let p = summary.last.momentum;
    assert!(p.iter().all(|x| x.abs() < 1e-10), "momentum {p:?}");
}

/// Three revolutions with the energy-consistent corrected momentum equation
/// (`numerics.corrected_momentum`). With the study's form an undamped surface mode grows
/// from about the second revolution on (measured at 500 particles: ‖S‖ 7.7 kPa at 2.4
/// revolutions, runaway density at 5.1, see docs/benchmarks/stability.md); with the corrected form
/// ‖S‖ stayed within 110–390 Pa and |ΔL|/L grew linearly by ~1.1e-4 per revolution over
/// six revolutions. Tolerances: ‖S‖ < 3 ρω²R² throughout, drift < 1e-3.
#[test]
fn corrected_momentum_keeps_a_spinning_sphere_bounded() {
    let omega = 2.0;
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut scenario = builders::spinning_sphere(builders::elastic(), 500, omega, 3.0 * period);
    scenario.numerics.corrected_momentum = true;
    let mut sim = Simulation::new(&scenario).unwrap();
    let l0 = sim.initial_diagnostics().angular_momentum[2];
    let mut track =
        Track { stress_first_half: 0.0, stress_second_half: 0.0, half_time: 1.5 * period, worst_drift: 0.0, l0 };
    sim.run(&mut track, &AtomicBool::new(false)).unwrap();
    let scale = 100.0 * omega * omega;
    eprintln!(
        "drift {:.3e}, stress {:.1} / {:.1} Pa",
        track.worst_drift, track.stress_first_half, track.stress_second_half
    );
    assert!(track.stress_first_half.max(track.stress_second_half) < 3.0 * scale);
    assert!(track.worst_drift < 1e-3, "angular momentum drift {:e}", track.worst_drift);
}
