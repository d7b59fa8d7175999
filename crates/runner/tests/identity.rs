//! Code version and scenario content hash.

use accrete_runner::{canonical_json, code_version, model_version, presets, scenario_hash};
use accrete_sph::Scenario;

#[test]
fn code_version_is_the_crate_version_plus_a_build() {
    let v = code_version();
    let (crate_version, build) = v.split_once('+').expect("VERSION+BUILD");
    assert_eq!(crate_version, env!("CARGO_PKG_VERSION"));
    let sha = build.strip_suffix("-dirty").unwrap_or(build);
    assert!(sha == "unknown" || (sha.len() == 7 && sha.chars().all(|c| c.is_ascii_hexdigit())), "{v}");
}

#[test]
fn model_version_is_a_hash_of_the_model_sources() {
    let m = model_version();
    let hex = m.strip_prefix("m-").expect("m-HEX");
    assert_eq!(hex.len(), 16, "{m}");
    assert!(hex.chars().all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase()), "{m}");
    // The key of a stored result is the scenario plus the model version, not the commit.
    use sha2::{Digest, Sha256};
    let s = presets::get("study-v20-b0").unwrap();
    let expected = Sha256::digest(format!("{}\n{m}", canonical_json(&s)).as_bytes());
    let expected: String = expected.iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(scenario_hash(&s), expected);
}

#[test]
fn hash_ignores_how_defaults_were_written_but_not_the_physics() {
    let minimal = Scenario::from_toml_str(
        r#"
        t_end = 0.5
        [material]
        kind = "sirono"
        [setup]
        kind = "collision"
        radii = [1.0, 1.0]
        relative_speed = 10.0
        [numerics]
        body_interface = { kind = "compressive" }
        j2_convention = "full"
        "#,
    )
    .unwrap();
    // The same scenario with every default spelled out, via its own TOML.
    let spelled_out = Scenario::from_toml_str(&minimal.to_toml_string()).unwrap();
    let h = scenario_hash(&minimal);
    assert_eq!(h.len(), 64);
    assert!(h.chars().all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase()));
    assert_eq!(h, scenario_hash(&spelled_out));

    let mut faster = minimal.clone();
    accrete_runner::axes::apply(&mut faster, "v", 10.000001).unwrap();
    assert_ne!(h, scenario_hash(&faster));
    // Preset 10 m/s head-on (with the presets' contact-only interface and J₂) differs from
    // `minimal` only in its name: a different hash.
    let preset = presets::get("study-v10-s600-t6000").unwrap();
    let mut renamed = preset.clone();
    renamed.name = String::new();
    assert_eq!(scenario_hash(&renamed), h, "same physics, same (empty) name");
    assert_ne!(scenario_hash(&preset), h);
}

#[test]
fn canonical_json_sorts_keys_at_every_level() {
    // The struct declares name, t_end, material, setup, ... and the material's fields start
    // with initial_density: sorted output differs from declaration order at both levels.
    let s = presets::get("study-v20-b0").unwrap();
    let text = canonical_json(&s);
    assert!(!text.contains(": ") && !text.contains(", ") && !text.contains('\n'), "compact: {text}");
    let in_order = |keys: &[&str]| {
        let at: Vec<usize> = keys.iter().map(|k| text.find(&format!("\"{k}\":")).expect(k)).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{keys:?} out of order in {text}");
    };
    in_order(&["material", "name", "numerics", "resolution", "setup", "t_end"]);
    in_order(&["bulk_modulus", "compressive_strength", "initial_density", "shear_modulus_ratio", "tensile_strength"]);
    in_order(&["acceleration_factor", "artificial_viscosity", "correction_tensor", "courant", "dt_floor"]);
    assert!(text.starts_with("{\"material\":{\"bulk_modulus\":"), "{text}");
}
