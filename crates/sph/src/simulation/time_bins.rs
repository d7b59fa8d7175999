//! Power-of-two time bins: what individual (block) time steps save, and the bins the
//! block-step integrator takes.
//!
//! Particle i's own stable step dt_i ([`Simulation::particle_time_step`]) puts it in the
//! power-of-two bin k_i = ⌊log₂(dt_i / dt_min)⌋, dt_min being the global step, with
//! dt_min · 2^k ≤ `numerics.dt_max`. A neighbour limiter (Saitoh & Makino 2009) then keeps
//! every particle within `limiter_levels` bins of its neighbours, so that a fast signal
//! cannot reach a particle that sleeps through it; with `pair_signal` no particle sits
//! above the wave bin (the Courant limit's) of any neighbour. With bins, particle i takes
//! part in the pair passes once per 2^k_i global steps: the pair work per unit of simulated
//! time is Σ_i 2^−k_i, against N with the global step. The same bins drive the block-step
//! integrator (`block_steps.rs`) when `numerics.time_bins` is on.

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
    /// `limiter_levels` bins. With mirror symmetry only the simulated part is binned and
    /// its ghost neighbours are not seen by the limiter (the pair signal sees them, through
    /// their real particles).
    pub fn time_bins(&self, limiter_levels: u32) -> TimeBins {
        let levels = self.bin_levels(MAX_LEVEL, limiter_levels);
        let top = levels.top;
        let mut counts = vec![0u64; top as usize + 1];
        for &k in &levels.limited {
            counts[k as usize] += 1;
        }
        TimeBins {
            global_step: levels.global_step,
            counts,
            work_unlimited: work_of(&levels.own),
            work: work_of(&levels.limited),
        }
    }

    /// Every particle's bin at the committed state, at most `highest` (and never a step
    /// above `numerics.dt_max`), before and after the neighbour limiter (and, with
    /// `time_bins.pair_signal`, the neighbours' wave bins).
    pub(super) fn bin_levels(&self, highest: u32, limiter_levels: u32) -> BinLevels {
        let n = self.particles.len();
        let own_step: Vec<f64> = (0..n).into_par_iter().map(|i| self.particle_time_step(i).0).collect();
        let global_step = own_step.iter().copied().fold(self.numerics.dt_max, f64::min);
        let top = ((self.numerics.dt_max / global_step).log2().floor().max(0.0) as u32).min(highest);
        let own: Vec<u32> = own_step.iter().map(|&dt| level_of(dt, global_step).min(top)).collect();
        let (wave, signalled) = if self.numerics.time_bins.pair_signal {
            let wave: Vec<u32> =
                (0..n).into_par_iter().map(|i| level_of(self.courant_time_step(i), global_step).min(top)).collect();
            let signalled = self.cap_at_neighbours_wave(&own, &wave);
            (wave, signalled)
        } else {
            (Vec::new(), own.clone())
        };
        let limited = self.limit_by_neighbours(signalled, limiter_levels);
        BinLevels { global_step, top, own, wave, limited }
    }

    /// Each particle's bin lowered to the wave bin (the Courant limit's) of every
    /// neighbour: a pair exchanges signals at the faster of its two wave speeds.
    fn cap_at_neighbours_wave(&self, own: &[u32], wave: &[u32]) -> Vec<u32> {
        (0..own.len()).into_par_iter().map(|i| own[i].min(self.lowest_neighbour_wave(i, wave))).collect()
    }

    /// The lowest wave bin among particle `i`'s neighbours; a mirror ghost has its real
    /// particle's (the same state), so the signal crosses the mirror plane too.
    pub(super) fn lowest_neighbour_wave(&self, i: usize, wave: &[u32]) -> u32 {
        let n = self.particles.len();
        let real = |k: usize| match &self.mirror {
            Some(ghosts) => ghosts.real_of(k, n),
            None => k,
        };
        self.neighbours.of(i).iter().map(|&k| wave[real(k as usize)]).fold(u32::MAX, u32::min)
    }

    /// Lower bins until no particle is more than `limiter_levels` above a neighbour: the
    /// fixed point, level_i = min over j of (own level_j + limiter · hops from j to i).
    /// Found level by level from the lowest, like a shortest-path search: a particle at
    /// level k caps its neighbours at k + limiter, and only the few particles more than
    /// `limiter_levels` below the highest bin have anything to cap, so this costs a
    /// neighbour walk of those few instead of sweeps over every list. Sequential, so the
    /// order (and the result) does not depend on threads.
    pub(super) fn limit_by_neighbours(&self, mut level: Vec<u32>, limiter_levels: u32) -> Vec<u32> {
        let n = level.len();
        let top = level.iter().copied().max().unwrap_or(0);
        let mut bucket: Vec<Vec<u32>> = vec![Vec::new(); top as usize + 1];
        for (i, &k) in level.iter().enumerate() {
            if k + limiter_levels < top {
                bucket[k as usize].push(i as u32);
            }
        }
        for k in 0..=top {
            let cap = k + limiter_levels;
            if cap >= top {
                break;
            }
            let mut at = 0;
            while at < bucket[k as usize].len() {
                let i = bucket[k as usize][at] as usize;
                at += 1;
                if level[i] != k {
                    continue; // lowered further since it was queued here
                }
                for &j in self.neighbours.of(i) {
                    let j = j as usize;
                    if j < n && level[j] > cap {
                        level[j] = cap;
                        if cap + limiter_levels < top {
                            bucket[cap as usize].push(j as u32);
                        }
                    }
                }
            }
        }
        level
    }
}

