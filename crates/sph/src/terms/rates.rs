//! The two passes over neighbour pairs that evaluate every term's rate.
//!
//! The *gradient pass* gives the corrected velocity gradient and with it the density and
//! stress rates; the *force pass* gives the acceleration (stress divergence plus artificial
//! viscosity). They are separate because the leapfrog integrator evaluates them at
//! different points of a step (rates of the position-like variables ρ, S at mid-step, the
//! acceleration at the end), which keeps undamped elastic waves from growing.
//!
//! Each particle gathers over its own neighbours (no scatter, no atomics), so the result is
//! bit-identical for any number of threads, and the pair terms of i and j are exact
//! negatives of each other.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::pairs::SupportPairs;
use super::{artificial_viscosity, continuity, momentum, stress_rate, velocity_gradient};
use crate::kernel::{KernelScale, SmoothingKernel};
use crate::neighbours::NeighbourList;
use crate::numerics::ArtificialViscosity;

/// What the pair loops need besides the state.
#[derive(Clone, Debug)]
pub struct TermsConfig {
    /// Smoothing length h [m], the same for all particles.
    pub smoothing_length: f64,
    /// Correct the velocity gradient with C = B⁻¹ (exact for linear velocity fields).
    pub correction_tensor: bool,
    /// Use the corrected kernel gradients in the momentum equation too (the energy-
    /// consistent adjoint of the corrected velocity gradient) instead of the study's form.
    pub corrected_momentum: bool,
    /// Parameters of the viscous pair pressure Π_ij.
    pub artificial_viscosity: ArtificialViscosity,
    /// How pairs of particles of different bodies interact (`numerics.body_interface`).
    pub interface: InterfaceRule,
}

/// The pair rule between bodies, resolved to numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InterfaceRule {
    /// Always (one continuum).
    Continuum,
    /// While ½(p_i + p_j) ≥ −`tension_limit` [Pa].
    Pressure {
        /// Largest mean tension the contact carries [Pa] (0: pressed contacts only).
        tension_limit: f64,
    },
    /// Always when both particles are merged, otherwise while ½(p_i + p_j) ≥ 0; the
    /// gradient pass measures the other body's share of the kernel weight for the flag.
    Merging,
    /// While ½(p_i + p_j) ≥ 0, and then without friction: the pair sees only the normal
    /// part of the relative velocity (no shear across the contact) and exchanges only the
    /// normal traction (a central force).
    Frictionless,
}

impl TermsConfig {
    /// Whether the pair (i, j) takes part in the sums. Same bodies always do; different
    /// bodies by the interface rule, on the state both passes read (the rule is symmetric
    /// in i and j, so the pair terms stay exact negatives and momentum is conserved).
    #[inline(always)]
    fn pair_interacts(&self, state: &StageInput<'_>, i: usize, j: usize) -> bool {
        // Same-body pairs are nearly all of them: the test that decides them stays in the
        // loop, the interface rule does not (it kept the whole rule out of line).
        state.body[i] == state.body[j] || self.contact_pair_interacts(state, i, j)
    }

    /// The interface rule for a pair of different bodies.
    #[inline(never)]
    fn contact_pair_interacts(&self, state: &StageInput<'_>, i: usize, j: usize) -> bool {
        let pressed = |limit: f64| 0.5 * (state.pressure[i] + state.pressure[j]) >= -limit;
        match self.interface {
            InterfaceRule::Continuum => true,
            InterfaceRule::Pressure { tension_limit } => pressed(tension_limit),
            InterfaceRule::Merging => (state.merged[i] && state.merged[j]) || pressed(0.0),
            InterfaceRule::Frictionless => pressed(0.0),
        }
    }

    /// Whether an interacting pair of different bodies slides without friction.
    #[inline(always)]
    fn frictionless(&self, state: &StageInput<'_>, i: usize, j: usize) -> bool {
        matches!(self.interface, InterfaceRule::Frictionless) && state.body[i] != state.body[j]
    }
}

/// The state at which rates are evaluated.
pub struct StageInput<'a> {
    /// Positions x [m].
    pub position: &'a [Vector3<f64>],
    /// Velocities v [m/s].
    pub velocity: &'a [Vector3<f64>],
    /// Masses m [kg].
    pub mass: &'a [f64],
    /// Densities ρ [kg/m³].
    pub density: &'a [f64],
    /// Deviatoric stresses S [Pa].
    pub deviatoric_stress: &'a [Matrix3<f64>],
    /// Pressures p [Pa] from the equation of state at this state.
    pub pressure: &'a [f64],
    /// Sound speeds c [m/s] (viscosity and its switch).
    pub sound_speed: &'a [f64],
    /// Shear moduli μ [Pa] (the stress rate).
    pub shear_modulus: &'a [f64],
    /// See [`crate::Particles::merged`].
    pub merged: &'a [bool],
    /// Body index of each particle (the interface rule).
    pub body: &'a [u32],
}

