//! Work a scene does not need, as scenario options: mirror symmetry wherever it is exact
//! (`numerics.symmetry = "auto"`) and ending the run once its outcome has settled
//! (`stop = { when = "settled" }`). Both are part of the scenario, so of its content hash.
//!
//! The kernel only holds the stop rule; the runner applies it, with the same settledness
//! test the outcome classifier uses, so a run that stopped as settled is classified as
//! settled.

use serde::{Deserialize, Serialize};

use crate::scenario::{Scenario, ScenarioError, Setup};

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
    pub fn is_end_time(&self) -> bool {
        *self == StopRule::EndTime
    }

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
    pub window_fraction: f64,
    pub speed_change_fraction: f64,
    pub mass_change_fraction: f64,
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

impl Scenario {
    /// Whether the run simulates body 0 against its mirror image: demanded by
    /// `numerics.mirror_symmetry` or chosen by `numerics.symmetry = "auto"` where exact.
    pub fn uses_mirror_symmetry(&self) -> bool {
        self.numerics.mirror_symmetry || (self.numerics.symmetry == Symmetry::Auto && self.mirror_problem().is_none())
    }

    /// Why mirror symmetry would not reproduce this scenario, if it would not.
    pub fn mirror_problem(&self) -> Option<&'static str> {
        match &self.setup {
            Setup::Collision(c) if c.impact_parameter == 0.0 && c.radii[0] == c.radii[1] => {}
            _ => return Some("needs a head-on collision (impact_parameter = 0) of equal radii"),
        }
        if self.resolution.jitter > 0.0 {
            return Some("cannot be combined with resolution.jitter (not mirror-symmetric)");
        }
        if self.numerics.corrected_momentum {
            return Some("is not supported together with numerics.corrected_momentum yet");
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builders;

    fn head_on() -> Scenario {
        builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.0, 0.03)
    }

    /// `auto` mirrors exactly the scenarios `mirror_symmetry = true` accepts, and is never
    /// an error elsewhere (it falls back to simulating every body).
    #[test]
    fn auto_mirrors_only_where_exact() {
        let mut s = head_on();
        assert!(!s.uses_mirror_symmetry(), "off by default");
        s.numerics.symmetry = Symmetry::Auto;
        assert!(s.uses_mirror_symmetry());
        let mut oblique = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.4, 0.03);
        oblique.numerics.symmetry = Symmetry::Auto;
        let mut unequal = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 0.3], 10.0, 0.0, 0.03);
        unequal.numerics.symmetry = Symmetry::Auto;
        let mut jittered = s.clone();
        jittered.resolution.jitter = 0.1;
        let mut corrected = s.clone();
        corrected.numerics.corrected_momentum = true;
        for (name, case) in [("oblique", &oblique), ("unequal", &unequal), ("jittered", &jittered), ("corrected", &corrected)]
        {
            assert!(!case.uses_mirror_symmetry(), "{name}");
            case.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut demanded = case.clone();
            demanded.numerics.mirror_symmetry = true;
            assert_eq!(demanded.validate().unwrap_err().field, "numerics.mirror_symmetry", "{name}");
        }
    }

    /// Off and end-time are not written, so scenarios without them keep their content
    /// hash; the settled rule is written with every tolerance.
    #[test]
    fn defaults_are_not_serialised_and_tolerances_are() {
        let s = head_on();
        let text = serde_json::to_string(&s).unwrap();
        assert!(!text.contains("symmetry\":") && !text.contains("\"stop\""), "{text}");
        let mut stopping = s.clone();
        stopping.stop = StopRule::Settled(SettledStop::default());
        let value = serde_json::to_value(&stopping).unwrap();
        assert_eq!(value["stop"]["when"], "settled");
        assert_eq!(value["stop"]["energy_change_fraction"], 0.005);
        let back: Scenario = serde_json::from_value(value).unwrap();
        assert_eq!(back, stopping);
        let toml = "t_end = 0.1\nstop = { when = \"settled\", min_fraction = 0.5 }\n[material]\nkind = \"sirono\"\n\
                    [setup]\nkind = \"collision\"\nradii = [1.0, 1.0]\nrelative_speed = 20.0\n[resolution]\nparticles = 300\n";
        let parsed = Scenario::from_toml_str(toml).unwrap();
        assert_eq!(parsed.stop.settled().unwrap().min_fraction, 0.5);
        assert_eq!(parsed.stop.settled().unwrap().window_fraction, 0.2, "unnamed tolerances take the defaults");
    }

    #[test]
    fn stop_tolerances_are_validated_by_name() {
        for (field, bad) in [("window_fraction", 0.9), ("min_fraction", 0.0), ("energy_change_fraction", f64::NAN)] {
            let mut s = head_on();
            let mut rule = SettledStop::default();
            match field {
                "window_fraction" => rule.window_fraction = bad,
                "min_fraction" => rule.min_fraction = bad,
                _ => rule.energy_change_fraction = bad,
            }
            s.stop = StopRule::Settled(rule);
            assert_eq!(s.validate().unwrap_err().field, format!("stop.{field}"));
        }
    }
}
