//! The stability report as markdown tables (as `docs/benchmarks/stability.md` shows them): one for
//! the quiet cases, one for the spin cases, one for the extreme-input grid.

use std::fmt::Write as _;

use super::StabilityReport;

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("no growth".into(), |v| format!("{v:.2}"))
}

/// The report as markdown tables.
pub fn markdown(r: &StabilityReport) -> String {
    let mut out = String::new();
    out.push_str("| case | particles | steps | simulated [s] | wall [s] | max speed [m/s] | max ‖S‖ [Pa] | max \\|ρ/ρ₀−1\\| | min pair dist / d (start → end) | \\|P\\| drift | failure |\n");
    out.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---|\n");
    for q in &r.quiet {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} | {:.1} | {:.3e} | {:.3e} | {:.3e} | {:.3} → {:.3} | {:.1e} | {} |",
            q.name,
            q.particles,
            q.steps,
            q.simulated_seconds,
            q.wall_seconds,
            q.max_speed,
            q.max_stress,
            q.max_density_deviation,
            q.min_pair_distance_start,
            q.min_pair_distance_end,
            q.momentum_drift,
            q.failure.as_deref().unwrap_or("")
        );
    }
    out.push_str("\n| spin case | particles | steps | revolutions | wall [s] | max \\|ΔL\\|/L | non-rigid E / rigid E at each revolution | r_max(end)/r_max(0) | ‖S‖/ρω²R² last rev | amplitude e-fold [s] | failure |\n");
    out.push_str("|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---|\n");
    for s in &r.spin {
        let per_rev: Vec<String> =
            s.non_rigid_fraction.iter().skip(10).step_by(10).map(|f| format!("{f:.1e}")).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.2} | {:.1} | {:.1e} | {} | {:.4} | {:.2} | {} | {} |",
            s.name,
            s.particles,
            s.steps,
            s.revolutions,
            s.wall_seconds,
            s.max_angular_momentum_drift,
            per_rev.join(", "),
            s.radius_ratio_end,
            s.stress_over_centrifugal,
            fmt_opt(s.e_folding_seconds),
            s.failure.as_deref().unwrap_or("")
        );
    }
    if !r.grid.is_empty() {
        out.push_str("\n| Σ₀ [Pa] | T₀ [Pa] | v [m/s] | b [m] | r₀/r₁ | particles | steps | wall [s] | ended with | non-finite in result |\n");
        out.push_str("|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n");
        for g in &r.grid {
            let _ = writeln!(
                out,
                "| {:.0e} | {:.0e} | {} | {} | {} | {} | {} | {:.1} | {} | {} |",
                g.compressive_strength,
                g.tensile_strength,
                g.speed,
                g.impact_parameter,
                g.radius_ratio,
                g.particles,
                g.steps,
                g.wall_seconds,
                g.ended_with,
                if g.non_finite.is_empty() { "none".to_string() } else { g.non_finite.join(", ") }
            );
        }
    }
    out
}
