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

use super::force::force_pass;
use super::gradient::gradient_pass;
use super::lanes::{groups, ones_where, transpose, Geometry, Lane, LANES};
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
    pub(super) fn pair_interacts(&self, state: &StageInput<'_>, i: usize, j: usize) -> bool {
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

/// What both pair passes read, shared by the threads.
pub(super) struct PairSums<'a, K> {
    pub kernel: &'a K,
    pub config: &'a TermsConfig,
    pub state: &'a StageInput<'a>,
    neighbours: &'a NeighbourList,
    scale: KernelScale,
    support2: f64,
    /// (x, y, z, body) of every particle in one record (one vector), and after them the
    /// padding's record far away: the passes read it for every neighbour of the Verlet list.
    located: Vec<Lane>,
}

/// Where the padding after a particle's last pair lies: so far away that its r² is far
/// beyond the support (f = 0: no ∇W, no force, no μ) and still finite.
const FAR: f64 = 1e100;

/// One particle's pairs inside the support, a pass's scratch (one per thread).
#[derive(Default)]
pub(super) struct Pairs {
    /// Neighbour index of each pair in list order, padded to whole groups with the sentinel.
    j: Vec<u32>,
    /// 1 where a pair of different bodies interacts by the interface rule, else 0; read only
    /// for pairs of different bodies (so it is written only when the particle has one).
    rule: Vec<f64>,
    /// Number of pairs (before the padding).
    pub count: usize,
    /// Whether one of them belongs to another body.
    pub crosses: bool,
}

impl Pairs {
    /// The neighbour indices of group `g`.
    #[inline(always)]
    pub fn group(&self, g: usize) -> &[u32] {
        &self.j[g * LANES..(g + 1) * LANES]
    }

    /// Groups of `LANES` pairs, the last one padded.
    pub fn groups(&self) -> usize {
        groups(self.count)
    }
}

impl<'a, K: SmoothingKernel> PairSums<'a, K> {
    pub fn new(
        kernel: &'a K,
        config: &'a TermsConfig,
        state: &'a StageInput<'a>,
        neighbours: &'a NeighbourList,
    ) -> Self {
        let h = config.smoothing_length;
        let (scale, support2) = (kernel.scale(h), (kernel.support() * h).powi(2));
        let mut located: Vec<Lane> = (state.position, state.body)
            .into_par_iter()
            .map(|(x, &b)| Lane::new([x.x, x.y, x.z, f64::from(b)]))
            .collect();
        located.push(Lane::new([FAR, FAR, FAR, -1.0]));
        PairSums { kernel, config, state, neighbours, scale, support2, located }
    }

    /// The pairs of particle `i` inside the support (0 < r² < support²), in list order,
    /// into `pairs`, with the interface rule where a pair crosses to another body.
    ///
    /// Every neighbour of the Verlet list is written, and only those inside the support
    /// advance the slot (no branch on the skin's misses, which the predictor cannot guess).
    #[inline(always)]
    pub fn collect(&self, pairs: &mut Pairs, i: usize) {
        let list = self.neighbours.of(i);
        // One slot more than the list (a miss after the last pair is written there), and
        // whole groups.
        let slots = groups(list.len() + 1) * LANES;
        if pairs.j.len() < slots {
            pairs.j.resize(slots, 0);
            pairs.rule.resize(slots, 0.0);
        }
        let here = self.located[i].to_array();
        let mut m = 0;
        let mut crosses = false;
        // Four entries at a time as lanes (r² as in the scalar loop below), the rest one by one.
        let entries = list.chunks_exact(LANES);
        let rest = entries.remainder();
        let (hx, hy, hz, hb) = (Lane::splat(here[0]), Lane::splat(here[1]), Lane::splat(here[2]), Lane::splat(here[3]));
        let support2 = Lane::splat(self.support2);
        for j in entries {
            let [x, y, z, body] = transpose(std::array::from_fn(|l| &self.located[j[l] as usize]));
            let (x, y, z) = (hx - x, hy - y, hz - z);
            let r2 = x * x + y * y + z * z;
            let inside = r2.simd_lt(support2) & r2.simd_ne(Lane::ZERO);
            crosses |= (inside & body.simd_ne(hb)).any();
            let inside = inside.to_bitmask();
            for (l, &j) in j.iter().enumerate() {
                pairs.j[m] = j;
                m += ((inside >> l) & 1) as usize;
            }
        }
        for &j in rest {
            let there = self.located[j as usize].as_array();
            let (x, y, z) = (here[0] - there[0], here[1] - there[1], here[2] - there[2]);
            let r2 = x * x + y * y + z * z;
            let inside = r2 < self.support2 && r2 != 0.0;
            pairs.j[m] = j;
            crosses |= inside & (there[3] != here[3]);
            m += usize::from(inside);
        }
        let sentinel = (self.located.len() - 1) as u32;
        for slot in &mut pairs.j[m..groups(m) * LANES] {
            *slot = sentinel;
        }
        if crosses {
            for k in 0..m {
                let j = pairs.j[k] as usize;
                let same = self.located[j].as_array()[3] == here[3];
                pairs.rule[k] = if same || self.config.pair_interacts(self.state, i, j) { 1.0 } else { 0.0 };
            }
        }
        (pairs.count, pairs.crosses) = (m, crosses);
    }

