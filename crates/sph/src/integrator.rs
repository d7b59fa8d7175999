//! Explicit second-order time integration with an adaptive step.
//!
//! The history ρ′₀ and the von Mises limiter are committed once per step, on the final
//! state; where an integrator needs an intermediate stage (RK2), the equation of state is
//! evaluated there with the reference density of the start of the step (a tentative
//! history that is then discarded).

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::time::Instant;

use crate::material::Material;
use crate::particles::Particles;
use crate::scenario::IntegratorKind;
use crate::simulation::Simulation;
use crate::symmetry;
use crate::terms::{evaluate_rates, force_pass, gradient_pass, plasticity, ParticleRates, StageInput};

/// A trial state at which rates are evaluated.
struct Stage {
    position: Option<Vec<Vector3<f64>>>,
    velocity: Vec<Vector3<f64>>,
    density: Vec<f64>,
    stress: Vec<Matrix3<f64>>,
    pressure: Vec<f64>,
    sound_speed: Vec<f64>,
    shear_modulus: Vec<f64>,
}

impl Stage {
    /// Tentative equation of state and yield limit at the stage, from the committed ρ′₀.
    fn new(
        sim: &Simulation,
        position: Option<Vec<Vector3<f64>>>,
        velocity: Vec<Vector3<f64>>,
        density: Vec<f64>,
        mut stress: Vec<Matrix3<f64>>,
    ) -> Self {
        let m = &sim.material;
        let (convention, rule) = (sim.numerics.j2_convention, sim.numerics.plastic_return);
        let reference = &sim.particles.reference_density;
        let eos: Vec<(f64, f64, f64)> = density
            .par_iter()
            .zip(reference)
            .zip(stress.par_iter_mut())
            .map(|((&rho, &r), s)| {
                let e = m.equation_of_state(rho, r);
                *s *= plasticity::deviator_scale(plasticity::yield_factor(s, m.yield_strength(rho), convention), rule);
                (e.pressure, e.sound_speed, m.shear_modulus(e.reference_density))
            })
            .collect();
        let (pressure, rest): (Vec<f64>, Vec<(f64, f64)>) = eos.into_iter().map(|(p, c, mu)| (p, (c, mu))).unzip();
        let (sound_speed, shear_modulus) = rest.into_iter().unzip();
        Stage { position, velocity, density, stress, pressure, sound_speed, shear_modulus }
    }

    fn rates(&self, sim: &mut Simulation) -> Vec<ParticleRates> {
        let started = Instant::now();
        let p = &sim.particles;
        let input = StageInput {
            position: self.position.as_deref().unwrap_or(&p.position),
            velocity: &self.velocity,
            mass: &p.mass,
            density: &self.density,
            deviatoric_stress: &self.stress,
            pressure: &self.pressure,
            sound_speed: &self.sound_speed,
            shear_modulus: &self.shear_modulus,
            body: &p.body,
        };
        let mut out = Vec::new();
        symmetry::with_ghosts(&sim.mirror, input, |input| {
            evaluate_rates(&sim.kernel, &sim.config, input, &sim.neighbours, &mut out)
        });
        out.truncate(p.len());
        sim.timings.rates += started.elapsed().as_secs_f64();
        out
    }
}

/// Advance the committed state by `dt` with the scenario's integrator.
pub(crate) fn advance(sim: &mut Simulation, dt: f64) {
    match sim.numerics.integrator {
        IntegratorKind::Leapfrog => leapfrog(sim, dt),
        IntegratorKind::Rk2 => heun(sim, dt),
    }
}

