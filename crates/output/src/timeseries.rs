//! The per-step time series of a run (energy, density range, momenta) and its CSV form.

use std::fmt::Write as _;
use std::path::Path;

use crate::{OutputError, Result};

/// Global quantities of one step. SI units; energies in the centre-of-mass frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSample {
    /// Time steps taken to reach this state.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
    /// Time step \[s\].
    pub dt: f64,
    /// Kinetic energy in the centre-of-mass frame \[J\].
    pub kinetic_energy: f64,
    /// [kg/m³]
    pub density_min: f64,
    /// [kg/m³]
    pub density_max: f64,
    /// Total linear momentum [kg m/s].
    pub momentum: [f64; 3],
    /// Total angular momentum about the centre of mass [kg m²/s].
    pub angular_momentum: [f64; 3],
}

/// A thinned time series: a sample is kept when at least `min_interval` of simulated
/// time has passed since the last kept one, so a run of 10⁵ steps gives a plot and a
/// CSV of manageable size while short runs keep every step.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeSeries {
    /// The kept samples, in time order.
    pub samples: Vec<TimeSample>,
    /// Time of first contact \[s\], once known.
    pub contact_time: Option<f64>,
    /// E_kin at the start, the denominator of Q(t) = E_kin(t) / E_kin(start) \[J\].
    pub initial_kinetic_energy: f64,
    min_interval: f64,
}

impl TimeSeries {
    /// An empty series with E_kin(start) = `initial_kinetic_energy` \[J\] that keeps samples
    /// at least `min_interval` \[s\] of simulated time apart (negative counts as 0).
    pub fn new(initial_kinetic_energy: f64, min_interval: f64) -> Self {
        TimeSeries {
            samples: Vec::new(),
            contact_time: None,
            initial_kinetic_energy,
            min_interval: min_interval.max(0.0),
        }
    }

    /// Keep `s` if it is far enough in time from the last kept sample.
    pub fn record(&mut self, s: TimeSample) {
        match self.samples.last() {
            Some(last) if s.time - last.time < self.min_interval => {}
            _ => self.samples.push(s),
        }
    }

    /// Keep `s` unconditionally (the final state), replacing a sample of the same step.
    pub fn record_final(&mut self, s: TimeSample) {
        if self.samples.last().is_some_and(|l| l.step == s.step) {
            self.samples.pop();
        }
        self.samples.push(s);
    }

    /// Q(t) = E_kin(t) / E_kin(start) for a sample; NaN when there was no initial motion.
    pub fn q(&self, s: &TimeSample) -> f64 {
        if self.initial_kinetic_energy > 0.0 {
            s.kinetic_energy / self.initial_kinetic_energy
        } else {
            f64::NAN
        }
    }

    /// The series as CSV with a header line whose names carry the SI unit (`time_s`,
    /// `kinetic_energy_J`, `density_min_kg_m3`; `q` is a ratio); `time_after_contact_s` is
    /// empty before contact.
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "step,time_s,time_after_contact_s,dt_s,kinetic_energy_J,q,density_min_kg_m3,density_max_kg_m3,\
             momentum_x_kg_m_s,momentum_y_kg_m_s,momentum_z_kg_m_s,\
             angular_momentum_x_kg_m2_s,angular_momentum_y_kg_m2_s,angular_momentum_z_kg_m2_s\n",
        );
        for s in &self.samples {
            let after = match self.contact_time {
                Some(tc) if s.time >= tc => format!("{:e}", s.time - tc),
                _ => String::new(),
            };
            let _ = writeln!(
                out,
                "{},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                s.step,
                s.time,
                after,
                s.dt,
                s.kinetic_energy,
                self.q(s),
                s.density_min,
                s.density_max,
                s.momentum[0],
                s.momentum[1],
                s.momentum[2],
                s.angular_momentum[0],
                s.angular_momentum[1],
                s.angular_momentum[2],
            );
        }
        out
    }

    /// Write [`TimeSeries::to_csv`] to `path`.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_csv()).map_err(|e| OutputError::io(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(step: u64, time: f64, e: f64) -> TimeSample {
        TimeSample {
            step,
            time,
            dt: 1e-4,
            kinetic_energy: e,
            density_min: 100.0,
            density_max: 110.0,
            momentum: [0.0; 3],
            angular_momentum: [0.0; 3],
        }
    }

    #[test]
    fn thinning_keeps_first_and_spaced_samples_and_the_final_one() {
        let mut ts = TimeSeries::new(10.0, 0.01);
        for k in 0..100 {
            ts.record(sample(k, k as f64 * 0.001, 10.0 - k as f64 * 0.05));
        }
        ts.record_final(sample(99, 0.099, 5.05));
        let steps: Vec<u64> = ts.samples.iter().map(|s| s.step).collect();
        assert_eq!(steps.first(), Some(&0));
        assert_eq!(steps.last(), Some(&99));
        assert!(steps.windows(2).all(|w| w[0] < w[1]));
        assert!(ts.samples.len() <= 12, "kept {} samples", ts.samples.len());
    }

    #[test]
    fn csv_has_header_q_and_time_after_contact() {
        let mut ts = TimeSeries::new(8.0, 0.0);
        ts.contact_time = Some(0.5);
        ts.record(sample(0, 0.0, 8.0));
        ts.record(sample(1, 1.0, 2.0));
        let csv = ts.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        let header: Vec<&str> = lines[0].split(',').collect();
        assert_eq!(header.len(), 14);
        // Every column but the step count and the ratio Q names its unit.
        for name in header.iter().filter(|h| !["step", "q"].contains(h)) {
            assert!(["_s", "_J", "_kg_m3", "_kg_m_s", "_kg_m2_s"].iter().any(|u| name.ends_with(u)), "{name}");
        }
        let row0: Vec<&str> = lines[1].split(',').collect();
        let row1: Vec<&str> = lines[2].split(',').collect();
        assert_eq!(row0.len(), 14);
        assert_eq!(row0[2], "", "no time after contact before contact");
        assert_eq!(row1[2].parse::<f64>().unwrap(), 0.5);
        assert_eq!(row1[5].parse::<f64>().unwrap(), 0.25);
    }
}
