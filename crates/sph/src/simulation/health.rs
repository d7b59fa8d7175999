//! Failure detection after each step: non-finite values, a runaway density and energy the
//! numerics created, each a typed [`FailureKind`] with the last diagnostics.

use super::{FailureKind, Simulation, SimulationError};
use crate::diagnostics;

/// How far the kinetic energy may exceed the energy put in before the run fails
/// ([`FailureKind::EnergyGain`]), as a fraction of it. Bodies start unstressed, so their
/// kinetic energy can only fall (into strain energy and heat): over the published maps'
/// runs it stayed at least 1e-5 below its initial value at every sample after contact
/// (`docs/benchmarks.md` §15.1), so a tenth more is energy the numerics created.
pub const ENERGY_GAIN_LIMIT: f64 = 0.1;

impl Simulation {
    #[allow(clippy::result_large_err, reason = "a failure carries the last diagnostics by value; it ends the run")]
    pub(super) fn check_health(&self) -> Result<(), SimulationError> {
        let d = &self.latest;
        let sums_finite = d.kinetic_energy.is_finite()
            && d.momentum.iter().chain(&d.angular_momentum).all(|x| x.is_finite())
            && d.density_max.is_finite()
            && d.density_min.is_finite()
            && d.deviatoric_stress_max.is_finite();
        if !sums_finite || !self.dt.is_finite() {
            let detail = match diagnostics::first_non_finite(&self.particles) {
                Some((i, field)) => format!("{field} of particle {} is not finite", self.particles.id[i]),
                None => format!("a diagnostic sum or the next time step ({}) is not finite", self.dt),
            };
            return Err(self.failure(FailureKind::NonFinite, detail));
        }
        if self.energy_in > 0.0 && d.kinetic_energy > (1.0 + ENERGY_GAIN_LIMIT) * self.energy_in {
            return Err(self.failure(
                FailureKind::EnergyGain,
                format!(
                    "kinetic energy {:.4e} J exceeds the energy put in, {:.4e} J, by {:.1} % (limit {:.0} %): \
                     energy created by a numerical instability",
                    d.kinetic_energy,
                    self.energy_in,
                    100.0 * (d.kinetic_energy / self.energy_in - 1.0),
                    100.0 * ENERGY_GAIN_LIMIT
                ),
            ));
        }
        let rho0 = self.material.initial_density();
        let limit = self.numerics.density_runaway_factor * rho0;
        if d.density_min <= 0.0 || d.density_max > limit {
            return Err(self.failure(
                FailureKind::RunawayDensity,
                format!(
                    "density range [{:.4e}, {:.4e}] kg/m³ left (0, {limit:.4e}] (numerics.density_runaway_factor × ρ₀)",
                    d.density_min, d.density_max
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn failure(&self, kind: FailureKind, message: String) -> SimulationError {
        SimulationError { kind, message, step: self.step, time: self.time, diagnostics: self.latest.clone() }
    }
}
