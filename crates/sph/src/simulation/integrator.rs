//! Explicit second-order time integration with an adaptive step.
//!
//! The history ρ′₀ and the von Mises limiter are committed once per step, on the final
//! state; where an integrator needs an intermediate stage (RK2), the equation of state is
//! evaluated there with the reference density of the start of the step (a tentative
//! history that is then discarded).

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::time::Instant;

use super::Simulation;
use crate::material::{EosState, Material, MaterialSpec};
use crate::particles::Particles;
use crate::scenario::{IntegratorKind, J2Convention, PlasticReturn};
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
            merged: &p.merged,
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

/// One particle's state once its history is committed at density `rho`.
struct CommittedState {
    /// Pressure, sound speed, branch and the moved reference density ρ′₀.
    eos: EosState,
    /// The von Mises factor f = min(Y²/(3J₂), 1) before the return.
    yield_factor: f64,
    /// The deviator brought back to the yield surface.
    deviatoric_stress: Matrix3<f64>,
    /// μ at the new reference state.
    shear_modulus: f64,
}

/// The equation of state from the reference density `reference` (moving it where the
/// particle flowed plastically) and the deviator `stress` scaled back to the yield surface.
fn committed_state(
    m: &MaterialSpec,
    convention: J2Convention,
    rule: PlasticReturn,
    rho: f64,
    reference: f64,
    mut stress: Matrix3<f64>,
) -> CommittedState {
    let eos = m.equation_of_state(rho, reference);
    let yield_factor = plasticity::yield_factor(&stress, m.yield_strength(rho), convention);
    stress *= plasticity::deviator_scale(yield_factor, rule);
    CommittedState {
        eos,
        yield_factor,
        deviatoric_stress: stress,
        shear_modulus: m.shear_modulus(eos.reference_density),
    }
}

/// The committed material state (density, stress, pressure, ...) at the given positions
/// and velocities.
fn committed_input<'a>(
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
        merged: &p.merged,
        body: &p.body,
    }
}

impl Simulation {
    /// Advance the committed state by `dt` with the scenario's integrator.
    pub(super) fn advance(&mut self, dt: f64) {
        let sim = self;
        match sim.numerics.integrator {
            IntegratorKind::Leapfrog => sim.leapfrog(dt),
            IntegratorKind::Rk2 => sim.heun(dt),
        }
    }

    /// Störmer–Verlet (kick–drift–kick) with ρ and S treated as position-like variables: their
    /// rates come from the velocity gradient at mid-step (x_{n+½}, v_{n+½}), the acceleration
    /// from the end state. For undamped elastic waves this is time-reversible and does not
    /// amplify them (a velocity-predictor scheme, like RK2, slowly does), and it needs one
    /// gradient pass and one force pass a step.
    fn leapfrog(&mut self, dt: f64) {
        let sim = self;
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
            gradient_pass(&sim.kernel, &sim.config, input, &sim.neighbours, &mut sim.rates, None)
        });
        sim.timings.rates += started.elapsed().as_secs_f64();

        let started = Instant::now();
        let p = &mut sim.particles;
        (&mut p.density, &mut p.deviatoric_stress, &sim.rates).into_par_iter().for_each(|(rho, s, r)| {
            // Exact for a constant divergence, and never crosses zero.
            *rho *= (-dt * r.velocity_gradient.trace()).exp();
            *s += dt * r.stress_rate;
        });
        sim.commit_equation_of_state();
        // Velocity-dependent forces (viscosity) see the predicted end-of-step velocity.
        let predicted: Vec<Vector3<f64>> =
            sim.particles.velocity.par_iter().zip(&sim.rates).map(|(v, r)| v + half * r.acceleration).collect();
        sim.timings.integration += started.elapsed().as_secs_f64();

        let started = Instant::now();
        let input = committed_input(&sim.particles, &sim.shear_modulus, &sim.particles.position, &predicted);
        symmetry::with_ghosts(&sim.mirror, input, |input| {
            force_pass(&sim.kernel, &sim.config, input, &sim.neighbours, &mut sim.rates, None)
        });
        sim.timings.rates += started.elapsed().as_secs_f64();
        sim.particles.velocity.par_iter_mut().zip(&sim.rates).for_each(|(v, r)| *v += half * r.acceleration);
        sim.timings.particle_steps += sim.particles.len() as u64;
    }

    /// Heun's predictor–corrector (RK2): Euler predictor, trapezoidal corrector, and a fresh
    /// evaluation at the committed end state. Two evaluations a step.
    fn heun(&mut self, dt: f64) {
        let sim = self;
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
        sim.commit_equation_of_state();
        sim.evaluate_committed_rates();
        sim.timings.particle_steps += sim.particles.len() as u64;
    }

    /// Evaluate the equation of state on the committed state, move ρ′₀ where the particle
    /// flowed plastically, and scale the deviator back to the yield surface.
    pub(super) fn commit_equation_of_state(&mut self) {
        let sim = self;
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
                let state = committed_state(m, convention, rule, rho, *reference, *s);
                (*reference, *pressure, *c, *branch) =
                    (state.eos.reference_density, state.eos.pressure, state.eos.sound_speed, state.eos.branch);
                (*f, *s, *mu) = (state.yield_factor, state.deviatoric_stress, state.shear_modulus);
            });
    }

    /// [`Simulation::commit_equation_of_state`] for the particles `which` only.
    pub(super) fn commit_equation_of_state_of(&mut self, which: &[u32]) {
        let m = &self.material;
        let (convention, rule) = (self.numerics.j2_convention, self.numerics.plastic_return);
        let p = &self.particles;
        let committed: Vec<CommittedState> = which
            .par_iter()
            .map(|&i| {
                let i = i as usize;
                committed_state(m, convention, rule, p.density[i], p.reference_density[i], p.deviatoric_stress[i])
            })
            .collect();
        let p = &mut self.particles;
        for (&i, state) in which.iter().zip(committed) {
            let i = i as usize;
            p.reference_density[i] = state.eos.reference_density;
            p.pressure[i] = state.eos.pressure;
            p.sound_speed[i] = state.eos.sound_speed;
            p.branch[i] = state.eos.branch;
            p.yield_factor[i] = state.yield_factor;
            p.deviatoric_stress[i] = state.deviatoric_stress;
            self.shear_modulus[i] = state.shear_modulus;
        }
    }

    /// Rates at the committed particle state (start of a step).
    pub(super) fn evaluate_committed_rates(&mut self) {
        let started = Instant::now();
        let p = &self.particles;
        let input = committed_input(p, &self.shear_modulus, &p.position, &p.velocity);
        let n = p.len();
        symmetry::with_ghosts(&self.mirror, input, |input| {
            evaluate_rates(&self.kernel, &self.config, input, &self.neighbours, &mut self.rates)
        });
        // Ghosts (if any) were evaluated too; only the real particles' rates are kept.
        self.rates.truncate(n);
        self.timings.rates += started.elapsed().as_secs_f64();
    }
}
