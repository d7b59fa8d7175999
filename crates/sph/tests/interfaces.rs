//! The pair rules between bodies (`numerics.body_interface`) at the level of one rate
//! evaluation, where the answer follows from geometry: the colour field that marks merged
//! material stays below ½ across a contact surface and exceeds it inside the other body's
//! material; the frictionless contact exchanges central forces only; and every rule
//! keeps the pair terms antisymmetric, so the interface forces sum to zero.

use nalgebra::{Matrix3, Vector3};

use accrete_sph::kernel::{CubicSpline, SmoothingKernel};
use accrete_sph::neighbours::NeighbourList;
use accrete_sph::scenario::{ArtificialViscosity, Lattice};
use accrete_sph::setup::{lattice_cell_volume, lattice_sphere};
use accrete_sph::terms::momentum::normal_pair_acceleration;
use accrete_sph::terms::{evaluate_rates, InterfaceRule, ParticleRates, StageInput, TermsConfig};

const SPACING: f64 = 0.1;
const RADIUS: f64 = 0.6;

/// A lattice sphere whose particles belong to body `body_of(x)`, all at ρ₀ = 100 and at
/// pressure `pressure`, moving with `velocity(x)`, evaluated with `interface`.
fn rates(
    interface: InterfaceRule,
    body_of: impl Fn(&Vector3<f64>) -> u32,
    velocity: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    pressure: f64,
) -> (Vec<Vector3<f64>>, Vec<u32>, Vec<f64>, Vec<ParticleRates>) {
    let x = lattice_sphere(Lattice::Hcp, SPACING, RADIUS);
    let n = x.len();
    let body: Vec<u32> = x.iter().map(&body_of).collect();
    let v: Vec<Vector3<f64>> = x.iter().map(&velocity).collect();
    let rho = vec![100.0; n];
    let mass = vec![100.0 * lattice_cell_volume(SPACING); n];
    let p = vec![pressure; n];
    let c = vec![80.0; n];
    let mu = vec![3e5; n];
    let stress: Vec<Matrix3<f64>> =
        x.iter().map(|q| Matrix3::new(0.0, 50.0 * q.z, 0.0, 50.0 * q.z, 0.0, 0.0, 0.0, 0.0, 0.0)).collect();
    let h = 1.1 * SPACING;
    let config = TermsConfig {
        smoothing_length: h,
        correction_tensor: true,
        corrected_momentum: false,
        artificial_viscosity: ArtificialViscosity::default(),
        interface,
    };
    let input = StageInput {
        position: &x,
        velocity: &v,
        mass: &mass,
        density: &rho,
        deviatoric_stress: &stress,
        pressure: &p,
        sound_speed: &c,
        shear_modulus: &mu,
        merged: &vec![false; n],
        body: &body,
    };
    let list = NeighbourList::build(&x, CubicSpline.support() * h);
    let mut out = Vec::new();
    evaluate_rates(&CubicSpline, &config, &input, &list, &mut out);
    (x, body, mass, out)
}

fn at_rest(_: &Vector3<f64>) -> Vector3<f64> {
    Vector3::zeros()
}

#[test]
fn the_colour_field_stays_below_one_half_across_a_contact_surface() {
    // A sphere cut by the plane x = 0.013 (between lattice layers, so no particle sits on
    // it): every particle has its own body on its own side, and the other body's share of
    // the kernel-weighted volume is below ½ everywhere; next to the plane it is well above 0.
    let (x, _, _, r) = rates(InterfaceRule::Merging, |q| u32::from(q.x > 0.013), at_rest, 0.0);
    let worst = r.iter().map(|r| r.other_body_fraction).fold(0.0, f64::max);
    assert!(worst < 0.5, "largest other-body fraction {worst}");
    let near: Vec<f64> = x
        .iter()
        .zip(&r)
        .filter(|(q, _)| (q.x - 0.013).abs() < 0.5 * SPACING)
        .map(|(_, r)| r.other_body_fraction)
        .collect();
    assert!(!near.is_empty() && near.iter().all(|f| *f > 0.1), "{near:?}");
}

#[test]
fn a_particle_inside_the_other_body_has_crossed_into_it() {
    // One particle of body 1 at the centre of body 0: all its neighbours are the other
    // body's, so its fraction is 1 − (its own kernel share) > ½; the others are ≤ ½ except
    // for none.
    let (x, body, _, r) = rates(InterfaceRule::Merging, |q| u32::from(q.norm() < 0.5 * SPACING), at_rest, 0.0);
    let inside = body.iter().position(|b| *b == 1).expect("the lattice has a site at the centre");
    assert!(r[inside].other_body_fraction > 0.5, "{}", r[inside].other_body_fraction);
    for (k, rk) in r.iter().enumerate() {
        if k != inside {
            assert!(rk.other_body_fraction < 0.5, "particle at {:?}: {}", x[k], rk.other_body_fraction);
        }
    }
    // Only measured for the merging rule.
    let (_, _, _, r) = rates(InterfaceRule::Pressure { tension_limit: 0.0 }, |q| u32::from(q.x > 0.013), at_rest, 0.0);
    assert!(r.iter().all(|r| r.other_body_fraction == 0.0));
}