/// The bin of a particle whose own stable step is `step`: ⌊log₂(step / global_step)⌋, at
/// least 0.
pub(super) fn level_of(step: f64, global_step: f64) -> u32 {
    (step / global_step).log2().floor().max(0.0) as u32
}

/// The bins of [`Simulation::bin_levels`].
pub(super) struct BinLevels {
    /// The global step dt_min [s]: bin k steps with dt_min · 2^k.
    pub global_step: f64,
    /// The highest bin allowed.
    pub top: u32,
    /// Each particle's bin from its own limits.
    pub own: Vec<u32>,
    /// Each particle's bin from its Courant limit alone (only with `pair_signal`).
    pub wave: Vec<u32>,
    /// After the neighbour limiter.
    pub limited: Vec<u32>,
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
    use crate::{builders, Simulation};

    /// The oblique 20 m/s collision whose contact spreads the bins, run to 0.05 s after
    /// contact; `check` sees it every 20 steps.
    fn every_20_steps(mut check: impl FnMut(&mut Simulation)) {
        let scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.4, 0.05);
        let mut sim = Simulation::new(&scenario).unwrap();
        while !sim.is_finished() {
            sim.step().unwrap();
            if sim.step_count().is_multiple_of(20) {
                check(&mut sim);
            }
        }
    }

    /// The level-by-level limiter reaches the fixed point of the plain rule "lower every
    /// bin to a neighbour's plus the limit, until nothing changes", on a collision whose
    /// contact has spread the bins.
    #[test]
    fn limiter_reaches_the_fixed_point() {
        let mut compared = 0;
        every_20_steps(|sim| {
            for limiter in [1, 2] {
                let levels = sim.bin_levels(20, limiter);
                let mut naive = levels.own.clone();
                loop {
                    let next: Vec<u32> = (0..naive.len())
                        .map(|i| {
                            let n = naive.len();
                            sim.neighbours
                                .of(i)
                                .iter()
                                .filter(|&&j| (j as usize) < n)
                                .fold(naive[i], |k, &j| k.min(naive[j as usize] + limiter))
                        })
                        .collect();
                    if next == naive {
                        break;
                    }
                    naive = next;
                }
                assert_eq!(levels.limited, naive, "limiter {limiter} at step {}", sim.step_count());
                compared += usize::from(levels.limited != levels.own);
            }
        });
        assert!(compared > 0, "the limiter never had anything to lower: the test proves nothing");
    }

    /// With `pair_signal` no particle sits above the wave bin of any neighbour, the
    /// limiter still holds, and the global step is the same: the rule only lowers bins.
    #[test]
    fn pair_signal_caps_each_bin_at_its_neighbours_wave_bin() {
        let mut lowered = 0;
        every_20_steps(|sim| {
            sim.numerics.time_bins.pair_signal = false;
            let plain = sim.bin_levels(20, 1);
            sim.numerics.time_bins.pair_signal = true;
            let signalled = sim.bin_levels(20, 1);
            assert_eq!(signalled.global_step, plain.global_step);
            assert_eq!(signalled.own, plain.own);
            let n = plain.own.len();
            for i in 0..n {
                let neighbours = || sim.neighbours.of(i).iter().map(|&j| j as usize).filter(|&j| j < n);
                assert!(signalled.wave[i] >= plain.own[i], "the Courant limit is one of a particle's own limits");
                let fastest = neighbours().fold(plain.own[i], |k, j| k.min(signalled.wave[j]));
                assert!(signalled.limited[i] <= fastest, "particle {i} above a neighbour's wave bin");
                assert!(signalled.limited[i] <= plain.limited[i], "the rule only lowers bins");
                assert!(
                    neighbours().all(|j| signalled.limited[i] <= signalled.limited[j] + 1),
                    "limiter broken at {i}"
                );
            }
            lowered += signalled.limited.iter().zip(&plain.limited).filter(|(a, b)| a < b).count();
        });
        assert!(lowered > 0, "the pair signal never lowered a bin: the test proves nothing");
    }

    /// Half the particles two bins up: they cost a quarter each, so the work is 5/8.
    #[test]
    fn work_counts_each_bin_by_its_step() {
        assert_eq!(work_of(&[0, 0, 2, 2]), 0.625);
        assert_eq!(work_of(&[0; 7]), 1.0);
    }
}
