//! The gradient pass: the (corrected) velocity gradient L = Σ_j V_j (v_j − v_i) ⊗ ∇W C and
//! with it the density and stress rates, the neighbour count and the contact flag.

use nalgebra::Matrix3;
use rayon::prelude::*;

use super::lanes::{add, groups, lane_total, lanes, Geometry, Lane, PairGroup, LANES};
use super::rates::{for_particles, InterfaceRule, PairSums, ParticleRates, StageInput, TermsConfig};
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
    let neighbour: Vec<Neighbour> = (state.velocity, state.mass, state.density)
        .into_par_iter()
        .map(|(v, m, rho)| Neighbour { velocity: [v.x, v.y, v.z], volume: m / rho })
        .collect();
    let pass = GradientPass { sums: PairSums::new(kernel, config, state, neighbours), neighbour };
    let frictionless = config.interface == InterfaceRule::Frictionless;
    for_particles(out, active, |groups: &mut Vec<GradientGroup>, i, rates| {
        if frictionless {
            pass.particle::<true>(groups, i, rates)
        } else {
            pass.particle::<false>(groups, i, rates)
        }
    });
}

/// `LANES` pairs of the gradient sums.
#[derive(Clone, Copy, Default)]
pub(super) struct GradientGroup {
    geometry: Geometry,
    /// V_j = m_j/ρ_j.
    volume: Lane,
    /// v_ij = v_i − v_j.
    vx: Lane,
    vy: Lane,
    vz: Lane,
}

impl PairGroup for GradientGroup {
    #[inline(always)]
    fn geometry(&mut self) -> &mut Geometry {
        &mut self.geometry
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
    fn particle<const FRICTIONLESS: bool>(&self, buffer: &mut Vec<GradientGroup>, i: usize, rates: &mut ParticleRates) {
        let (kernel, config, state, neighbour) = (self.sums.kernel, self.sums.config, self.sums.state, &self.neighbour);
        let h = config.smoothing_length;
        let vi = neighbour[i].velocity;
        let (n, touches) = self.sums.gather(buffer, i, |g, l, j| {
            let nb = &neighbour[j];
            (g.vx[l], g.vy[l], g.vz[l]) = (vi[0] - nb.velocity[0], vi[1] - nb.velocity[1], vi[2] - nb.velocity[2]);
            g.volume[l] = nb.volume;
        });
        let buffer = &buffer[..groups(n)];
        let sums = sum::<FRICTIONLESS>(buffer);
        let c =
            if config.correction_tensor { velocity_gradient::correction_tensor(&sums.b) } else { Matrix3::identity() };
        let grad_v = sums.velocity_gradient * c;
        rates.correction = c;
        rates.velocity_gradient = grad_v;
        rates.density_rate = continuity::density_rate(state.density[i], &grad_v);
        rates.stress_rate =
            stress_rate::jaumann_stress_rate(&grad_v, &state.deviatoric_stress[i], state.shear_modulus[i]);
        rates.neighbours = sums.count;
        rates.touches_other_body = touches;
        rates.other_body_fraction = if config.interface == InterfaceRule::Merging {
            other_body_fraction(kernel, h, neighbour[i].volume, buffer)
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
fn sum<const FRICTIONLESS: bool>(buffer: &[GradientGroup]) -> GradientSums {
    // gs[3a + b] = −Σ v_ij^a u^b and bs = −Σ x_ij ⊗ u (symmetric: upper triangle only).
    let mut gs = [[0.0; LANES]; 9];
    let mut bs = [[0.0; LANES]; 6];
    let mut count = [0.0; LANES];
    for group in buffer {
        let g = &group.geometry;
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
fn other_body_fraction<K: SmoothingKernel>(kernel: &K, h: f64, volume_i: f64, buffer: &[GradientGroup]) -> f64 {
    let (mut w_other, mut w_all) = (0.0, volume_i * kernel.value(0.0, h));
    for group in buffer {
        for l in 0..LANES {
            let w = group.volume[l] * kernel.value(group.geometry.r[l], h);
            w_all += w;
            w_other += w * group.geometry.other[l];
        }
    }
    w_other / w_all
}
