//! Velocity gradient with the first-order correction tensor C = B⁻¹ (Randles & Libersky
//! 1996; docs/model.md §3). With C the gradient of any linear velocity field is exact,
//! also at free surfaces where the kernel support is cut off.

use nalgebra::Matrix3;

/// Above this Frobenius condition number ‖B‖·‖B⁻¹‖ (3 for the identity) the direct inverse
/// is not trusted and the limited pseudo-inverse is used instead.
const MAX_CONDITION: f64 = 300.0;
/// Singular values below this fraction of the largest are dropped in the pseudo-inverse.
const RELATIVE_CUTOFF: f64 = 1e-2;
/// B is dimensionless and ≈ 1 for a full neighbourhood; below this it carries no direction.
const ABSOLUTE_CUTOFF: f64 = 1e-8;

/// C = B⁻¹ with a safe fallback: a pseudo-inverse that keeps only well-determined
/// directions (exact gradients along them, zero across). Never NaN: an isolated particle
/// (B = 0) gets C = 0 and so a zero velocity gradient.
pub fn correction_tensor(b: &Matrix3<f64>) -> Matrix3<f64> {
    if let Some(inv) = b.try_inverse() {
        let cond = b.norm() * inv.norm();
        if cond.is_finite() && cond <= MAX_CONDITION {
            return inv;
        }
    }
    pseudo_inverse(b)
}

fn pseudo_inverse(b: &Matrix3<f64>) -> Matrix3<f64> {
    if !b.iter().all(|x| x.is_finite()) {
        return Matrix3::zeros();
    }
    let svd = b.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else { return Matrix3::zeros() };
    let largest = svd.singular_values.max();
    if largest <= ABSOLUTE_CUTOFF {
        return Matrix3::zeros();
    }
    let mut inv_sigma = Matrix3::zeros();
    for k in 0..3 {
        let s = svd.singular_values[k];
        if s > RELATIVE_CUTOFF * largest {
            inv_sigma[(k, k)] = 1.0 / s;
        }
    }
    v_t.transpose() * inv_sigma * u.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn well_conditioned_matrices_are_inverted_exactly() {
        let b = Matrix3::new(1.1, 0.1, 0.0, 0.05, 0.9, 0.02, 0.0, 0.1, 1.3);
        let c = correction_tensor(&b);
        assert!((b * c - Matrix3::identity()).norm() < 1e-14);
    }

    #[test]
    fn degenerate_matrices_fall_back_without_nan() {
        assert_eq!(correction_tensor(&Matrix3::zeros()), Matrix3::zeros());
        // One neighbour along x: rank one, the pseudo-inverse inverts along x only.
        let b = Matrix3::new(0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let c = correction_tensor(&b);
        assert!((c[(0, 0)] - 2.5).abs() < 1e-12 && c.iter().all(|x| x.is_finite()));
        let nan = Matrix3::from_element(f64::NAN);
        assert_eq!(correction_tensor(&nan), Matrix3::zeros());
    }
}
