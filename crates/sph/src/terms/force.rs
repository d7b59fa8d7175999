//! The force pass: the acceleration from the symmetric momentum equation with artificial
//! viscosity (`momentum`, `artificial_viscosity`), its part from other bodies, and the
//! largest |μ_ij| for the viscous time step.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::lanes::{add, lane_total, lanes, Lane, LANES};
use super::momentum;
use super::rates::{for_particles, InterfaceRule, PairSums, Pairs, ParticleRates, StageInput, TermsConfig};
use crate::kernel::SmoothingKernel;
use crate::neighbours::NeighbourList;

/// Acceleration from the symmetric momentum equation with artificial viscosity, for every
/// particle of `out` or (individual time steps) only the `active` ones (ascending).
pub fn force_pass<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut [ParticleRates],
    active: Option<&[u32]>,
) {
    let corrected = config.corrected_momentum;
    // Per particle: σ/ρ² (study form) or σ Cᵀ (corrected form, divided by ρ_i ρ_j per pair),
    // beside what else a neighbour gives the sums, in one record.
    let mut neighbour: Vec<Neighbour> = (0..state.position.len())
        .into_par_iter()
        .map(|i| {
            let sigma = if corrected {
                momentum::stress(state.pressure[i], &state.deviatoric_stress[i]) * out[i].correction.transpose()
            } else {
                momentum::stress_over_density_squared(state.pressure[i], &state.deviatoric_stress[i], state.density[i])
            };
            let v = state.velocity[i];
            Neighbour {
                velocity: [v.x, v.y, v.z],
                sound_speed: state.sound_speed[i],
                density: state.density[i],
                mass: state.mass[i],
                sigma: std::array::from_fn(|a| sigma[(a / 3, a % 3)]),
            }
        })
        .collect();
    // The padding's record (`PairSums`' sentinel): no mass, no stress.
    neighbour.push(Neighbour { velocity: [0.0; 3], sound_speed: 0.0, density: 1.0, mass: 0.0, sigma: [0.0; 9] });
    let pass = ForcePass { sums: PairSums::new(kernel, config, state, neighbours), neighbour };
    let frictionless = config.interface == InterfaceRule::Frictionless;
    for_particles(out, active, |pairs: &mut Pairs, i, rates| match (corrected, frictionless) {
        (false, false) => pass.particle::<false, false>(pairs, i, rates),
        (false, true) => pass.particle::<false, true>(pairs, i, rates),
        (true, false) => pass.particle::<true, false>(pairs, i, rates),
        (true, true) => pass.particle::<true, true>(pairs, i, rates),
    });
}

/// Row-major entries of a 3 × 3 matrix: all, the upper triangle, and for each entry the
/// one of the upper triangle that equals it in a symmetric matrix.
const ALL: [usize; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];
const UPPER: [usize; 6] = [0, 1, 2, 4, 5, 8];
const SYMMETRIC: [usize; 9] = [0, 1, 2, 1, 4, 5, 2, 5, 8];

/// `LANES` neighbours' quantities, loaded from their records.
struct Group {
    /// v_ij = v_i − v_j.
    vx: Lane,
    vy: Lane,
    vz: Lane,
    /// Sound speed, density and mass of j.
    sound_speed: Lane,
    density: Lane,
    mass: Lane,
    /// σ_j/ρ_j² (or σ_j C_jᵀ), row-major; σ/ρ² is symmetric, so only its upper triangle is
    /// loaded (σ Cᵀ is not).
    sigma: [Lane; 9],
}

