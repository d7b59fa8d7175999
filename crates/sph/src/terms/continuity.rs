//! Continuity equation dρ/dt = −ρ ∂v^α/∂x^α (docs/model.md §1).
//!
//! The divergence is the trace of the corrected velocity gradient, so a surface particle
//! in a uniformly expanding body sees the right density rate (kernel summation of the
//! density fails at the free surfaces of solids and is not used).

use nalgebra::Matrix3;

/// dρ/dt [kg/(m³ s)] from the density and the velocity gradient L = ∂v^α/∂x^β [1/s].
#[inline]
pub fn density_rate(density: f64, grad_v: &Matrix3<f64>) -> f64 {
    -density * grad_v.trace()
}