/// Time derivatives and by-products for one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct ParticleRates {
    /// dv/dt [m/s²]: stress divergence plus artificial viscosity.
    pub acceleration: Vector3<f64>,
    /// dρ/dt [kg/(m³ s)] from the continuity equation.
    pub density_rate: f64,
    /// dS/dt [Pa/s], the Jaumann rate of Hooke's law.
    pub stress_rate: Matrix3<f64>,
    /// L^{αβ} = ∂v^α/∂x^β (corrected when the correction tensor is on).
    pub velocity_gradient: Matrix3<f64>,
    /// Largest |μ_ij| of the viscous pairs [m/s] (enters the viscous signal speed).
    pub max_viscous_mu: f64,
    /// The correction tensor C used in the velocity gradient (identity when off).
    pub correction: Matrix3<f64>,
    /// Neighbours inside the kernel support 2h.
    pub neighbours: u32,
    /// Whether a neighbour inside 2h belongs to another body.
    pub touches_other_body: bool,
    /// Σ_other V_j W_ij / Σ_j V_j W_ij (i itself included) over the support: the SPH
    /// estimate of the volume fraction of other bodies' material at i (measured only for
    /// the merging interface, else 0).
    pub other_body_fraction: f64,
    /// The part of `acceleration` due to particles of other bodies (stress and viscosity):
    /// m_i times it, summed over a body, is the force the interface exerts on that body.
    pub interface_acceleration: Vector3<f64>,
}

/// Velocity gradient, density rate, stress rate, neighbour count and contact flag, for
/// every particle of `out` or (individual time steps) only the `active` ones.
pub fn gradient_pass<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut [ParticleRates],
    active: Option<&[u32]>,
) {
    let volume: Vec<f64> = state.mass.par_iter().zip(state.density).map(|(m, rho)| m / rho).collect();
    let pass = GradientPass { sums: PairSums::new(kernel, config, state, neighbours), volume };
    for_particles(out, active, |pairs, i, rates| pass.particle(pairs, i, rates));
}

/// What both pair passes read, shared by the threads.
struct PairSums<'a, K> {
    kernel: &'a K,
    config: &'a TermsConfig,
    state: &'a StageInput<'a>,
    neighbours: &'a NeighbourList,
    scale: KernelScale,
    support2: f64,
}

impl<'a, K: SmoothingKernel> PairSums<'a, K> {
    fn new(kernel: &'a K, config: &'a TermsConfig, state: &'a StageInput<'a>, neighbours: &'a NeighbourList) -> Self {
        let h = config.smoothing_length;
        let (scale, support2) = (kernel.scale(h), (kernel.support() * h).powi(2));
        PairSums { kernel, config, state, neighbours, scale, support2 }
    }

    /// The pairs of particle `i` inside the support, at the state's positions.
    fn gather(&self, pairs: &mut SupportPairs, i: usize) {
        let state = self.state;
        pairs.gather(
            self.kernel,
            &self.scale,
            self.support2,
            &state.position[i],
            state.position,
            self.neighbours.of(i),
        );
    }
}

/// The gradient pass: the pair sums and each neighbour's volume m/ρ.
struct GradientPass<'a, K> {
    sums: PairSums<'a, K>,
    volume: Vec<f64>,
}

impl<K: SmoothingKernel> GradientPass<'_, K> {
    fn particle(&self, pairs: &mut SupportPairs, i: usize, rates: &mut ParticleRates) {
        let (kernel, config, state, volume) = (self.sums.kernel, self.sums.config, self.sums.state, &self.volume);
        let h = config.smoothing_length;
        let measure_mixing = config.interface == InterfaceRule::Merging;
        let vi = state.velocity[i];
        self.sums.gather(pairs, i);
        // B is symmetric (∇W ∥ x_ij): accumulate its upper triangle only.
        let (mut bxx, mut bxy, mut bxz, mut byy, mut byz, mut bzz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut g = Matrix3::zeros();
        let mut count = 0u32;
        let mut touches = false;
        let (mut w_other, mut w_all) = (0.0, volume[i] * kernel.value(0.0, h));
        for k in 0..pairs.len() {
            let j = pairs.j[k] as usize;
            let other = state.body[j] != state.body[i];
            touches |= other;
            if measure_mixing {
                let w = volume[j] * kernel.value(pairs.r[k], h);
                w_all += w;
                if other {
                    w_other += w;
                }
            }
            if !config.pair_interacts(state, i, j) {
                continue;
            }
            count += 1;
            let x_ij = pairs.offset(k);
            // V_j (v_j − v_i) ⊗ ∇W and V_j (x_j − x_i) ⊗ ∇W with ∇W = f x_ij.
            let u = (volume[j] * pairs.f[k]) * x_ij;
            let mut v_ij = vi - state.velocity[j];
            if config.frictionless(state, i, j) {
                v_ij = x_ij * (v_ij.dot(&x_ij) / pairs.r2[k]);
            }
            g -= v_ij * u.transpose();
            bxx -= x_ij.x * u.x;
            bxy -= x_ij.x * u.y;
            bxz -= x_ij.x * u.z;
            byy -= x_ij.y * u.y;
            byz -= x_ij.y * u.z;
            bzz -= x_ij.z * u.z;
        }
        let b = Matrix3::new(bxx, bxy, bxz, bxy, byy, byz, bxz, byz, bzz);
        let c = if config.correction_tensor { velocity_gradient::correction_tensor(&b) } else { Matrix3::identity() };
        let grad_v = g * c;
        rates.correction = c;
        rates.velocity_gradient = grad_v;
        rates.density_rate = continuity::density_rate(state.density[i], &grad_v);
        rates.stress_rate =
            stress_rate::jaumann_stress_rate(&grad_v, &state.deviatoric_stress[i], state.shear_modulus[i]);
        rates.neighbours = count;
        rates.touches_other_body = touches;
        rates.other_body_fraction = if measure_mixing { w_other / w_all } else { 0.0 };
    }
}

