//! The simulation: state, run loop, cancellation and failure detection (what it reports
//! lives in `report`).

mod block_steps;
mod health;
mod integrator;
mod report;
mod time_bins;
mod time_step;

pub use health::ENERGY_GAIN_LIMIT;
pub use report::{FailureKind, Observer, Progress, RunSummary, SimulationError, StageTimings};
pub use time_bins::TimeBins;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::diagnostics::{self, Diagnostics, StepLimit};
use crate::kernel::{CubicSpline, SmoothingKernel};
use crate::material::MaterialSpec;
use crate::neighbours::{CellList, NeighbourList};
use crate::particles::Particles;
use crate::scenario::{BodyInterface, Numerics, Scenario, ScenarioError};
use crate::setup;
use crate::symmetry::{MirrorGhosts, Mirrors, WholeMap};
use crate::terms::{InterfaceRule, ParticleRates, TermsConfig};

/// A running simulation.
pub struct Simulation {
    particles: Particles,
    /// Mirror symmetry: the planes, the ghosts, and the whole system (the simulated part
    /// and its images) after each step with, for each of its particles, the simulated one
    /// it is (an image of).
    mirrors: Mirrors,
    mirror: Option<MirrorGhosts>,
    whole: Option<Particles>,
    whole_map: WholeMap,
    material: MaterialSpec,
    numerics: Numerics,
    kernel: CubicSpline,
    config: TermsConfig,
    spacing: f64,
    neighbours: NeighbourList,
    rates: Vec<ParticleRates>,
    shear_modulus: Vec<f64>,
    time: f64,
    step: u64,
    /// Step the next call of `step` will take (before clipping to the end time).
    dt: f64,
    dt_limit: StepLimit,
    rebuilds: u64,
    /// The rebuild count at the last re-sort of the particles by cell.
    sorted_at: u64,
    contact_time: Option<f64>,
    t_end: f64,
    no_contact_deadline: f64,
    body_masses: Vec<f64>,
    initial: Diagnostics,
    latest: Diagnostics,
    /// The initial kinetic energy plus what probes' kicks added [J].
    energy_in: f64,
    timings: StageTimings,
    /// Set by an observer ([`Simulation::request_stop`]) to end the run after this step.
    stop_requested: AtomicBool,
}

