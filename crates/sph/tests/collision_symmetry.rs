//! A head-on collision of equal spheres stays mirror-symmetric about the contact plane and
//! conserves linear momentum to round-off; results do not depend on the thread count.

use accrete_sph::builders;

use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;

use accrete_sph::{Particles, Simulation};

fn by_id(p: &Particles) -> Vec<usize> {
    let mut at = vec![0; p.len()];
    for (i, &id) in p.id.iter().enumerate() {
        at[id as usize] = i;
    }
    at
}

/// 2 × 300 particles, 20 m/s, 0.03 s after contact (~150 steps, well into compaction).
/// Body 1 starts as the exact mirror image of body 0 (x → −x). Summation order differs
/// between mirrored particles, so symmetry holds to round-off growth: tolerance 1e-9 m
/// (spacing ~0.2 m) and 1e-9 relative in density. Momentum: |Σ m v| below 1e-11 of Σ m|v|.
#[test]
fn head_on_collision_is_mirror_symmetric() {
    let scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.0, 0.03);
    let mut sim = Simulation::new(&scenario).unwrap();
    let scale: f64 = sim.particles().mass.iter().zip(&sim.particles().velocity).map(|(m, v)| m * v.norm()).sum();
    let summary = sim.run(&mut (), &AtomicBool::new(false)).unwrap();
    assert!(summary.steps > 50);
    let p = sim.particles();
    let half = p.len() / 2;
    let at = by_id(p);
    let mut worst: f64 = 0.0;
    for k in 0..half {
        let (a, b) = (at[k], at[k + half]);
        assert_eq!((p.body[a], p.body[b]), (0, 1));
        let mirrored = Vector3::new(-p.position[b].x, p.position[b].y, p.position[b].z);
        worst = worst.max((p.position[a] - mirrored).norm());
        assert!((p.density[a] - p.density[b]).abs() < 1e-9 * p.density[a]);
        assert!((p.velocity[a].x + p.velocity[b].x).abs() < 1e-8);
    }
    assert!(worst < 1e-9, "largest asymmetry {worst:e} m");
    assert!(p.density.iter().cloned().fold(0.0, f64::max) > 110.0, "the contact must have compacted");
    let mom = summary.last.momentum;
    assert!(Vector3::from(mom).norm() < 1e-11 * scale, "momentum {mom:?} vs scale {scale}");
}

/// The same scenario on 1 and 2 threads gives the same bits (gather-only pair loops and
/// fixed-order reductions).
#[test]
fn results_do_not_depend_on_thread_count() {
    let scenario = builders::collision(builders::sirono(600.0, 6000.0), 200, [1.0, 1.0], 20.0, 0.4, 0.01);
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
    assert_eq!(x1, x2);
    assert_eq!(d1, d2);
}

/// `numerics.mirror_symmetry` simulates body 0 against ghost images and must reproduce the
/// full run: same scenario (2 × 300 particles, 20 m/s, 0.03 s after contact), particles
/// matched by id. Only the summation order differs, so the tolerance is the same round-off
/// growth bound as above (1e-9 m, 1e-9 relative in density and kinetic energy).
#[test]
fn mirror_symmetry_reproduces_the_full_run() {
    let full_scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.0, 0.03);
    let mut half_scenario = full_scenario.clone();
    half_scenario.numerics.mirror_symmetry = true;
    let mut full = Simulation::new(&full_scenario).unwrap();
    let mut half = Simulation::new(&half_scenario).unwrap();
    full.run(&mut (), &AtomicBool::new(false)).unwrap();
    half.run(&mut (), &AtomicBool::new(false)).unwrap();
    assert_eq!(full.step_count(), half.step_count());
    let (a, b) = (full.particles(), half.particles());
    assert_eq!(a.len(), b.len());
    let (at_a, at_b) = (by_id(a), by_id(b));
    for id in 0..a.len() {
        let (i, j) = (at_a[id], at_b[id]);
        assert_eq!(a.body[i], b.body[j]);
        assert!((a.position[i] - b.position[j]).norm() < 1e-9, "particle {id}");
        assert!((a.density[i] - b.density[j]).abs() < 1e-9 * a.density[i], "particle {id}");
    }
    let (ka, kb) = (full.diagnostics().kinetic_energy, half.diagnostics().kinetic_energy);
    assert!((ka - kb).abs() < 1e-9 * ka, "kinetic energy {ka} vs {kb}");
    assert_eq!(full.body_masses(), half.body_masses());
}
