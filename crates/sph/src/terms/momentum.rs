//! Momentum equation in the symmetric form (physics-model.md §3):
//! dv_i/dt = Σ_j m_j (σ_i/ρ_i² + σ_j/ρ_j² − Π_ij 𝟙) · ∇_i W_ij.
//! The pair term is antisymmetric in i ↔ j, so linear momentum is conserved exactly.
//!
//! Optionally (not the study's choice) the corrected form
//! dv_i/dt = Σ_j m_j/(ρ_i ρ_j) (σ_i C_iᵀ + σ_j C_jᵀ) · ∇_i W_ij − Σ_j m_j Π_ij ∇_i W_ij,
//! the exact adjoint of the corrected velocity gradient: the stress power then equals the
//! loss of kinetic energy pair by pair, so surface modes cannot gain energy. It is
//! antisymmetric in i ↔ j too.

use nalgebra::{Matrix3, Vector3};

/// σ = −p 𝟙 + S.
#[inline]
pub fn stress(pressure: f64, deviatoric: &Matrix3<f64>) -> Matrix3<f64> {
    let mut sigma = *deviatoric;
    for k in 0..3 {
        sigma[(k, k)] -= pressure;
    }
    sigma
}

/// σ/ρ², precomputed once per particle and stage.
#[inline]
pub fn stress_over_density_squared(pressure: f64, deviatoric: &Matrix3<f64>, density: f64) -> Matrix3<f64> {
    stress(pressure, deviatoric) / (density * density)
}

/// Contribution of neighbour j to the acceleration of i: `stress_weight` is m_j (study
/// form, σ/ρ² per particle) or m_j/(ρ_i ρ_j) (corrected form, σCᵀ per particle).
#[inline]
pub fn pair_acceleration(
    stress_weight: f64,
    mass_j: f64,
    sigma_i: &Matrix3<f64>,
    sigma_j: &Matrix3<f64>,
    viscous_pressure: f64,
    grad_w: &Vector3<f64>,
) -> Vector3<f64> {
    stress_weight * ((sigma_i + sigma_j) * grad_w) - (mass_j * viscous_pressure) * grad_w
}
