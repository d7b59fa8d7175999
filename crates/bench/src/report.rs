//! CSV and markdown tables of the benchmarks, and the error-against-cost plot.

use std::fmt::Write as _;
use std::path::Path;

use accrete_output::loglog::{render_loglog_png, LogLogOptions, LogLogSeries};

use crate::convergence::{ErrorTable, Measurement, Quantity};

/// CSV of runs with their errors (one row per run).
pub fn measurements_csv(runs: &[Measurement], errors: &ErrorTable) -> String {
    let mut out = String::from(
        "label,particles_per_body,particles,spacing_m,steps,wall_s,particle_steps_per_s,threads,\
         time_after_contact_s,q,outcome,largest_fraction,second_fraction,remnant_density,\
         momentum_drift,angular_momentum_drift,err_q,err_largest_fraction,err_remnant_density,single_particles,\
         neighbours_s,rates_s,integration_s,diagnostics_s,failure\n",
    );
    for (m, e) in runs.iter().zip(&errors.errors) {
        let _ = writeln!(
            out,
            "{},{},{},{:.6},{},{:.3},{:.0},{},{:.4},{:.6e},{},{:.6},{:.6},{:.4},{:.3e},{:.3e},{:.4e},{:.4e},{:.4e},{},{:.3},{:.3},{:.3},{:.3},{}",
            csv_field(&m.label),
            m.particles_per_body,
            m.particles,
            m.spacing,
            m.steps,
            m.wall_seconds,
            m.particle_steps_per_second,
            m.threads,
            m.time_after_contact,
            m.q,
            m.outcome,
            m.largest_fraction,
            m.second_fraction,
            m.remnant_density,
            m.momentum_drift,
            m.angular_momentum_drift,
            e[0],
            e[1],
            e[2],
            m.single_particles,
            m.stage_seconds[0],
            m.stage_seconds[1],
            m.stage_seconds[2],
            m.stage_seconds[3],
            csv_field(m.failure.as_deref().unwrap_or("")),
        );
    }
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        if x == 0.0 {
            "ref".into()
        } else if x < 1e-3 {
            format!("{:.1e}", 100.0 * x)
        } else {
            format!("{:.2}", 100.0 * x)
        }
    } else {
        "–".into()
    }
}

/// Markdown table of runs and their errors (in %) against the reference.
pub fn measurements_markdown(runs: &[Measurement], errors: &ErrorTable) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Errors are |x/x_ref − 1| in % against `{}`.\n", errors.reference);
    out.push_str(
        "| run | particles | spacing [m] | steps | wall [s] | particle-steps/s | Q | outcome | M1/M | ρ_rem [kg/m³] \
         | \\|ΔP\\|/P | \\|ΔL\\|/L | err Q % | err M1/M % | err ρ_rem % |\n",
    );
    out.push_str("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (m, e) in runs.iter().zip(&errors.errors) {
        if let Some(f) = &m.failure {
            let _ = writeln!(out, "| {} | – | {:.4} | | | | | **failed**: {} | | | | | | | |", m.label, m.spacing, f);
            continue;
        }
        let _ = writeln!(
            out,
            "| {} | {} | {:.4} | {} | {:.1} | {:.3e} | {:.4e} | {} | {:.4} | {:.2} | {:.1e} | {:.1e} | {} | {} | {} |",
            m.label,
            m.particles,
            m.spacing,
            m.steps,
            m.wall_seconds,
            m.particle_steps_per_second,
            m.q,
            m.outcome,
            m.largest_fraction,
            m.remnant_density,
            m.momentum_drift,
            m.angular_momentum_drift,
            pct(e[0]),
            pct(e[1]),
            pct(e[2]),
        );
    }
    if errors.richardson.iter().any(Option::is_some) {
        out.push_str("\nRichardson estimate from the three finest runs (f = f* + C d^p):\n\n");
        out.push_str("| quantity | finest run | f* | observed order p | finest run's error against f* |\n|---|---:|---:|---:|---:|\n");
        let finest = runs.iter().filter(|m| m.failure.is_none()).min_by(|a, b| a.spacing.total_cmp(&b.spacing));
        for (q, r) in Quantity::ALL.iter().zip(&errors.richardson) {
            match (r, finest) {
                (Some(r), Some(f)) => {
                    let v = f.value(*q);
                    let _ = writeln!(
                        out,
                        "| {} | {:.5e} | {:.5e} | {:.2} | {} % |",
                        q.name(),
                        v,
                        r.value,
                        r.order,
                        pct(crate::convergence::relative_error(v, r.value))
                    );
                }
                _ => {
                    let _ = writeln!(out, "| {} | | none (not monotonic in the three finest runs) | | |", q.name());
                }
            }
        }
    }
    out
}

/// Error of each quantity against wall time, log–log, one series per quantity; runs with
/// zero error (the reference itself) or without a result are left out.
pub fn error_plot(
    path: &Path,
    title: &str,
    runs: &[Measurement],
    errors: &ErrorTable,
) -> Result<(), accrete_output::OutputError> {
    let series: Vec<LogLogSeries> = Quantity::ALL
        .iter()
        .enumerate()
        .map(|(k, q)| LogLogSeries {
            label: format!("{} error", q.name()),
            points: runs
                .iter()
                .zip(&errors.errors)
                .filter(|(m, e)| m.failure.is_none() && e[k].is_finite() && e[k] > 0.0)
                .map(|(m, e)| (m.wall_seconds, e[k], m.label.clone()))
                .collect(),
        })
        .collect();
    let opts = LogLogOptions {
        title: title.to_string(),
        x_label: "wall time [s]".into(),
        y_label: "relative error against the reference run".into(),
        ..LogLogOptions::default()
    };
    render_loglog_png(path, &series, &opts)
}
