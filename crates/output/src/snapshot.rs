//! A borrowed view of one particle state, the input of the snapshot and image writers.

use crate::{OutputError, Result};

/// Plastic state of a particle, as written to the `plastic_state` point array.
///
/// The numeric codes are part of the file format (ParaView shows the numbers), so they
/// are fixed here: 0 elastic, 1 compressive plastic flow (compaction), 2 tensile yield.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum PlasticState {
    /// On the elastic branch of the equation of state.
    Elastic = 0,
    /// On the compressive cap p = Σ(ρ): permanent compaction.
    Compaction = 1,
    /// On the tensile cap p = −T(ρ): permanent dilation.
    Tension = 2,
}

/// One particle state as plain slices, all of the same length (one entry per particle).
///
/// SI units throughout; densities in kg/m³ (images convert to g/cm³ for display).
#[derive(Clone, Copy, Debug)]
pub struct Snapshot<'a> {
    /// Simulated time of this state \[s\].
    pub time: f64,
    /// Position of each particle \[m\].
    pub position: &'a [[f64; 3]],
    /// Velocity of each particle [m/s].
    pub velocity: &'a [[f64; 3]],
    /// [kg/m³]
    pub density: &'a [f64],
    /// Porosity 1 − ρ/ρ_solid [-].
    pub porosity: &'a [f64],
    /// \[Pa\]
    pub pressure: &'a [f64],
    /// Frobenius norm of the deviatoric stress, √(S:S) \[Pa\].
    pub stress_norm: &'a [f64],
    /// The branch of the equation of state each particle is on.
    pub plastic_state: &'a [PlasticState],
    /// Index of the body the particle started in.
    pub body: &'a [u32],
    /// Stable particle identifier (index at creation).
    pub id: &'a [u32],
    /// Particle mass \[kg\]; may be empty (then not written).
    pub mass: &'a [f64],
    /// Smoothing length h \[m\] (kernel support 2h), what ParaView's SPH filters ask for;
    /// may be empty.
    pub smoothing_length: &'a [f64],
    /// Fragment of each particle (0 the most massive, as in `result.json`'s list), where
    /// known (the final state); may be empty.
    pub fragment: &'a [u32],
}

impl Snapshot<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Check that every array has one entry per particle and that positions are finite
    /// (a NaN position would silently corrupt a picture or crash a VTK reader).
    pub fn validate(&self) -> Result<()> {
        let n = self.len();
        let lengths = [
            ("velocity", self.velocity.len()),
            ("density", self.density.len()),
            ("porosity", self.porosity.len()),
            ("pressure", self.pressure.len()),
            ("stress_norm", self.stress_norm.len()),
            ("plastic_state", self.plastic_state.len()),
            ("body", self.body.len()),
            ("id", self.id.len()),
        ];
        let optional = [
            ("mass", self.mass.len()),
            ("smoothing_length", self.smoothing_length.len()),
            ("fragment", self.fragment.len()),
        ];
        for (name, len) in optional {
            if len != 0 && len != n {
                return Err(OutputError::Invalid(format!("snapshot.{name} has {len} entries, position has {n}")));
            }
        }
        for (name, len) in lengths {
            if len != n {
                return Err(OutputError::Invalid(format!("snapshot.{name} has {len} entries, position has {n}")));
            }
        }
        if let Some(k) = self.position.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
            return Err(OutputError::Invalid(format!("snapshot.position[{k}] is not finite")));
        }
        if !self.time.is_finite() {
            return Err(OutputError::Invalid("snapshot.time is not finite".into()));
        }
        Ok(())
    }
}

/// Owned arrays behind a [`Snapshot`], for callers that convert from another layout.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OwnedSnapshot {
    /// Simulated time of this state \[s\].
    pub time: f64,
    /// Position of each particle \[m\].
    pub position: Vec<[f64; 3]>,
    /// Velocity of each particle [m/s].
    pub velocity: Vec<[f64; 3]>,
    /// Density of each particle [kg/m³].
    pub density: Vec<f64>,
    /// Porosity 1 − ρ/ρ_solid [-].
    pub porosity: Vec<f64>,
    /// Pressure \[Pa\].
    pub pressure: Vec<f64>,
    /// Frobenius norm of the deviatoric stress, √(S:S) \[Pa\].
    pub stress_norm: Vec<f64>,
    /// The branch of the equation of state each particle is on.
    pub plastic_state: Vec<PlasticState>,
    /// Index of the body the particle started in.
    pub body: Vec<u32>,
    /// Stable particle identifier (index at creation).
    pub id: Vec<u32>,
    /// Particle mass \[kg\]; may be empty (then not written).
    pub mass: Vec<f64>,
    /// Smoothing length h \[m\]; may be empty.
    pub smoothing_length: Vec<f64>,
    /// Fragment of each particle (0 the most massive), where known; may be empty.
    pub fragment: Vec<u32>,
}

impl OwnedSnapshot {
    /// Borrow as a [`Snapshot`].
    pub fn view(&self) -> Snapshot<'_> {
        Snapshot {
            time: self.time,
            position: &self.position,
            velocity: &self.velocity,
            density: &self.density,
            porosity: &self.porosity,
            pressure: &self.pressure,
            stress_norm: &self.stress_norm,
            plastic_state: &self.plastic_state,
            body: &self.body,
            id: &self.id,
            mass: &self.mass,
            smoothing_length: &self.smoothing_length,
            fragment: &self.fragment,
        }
    }
}
