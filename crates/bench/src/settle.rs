//! "Stop when settled": end a run once its outcome can no longer change, instead of at a
//! fixed end time.
//!
//! An [`Observer`] samples the state every `check_interval` of simulated time after first
//! contact: the centre-of-mass kinetic energy and the resolved fragments (friends-of-friends
//! with the analysis' default linking length, at least `min_particles` particles each) with
//! their masses and velocities. The run is settled when, over the whole trailing `window`,
//! the resolved fragment count is constant, every listed fragment's mass changed by less
//! than `mass_tolerance` (relative), every fragment's velocity by less than
//! `velocity_tolerance` × impact speed, and the kinetic energy by less than
//! `energy_tolerance` × the initial kinetic energy. It then calls
//! [`Simulation::request_stop`], and the run returns its result at that time.
//!
//! The criterion is about the *outcome* (class, masses, Q to the stated tolerance), not
//! the state: remnants still ring elastically when it fires. Its error against the fixed
//! end time is measured in `docs/benchmarks.md`.

use accrete_analysis::{friends_of_friends, measure, ParticleState};
use accrete_sph::{Observer, Progress, Simulation};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Thresholds of the settling test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SettleCriteria {
    /// Simulated time between samples [s].
    pub check_interval: f64,
    /// Trailing window over which nothing may change [s].
    pub window: f64,
    /// Never stop earlier than this after first contact [s].
    pub min_time_after_contact: f64,
    /// Largest change of the kinetic energy over the window, in units of the initial one
    /// (the error this allows in Q).
    pub energy_tolerance: f64,
    /// Largest relative change of a listed fragment's mass.
    pub mass_tolerance: f64,
    /// Largest change of a fragment's velocity, in units of the impact speed.
    pub velocity_tolerance: f64,
    /// Fragments with fewer particles are debris (not followed).
    pub min_particles: usize,
    /// At most this many of the largest fragments are compared.
    pub max_fragments: usize,
    /// Friends-of-friends linking length over the lattice spacing (the analysis default).
    pub linking_factor: f64,
}

impl Default for SettleCriteria {
    fn default() -> Self {
        SettleCriteria {
            check_interval: 0.01,
            window: 0.1,
            min_time_after_contact: 0.1,
            energy_tolerance: 1e-3,
            mass_tolerance: 0.01,
            velocity_tolerance: 0.01,
            min_particles: 10,
            max_fragments: 4,
            linking_factor: 1.5,
        }
    }
}

#[derive(Clone, Debug)]
struct Sample {
    time: f64,
    kinetic_energy: f64,
    /// (mass, velocity) of the resolved fragments, largest first.
    fragments: Vec<(f64, Vector3<f64>)>,
}

/// Wraps another observer and stops the run when the outcome has settled.
pub struct SettleObserver<'a> {
    pub criteria: SettleCriteria,
    inner: &'a mut (dyn Observer + Send),
    samples: Vec<Sample>,
    next_check: Option<f64>,
    initial_energy: f64,
    speed_scale: f64,
    /// Simulated time after contact at which the run was found settled.
    pub settled_after_contact: Option<f64>,
}

impl<'a> SettleObserver<'a> {
    /// `impact_speed` scales the velocity tolerance (use any typical speed of the scene).
    pub fn new(criteria: SettleCriteria, impact_speed: f64, inner: &'a mut (dyn Observer + Send)) -> Self {
        SettleObserver {
            criteria,
            inner,
            samples: Vec::new(),
            next_check: None,
            initial_energy: 0.0,
            speed_scale: impact_speed.abs().max(1e-12),
            settled_after_contact: None,
        }
    }

    fn sample(&self, sim: &Simulation) -> Sample {
        let p = sim.particles();
        let groups = friends_of_friends(&p.position, self.criteria.linking_factor * sim.spacing());
        let state = ParticleState {
            position: &p.position,
            velocity: &p.velocity,
            mass: &p.mass,
            density: &p.density,
            body: &p.body,
        };
        let bodies = sim.body_masses().len();
        let mut fragments: Vec<(f64, Vector3<f64>)> = groups
            .members
            .iter()
            .filter(|m| m.len() >= self.criteria.min_particles)
            .map(|m| {
                let f = measure(&state, m, bodies, None);
                (f.mass, f.velocity_vector())
            })
            .collect();
        fragments.sort_by(|a, b| b.0.total_cmp(&a.0));
        fragments.truncate(self.criteria.max_fragments);
        Sample { time: sim.time(), kinetic_energy: sim.diagnostics().kinetic_energy, fragments }
    }

    /// Whether every sample of the trailing window agrees with the latest one.
    fn settled(&self) -> bool {
        let Some(last) = self.samples.last() else { return false };
        let c = &self.criteria;
        // The latest sample at least one window old opens the compared range.
        let Some(start) = self.samples.iter().rposition(|s| s.time <= last.time - c.window * (1.0 - 1e-9)) else {
            return false;
        };
        self.samples[start..].iter().all(|s| {
            s.fragments.len() == last.fragments.len()
                && (s.kinetic_energy - last.kinetic_energy).abs() <= c.energy_tolerance * self.initial_energy
                && s.fragments.iter().zip(&last.fragments).all(|((m, v), (m_last, v_last))| {
                    (m - m_last).abs() <= c.mass_tolerance * m_last
                        && (v - v_last).norm() <= c.velocity_tolerance * self.speed_scale
                })
        })
    }
}

impl Observer for SettleObserver<'_> {
    fn on_progress(&mut self, progress: &Progress) {
        self.inner.on_progress(progress);
    }

    fn on_step(&mut self, sim: &Simulation) {
        self.inner.on_step(sim);
        let Some(contact) = sim.contact_time() else { return };
        if self.settled_after_contact.is_some() {
            return;
        }
        let next = *self.next_check.get_or_insert_with(|| {
            self.initial_energy = sim.initial_diagnostics().kinetic_energy;
            contact
        });
        if sim.time() < next {
            return;
        }
        self.next_check = Some(next + self.criteria.check_interval);
        self.samples.push(self.sample(sim));
        if sim.time() - contact >= self.criteria.min_time_after_contact && self.settled() {
            self.settled_after_contact = Some(sim.time() - contact);
            sim.request_stop();
        }
    }
}
