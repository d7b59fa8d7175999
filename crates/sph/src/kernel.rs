//! Smoothing kernels. The kernel is a small trait so that a Wendland kernel can be added
//! without touching the physical terms.

use std::f64::consts::PI;

use crate::terms::Lane;

/// A radially symmetric 3-D smoothing kernel W(r, h) with compact support.
pub trait SmoothingKernel: Sync + Send {
    /// Support radius in units of h (W = 0 for r ≥ support · h).
    fn support(&self) -> f64;
    /// W(r, h) [1/m³].
    fn value(&self, r: f64, h: f64) -> f64;
    /// dW/dr (r, h) [1/m⁴].
    fn derivative(&self, r: f64, h: f64) -> f64;
    /// Constants of the kernel at smoothing length h, computed once per pass.
    fn scale(&self, h: f64) -> KernelScale {
        KernelScale { h, inv_h: 1.0 / h, gradient_norm: 0.0 }
    }
    /// (dW/dr)/r, the factor that turns x_ij into ∇_i W_ij [1/m⁵]. The pair loops call
    /// this; kernels override it to use the precomputed constants and avoid divisions.
    #[inline]
    fn derivative_over_r(&self, r: f64, scale: &KernelScale) -> f64 {
        self.derivative(r, scale.h) / r
    }
    /// r = √r² and (dW/dr)/r for a lane group of pairs (r > 0), the same values as
    /// [`Self::derivative_over_r`]; kernels override it with vector arithmetic.
    #[inline]
    fn derivative_over_r_lanes(&self, r2: Lane, scale: &KernelScale) -> (Lane, Lane) {
        let r = r2.sqrt();
        (r, Lane::new(r.to_array().map(|r| self.derivative_over_r(r, scale))))
    }
}

/// Smoothing-length dependent constants of a kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelScale {
    /// Smoothing length h [m].
    pub h: f64,
    /// 1/h [1/m], so the pair loops multiply instead of divide.
    pub inv_h: f64,
    /// Normalisation of the gradient (for the cubic spline 1/(π h⁴)).
    pub gradient_norm: f64,
}

/// The cubic B-spline (M4) of Monaghan & Lattanzio (1985), support 2h.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CubicSpline;

impl SmoothingKernel for CubicSpline {
    #[inline]
    fn support(&self) -> f64 {
        2.0
    }

    #[inline]
    fn value(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        let sigma = 1.0 / (PI * h * h * h);
        if q < 1.0 {
            sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            sigma * 0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline]
    fn derivative(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        let sigma = 1.0 / (PI * h * h * h * h);
        if q < 1.0 {
            sigma * (-3.0 * q + 2.25 * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -sigma * 0.75 * t * t
        } else {
            0.0
        }
    }

    fn scale(&self, h: f64) -> KernelScale {
        let inv_h = 1.0 / h;
        KernelScale { h, inv_h, gradient_norm: inv_h.powi(4) / PI }
    }

    #[inline]
    fn derivative_over_r(&self, r: f64, s: &KernelScale) -> f64 {
        // Multiplications by precomputed constants instead of divisions; in the inner shell
        // q/r = 1/h removes the division by r altogether.
        let q = r * s.inv_h;
        if q < 1.0 {
            s.gradient_norm * s.inv_h * (-3.0 + 2.25 * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -s.gradient_norm * 0.75 * t * t / r
        } else {
            0.0
        }
    }

    /// Both shells are evaluated for every lane and one is picked with a mask, so the lanes
    /// have no branch (a branch around the division is mispredicted at random); each value
    /// is the same expression as in `derivative_over_r`.
    #[inline(always)]
    fn derivative_over_r_lanes(&self, r2: Lane, s: &KernelScale) -> (Lane, Lane) {
        let r = r2.sqrt();
        let q = r * Lane::splat(s.inv_h);
        let inner = Lane::splat(s.gradient_norm * s.inv_h) * (Lane::splat(-3.0) + Lane::splat(2.25) * q);
        let t = Lane::splat(2.0) - q;
        let outer = Lane::splat(-s.gradient_norm * 0.75) * t * t / r;
        let (in_inner, in_support) = (q.simd_lt(Lane::ONE), q.simd_lt(Lane::splat(2.0)));
        (r, in_inner.select(inner, in_support.select(outer, Lane::ZERO)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫W dV = 1: midpoint rule on 4πr²W(r) with 20 000 intervals; the integrand is C²,
    /// so the quadrature error is far below the 1e-8 tolerance.
    #[test]
    fn cubic_spline_is_normalised() {
        let h = 0.37;
        let n = 20_000;
        let dr = 2.0 * h / n as f64;
        let integral: f64 =
            (0..n).map(|k| (k as f64 + 0.5) * dr).map(|r| 4.0 * PI * r * r * CubicSpline.value(r, h) * dr).sum();
        assert!((integral - 1.0).abs() < 1e-8, "∫W = {integral}");
    }

    /// dW/dr against a central difference; step 1e-6 h gives truncation error ~1e-12 h²
    /// relative and round-off ~1e-10, so 1e-6 relative to the kernel's slope scale is safe.
    #[test]
    fn cubic_spline_derivative_matches_finite_difference() {
        let h: f64 = 0.8;
        let scale = 1.0 / (PI * h.powi(4));
        for k in 1..200 {
            let r = k as f64 * 2.0 * h / 200.0;
            let e = 1e-6 * h;
            let fd = (CubicSpline.value(r + e, h) - CubicSpline.value(r - e, h)) / (2.0 * e);
            let an = CubicSpline.derivative(r, h);
            assert!((fd - an).abs() < 1e-6 * scale, "r = {r}: fd {fd} vs {an}");
            let over_r = CubicSpline.derivative_over_r(r, &CubicSpline.scale(h));
            assert!((over_r * r - an).abs() < 1e-12 * scale, "r = {r}: {over_r} · r vs {an}");
        }
    }

    /// The lanes (branch-free, both shells evaluated) give bit for bit the scalar values,
    /// on both shells, at the shell boundary and outside the support (the passes pad their
    /// last lane group with a pair far beyond it and rely on f = 0 there).
    #[test]
    fn cubic_spline_batch_matches_the_scalar_kernel() {
        let h = 0.1;
        let scale = CubicSpline.scale(h);
        let r2: Vec<f64> =
            (1..=500).map(|k| (k as f64 * 0.5e-3).powi(2)).chain([h * h, 4.0 * h * h, 0.16, 3e200]).collect();
        for lanes in r2.chunks_exact(4) {
            let (r, f) = CubicSpline.derivative_over_r_lanes(Lane::new(lanes.try_into().unwrap()), &scale);
            let (r, f) = (r.to_array(), f.to_array());
            for k in 0..4 {
                assert_eq!(r[k].to_bits(), lanes[k].sqrt().to_bits());
                assert_eq!(f[k].to_bits(), CubicSpline.derivative_over_r(r[k], &scale).to_bits(), "r = {}", r[k]);
            }
        }
        let (_, f) = CubicSpline.derivative_over_r_lanes(Lane::new([0.16, 3e200, 0.04, 1e-300]), &scale);
        assert_eq!(f.to_array().map(f64::to_bits)[..2], [0, 0]);
    }

    #[test]
    fn cubic_spline_vanishes_outside_support() {
        assert_eq!(CubicSpline.value(2.0, 1.0), 0.0);
        assert_eq!(CubicSpline.derivative(2.5, 1.0), 0.0);
        assert!(CubicSpline.value(1.999, 1.0) > 0.0);
    }
}
