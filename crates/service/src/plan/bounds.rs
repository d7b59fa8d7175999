//! What one grid point would cost, and values no real run can have. `Scenario::validate`
//! checks signs and consistency; this adds the checks that protect the service: every
//! numeric field within its physical range ([`super::ranges`]), a result that can be defined (Q
//! needs relative motion), every body resolved by enough particles, every estimate a
//! finite number (`inf / inf` is NaN, and `NaN > limit` is false, so a plain comparison
//! lets it through), and the estimated particles, steps and particle-steps within the
//! server's limits. Errors name the field to change.

use std::f64::consts::{PI, SQRT_2};

use accrete_runner::Scenario;
use accrete_sph::scenario::{MaterialSpec, Setup};

use super::PlanError;
use crate::numbers::show;

/// Fewest particles a body may have: fewer cannot make a resolved fragment (the analysis
/// counts fragments from 10 particles), so its outcome would mean nothing.
const MIN_PARTICLES_PER_BODY: f64 = 10.0;
/// Largest speed of a body [m/s]: this code models low-velocity collisions of porous ice
/// (the study's are 1–20 m/s); at kilometres per second the material model means nothing.
const MAX_SPEED: f64 = 1.0e4;
/// Largest body size [m]; beyond it self-gravity (not modelled) dominates.
const MAX_SIZE: f64 = 1.0e4;

/// Limits of one run.
#[derive(Clone, Copy, Debug)]
pub struct RunLimits {
    /// Particles a run may have.
    pub max_particles: u64,
    /// Time steps a run may take (estimated before it starts).
    pub max_steps: u64,
    /// Particles × time steps a run may take (its work, so its time; estimated).
    pub max_particle_steps: f64,
}

fn problem(field: impl Into<String>, message: impl Into<String>) -> PlanError {
    PlanError::new(field, message)
}

/// Check a validated scenario against the physical bounds and the run limits.
pub fn check(s: &Scenario, limits: &RunLimits) -> Result<(), PlanError> {
    let json = serde_json::to_value(s).map_err(|e| problem("scenario", format!("cannot be read back: {e}")))?;
    super::ranges::check(&json)?;
    check_sizes_and_speeds(s)?;
    check_motion(s)?;
    let particles = s.particle_count_estimate();
    let resolution_field = if s.resolution.spacing.is_some() { "resolution.spacing" } else { "resolution.particles" };
    if !particles.is_finite() || particles > limits.max_particles as f64 {
        return Err(problem(
            resolution_field,
            format!(
                "would create about {} particles, more than the limit of {} per run",
                show(particles),
                limits.max_particles
            ),
        ));
    }
    for (k, n) in particles_per_body(s, particles).into_iter().enumerate() {
        // NaN (an estimate of inf / inf) fails too.
        if n.is_nan() || n < MIN_PARTICLES_PER_BODY {
            let field = match &s.setup {
                Setup::Collision(_) => format!("setup.radii[{k}]"),
                Setup::Bodies { .. } => format!("setup.bodies[{k}].radius"),
                Setup::Bar(_) => resolution_field.to_string(),
            };
            return Err(problem(
                field,
                format!(
                    "body {k} would have about {} particles at this resolution; every body needs at least \
                     {MIN_PARTICLES_PER_BODY} (raise the resolution or the body's size)",
                    show(n.round())
                ),
            ));
        }
    }
    let steps = estimated_steps(s, particles);
    if !steps.is_finite() || steps > limits.max_steps as f64 {
        return Err(problem(
            "t_end",
            format!(
                "would take at least about {} time steps (t_end = {} s, Courant factor {}, speed {} m/s), \
                 more than the limit of {} per run",
                show(steps),
                show(s.t_end),
                show(s.numerics.courant),
                show(max_speed(s)),
                limits.max_steps
            ),
        ));
    }
    let work = steps * particles;
    if work.is_nan() || work > limits.max_particle_steps {
        return Err(problem(
            "t_end",
            format!(
                "would take at least about {} particle-steps ({} particles × {} steps, t_end = {} s), more than \
                 the limit of {} per run (--max-particle-steps-per-run)",
                show(work),
                show(particles.round()),
                show(steps.round()),
                show(s.t_end),
                show(limits.max_particle_steps)
            ),
        ));
    }
    Ok(())
}