    /// The geometry of group `g` of particle `i`'s `pairs`.
    #[inline(always)]
    pub fn geometry(&self, i: usize, pairs: &Pairs, g: usize) -> Geometry {
        let here = self.located[i].to_array();
        let j = pairs.group(g);
        let [xj, yj, zj, body] = transpose(std::array::from_fn(|l| &self.located[j[l] as usize]));
        let (x, y, z) = (Lane::splat(here[0]) - xj, Lane::splat(here[1]) - yj, Lane::splat(here[2]) - zj);
        let r2 = x * x + y * y + z * z;
        let (r, f) = self.kernel.derivative_over_r_lanes(r2, &self.scale);
        // The pairs collected lie inside the support, the padding beyond it.
        let inside = r2.simd_lt(Lane::splat(self.support2));
        let other = ones_where(inside & body.simd_ne(Lane::splat(here[3])));
        let rule = Lane::new(pairs.rule[g * LANES..(g + 1) * LANES].try_into().expect("a whole group"));
        let interacts = ones_where(inside & (other.simd_eq(Lane::ZERO) | rule.simd_ne(Lane::ZERO)));
        Geometry { x, y, z, r2, r, f, other, interacts }
    }
}

/// Run `particle` for every entry of `out`, or only for the `active` indices (ascending,
/// each once). The active list itself is split between the threads (a time bin's
/// particles sit together in memory, so splitting the whole range would leave threads
/// idle), and its entries are written in place as disjoint borrows of `out` (copying
/// ~300 bytes a particle out and back on one thread cost more than small bins' pairs).
/// `S` is the pass's scratch, one per thread.
pub(super) fn for_particles<S, F>(out: &mut [ParticleRates], active: Option<&[u32]>, particle: F)
where
    S: Default + Send,
    F: Fn(&mut S, usize, &mut ParticleRates) + Sync,
{
    match active {
        None => out.par_iter_mut().enumerate().for_each_init(S::default, |scratch, (i, rates)| {
            particle(scratch, i, rates);
        }),
        Some(active) => {
            entries(out, active).into_par_iter().zip(active).for_each_init(S::default, |scratch, (rates, &i)| {
                particle(scratch, i as usize, rates);
            })
        }
    }
}

/// The entries `which` (ascending, each once) of `out`, as disjoint mutable borrows.
fn entries<'a>(mut out: &'a mut [ParticleRates], which: &[u32]) -> Vec<&'a mut ParticleRates> {
    let mut refs = Vec::with_capacity(which.len());
    let mut next = 0; // index in the original slice of out[0]
    for &i in which {
        let skip = (i as usize).checked_sub(next).expect("active particles ascending, each once");
        let (entry, rest) = std::mem::take(&mut out)[skip..].split_first_mut().expect("active particle in range");
        refs.push(entry);
        out = rest;
        next = i as usize + 1;
    }
    refs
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
