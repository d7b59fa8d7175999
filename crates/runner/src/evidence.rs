//! Evidence gathered around the kernel for the outcome class: motion samples during the run
//! (settledness and the force the interface between the bodies carries) and the test pull
//! after it (does the contact hold?). The decisions themselves are the analysis crate's
//! ([`accrete_analysis::contact`]); this module only drives the kernel to measure.

use std::sync::atomic::AtomicBool;

use accrete_analysis::{
    assess_settledness, closest_approach, friends_of_friends, main_parts_motion, AnalysisParams, BodyPart,
    ContactProbe, MotionSample, ParticleState,
};
use accrete_sph::{Material, Observer, Particles, Progress, Scenario, Simulation, SimulationError};
use nalgebra::Vector3;

/// Samples over the run after contact: at 0, 1/20, …, 20/20 of `t_end`, so the default
/// settling window (the last fifth) holds five of them.
pub const MOTION_SAMPLES: usize = 20;
/// The test pull lasts this many longitudinal wave crossings of the larger body's radius:
/// long enough for a bond to turn the pull into oscillations about the joint state (the
/// contact region rings at about one crossing of the body per period), short against t_end.
pub const PROBE_WAVE_CROSSINGS: f64 = 8.0;

/// The kernel's arrays as the analysis reads them (unchecked: the kernel keeps them finite).
pub(crate) fn state_of(p: &Particles) -> ParticleState<'_> {
    ParticleState { position: &p.position, velocity: &p.velocity, mass: &p.mass, density: &p.density, body: &p.body }
}

/// The collision's state now: the two main parts, the two largest fragments, the energy
/// and the interface force.
pub fn sample(sim: &Simulation, params: &AnalysisParams) -> MotionSample {
    let p = sim.particles();
    let state = state_of(p);
    let groups = friends_of_friends(&p.position, params.linking_length());
    let total: f64 = p.mass.iter().sum();
    let mut masses: Vec<f64> = groups.members.iter().map(|g| g.iter().map(|&i| p.mass[i as usize]).sum()).collect();
    masses.sort_by(|a, b| b.total_cmp(a));
    let parts = main_parts_motion(&state, &groups, sim.body_masses(), params.interaction_range()).map(|(m, _, _)| m);
    let interface_force = parts.as_ref().map(|m| {
        let normal = Vector3::from(m.normal);
        let force: Vector3<f64> = sim
            .interface_accelerations()
            .iter()
            .enumerate()
            .filter(|(i, _)| p.body[*i] as usize == m.bodies[0])
            .map(|(i, a)| a * p.mass[i])
            .sum();
        // Pointing from the first part towards the second: a pull on the first (tension).
        force.dot(&normal)
    });
    MotionSample {
        time_after_contact: sim.contact_time().map_or(0.0, |t| sim.time() - t),
        kinetic_energy: sim.diagnostics().kinetic_energy,
        parts,
        largest_fraction: masses.first().map_or(0.0, |m| m / total),
        second_fraction: masses.get(1).map_or(0.0, |m| m / total),
        interface_force,
    }
}

/// Passes every call on to the caller's observer and takes [`MOTION_SAMPLES`] + 1 samples
/// at fixed times after contact. With a `stop = { when = "settled" }` rule it asks the
/// kernel to stop after the first sample at which the classifier's own settledness test,
/// applied as if the run ended there, says settled.
pub struct Sampler<'a> {
    inner: &'a mut dyn Observer,
    params: &'a AnalysisParams,
    t_end: f64,
    next: usize,
    stop: Option<SettleCheck>,
    /// The samples taken so far, oldest first.
    pub samples: Vec<MotionSample>,
    /// Time after contact at which the run was found settled and asked to stop.
    pub settled_at: Option<f64>,
}

/// What the settledness test needs besides the samples.
pub struct SettleCheck {
    /// Never stop before this time after contact [s].
    pub earliest: f64,
    /// Relative speed of the bodies at the start [m/s] (scales the speed tolerance).
    pub impact_speed: Option<f64>,
    /// Kinetic energy at the start [J] (scales the energy tolerance).
    pub initial_kinetic_energy: f64,
}

impl<'a> Sampler<'a> {
    /// Sample for a run that ends `t_end` after contact, passing every call on to `inner`.
    pub fn new(inner: &'a mut dyn Observer, params: &'a AnalysisParams, t_end: f64) -> Self {
        Sampler { inner, params, t_end, next: 0, stop: None, samples: Vec::new(), settled_at: None }
    }

    /// Stop the run once settled (at the earliest `check.earliest` after contact).
    pub fn stopping_when_settled(mut self, check: SettleCheck) -> Self {
        self.stop = Some(check);
        self
    }

    fn check_settled(&mut self, sim: &Simulation, after: f64) {
        let Some(check) = &self.stop else { return };
        if self.settled_at.is_some() || after < check.earliest * (1.0 - 1e-9) {
            return;
        }
        let verdict = assess_settledness(
            &self.samples,
            after,
            check.impact_speed,
            check.initial_kinetic_energy,
            &self.params.settle,
        );
        if verdict.settled {
            self.settled_at = Some(after);
            sim.request_stop();
        }
    }
}

