//! One particle state as the analysis reads it: plain slices of equal length, checked
//! once ([`ParticleState::new`]), and why a state cannot be analysed ([`AnalysisError`]).

use nalgebra::Vector3;

use crate::energy::centre_of_mass_kinetic_energy;

/// One particle state as plain slices of equal length.
#[derive(Clone, Copy, Debug)]
pub struct ParticleState<'a> {
    /// Position of each particle \[m\].
    pub position: &'a [Vector3<f64>],
    /// Velocity of each particle [m/s].
    pub velocity: &'a [Vector3<f64>],
    /// Mass of each particle \[kg\].
    pub mass: &'a [f64],
    /// Current density ρ of each particle [kg/m³]; with the mass it gives the particle's
    /// SPH volume m/ρ.
    pub density: &'a [f64],
    /// Parent body of each particle (index into the body masses).
    pub body: &'a [u32],
}

/// Why a state cannot be analysed.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    /// The slices differ in length.
    Length {
        /// The slice of the wrong length.
        field: &'static str,
        /// The number of particles (the length of `position`).
        expected: usize,
        /// The slice's length.
        found: usize,
    },
    /// A value that must be finite (and for mass and density, positive) is not.
    BadValue {
        /// The slice holding it.
        field: &'static str,
        /// The first particle with such a value.
        index: usize,
    },
    /// A particle names a parent body without a mass.
    UnknownBody {
        /// The particle.
        index: usize,
        /// The body it names.
        body: u32,
        /// How many body masses were given.
        bodies: usize,
    },
    /// A parameter is out of range.
    Parameter {
        /// The parameter's name.
        field: &'static str,
        /// What is wrong with its value.
        problem: String,
    },
}

impl std::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalysisError::Length { field, expected, found } => {
                write!(f, "{field}: expected {expected} values (one per particle), found {found}")
            }
            AnalysisError::BadValue { field, index } => write!(f, "{field}[{index}]: not a finite (positive) number"),
            AnalysisError::UnknownBody { index, body, bodies } => {
                write!(f, "body[{index}] = {body}, but only {bodies} body masses were given")
            }
            AnalysisError::Parameter { field, problem } => write!(f, "{field}: {problem}"),
        }
    }
}

impl std::error::Error for AnalysisError {}

impl<'a> ParticleState<'a> {
    /// Check lengths and values: positions and velocities finite, masses and densities
    /// finite and positive.
    pub fn new(
        position: &'a [Vector3<f64>],
        velocity: &'a [Vector3<f64>],
        mass: &'a [f64],
        density: &'a [f64],
        body: &'a [u32],
    ) -> Result<Self, AnalysisError> {
        let n = position.len();
        for (field, len) in
            [("velocity", velocity.len()), ("mass", mass.len()), ("density", density.len()), ("body", body.len())]
        {
            if len != n {
                return Err(AnalysisError::Length { field, expected: n, found: len });
            }
        }
        let finite3 = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        let positive = |x: &f64| x.is_finite() && *x > 0.0;
        if let Some(index) = position.iter().position(|x| !finite3(x)) {
            return Err(AnalysisError::BadValue { field: "position", index });
        }
        if let Some(index) = velocity.iter().position(|x| !finite3(x)) {
            return Err(AnalysisError::BadValue { field: "velocity", index });
        }
        if let Some(index) = mass.iter().position(|x| !positive(x)) {
            return Err(AnalysisError::BadValue { field: "mass", index });
        }
        if let Some(index) = density.iter().position(|x| !positive(x)) {
            return Err(AnalysisError::BadValue { field: "density", index });
        }
        Ok(ParticleState { position, velocity, mass, density, body })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Kinetic energy in the centre-of-mass frame \[J\].
    pub fn kinetic_energy(&self) -> f64 {
        centre_of_mass_kinetic_energy(self.velocity, self.mass)
    }

    /// Mass, centre of mass and centre-of-mass velocity of each body `0..n_bodies`.
    pub fn body_centres(&self, n_bodies: usize) -> Vec<(f64, Vector3<f64>, Vector3<f64>)> {
        let mut out = vec![(0.0, Vector3::zeros(), Vector3::zeros()); n_bodies];
        for i in 0..self.len() {
            if let Some(o) = out.get_mut(self.body[i] as usize) {
                o.0 += self.mass[i];
                o.1 += self.position[i] * self.mass[i];
                o.2 += self.velocity[i] * self.mass[i];
            }
        }
        for o in &mut out {
            if o.0 > 0.0 {
                o.1 /= o.0;
                o.2 /= o.0;
            }
        }
        out
    }
}
