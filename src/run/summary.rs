//! The summary table printed at the end of `accrete run`.
//!
//! It reads the serialised result (the same JSON as `result.json`), so what the table
//! shows is exactly what the file holds; rows whose keys a result lacks are left out.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

/// Value at a dotted path such as `outcome.evidence.largest_mass_fraction`.
fn get<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |v, key| v.get(key))
}

fn num(v: &Value, path: &str) -> Option<f64> {
    get(v, path).and_then(Value::as_f64)
}

/// A number with four significant digits, in exponent form when very large or small.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.as_f64().map(fmt_num).unwrap_or_else(|| n.to_string()),
        other => other.to_string(),
    }
}

struct Table {
    rows: Vec<(String, String)>,
}

impl Table {
    fn row(&mut self, key: &str, value: impl Into<String>) {
        self.rows.push((key.to_string(), value.into()));
    }

    fn render(&self) -> String {
        let width = self.rows.iter().map(|(k, _)| k.chars().count()).max().unwrap_or(0);
        let mut out = String::new();
        for (k, v) in &self.rows {
            let _ = writeln!(out, "  {k:<width$}  {v}");
        }
        out
    }
}

/// The table for a finished run (`result`) or a failure (`failure.json`'s value).
pub fn table(name: &str, result: &Value, out: &Path, files: &[String]) -> String {
    let mut t = Table { rows: vec![] };
    t.row("run", name);
    if let Some(kind) = get(result, "kind").filter(|_| get(result, "q").is_none()) {
        t.row("FAILED", text(kind));
        for key in ["message", "step", "time"] {
            if let Some(v) = get(result, key) {
                t.row(key, text(v));
            }
        }
    }
    if let Some(q) = num(result, "q") {
        t.row("Q = E_kin(end)/E_kin(start)", fmt_num(q));
    }
    if let Some(class) = get(result, "outcome.class") {
        let mut s = text(class);
        for key in ["outcome.sub_label", "outcome.sublabel", "outcome.label"] {
            if let Some(v) = get(result, key).filter(|v| !v.is_null()) {
                let _ = write!(s, " ({})", text(v));
                break;
            }
        }
        t.row("outcome", s);
    }
    if let Some(Value::Object(evidence)) = get(result, "outcome.evidence") {
        for (k, v) in evidence {
            if v.is_number() || v.is_string() || v.is_boolean() {
                t.row(&format!("  {}", k.replace('_', " ")), text(v));
            }
        }
    }
    if let Some(Value::Array(fragments)) = get(result, "fragments") {
        t.row("fragments", fragments.len().to_string());
        for (k, f) in fragments.iter().take(3).enumerate() {
            let mut s = String::new();
            if let Some(n) = get(f, "particles").or_else(|| get(f, "particle_count")) {
                let _ = write!(s, "{} particles", text(n));
            }
            if let Some(m) = num(f, "mass") {
                let _ = write!(s, ", {} kg", fmt_num(m));
            }
            if let Some(d) = num(f, "density_mean").or_else(|| num(f, "mean_density")) {
                let _ = write!(s, ", mean ρ {} g/cm³", fmt_num(d / 1000.0));
            }
            t.row(&format!("  #{}", k + 1), s);
        }
    }
    let d = "diagnostics";
    for (key, label, unit) in [
        ("steps", "steps", ""),
        ("particles", "particles", ""),
        ("contact_time", "first contact", " s"),
        ("final_time", "simulated time", " s"),
        ("wall_seconds", "wall time", " s"),
        ("particle_steps_per_second", "particle-steps/s", ""),
        ("momentum_drift", "momentum drift", ""),
        ("angular_momentum_drift", "angular momentum drift", ""),
    ] {
        if let Some(v) = get(result, &format!("{d}.{key}")).filter(|v| !v.is_null() && !v.is_object()) {
            t.row(label, format!("{}{unit}", text(v)));
        }
    }
    t.row("output", out.display().to_string());
    for f in files {
        t.row("", f.clone());
    }
    t.render()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_with_four_significant_digits() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(0.0026789), "0.002679");
        assert_eq!(fmt_num(12.3456), "12.35");
        assert_eq!(fmt_num(1234.4), "1234");
        assert_eq!(fmt_num(2.5e-7), "2.500e-7");
    }

    #[test]
    fn table_shows_q_outcome_and_fragments() {
        let v = serde_json::json!({
            "q": 0.0021,
            "outcome": {"class": "bouncing", "evidence": {"largest_mass_fraction": 0.5}},
            "fragments": [{"particles": 10, "mass": 418.0}, {"particles": 9, "mass": 400.0}],
            "diagnostics": {"steps": 120, "wall_seconds": 1.5, "particle_steps_per_second": 4.0e5}
        });
        let s = table("demo", &v, Path::new("/tmp/x"), &["result.json".into()]);
        for needle in ["demo", "0.002100", "bouncing", "largest mass fraction", "fragments", "418.0 kg", "120", "result.json"] {
            assert!(s.contains(needle), "{needle:?} missing in\n{s}");
        }
    }
}
