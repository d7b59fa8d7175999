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

/// For every particle of `sym` (by id), the id of the particle of `full` that starts at the
/// same place: images are built exactly (a sign change), so positions match bit for bit.
fn same_start(full: &Particles, sym: &Particles) -> Vec<u32> {
    let key = |x: &Vector3<f64>| [x.x.to_bits(), x.y.to_bits(), (x.z + 0.0).to_bits()];
    let at: std::collections::HashMap<_, u32> =
        full.position.iter().zip(&full.id).map(|(x, &id)| (key(x), id)).collect();
    let mut out = vec![u32::MAX; sym.id.iter().map(|&i| i as usize + 1).max().unwrap()];
    for (x, &id) in sym.position.iter().zip(&sym.id) {
        out[id as usize] = *at.get(&key(x)).unwrap_or_else(|| panic!("no full-run particle at {x:?}"));
    }
    out
}

/// `numerics.symmetry = "auto"` adds the plane of motion z = 0 (hcp lattice): a head-on
/// collision is simulated as a quarter (both planes), an oblique one as two halves. Both
/// must reproduce the full run (2 × 300, 20 m/s, 0.03 s after contact), particles matched
/// by where they start; only the summation order differs, so the tolerances are the
/// round-off growth bounds of the tests above (1e-9 m, 1e-9 relative in density and
/// kinetic energy; the interface accelerations, which the runner sums to the contact force,
/// within 1e-6 of the largest). The layer on the plane stays on it exactly, and the body
/// masses (sums of equal masses) are the full run's.
#[test]
fn motion_plane_symmetry_reproduces_the_full_run() {
    for (b, part) in [(0.0, 0.25), (0.4, 0.5)] {
        let full_scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, b, 0.03);
        let mut sym_scenario = full_scenario.clone();
        sym_scenario.numerics.symmetry = accrete_sph::Symmetry::Auto;
        assert!(sym_scenario.uses_motion_plane_symmetry());
        let mut full = Simulation::new(&full_scenario).unwrap();
        let mut sym = Simulation::new(&sym_scenario).unwrap();
        let n = full.particles().len();
        assert_eq!(sym.particles().len(), n, "b = {b}: the whole system");
        let simulated = sym.simulated_particles() as f64 / n as f64;
        assert!(simulated > part && simulated < part + 0.1, "b = {b}: simulated fraction {simulated}");
        let twin = same_start(full.particles(), sym.particles());
        full.run(&mut (), &AtomicBool::new(false)).unwrap();
        sym.run(&mut (), &AtomicBool::new(false)).unwrap();
        assert_eq!(full.step_count(), sym.step_count(), "b = {b}");
        let (a, s) = (full.particles(), sym.particles());
        let at_a = by_id(a);
        let (fa, fs) = (full.interface_accelerations(), sym.interface_accelerations());
        let contact_scale = fa.iter().map(|f| f.norm()).fold(0.0, f64::max);
        assert!(contact_scale > 0.0, "b = {b}: the bodies press on each other");
        let mut on_plane = 0;
        for j in 0..s.len() {
            let i = at_a[twin[s.id[j] as usize] as usize];
            // Accelerations amplify the positions' round-off by the stiffness: 1e-6 of the largest.
            assert!((fa[i] - fs[j]).norm() < 1e-6 * contact_scale, "b = {b}: interface force of {}", s.id[j]);
            assert_eq!(a.body[i], s.body[j], "b = {b}");
            assert!((a.position[i] - s.position[j]).norm() < 1e-9, "b = {b}: particle {}", s.id[j]);
            assert!((a.density[i] - s.density[j]).abs() < 1e-9 * a.density[i], "b = {b}: particle {}", s.id[j]);
            on_plane += (s.position[j].z == 0.0) as usize;
        }
        assert!(on_plane > 0, "b = {b}: the layer of the plane of motion stays on it");
        assert!(a.density.iter().cloned().fold(0.0, f64::max) > 110.0, "b = {b}: the contact must have compacted");
        let (ka, ks) = (full.diagnostics().kinetic_energy, sym.diagnostics().kinetic_energy);
        assert!((ka - ks).abs() < 1e-9 * ka, "b = {b}: kinetic energy {ka} vs {ks}");
        assert_eq!(full.body_masses(), sym.body_masses(), "b = {b}");
    }
}
