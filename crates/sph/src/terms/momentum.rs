//! Momentum equation in the symmetric form (physics-model.md §3):
//! dv_i/dt = Σ_j m_j (σ_i/ρ_i² + σ_j/ρ_j² − Π_ij 𝟙) · ∇_i W_ij.
//! The pair term is antisymmetric in i ↔ j, so linear momentum is conserved exactly.

use nalgebra::{Matrix3, Vector3};

/// σ/ρ² with σ = −p 𝟙 + S, precomputed once per particle and stage.
#[inline]
pub fn stress_over_density_squared(pressure: f64, deviatoric: &Matrix3<f64>, density: f64) -> Matrix3<f64> {
    let mut sigma = *deviatoric;
    for k in 0..3 {
        sigma[(k, k)] -= pressure;
    }
    sigma / (density * density)
}

/// Contribution of neighbour j to the acceleration of i.
#[inline]
pub fn pair_acceleration(
    mass_j: f64,
    sigma_i: &Matrix3<f64>,
    sigma_j: &Matrix3<f64>,
    viscous_pressure: f64,
    grad_w: &Vector3<f64>,
) -> Vector3<f64> {
    mass_j * ((sigma_i + sigma_j) * grad_w - viscous_pressure * grad_w)
}
