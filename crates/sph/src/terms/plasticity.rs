//! Von Mises plasticity in the Benz & Asphaug (1994) form (physics-model.md §2).

use nalgebra::Matrix3;

use crate::scenario::J2Convention;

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

#[cfg(test)]
mod tests {
    use super::*;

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
