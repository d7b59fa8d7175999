//! Every preset parses, validates and has the parameters its name promises.

use accrete_runner::presets;
use accrete_sph::material::SironoPorous;
use accrete_sph::scenario::{MaterialSpec, Numerics, Setup};
use accrete_sph::Scenario;

/// (v, b, Σ₀, T₀, t_end, radii) read off a preset name.
fn expected(name: &str) -> (f64, f64, f64, f64, f64, [f64; 2]) {
    if name == "sirono-3to10" {
        return (10.0, 0.0, 600.0, 6000.0, 0.5, [0.3, 1.0]);
    }
    if let Some(b) = name.strip_prefix("study-v20-b") {
        return (20.0, b.parse().unwrap(), 600.0, 6000.0, 0.662, [1.0, 1.0]);
    }
    let rest = name.strip_prefix("study-v10-s").expect("a known preset family");
    let (s, t) = rest.split_once("-t").unwrap();
    (10.0, 0.0, s.parse().unwrap(), t.parse().unwrap(), 0.5, [1.0, 1.0])
}

#[test]
fn the_study_runs_and_sironos_reference_are_all_there() {
    let names: Vec<String> = presets::list().into_iter().map(|p| p.name).collect();
    let want = [
        "study-v20-b0",
        "study-v20-b0.2",
        "study-v20-b0.4",
        "study-v20-b0.8",
        "study-v20-b1.2",
        "study-v10-s600-t6000",
        "study-v10-s600-t600",
        "study-v10-s6000-t6000",
        "study-v10-s60000-t6000",
        "study-v10-s60000-t60000",
        "sirono-3to10",
    ];
    assert_eq!(names, want);
    assert!(presets::list().iter().all(|p| !p.description.is_empty()));
}

#[test]
fn every_preset_matches_its_name() {
    for info in presets::list() {
        let name = info.name.as_str();
        let text = presets::source(name).unwrap();
        let s = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(presets::get(name).as_ref(), Some(&s));
        let (v, b, sigma0, t0, t_end, radii) = expected(name);
        assert_eq!(s.name, name);
        // Exact: the values are written as decimal literals in the TOML and parsed once.
        assert_eq!(s.t_end, t_end, "{name}");
        assert_eq!(s.resolution.particles, Some(11_500), "{name}: the study's resolution");
        assert_eq!(s.resolution.spacing, None, "{name}");
        let Setup::Collision(c) = &s.setup else { panic!("{name}: not a collision") };
        assert_eq!((c.relative_speed, c.impact_parameter, c.radii), (v, b, radii), "{name}");
        let MaterialSpec::Sirono(m) = &s.material else { panic!("{name}: not the Sirono material") };
        assert_eq!((m.compressive_strength, m.tensile_strength), (sigma0, t0), "{name}");
        // Everything else is the study's material (docs/model.md §2).
        let study = SironoPorous { compressive_strength: sigma0, tensile_strength: t0, ..SironoPorous::default() };
        assert_eq!(m, &study, "{name}");
        // Production numerics with the variant chosen on the calibration set (the next test).
        assert_eq!(s.numerics, chosen_numerics(), "{name}");
    }
}

#[test]
fn resolve_overrides_and_names_bad_input() {
    let s = presets::resolve("study-v20-b0.4", Some(2000), Some(0.1)).unwrap();
    assert_eq!((s.resolution.particles, s.t_end), (Some(2000), 0.1));
    let untouched = presets::resolve("study-v20-b0.4", None, None).unwrap();
    assert_eq!(Some(untouched), presets::get("study-v20-b0.4"));

    let err = presets::resolve("study-v30-b0", None, None).unwrap_err();
    assert_eq!(err.field, "preset");
    assert!(err.problem.contains("study-v20-b0"), "lists the known presets: {}", err.problem);
    assert_eq!(presets::resolve("sirono-3to10", None, Some(-1.0)).unwrap_err().field, "t_end");
    assert_eq!(presets::resolve("sirono-3to10", Some(3), None).unwrap_err().field, "resolution.particles");
    assert_eq!(presets::get("nope"), None);
}

/// The variant chosen on the calibration set (docs/fidelity.md §4): a contact-only
/// interface between the bodies and the study's printed J₂ = S:S in the von Mises limiter,
/// everything else as the kernel's defaults.
fn chosen_numerics() -> Numerics {
    Numerics {
        body_interface: accrete_sph::scenario::BodyInterface::Compressive,
        j2_convention: accrete_sph::numerics::J2Convention::Full,
        ..Numerics::default()
    }
}

#[test]
fn presets_use_the_variant_chosen_on_the_calibration_set() {
    for p in presets::list() {
        let s = presets::get(&p.name).unwrap();
        assert_eq!(s.numerics, chosen_numerics(), "{}: no other numerics differ from the defaults", p.name);
        let MaterialSpec::Sirono(m) = &s.material else { panic!("{} is not porous", p.name) };
        assert!(m.compaction_history, "{}", p.name);
    }
}
