//! One pass over all neighbour pairs that evaluates every term's rate for every particle.
//!
//! Each particle gathers over its own neighbours (no scatter, no atomics), so the result
//! is bit-identical for any number of threads, and the pair terms of i and j are exact
//! negatives of each other.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::{artificial_viscosity, continuity, momentum, stress_rate, velocity_gradient};
use crate::kernel::SmoothingKernel;
use crate::neighbours::NeighbourList;
use crate::scenario::ArtificialViscosity;

/// What the pair loop needs besides the state.
#[derive(Clone, Debug)]
pub struct TermsConfig {
    pub smoothing_length: f64,
    pub correction_tensor: bool,
    pub artificial_viscosity: ArtificialViscosity,
}

/// The state of one integrator stage.
pub struct StageInput<'a> {
    pub position: &'a [Vector3<f64>],
    pub velocity: &'a [Vector3<f64>],
    pub mass: &'a [f64],
    pub density: &'a [f64],
    pub deviatoric_stress: &'a [Matrix3<f64>],
    pub pressure: &'a [f64],
    pub sound_speed: &'a [f64],
    pub shear_modulus: &'a [f64],
    pub body: &'a [u32],
}

/// Time derivatives and by-products for one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct ParticleRates {
    pub acceleration: Vector3<f64>,
    pub density_rate: f64,
    pub stress_rate: Matrix3<f64>,
    /// L^{αβ} = ∂v^α/∂x^β (corrected when the correction tensor is on).
    pub velocity_gradient: Matrix3<f64>,
    /// Largest |μ_ij| of the viscous pairs (enters the viscous signal speed).
    pub max_viscous_mu: f64,
    /// Neighbours inside the kernel support 2h.
    pub neighbours: u32,
    /// Whether a neighbour inside 2h belongs to another body.
    pub touches_other_body: bool,
}

/// Evaluate all rates at one stage.
pub fn evaluate_rates<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut Vec<ParticleRates>,
) {
    let h = config.smoothing_length;
    let support2 = (kernel.support() * h).powi(2);
    let n = state.position.len();
    let sigma: Vec<Matrix3<f64>> = (0..n)
        .into_par_iter()
        .map(|i| {
            momentum::stress_over_density_squared(state.pressure[i], &state.deviatoric_stress[i], state.density[i])
        })
        .collect();
    (0..n)
        .into_par_iter()
        .map(|i| {
            let xi = state.position[i];
            let vi = state.velocity[i];
            let (rho_i, c_i) = (state.density[i], state.sound_speed[i]);
            let mut b = Matrix3::zeros();
            let mut g = Matrix3::zeros();
            let mut acc = Vector3::zeros();
            let mut max_mu: f64 = 0.0;
            let mut count = 0u32;
            let mut touches = false;
            for &j in neighbours.of(i) {
                let j = j as usize;
                let x_ij = xi - state.position[j];
                let r2 = x_ij.norm_squared();
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                count += 1;
                touches |= state.body[j] != state.body[i];
                let r = r2.sqrt();
                let grad_w = x_ij * (kernel.derivative(r, h) / r);
                let volume_j = state.mass[j] / state.density[j];
                let v_ij = vi - state.velocity[j];
                // (v_j − v_i) ⊗ ∇W and (x_j − x_i) ⊗ ∇W, both weighted by V_j.
                g -= (volume_j * v_ij) * grad_w.transpose();
                b -= (volume_j * x_ij) * grad_w.transpose();
                let (pi, mu) = artificial_viscosity::viscous_pressure(
                    &config.artificial_viscosity,
                    h,
                    &x_ij,
                    &v_ij,
                    r2,
                    0.5 * (c_i + state.sound_speed[j]),
                    0.5 * (rho_i + state.density[j]),
                );
                max_mu = max_mu.max(mu);
                acc += momentum::pair_acceleration(state.mass[j], &sigma[i], &sigma[j], pi, &grad_w);
            }
            let grad_v = if config.correction_tensor { g * velocity_gradient::correction_tensor(&b) } else { g };
            ParticleRates {
                acceleration: acc,
                density_rate: continuity::density_rate(rho_i, &grad_v),
                stress_rate: stress_rate::jaumann_stress_rate(
                    &grad_v,
                    &state.deviatoric_stress[i],
                    state.shear_modulus[i],
                ),
                velocity_gradient: grad_v,
                max_viscous_mu: max_mu,
                neighbours: count,
                touches_other_body: touches,
            }
        })
        .collect_into_vec(out);
}
