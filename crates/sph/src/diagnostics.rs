//! Cheap per-step diagnostics: conservation quantities and the health of the state.
//!
//! Sums are taken over fixed chunks in a fixed order, so they are bit-identical for any
//! thread count (rayon's own `sum` may group differently from run to run).

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::particles::Particles;

const CHUNK: usize = 1024;

/// Which limit set the time step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepLimit {
    /// Courant condition on the longitudinal wave speed (plus the viscous signal speed).
    #[default]
    Courant,
    /// √(h/|a|).
    Acceleration,
    /// Relative density change per step.
    DensityRate,
    /// Relative stress change per step.
    StressRate,
    /// `numerics.dt_max`.
    Maximum,
}

/// State of the whole system after a step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Steps taken so far (0 for the initial state).
    pub step: u64,
    /// Simulated time since the start [s].
    pub time: f64,
    /// The step that was just taken [s].
    pub dt: f64,
    /// Σ m [kg]; constant, as particles keep their mass.
    pub total_mass: f64,
    /// Σ m v [kg m/s].
    pub momentum: [f64; 3],
    /// Σ m (x − x_cm) × (v − v_cm) [kg m²/s].
    pub angular_momentum: [f64; 3],
    /// Σ ½ m |v − v_cm|² [J].
    pub kinetic_energy: f64,
    /// Lowest particle density ρ [kg/m³] (≤ 0 fails the run).
    pub density_min: f64,
    /// Highest particle density ρ [kg/m³] (the runaway check).
    pub density_max: f64,
    /// Largest ‖S‖ (Frobenius) [Pa].
    pub deviatoric_stress_max: f64,
    /// Fewest neighbours inside the support 2h of any particle (0: an isolated particle).
    pub neighbours_min: u32,
    /// Mean neighbours inside 2h (in the bulk at the default h: 56 for hcp, 54 for fcc).
    pub neighbours_mean: f64,
    /// Most neighbours inside 2h of any particle (high values: compaction).
    pub neighbours_max: u32,
    /// Which limit set the next step.
    pub next_dt_limit: StepLimit,
}

fn chunked_sum<T, F>(n: usize, zero: T, f: F) -> T
where
    T: Send + Sync + Copy + std::ops::Add<Output = T>,
    F: Fn(usize) -> T + Sync,
{
    let partial: Vec<T> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).fold(zero, |acc, i| acc + f(i)))
        .collect();
    partial.into_iter().fold(zero, |a, b| a + b)
}

/// Centre of mass and its velocity.
pub fn centre_of_mass(p: &Particles) -> (f64, Vector3<f64>, Vector3<f64>) {
    let n = p.len();
    let m = chunked_sum(n, 0.0, |i| p.mass[i]);
    let mx = chunked_sum(n, Vector3::zeros(), |i| p.mass[i] * p.position[i]);
    let mv = chunked_sum(n, Vector3::zeros(), |i| p.mass[i] * p.velocity[i]);
    (m, mx / m, mv / m)
}

/// Kinetic energy in the centre-of-mass frame, Σ ½ m |v − v_cm|², with the centre-of-mass
/// velocity `v_cm` [J].
pub fn kinetic_energy(p: &Particles, v_cm: &Vector3<f64>) -> f64 {
    chunked_sum(p.len(), 0.0, |i| 0.5 * p.mass[i] * (p.velocity[i] - v_cm).norm_squared())
}

/// Diagnostics of the current state; `neighbours` holds each particle's count inside 2h.
pub fn measure(p: &Particles, neighbours: &[u32], step: u64, time: f64, dt: f64) -> Diagnostics {
    let n = p.len();
    if n == 0 {
        return Diagnostics { step, time, dt, ..Default::default() };
    }
    let (total_mass, x_cm, v_cm) = centre_of_mass(p);
    let angular =
        chunked_sum(n, Vector3::zeros(), |i| p.mass[i] * (p.position[i] - x_cm).cross(&(p.velocity[i] - v_cm)));
    let kinetic = kinetic_energy(p, &v_cm);
    let density_min = p.density.par_iter().copied().reduce(|| f64::INFINITY, f64::min);
    let density_max = p.density.par_iter().copied().reduce(|| f64::NEG_INFINITY, f64::max);
    let stress_max = p.deviatoric_stress.par_iter().map(Matrix3::norm).reduce(|| 0.0, f64::max);
    let nb_sum = chunked_sum(neighbours.len(), 0u64, |i| neighbours[i] as u64);
    Diagnostics {
        step,
        time,
        dt,
        total_mass,
        momentum: (total_mass * v_cm).into(),
        angular_momentum: angular.into(),
        kinetic_energy: kinetic,
        density_min,
        density_max,
        deviatoric_stress_max: stress_max,
        neighbours_min: neighbours.iter().copied().min().unwrap_or(0),
        neighbours_mean: nb_sum as f64 / neighbours.len().max(1) as f64,
        neighbours_max: neighbours.iter().copied().max().unwrap_or(0),
        next_dt_limit: StepLimit::default(),
    }
}

/// The first particle whose state is NaN or infinite, with the field's name.
pub fn first_non_finite(p: &Particles) -> Option<(usize, &'static str)> {
    (0..p.len()).into_par_iter().find_first(|&i| !particle_finite(p, i)).map(|i| {
        let field = if !p.position[i].iter().all(|x| x.is_finite()) {
            "position"
        } else if !p.velocity[i].iter().all(|x| x.is_finite()) {
            "velocity"
        } else if !p.density[i].is_finite() {
            "density"
        } else if !p.deviatoric_stress[i].iter().all(|x| x.is_finite()) {
            "deviatoric_stress"
        } else {
            "pressure"
        };
        (i, field)
    })
}

fn particle_finite(p: &Particles, i: usize) -> bool {
    p.position[i].iter().all(|x| x.is_finite())
        && p.velocity[i].iter().all(|x| x.is_finite())
        && p.density[i].is_finite()
        && p.pressure[i].is_finite()
        && p.deviatoric_stress[i].iter().all(|x| x.is_finite())
}
