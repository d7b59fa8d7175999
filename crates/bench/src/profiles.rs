//! What the run profiles cost in accuracy and save in time: each study setup run at the
//! full settings and under each profile ([`accrete_runner::profiles::Profile`]), compared
//! by outcome class, Q, remnant density and mass fraction; and the kernel's throughput.

use std::fmt::Write as _;
use std::path::Path;

use accrete_runner::profiles::Profile;
use accrete_sph::numerics::TimeBinning;
use accrete_sph::Scenario;

use crate::convergence::{measure_run, Measurement, Reuse, RunSpec};

/// The study's ten setups (series 1 and 2), in the study's order: the `study-*` presets.
pub fn study_presets() -> Vec<String> {
    accrete_runner::presets::list().into_iter().map(|p| p.name).filter(|n| n.starts_with("study-")).collect()
}

/// One setup under one profile, against the same setup at the full settings.
#[derive(Clone, Debug)]
pub struct ProfileComparison {
    /// The `study-*` preset that was run.
    pub preset: String,
    /// The profile under test.
    pub profile: Profile,
    /// Individual time steps given to the profile in place of its own.
    pub time_bins: Option<TimeBinning>,
    /// The preset at the full settings (the reference).
    pub full: Measurement,
    /// The preset under `profile`.
    pub run: Measurement,
}

impl ProfileComparison {
    /// The profile's name, with the time bins if any (`screening + bins ≤ 2^3`, and
    /// `, pair signal` with `pair_signal`).
    pub fn label(&self) -> String {
        match &self.time_bins {
            Some(bins) => format!(
                "{} + bins ≤ 2^{}{}",
                self.profile.name(),
                bins.max_level,
                if bins.pair_signal { ", pair signal" } else { "" }
            ),
            None => self.profile.name().to_string(),
        }
    }

    /// Same outcome class (measurements stored before the classes were written as the API
    /// names them spell them without underscores).
    pub fn class_agrees(&self) -> bool {
        self.full.outcome.replace('_', "") == self.run.outcome.replace('_', "")
    }

    /// |x/x_full − 1| of Q.
    pub fn q_error(&self) -> f64 {
        relative_error(self.run.q, self.full.q)
    }

    /// |x/x_full − 1| of the largest remnant's mean density.
    pub fn density_error(&self) -> f64 {
        relative_error(self.run.remnant_density, self.full.remnant_density)
    }

    /// |ΔM₁/M|, an absolute difference of mass fractions.
    pub fn mass_fraction_error(&self) -> f64 {
        (self.run.largest_fraction - self.full.largest_fraction).abs()
    }

    /// Wall time at the full settings over wall time under the profile.
    pub fn speedup(&self) -> f64 {
        self.full.wall_seconds / self.run.wall_seconds
    }
}

fn relative_error(x: f64, reference: f64) -> f64 {
    (x / reference - 1.0).abs()
}

/// The scenario of `preset` at `particles` per body under `profile`.
pub fn spec(base: &Scenario, preset: &str, particles: u64, profile: Profile) -> RunSpec {
    let mut scenario = base.clone();
    scenario.resolution.particles = Some(particles);
    scenario.resolution.spacing = None;
    profile.apply(&mut scenario);
    RunSpec { label: format!("{preset}-N{particles}-{}", profile.name()), particles_per_body: particles, scenario }
}

/// [`spec`] with the individual time steps `bins` in place of the profile's.
pub fn spec_with_bins(base: &Scenario, preset: &str, particles: u64, profile: Profile, bins: &TimeBinning) -> RunSpec {
    let mut run = spec(base, preset, particles, profile);
    run.scenario.numerics.time_bins = bins.clone();
    run.label.push_str(&format!("-bins{}", bins.max_level));
    if bins.pair_signal {
        run.label.push_str("-signal");
    }
    run
}

/// Run every preset at the full settings and under every profile in `profiles`, the
/// profiles with the individual time steps `time_bins` where given.
pub fn compare(
    presets: &[String],
    particles: u64,
    profiles: &[Profile],
    time_bins: Option<TimeBinning>,
    threads: Option<usize>,
    cache: Option<&Path>,
    reuse: Reuse,
) -> Result<Vec<ProfileComparison>, String> {
    let mut out = Vec::new();
    for preset in presets {
        let base = accrete_runner::presets::resolve(preset, None, None).map_err(|e| e.to_string())?;
        eprintln!("profiles {preset} full");
        let full = measure_run(&spec(&base, preset, particles, Profile::Full), threads, cache, reuse);
        for &profile in profiles.iter().filter(|p| **p != Profile::Full) {
            eprintln!("profiles {preset} {}", profile.name());
            let run_spec = match &time_bins {
                Some(bins) => spec_with_bins(&base, preset, particles, profile, bins),
                None => spec(&base, preset, particles, profile),
            };
            let run = measure_run(&run_spec, threads, cache, reuse);
            out.push(ProfileComparison {
                preset: preset.clone(),
                profile,
                time_bins: time_bins.clone(),
                full: full.clone(),
                run,
            });
        }
    }
    Ok(out)
}

