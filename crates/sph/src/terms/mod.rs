//! The physical terms, one file each, and the loop that evaluates them.

pub mod artificial_viscosity;
pub mod continuity;
pub mod momentum;
pub mod plasticity;
pub mod stress_rate;
pub mod velocity_gradient;

mod force;
mod gradient;
mod lanes;
mod rates;
#[cfg(test)]
mod reference;

pub use force::force_pass;
pub use gradient::gradient_pass;
pub use lanes::Lane;
pub use rates::{evaluate_rates, InterfaceRule, ParticleRates, StageInput, TermsConfig};
