//! The summary table printed at the end of `accrete run`: the numbers of `result.json` a
//! reader looks at first (Q, outcome and why, remnants and their densities, cost, drifts).

use std::fmt::Write as _;
use std::path::Path;

use accrete_runner::{RunFailure, RunResult};

/// A number with four significant digits, in exponent form when very large or small.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if !x.is_finite() {
        format!("{x}")
    } else if !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

fn g_cm3(kg_m3: f64) -> String {
    format!("{:.4} g/cm³", kg_m3 / 1000.0)
}

#[derive(Default)]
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
            let pad = width - k.chars().count();
            let _ = writeln!(out, "  {k}{}  {v}", " ".repeat(pad));
        }
        out
    }
}

fn footer(t: &mut Table, out: &Path, files: &[String]) {
    t.row("output", out.display().to_string());
    for f in files {
        t.row("", f.clone());
    }
}

/// The table for a finished run.
pub fn result_table(name: &str, r: &RunResult, out: &Path, files: &[String]) -> String {
    let mut t = Table::default();
    let d = &r.diagnostics;
    t.row("run", format!("{name}  (accrete {}, scenario {})", r.code_version, short_hash(&r.scenario_hash)));
    t.row("particles", format!("{} on {} thread(s)", d.particles, d.threads));
    let dissipated = if d.energy.initial_kinetic_energy > 0.0 {
        format!("  ({:.2} % of E_kin dissipated)", 100.0 * d.energy.dissipated / d.energy.initial_kinetic_energy)
    } else {
        String::new()
    };
    t.row("Q = E_kin(end)/E_kin(start)", format!("{}{dissipated}", fmt_num(r.q)));
    outcome_rows(&mut t, r);
    fragment_rows(&mut t, r);
    cost_rows(&mut t, r);
    footer(&mut t, out, files);
    t.render()
}

/// The outcome, why, and the evidence a reader checks first.
fn outcome_rows(t: &mut Table, r: &RunResult) {
    let o = &r.outcome;
    t.row("outcome", format!("{} ({})", o.class.as_str(), o.sub_label.as_str().replace('_', " ")));
    if !o.reason.is_empty() {
        t.row("  because", o.reason.clone());
    }
    let e = &o.evidence;
    t.row("  M1/M, M2/M", format!("{:.4}, {:.4}", e.largest_fraction, e.second_fraction));
    if let Some(v) = e.relative_speed {
        let ratio = e.relative_speed_ratio.map(|q| format!(" ({} of impact speed)", fmt_num(q))).unwrap_or_default();
        t.row("  relative speed", format!("{} m/s{ratio}", fmt_num(v)));
    }
    t.row("  debris", format!("{:.3} % of the mass", 100.0 * e.debris_fraction));
    if let Some(s) = &e.shape {
        t.row(
            "  shape of the union",
            format!(
                "waist {:.2} spacings deep (neck radius {:.3} m, section {:.3} m): {}",
                s.waist_depth_spacings,
                s.neck_radius,
                s.section_radius,
                if s.one_body { "one body" } else { "two bodies" }
            ),
        );
    }
    if let Some(p) = &e.contact_probe {
        let held = if e.contact_held == Some(true) { "held" } else { "did not hold" };
        t.row("  test pull", format!("{:.3} m/s, separated at {:.3} m/s: {held}", p.pull_speed, p.separation_speed));
    }
    if o.class == accrete_analysis::OutcomeClass::Unresolved || o.settled == Some(false) {
        t.row("  provisional", "the outcome was still changing at the end (see settledness in result.json)");
    }
}

/// Restitution, the fragment census and the remnants with their densities.
fn fragment_rows(t: &mut Table, r: &RunResult) {
    if let Some(c) = r.restitution {
        t.row("restitution", fmt_num(c));
    }
    let c = &r.fragment_counts;
    t.row(
        "fragments",
        format!(
            "{} in all, {} with ≥ {} particles, {} single particles",
            c.total, c.large, c.min_particles, c.single_particle
        ),
    );
    for rem in &r.remnants {
        t.row(
            &format!("  remnant {}", rem.rank),
            format!(
                "{} particles, {} kg ({:.3} of M), ρ mean {} (range {:.4}–{:.4})",
                rem.particles,
                fmt_num(rem.mass),
                rem.mass_fraction,
                g_cm3(rem.mean_density),
                rem.min_density / 1000.0,
                rem.max_density / 1000.0,
            ),
        );
    }
}

/// Steps, simulated and wall time, how the run ended, and the conservation drifts.
fn cost_rows(t: &mut Table, r: &RunResult) {
    let d = &r.diagnostics;
    t.row("steps", d.steps.to_string());
    let contact = d.contact_time.map(|tc| format!(" (first contact at {} s)", fmt_num(tc))).unwrap_or_default();
    t.row("simulated time", format!("{} s{contact}", fmt_num(d.final_time)));
    if r.ended.reason == accrete_runner::EndReason::Settled {
        let at = r.ended.time_after_contact.map(fmt_num).unwrap_or_default();
        let planned = fmt_num(r.ended.planned_time_after_contact);
        t.row("stopped", format!("settled {at} s after contact (of {planned} s planned)"));
    }
    t.row(
        "wall time",
        format!("{} s, {} particle-steps/s", fmt_num(d.wall_seconds), super::observer::si(d.particle_steps_per_second)),
    );
    t.row(
        "drift (relative)",
        format!(
            "momentum {}, angular momentum {}, mass {}",
            fmt_num(d.momentum_drift_relative),
            fmt_num(d.angular_momentum_drift_relative),
            fmt_num(d.mass_drift)
        ),
    );
}

/// The table for a run that stopped without a result.
pub fn failure_table(name: &str, f: &RunFailure, out: &Path, files: &[String]) -> String {
    let mut t = Table::default();
    t.row("run", name);
    t.row("FAILED", f.kind.as_str());
    t.row("message", f.message.clone());
    footer(&mut t, out, files);
    t.render()
}

fn short_hash(h: &str) -> &str {
    &h[..h.len().min(12)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use accrete_runner::FailureKind;

    #[test]
    fn numbers_print_with_four_significant_digits() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(0.0026789), "0.002679");
        assert_eq!(fmt_num(12.3456), "12.35");
        assert_eq!(fmt_num(1234.4), "1234");
        assert_eq!(fmt_num(2.5e-7), "2.500e-7");
        assert_eq!(fmt_num(f64::NAN), "NaN");
    }

    #[test]
    fn failure_table_names_the_kind_and_the_files() {
        let f = RunFailure::new(FailureKind::NonFinite, "velocity[3] is NaN");
        let s = failure_table("demo", &f, Path::new("/tmp/x"), &["failure.json".into()]);
        for needle in ["demo", "FAILED", "non_finite", "velocity[3] is NaN", "/tmp/x", "failure.json"] {
            assert!(s.contains(needle), "{needle:?} missing in\n{s}");
        }
    }
}
