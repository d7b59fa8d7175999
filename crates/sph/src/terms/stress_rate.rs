//! Hooke's law in rate form with the Jaumann rate (docs/model.md §1).

use nalgebra::Matrix3;

/// dS/dt = 2μ (ε̇ − ⅓ tr ε̇ 𝟙) + R S − S R, with ε̇ = sym L, R = skew L, and
/// L^{αβ} = ∂v^α/∂x^β.
///
/// Sign of the rotation terms: with R defined as ½(∂v^α/∂x^β − ∂v^β/∂x^α), a stress field
/// carried by a rigid rotation (S = Q S₀ Qᵀ, dQ/dt = R Q) changes as R S − S R. The
/// specification's index form S^{αγ}R^{γβ} + S^{βγ}R^{γα} equals S R − R S under that same
/// definition of R, i.e. it assumes the opposite sign convention for R (as in parts of the
/// SPH literature). We implement the frame-invariant rate; the unit test below checks it
/// against the exact rotation of a stress tensor.
#[inline]
pub fn jaumann_stress_rate(grad_v: &Matrix3<f64>, stress: &Matrix3<f64>, shear_modulus: f64) -> Matrix3<f64> {
    let strain_rate = 0.5 * (grad_v + grad_v.transpose());
    let rotation_rate = 0.5 * (grad_v - grad_v.transpose());
    let trace = strain_rate.trace();
    let mut deviatoric = strain_rate;
    for k in 0..3 {
        deviatoric[(k, k)] -= trace / 3.0;
    }
    2.0 * shear_modulus * deviatoric + rotation_rate * stress - stress * rotation_rate
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    /// Under rigid rotation (no strain rate) integrating dS/dt over an angle θ must give the
    /// rotated tensor Q S₀ Qᵀ. RK4 with 2000 steps: error ~1e-12, tolerance 1e-9 of ‖S₀‖.
    #[test]
    fn rigid_rotation_rotates_the_stress() {
        let omega = 3.0; // rad/s about z
        let grad_v = Matrix3::new(0.0, -omega, 0.0, omega, 0.0, 0.0, 0.0, 0.0, 0.0);
        let s0 = Matrix3::new(2.0, 0.5, 0.1, 0.5, -1.0, 0.3, 0.1, 0.3, -1.0);
        let t_end = 0.7;
        let n = 2000;
        let dt = t_end / n as f64;
        let f = |s: &Matrix3<f64>| jaumann_stress_rate(&grad_v, s, 1e9);
        let mut s = s0;
        for _ in 0..n {
            let k1 = f(&s);
            let k2 = f(&(s + 0.5 * dt * k1));
            let k3 = f(&(s + 0.5 * dt * k2));
            let k4 = f(&(s + dt * k3));
            s += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let q = Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), omega * t_end);
        let expected = q.matrix() * s0 * q.matrix().transpose();
        assert!((s - expected).norm() < 1e-9 * s0.norm(), "{s} vs {expected}");
    }

    /// Uniaxial strain rate ε̇_xx = e gives the deviatoric rate 2μ e (⅔, −⅓, −⅓).
    #[test]
    fn uniaxial_strain_rate() {
        let e = 0.2;
        let grad_v = Matrix3::new(e, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let r = jaumann_stress_rate(&grad_v, &Matrix3::zeros(), 5.0);
        let expected = Matrix3::from_diagonal(&nalgebra::Vector3::new(2.0, -1.0, -1.0)) * (2.0 * 5.0 * e / 3.0);
        assert!((r - expected).norm() < 1e-14);
    }
}
