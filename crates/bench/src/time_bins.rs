//! Would individual (block) time steps pay? One run of a setup, sampled every few steps
//! with [`Simulation::time_bins`]: the pair work that power-of-two bins would need against
//! the global step, integrated over the simulated time. An upper bound on the saving: it
//! leaves out the bookkeeping of the bins and the neighbour rebuilds, which stay global.

use std::fmt::Write;
use std::sync::atomic::AtomicBool;

use accrete_sph::{Observer, Simulation};
use serde::{Deserialize, Serialize};

use crate::convergence::RunSpec;

/// The neighbour limiters measured: no particle more than this many bins above a neighbour
/// (1: a factor 2, 2: a factor 4, the usual choice of SPH codes).
pub const LIMITERS: [u32; 2] = [1, 2];

/// One sample of the running state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeBinSample {
    /// Steps taken when the sample was taken.
    pub step: u64,
    /// Simulated time [s].
    pub time: f64,
    /// The global step at this state [s].
    pub global_step: f64,
    /// Pair work relative to the global step: without limiter, then per [`LIMITERS`].
    pub work: [f64; 3],
    /// Particles per bin with the last limiter (bin k: step 2^k · global).
    pub counts: Vec<u64>,
}

/// A whole run's estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeBinReport {
    /// The run's [`RunSpec::label`].
    pub label: String,
    /// Particles integrated (with mirror symmetry the simulated half or quarter).
    pub particles: usize,
    /// Global steps taken.
    pub steps: u64,
    /// Wall time of the run, sampling included [s].
    pub wall_seconds: f64,
    /// Share of the kernel's staged wall time in the two pair passes (what bins would thin out).
    pub rates_share: f64,
    /// The samples, every few steps from the initial state on.
    pub samples: Vec<TimeBinSample>,
    /// Pair work over the run relative to the global step, weighted by the global steps
    /// each sample stands for: without limiter, then per [`LIMITERS`].
    pub run_work: [f64; 3],
}

struct Sampler {
    every: u64,
    samples: Vec<TimeBinSample>,
}

impl Sampler {
    fn sample(&mut self, sim: &Simulation) {
        let mut work = [0.0; 3];
        let (mut counts, mut global_step) = (Vec::new(), 0.0);
        for (k, &levels) in LIMITERS.iter().enumerate() {
            let bins = sim.time_bins(levels);
            work[0] = bins.work_unlimited;
            work[k + 1] = bins.work;
            (counts, global_step) = (bins.counts, bins.global_step);
        }
        self.samples.push(TimeBinSample { step: sim.step_count(), time: sim.time(), global_step, work, counts });
    }
}

impl Observer for Sampler {
    fn on_step(&mut self, sim: &Simulation) {
        if sim.step_count().is_multiple_of(self.every) {
            self.sample(sim);
        }
    }
}

/// Run `spec` to its end on `threads` threads, sampling the bins every `every` steps.
pub fn measure(spec: &RunSpec, every: u64, threads: Option<usize>) -> Result<TimeBinReport, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t);
    }
    let pool = builder.build().map_err(|e| e.to_string())?;
    pool.install(|| {
        let started = std::time::Instant::now();
        let mut sim = Simulation::new(&spec.scenario).map_err(|e| e.to_string())?;
        let mut sampler = Sampler { every: every.max(1), samples: Vec::new() };
        sampler.sample(&sim);
        let summary = sim.run(&mut sampler, &AtomicBool::new(false)).map_err(|e| e.to_string())?;
        let wall_seconds = started.elapsed().as_secs_f64();
        let t = &summary.timings;
        let staged = t.neighbours + t.rates + t.integration + t.diagnostics;
        Ok(TimeBinReport {
            label: spec.label.clone(),
            particles: sim.simulated_particles(),
            steps: summary.steps,
            wall_seconds,
            rates_share: if staged > 0.0 { t.rates / staged } else { 0.0 },
            run_work: run_work(&sampler.samples, summary.final_time),
            samples: sampler.samples,
        })
    })
}

/// Σ over samples of (global steps the sample stands for) × work, over the global steps:
/// sample s stands for the simulated time up to the next sample, at its own global step.
fn run_work(samples: &[TimeBinSample], end: f64) -> [f64; 3] {
    let (mut steps, mut work) = (0.0, [0.0; 3]);
    for (s, next) in samples.iter().zip(samples.iter().skip(1).map(|n| n.time).chain([end])) {
        let global_steps = (next - s.time).max(0.0) / s.global_step;
        steps += global_steps;
        for (w, sw) in work.iter_mut().zip(s.work) {
            *w += global_steps * sw;
        }
    }
    if steps > 0.0 {
        work.map(|w| w / steps)
    } else {
        [1.0; 3]
    }
}

/// Markdown: one row per run; the bound on the speed-up of the whole run assumes the
/// other stages unchanged (Amdahl).
pub fn markdown(reports: &[TimeBinReport]) -> String {
    let mut s = String::from(
        "| run | particles | steps | wall [s] | pair passes' share | pair work, no limiter | limiter ×2 | limiter ×4 | \
         whole-run speed-up bound (limiter ×4) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in reports {
        let w = r.run_work;
        let bound = 1.0 / ((1.0 - r.rates_share) + r.rates_share * w[2]);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} | {:.0} % | {:.3} | {:.3} | {:.3} | {:.2}× |",
            r.label,
            r.particles,
            r.steps,
            r.wall_seconds,
            100.0 * r.rates_share,
            w[0],
            w[1],
            w[2],
            bound
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(time: f64, global_step: f64, work: f64) -> TimeBinSample {
        TimeBinSample { step: 0, time, global_step, work: [work; 3], counts: vec![] }
    }

    /// Two halves of the run with the same length: the first at a step half as long stands
    /// for twice the global steps, so its work weighs twice: (2·0.5 + 1·0.8) / 3 = 0.6.
    #[test]
    fn run_work_weighs_each_sample_by_its_global_steps() {
        let w = run_work(&[sample(0.0, 1e-3, 0.5), sample(1.0, 2e-3, 0.8)], 2.0);
        for x in w {
            assert!((x - 0.6).abs() < 1e-12, "{x}");
        }
    }
}
