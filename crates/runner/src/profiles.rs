//! Run profiles: named changes to a scenario's numerics and skips, for users who want a
//! cheaper answer and know what it costs (measured in `docs/benchmarks.md`, "Profiles").
//! A profile rewrites the scenario, so what ran is recorded in the result and the hash.

use accrete_analysis::SettleThresholds;
use accrete_sph::numerics::TimeBinning;
use accrete_sph::{Scenario, SettledStop, StopRule, Symmetry};
use serde::{Deserialize, Serialize};

/// A named set of changes to a scenario.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// The scenario as written.
    #[default]
    Full,
    /// The skips that leave the outcome unchanged to within round-off or the settledness
    /// tolerances: mirror symmetry where exact, stop when settled.
    Skips,
    /// The skips plus a Courant factor of 0.6 (twice the default) and individual time
    /// steps up to 2³ global steps: for a first look at a parameter space, classes to be
    /// confirmed at `full`.
    Screening,
}

/// The screening profile's Courant factor.
pub const SCREENING_COURANT: f64 = 0.6;

/// The screening profile's individual time steps: up to 2³ global steps, no particle more
/// than one bin above a neighbour. Chosen on the calibration runs at 1000 per body
/// (docs/benchmarks.md §12): with them `screening` kept all seven classes (five without)
/// and the remnant densities within 6.5 %, 1.26× faster; they move Q, which `screening`
/// does not promise. Not in `skips`: there they turned two runs into false sticking.
pub const SCREENING_TIME_BINS: TimeBinning = TimeBinning { max_level: 3, limiter_levels: 1, pair_signal: false };

/// `--profile NAME` and the like: an unknown name lists the known ones.
impl std::str::FromStr for Profile {
    type Err = String;

    fn from_str(name: &str) -> Result<Profile, String> {
        Profile::parse(name).ok_or_else(|| {
            let known: Vec<&str> = Profile::ALL.iter().map(|p| p.name()).collect();
            format!("unknown profile `{name}`; known: {}", known.join(", "))
        })
    }
}

impl Profile {
    /// Every profile, for listings and error messages.
    pub const ALL: [Profile; 3] = [Profile::Full, Profile::Skips, Profile::Screening];

    /// The profile's name as written in files, flags and requests.
    pub fn name(&self) -> &'static str {
        match self {
            Profile::Full => "full",
            Profile::Skips => "skips",
            Profile::Screening => "screening",
        }
    }

    /// The profile called `name`, if any.
    pub fn parse(name: &str) -> Option<Profile> {
        Profile::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The tolerances of the classifier's settledness test that a stop rule sets: the run
    /// stops, and is classified, by one test.
    pub fn settle_thresholds(rule: &SettledStop) -> SettleThresholds {
        SettleThresholds {
            window_fraction: rule.window_fraction,
            speed_change_fraction: rule.speed_change_fraction,
            mass_change_fraction: rule.mass_change_fraction,
            energy_change_fraction: rule.energy_change_fraction,
        }
    }

    /// Apply to `scenario`. A stop rule the scenario already has is kept (its tolerances
    /// are the user's), as are an explicit `numerics.mirror_symmetry` and time bins.
    pub fn apply(&self, scenario: &mut Scenario) {
        if *self == Profile::Full {
            return;
        }
        scenario.numerics.symmetry = Symmetry::Auto;
        if scenario.stop.is_end_time() {
            scenario.stop = StopRule::Settled(SettledStop::default());
        }
        if *self == Profile::Screening {
            scenario.numerics.courant = SCREENING_COURANT;
            if scenario.numerics.time_bins.is_off() {
                scenario.numerics.time_bins = SCREENING_TIME_BINS;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_change_only_what_they_say() {
        let base = crate::presets::get("study-v20-b0").unwrap();
        let mut full = base.clone();
        Profile::Full.apply(&mut full);
        assert_eq!(full, base);
        let mut skips = base.clone();
        Profile::Skips.apply(&mut skips);
        assert!(skips.uses_mirror_symmetry(), "head-on equal bodies: mirror is exact");
        assert!(skips.uses_motion_plane_symmetry(), "and so is the plane of motion (hcp)");
        assert_eq!(skips.stop, StopRule::Settled(SettledStop::default()));
        assert_eq!(skips.numerics.courant, base.numerics.courant);
        assert!(skips.numerics.time_bins.is_off(), "skips keeps the global step");
        let mut screening = base.clone();
        Profile::Screening.apply(&mut screening);
        assert_eq!(screening.numerics.courant, SCREENING_COURANT);
        assert_eq!(screening.numerics.time_bins, SCREENING_TIME_BINS);
        let mut own_bins = base.clone();
        own_bins.numerics.time_bins = TimeBinning { max_level: 2, limiter_levels: 2, pair_signal: false };
        Profile::Screening.apply(&mut own_bins);
        assert_eq!(
            own_bins.numerics.time_bins,
            TimeBinning { max_level: 2, limiter_levels: 2, pair_signal: false },
            "the user's bins stay"
        );
        let mut oblique = crate::presets::get("study-v20-b0.8").unwrap();
        Profile::Screening.apply(&mut oblique);
        assert!(!oblique.uses_mirror_symmetry(), "b > 0: no contact-plane mirror");
        assert!(oblique.uses_motion_plane_symmetry(), "b > 0: the plane of motion is still exact");
        oblique.validate().unwrap();
        for p in Profile::ALL {
            assert_eq!(Profile::parse(p.name()), Some(p));
        }
        assert_eq!(Profile::parse("fast"), None);
    }

    /// The stop rule's default tolerances are the classifier's: `SettledStop` (kernel
    /// crate) and `SettleThresholds` (analysis crate) write them down separately.
    #[test]
    fn the_default_stop_rule_is_the_classifier_s_test() {
        assert_eq!(Profile::settle_thresholds(&SettledStop::default()), SettleThresholds::default());
    }
}