impl Group {
    #[inline(always)]
    fn load<const CORRECTED: bool>(vi: [f64; 3], neighbour: &[Neighbour], j: &[u32]) -> Self {
        let nb: [&Neighbour; LANES] = std::array::from_fn(|l| &neighbour[j[l] as usize]);
        let mut sigma = [[0.0; LANES]; 9];
        for a in if CORRECTED { &ALL[..] } else { &UPPER[..] } {
            sigma[*a] = lanes(|l| nb[l].sigma[*a]);
        }
        Group {
            vx: lanes(|l| vi[0] - nb[l].velocity[0]),
            vy: lanes(|l| vi[1] - nb[l].velocity[1]),
            vz: lanes(|l| vi[2] - nb[l].velocity[2]),
            sound_speed: lanes(|l| nb[l].sound_speed),
            density: lanes(|l| nb[l].density),
            mass: lanes(|l| nb[l].mass),
            sigma,
        }
    }
}

/// What a neighbour gives the force sums, in one record (two cache lines) instead of five
/// arrays: the pass reads it for every pair.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Neighbour {
    velocity: [f64; 3],
    sound_speed: f64,
    density: f64,
    mass: f64,
    /// σ/ρ² (or σ Cᵀ), row-major.
    sigma: [f64; 9],
}

/// The pass's shared inputs: the pair sums and each particle's [`Neighbour`] record.
struct ForcePass<'a, K> {
    sums: PairSums<'a, K>,
    neighbour: Vec<Neighbour>,
}

impl<K: SmoothingKernel> ForcePass<'_, K> {
    /// One particle; `CORRECTED`: the corrected momentum form (weight m_j/(ρ_i ρ_j));
    /// `FRICTIONLESS`: pairs across the interface exchange only the normal traction.
    fn particle<const CORRECTED: bool, const FRICTIONLESS: bool>(
        &self,
        pairs: &mut Pairs,
        i: usize,
        rates: &mut ParticleRates,
    ) {
        self.sums.collect(pairs, i);
        let me = &self.neighbour[i];
        let particle = Particle {
            index: i,
            h: self.sums.config.smoothing_length,
            velocity: me.velocity,
            sound_speed: me.sound_speed,
            density: me.density,
            sigma: me.sigma,
        };
        let sums = sum::<CORRECTED, FRICTIONLESS, K>(&self.sums, &self.neighbour, &particle, pairs);
        rates.acceleration = sums.acceleration;
        rates.interface_acceleration = sums.interface;
        rates.max_viscous_mu = sums.max_viscous_mu;
    }
}

/// What the sums need of particle i.
struct Particle {
    index: usize,
    h: f64,
    velocity: [f64; 3],
    sound_speed: f64,
    density: f64,
    sigma: [f64; 9],
}

/// Σ_j of the acceleration, its part from other bodies, and max |μ_ij|.
struct ForceSums {
    acceleration: Vector3<f64>,
    interface: Vector3<f64>,
    max_viscous_mu: f64,
}