impl Sampler<'_> {
    fn sample_and_check(&mut self, sim: &Simulation) {
        let Some(contact) = sim.contact_time() else { return };
        let after = sim.time() - contact;
        let due = |k: usize| self.t_end * k as f64 / MOTION_SAMPLES as f64;
        if self.next <= MOTION_SAMPLES && after >= due(self.next) * (1.0 - 1e-9) {
            self.samples.push(sample(sim, self.params));
            while self.next <= MOTION_SAMPLES && after >= due(self.next) * (1.0 - 1e-9) {
                self.next += 1;
            }
            self.check_settled(sim, after);
        }
    }
}

impl Observer for Sampler<'_> {
    fn on_progress(&mut self, p: &Progress) {
        self.inner.on_progress(p);
    }

    fn on_step(&mut self, sim: &Simulation) {
        self.sample_and_check(sim);
        // After the check: on the step that asks the kernel to stop, the caller's observer
        // already sees `stop_was_requested()`, so it knows this step is the last one (and
        // keeps the final state for the run's figures and snapshot).
        self.inner.on_step(sim);
    }
}

/// Pull the two parts apart at a relative speed `pull_speed` along their line of centres
/// (momentum-free: each whole body gets its share by mass) and let the contact act for
/// [`PROBE_WAVE_CROSSINGS`] wave crossings; the drift is measured over the second half.
/// `a` and `b` index [`Simulation::particles`] now.
#[allow(
    clippy::result_large_err,
    reason = "passes on the kernel's failure (with its diagnostics) unchanged; it ends the run"
)]
pub fn test_pull(
    sim: &mut Simulation,
    scenario: &Scenario,
    a: &BodyPart,
    b: &BodyPart,
    pull_speed: f64,
    range: f64,
    cancel: &AtomicBool,
) -> Result<ContactProbe, SimulationError> {
    let ids = |part: &BodyPart| -> Vec<u32> { part.members.iter().map(|&i| sim.particles().id[i as usize]).collect() };
    let (ids_a, ids_b) = (ids(a), ids(b));
    let normal = (b.centre - a.centre).try_normalize(0.0).unwrap_or_else(Vector3::x);
    let before = (b.velocity - a.velocity).dot(&normal);
    let masses = sim.body_masses().to_vec();
    let (ma, mb) = (masses[a.body], masses[b.body]);
    let mut kick = vec![Vector3::zeros(); masses.len()];
    kick[a.body] = -normal * (pull_speed * mb / (ma + mb));
    kick[b.body] = normal * (pull_speed * ma / (ma + mb));
    let radius = scenario.body_radii().into_iter().fold(0.0, f64::max);
    let rho0 = scenario.material.initial_density();
    let duration = PROBE_WAVE_CROSSINGS * radius / sim.material().longitudinal_wave_speed(rho0, rho0);
    let steps_before = sim.step_count();
    sim.kick_bodies(&kick);
    // Two halves: the first lets a pressed contact unload (a compressed interface pushes
    // the parts apart or holds them back briefly whether or not it can carry tension), the
    // second measures the drift: ≈ u for free parts, ≈ 0 for a bond that rings.
    sim.continue_for(0.5 * duration);
    sim.run(&mut (), cancel)?;
    let halfway = (sim.time(), separation(sim, &ids_a, &ids_b, &normal));
    sim.continue_for(0.5 * duration);
    sim.run(&mut (), cancel)?;
    let end = separation(sim, &ids_a, &ids_b, &normal);
    let (ma_now, mb_now) = (members(sim, &ids_a), members(sim, &ids_b));
    Ok(ContactProbe {
        pull_speed,
        duration: sim.time() - halfway.0,
        separation_speed: (end - halfway.1) / (sim.time() - halfway.0) - before,
        touching_after: closest_approach(&sim.particles().position, &ma_now, &mb_now, range).is_some(),
        steps: sim.step_count() - steps_before,
    })
}

/// Current indices of the particles with ids `ids` (particles are re-sorted in memory).
fn members(sim: &Simulation, ids: &[u32]) -> Vec<u32> {
    let p = sim.particles();
    let mut index_of = vec![u32::MAX; p.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0)];
    for (k, &id) in p.id.iter().enumerate() {
        index_of[id as usize] = k as u32;
    }
    ids.iter().map(|&id| index_of[id as usize]).collect()
}

/// Distance along `normal` from the centre of mass of particles `a` to that of `b` [m].
fn separation(sim: &Simulation, a: &[u32], b: &[u32], normal: &Vector3<f64>) -> f64 {
    let p = sim.particles();
    let centre = |m: &[u32]| {
        let (mass, x) = m.iter().fold((0.0, Vector3::zeros()), |(s, x), &i| {
            (s + p.mass[i as usize], x + p.position[i as usize] * p.mass[i as usize])
        });
        x / mass
    };
    (centre(&members(sim, b)) - centre(&members(sim, a))).dot(normal)
}
