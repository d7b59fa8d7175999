//! The force pass: the acceleration from the symmetric momentum equation with artificial
//! viscosity (`momentum`, `artificial_viscosity`), its part from other bodies, and the
//! largest |μ_ij| for the viscous time step.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::lanes::{lane_total, transpose, Lane, LANES};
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
            Neighbour::new(
                [v.x, v.y, v.z],
                state.sound_speed[i],
                state.density[i],
                state.mass[i],
                std::array::from_fn(|a| sigma[(a / 3, a % 3)]),
            )
        })
        .collect();
    // The padding's record (`PairSums`' sentinel): no mass, no stress, density 1.
    neighbour.push(Neighbour::new([0.0; 3], 0.0, 1.0, 0.0, [0.0; 9]));
    let pass = ForcePass { sums: PairSums::new(kernel, config, state, neighbours), neighbour };
    let frictionless = config.interface == InterfaceRule::Frictionless;
    for_particles(out, active, |pairs: &mut Pairs, i, rates| match (corrected, frictionless) {
        (false, false) => pass.particle::<false, false>(pairs, i, rates),
        (false, true) => pass.particle::<false, true>(pairs, i, rates),
        (true, false) => pass.particle::<true, false>(pairs, i, rates),
        (true, true) => pass.particle::<true, true>(pairs, i, rates),
    });
}

/// For each row-major entry of a 3 × 3 matrix, the one of the upper triangle that equals it
/// in a symmetric matrix.
const SYMMETRIC: [usize; 9] = [0, 1, 2, 1, 4, 5, 2, 5, 8];

/// `LANES` neighbours' quantities, loaded from their records.
struct Group {
    /// v_ij = v_i − v_j.
    v: [Lane; 3],
    /// Sound speed, density and mass of j.
    sound_speed: Lane,
    density: Lane,
    mass: Lane,
    /// σ_j/ρ_j² (or σ_j C_jᵀ), row-major; σ/ρ² is symmetric, so only its upper triangle is
    /// loaded (σ Cᵀ is not; the lower entries stay zero otherwise).
    sigma: [Lane; 9],
}

impl Group {
    #[inline(always)]
    fn load<const CORRECTED: bool>(vi: &[Lane; 3], neighbour: &[Neighbour], j: &[u32]) -> Self {
        let nb: [&Neighbour; LANES] = std::array::from_fn(|l| &neighbour[j[l] as usize]);
        let [vx, vy, vz, sound_speed] = transpose(nb.map(|n| &n.0[0]));
        let [density, mass, s0, s1] = transpose(nb.map(|n| &n.0[1]));
        let [s2, s4, s5, s8] = transpose(nb.map(|n| &n.0[2]));
        let [s3, s6, s7] = if CORRECTED {
            let [s3, s6, s7, _] = transpose(nb.map(|n| &n.0[3]));
            [s3, s6, s7]
        } else {
            [Lane::ZERO; 3]
        };
        Group {
            v: [vi[0] - vx, vi[1] - vy, vi[2] - vz],
            sound_speed,
            density,
            mass,
            sigma: [s0, s1, s2, s3, s4, s5, s6, s7, s8],
        }
    }
}

/// What a neighbour gives the force sums, in one record of four vectors (two cache lines)
/// that transpose into lanes: (v, c), (ρ, m, σ_xx, σ_xy), (σ_xz, σ_yy, σ_yz, σ_zz) and the
/// lower triangle (σ_yx, σ_zx, σ_zy, –), read only for σ Cᵀ (σ/ρ² is symmetric).
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Neighbour([Lane; 4]);

impl Neighbour {
    /// The record of velocity `v`, sound speed `c`, density `rho`, mass `m` and `sigma`
    /// (σ/ρ² or σ Cᵀ, row-major); [`Group::load`] transposes it back.
    fn new(v: [f64; 3], c: f64, rho: f64, m: f64, sigma: [f64; 9]) -> Self {
        let s = sigma;
        Neighbour([
            Lane::new([v[0], v[1], v[2], c]),
            Lane::new([rho, m, s[0], s[1]]),
            Lane::new([s[2], s[4], s[5], s[8]]),
            Lane::new([s[3], s[6], s[7], 0.0]),
        ])
    }

