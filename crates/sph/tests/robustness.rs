//! Extreme but valid parameters never produce NaN or a panic: every run either completes
//! with finite diagnostics or stops with a typed failure carrying finite diagnostics.

use accrete_sph::builders;

use std::sync::atomic::AtomicBool;

use accrete_sph::{FailureKind, Simulation};

/// Σ₀ and T₀ from 1 Pa to 1 MPa, v from 0.1 to 100 m/s, 2 × 150 particles, 0.01 s after
/// contact (at 100 m/s the bodies interpenetrate by a third of a radius).
#[test]
fn extreme_parameters_run_or_fail_cleanly() {
    let mut outcomes = Vec::new();
    for sigma0 in [1.0, 1e3, 1e6] {
        for t0 in [1.0, 1e6] {
            for v in [0.1, 100.0] {
                let scenario = builders::collision(builders::sirono(sigma0, t0), 150, [1.0, 1.0], v, 0.3, 0.01);
                let mut sim = Simulation::new(&scenario).expect("valid scenario");
                let outcome = match sim.run(&mut (), &AtomicBool::new(false)) {
                    Ok(summary) => {
                        let d = &summary.last;
                        assert!(d.kinetic_energy.is_finite() && d.density_max.is_finite() && d.dt > 0.0);
                        assert!(sim.particles().position.iter().all(|x| x.iter().all(|c| c.is_finite())));
                        "ok".to_string()
                    }
                    Err(e) => {
                        assert_ne!(e.kind, FailureKind::Cancelled);
                        assert!(!e.message.is_empty());
                        assert!(e.diagnostics.total_mass > 0.0);
                        format!("{:?}", e.kind)
                    }
                };
                outcomes.push(format!("Σ₀={sigma0:e} T₀={t0:e} v={v}: {outcome}"));
            }
        }
    }
    eprintln!("{}", outcomes.join("\n"));
}

/// A cancelled run stops at once with the typed failure.
#[test]
fn cancellation_stops_the_run() {
    let scenario = builders::collision(builders::sirono(600.0, 6000.0), 100, [1.0, 1.0], 20.0, 0.0, 1.0);
    let mut sim = Simulation::new(&scenario).unwrap();
    let err = sim.run(&mut (), &AtomicBool::new(true)).unwrap_err();
    assert_eq!(err.kind, FailureKind::Cancelled);
    assert_eq!(err.step, 0);
}

/// Mirror symmetry is refused, naming the field, where the collision is not symmetric.
#[test]
fn mirror_symmetry_needs_a_symmetric_collision() {
    let mut oblique = builders::collision(builders::sirono(600.0, 6000.0), 100, [1.0, 1.0], 20.0, 0.4, 0.01);
    oblique.numerics.mirror_symmetry = true;
    assert_eq!(oblique.validate().unwrap_err().field, "numerics.mirror_symmetry");
    let mut head_on = builders::collision(builders::sirono(600.0, 6000.0), 100, [1.0, 1.0], 20.0, 0.0, 0.01);
    head_on.numerics.mirror_symmetry = true;
    assert!(head_on.validate().is_ok());
    head_on.numerics.corrected_momentum = true;
    assert_eq!(head_on.validate().unwrap_err().field, "numerics.mirror_symmetry");
}
