//! Richardson extrapolation from three resolutions with arbitrary spacing ratios.
//!
//! Model: f(d) = f* + C d^p for lattice spacing d. Three runs d₁ > d₂ > d₃ fix f*, C and
//! the observed order p. With unequal ratios p solves
//! (f₁ − f₂)/(f₂ − f₃) = (d₁^p − d₂^p)/(d₂^p − d₃^p), which is monotonic in p, so bisection
//! finds it. The data allow an estimate only when the differences have the same sign
//! (monotonic convergence) and p lands in a plausible range; otherwise there is none, which
//! is itself a result (the ladder is not yet in the asymptotic range).

use serde::{Deserialize, Serialize};

/// Converged value and observed order of one quantity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extrapolation {
    /// Estimate of the value at zero spacing.
    pub value: f64,
    /// Observed order of convergence p.
    pub order: f64,
}

/// Orders outside this range are not taken as asymptotic convergence.
pub const ORDER_RANGE: (f64, f64) = (0.2, 6.0);

/// Estimate from `(spacing, value)` of three runs (any order of the arguments).
pub fn extrapolate(mut runs: [(f64, f64); 3]) -> Option<Extrapolation> {
    runs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let [(d1, f1), (d2, f2), (d3, f3)] = runs;
    if !(d1 > d2 && d2 > d3 && d3 > 0.0 && [f1, f2, f3].iter().all(|f| f.is_finite())) {
        return None;
    }
    let (a, b) = (f1 - f2, f2 - f3);
    if a == 0.0 || b == 0.0 || a.signum() != b.signum() {
        return None;
    }
    let target = a / b;
    let ratio = |p: f64| (d1.powf(p) - d2.powf(p)) / (d2.powf(p) - d3.powf(p));
    let (mut lo, mut hi) = ORDER_RANGE;
    let (r_lo, r_hi) = (ratio(lo), ratio(hi));
    // ratio(p) increases with p for d₁ > d₂ > d₃.
    if !(r_lo..=r_hi).contains(&target) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let p = 0.5 * (lo + hi);
    let c = b / (d2.powf(p) - d3.powf(p));
    Some(Extrapolation { value: f3 - c * d3.powf(p), order: p })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic f = 2 + 3 d^1.5 on unequal spacings is recovered to 1e-9 (bisection to
    /// machine precision; the tolerance allows for the power evaluations).
    #[test]
    fn recovers_a_known_power_law() {
        let f = |d: f64| 2.0 + 3.0 * d.powf(1.5);
        let e = extrapolate([(0.3, f(0.3)), (0.2, f(0.2)), (0.13, f(0.13))]).unwrap();
        assert!((e.value - 2.0).abs() < 1e-9, "{e:?}");
        assert!((e.order - 1.5).abs() < 1e-9, "{e:?}");
    }

    /// Non-monotonic data has no estimate.
    #[test]
    fn oscillating_data_has_none() {
        assert!(extrapolate([(0.3, 1.0), (0.2, 2.0), (0.1, 1.5)]).is_none());
    }
}
