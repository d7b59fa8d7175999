//! Work a scene does not need, as scenario options: mirror symmetry wherever it is exact
//! (`numerics.symmetry = "auto"`) and ending the run once its outcome has settled
//! (`stop = { when = "settled" }`). Both are part of the scenario, so of its content hash.
//!
//! The kernel only holds the stop rule; the runner applies it, with the same settledness
//! test the outcome classifier uses, so a run that stopped as settled is classified as
//! settled.

use serde::{Deserialize, Serialize};

use crate::validate::ScenarioError;

/// Whether to simulate a head-on collision of equal bodies as one body against its mirror
/// image (`numerics.mirror_symmetry = true` demands it and fails where it is not exact).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Simulate every body.
    #[default]
    Off,
    /// Mirror symmetry where it is exact (head-on, equal radii, no jitter, the study's
    /// momentum equation); every body elsewhere.
    Auto,
}

impl Symmetry {
    /// Whether every body is simulated (the default, left out of a written scenario).
    pub fn is_off(&self) -> bool {
        *self == Symmetry::Off
    }
}

/// When the run ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "when", rename_all = "snake_case", deny_unknown_fields)]
pub enum StopRule {
    /// At `t_end` after first contact.
    #[default]
    EndTime,
    /// As soon as the outcome has settled (checked at the classifier's motion samples,
    /// every `t_end`/20 after contact), at the latest at `t_end`.
    Settled(SettledStop),
}

impl StopRule {
    /// Whether the run goes on to `t_end` (the default, left out of a written scenario).
    pub fn is_end_time(&self) -> bool {
        *self == StopRule::EndTime
    }

    /// The settledness test's tolerances, if the run stops once settled.
    pub fn settled(&self) -> Option<&SettledStop> {
        match self {
            StopRule::Settled(s) => Some(s),
            StopRule::EndTime => None,
        }
    }
}

/// The settledness test's tolerances (the outcome classifier uses the same ones for a run
/// with this rule) and the earliest stop. Over the window — the last `window_fraction` of
/// the time since contact — the parts' relative speed may change by at most
/// `speed_change_fraction` of the impact speed, the two largest fragments' mass fractions
/// by `mass_change_fraction`, the kinetic energy fall by `energy_change_fraction` of the
/// initial one, and the parts may not join or part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SettledStop {
    /// Length of the window as a fraction of the time since contact (at most ½).
    pub window_fraction: f64,
    /// Largest change of the parts' relative speed over the window, over the impact speed.
    pub speed_change_fraction: f64,
    /// Largest change of the two largest fragments' mass fractions over the window.
    pub mass_change_fraction: f64,
    /// Largest fall of the kinetic energy over the window, over the initial kinetic energy.
    pub energy_change_fraction: f64,
    /// Never stop before this fraction of `t_end` after contact.
    pub min_fraction: f64,
}

impl Default for SettledStop {
    /// The classifier's default tolerances; the earliest stop at a quarter of `t_end`,
    /// where the window holds two samples.
    fn default() -> Self {
        SettledStop {
            window_fraction: 0.2,
            speed_change_fraction: 0.02,
            mass_change_fraction: 0.01,
            energy_change_fraction: 0.005,
            min_fraction: 0.25,
        }
    }
}

impl SettledStop {
    pub(crate) fn validate(&self) -> Result<(), ScenarioError> {
        let fraction = |field: &str, value: f64, upper: f64| {
            if value.is_finite() && value > 0.0 && value <= upper {
                Ok(())
            } else {
                Err(ScenarioError::new(format!("stop.{field}"), format!("must be in (0, {upper}], got {value}")))
            }
        };
        fraction("window_fraction", self.window_fraction, 0.5)?;
        fraction("speed_change_fraction", self.speed_change_fraction, 1.0)?;
        fraction("mass_change_fraction", self.mass_change_fraction, 1.0)?;
        fraction("energy_change_fraction", self.energy_change_fraction, 1.0)?;
        fraction("min_fraction", self.min_fraction, 1.0)
    }
}
