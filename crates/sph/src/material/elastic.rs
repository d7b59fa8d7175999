//! Linear elastic(-perfectly-plastic) solid, for verification against analytic results.

use serde::{Deserialize, Serialize};

use super::{Branch, EosState, Material};
use crate::validate::{non_negative, positive, ScenarioError};

/// p = K (ρ/ρ₀ − 1), constant μ, optional constant von Mises yield strength.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElasticSolid {
    /// ρ₀ [kg/m³].
    pub density: f64,
    /// K [Pa].
    pub bulk_modulus: f64,
    /// μ [Pa].
    pub shear_modulus: f64,
    /// Y [Pa]; none means purely elastic.
    #[serde(default)]
    pub yield_strength: Option<f64>,
}

impl ElasticSolid {
    pub(crate) fn validate(&self, at: &str) -> Result<(), ScenarioError> {
        positive(&format!("{at}.density"), self.density)?;
        positive(&format!("{at}.bulk_modulus"), self.bulk_modulus)?;
        non_negative(&format!("{at}.shear_modulus"), self.shear_modulus)?;
        if let Some(y) = self.yield_strength {
            positive(&format!("{at}.yield_strength"), y)?;
        }
        Ok(())
    }
}

impl Material for ElasticSolid {
    fn initial_density(&self) -> f64 {
        self.density
    }
    fn equation_of_state(&self, density: f64, _reference_density: f64) -> EosState {
        EosState {
            pressure: self.bulk_modulus * (density / self.density - 1.0),
            sound_speed: (self.bulk_modulus / self.density).sqrt(),
            reference_density: self.density,
            branch: Branch::Elastic,
        }
    }
    fn bulk_modulus(&self, _reference_density: f64) -> f64 {
        self.bulk_modulus
    }
    fn shear_modulus(&self, _reference_density: f64) -> f64 {
        self.shear_modulus
    }
    fn yield_strength(&self, _density: f64) -> f64 {
        self.yield_strength.unwrap_or(f64::INFINITY)
    }
}