/// Störmer–Verlet (kick–drift–kick) with ρ and S treated as position-like variables: their
/// rates come from the velocity gradient at mid-step (x_{n+½}, v_{n+½}), the acceleration
/// from the end state. For undamped elastic waves this is time-reversible and does not
/// amplify them (a velocity-predictor scheme, like RK2, slowly does), and it needs one
/// gradient pass and one force pass a step.
fn leapfrog(sim: &mut Simulation, dt: f64) {
    let half = 0.5 * dt;
    let started = Instant::now();
    let p = &mut sim.particles;
    let midpoint: Vec<Vector3<f64>> = (&mut p.velocity, &mut p.position, &sim.rates)
        .into_par_iter()
        .map(|(v, x, r)| {
            *v += half * r.acceleration;
            let mid = *x + half * *v;
            *x += dt * *v;
            mid
        })
        .collect();
    sim.timings.integration += started.elapsed().as_secs_f64();

    let started = Instant::now();
    let input = committed_input(&sim.particles, &sim.shear_modulus, &midpoint, &sim.particles.velocity);
    symmetry::with_ghosts(&sim.mirror, input, |input| {
        gradient_pass(&sim.kernel, &sim.config, input, &sim.neighbours, &mut sim.rates)
    });
    sim.timings.rates += started.elapsed().as_secs_f64();

    let started = Instant::now();
    let p = &mut sim.particles;
    (&mut p.density, &mut p.deviatoric_stress, &sim.rates).into_par_iter().for_each(|(rho, s, r)| {
        // Exact for a constant divergence, and never crosses zero.
        *rho *= (-dt * r.velocity_gradient.trace()).exp();
        *s += dt * r.stress_rate;
    });
    commit_equation_of_state(sim);
    // Velocity-dependent forces (viscosity) see the predicted end-of-step velocity.
    let predicted: Vec<Vector3<f64>> =
        sim.particles.velocity.par_iter().zip(&sim.rates).map(|(v, r)| v + half * r.acceleration).collect();
    sim.timings.integration += started.elapsed().as_secs_f64();

    let started = Instant::now();
    let input = committed_input(&sim.particles, &sim.shear_modulus, &sim.particles.position, &predicted);
    symmetry::with_ghosts(&sim.mirror, input, |input| {
        force_pass(&sim.kernel, &sim.config, input, &sim.neighbours, &mut sim.rates)
    });
    sim.timings.rates += started.elapsed().as_secs_f64();
    sim.particles.velocity.par_iter_mut().zip(&sim.rates).for_each(|(v, r)| *v += half * r.acceleration);
}

/// The committed material state (density, stress, pressure, ...) at the given positions
/// and velocities.
pub(crate) fn committed_input<'a>(
    p: &'a Particles,
    shear_modulus: &'a [f64],
    position: &'a [Vector3<f64>],
    velocity: &'a [Vector3<f64>],
) -> StageInput<'a> {
    StageInput {
        position,
        velocity,
        mass: &p.mass,
        density: &p.density,
        deviatoric_stress: &p.deviatoric_stress,
        pressure: &p.pressure,
        sound_speed: &p.sound_speed,
        shear_modulus,
        body: &p.body,
    }
}

/// Heun's predictor–corrector (RK2): Euler predictor, trapezoidal corrector, and a fresh
/// evaluation at the committed end state. Two evaluations a step.
fn heun(sim: &mut Simulation, dt: f64) {
    let p = &sim.particles;
    let r0 = &sim.rates;
    let position = p.position.par_iter().zip(&p.velocity).map(|(x, v)| x + dt * v).collect();
    let velocity = p.velocity.par_iter().zip(r0).map(|(v, r)| v + dt * r.acceleration).collect();
    let density = p.density.par_iter().zip(r0).map(|(d, r)| d + dt * r.density_rate).collect();
    let stress = p.deviatoric_stress.par_iter().zip(r0).map(|(s, r)| s + dt * r.stress_rate).collect();
    let stage = Stage::new(sim, Some(position), velocity, density, stress);
    let r1 = stage.rates(sim);
    let half = 0.5 * dt;
    let p = &mut sim.particles;
    (&mut p.position, &mut p.velocity, &mut p.density, &mut p.deviatoric_stress, &sim.rates, &r1, &stage.velocity)
        .into_par_iter()
        .for_each(|(x, v, rho, s, a, b, v1)| {
            *x += half * (*v + v1);
            *v += half * (a.acceleration + b.acceleration);
            *rho += half * (a.density_rate + b.density_rate);
            *s += half * (a.stress_rate + b.stress_rate);
        });
    commit_equation_of_state(sim);
    sim.evaluate_committed_rates();
}