/// The comparison as a markdown table plus a per-profile summary line.
pub fn markdown(rows: &[ProfileComparison]) -> String {
    let mut s = String::from(
        "| setup | profile | class (full → profile) | stopped at [s] | Q full | Q profile | err Q % | err ρ_rem % | ΔM1/M | steps full | steps profile | wall full [s] | wall profile [s] | speed-up |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} → {}{} | {:.3} | {:.4e} | {:.4e} | {:.1} | {:.2} | {:.4} | {} | {} | {:.1} | {:.1} | {:.1}× |",
            r.preset,
            r.label(),
            r.full.outcome,
            r.run.outcome,
            if r.class_agrees() { "" } else { " **(differs)**" },
            r.run.time_after_contact,
            r.full.q,
            r.run.q,
            100.0 * r.q_error(),
            100.0 * r.density_error(),
            r.mass_fraction_error(),
            r.full.steps,
            r.run.steps,
            r.full.wall_seconds,
            r.run.wall_seconds,
            r.speedup(),
        );
    }
    for p in Profile::ALL.into_iter().filter(|p| rows.iter().any(|r| r.profile == *p)) {
        let of: Vec<&ProfileComparison> = rows.iter().filter(|r| r.profile == p).collect();
        let agree = of.iter().filter(|r| r.class_agrees()).count();
        let (full, run): (f64, f64) = of
            .iter()
            .map(|r| (r.full.wall_seconds, r.run.wall_seconds))
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let worst_q = of.iter().map(|r| r.q_error()).fold(0.0, f64::max);
        let worst_rho = of.iter().map(|r| r.density_error()).fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "\n**{}**: class agrees in {agree} of {}; largest error in Q {:.1} %, in remnant density {:.2} %; \
             wall time {:.0} s against {:.0} s at full settings ({:.1}× faster).",
            of[0].label(),
            of.len(),
            100.0 * worst_q,
            100.0 * worst_rho,
            run,
            full,
            full / run
        );
    }
    s
}

/// Throughput of the porous study material (the head-on preset) at each particle count
/// per body, over a whole run to `t_end` after contact (the preset's when `None`).
pub fn throughput(particles: &[u64], t_end: Option<f64>, threads: Option<usize>) -> Result<Vec<Measurement>, String> {
    let base = accrete_runner::presets::resolve("study-v20-b0", None, t_end).map_err(|e| e.to_string())?;
    Ok(particles
        .iter()
        .map(|&n| {
            eprintln!("throughput N={n}");
            measure_run(&spec(&base, "study-v20-b0", n, Profile::Full), threads, None, Reuse::SameHash)
        })
        .collect())
}

/// The throughput table.
pub fn throughput_markdown(runs: &[Measurement]) -> String {
    let mut s = String::from(
        "| particles per body | particles | threads | steps | wall [s] | particle-steps/s | \
         neighbours [s] | rates [s] | integration [s] |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for m in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.1} | **{:.0}** | {:.1} | {:.1} | {:.1} |",
            m.particles_per_body,
            m.particles,
            m.threads,
            m.steps,
            m.wall_seconds,
            m.particle_steps_per_second,
            m.stage_seconds[0],
            m.stage_seconds[1],
            m.stage_seconds[2]
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_study_preset_exists_and_takes_every_profile() {
        let presets = study_presets();
        assert_eq!(presets.len(), 10);
        for preset in &presets {
            let base = accrete_runner::presets::resolve(preset, None, None).unwrap();
            for profile in Profile::ALL {
                let s = spec(&base, preset, 500, profile);
                s.scenario.validate().unwrap_or_else(|e| panic!("{preset} {}: {e}", profile.name()));
                assert_eq!(s.scenario.resolution.particles, Some(500));
                let bins = TimeBinning { max_level: 3, ..TimeBinning::default() };
                let binned = spec_with_bins(&base, preset, 500, profile, &bins);
                binned.scenario.validate().unwrap_or_else(|e| panic!("{preset} {} + bins: {e}", profile.name()));
                assert_eq!(binned.scenario.numerics.time_bins, bins);
                assert_ne!(binned.label, s.label, "binned runs are cached apart");
                let signal = TimeBinning { pair_signal: true, ..bins.clone() };
                let signalled = spec_with_bins(&base, preset, 500, profile, &signal);
                signalled.scenario.validate().unwrap();
                assert!(signalled.scenario.numerics.time_bins.pair_signal);
                assert_ne!(signalled.label, binned.label, "and apart from the bins without the pair signal");
            }
        }
    }
}
