//! What identifies a run: the code and model versions and the content hash of its scenario.

use std::fmt::Write as _;

use accrete_sph::Scenario;
use serde_json::Value;
use sha2::{Digest, Sha256};

/// The crate version plus the git commit it was built from, e.g. `0.1.0+3f2a9c1` or
/// `0.1.0+3f2a9c1-dirty` (tracked files modified); `0.1.0+unknown` when built without git.
pub fn code_version() -> &'static str {
    env!("ACCRETE_CODE_VERSION")
}

/// A hash of the source of the crates that compute a result (kernel, analysis, runner),
/// e.g. `m-3f2a9c1d0b7e6a54`; see `build.rs`. Commits that leave those sources alone keep it.
pub fn model_version() -> &'static str {
    env!("ACCRETE_MODEL_VERSION")
}

/// Hex SHA-256 of the scenario's canonical JSON followed by a newline and the model
/// version. Two runs with the same hash ran the same physics with the same model code,
/// whatever else changed between their commits (the service, docs, figures): a stored
/// result stays valid until the kernel, the analysis or the runner changes.
///
/// The scenario is serialised with every default written out (so `t_end = 1` and a
/// document spelling out all defaults hash alike), object keys sorted and no whitespace;
/// numbers use serde_json's shortest round-trip form. The free-form `name` is part of the
/// scenario and so of the hash.
pub fn scenario_hash(scenario: &Scenario) -> String {
    let mut hasher = Sha256::new();
    hasher.update(canonical_json(scenario).as_bytes());
    hasher.update(b"\n");
    hasher.update(model_version().as_bytes());
    hasher.finalize().iter().fold(String::with_capacity(64), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The scenario as compact JSON with object keys sorted at every level.
pub fn canonical_json(scenario: &Scenario) -> String {
    let value = serde_json::to_value(scenario).expect("a scenario always serialises");
    let mut out = String::new();
    write_sorted(&value, &mut out);
    out
}

/// Writes `value` with sorted keys by hand: serde_json's map keeps insertion order when
/// any crate in the build enables its `preserve_order` feature, so its own order is not a
/// canonical form.
fn write_sorted(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (k, key) in keys.into_iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(key.clone()).to_string());
                out.push(':');
                write_sorted(&map[key], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                write_sorted(item, out);
            }
            out.push(']');
        }
        leaf => out.push_str(&leaf.to_string()),
    }
}