/// Q is the ratio of kinetic energies in the centre-of-mass frame: without relative
/// motion at the start it is 0/0, and the run's result cannot be stored.
fn check_motion(s: &Scenario) -> Result<(), PlanError> {
    let still = match &s.setup {
        Setup::Collision(c) => no_motion(c.relative_speed).then(|| "setup.relative_speed".to_string()),
        Setup::Bodies { bodies } => {
            let mass: Vec<f64> = bodies.iter().map(|b| b.radius.powi(3)).collect();
            let total: f64 = mass.iter().sum();
            let centre: Vec<f64> =
                (0..3).map(|i| bodies.iter().zip(&mass).map(|(b, m)| m * b.velocity[i]).sum::<f64>() / total).collect();
            let energy: f64 = bodies
                .iter()
                .zip(&mass)
                .map(|(b, m)| {
                    let v: f64 = (0..3).map(|i| (b.velocity[i] - centre[i]).powi(2)).sum();
                    let w: f64 = b.angular_velocity.iter().map(|x| x * x).sum();
                    m * (v + 0.4 * b.radius * b.radius * w)
                })
                .sum();
            no_motion(energy).then(|| "setup.bodies[0].velocity".to_string())
        }
        Setup::Bar(b) => {
            (!(b.pulse_velocity != 0.0 && b.pulse_length > 0.0)).then(|| "setup.pulse_velocity".to_string())
        }
    };
    match still {
        None => Ok(()),
        Some(field) => Err(problem(
            field,
            "nothing moves in the centre-of-mass frame at the start, so Q (the ratio of kinetic energies) \
             is undefined: give the bodies a relative speed",
        )),
    }
}

/// Not a positive number (zero, negative or NaN).
fn no_motion(x: f64) -> bool {
    x.is_nan() || x <= 0.0
}

/// Estimated particles of each body (a bar is one body).
fn particles_per_body(s: &Scenario, total: f64) -> Vec<f64> {
    let radii = s.body_radii();
    if matches!(s.setup, Setup::Bar(_)) {
        return vec![total];
    }
    let volume: f64 = radii.iter().map(|r| r.powi(3)).sum();
    radii.iter().map(|r| total * r.powi(3) / volume).collect()
}

fn check_sizes_and_speeds(s: &Scenario) -> Result<(), PlanError> {
    let too_big = |field: String, v: f64| {
        (v > MAX_SIZE).then(|| problem(field, format!("must be at most {MAX_SIZE} m, got {v}")))
    };
    let too_fast = |field: String, v: f64| {
        (v.abs() > MAX_SPEED).then(|| problem(field, format!("must be at most {MAX_SPEED} m/s in magnitude, got {v}")))
    };
    let found = match &s.setup {
        Setup::Collision(c) => too_big("setup.radii[0]".into(), c.radii[0])
            .or_else(|| too_big("setup.radii[1]".into(), c.radii[1]))
            .or_else(|| too_fast("setup.relative_speed".into(), c.relative_speed)),
        Setup::Bodies { bodies } => bodies.iter().enumerate().find_map(|(k, b)| {
            too_big(format!("setup.bodies[{k}].radius"), b.radius)
                .or_else(|| (0..3).find_map(|i| too_fast(format!("setup.bodies[{k}].velocity[{i}]"), b.velocity[i])))
                .or_else(|| {
                    (0..3).find_map(|i| {
                        too_fast(format!("setup.bodies[{k}].angular_velocity[{i}]"), b.angular_velocity[i] * b.radius)
                    })
                })
                .or_else(|| (0..3).find_map(|i| too_big(format!("setup.bodies[{k}].centre[{i}]"), b.centre[i].abs())))
        }),
        Setup::Bar(b) => (0..3)
            .find_map(|k| too_big(format!("setup.size[{k}]"), b.size[k]))
            .or_else(|| too_fast("setup.pulse_velocity".into(), b.pulse_velocity)),
    };
    found.map_or(Ok(()), Err)
}

/// Largest speed a particle starts with [m/s].
fn max_speed(s: &Scenario) -> f64 {
    match &s.setup {
        Setup::Collision(c) => c.relative_speed,
        Setup::Bodies { bodies } => bodies
            .iter()
            .map(|b| {
                let v = b.velocity.iter().map(|x| x * x).sum::<f64>().sqrt();
                let w = b.angular_velocity.iter().map(|x| x * x).sum::<f64>().sqrt();
                v + w * b.radius
            })
            .fold(0.0, f64::max),
        Setup::Bar(b) => b.pulse_velocity.abs(),
    }
}