impl Simulation {
    /// Validate the scenario, build the bodies and evaluate the initial rates.
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        scenario.validate()?;
        let built = setup::build(scenario);
        if built.particles.is_empty() {
            return Err(ScenarioError::new("resolution", "the bodies contain no lattice site: refine the resolution"));
        }
        let h = scenario.numerics.smoothing_length_factor * built.spacing;
        let numerics = scenario.numerics.clone();
        let config = TermsConfig {
            smoothing_length: h,
            correction_tensor: numerics.correction_tensor,
            corrected_momentum: numerics.corrected_momentum && numerics.correction_tensor,
            artificial_viscosity: numerics.artificial_viscosity.clone(),
            interface: interface_rule(scenario),
        };
        let mirrors =
            Mirrors::new(scenario.uses_mirror_symmetry(), scenario.uses_motion_plane_symmetry(), &built.particles);
        let mut body_masses = vec![0.0; built.body_count];
        let whole = mirrors.any().then(|| mirrors.whole(&built.particles).0);
        let all = whole.as_ref().unwrap_or(&built.particles);
        for (b, m) in all.body.iter().zip(&all.mass) {
            body_masses[*b as usize] += m;
        }
        let kernel = CubicSpline;
        let radius = kernel.support() * h * (1.0 + numerics.neighbour_skin);
        let mut sim = Simulation {
            neighbours: NeighbourList::build(&built.particles.position, radius),
            particles: built.particles,
            mirror: mirrors.any().then(MirrorGhosts::none),
            mirrors,
            whole: None,
            whole_map: WholeMap::default(),
            material: scenario.material.clone(),
            numerics,
            kernel,
            config,
            spacing: built.spacing,
            rates: Vec::new(),
            shear_modulus: Vec::new(),
            time: 0.0,
            step: 0,
            dt: 0.0,
            dt_limit: StepLimit::Courant,
            rebuilds: 0,
            sorted_at: 0,
            contact_time: if built.body_count <= 1 { Some(0.0) } else { None },
            t_end: scenario.t_end,
            no_contact_deadline: scenario.t_end + 2.0 * built.approach_time,
            body_masses,
            initial: Diagnostics::default(),
            latest: Diagnostics::default(),
            energy_in: 0.0,
            timings: StageTimings::default(),
            stop_requested: AtomicBool::new(false),
        };
        sim.rebuild_neighbours(true);
        sim.commit_equation_of_state();
        sim.evaluate_committed_rates();
        sim.note_contact();
        (sim.dt, sim.dt_limit) = sim.stable_time_step();
        let counts: Vec<u32> = sim.rates.iter().map(|r| r.neighbours).collect();
        sim.refresh_whole();
        sim.initial = diagnostics::measure(sim.particles(), &sim.whole_counts(&counts), 0, 0.0, 0.0);
        sim.initial.next_dt_limit = sim.dt_limit;
        sim.latest = sim.initial.clone();
        sim.energy_in = sim.initial.kinetic_energy;
        Ok(sim)
    }

    /// All particles of the system (with mirror symmetry: the simulated part and its images).
    pub fn particles(&self) -> &Particles {
        self.whole.as_ref().unwrap_or(&self.particles)
    }

    /// Particles the kernel integrates: all of them, or with mirror symmetry the simulated
    /// part (a half or a quarter; the work per step, for throughput figures).
    pub fn simulated_particles(&self) -> usize {
        self.particles.len()
    }

    /// With mirror symmetry, rebuild the whole system from the simulated part.
    fn refresh_whole(&mut self) {
        if self.mirrors.any() {
            let (whole, map) = self.mirrors.whole(&self.particles);
            (self.whole, self.whole_map) = (Some(whole), map);
        }
    }

    /// Neighbour counts for every particle of [`Simulation::particles`].
    fn whole_counts(&self, counts: &[u32]) -> Vec<u32> {
        match self.whole {
            Some(_) => self.whole_map.values(counts),
            None => counts.to_vec(),
        }
    }
    /// Simulated time since the start [s].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Time of first contact between different bodies (0 for single-body scenes).
    pub fn contact_time(&self) -> Option<f64> {
        self.contact_time
    }
    /// Steps taken so far.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Nearest-neighbour lattice spacing of the initial bodies [m].
    pub fn spacing(&self) -> f64 {
        self.spacing
    }
    /// Smoothing length h [m], constant over the run.
    pub fn smoothing_length(&self) -> f64 {
        self.config.smoothing_length
    }
    /// Mass of each body at the start, by body index [kg].
    pub fn body_masses(&self) -> &[f64] {
        &self.body_masses
    }
    /// The bodies' material.
    pub fn material(&self) -> &MaterialSpec {
        &self.material
    }
    /// Diagnostics after the latest step (of the initial state before the first).
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.latest
    }
    /// Diagnostics of the initial state.
    pub fn initial_diagnostics(&self) -> &Diagnostics {
        &self.initial
    }
    /// Wall time per stage so far.
    pub fn timings(&self) -> &StageTimings {
        &self.timings
    }
    /// The latest rates (acceleration, velocity gradient, ...) of every simulated particle
    /// (with mirror symmetry: of the simulated part only, in its memory order).
    pub fn rates(&self) -> &[ParticleRates] {
        &self.rates
    }

    /// The part of each particle's acceleration due to particles of other bodies (the
    /// interface force per unit mass), for every particle of [`Simulation::particles`]
    /// (with mirror symmetry the images' are the reflections of their particles').
    pub fn interface_accelerations(&self) -> Vec<Vector3<f64>> {
        let own: Vec<Vector3<f64>> = self.rates.iter().map(|r| r.interface_acceleration).collect();
        match self.whole {
            Some(_) => self.whole_map.vectors(&own),
            None => own,
        }
    }

    /// Simulated time at which the run ends, once known.
    fn stop_time(&self) -> f64 {
        match self.contact_time {
            Some(t) => t + self.t_end,
            None => self.no_contact_deadline,
        }
    }

    /// Add `dv_by_body[b]` to the velocity of every particle of body `b` (a probe of the end
    /// state, e.g. a test pull). With the contact plane's mirror only body 0 is simulated:
    /// it gets `dv_by_body[0]` and the image body follows as its mirror image, so a caller
    /// must pass a mirror-symmetric kick (x components opposite, y and z equal). With the
    /// plane of motion's, only the kick's part in that plane is applied (its z component is
    /// round-off in a symmetric state). The rates at the kicked state are evaluated afresh,
    /// so the next step starts consistently.
    pub fn kick_bodies(&mut self, dv_by_body: &[nalgebra::Vector3<f64>]) {
        let dv_by_body: Vec<_> = dv_by_body.iter().map(|dv| self.mirrors.symmetric_kick(dv)).collect();
        let p = &mut self.particles;
        p.velocity.par_iter_mut().zip(&p.body).for_each(|(v, b)| {
            if let Some(dv) = dv_by_body.get(*b as usize) {
                *v += dv;
            }
        });
        self.evaluate_committed_rates();
        (self.dt, self.dt_limit) = self.stable_time_step();
        self.refresh_whole();
        let p = self.particles();
        let kicked = diagnostics::kinetic_energy(p, &diagnostics::centre_of_mass(p).2);
        self.energy_in += (kicked - self.latest.kinetic_energy).max(0.0);
    }

    /// Make [`Simulation::run`] go on for `duration` simulated seconds from now (after a
    /// probe such as [`Simulation::kick_bodies`]).
    pub fn continue_for(&mut self, duration: f64) {
        let stop = self.time + duration.max(0.0);
        match self.contact_time {
            Some(t) => self.t_end = stop - t,
            None => self.no_contact_deadline = stop,
        }
        self.stop_requested.store(false, Ordering::Relaxed);
    }

    /// Ask [`Simulation::run`] to end successfully after the current step, before the end
    /// time (an observer that sees the outcome can no longer change, e.g. "stop when
    /// settled"). Unlike cancellation the run then returns its summary.
    pub fn request_stop(&self) {
        self.stop_requested.store(true, Ordering::Relaxed);
    }

    /// Whether the run ended (or will end) early on [`Simulation::request_stop`].
    pub fn stop_was_requested(&self) -> bool {
        self.stop_requested.load(Ordering::Relaxed)
    }

    /// Whether the end time is reached: `t_end` after contact, or without contact the
    /// deadline (`t_end` plus twice the time the initial gap needs to close).
    pub fn is_finished(&self) -> bool {
        self.time >= self.stop_time() * (1.0 - 1e-12)
    }

    /// Where the run stands now (what the observer gets after every step).
    pub fn progress(&self) -> Progress {
        let fraction = match self.contact_time {
            Some(t) => ((self.time - t) / self.t_end).clamp(0.0, 1.0),
            None => 0.0,
        };
        Progress {
            step: self.step,
            time: self.time,
            contact_time: self.contact_time,
            t_end: self.t_end,
            fraction,
            dt: self.latest.dt,
        }
    }

    /// Run until `t_end` after first contact, calling the observer after every step and
    /// checking `cancel` before every step.
    #[allow(clippy::result_large_err, reason = "a failure carries the last diagnostics by value; it ends the run")]
    pub fn run(&mut self, observer: &mut dyn Observer, cancel: &AtomicBool) -> Result<RunSummary, SimulationError> {
        while !self.is_finished() && !self.stop_was_requested() {
            if cancel.load(Ordering::Relaxed) {
                return Err(self.failure(FailureKind::Cancelled, "cancelled by the caller".into()));
            }
            self.step()?;
            observer.on_step(self);
            observer.on_progress(&self.progress());
        }
        Ok(RunSummary {
            steps: self.step,
            final_time: self.time,
            contact_time: self.contact_time,
            initial: self.initial.clone(),
            last: self.latest.clone(),
            timings: self.timings.clone(),
        })
    }

    /// Take one adaptive step.
    #[allow(clippy::result_large_err, reason = "a failure carries the last diagnostics by value; it ends the run")]
    pub fn step(&mut self) -> Result<&Diagnostics, SimulationError> {
        let natural = self.dt;
        if !natural.is_finite() {
            return Err(self.failure(FailureKind::NonFinite, format!("time step is {natural}")));
        }
        if natural < self.numerics.dt_floor {
            return Err(self.failure(
                FailureKind::TimeStepCollapse,
                format!("time step {natural:.3e} s fell below the floor {:.3e} s", self.numerics.dt_floor),
            ));
        }
        let dt = natural.min((self.stop_time() - self.time).max(0.0)).max(f64::MIN_POSITIVE);
        let drift = self.drift_bound(dt);
        let stale = self.neighbours.max_displacement(&self.particles.position) + drift > self.skin_distance() / 2.0;
        // The particles are re-sorted by cell with the first rebuild `reorder_interval`
        // rebuilds after the last sort. Within a block-step cycle the lists are rebuilt
        // without sorting (the cycle indexes particles), so a sort that fell due there is
        // made at the next cycle's start, stale or not; without it the memory order decays
        // as the particles move and every pass slows down.
        let sort_due = self.rebuilds >= self.sorted_at + self.numerics.reorder_interval as u64;
        if stale || (sort_due && !self.numerics.time_bins.is_off()) {
            self.rebuild_neighbours(sort_due);
        }
        let dt = if self.numerics.time_bins.is_off() {
            self.advance(dt);
            self.commit_merging();
            dt
        } else {
            let (top, level, wave) = self.cycle_bins(dt);
            self.block_cycle(dt, top, level, wave)
        };
        self.mirrors.hold_on_motion_plane(&mut self.particles);
        self.time += dt;
        self.step += 1;
        self.note_contact();
        (self.dt, self.dt_limit) = self.stable_time_step();
        let started = Instant::now();
        let counts: Vec<u32> = self.rates.iter().map(|r| r.neighbours).collect();
        self.refresh_whole();
        self.latest = diagnostics::measure(self.particles(), &self.whole_counts(&counts), self.step, self.time, dt);
        self.latest.next_dt_limit = self.dt_limit;
        self.timings.diagnostics += started.elapsed().as_secs_f64();
        self.check_health()?;
        Ok(&self.latest)
    }

    /// The bins of the next block-step cycle with global step `dt` (already clipped to the
    /// end time): the highest bin, each particle's, and (with `pair_signal`) each one's
    /// wave bin. The cycle never runs past the end.
    fn cycle_bins(&self, dt: f64) -> (u32, Vec<u32>, Vec<u32>) {
        let bins = &self.numerics.time_bins;
        let n = self.particles.len();
        if dt < self.dt {
            return (0, vec![0; n], vec![0; n]); // clipped to the end time: one global step
        }
        let fits = ((self.stop_time() - self.time) / dt).log2().floor().max(0.0) as u32;
        let levels = self.bin_levels(bins.max_level.min(fits), bins.limiter_levels);
        let top = levels.limited.iter().copied().max().unwrap_or(0);
        (top, levels.limited, levels.wave)
    }

    fn skin_distance(&self) -> f64 {
        self.neighbours.radius - self.kernel.support() * self.config.smoothing_length
    }

    /// Set the merged flag of every particle whose other-body fraction (from this step's
    /// gradient pass) reached the threshold; once set it stays (`numerics.body_interface`).
    fn commit_merging(&mut self) {
        let BodyInterface::Merging { merge_fraction } = self.numerics.body_interface else { return };
        self.particles.merged.par_iter_mut().zip(&self.rates).for_each(|(merged, r)| {
            *merged |= r.other_body_fraction >= merge_fraction;
        });
    }

    fn note_contact(&mut self) {
        if self.contact_time.is_none() && self.rates.par_iter().any(|r| r.touches_other_body) {
            self.contact_time = Some(self.time);
        }
    }

    /// Rebuild the neighbour lists; with `reorder`, first sort the particles by cell.
    fn rebuild_neighbours(&mut self, reorder: bool) {
        let started = Instant::now();
        let radius = self.neighbours.radius;
        if reorder {
            self.sorted_at = self.rebuilds;
            let order = CellList::build(&self.particles.position, radius).order;
            self.particles.permute(&order);
            if self.rates.len() == order.len() {
                let old = std::mem::take(&mut self.rates);
                self.rates = order.iter().map(|&k| old[k as usize]).collect();
            }
            if self.shear_modulus.len() == order.len() {
                let old = std::mem::take(&mut self.shear_modulus);
                self.shear_modulus = order.iter().map(|&k| old[k as usize]).collect();
            }
        }
        self.neighbours = match self.mirror {
            Some(_) => {
                // Ghosts are re-chosen with every list: the skin covers them until the next one.
                let ghosts = self.mirrors.ghosts(&self.particles.position, &self.particles.id, radius);
                let list = NeighbourList::build(&ghosts.extend_positions(&self.particles.position), radius);
                self.mirror = Some(ghosts);
                list
            }
            None => NeighbourList::build(&self.particles.position, radius),
        };
        self.rebuilds += 1;
        self.timings.neighbour_rebuilds = self.rebuilds;
        self.timings.neighbours += started.elapsed().as_secs_f64();
    }
}

/// The pair rule between bodies of `numerics.body_interface`: one continuum; pressed
/// contacts only (tension limit 0); a tension limit of a fraction of T₀ (validation
/// guarantees a Sirono material then); or pressed contacts plus merged regions.
fn interface_rule(scenario: &Scenario) -> InterfaceRule {
    match scenario.numerics.body_interface {
        BodyInterface::Continuum => InterfaceRule::Continuum,
        BodyInterface::Compressive => InterfaceRule::Pressure { tension_limit: 0.0 },
        BodyInterface::LimitedTension { tension_fraction } => InterfaceRule::Pressure {
            tension_limit: match &scenario.material {
                MaterialSpec::Sirono(m) => tension_fraction * m.tensile_strength,
                MaterialSpec::Elastic(_) => 0.0,
            },
        },
        BodyInterface::Merging { .. } => InterfaceRule::Merging,
        BodyInterface::Frictionless => InterfaceRule::Frictionless,
    }
}