/// Evaluate the equation of state on the committed state, move ρ′₀ where the particle
/// flowed plastically, and scale the deviator back to the yield surface.
pub(crate) fn commit_equation_of_state(sim: &mut Simulation) {
    let m = &sim.material;
    let (convention, rule) = (sim.numerics.j2_convention, sim.numerics.plastic_return);
    let p = &mut sim.particles;
    let n = p.len();
    sim.shear_modulus.resize(n, 0.0);
    (
        &p.density,
        &mut p.reference_density,
        &mut p.pressure,
        &mut p.sound_speed,
        &mut p.branch,
        &mut p.deviatoric_stress,
        &mut p.yield_factor,
        &mut sim.shear_modulus,
    )
        .into_par_iter()
        .for_each(|(&rho, reference, pressure, c, branch, s, f, mu)| {
            let e = m.equation_of_state(rho, *reference);
            *reference = e.reference_density;
            *pressure = e.pressure;
            *c = e.sound_speed;
            *branch = e.branch;
            *f = plasticity::yield_factor(s, m.yield_strength(rho), convention);
            *s *= plasticity::deviator_scale(*f, rule);
            *mu = m.shear_modulus(e.reference_density);
        });
}

/// Bound on how far any particle moves in a step of `dt` (for the Verlet skin).
pub(crate) fn drift_bound(sim: &Simulation, dt: f64) -> f64 {
    sim.particles
        .velocity
        .par_iter()
        .zip(&sim.rates)
        .map(|(v, r)| dt * (v.norm() + dt * r.acceleration.norm()))
        .reduce(|| 0.0, f64::max)
}

/// Which limit set the time step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepLimit {
    /// Courant condition on the longitudinal wave speed (plus the viscous signal speed).
    #[default]
    Courant,
    /// √(h/|a|).
    Acceleration,
    /// Relative density change per step.
    DensityRate,
    /// Relative stress change per step.
    StressRate,
    /// `numerics.dt_max`.
    Maximum,
}

/// The largest stable step: Courant on the longitudinal wave speed plus the viscous signal
/// speed, and limits on acceleration, density rate and stress rate.
pub(crate) fn stable_time_step(sim: &Simulation) -> (f64, StepLimit) {
    let h = sim.config.smoothing_length;
    let n = &sim.numerics;
    let av = &n.artificial_viscosity;
    let m = &sim.material;
    let p = &sim.particles;
    let limit = |dt: &mut (f64, StepLimit), candidate: f64, kind: StepLimit| {
        if candidate < dt.0 {
            *dt = (candidate, kind);
        }
    };
    let best = (0..p.len())
        .into_par_iter()
        .map(|i| {
            let r = &sim.rates[i];
            // The equation of state's own sound speed can exceed the elastic P-wave speed on
            // the compaction cap (√(dΣ/dρ) grows as ϕ^(α−1)/2 while K stays K(ρ′₀), e.g. with
            // compaction history off), so the faster of the two sets the Courant limit.
            let mut signal = m.longitudinal_wave_speed(p.density[i], p.reference_density[i]).max(p.sound_speed[i]);
            // The viscous signal speed counts only where viscosity acted on this particle:
            // with Sirono's switch most pairs are inviscid and the elastic Courant limit
            // alone is stable there (this halves the step count of slow impacts).
            if av.enabled && r.max_viscous_mu > 0.0 {
                signal += 1.2 * (av.alpha * p.sound_speed[i] + av.beta * r.max_viscous_mu);
            }
            let mut dt = (n.courant * h / signal, StepLimit::Courant);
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
                let scale = p.deviatoric_stress[i].norm() + sim.shear_modulus[i];
                limit(&mut dt, n.rate_factor * scale / ds, StepLimit::StressRate);
            }
            dt
        })
        .reduce(
            || (f64::INFINITY, StepLimit::Maximum),
            |a, b| if b.0 < a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a },
        );
    if best.0 > n.dt_max {
        (n.dt_max, StepLimit::Maximum)
    } else {
        best
    }
}
