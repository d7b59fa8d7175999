//! Von Mises plasticity in the Benz & Asphaug (1994) form (docs/model.md §2).

use nalgebra::Matrix3;

use crate::numerics::{J2Convention, PlasticReturn};

/// Second invariant of the deviator in the chosen convention.
#[inline]
pub fn second_invariant(stress: &Matrix3<f64>, convention: J2Convention) -> f64 {
    let contraction = stress.component_mul(stress).sum();
    match convention {
        J2Convention::Half => 0.5 * contraction,
        J2Convention::Full => contraction,
    }
}

/// The factor f = min(Y² / (3 J₂), 1) by which the deviator is scaled back to the yield
/// surface. The study (after Benz & Asphaug) scales by f itself, not √f; we follow it.
#[inline]
pub fn yield_factor(stress: &Matrix3<f64>, yield_strength: f64, convention: J2Convention) -> f64 {
    let j2 = second_invariant(stress, convention);
    if j2 <= 0.0 || !yield_strength.is_finite() {
        return 1.0;
    }
    (yield_strength * yield_strength / (3.0 * j2)).min(1.0)
}

/// The factor the deviator is multiplied by for a yield factor `f`: f itself (Benz &
/// Asphaug) or √f (radial return, which lands exactly on √(3J₂) = Y).
#[inline]
pub fn deviator_scale(f: f64, rule: PlasticReturn) -> f64 {
    match rule {
        PlasticReturn::BenzAsphaug => f,
        PlasticReturn::RadialReturn => f.sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Radial return puts a yielded state exactly on the von Mises surface √(3 J₂) = Y;
    /// the Benz & Asphaug factor lands inside it (at √f · Y); elastic states are untouched.
    #[test]
    fn radial_return_lands_on_the_yield_surface() {
        let s = Matrix3::new(30.0, 12.0, 0.0, 12.0, -10.0, 4.0, 0.0, 4.0, -20.0);
        let y = 15.0;
        let f = yield_factor(&s, y, J2Convention::Half);
        assert!(f < 1.0);
        let on_surface = s * deviator_scale(f, PlasticReturn::RadialReturn);
        let vm = (3.0 * second_invariant(&on_surface, J2Convention::Half)).sqrt();
        assert!((vm - y).abs() <= 1e-12 * y, "√(3J₂) = {vm}, Y = {y}");
        let inside = s * deviator_scale(f, PlasticReturn::BenzAsphaug);
        let vm_ba = (3.0 * second_invariant(&inside, J2Convention::Half)).sqrt();
        assert!((vm_ba - f.sqrt() * y).abs() <= 1e-12 * y);
        assert_eq!(deviator_scale(1.0, PlasticReturn::RadialReturn), 1.0);
    }

    #[test]
    fn elastic_states_are_untouched_and_yielded_ones_scaled() {
        // Pure shear S_xy = S_yx = τ: J₂ = τ² (half convention), so f = Y²/(3τ²).
        let tau = 10.0;
        let s = Matrix3::new(0.0, tau, 0.0, tau, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert_eq!(yield_factor(&s, 100.0, J2Convention::Half), 1.0);
        let f = yield_factor(&s, 12.0, J2Convention::Half);
        assert!((f - 144.0 / 300.0).abs() < 1e-15);
        let f_full = yield_factor(&s, 12.0, J2Convention::Full);
        assert!((f_full - 144.0 / 600.0).abs() < 1e-15);
        assert_eq!(yield_factor(&Matrix3::zeros(), 1.0, J2Convention::Half), 1.0);
    }
}
