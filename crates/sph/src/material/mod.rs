//! Materials: equation of state, shear modulus and yield strength.
//!
//! A material is a set of pure functions of a particle's density ρ and its reference
//! density ρ′₀ (the density at which it would be stress free). History lives in the
//! particle (ρ′₀), never in the material, so the same material serves every particle.

mod elastic;
mod sirono;

pub use elastic::ElasticSolid;
pub use sirono::{ShearStrengthLaw, SironoPorous};

use serde::{Deserialize, Serialize};

/// Which branch of the equation of state a particle is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Branch {
    /// On the elastic line through ρ′₀.
    #[default]
    Elastic = 0,
    /// On the compressive cap p = Σ(ρ): plastic compaction (ρ′₀ moved up).
    Compaction = 1,
    /// On the tensile cap p = −T(ρ): plastic dilation (ρ′₀ moved down).
    Tension = 2,
}

/// Result of evaluating the equation of state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EosState {
    /// Pressure p [Pa]; positive in compression.
    pub pressure: f64,
    /// Bulk sound speed c [m/s] on the branch the state is on.
    pub sound_speed: f64,
    /// Reference density after this evaluation (moved by plastic compaction or dilation).
    pub reference_density: f64,
    /// Whether the state is elastic or on the compressive or tensile cap.
    pub branch: Branch,
}

/// The interchangeable piece: what the SPH terms need to know about a material.
pub trait Material {
    /// Initial density of undisturbed material ρ₀ [kg/m³].
    fn initial_density(&self) -> f64;
    /// Pressure, sound speed and updated reference density at density `density`, for a
    /// particle whose reference density was `reference_density`.
    fn equation_of_state(&self, density: f64, reference_density: f64) -> EosState;
    /// The pressure and sound speed of [`Material::equation_of_state`], without the new
    /// reference density: what a prediction of a sleeping particle's state needs
    /// (individual time steps), so a material may skip solving for its history.
    fn pressure_and_sound_speed(&self, density: f64, reference_density: f64) -> (f64, f64) {
        let e = self.equation_of_state(density, reference_density);
        (e.pressure, e.sound_speed)
    }
    /// Bulk modulus on the elastic line through `reference_density` [Pa].
    fn bulk_modulus(&self, reference_density: f64) -> f64;
    /// Shear modulus μ at the reference state [Pa].
    fn shear_modulus(&self, reference_density: f64) -> f64;
    /// Von Mises yield strength Y at density `density` [Pa]; infinite for none.
    fn yield_strength(&self, density: f64) -> f64;

    /// Longitudinal (P-wave) speed √((K + 4μ/3)/ρ), the Courant speed.
    fn longitudinal_wave_speed(&self, density: f64, reference_density: f64) -> f64 {
        let k = self.bulk_modulus(reference_density);
        let mu = self.shear_modulus(reference_density);
        ((k + 4.0 * mu / 3.0) / density).sqrt()
    }
}

/// The material of all bodies (a scenario's `material`), dispatched statically in the
/// hot loops.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialSpec {
    /// Sirono (2004) porous ice with plastic compaction (the study's material).
    Sirono(SironoPorous),
    /// Linear elastic(-perfectly-plastic) solid, for verification.
    Elastic(ElasticSolid),
}

impl MaterialSpec {
    /// Initial (reference) density of the bodies [kg/m³].
    pub fn initial_density(&self) -> f64 {
        match self {
            MaterialSpec::Sirono(m) => m.initial_density,
            MaterialSpec::Elastic(m) => m.density,
        }
    }
}

impl Material for MaterialSpec {
    fn initial_density(&self) -> f64 {
        match self {
            MaterialSpec::Sirono(m) => m.initial_density(),
            MaterialSpec::Elastic(m) => m.initial_density(),
        }
    }
    #[inline]
    fn equation_of_state(&self, density: f64, reference_density: f64) -> EosState {
        match self {
            MaterialSpec::Sirono(m) => m.equation_of_state(density, reference_density),
            MaterialSpec::Elastic(m) => m.equation_of_state(density, reference_density),
        }
    }
    #[inline]
    fn pressure_and_sound_speed(&self, density: f64, reference_density: f64) -> (f64, f64) {
        match self {
            MaterialSpec::Sirono(m) => m.pressure_and_sound_speed(density, reference_density),
            MaterialSpec::Elastic(m) => m.pressure_and_sound_speed(density, reference_density),
        }
    }
    #[inline]
    fn bulk_modulus(&self, reference_density: f64) -> f64 {
        match self {
            MaterialSpec::Sirono(m) => m.bulk_modulus(reference_density),
            MaterialSpec::Elastic(m) => m.bulk_modulus(reference_density),
        }
    }
    #[inline]
    fn shear_modulus(&self, reference_density: f64) -> f64 {
        match self {
            MaterialSpec::Sirono(m) => m.shear_modulus(reference_density),
            MaterialSpec::Elastic(m) => m.shear_modulus(reference_density),
        }
    }
    #[inline]
    fn yield_strength(&self, density: f64) -> f64 {
        match self {
            MaterialSpec::Sirono(m) => m.yield_strength(density),
            MaterialSpec::Elastic(m) => m.yield_strength(density),
        }
    }
}
