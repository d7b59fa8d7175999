//! The gradient pass: the (corrected) velocity gradient L = Σ_j V_j (v_j − v_i) ⊗ ∇W C and
//! with it the density and stress rates, the neighbour count and the contact flag.

use nalgebra::Matrix3;
use rayon::prelude::*;

use super::lanes::{add, lane_total, lanes, Lane, LANES};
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
    let mut neighbour: Vec<Neighbour> = (state.velocity, state.mass, state.density)
        .into_par_iter()
        .map(|(v, m, rho)| Neighbour { velocity: [v.x, v.y, v.z], volume: m / rho })
        .collect();
    // The padding's record (`PairSums`' sentinel): no volume.
    neighbour.push(Neighbour { velocity: [0.0; 3], volume: 0.0 });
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
    vx: Lane,
    vy: Lane,
    vz: Lane,
}

impl Group {
    #[inline(always)]
    fn load(vi: [f64; 3], neighbour: &[Neighbour], j: &[u32]) -> Self {
        let nb: [&Neighbour; LANES] = std::array::from_fn(|l| &neighbour[j[l] as usize]);
        Group {
            volume: lanes(|l| nb[l].volume),
            vx: lanes(|l| vi[0] - nb[l].velocity[0]),
            vy: lanes(|l| vi[1] - nb[l].velocity[1]),
            vz: lanes(|l| vi[2] - nb[l].velocity[2]),
        }
    }
}

/// What a neighbour gives the gradient sums, in one record: velocity and volume m/ρ.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
struct Neighbour {
    velocity: [f64; 3],
    volume: f64,
}

/// The pass's shared inputs: the pair sums and each particle's [`Neighbour`] record.
struct GradientPass<'a, K> {
    sums: PairSums<'a, K>,
    neighbour: Vec<Neighbour>,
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
    neighbour: &[Neighbour],
    i: usize,
    pairs: &Pairs,
) -> GradientSums {
    let vi = neighbour[i].velocity;
    // gs[3a + b] = −Σ v_ij^a u^b and bs = −Σ x_ij ⊗ u (symmetric: upper triangle only).
    let mut gs = [[0.0; LANES]; 9];
    let mut bs = [[0.0; LANES]; 6];
    let mut count = [0.0; LANES];
    for k in 0..pairs.groups() {
        let g = &sums.geometry(i, pairs, k);
        let group = Group::load(vi, neighbour, pairs.group(k));
        let weight = lanes(|l| (group.volume[l] * g.f[l]) * g.interacts[l]);
        let u = [lanes(|l| weight[l] * g.x[l]), lanes(|l| weight[l] * g.y[l]), lanes(|l| weight[l] * g.z[l])];
        let mut v = [group.vx, group.vy, group.vz];
        if FRICTIONLESS {
            // Across the contact only the normal part: v_ij → x_ij (v_ij·x_ij)/r².
            let normal = lanes(|l| (v[0][l] * g.x[l] + v[1][l] * g.y[l] + v[2][l] * g.z[l]) / g.r2[l]);
            let x = [g.x, g.y, g.z];
            for (d, v) in v.iter_mut().enumerate() {
                *v = lanes(|l| if g.other[l] != 0.0 { x[d][l] * normal[l] } else { v[l] });
            }
        }
        for a in 0..3 {
            for b in 0..3 {
                for l in 0..LANES {
                    gs[3 * a + b][l] -= v[a][l] * u[b][l];
                }
            }
        }
        let x = [g.x, g.y, g.z];
        for (k, (a, b)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)].into_iter().enumerate() {
            for l in 0..LANES {
                bs[k][l] -= x[a][l] * u[b][l];
            }
        }
        add(&mut count, &g.interacts);
    }
    let g = Matrix3::from_fn(|a, b| lane_total(&gs[3 * a + b]));
    let [bxx, bxy, bxz, byy, byz, bzz] = bs.map(|v| lane_total(&v));
    GradientSums {
        velocity_gradient: g,
        b: Matrix3::new(bxx, bxy, bxz, bxy, byy, byz, bxz, byz, bzz),
        count: lane_total(&count) as u32,
    }
}

/// Σ_other V_j W_ij / Σ_j V_j W_ij over the support, i itself included (every pair inside
/// the support counts, interacting or not; the padding lies outside it, W = 0).
fn other_body_fraction<K: SmoothingKernel>(
    sums: &PairSums<'_, K>,
    neighbour: &[Neighbour],
    i: usize,
    pairs: &Pairs,
) -> f64 {
    let h = sums.config.smoothing_length;
    let (mut w_other, mut w_all) = (0.0, neighbour[i].volume * sums.kernel.value(0.0, h));
    for k in 0..pairs.groups() {
        let g = sums.geometry(i, pairs, k);
        for (l, &j) in pairs.group(k).iter().enumerate() {
            let w = neighbour[j as usize].volume * sums.kernel.value(g.r[l], h);
            w_all += w;
            w_other += w * g.other[l];
        }
    }
    w_other / w_all
}
