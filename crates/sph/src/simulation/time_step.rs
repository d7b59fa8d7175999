//! The adaptive time step: the largest stable step at the committed state, and how far
//! particles can move in it (for the Verlet skin).

use rayon::prelude::*;

use super::Simulation;
use crate::diagnostics::StepLimit;
use crate::material::Material;

impl Simulation {
    /// Bound on how far any particle moves in a step of `dt` (for the Verlet skin).
    pub(super) fn drift_bound(&self, dt: f64) -> f64 {
        self.particles
            .velocity
            .par_iter()
            .zip(&self.rates)
            .map(|(v, r)| dt * (v.norm() + dt * r.acceleration.norm()))
            .reduce(|| 0.0, f64::max)
    }

    /// The largest stable step: the smallest of the particles' own limits
    /// ([`Simulation::particle_time_step`]), capped at `numerics.dt_max`.
    pub(super) fn stable_time_step(&self) -> (f64, StepLimit) {
        let best = (0..self.particles.len()).into_par_iter().map(|i| self.particle_time_step(i)).reduce(
            || (f64::INFINITY, StepLimit::Maximum),
            |a, b| if b.0 < a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a },
        );
        if best.0 > self.numerics.dt_max {
            (self.numerics.dt_max, StepLimit::Maximum)
        } else {
            best
        }
    }

    /// The largest stable step of particle `i` at the committed state: Courant on the
    /// longitudinal wave speed plus the viscous signal speed, and limits on acceleration,
    /// density rate and stress rate (not capped at `dt_max`).
    pub(super) fn particle_time_step(&self, i: usize) -> (f64, StepLimit) {
        let h = self.config.smoothing_length;
        let n = &self.numerics;
        let p = &self.particles;
        let limit = |dt: &mut (f64, StepLimit), candidate: f64, kind: StepLimit| {
            if candidate < dt.0 {
                *dt = (candidate, kind);
            }
        };
        let r = &self.rates[i];
        let mut dt = (self.courant_time_step(i), StepLimit::Courant);
        let a = r.acceleration.norm();
        if a > 0.0 {
            limit(&mut dt, n.acceleration_factor * (h / a).sqrt(), StepLimit::Acceleration);
        }
        let drho = r.density_rate.abs();
        if drho > 0.0 {
            limit(&mut dt, n.rate_factor * p.density[i] / drho, StepLimit::DensityRate);
        }
        let ds = r.stress_rate.norm();
        if ds > 0.0 {
            let scale = p.deviatoric_stress[i].norm() + self.shear_modulus[i];
            limit(&mut dt, n.rate_factor * scale / ds, StepLimit::StressRate);
        }
        dt
    }

    /// Particle `i`'s Courant limit alone: the smoothing length over the speed at which
    /// signals cross it.
    pub(super) fn courant_time_step(&self, i: usize) -> f64 {
        let n = &self.numerics;
        let av = &n.artificial_viscosity;
        let p = &self.particles;
        let r = &self.rates[i];
        // The equation of state's own sound speed can exceed the elastic P-wave speed on
        // the compaction cap (√(dΣ/dρ) grows as ϕ^(α−1)/2 while K stays K(ρ′₀), e.g. with
        // compaction history off), so the faster of the two sets the Courant limit.
        let mut signal =
            self.material.longitudinal_wave_speed(p.density[i], p.reference_density[i]).max(p.sound_speed[i]);
        // The viscous signal speed counts only where viscosity acted on this particle:
        // with Sirono's switch most pairs are inviscid and the elastic Courant limit
        // alone is stable there (this halves the step count of slow impacts).
        if av.enabled && r.max_viscous_mu > 0.0 {
            signal += 1.2 * (av.alpha * p.sound_speed[i] + av.beta * r.max_viscous_mu);
        }
        n.courant * self.config.smoothing_length / signal
    }
}