    /// Velocity, sound speed, density and σ (row-major) back from the record.
    fn own(&self) -> ([f64; 3], f64, f64, [f64; 9]) {
        let [a, b, c, d] = self.0.map(Lane::to_array);
        ([a[0], a[1], a[2]], a[3], b[0], [b[2], b[3], c[0], d[0], c[1], c[2], d[1], d[2], c[3]])
    }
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
        let (velocity, sound_speed, density, sigma) = self.neighbour[i].own();
        let particle =
            Particle { index: i, h: self.sums.config.smoothing_length, velocity, sound_speed, density, sigma };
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
    let splat = Lane::splat;
    let vi = i.velocity.map(splat);
    let (ci, rhoi, sigma_i) = (splat(i.sound_speed), splat(i.density), i.sigma.map(splat));
    let mut acc = [Lane::ZERO; 3];
    let mut interface = [Lane::ZERO; 3];
    let mut max_mu = Lane::ZERO;
    for k in 0..pairs.groups() {
        let g = &sums.geometry(i.index, pairs, k);
        let group = Group::load::<CORRECTED>(&vi, neighbour, pairs.group(k));
        let x = [g.x, g.y, g.z];
        let interacts = g.interacts.simd_ne(Lane::ZERO);
        // Π_ij and μ_ij as in `artificial_viscosity::viscous_pressure`.
        let vx = group.v[0] * g.x + group.v[1] * g.y + group.v[2] * g.z;
        let mean_c = splat(0.5) * (ci + group.sound_speed);
        let mean_rho = splat(0.5) * (rhoi + group.density);
        let mu = splat(h) * vx / (g.r2 + splat(softening));
        let pi_if_damped = (splat(-alpha) * mean_c * mu + splat(beta) * mu * mu) / mean_rho;
        let approaching = interacts & vx.simd_lt(Lane::ZERO);
        let switched_off = if switch { (-vx).simd_le(mean_c * g.r) } else { Lane::ZERO };
        let damped = if enabled { approaching & !switched_off } else { Lane::ZERO };
        let pi = damped.select(pi_if_damped, Lane::ZERO);
        let abs_mu = damped.select(-mu, Lane::ZERO);
        max_mu = abs_mu.simd_gt(max_mu).select(abs_mu, max_mu);
        // w (σ_i/ρ_i² + σ_j/ρ_j²) ∇W − m_j Π_ij ∇W with ∇W = f x_ij, w = m_j (`momentum`).
        let f = g.f * g.interacts;
        let grad = [f * g.x, f * g.y, f * g.z];
        let s: [Lane; 9] = std::array::from_fn(|a| {
            let a = if CORRECTED { a } else { SYMMETRIC[a] };
            sigma_i[a] + group.sigma[a]
        });
        // Zero where the pair does not interact, so nothing of it reaches the sums.
        let w = if CORRECTED { group.mass / (rhoi * group.density) } else { group.mass };
        let w = interacts.select(w, Lane::ZERO);
        let mpi = group.mass * pi;
        let mut a: [Lane; 3] = std::array::from_fn(|d| {
            w * (s[3 * d] * grad[0] + s[3 * d + 1] * grad[1] + s[3 * d + 2] * grad[2]) - mpi * grad[d]
        });
        if FRICTIONLESS {
            // Across the contact: the normal traction n̂ᵀ(σ_i + σ_j)n̂ only, a central force
            // (`momentum::normal_pair_acceleration`).
            let sx = |d: usize| s[3 * d] * x[0] + s[3 * d + 1] * x[1] + s[3 * d + 2] * x[2];
            let traction = (x[0] * sx(0) + x[1] * sx(1) + x[2] * sx(2)) / g.r2;
            let central = f * (w * traction - group.mass * pi);
            let across = g.other.simd_ne(Lane::ZERO);
            for (d, a) in a.iter_mut().enumerate() {
                *a = across.select(central * x[d], *a);
            }
        }
        for d in 0..3 {
            acc[d] += a[d];
            interface[d] += a[d] * g.other;
        }
    }
    let max_mu = max_mu.to_array();
    ForceSums {
        acceleration: Vector3::from(acc.map(lane_total)),
        interface: Vector3::from(interface.map(lane_total)),
        max_viscous_mu: max_mu.iter().fold(0.0, |a, &b| if b > a { b } else { a }),
    }
}
