//! Quick look at a head-on collision: `cargo run --release -p accrete-sph --example collide -- 2000 0.1 [b] [v]`
//! (particles per body, simulated time after contact, impact parameter, speed, `mirror`).

use std::sync::atomic::AtomicBool;

use accrete_sph::scenario::{Collision, MaterialSpec, Resolution, Setup};
use accrete_sph::{material::SironoPorous, Observer, Scenario, Simulation};

struct Log(u64);
impl Observer for Log {
    fn on_step(&mut self, sim: &Simulation) {
        if sim.step_count().is_multiple_of(self.0) {
            let d = sim.diagnostics();
            println!(
                "step {:6} t {:.4} dt {:.2e} Ekin {:.4e} P [{:.1e} {:.1e} {:.1e}] L {:.2e} rho [{:.1}, {:.1}] |S|max {:.3e} nb {}/{:.1}/{} limit {:?}",
                d.step, d.time, d.dt, d.kinetic_energy, d.momentum[0], d.momentum[1], d.momentum[2],
                d.angular_momentum[2], d.density_min, d.density_max, d.deviatoric_stress_max,
                d.neighbours_min, d.neighbours_mean, d.neighbours_max, d.next_dt_limit
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(2000);
    let t_end: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.1);
    let b: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let v: f64 = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(20.0);
    let mirror = args.get(5).map(String::as_str) == Some("mirror");
    let scenario = Scenario {
        name: "example".into(),
        t_end,
        material: MaterialSpec::Sirono(SironoPorous::default()),
        setup: Setup::Collision(Collision {
            radii: [1.0, 1.0],
            relative_speed: v,
            impact_parameter: b,
            gap_spacings: 1.0,
        }),
        resolution: Resolution { particles: Some(n), ..Resolution::default() },
        numerics: accrete_sph::scenario::Numerics { mirror_symmetry: mirror, ..Default::default() },
        stop: Default::default(),
    };
    let mut sim = Simulation::new(&scenario).unwrap();
    println!("{} particles, spacing {:.4}, h {:.4}", sim.particles().len(), sim.spacing(), sim.smoothing_length());
    let started = std::time::Instant::now();
    let result = sim.run(&mut Log(50), &AtomicBool::new(false));
    let wall = started.elapsed().as_secs_f64();
    match result {
        Ok(s) => {
            let p = sim.particles();
            let mut closest = f64::INFINITY;
            for i in 0..p.len() {
                for j in 0..p.len() {
                    if p.body[i] == 0 && p.body[j] == 1 {
                        closest = closest.min((p.position[i] - p.position[j]).norm());
                    }
                }
            }
            let mean_rho = p.density.iter().sum::<f64>() / p.len() as f64;
            let extent = |k: usize| {
                let (lo, hi) =
                    p.position.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x[k]), b.max(x[k])));
                hi - lo
            };
            println!(
                "closest cross-body pair {closest:.4} m, mean density {mean_rho:.1}, extent x {:.2} y {:.2} z {:.2}",
                extent(0),
                extent(1),
                extent(2)
            );
            println!(
                "done: {} steps, Q = {:e}, {:.0} particle-steps/s",
                s.steps,
                s.last.kinetic_energy / s.initial.kinetic_energy,
                (s.steps as f64 * sim.particles().len() as f64) / wall
            );
            println!("timings {:?}", s.timings);
            let mut hash: u64 = 0xcbf29ce484222325;
            let mut eat = |x: f64| {
                hash ^= x.to_bits();
                hash = hash.wrapping_mul(0x100000001b3);
            };
            for i in 0..p.len() {
                (0..3).for_each(|k| eat(p.position[i][k]));
                (0..3).for_each(|k| eat(p.velocity[i][k]));
                eat(p.density[i]);
                p.deviatoric_stress[i].iter().for_each(|&x| eat(x));
            }
            println!("fingerprint {hash:016x}");
        }
        Err(e) => println!("failed: {e}"),
    }
}