/// Acceleration from the symmetric momentum equation with artificial viscosity, for every
/// particle of `out` or (individual time steps) only the `active` ones.
pub fn force_pass<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut [ParticleRates],
    active: Option<&[u32]>,
) {
    let corrected = config.corrected_momentum;
    // Per particle: σ/ρ² (study form) or σ Cᵀ (corrected form, divided by ρ_i ρ_j per pair).
    let sigma: Vec<Matrix3<f64>> = (0..state.position.len())
        .into_par_iter()
        .map(|i| {
            if corrected {
                momentum::stress(state.pressure[i], &state.deviatoric_stress[i]) * out[i].correction.transpose()
            } else {
                momentum::stress_over_density_squared(state.pressure[i], &state.deviatoric_stress[i], state.density[i])
            }
        })
        .collect();
    let pass = ForcePass { sums: PairSums::new(kernel, config, state, neighbours), sigma };
    for_particles(out, active, |pairs, i, rates| pass.particle(pairs, i, rates));
}

/// The force pass: the pair sums and each particle's stress term.
struct ForcePass<'a, K> {
    sums: PairSums<'a, K>,
    sigma: Vec<Matrix3<f64>>,
}

impl<K: SmoothingKernel> ForcePass<'_, K> {
    fn particle(&self, pairs: &mut SupportPairs, i: usize, rates: &mut ParticleRates) {
        let (config, state, sigma) = (self.sums.config, self.sums.state, &self.sigma);
        let h = config.smoothing_length;
        let corrected = config.corrected_momentum;
        let vi = state.velocity[i];
        let (rho_i, c_i) = (state.density[i], state.sound_speed[i]);
        self.sums.gather(pairs, i);
        let mut acc = Vector3::zeros();
        let mut interface = Vector3::zeros();
        let mut max_mu: f64 = 0.0;
        for k in 0..pairs.len() {
            let j = pairs.j[k] as usize;
            if !config.pair_interacts(state, i, j) {
                continue;
            }
            let x_ij = pairs.offset(k);
            let grad_w = pairs.f[k] * x_ij;
            let (pi, mu) = artificial_viscosity::viscous_pressure(
                &config.artificial_viscosity,
                h,
                &x_ij,
                &(vi - state.velocity[j]),
                pairs.r2[k],
                pairs.r[k],
                0.5 * (c_i + state.sound_speed[j]),
                0.5 * (rho_i + state.density[j]),
            );
            max_mu = max_mu.max(mu);
            let weight = if corrected { state.mass[j] / (rho_i * state.density[j]) } else { state.mass[j] };
            let a = if config.frictionless(state, i, j) {
                momentum::normal_pair_acceleration(weight, state.mass[j], &sigma[i], &sigma[j], pi, &x_ij, pairs.f[k])
            } else {
                momentum::pair_acceleration(weight, state.mass[j], &sigma[i], &sigma[j], pi, &grad_w)
            };
            acc += a;
            if state.body[j] != state.body[i] {
                interface += a;
            }
        }
        rates.acceleration = acc;
        rates.interface_acceleration = interface;
        rates.max_viscous_mu = max_mu;
    }
}

/// Run `particle` for every entry of `out`, or only for the `active` indices (computed in
/// parallel into copies, then written back: the active particles of a time bin sit
/// together in memory, so splitting the whole range would leave threads idle).
fn for_particles<F>(out: &mut [ParticleRates], active: Option<&[u32]>, particle: F)
where
    F: Fn(&mut SupportPairs, usize, &mut ParticleRates) + Sync,
{
    match active {
        None => out.par_iter_mut().enumerate().for_each_init(SupportPairs::default, |pairs, (i, rates)| {
            particle(pairs, i, rates);
        }),
        Some(active) => {
            let shared: &[ParticleRates] = out;
            let updated: Vec<ParticleRates> = active
                .par_iter()
                .map_init(SupportPairs::default, |pairs, &i| {
                    let mut rates = shared[i as usize];
                    particle(pairs, i as usize, &mut rates);
                    rates
                })
                .collect();
            for (&i, rates) in active.iter().zip(updated) {
                out[i as usize] = rates;
            }
        }
    }
}

/// Both passes at one state.
pub fn evaluate_rates<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut Vec<ParticleRates>,
) {
    out.clear();
    out.resize(state.position.len(), ParticleRates::default());
    gradient_pass(kernel, config, state, neighbours, out, None);
    force_pass(kernel, config, state, neighbours, out, None);
}
