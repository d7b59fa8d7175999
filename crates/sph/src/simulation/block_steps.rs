//! Individual (block) time steps: the leapfrog of `integrator.rs` with every particle on
//! its own power-of-two step (`numerics.time_bins`).
//!
//! A *cycle* starts with all particles synchronised. Each gets a bin k_i
//! ([`Simulation::bin_levels`]: its own limits, then the neighbour limiter) and steps with
//! Δ_i = dt_min · 2^k_i, the cycle lasting the longest of them. Time advances in half
//! global steps (the mid-step of bin 0 is half a step in), and at every one of them:
//! - all particles drift, x += ½dt_min · v (velocities change only at kicks, so this is
//!   the leapfrog's drift for everyone, and neighbour lists see current positions);
//! - particles at their own mid-step get the velocity-gradient pass and their ρ and S are
//!   advanced over their whole step, as the global leapfrog does at its mid-step;
//! - particles at their step's end get the force pass and their closing half kick, then
//!   open the next step (a bin may fall here, never rise: bins rise only at the next
//!   synchronisation, so outputs and samples always see a synchronised state).
//!
//! Neighbours that are not at an event of their own enter the sums with their state
//! *predicted* to the current time from their last rates (ρ and S, and from them p, c, μ by
//! the equation of state from ρ′₀ at the start of their step; v as the leapfrog predicts
//! it). Particles at an event use their committed state, exactly as the global
//! leapfrog does, so with every particle in bin 0 a cycle is one global leapfrog step.
//!
//! The cost: pair forces act on i and j at different times, so momentum is conserved only
//! to the accuracy of the prediction, not to round-off (the drift is measured in
//! docs/benchmarks.md). Results stay bit-identical for any number of threads.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::time_bins::level_of;
use super::Simulation;
use crate::material::Material;
use crate::particles::Particles;
use crate::symmetry;
use crate::terms::{force_pass, gradient_pass, plasticity, InterfaceRule, StageInput};

/// Where every particle stands in the current cycle. Times are counted in half global
/// steps ("ticks") from the cycle's start.
struct Cycle {
    /// ½ dt_min [s].
    tick: f64,
    /// Ticks in the cycle: 2^(top + 1).
    length: u64,
    /// Each particle's bin: its step is 2^(k + 1) ticks.
    level: Vec<u32>,
    /// Tick at which each particle's current step began.
    start: Vec<u64>,
    /// ρ, S and ρ′₀ at the start of each particle's current step (the prediction's
    /// origin: the committed ρ′₀ is already the step's end once its mid-step has passed,
    /// and a compacting particle's earlier ρ on that line would read as tension).
    start_density: Vec<f64>,
    start_stress: Vec<Matrix3<f64>>,
    start_reference_density: Vec<f64>,
    /// With `pair_signal`: each particle's wave bin (its Courant limit's) at the start
    /// of its current step.
    wave: Vec<u32>,
}

impl Cycle {
    fn step_ticks(&self, i: usize) -> u64 {
        2u64 << self.level[i]
    }

    /// Δ_i [s].
    fn step(&self, i: usize) -> f64 {
        self.tick * self.step_ticks(i) as f64
    }

    /// Time since the start of i's step at tick `now` [s].
    fn elapsed(&self, i: usize, now: u64) -> f64 {
        self.tick * (now - self.start[i]) as f64
    }

    fn at_mid_step(&self, i: usize, now: u64) -> bool {
        2 * (now - self.start[i]) == self.step_ticks(i)
    }

    fn at_end(&self, i: usize, now: u64) -> bool {
        now - self.start[i] == self.step_ticks(i)
    }
}

/// The state the pair passes read at one tick: committed for the particles at an event,
/// predicted for the rest.
struct Predicted {
    velocity: Vec<Vector3<f64>>,
    density: Vec<f64>,
    stress: Vec<Matrix3<f64>>,
    pressure: Vec<f64>,
    sound_speed: Vec<f64>,
    shear_modulus: Vec<f64>,
}

