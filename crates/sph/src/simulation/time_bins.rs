//! What individual (block) time steps would save, measured on the running state. A
//! diagnostic for deciding whether to build them: the integrator does not use it.
//!
//! Particle i's own stable step dt_i ([`Simulation::particle_time_step`]) puts it in the
//! power-of-two bin k_i = ⌊log₂(dt_i / dt_min)⌋, dt_min being the global step, with
//! dt_min · 2^k ≤ `numerics.dt_max`. A neighbour limiter (Saitoh & Makino 2009) then keeps
//! every particle within `limiter_levels` bins of its neighbours, so that a fast signal
//! cannot reach a particle that sleeps through it. With bins, particle i takes part in the
//! pair passes once per 2^k_i global steps: the pair work per unit of simulated time is
//! Σ_i 2^−k_i, against N with the global step.

use rayon::prelude::*;

use super::Simulation;

/// The bins of the current state.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeBins {
    /// The global step dt_min [s] (the smallest particle step, capped at `dt_max`).
    pub global_step: f64,
    /// Particles per bin after the limiter; bin k steps with dt_min · 2^k.
    pub counts: Vec<u64>,
    /// Σ_i 2^−k_i / N without the neighbour limiter.
    pub work_unlimited: f64,
    /// Σ_i 2^−k_i / N with it: the pair work of block steps relative to the global step.
    pub work: f64,
}

/// Bins above this are not resolved (2^20 global steps).
const MAX_LEVEL: u32 = 20;

impl Simulation {
    /// The power-of-two time bins the particles would take now, with a neighbour limiter of
    /// `limiter_levels` bins. With mirror symmetry only the simulated half is binned and
    /// its ghost neighbours are not seen by the limiter.
    pub fn time_bins(&self, limiter_levels: u32) -> TimeBins {
        let n = self.particles.len();
        let own: Vec<f64> = (0..n).into_par_iter().map(|i| self.particle_time_step(i).0).collect();
        let global_step = own.iter().copied().fold(self.numerics.dt_max, f64::min);
        let top = ((self.numerics.dt_max / global_step).log2().floor().max(0.0) as u32).min(MAX_LEVEL);
        let mut level: Vec<u32> =
            own.iter().map(|&dt| ((dt / global_step).log2().floor().max(0.0) as u32).min(top)).collect();
        let work_unlimited = work_of(&level);
        // Lowering a bin can lower its neighbours' limit in turn: repeat to the fixed point
        // (each sweep only lowers levels, so it ends within `top` sweeps).
        loop {
            let next: Vec<u32> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let lowest =
                        self.neighbours.of(i).iter().filter(|&&j| (j as usize) < n).map(|&j| level[j as usize]);
                    lowest.map(|k| k + limiter_levels).fold(level[i], u32::min)
                })
                .collect();
            if next == level {
                break;
            }
            level = next;
        }
        let mut counts = vec![0u64; top as usize + 1];
        for &k in &level {
            counts[k as usize] += 1;
        }
        TimeBins { global_step, counts, work_unlimited, work: work_of(&level) }
    }
}

fn work_of(level: &[u32]) -> f64 {
    if level.is_empty() {
        return 1.0;
    }
    level.iter().map(|&k| 0.5f64.powi(k as i32)).sum::<f64>() / level.len() as f64
}

#[cfg(test)]
mod tests {
    use super::work_of;

    /// Half the particles two bins up: they cost a quarter each, so the work is 5/8.
    #[test]
    fn work_counts_each_bin_by_its_step() {
        assert_eq!(work_of(&[0, 0, 2, 2]), 0.625);
        assert_eq!(work_of(&[0; 7]), 1.0);
    }
}
