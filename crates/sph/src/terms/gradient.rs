//! The gradient pass: the (corrected) velocity gradient L = Σ_j V_j (v_j − v_i) ⊗ ∇W C and
//! with it the density and stress rates, the neighbour count and the contact flag.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::lanes::{lane_total, transpose, Lane};
use super::rates::{for_particles, InterfaceRule, PairSums, Pairs, ParticleRates, StageInput, TermsConfig};
use super::{continuity, stress_rate, velocity_gradient};
use crate::kernel::SmoothingKernel;
use crate::neighbours::NeighbourList;

/// Velocity gradient, density rate, stress rate, neighbour count and contact flag, for
/// every particle of `out` or (individual time steps) only the `active` ones (ascending).
pub fn gradient_pass<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut [ParticleRates],
    active: Option<&[u32]>,
) {
    let mut neighbour: Vec<Lane> =
        (state.velocity, state.mass, state.density).into_par_iter().map(|(v, m, rho)| record(v, m / rho)).collect();
    // The padding's record (`PairSums`' sentinel): no volume.
    neighbour.push(Lane::ZERO);
    let pass = GradientPass { sums: PairSums::new(kernel, config, state, neighbours), neighbour };
    let frictionless = config.interface == InterfaceRule::Frictionless;
    for_particles(out, active, |pairs: &mut Pairs, i, rates| {
        if frictionless {
            pass.particle::<true>(pairs, i, rates)
        } else {
            pass.particle::<false>(pairs, i, rates)
        }
    });
}

/// `LANES` neighbours' quantities, loaded from their records.
struct Group {
    /// V_j = m_j/ρ_j.
    volume: Lane,
    /// v_ij = v_i − v_j.
    v: [Lane; 3],
}

impl Group {
    #[inline(always)]
    fn load(vi: &[Lane; 3], neighbour: &[Lane], j: &[u32]) -> Self {
        let [vx, vy, vz, volume] = transpose(std::array::from_fn(|l| &neighbour[j[l] as usize]));
        Group { volume, v: [vi[0] - vx, vi[1] - vy, vi[2] - vz] }
    }
}

/// What a neighbour gives the gradient sums, in one record (one vector): velocity and
/// volume m/ρ.
fn record(v: &Vector3<f64>, volume: f64) -> Lane {
    Lane::new([v.x, v.y, v.z, volume])
}

/// The pass's shared inputs: the pair sums and each particle's [`record`].
struct GradientPass<'a, K> {
    sums: PairSums<'a, K>,
    neighbour: Vec<Lane>,
}

impl<K: SmoothingKernel> GradientPass<'_, K> {
    /// One particle; `FRICTIONLESS`: pairs across the interface see only the normal part
    /// of the relative velocity.
    fn particle<const FRICTIONLESS: bool>(&self, pairs: &mut Pairs, i: usize, rates: &mut ParticleRates) {
        let (config, state) = (self.sums.config, self.sums.state);
        self.sums.collect(pairs, i);
        let sums = sum::<FRICTIONLESS, K>(&self.sums, &self.neighbour, i, pairs);
        let c =
            if config.correction_tensor { velocity_gradient::correction_tensor(&sums.b) } else { Matrix3::identity() };
        let grad_v = sums.velocity_gradient * c;
        rates.correction = c;
        rates.velocity_gradient = grad_v;
        rates.density_rate = continuity::density_rate(state.density[i], &grad_v);
        rates.stress_rate =
            stress_rate::jaumann_stress_rate(&grad_v, &state.deviatoric_stress[i], state.shear_modulus[i]);
        rates.neighbours = sums.count;
        rates.touches_other_body = pairs.crosses;
        rates.other_body_fraction = if config.interface == InterfaceRule::Merging {
            other_body_fraction(&self.sums, &self.neighbour, i, pairs)
        } else {
            0.0
        };
    }
}

/// Σ_j V_j (v_j − v_i) ⊗ ∇W, B = Σ_j V_j (x_j − x_i) ⊗ ∇W, and the interacting pairs.
struct GradientSums {
    velocity_gradient: Matrix3<f64>,
    b: Matrix3<f64>,
    count: u32,
}

/// The sums over the groups, lane by lane (∇W = f x_ij; pairs that do not interact and
/// the padding have weight 0 and add nothing).
fn sum<const FRICTIONLESS: bool, K: SmoothingKernel>(
    sums: &PairSums<'_, K>,
    neighbour: &[Lane],
    i: usize,
    pairs: &Pairs,
) -> GradientSums {
    let vi = neighbour[i].to_array().map(Lane::splat);
    let vi = [vi[0], vi[1], vi[2]];
    // gs[3a + b] = −Σ v_ij^a u^b and bs = −Σ x_ij ⊗ u (symmetric: upper triangle only).
    let mut gs = [Lane::ZERO; 9];
    let mut bs = [Lane::ZERO; 6];
    let mut count = Lane::ZERO;
    for k in 0..pairs.groups() {
        let g = &sums.geometry(i, pairs, k);
        let Group { volume, mut v } = Group::load(&vi, neighbour, pairs.group(k));
        let x = [g.x, g.y, g.z];
        let weight = (volume * g.f) * g.interacts;
        let u = x.map(|x| weight * x);
        if FRICTIONLESS {
            // Across the contact only the normal part: v_ij → x_ij (v_ij·x_ij)/r².
            let normal = (v[0] * x[0] + v[1] * x[1] + v[2] * x[2]) / g.r2;
            let across = g.other.simd_ne(Lane::ZERO);
            for (d, v) in v.iter_mut().enumerate() {
                *v = across.select(x[d] * normal, *v);
            }
        }
        for a in 0..3 {
            for b in 0..3 {
                gs[3 * a + b] -= v[a] * u[b];
            }
        }
        for (k, (a, b)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)].into_iter().enumerate() {
            bs[k] -= x[a] * u[b];
        }
        count += g.interacts;
    }
    let g = Matrix3::from_fn(|a, b| lane_total(gs[3 * a + b]));
    let [bxx, bxy, bxz, byy, byz, bzz] = bs.map(lane_total);
    GradientSums {
        velocity_gradient: g,
        b: Matrix3::new(bxx, bxy, bxz, bxy, byy, byz, bxz, byz, bzz),
        count: lane_total(count) as u32,
    }
}

/// Σ_other V_j W_ij / Σ_j V_j W_ij over the support, i itself included (every pair inside
/// the support counts, interacting or not; the padding lies outside it, W = 0).
fn other_body_fraction<K: SmoothingKernel>(sums: &PairSums<'_, K>, neighbour: &[Lane], i: usize, pairs: &Pairs) -> f64 {
    let h = sums.config.smoothing_length;
    let volume = |j: usize| neighbour[j].as_array()[3];
    let (mut w_other, mut w_all) = (0.0, volume(i) * sums.kernel.value(0.0, h));
    for k in 0..pairs.groups() {
        let g = sums.geometry(i, pairs, k);
        let (r, other) = (g.r.to_array(), g.other.to_array());
        for (l, &j) in pairs.group(k).iter().enumerate() {
            let w = volume(j as usize) * sums.kernel.value(r[l], h);
            w_all += w;
            w_other += w * other[l];
        }
    }
    w_other / w_all
}
