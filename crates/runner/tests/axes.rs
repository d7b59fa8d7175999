//! Sweep axes set the field they name, and errors name the field.

use accrete_runner::{axes, presets};
use accrete_sph::scenario::{MaterialSpec, Setup};

fn base() -> accrete_sph::Scenario {
    presets::get("study-v20-b0").unwrap()
}

fn collision(s: &accrete_sph::Scenario) -> &accrete_sph::scenario::Collision {
    match &s.setup {
        Setup::Collision(c) => c,
        _ => unreachable!("the presets are collisions"),
    }
}

#[test]
fn short_names_set_the_study_parameters() {
    let mut s = base();
    axes::apply(&mut s, "sigma0", 6000.0).unwrap();
    axes::apply(&mut s, "t0", 60000.0).unwrap();
    axes::apply(&mut s, "b", 0.8).unwrap();
    axes::apply(&mut s, "v", 10.0).unwrap();
    let MaterialSpec::Sirono(m) = &s.material else { unreachable!() };
    assert_eq!((m.compressive_strength, m.tensile_strength), (6000.0, 60000.0));
    assert_eq!((collision(&s).impact_parameter, collision(&s).relative_speed), (0.8, 10.0));

    s.resolution.spacing = Some(0.1);
    axes::apply(&mut s, "particles", 4000.0).unwrap();
    assert_eq!((s.resolution.particles, s.resolution.spacing), (Some(4000), None), "the count takes effect");
}

#[test]
fn dotted_paths_reach_any_numeric_field() {
    let mut s = base();
    axes::apply(&mut s, "t_end", 0.25).unwrap();
    axes::apply(&mut s, "material.bulk_modulus", 1.2e6).unwrap();
    axes::apply(&mut s, "setup.radii[0]", 0.5).unwrap();
    axes::apply(&mut s, "setup.radii.1", 0.75).unwrap();
    axes::apply(&mut s, "numerics.artificial_viscosity.alpha", 0.5).unwrap();
    axes::apply(&mut s, "numerics.correction_tensor", 0.0).unwrap();
    axes::apply(&mut s, "numerics.reorder_interval", 20.0).unwrap();
    axes::apply(&mut s, "resolution.spacing", 0.05).unwrap();
    assert_eq!(s.t_end, 0.25);
    let MaterialSpec::Sirono(m) = &s.material else { unreachable!() };
    assert_eq!(m.bulk_modulus, 1.2e6);
    assert_eq!(collision(&s).radii, [0.5, 0.75]);
    assert_eq!(s.numerics.artificial_viscosity.alpha, 0.5);
    assert!(!s.numerics.correction_tensor);
    assert_eq!(s.numerics.reorder_interval, 20);
    assert_eq!(s.resolution.spacing, Some(0.05));
}

#[test]
fn errors_name_the_field_and_leave_the_scenario_alone() {
    let original = base();
    let mut s = original.clone();
    let cases = [
        ("material.no_such_thing", 1.0, "material.no_such_thing"),
        ("setup.radii[2]", 1.0, "setup.radii[2]"),
        ("b", 5.0, "setup.impact_parameter"),      // beyond the sum of the radii
        ("v", -1.0, "setup.relative_speed"),       // validation
        ("setup.radii[1]", 0.0, "setup.radii[1]"), // validation
        ("numerics.reorder_interval", 2.5, "numerics.reorder_interval"), // not whole
        ("numerics.correction_tensor", 0.5, "numerics.correction_tensor"), // not 0/1
        ("setup.kind", 1.0, "setup.kind"),         // not numeric
        ("t_end", f64::NAN, "t_end"),
    ];
    for (axis, value, field) in cases {
        let err = axes::apply(&mut s, axis, value).unwrap_err();
        assert_eq!(err.field, field, "{axis} = {value}: {err}");
        assert_eq!(s, original, "{axis}: a failed apply changes nothing");
    }
    let err =
        axes::apply(&mut s, "setup.radii[0]", 1.0).map(|_| ()).and_then(|_| axes::apply(&mut s, "setup.radii[x]", 1.0));
    assert_eq!(err.unwrap_err().field, "setup.radii[x]");
}

/// Every axis of the table sets the field it names, and labels carry their units.
#[test]
fn the_axis_table_names_real_fields() {
    let s = base();
    for a in axes::AXES {
        axes::check_name(&s, a.name).unwrap_or_else(|e| panic!("{}: {e}", a.name));
        axes::check_name(&s, a.path).unwrap_or_else(|e| panic!("{}: {e}", a.path));
        assert_eq!(axes::canonical_path(a.name), a.path, "{}", a.name);
        assert_eq!(axes::info(a.path), Some(a), "found by its path too");
    }
    assert_eq!(axes::axis_label("v"), "impact speed v [m/s]");
    assert_eq!(axes::axis_label("setup.impact_parameter"), "impact parameter b [m]");
    assert_eq!(axes::axis_label("particles"), "particles in the larger body", "a count has no unit");
    assert_eq!(axes::axis_label("numerics.cfl"), "numerics.cfl", "outside the table: as named");
}