/// Sound speed of the material at rest [m/s].
fn rest_sound_speed(s: &Scenario) -> f64 {
    match &s.material {
        MaterialSpec::Sirono(m) => (m.bulk_modulus_at(m.initial_density) / m.initial_density).sqrt(),
        MaterialSpec::Elastic(m) => (m.bulk_modulus / m.density).sqrt(),
    }
}

/// A lower bound of the number of time steps: the CFL step with the starting sound and
/// body speeds, capped by `dt_max`. Real runs take more (compaction raises the sound
/// speed), so this only rejects what can never finish. The spacing comes from the
/// particle estimate (building the lattice to measure it would cost as much as the run's
/// set-up).
pub fn estimated_steps(s: &Scenario, particles: f64) -> f64 {
    let spacing = s.resolution.spacing.unwrap_or_else(|| {
        let volume: f64 = match &s.setup {
            Setup::Bar(b) => b.size.iter().product(),
            _ => s.body_radii().iter().map(|r| 4.0 / 3.0 * PI * r.powi(3)).sum(),
        };
        (SQRT_2 * volume / particles).cbrt()
    });
    let h = s.numerics.smoothing_length_factor * spacing;
    let signal = rest_sound_speed(s) + max_speed(s);
    let cfl = if signal > 0.0 { s.numerics.courant * h / signal } else { f64::INFINITY };
    let dt = cfl.min(s.numerics.dt_max);
    s.t_end / dt
}

#[cfg(test)]
mod tests {
    use super::*;

    fn preset() -> Scenario {
        accrete_runner::presets::resolve("study-v20-b0", Some(300), Some(0.01)).unwrap()
    }

    const LIMITS: RunLimits = RunLimits { max_particles: 200_000, max_steps: 10_000_000, max_particle_steps: 2e8 };

    #[test]
    fn the_study_preset_passes() {
        let s = accrete_runner::presets::resolve("study-v20-b0", None, None).unwrap();
        assert_eq!(check(&s, &LIMITS), Ok(()));
        let steps = estimated_steps(&s, s.particle_count_estimate());
        assert!(steps > 10.0 && steps < 1e6, "{steps}");
    }

    #[test]
    fn absurd_values_name_their_field() {
        let field = |f: &dyn Fn(&mut Scenario)| {
            let mut s = preset();
            f(&mut s);
            check(&s, &LIMITS).unwrap_err().field
        };
        assert_eq!(field(&|s| s.t_end = 1e308), "t_end");
        assert_eq!(field(&|s| s.numerics.courant = 1e-300), "numerics.courant");
        assert_eq!(field(&|s| s.numerics.artificial_viscosity.alpha = 1e300), "numerics.artificial_viscosity.alpha");
        assert_eq!(field(&|s| s.numerics.dt_max = 1e300), "numerics.dt_max");
        assert_eq!(
            field(&|s| {
                s.resolution.spacing = Some(1e103);
            }),
            "resolution.spacing"
        );
        assert_eq!(
            field(&|s| {
                s.resolution.spacing = Some(1e-300);
            }),
            "resolution.spacing"
        );
        assert_eq!(
            field(&|s| {
                if let Setup::Collision(c) = &mut s.setup {
                    c.relative_speed = 1e103;
                }
            }),
            "setup.relative_speed"
        );
        assert_eq!(
            field(&|s| {
                if let Setup::Collision(c) = &mut s.setup {
                    c.radii = [1e103, 1e103];
                }
                s.resolution.particles = Some(1_000_000_000);
            }),
            "setup.radii[0]"
        );
    }

    #[test]
    fn a_nan_estimate_is_refused() {
        // inf / inf: both radii overflow when cubed (the size bound refuses them first).
        let mut s = preset();
        if let Setup::Collision(c) = &mut s.setup {
            c.radii = [1e103, 1e103];
        }
        let n = s.particle_count_estimate();
        assert!(n.is_nan(), "the estimate this guards against: {n}");
        assert!(!(n > 1e9), "a plain comparison lets NaN through");
        assert!(check(&s, &LIMITS).is_err());
    }
}