#[test]
fn every_interface_rule_keeps_the_interface_forces_in_balance() {
    // Two halves sliding past each other (±1 m/s along y) while pressed (p = 500 Pa), with a
    // deviatoric stress that varies in space: the force each half exerts on the other sums
    // to zero (pair terms are exact negatives), whatever the rule, to round-off of 1e-10 of
    // the largest single contribution.
    let slide = |q: &Vector3<f64>| Vector3::new(0.0, if q.x > 0.013 { 1.0 } else { -1.0 }, 0.0);
    for rule in [
        InterfaceRule::Continuum,
        InterfaceRule::Pressure { tension_limit: 0.0 },
        InterfaceRule::Merging,
        InterfaceRule::Frictionless,
    ] {
        let (_, _, mass, r) = rates(rule, |q| u32::from(q.x > 0.013), slide, 500.0);
        let total: Vector3<f64> = r.iter().zip(&mass).map(|(r, m)| r.interface_acceleration * *m).sum();
        let scale = r.iter().zip(&mass).map(|(r, m)| (r.interface_acceleration * *m).norm()).fold(0.0, f64::max);
        assert!(scale > 0.0, "{rule:?}: the pressed contact exchanges forces");
        assert!(total.norm() < 1e-10 * scale * mass.len() as f64, "{rule:?}: {total:?}");
    }
}

#[test]
fn a_frictionless_contact_does_not_see_the_slip_as_shear() {
    // The same sliding halves: with the no-slip contact the particles along the plane see
    // the 2 m/s velocity jump as a shear rate ∂v_y/∂x of order 2 m/s over the kernel's
    // reach, which builds shear stress across the contact; without friction only the
    // obliqueness of single pairs leaks some of it in (a fifth on this lattice: pairs at
    // 45° to the plane carry half of their slip along their own line).
    let slide = |q: &Vector3<f64>| Vector3::new(0.0, if q.x > 0.013 { 1.0 } else { -1.0 }, 0.0);
    let shear = |rule| {
        let (x, _, _, r) = rates(rule, |q| u32::from(q.x > 0.013), slide, 500.0);
        let near: Vec<f64> = x
            .iter()
            .zip(&r)
            .filter(|(q, _)| (q.x - 0.013).abs() < SPACING && q.norm() < RADIUS - 2.0 * SPACING)
            .map(|(_, r)| r.velocity_gradient[(1, 0)].abs())
            .collect();
        near.iter().sum::<f64>() / near.len() as f64
    };
    let (no_slip, frictionless) =
        (shear(InterfaceRule::Pressure { tension_limit: 0.0 }), shear(InterfaceRule::Frictionless));
    assert!(no_slip > 2.0, "no-slip shear rate {no_slip} 1/s");
    assert!(frictionless < 0.3 * no_slip, "frictionless {frictionless} against no-slip {no_slip} 1/s");
}

#[test]
fn the_frictionless_pair_force_is_central_and_antisymmetric() {
    let s_i = Matrix3::new(-300.0, 120.0, 40.0, 120.0, 80.0, -60.0, 40.0, -60.0, 220.0) / 1e4;
    let s_j = Matrix3::new(-100.0, -90.0, 10.0, -90.0, 30.0, 70.0, 10.0, 70.0, 70.0) / 1e4;
    let x_ij = Vector3::new(0.03, -0.07, 0.05);
    let a_ij = normal_pair_acceleration(2.0, 2.0, &s_i, &s_j, 0.3, &x_ij, -1.7);
    let a_ji = normal_pair_acceleration(2.0, 2.0, &s_j, &s_i, 0.3, &(-x_ij), -1.7);
    assert!(a_ij.cross(&x_ij).norm() < 1e-12 * a_ij.norm() * x_ij.norm(), "along x_ij: {a_ij:?}");
    assert!((a_ij + a_ji).norm() < 1e-15, "equal and opposite for equal masses");
    // Its magnitude is the normal traction n̂ᵀ(σ_i + σ_j)n̂ minus the viscous term.
    let n = x_ij.normalize();
    let expected = -1.7 * (2.0 * n.dot(&((s_i + s_j) * n)) - 2.0 * 0.3) * x_ij;
    assert!((a_ij - expected).norm() < 1e-14, "{a_ij:?} against {expected:?}");
}