impl Predicted {
    /// What a pair pass reads: this state at the particles' current positions.
    fn input<'a>(&'a self, p: &'a Particles) -> StageInput<'a> {
        StageInput {
            position: &p.position,
            velocity: &self.velocity,
            mass: &p.mass,
            density: &self.density,
            deviatoric_stress: &self.stress,
            pressure: &self.pressure,
            sound_speed: &self.sound_speed,
            shear_modulus: &self.shear_modulus,
            merged: &p.merged,
            body: &p.body,
        }
    }
}

impl Simulation {
    /// One cycle from a synchronised state with the global step `dt_min` and the bins
    /// `level` (highest `top`); returns the time it covered [s]. Ends synchronised, with
    /// every particle's rates fresh.
    pub(super) fn block_cycle(&mut self, dt_min: f64, top: u32, level: Vec<u32>, wave: Vec<u32>) -> f64 {
        let started = Instant::now();
        let p = &self.particles;
        let mut cycle = Cycle {
            tick: 0.5 * dt_min,
            length: 2u64 << top,
            level,
            start: vec![0; p.len()],
            start_density: p.density.clone(),
            start_stress: p.deviatoric_stress.clone(),
            start_reference_density: p.reference_density.clone(),
            wave,
        };
        // What the pair passes read, kept over the cycle: each tick rewrites only the
        // entries its pass reads (copying the whole state every tick cost more than the few
        // active particles' pairs).
        let mut state = Predicted {
            velocity: p.velocity.clone(),
            density: p.density.clone(),
            stress: p.deviatoric_stress.clone(),
            pressure: p.pressure.clone(),
            sound_speed: p.sound_speed.clone(),
            shear_modulus: self.shear_modulus.clone(),
        };
        let all: Vec<u32> = (0..p.len() as u32).collect();
        self.open_steps(&cycle, &all);
        self.timings.integration += started.elapsed().as_secs_f64();
        for now in 1..=cycle.length {
            self.drift(cycle.tick);
            let mid: Vec<u32> =
                (0..self.particles.len() as u32).filter(|&i| cycle.at_mid_step(i as usize, now)).collect();
            if !mid.is_empty() {
                self.block_gradient_pass(&cycle, &mut state, now, &mid);
            }
            let end: Vec<u32> = (0..self.particles.len() as u32).filter(|&i| cycle.at_end(i as usize, now)).collect();
            if !end.is_empty() {
                self.block_force_pass(&cycle, &mut state, now, &end);
                if now < cycle.length {
                    self.next_steps(&mut cycle, now, &end);
                }
            }
        }
        dt_min * (1u64 << top) as f64
    }

    /// Opening half kick of the particles `which`: v += ½Δ a.
    fn open_steps(&mut self, cycle: &Cycle, which: &[u32]) {
        for &i in which {
            let i = i as usize;
            self.particles.velocity[i] += 0.5 * cycle.step(i) * self.rates[i].acceleration;
        }
    }

    /// Every particle moves on by one tick; the neighbour lists are rebuilt first when the
    /// skin would not cover the move (without re-sorting: the cycle indexes particles).
    fn drift(&mut self, tick: f64) {
        let moved = self.neighbours.max_displacement(&self.particles.position) + self.drift_bound(tick);
        if moved > self.skin_distance() / 2.0 {
            self.rebuild_neighbours(false);
        }
        let started = Instant::now();
        let p = &mut self.particles;
        p.position.par_iter_mut().zip(&p.velocity).for_each(|(x, v)| *x += tick * *v);
        self.timings.integration += started.elapsed().as_secs_f64();
    }

