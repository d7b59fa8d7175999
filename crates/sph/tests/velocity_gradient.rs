//! The corrected velocity gradient reproduces any linear velocity field to round-off at
//! interior and surface particles of a lattice sphere; the uncorrected SPH gradient is
//! right in the interior only (which is why the correction exists).

use nalgebra::{Matrix3, Vector3};

use accrete_sph::kernel::{CubicSpline, SmoothingKernel};
use accrete_sph::neighbours::NeighbourList;
use accrete_sph::scenario::{ArtificialViscosity, Lattice};
use accrete_sph::setup::{lattice_cell_volume, lattice_sphere};
use accrete_sph::terms::{evaluate_rates, InterfaceRule, ParticleRates, StageInput, TermsConfig};

const RADIUS: f64 = 0.6;
const SPACING: f64 = 0.1;

fn gradients(a: &Matrix3<f64>, corrected: bool) -> (Vec<Vector3<f64>>, Vec<ParticleRates>) {
    let x = lattice_sphere(Lattice::Hcp, SPACING, RADIUS);
    let n = x.len();
    let v: Vec<Vector3<f64>> = x.iter().map(|p| a * p + Vector3::new(0.3, -1.0, 2.0)).collect();
    let rho = vec![100.0; n];
    let mass = vec![100.0 * lattice_cell_volume(SPACING); n];
    let zeros = vec![0.0; n];
    let stress = vec![Matrix3::zeros(); n];
    let body = vec![0u32; n];
    let h = 1.1 * SPACING;
    let config = TermsConfig {
        smoothing_length: h,
        correction_tensor: corrected,
        corrected_momentum: false,
        artificial_viscosity: ArtificialViscosity::default(),
        interface: InterfaceRule::Continuum,
    };
    let input = StageInput {
        position: &x,
        velocity: &v,
        mass: &mass,
        density: &rho,
        deviatoric_stress: &stress,
        pressure: &zeros,
        sound_speed: &zeros,
        shear_modulus: &zeros,
        merged: &vec![false; n],
        body: &body,
    };
    let list = NeighbourList::build(&x, CubicSpline.support() * h);
    let mut out = Vec::new();
    evaluate_rates(&CubicSpline, &config, &input, &list, &mut out);
    (x, out)
}

fn field() -> Matrix3<f64> {
    Matrix3::new(0.7, -1.3, 0.4, 2.1, -0.2, 0.9, -0.6, 1.7, 0.5)
}

/// Exact to round-off everywhere: tolerance 1e-10 of ‖A‖ (sums of ~50 terms of O(1)).
#[test]
fn corrected_gradient_is_exact_for_linear_fields_at_interior_and_surface() {
    let a = field();
    let (x, rates) = gradients(&a, true);
    let mut surface = 0;
    for (p, r) in x.iter().zip(&rates) {
        if p.norm() > RADIUS - SPACING {
            surface += 1;
        }
        let err = (r.velocity_gradient - a).norm() / a.norm();
        assert!(err < 1e-10, "particle at |x| = {:.3}: relative error {err:e}", p.norm());
        // Continuity with the same gradient: dρ/dt = −ρ tr A.
        assert!((r.density_rate + 100.0 * a.trace()).abs() < 1e-8);
    }
    assert!(surface > 100, "the test must include surface particles");
}

/// Uncorrected: within 5 % in the interior of a perfect lattice (kernel sums are not
/// exactly the identity there), but off by more than 25 % at the surface, where half the
/// kernel support is empty.
#[test]
fn uncorrected_gradient_fails_at_the_surface() {
    let a = field();
    let (x, rates) = gradients(&a, false);
    let mut worst_surface: f64 = 0.0;
    for (p, r) in x.iter().zip(&rates) {
        let err = (r.velocity_gradient - a).norm() / a.norm();
        if p.norm() < RADIUS - 2.2 * 1.1 * SPACING {
            assert!(err < 0.05, "interior particle at |x| = {:.3}: relative error {err}", p.norm());
        } else if p.norm() > RADIUS - 0.5 * SPACING {
            worst_surface = worst_surface.max(err);
        }
    }
    assert!(worst_surface > 0.25, "surface error only {worst_surface}");
}
