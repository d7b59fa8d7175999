//! Q and restitution on states with known energies.

mod common;

use accrete_analysis::{centre_of_mass_kinetic_energy, dissipation_q, energy_ratio, Restitution};
use common::Cloud;
use nalgebra::Vector3;

#[test]
fn centre_of_mass_energy_ignores_bulk_motion_and_order() {
    // Two bodies of mass m at ±u along x: E = 2 · ½ m u² = m u². A bulk velocity added to all
    // particles must not change it, nor must reversing the particle order (the kernel
    // re-sorts particles). Tolerance 1e-12 relative: sums of ~10³ terms of equal sign.
    let mut cloud = Cloud::default();
    let u = 3.0;
    cloud.sphere(0.4, Vector3::new(-1.0, 0.0, 0.0), Vector3::new(u, 0.0, 0.0), Vector3::zeros(), 0);
    cloud.sphere(0.4, Vector3::new(1.0, 0.0, 0.0), Vector3::new(-u, 0.0, 0.0), Vector3::zeros(), 1);
    let m = cloud.body_mass(0);
    let expected = m * u * u;
    let e = centre_of_mass_kinetic_energy(&cloud.velocity, &cloud.mass);
    assert!((e / expected - 1.0).abs() < 1e-12, "{e} vs {expected}");

    let shifted: Vec<Vector3<f64>> = cloud.velocity.iter().rev().map(|v| v + Vector3::new(5.0, -2.0, 1.0)).collect();
    let masses: Vec<f64> = cloud.mass.iter().rev().copied().collect();
    let e_shifted = centre_of_mass_kinetic_energy(&shifted, &masses);
    assert!((e_shifted / expected - 1.0).abs() < 1e-12, "{e_shifted} vs {expected}");
}

#[test]
fn q_is_the_square_of_a_uniform_velocity_scaling() {
    // Scaling every CoM-frame velocity by s scales the energy by s², so Q = s² = 0.0025 —
    // about the study's head-on result (Q < 0.003). Tolerance 1e-12 relative.
    let mut cloud = Cloud::default();
    cloud.sphere(0.4, Vector3::new(-0.5, 0.0, 0.0), Vector3::new(10.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 2.0), 0);
    cloud.sphere(0.4, Vector3::new(0.5, 0.0, 0.0), Vector3::new(-10.0, 0.0, 0.0), Vector3::zeros(), 1);
    let v_end: Vec<Vector3<f64>> = cloud.velocity.iter().map(|v| v * 0.05).collect();
    let q = dissipation_q(&cloud.velocity, &cloud.mass, &v_end, &cloud.mass).unwrap();
    assert!((q / 0.0025 - 1.0).abs() < 1e-12, "Q = {q}");
    assert_eq!(energy_ratio(0.0, 1.0), None, "no initial energy, no Q");
    assert_eq!(energy_ratio(2.0, 1.0), Some(0.5));
}

#[test]
fn restitution_sign_follows_separation() {
    // Remnants 1 m apart along x. Separating at 2 m/s after a 10 m/s impact gives
    // e = 0.2 with normal +0.2; approaching gives normal −0.2; a purely sideways relative
    // velocity has normal 0 and tangential 0.2. Exact in binary up to rounding (1e-15).
    let (x1, x2) = (Vector3::new(0.5, 0.0, 0.0), Vector3::new(-0.5, 0.0, 0.0));
    let apart = Restitution::new(x1, Vector3::new(1.0, 0.0, 0.0), x2, Vector3::new(-1.0, 0.0, 0.0), 10.0).unwrap();
    assert!((apart.coefficient - 0.2).abs() < 1e-15 && (apart.normal - 0.2).abs() < 1e-15);
    let closing = Restitution::new(x1, Vector3::new(-1.0, 0.0, 0.0), x2, Vector3::new(1.0, 0.0, 0.0), 10.0).unwrap();
    assert!((closing.normal + 0.2).abs() < 1e-15);
    let sliding = Restitution::new(x1, Vector3::new(0.0, 1.0, 0.0), x2, Vector3::new(0.0, -1.0, 0.0), 10.0).unwrap();
    assert!(sliding.normal.abs() < 1e-15 && (sliding.tangential - 0.2).abs() < 1e-15);
    assert_eq!(Restitution::new(x1, x1, x2, x2, 0.0), None, "no impact speed");
}
