//! The force pass: the acceleration from the symmetric momentum equation with artificial
//! viscosity (`momentum`, `artificial_viscosity`), its part from other bodies, and the
//! largest |μ_ij| for the viscous time step.
//!
//! Over all particles each pair is evaluated once (`pair_parts`): its term is
//! antisymmetric (σ_i/ρ_i² + σ_j/ρ_j², Π_ij and |μ_ij| are symmetric in i and j, ∇W_ij =
//! f x_ij is odd), so one evaluation gives both particles their part, written so that it
//! rounds exactly as each particle's own evaluation would. For a subset of particles
//! (individual time steps) each one gathers all its pairs; both give the same bits.

use rayon::prelude::*;

use super::lanes::{groups, lanes, Geometry, Lane, PairGroup, LANES};
use super::momentum;
use super::pair_parts::{pair_once, PairParts, Part, Totals, NOT_A_PAIR};
use super::rates::{for_particles, InterfaceRule, PairSums, ParticleRates, StageInput, TermsConfig};
use crate::kernel::SmoothingKernel;
use crate::neighbours::NeighbourList;

/// Acceleration from the symmetric momentum equation with artificial viscosity, for every
/// particle of `out` or (individual time steps) only the `active` ones. `parts` is scratch
/// for the pair parts, kept between calls so its memory is not reallocated each pass.
pub fn force_pass<K: SmoothingKernel>(
    kernel: &K,
    config: &TermsConfig,
    state: &StageInput<'_>,
    neighbours: &NeighbourList,
    out: &mut [ParticleRates],
    active: Option<&[u32]>,
    parts: &mut PairParts,
) {
    let corrected = config.corrected_momentum;
    // Per particle: σ/ρ² (study form) or σ Cᵀ (corrected form, divided by ρ_i ρ_j per pair),
    // beside what else a neighbour gives the sums, in one record.
    let neighbour: Vec<Neighbour> = (0..state.position.len())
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
    let pass = ForcePass { sums: PairSums::new(kernel, config, state, neighbours), neighbour };
    let frictionless = config.interface == InterfaceRule::Frictionless;
    match (corrected, frictionless) {
        (false, false) => pass.run::<false, false>(out, active, parts),
        (false, true) => pass.run::<false, true>(out, active, parts),
        (true, false) => pass.run::<true, false>(out, active, parts),
        (true, true) => pass.run::<true, true>(out, active, parts),
    }
}

/// Row-major entries of a 3 × 3 matrix: all, the upper triangle, and for each entry the
/// one of the upper triangle that equals it in a symmetric matrix.
const ALL: [usize; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];
const UPPER: [usize; 6] = [0, 1, 2, 4, 5, 8];
const SYMMETRIC: [usize; 9] = [0, 1, 2, 1, 4, 5, 2, 5, 8];

/// `LANES` pairs of the force sums.
#[derive(Clone, Copy, Default)]
pub(super) struct ForceGroup {
    geometry: Geometry,
    /// v_ij = v_i − v_j.
    vx: Lane,
    vy: Lane,
    vz: Lane,
    /// Sound speed, density and mass of j.
    sound_speed: Lane,
    density: Lane,
    mass: Lane,
    /// σ_j/ρ_j² (or σ_j C_jᵀ), row-major.
    sigma: [Lane; 9],
}

