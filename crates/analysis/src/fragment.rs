//! Properties of one fragment: mass and composition, density and porosity, motion, spin
//! and shape.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

use crate::state::ParticleState;

/// Inertia eigenvalues below this fraction of the largest are treated as zero: the body
/// has no extent across that axis (one particle, or a straight chain), so spin about it is
/// undefined and is left out rather than divided by ~0.
const DEGENERATE_INERTIA: f64 = 1e-9;

/// One friends-of-friends group of particles and what a reader wants to know about it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fragment {
    /// Number of particles in it.
    pub particles: usize,
    /// Total mass \[kg\].
    pub mass: f64,
    /// Mass contributed by each parent body, indexed by body \[kg\].
    pub mass_by_body: Vec<f64>,
    /// Mass-weighted mean of the particle densities [kg/m³].
    pub mean_density: f64,
    /// Mass over SPH volume, M / Σ (mᵢ/ρᵢ) [kg/m³]: the density of the fragment as a whole.
    pub bulk_density: f64,
    /// Lowest particle density in it [kg/m³] (dilated material).
    pub min_density: f64,
    /// Highest particle density in it [kg/m³] (compacted material).
    pub max_density: f64,
    /// Volume-weighted mean porosity Σ Vᵢ (1 − ρᵢ/ρ_s) / Σ Vᵢ = 1 − bulk_density/ρ_s; `None`
    /// when no solid density was given.
    pub mean_porosity: Option<f64>,
    /// Centre of mass \[m\].
    pub position: [f64; 3],
    /// Centre-of-mass velocity [m/s].
    pub velocity: [f64; 3],
    /// Angular momentum about the fragment's centre of mass [kg m²/s].
    pub angular_momentum: [f64; 3],
    /// ω = I⁻¹ L [rad/s], with the inverse taken on the non-degenerate axes of I only (a
    /// single particle has ω = 0; a two-particle chain has no spin about its own axis).
    pub angular_velocity: [f64; 3],
    /// 2π / |ω| \[s\]; `None` when |ω| = 0.
    pub spin_period: Option<f64>,
    /// Semi-axes a ≥ b ≥ c of the uniform ellipsoid with the same mass and second moments
    /// (a sphere of radius R gives R, R, R) \[m\].
    pub semi_axes: [f64; 3],
    /// Shape: [b/a, c/a]. A sphere is [1, 1], a disc [1, ≪1], a rod [≪1, ≪1].
    pub axis_ratios: [f64; 2],
}

impl Fragment {
    /// Index of the parent body that contributed most of the mass (lowest index on ties).
    pub fn dominant_body(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (b, m) in self.mass_by_body.iter().enumerate() {
            if *m > 0.0 && best.is_none_or(|k| *m > self.mass_by_body[k]) {
                best = Some(b);
            }
        }
        best
    }

    /// [`Fragment::position`], the centre of mass, as a vector \[m\].
    pub fn position_vector(&self) -> Vector3<f64> {
        Vector3::from(self.position)
    }

    /// [`Fragment::velocity`], the centre-of-mass velocity, as a vector [m/s].
    pub fn velocity_vector(&self) -> Vector3<f64> {
        Vector3::from(self.velocity)
    }
}

/// Measure the fragment made of particles `members` (non-empty) of `state`, with parent
/// bodies `0..n_bodies`.
pub fn measure(state: &ParticleState, members: &[u32], n_bodies: usize, solid_density: Option<f64>) -> Fragment {
    assert!(!members.is_empty(), "a fragment has at least one particle");
    let mut mass = 0.0;
    let mut mass_by_body = vec![0.0; n_bodies];
    let mut volume = 0.0;
    let mut density_mass = 0.0;
    let (mut min_density, mut max_density) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut mx = Vector3::zeros();
    let mut mv = Vector3::zeros();
    for &i in members {
        let i = i as usize;
        let (m, rho) = (state.mass[i], state.density[i]);
        mass += m;
        mass_by_body[state.body[i] as usize] += m;
        volume += m / rho;
        density_mass += m * rho;
        min_density = min_density.min(rho);
        max_density = max_density.max(rho);
        mx += state.position[i] * m;
        mv += state.velocity[i] * m;
    }
    let centre = mx / mass;
    let velocity = mv / mass;

    // Second pass about the centre of mass: second moments and angular momentum, computed
    // from offsets so that a fragment far from the origin loses no precision.
    let mut second_moment = Matrix3::zeros();
    let mut angular_momentum = Vector3::zeros();
    for &i in members {
        let i = i as usize;
        let r = state.position[i] - centre;
        let u = state.velocity[i] - velocity;
        second_moment += r * r.transpose() * state.mass[i];
        angular_momentum += r.cross(&u) * state.mass[i];
    }
    let (angular_velocity, semi_axes, axis_ratios) = spin_and_shape(&second_moment, &angular_momentum, mass);
    let omega = angular_velocity.norm();
    let bulk_density = mass / volume;
    Fragment {
        particles: members.len(),
        mass,
        mass_by_body,
        mean_density: density_mass / mass,
        bulk_density,
        min_density,
        max_density,
        mean_porosity: solid_density.map(|rho_s| 1.0 - bulk_density / rho_s),
        position: centre.into(),
        velocity: velocity.into(),
        angular_momentum: angular_momentum.into(),
        angular_velocity: angular_velocity.into(),
        spin_period: (omega > 0.0).then(|| 2.0 * std::f64::consts::PI / omega),
        semi_axes,
        axis_ratios,
    }
}

/// From the second-moment tensor M = Σ m r rᵀ: the inertia tensor I = tr(M)·𝟙 − M shares its
/// eigenvectors, with eigenvalues tr(M) − σₖ. A uniform ellipsoid of mass M_f and semi-axis
/// a has σ = M_f a²/5 along that axis, hence aₖ = √(5σₖ/M_f).
fn spin_and_shape(
    second_moment: &Matrix3<f64>,
    angular_momentum: &Vector3<f64>,
    mass: f64,
) -> (Vector3<f64>, [f64; 3], [f64; 2]) {
    let eigen = SymmetricEigen::new(*second_moment);
    let trace = second_moment.trace();
    let inertia: Vec<f64> = eigen.eigenvalues.iter().map(|s| trace - s).collect();
    let largest = inertia.iter().cloned().fold(0.0, f64::max);
    let mut omega = Vector3::zeros();
    if largest > 0.0 {
        for (k, lambda) in inertia.iter().enumerate() {
            if *lambda > DEGENERATE_INERTIA * largest {
                let axis = eigen.eigenvectors.column(k);
                omega += axis * (axis.dot(angular_momentum) / lambda);
            }
        }
    }
    let mut sigma: Vec<f64> = eigen.eigenvalues.iter().map(|s| s.max(0.0)).collect();
    sigma.sort_by(|a, b| b.total_cmp(a));
    let axes = [0, 1, 2].map(|k| (5.0 * sigma[k] / mass).sqrt());
    let ratios = if axes[0] > 0.0 { [axes[1] / axes[0], axes[2] / axes[0]] } else { [1.0, 1.0] };
    (omega, axes, ratios)
}
