//! Per-fragment properties on shapes whose answers are known.

mod common;

use accrete_analysis::{analyse, measure, AnalysisParams, CollisionContext, ParticleState};
use common::{fcc_points, Cloud, DENSITY, SPACING};
use nalgebra::Vector3;

fn all(cloud: &Cloud) -> Vec<u32> {
    (0..cloud.position.len() as u32).collect()
}

#[test]
fn rigidly_spinning_sphere_gives_its_angular_velocity_and_period() {
    // For point masses moving as v = V + ω × r, L = I ω holds exactly, so ω = I⁻¹ L must
    // return ω up to rounding: tolerance 1e-10 relative (sums of ~500 terms, a 3×3 eigen
    // decomposition). The bulk velocity and the offset from the origin must not matter.
    let omega = Vector3::new(0.3, -0.2, 1.1);
    let centre = Vector3::new(40.0, -7.0, 3.0);
    let bulk = Vector3::new(2.0, 0.5, -1.0);
    let mut cloud = Cloud::default();
    cloud.sphere(0.5, centre, bulk, omega, 0);
    let f = measure(&cloud.state(), &all(&cloud), 1, None);
    let w = Vector3::from(f.angular_velocity);
    assert!((w - omega).norm() < 1e-10 * omega.norm(), "ω = {w:?}");
    let period = 2.0 * std::f64::consts::PI / omega.norm();
    assert!((f.spin_period.unwrap() / period - 1.0).abs() < 1e-10, "P = {:?}", f.spin_period);
    // The CoM of a lattice sphere is the centre up to the lattice offset of a quarter cell
    // at most: tolerance one spacing.
    assert!((Vector3::from(f.position) - centre).norm() < SPACING);
    assert!((Vector3::from(f.velocity) - bulk - omega.cross(&(Vector3::from(f.position) - centre))).norm() < 1e-9);
}

#[test]
fn lattice_sphere_has_its_radius_as_semi_axes_and_round_shape() {
    // A uniform sphere of radius R has σ = M R²/5 on every axis, so each equivalent semi-axis
    // is R. The lattice sites lie inside R while their cells reach about half a spacing
    // beyond, so allow |a − R| < d/2; lattice anisotropy in the second moments is far below
    // 3 %, the tolerance on the axis ratios.
    let radius = 0.6;
    let mut cloud = Cloud::default();
    cloud.sphere(radius, Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), 0);
    let f = measure(&cloud.state(), &all(&cloud), 1, Some(1000.0));
    for a in f.semi_axes {
        assert!((a - radius).abs() < 0.5 * SPACING, "semi-axes {:?}", f.semi_axes);
    }
    assert!(f.axis_ratios[0] > 0.97 && f.axis_ratios[1] > 0.97, "ratios {:?}", f.axis_ratios);
    // Every particle has ρ = 100 with ρ_s = 1000: porosity exactly 0.9 (rounding 1e-12).
    assert!((f.mean_porosity.unwrap() - 0.9).abs() < 1e-12);
    assert!((f.mean_density - DENSITY).abs() < 1e-9 && (f.bulk_density - DENSITY).abs() < 1e-9);
    // Not spinning: ω from rounding noise only (|v| = 0 exactly here, so exactly zero).
    assert_eq!(f.angular_velocity, [0.0; 3]);
    assert_eq!(f.spin_period, None);
}

#[test]
fn disc_and_rod_have_the_expected_axis_ratios() {
    // Continuum: a disc of radius R and thickness h has a = √(5/4) R, c = √(5/12) h, so
    // c/a = h / (√3 R); a rod of length ℓ and radius r has a = √(5/12) ℓ, b = c = √(5/4) r.
    // Lattice layers make the point set's extent differ from the continuum by up to about
    // one spacing, so compare within 25 % of the continuum ratio; b/a of the disc and c/b of
    // the rod are 1 by symmetry up to lattice anisotropy (tolerance 5 %).
    let (r_disc, h_disc) = (1.0, 0.3);
    let disc = fcc_points(|p| p.x * p.x + p.y * p.y <= r_disc * r_disc && p.z.abs() <= h_disc / 2.0, r_disc);
    let (len_rod, r_rod) = (2.0, 0.2);
    let rod = fcc_points(|p| p.x * p.x + p.y * p.y <= r_rod * r_rod && p.z.abs() <= len_rod / 2.0, len_rod / 2.0);
    for (points, expect_b, expect_c) in [
        (disc, 1.0, h_disc / (3f64.sqrt() * r_disc)),
        (rod, (5.0f64 / 4.0).sqrt() * r_rod / ((5.0f64 / 12.0).sqrt() * len_rod), (3f64.sqrt() * r_rod) / len_rod),
    ] {
        let mut cloud = Cloud::default();
        for p in points {
            cloud.push(p, Vector3::zeros(), 0);
        }
        let f = measure(&cloud.state(), &all(&cloud), 1, None);
        let [b, c] = f.axis_ratios;
        assert!((b / expect_b - 1.0).abs() < 0.25, "b/a = {b}, expected {expect_b}");
        assert!((c / expect_c - 1.0).abs() < 0.25, "c/a = {c}, expected {expect_c}");
        if expect_b == 1.0 {
            assert!(b > 0.95, "disc b/a = {b}");
        } else {
            assert!((c / b - 1.0).abs() < 0.05, "rod c/b = {}", c / b);
        }
    }
}