    /// Write into `state` the state at tick `now`: committed where `event[i]`, predicted
    /// from the start of the step and the latest rates elsewhere (for the gradient pass only
    /// what it reads of a neighbour: ρ, v and, for the interface rule, p). The gradient pass (`predict_velocity` off)
    /// reads the drift velocities: they are exactly how fast the particles move apart now,
    /// so ρ and S change as the configuration does (predicting them to the current time
    /// instead gave a larger momentum drift and head-on Q 3.9e-3 against 2.9e-3 at N =
    /// 4000). The force pass predicts them for the viscosity, as the leapfrog does.
    /// Only the particles the pass reads (the active ones and their neighbours) are
    /// predicted; the equation of state is the costly part, and most particles sleep.
    fn predict(&self, cycle: &Cycle, state: &mut Predicted, now: u64, active: &[u32], predict_velocity: bool) {
        let m = &self.material;
        let (convention, rule) = (self.numerics.j2_convention, self.numerics.plastic_return);
        let p = &self.particles;
        let event = mask(p.len(), active);
        let read = self.read_by(active, &event);
        let needs_pressure = !matches!(self.config.interface, InterfaceRule::Continuum);
        let (rates, shear_modulus) = (&self.rates, &self.shear_modulus);
        // Every entry read is rewritten from the committed state, then predicted where its
        // particle sleeps; entries not read keep an older tick's values and are not read.
        (
            &mut state.velocity,
            &mut state.density,
            &mut state.stress,
            &mut state.pressure,
            &mut state.sound_speed,
            &mut state.shear_modulus,
        )
            .into_par_iter()
            .enumerate()
            .filter(|(i, _)| read[*i])
            .for_each(|(i, (v, rho, s, pressure, c, mu))| {
                (*v, *rho, *s) = (p.velocity[i], p.density[i], p.deviatoric_stress[i]);
                (*pressure, *c, *mu) = (p.pressure[i], p.sound_speed[i], shear_modulus[i]);
                let r = &rates[i];
                let tau = cycle.elapsed(i, now);
                if predict_velocity {
                    // The leapfrog's velocity at the end of a step, v + ½Δ a, generalised
                    // to any time: the drift velocity is the velocity at mid-step.
                    *v += (tau - 0.5 * cycle.step(i)) * r.acceleration;
                }
                if event[i] {
                    return;
                }
                *rho = cycle.start_density[i] * (-tau * r.velocity_gradient.trace()).exp();
                if !predict_velocity && !needs_pressure {
                    return; // the gradient pass reads a neighbour's volume and velocity only
                }
                (*pressure, *c) = m.pressure_and_sound_speed(*rho, cycle.start_reference_density[i]);
                if !predict_velocity {
                    return; // ... and its pressure where the interface rule asks for it
                }
                *s = cycle.start_stress[i] + tau * r.stress_rate;
                *s *= plasticity::deviator_scale(plasticity::yield_factor(s, m.yield_strength(*rho), convention), rule);
            });
    }

    /// Velocity gradient of the particles `mid` at their mid-step, then ρ and S advanced
    /// over their whole step and the equation of state committed for them.
    fn block_gradient_pass(&mut self, cycle: &Cycle, state: &mut Predicted, now: u64, mid: &[u32]) {
        let started = Instant::now();
        self.predict(cycle, state, now, mid, false);
        self.timings.integration += started.elapsed().as_secs_f64();
        let started = Instant::now();
        let input = state.input(&self.particles);
        symmetry::with_ghosts(&self.mirror, input, |input| {
            gradient_pass(&self.kernel, &self.config, input, &self.neighbours, &mut self.rates, Some(mid))
        });
        self.timings.rates += started.elapsed().as_secs_f64();
        let started = Instant::now();
        for &i in mid {
            let i = i as usize;
            let (dt, r) = (cycle.step(i), &self.rates[i]);
            // As the global leapfrog: exact for a constant divergence, never crosses zero.
            self.particles.density[i] *= (-dt * r.velocity_gradient.trace()).exp();
            self.particles.deviatoric_stress[i] += dt * r.stress_rate;
        }
        self.commit_equation_of_state_of(mid);
        self.commit_merging();
        self.timings.integration += started.elapsed().as_secs_f64();
    }