impl PairGroup for ForceGroup {
    #[inline(always)]
    fn geometry(&mut self) -> &mut Geometry {
        &mut self.geometry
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
    /// `CORRECTED`: the corrected momentum form (weight m_j/(ρ_i ρ_j)); `FRICTIONLESS`:
    /// pairs across the interface exchange only the normal traction.
    fn run<const CORRECTED: bool, const FRICTIONLESS: bool>(
        &self,
        out: &mut [ParticleRates],
        active: Option<&[u32]>,
        parts: &mut PairParts,
    ) {
        let list = self.sums.neighbours;
        if active.is_some() {
            for_particles(out, active, |buffer: &mut Vec<ForceGroup>, i, rates| {
                let n = self.gather::<CORRECTED>(buffer, i, list.of(i));
                let (particle, mut totals) = (self.particle(i), Totals::default());
                for group in &buffer[..groups(n)] {
                    let terms = group_terms::<CORRECTED, FRICTIONLESS>(self.sums.config, &particle, group);
                    totals.add(&terms.on_i, &group.geometry.other, &terms.abs_mu);
                }
                totals.write(rates);
            });
            return;
        }
        let body = self.sums.state.body;
        pair_once(list, body, out, parts, |buffer, i, first, second| {
            self.evaluate_upper::<CORRECTED, FRICTIONLESS>(buffer, i, first, second);
        });
    }

    /// The pairs of `i` with `list` (a part of its row) inside the support, with the
    /// neighbours' records, into `buffer`; gives their number.
    #[inline(always)]
    fn gather<const CORRECTED: bool>(&self, buffer: &mut Vec<ForceGroup>, i: usize, list: &[u32]) -> usize {
        let neighbour = &self.neighbour;
        let vi = neighbour[i].velocity;
        let (n, _) = self.sums.gather(buffer, i, list, |g, l, j| {
            let nb = &neighbour[j];
            (g.vx[l], g.vy[l], g.vz[l]) = (vi[0] - nb.velocity[0], vi[1] - nb.velocity[1], vi[2] - nb.velocity[2]);
            (g.sound_speed[l], g.density[l], g.mass[l]) = (nb.sound_speed, nb.density, nb.mass);
            // σ/ρ² is symmetric: its upper triangle is enough (σ Cᵀ is not).
            for a in if CORRECTED { &ALL[..] } else { &UPPER[..] } {
                g.sigma[*a][l] = nb.sigma[*a];
            }
        });
        n
    }

    /// Evaluate the pairs of row `i`'s upper entries (j > i) once, into the parts of both
    /// particles, `first` (i's) and `second` (j's), by place among the upper entries.
    fn evaluate_upper<const CORRECTED: bool, const FRICTIONLESS: bool>(
        &self,
        buffer: &mut Vec<ForceGroup>,
        i: usize,
        first: &mut [Part],
        second: &mut [Part],
    ) {
        let list = self.sums.neighbours;
        for part in first.iter_mut().chain(second.iter_mut()) {
            part[3] = NOT_A_PAIR;
        }
        let n = self.gather::<CORRECTED>(buffer, i, &list.indices[list.upper(i).0]);
        let particle = self.particle(i);
        for (k, group) in buffer[..groups(n)].iter().enumerate() {
            let terms = group_terms::<CORRECTED, FRICTIONLESS>(self.sums.config, &particle, group);
            let (a, b) = (&terms.on_i, &terms.on_j);
            for l in 0..LANES.min(n - k * LANES) {
                let at = group.geometry.at[l] as usize;
                first[at] = [a[0][l], a[1][l], a[2][l], terms.abs_mu[l]];
                second[at] = [b[0][l], b[1][l], b[2][l], terms.abs_mu[l]];
            }
        }
    }

    /// What the sums need of particle i.
    #[inline(always)]
    fn particle(&self, i: usize) -> Particle {
        let me = &self.neighbour[i];
        Particle {
            h: self.sums.config.smoothing_length,
            sound_speed: me.sound_speed,
            density: me.density,
            mass: me.mass,
            sigma: me.sigma,
        }
    }
}

/// What the sums need of particle i.
struct Particle {
    h: f64,
    sound_speed: f64,
    density: f64,
    mass: f64,
    sigma: [f64; 9],
}

/// The pair terms of one group: the acceleration of i from each j, of each j from i, and
/// |μ_ij| of the viscous pairs. Every quantity is a whole [`Lane`] and every condition a
/// select, so there is no branch (pairs that do not interact and the padding have f = 0:
/// no ∇W, no force, and no μ). j's part is i's with j's weight and ∇W_ji = −∇W_ij, written
/// so that it rounds exactly as j's own evaluation would.
#[inline(always)]
fn group_terms<const CORRECTED: bool, const FRICTIONLESS: bool>(
    config: &TermsConfig,
    i: &Particle,
    group: &ForceGroup,
) -> GroupTerms {
    let av = &config.artificial_viscosity;
    let (enabled, switch, alpha, beta) = (av.enabled, av.sirono_switch, av.alpha, av.beta);
    let h = i.h;
    let softening = 0.01 * h * h;
    let g = &group.geometry;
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
    // w (σ_i/ρ_i² + σ_j/ρ_j²) ∇W − m_j Π_ij ∇W with ∇W = f x_ij, w = m_j (`momentum`).
    let f = lanes(|l| g.f[l] * g.interacts[l]);
    let grad = [lanes(|l| f[l] * g.x[l]), lanes(|l| f[l] * g.y[l]), lanes(|l| f[l] * g.z[l])];
    let s: [Lane; 9] = std::array::from_fn(|a| {
        let a = if CORRECTED { a } else { SYMMETRIC[a] };
        lanes(|l| i.sigma[a] + group.sigma[a][l])
    });
    // The weights of i's part (m_j) and of j's (m_i); zero where the pair does not
    // interact: the padding's density may be 0.
    let interacting = |w: Lane| lanes(|l| if g.interacts[l] != 0.0 { w[l] } else { 0.0 });
    let w_i =
        interacting(lanes(|l| if CORRECTED { group.mass[l] / (i.density * group.density[l]) } else { group.mass[l] }));
    let w_j = interacting(lanes(|l| if CORRECTED { i.mass / (i.density * group.density[l]) } else { i.mass }));
    let (mpi_i, mpi_j) = (lanes(|l| group.mass[l] * pi[l]), lanes(|l| i.mass * pi[l]));
    // (σ_i + σ_j)·∇W, row by row.
    let stress_term: [Lane; 3] = std::array::from_fn(|d| {
        lanes(|l| s[3 * d][l] * grad[0][l] + s[3 * d + 1][l] * grad[1][l] + s[3 * d + 2][l] * grad[2][l])
    });
    let mut on_i: [Lane; 3] = std::array::from_fn(|d| lanes(|l| w_i[l] * stress_term[d][l] - mpi_i[l] * grad[d][l]));
    let mut on_j: [Lane; 3] = std::array::from_fn(|d| lanes(|l| mpi_j[l] * grad[d][l] - w_j[l] * stress_term[d][l]));
    if FRICTIONLESS {
        // Across the contact: the normal traction n̂ᵀ(σ_i + σ_j)n̂ only, a central force
        // (`momentum::normal_pair_acceleration`).
        let sx = |d: usize, l: usize| s[3 * d][l] * x[0][l] + s[3 * d + 1][l] * x[1][l] + s[3 * d + 2][l] * x[2][l];
        let traction = lanes(|l| (x[0][l] * sx(0, l) + x[1][l] * sx(1, l) + x[2][l] * sx(2, l)) / g.r2[l]);
        let central_i = lanes(|l| f[l] * (w_i[l] * traction[l] - group.mass[l] * pi[l]));
        let central_j = lanes(|l| f[l] * (w_j[l] * traction[l] - i.mass * pi[l]));
        for d in 0..3 {
            on_i[d] = lanes(|l| if g.other[l] != 0.0 { central_i[l] * x[d][l] } else { on_i[d][l] });
            on_j[d] = lanes(|l| if g.other[l] != 0.0 { -(central_j[l] * x[d][l]) } else { on_j[d][l] });
        }
    }
    GroupTerms { on_i, on_j, abs_mu }
}

/// See [`group_terms`].
struct GroupTerms {
    on_i: [Lane; 3],
    on_j: [Lane; 3],
    abs_mu: Lane,
}
