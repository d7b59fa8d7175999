//! Monaghan & Gingold (1983) artificial viscosity with Sirono's switch (docs/model.md §3).

use nalgebra::Vector3;

use crate::numerics::ArtificialViscosity;

/// Π_ij and |μ_ij| for a pair, given x_ij = x_i − x_j and v_ij = v_i − v_j.
/// Zero for receding pairs and, with the switch on, for pairs approaching slower than the
/// mean sound speed c̄_ij: the study keeps the elastic waves of slow impacts undamped.
#[inline]
#[allow(clippy::too_many_arguments)] // the pair's quantities, each named after the physics
pub fn viscous_pressure(
    av: &ArtificialViscosity,
    h: f64,
    x_ij: &Vector3<f64>,
    v_ij: &Vector3<f64>,
    r2: f64,
    r: f64,
    mean_sound_speed: f64,
    mean_density: f64,
) -> (f64, f64) {
    let vx = v_ij.dot(x_ij);
    if !av.enabled || vx >= 0.0 {
        return (0.0, 0.0);
    }
    if av.sirono_switch && -vx <= mean_sound_speed * r {
        return (0.0, 0.0);
    }
    let mu = h * vx / (r2 + 0.01 * h * h);
    ((-av.alpha * mean_sound_speed * mu + av.beta * mu * mu) / mean_density, -mu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switch_and_sign() {
        let av = ArtificialViscosity::default();
        let x = Vector3::new(0.1, 0.0, 0.0);
        let r2 = 0.01;
        // Approaching at 5 m/s with c = 10 m/s: below the switch.
        assert_eq!(viscous_pressure(&av, 0.1, &x, &Vector3::new(-5.0, 0.0, 0.0), r2, r2.sqrt(), 10.0, 100.0).0, 0.0);
        // Approaching at 20 m/s: viscous pressure is positive (repulsive).
        let (pi, mu) = viscous_pressure(&av, 0.1, &x, &Vector3::new(-20.0, 0.0, 0.0), r2, r2.sqrt(), 10.0, 100.0);
        let mu_expected = 0.1 * (-2.0) / (0.01 + 0.0001);
        assert!((mu + mu_expected).abs() < 1e-12);
        assert!((pi - (-10.0 * mu_expected + 2.0 * mu_expected * mu_expected) / 100.0).abs() < 1e-9);
        // Without the switch the slow pair is damped too; receding pairs never are.
        let off = ArtificialViscosity { sirono_switch: false, ..av.clone() };
        assert!(viscous_pressure(&off, 0.1, &x, &Vector3::new(-5.0, 0.0, 0.0), r2, r2.sqrt(), 10.0, 100.0).0 > 0.0);
        assert_eq!(viscous_pressure(&off, 0.1, &x, &Vector3::new(5.0, 0.0, 0.0), r2, r2.sqrt(), 10.0, 100.0).0, 0.0);
    }
}