    /// Force pass and closing half kick of the particles `end` at the end of their step.
    fn block_force_pass(&mut self, cycle: &Cycle, state: &mut Predicted, now: u64, end: &[u32]) {
        let started = Instant::now();
        self.predict(cycle, state, now, end, true);
        self.timings.integration += started.elapsed().as_secs_f64();
        let started = Instant::now();
        let input = state.input(&self.particles);
        symmetry::with_ghosts(&self.mirror, input, |input| {
            force_pass(&self.kernel, &self.config, input, &self.neighbours, &mut self.rates, Some(end))
        });
        self.timings.rates += started.elapsed().as_secs_f64();
        self.timings.particle_steps += end.len() as u64;
        for &i in end {
            let i = i as usize;
            self.particles.velocity[i] += 0.5 * cycle.step(i) * self.rates[i].acceleration;
        }
    }

    /// The particles `end` open their next step at tick `now`, in a bin that may fall (to
    /// their own limit, to the limiter against their neighbours' current bins and, with
    /// `pair_signal`, to their neighbours' wave bins) but not rise; every smaller step
    /// still ends on the cycle's ticks, as `now` is a multiple of the old step.
    fn next_steps(&mut self, cycle: &mut Cycle, now: u64, end: &[u32]) {
        let dt_min = 2.0 * cycle.tick;
        let limiter = self.numerics.time_bins.limiter_levels;
        let signal = self.numerics.time_bins.pair_signal;
        if signal {
            let wave: Vec<u32> =
                end.par_iter().map(|&i| level_of(self.courant_time_step(i as usize), dt_min)).collect();
            for (&i, k) in end.iter().zip(wave) {
                cycle.wave[i as usize] = k;
            }
        }
        let n = self.particles.len();
        let new_level: Vec<u32> = end
            .par_iter()
            .map(|&i| {
                let i = i as usize;
                let own = level_of(self.particle_time_step(i).0, dt_min);
                let k = self
                    .neighbours
                    .of(i)
                    .iter()
                    .map(|&j| j as usize)
                    .filter(|&j| j < n)
                    .fold(cycle.level[i].min(own), |k, j| k.min(cycle.level[j] + limiter));
                if signal {
                    k.min(self.lowest_neighbour_wave(i, &cycle.wave))
                } else {
                    k
                }
            })
            .collect();
        for (&i, k) in end.iter().zip(new_level) {
            let i = i as usize;
            cycle.level[i] = k;
            cycle.start[i] = now;
            cycle.start_density[i] = self.particles.density[i];
            cycle.start_stress[i] = self.particles.deviatoric_stress[i];
            cycle.start_reference_density[i] = self.particles.reference_density[i];
        }
        self.open_steps(cycle, end);
    }
}

impl Simulation {
    /// Which particles a pair pass over `active` (flagged in `is_active`) reads: the active
    /// ones and every particle in their neighbour lists (through its ghost too, with mirror
    /// symmetry).
    fn read_by(&self, active: &[u32], is_active: &[bool]) -> Vec<bool> {
        let n = self.particles.len();
        // Past a quarter of the particles, marking costs more than it saves.
        if 4 * active.len() > n {
            return vec![true; n];
        }
        // Marked in parallel (a flag set twice is set): the marks do not depend on order.
        let read: Vec<AtomicBool> = is_active.iter().map(|&a| AtomicBool::new(a)).collect();
        active.par_iter().with_min_len(64).for_each(|&i| {
            for &k in self.neighbours.of(i as usize) {
                let j = match &self.mirror {
                    Some(ghosts) => ghosts.real_of(k as usize, n),
                    None => k as usize,
                };
                read[j].store(true, Ordering::Relaxed);
            }
        });
        read.into_iter().map(AtomicBool::into_inner).collect()
    }
}

fn mask(n: usize, which: &[u32]) -> Vec<bool> {
    let mut m = vec![false; n];
    for &i in which {
        m[i as usize] = true;
    }
    m
}
