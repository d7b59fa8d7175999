//! Colour map and "nice number" helpers shared by the figures.

/// Viridis colour of `t` in [0, 1] (clamped; NaN maps to the low end): matplotlib's
/// 256-colour viridis table, as the `colorous` crate carries it (perceptually uniform,
/// readable in grey scale and by colour-blind readers).
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let c = colorous::VIRIDIS.eval_continuous(t);
    [c.r, c.g, c.b]
}

/// The largest 1, 2 or 5 × 10ᵏ not above `x` (x > 0), e.g. for a scale bar length.
pub fn nice_floor(x: f64) -> f64 {
    let e = 10f64.powf(x.log10().floor());
    let m = x / e;
    let n = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    n * e
}

/// A tick step of 1, 2 or 5 × 10ᵏ giving about `target` intervals over `span`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let e = 10f64.powf(raw.log10().floor());
    let m = raw / e;
    let n = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    n * e
}

/// Tick values that are multiples of [`nice_step`] inside [lo, hi].
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    // Also catches NaN: only finite, increasing limits get ticks.
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return vec![lo];
    }
    let step = nice_step(hi - lo, target);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Decimal places needed to print multiples of `step` without losing digits.
pub fn decimals_for(step: f64) -> usize {
    if step >= 1.0 {
        0
    } else {
        let k = step.log10().floor();
        let mantissa = step / 10f64.powf(k);
        // 1, 2, 5 × 10ᵏ need −k decimals; a mantissa such as 2.5 needs one more.
        (-k) as usize + usize::from((mantissa - mantissa.round()).abs() > 1e-6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamping() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }

    #[test]
    fn nice_numbers() {
        assert_eq!(nice_floor(0.7), 0.5);
        assert_eq!(nice_floor(3.0), 2.0);
        assert_eq!(nice_floor(1.0), 1.0);
        assert_eq!(nice_step(1.0, 5), 0.2);
        assert_eq!(ticks(0.0, 1.0, 5).len(), 6);
        let t = ticks(0.093, 0.131, 5);
        assert!(t.iter().all(|x| (0.093..=0.131).contains(x)));
        assert!(t.len() >= 3, "{t:?}");
        assert_eq!(decimals_for(1.0), 0);
        assert_eq!(decimals_for(0.1), 1);
        assert_eq!(decimals_for(0.05), 2);
        assert_eq!(decimals_for(0.02), 2);
        assert_eq!(decimals_for(0.25), 2);
    }

    /// Reference values from matplotlib's `_viridis_data` (entries 0, 128, 224 and 255 of
    /// 256, times 255, rounded); the old nine-stop table was 59/255 off in red at 224/255.
    #[test]
    fn viridis_matches_matplotlib() {
        let cases: [(f64, [u8; 3]); 5] = [
            (0.0, [68, 1, 84]),
            (128.0 / 255.0, [33, 145, 140]),
            (224.0 / 255.0, [173, 220, 48]),
            (0.25, [59, 82, 139]),
            (1.0, [253, 231, 37]),
        ];
        for (t, want) in cases {
            let got = viridis(t);
            for i in 0..3 {
                let error = (got[i] as i32 - want[i] as i32).abs();
                // One step of the 256-entry table is at most 2/255 in any channel.
                assert!(error <= 2, "viridis({t}) = {got:?}, matplotlib {want:?}");
            }
        }
    }
}