#[test]
fn composition_and_density_statistics() {
    // Particles labelled by the side of x = 0 they sit on: the two masses must add up to
    // the total (rounding 1e-12 relative) and split about evenly (the lattice offset makes
    // the halves differ by one layer at most: 20 %); densities given as 100..200 linearly
    // give min, max exactly and a mass-weighted mean of 150 for this symmetric spread.
    let mut cloud = Cloud::default();
    for p in fcc_points(|p| p.norm() <= 0.5, 0.5) {
        cloud.push(p, Vector3::zeros(), u32::from(p.x > 0.0));
    }
    let n = cloud.position.len();
    for (k, rho) in cloud.density.iter_mut().enumerate() {
        *rho = 100.0 + 100.0 * k as f64 / (n - 1) as f64;
    }
    let f = measure(&cloud.state(), &all(&cloud), 2, None);
    let total = cloud.total_mass();
    assert!(((f.mass_by_body[0] + f.mass_by_body[1]) / total - 1.0).abs() < 1e-12);
    assert!((f.mass_by_body[0] / f.mass_by_body[1] - 1.0).abs() < 0.2, "{:?}", f.mass_by_body);
    assert_eq!(f.min_density, 100.0);
    assert_eq!(f.max_density, 200.0);
    assert!((f.mean_density - 150.0).abs() < 1e-9, "equal masses: mean of a linear spread");
    assert!(f.bulk_density < f.mean_density, "harmonic (volume) mean lies below the arithmetic mean");
}

#[test]
fn single_particle_and_pair_have_guarded_spin() {
    // One particle: no extent, ω = 0 and no period. Two particles orbiting their midpoint at
    // ω ẑ: the spin about the pair's own axis is undefined and left out, the perpendicular
    // spin is recovered (tolerance 1e-12, one division).
    let x = [Vector3::new(1.0, 2.0, 3.0)];
    let v = [Vector3::new(0.0, 5.0, 0.0)];
    let one = ParticleState::new(&x, &v, &[1.0], &[100.0], &[0]).unwrap();
    let f = measure(&one, &[0], 1, None);
    assert_eq!(f.angular_velocity, [0.0; 3]);
    assert_eq!(f.spin_period, None);
    assert_eq!(f.semi_axes, [0.0; 3]);

    let w = 0.7;
    let x = [Vector3::new(-0.5, 0.0, 0.0), Vector3::new(0.5, 0.0, 0.0)];
    let v = [Vector3::new(0.0, -0.5 * w, 0.0), Vector3::new(0.0, 0.5 * w, 0.0)];
    let pair = ParticleState::new(&x, &v, &[1.0, 1.0], &[100.0, 100.0], &[0, 0]).unwrap();
    let f = measure(&pair, &[0, 1], 1, None);
    assert!((Vector3::from(f.angular_velocity) - Vector3::new(0.0, 0.0, w)).norm() < 1e-12, "{:?}", f.angular_velocity);
}

#[test]
fn census_counts_large_fragments_and_debris() {
    // One sphere plus 30 isolated particles 1 m apart far away: 31 fragments, 1 large, 30
    // single-particle debris carrying exactly 30 particle masses.
    let mut cloud = Cloud::default();
    cloud.sphere(0.4, Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), 0);
    for k in 0..30 {
        cloud.push(Vector3::new(10.0 + k as f64, 0.0, 0.0), Vector3::zeros(), 1);
    }
    let params = AnalysisParams::for_spacing(SPACING);
    let ctx = CollisionContext {
        body_masses: vec![cloud.body_mass(0), cloud.body_mass(1)],
        impact_speed: None,
        ..Default::default()
    };
    let a = analyse(&cloud.state(), &params, &ctx).unwrap();
    assert_eq!(a.counts.total, 31);
    assert_eq!(a.counts.large, 1);
    assert_eq!(a.counts.single_particle, 30);
    let m = cloud.mass[0];
    assert!((a.counts.single_particle_mass / (30.0 * m) - 1.0).abs() < 1e-12);
    assert!((a.counts.debris_mass_fraction - 30.0 * m / cloud.total_mass()).abs() < 1e-12);
    assert!(a.fragments.windows(2).all(|w| w[0].mass >= w[1].mass), "sorted by mass");
}

#[test]
fn invalid_states_are_rejected_with_the_field() {
    let x = [Vector3::new(0.0, f64::NAN, 0.0)];
    let v = [Vector3::zeros()];
    let err = ParticleState::new(&x, &v, &[1.0], &[1.0], &[0]).unwrap_err();
    assert!(err.to_string().starts_with("position[0]"), "{err}");
    let err = ParticleState::new(&[Vector3::zeros()], &v, &[1.0, 2.0], &[1.0], &[0]).unwrap_err();
    assert!(err.to_string().starts_with("mass"), "{err}");
    let origin = [Vector3::zeros()];
    let ok = ParticleState::new(&origin, &v, &[1.0], &[1.0], &[3]).unwrap();
    let ctx = CollisionContext { body_masses: vec![1.0], impact_speed: None, ..Default::default() };
    let err = analyse(&ok, &AnalysisParams::for_spacing(0.1), &ctx).unwrap_err();
    assert!(err.to_string().contains("body[0] = 3"), "{err}");
}
