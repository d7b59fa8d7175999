//! Energy dissipation Q and the restitution of two remnants.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Mass-weighted mean of `values` (the centre of mass for positions, its velocity for
/// velocities). Zero when the total mass is zero.
pub fn mass_weighted_mean(values: &[Vector3<f64>], mass: &[f64]) -> Vector3<f64> {
    let total: f64 = mass.iter().sum();
    if total <= 0.0 {
        return Vector3::zeros();
    }
    values.iter().zip(mass).fold(Vector3::zeros(), |acc, (v, m)| acc + v * *m) / total
}

/// Kinetic energy in the centre-of-mass frame, Σ ½ m |v − v_cm|² \[J\].
///
/// Invariant under reordering of the particles, so states of a kernel that re-sorts its
/// particles in memory can be compared directly.
pub fn centre_of_mass_kinetic_energy(velocity: &[Vector3<f64>], mass: &[f64]) -> f64 {
    let v_cm = mass_weighted_mean(velocity, mass);
    velocity.iter().zip(mass).map(|(v, m)| 0.5 * m * (v - v_cm).norm_squared()).sum()
}

/// Q = E_kin(end) / E_kin(start) (docs/model.md §5); `None` when the start energy is not
/// positive (nothing moved, so nothing can be dissipated).
pub fn energy_ratio(start: f64, end: f64) -> Option<f64> {
    (start > 0.0 && start.is_finite() && end.is_finite()).then(|| end / start)
}

/// Q from two particle states (velocities and masses at the start and at the end).
pub fn dissipation_q(
    velocity_start: &[Vector3<f64>],
    mass_start: &[f64],
    velocity_end: &[Vector3<f64>],
    mass_end: &[f64],
) -> Option<f64> {
    energy_ratio(
        centre_of_mass_kinetic_energy(velocity_start, mass_start),
        centre_of_mass_kinetic_energy(velocity_end, mass_end),
    )
}

/// How the two largest remnants move apart, relative to the impact speed.
///
/// With Δv = v₁ − v₂ (largest minus second largest centre-of-mass velocity) and
/// n̂ = (x₁ − x₂)/|x₁ − x₂| (the line of centres, from the second to the largest). All three
/// are dimensionless.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Restitution {
    /// |Δv| / v_impact (≥ 0): the ratio of relative speeds after and before.
    pub coefficient: f64,
    /// (Δv·n̂) / v_impact: positive while the remnants separate, negative while they still
    /// approach, ≈ 0 for bodies at rest relative to each other.
    pub normal: f64,
    /// |Δv − (Δv·n̂) n̂| / v_impact: the sliding part (oblique impacts).
    pub tangential: f64,
}

impl Restitution {
    /// `None` for a non-positive impact speed or coincident centres.
    pub fn new(
        x1: Vector3<f64>,
        v1: Vector3<f64>,
        x2: Vector3<f64>,
        v2: Vector3<f64>,
        impact_speed: f64,
    ) -> Option<Restitution> {
        if impact_speed.is_nan() || impact_speed <= 0.0 {
            return None;
        }
        let dv = v1 - v2;
        let n = (x1 - x2).try_normalize(0.0)?;
        let vn = dv.dot(&n);
        Some(Restitution {
            coefficient: dv.norm() / impact_speed,
            normal: vn / impact_speed,
            tangential: (dv - n * vn).norm() / impact_speed,
        })
    }
}