/// The sums over the groups, every quantity a whole [`Lane`] and every condition a select,
/// so the loop has no branch (pairs that do not interact and the padding have f = 0: no
/// ∇W, no force, and no μ).
fn sum<const CORRECTED: bool, const FRICTIONLESS: bool, K: SmoothingKernel>(
    sums: &PairSums<'_, K>,
    neighbour: &[Neighbour],
    i: &Particle,
    pairs: &Pairs,
) -> ForceSums {
    let config = sums.config;
    let av = &config.artificial_viscosity;
    let (enabled, switch, alpha, beta) = (av.enabled, av.sirono_switch, av.alpha, av.beta);
    let h = i.h;
    let softening = 0.01 * h * h;
    let mut acc = [[0.0; LANES]; 3];
    let mut interface = [[0.0; LANES]; 3];
    let mut max_mu = [0.0f64; LANES];
    for k in 0..pairs.groups() {
        let g = &sums.geometry(i.index, pairs, k);
        let group = Group::load::<CORRECTED>(i.velocity, neighbour, pairs.group(k));
        let x = [g.x, g.y, g.z];
        // Π_ij and μ_ij as in `artificial_viscosity::viscous_pressure`.
        let vx = lanes(|l| group.vx[l] * g.x[l] + group.vy[l] * g.y[l] + group.vz[l] * g.z[l]);
        let mean_c = lanes(|l| 0.5 * (i.sound_speed + group.sound_speed[l]));
        let mean_rho = lanes(|l| 0.5 * (i.density + group.density[l]));
        let mu = lanes(|l| h * vx[l] / (g.r2[l] + softening));
        let pi_if_damped = lanes(|l| (-alpha * mean_c[l] * mu[l] + beta * mu[l] * mu[l]) / mean_rho[l]);
        let damped: [bool; LANES] = std::array::from_fn(|l| {
            enabled & (g.interacts[l] != 0.0) & (vx[l] < 0.0) & !(switch & (-vx[l] <= mean_c[l] * g.r[l]))
        });
        let pi = lanes(|l| if damped[l] { pi_if_damped[l] } else { 0.0 });
        let abs_mu = lanes(|l| if damped[l] { -mu[l] } else { 0.0 });
        max_mu = lanes(|l| if abs_mu[l] > max_mu[l] { abs_mu[l] } else { max_mu[l] });
        // w (σ_i/ρ_i² + σ_j/ρ_j²) ∇W − m_j Π_ij ∇W with ∇W = f x_ij, w = m_j (`momentum`).
        let f = lanes(|l| g.f[l] * g.interacts[l]);
        let grad = [lanes(|l| f[l] * g.x[l]), lanes(|l| f[l] * g.y[l]), lanes(|l| f[l] * g.z[l])];
        let s: [Lane; 9] = std::array::from_fn(|a| {
            let a = if CORRECTED { a } else { SYMMETRIC[a] };
            lanes(|l| i.sigma[a] + group.sigma[a][l])
        });
        // Zero where the pair does not interact, so nothing of it reaches the sums.
        let w = lanes(|l| {
            let w = if CORRECTED { group.mass[l] / (i.density * group.density[l]) } else { group.mass[l] };
            if g.interacts[l] != 0.0 {
                w
            } else {
                0.0
            }
        });
        let mpi = lanes(|l| group.mass[l] * pi[l]);
        let mut a = [[0.0; LANES]; 3];
        for (d, a) in a.iter_mut().enumerate() {
            *a = lanes(|l| {
                w[l] * (s[3 * d][l] * grad[0][l] + s[3 * d + 1][l] * grad[1][l] + s[3 * d + 2][l] * grad[2][l])
                    - mpi[l] * grad[d][l]
            });
        }
        if FRICTIONLESS {
            // Across the contact: the normal traction n̂ᵀ(σ_i + σ_j)n̂ only, a central force
            // (`momentum::normal_pair_acceleration`).
            let sx = |d: usize, l: usize| s[3 * d][l] * x[0][l] + s[3 * d + 1][l] * x[1][l] + s[3 * d + 2][l] * x[2][l];
            let traction = lanes(|l| (x[0][l] * sx(0, l) + x[1][l] * sx(1, l) + x[2][l] * sx(2, l)) / g.r2[l]);
            let central = lanes(|l| f[l] * (w[l] * traction[l] - group.mass[l] * pi[l]));
            for (d, a) in a.iter_mut().enumerate() {
                *a = lanes(|l| if g.other[l] != 0.0 { central[l] * x[d][l] } else { a[l] });
            }
        }
        for d in 0..3 {
            add(&mut acc[d], &a[d]);
            add(&mut interface[d], &lanes(|l| a[d][l] * g.other[l]));
        }
    }
    ForceSums {
        acceleration: Vector3::new(lane_total(&acc[0]), lane_total(&acc[1]), lane_total(&acc[2])),
        interface: Vector3::new(lane_total(&interface[0]), lane_total(&interface[1]), lane_total(&interface[2])),
        max_viscous_mu: max_mu.iter().fold(0.0, |a, &b| if b > a { b } else { a }),
    }
}
