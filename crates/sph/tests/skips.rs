//! The skips as scenario options (`numerics.symmetry = "auto"`, `stop`): where mirror
//! symmetry is chosen, how the options serialise (defaults not written, so old scenarios
//! keep their hash) and that bad tolerances are refused by name.

use accrete_sph::builders;
use accrete_sph::{Scenario, SettledStop, StopRule, Symmetry};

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
    for (name, case) in
        [("oblique", &oblique), ("unequal", &unequal), ("jittered", &jittered), ("corrected", &corrected)]
    {
        assert!(!case.uses_mirror_symmetry(), "{name}");
        case.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut demanded = case.clone();
        demanded.numerics.mirror_symmetry = true;
        assert_eq!(demanded.validate().unwrap_err().field, "numerics.mirror_symmetry", "{name}");
    }
}

/// `auto` also mirrors across the plane of motion wherever that is exact: every two-sphere
/// collision on the hcp lattice (head-on, oblique, unequal radii), not on fcc, not with
/// jitter, and never when the option is off.
#[test]
fn auto_uses_the_plane_of_motion_only_where_exact() {
    let mut s = head_on();
    assert!(!s.uses_motion_plane_symmetry(), "off by default");
    s.numerics.mirror_symmetry = true;
    assert!(!s.uses_motion_plane_symmetry(), "mirror_symmetry = true asks for the contact plane alone");
    let auto = |mut s: Scenario| {
        s.numerics.symmetry = Symmetry::Auto;
        s
    };
    for (name, b, radii) in [("head-on", 0.0, [1.0, 1.0]), ("oblique", 0.4, [1.0, 1.0]), ("unequal", 0.3, [1.0, 0.3])] {
        let case = auto(builders::collision(builders::sirono(600.0, 6000.0), 300, radii, 10.0, b, 0.03));
        assert!(case.uses_motion_plane_symmetry(), "{name}");
    }
    let mut fcc = auto(head_on());
    fcc.resolution.lattice = accrete_sph::scenario::Lattice::Fcc;
    let mut jittered = auto(head_on());
    jittered.resolution.jitter = 0.1;
    for (name, case) in [("fcc", &fcc), ("jittered", &jittered)] {
        assert!(case.motion_plane_problem().is_some() && !case.uses_motion_plane_symmetry(), "{name}");
        case.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert!(fcc.uses_mirror_symmetry(), "fcc keeps the contact plane");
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
