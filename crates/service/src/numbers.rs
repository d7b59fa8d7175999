//! Numbers in messages: `1e308`, not a 309-digit integer.

/// `x` as a person reads it: plain for ordinary magnitudes, in exponent form for very large
/// or very small ones; the shortest form that reads back as `x`.
pub fn show(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::show;

    #[test]
    fn large_and_small_numbers_use_exponents() {
        assert_eq!(show(1e308), "1e308");
        assert_eq!(show(-2.5e-7), "-2.5e-7");
        assert_eq!(show(0.05), "0.05");
        assert_eq!(show(200000.0), "200000");
        assert_eq!(show(f64::NAN), "NaN");
        assert_eq!(show(0.0), "0");
    }
}
