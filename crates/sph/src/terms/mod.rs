//! The physical terms, one file each, and the loop that evaluates them.

pub mod artificial_viscosity;
pub mod continuity;
pub mod momentum;
pub mod plasticity;
pub mod stress_rate;
pub mod velocity_gradient;

mod pairs;
mod rates;

pub use rates::{evaluate_rates, force_pass, gradient_pass, InterfaceRule, ParticleRates, StageInput, TermsConfig};
