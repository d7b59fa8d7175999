//! Momentum equation in the symmetric form (docs/model.md §3):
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

/// [`pair_acceleration`] with only the normal traction n̂ᵀ(σ_i + σ_j)n̂ across the pair
/// (n̂ = x_ij/r, ∇W = f x_ij): a central force, as between two bodies that slide on each
/// other without friction. Antisymmetric in i ↔ j and along x_ij, so it conserves linear
/// and angular momentum exactly.
#[inline]
pub fn normal_pair_acceleration(
    stress_weight: f64,
    mass_j: f64,
    sigma_i: &Matrix3<f64>,
    sigma_j: &Matrix3<f64>,
    viscous_pressure: f64,
    x_ij: &Vector3<f64>,
    f: f64,
) -> Vector3<f64> {
    let normal_traction = x_ij.dot(&((sigma_i + sigma_j) * x_ij)) / x_ij.norm_squared();
    (f * (stress_weight * normal_traction - mass_j * viscous_pressure)) * x_ij
}
