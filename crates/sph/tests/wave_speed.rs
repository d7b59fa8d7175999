//! A compressive pulse in an elastic bar travels at the longitudinal wave speed
//! c_L = √((K + 4μ/3)/ρ).

use accrete_sph::builders;

use std::sync::atomic::AtomicBool;

use accrete_sph::scenario::{Bar, Numerics, Resolution, Setup};
use accrete_sph::{Observer, Scenario, Simulation};

/// Records when the mean axial velocity near each probe first exceeds a threshold.
struct Probes {
    at: [f64; 2],
    threshold: f64,
    previous: [f64; 2],
    previous_time: f64,
    arrival: [Option<f64>; 2],
}

impl Observer for Probes {
    fn on_step(&mut self, sim: &Simulation) {
        let p = sim.particles();
        for k in 0..2 {
            let (sum, n) = p
                .position
                .iter()
                .zip(&p.velocity)
                .filter(|(x, _)| (x.x - self.at[k]).abs() < 0.06 && x.y.hypot(x.z) < 0.2)
                .fold((0.0, 0), |(s, n), (_, v)| (s + v.x, n + 1));
            let mean = sum / n.max(1) as f64;
            if self.arrival[k].is_none() && mean >= self.threshold {
                // Linear interpolation between the two steps around the crossing.
                let f = (self.threshold - self.previous[k]) / (mean - self.previous[k]);
                self.arrival[k] = Some(self.previous_time + f * (sim.time() - self.previous_time));
            }
            self.previous[k] = mean;
        }
        self.previous_time = sim.time();
    }
}

/// Bar 3 × 1.2 × 1.2 m at spacing 0.08 m, pulse of 0.1 m/s in the first 0.3 m (strain
/// 1e-3: linear, and far below the AV switch). The front is timed at 20 % of the
/// travelling amplitude (v₀/2) between probes 1.2 m apart on the axis, before lateral
/// release waves reach it. The smeared front (width ~2h) and the discreteness of the
/// lattice give a few per cent (measured: 97.6 m/s at this spacing, 99.4 m/s at 0.06 m, so
/// the error falls with resolution): tolerance 5 %.
#[test]
fn compressive_pulse_travels_at_the_longitudinal_speed() {
    let scenario = Scenario {
        name: "bar".into(),
        t_end: 0.022,
        material: builders::elastic(),
        setup: Setup::Bar(Bar { size: [3.0, 1.2, 1.2], pulse_length: 0.3, pulse_velocity: 0.1 }),
        resolution: Resolution { spacing: Some(0.08), ..Resolution::default() },
        numerics: Numerics::default(),
        stop: Default::default(),
    };
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut probes =
        Probes { at: [-0.8, 0.4], threshold: 0.2 * 0.05, previous: [0.0; 2], previous_time: 0.0, arrival: [None; 2] };
    sim.run(&mut probes, &AtomicBool::new(false)).unwrap();
    let (t0, t1) =
        (probes.arrival[0].expect("front reached probe 1"), probes.arrival[1].expect("front reached probe 2"));
    let speed = 1.2 / (t1 - t0);
    let expected = ((6e5f64 + 4.0 * 3e5 / 3.0) / 100.0).sqrt();
    eprintln!("front speed {speed:.2} m/s, c_L = {expected:.2} m/s ({} particles)", sim.particles().len());
    assert!((speed / expected - 1.0).abs() < 0.05, "front speed {speed} vs {expected}");
}
