//! Angular-momentum drift of a freely spinning elastic sphere (one revolution):
//! `cargo run --release -p accrete-sph --example spin -- PARTICLES INTEGRATOR COURANT`.
use accrete_sph::material::ElasticSolid;
use accrete_sph::scenario::{IntegratorKind, MaterialSpec, Numerics, Resolution, Setup, SphereBody};
use accrete_sph::{Scenario, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(500);
    let integrator =
        if args.get(2).map(String::as_str) == Some("rk2") { IntegratorKind::Rk2 } else { IntegratorKind::Leapfrog };
    let courant: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.3);
    let omega = 2.0;
    let scenario = Scenario {
        name: "spin".into(),
        t_end: args.get(4).map(|s| s.parse::<f64>().unwrap()).unwrap_or(1.0) * 2.0 * std::f64::consts::PI / omega,
        material: MaterialSpec::Elastic(ElasticSolid {
            density: 100.0,
            bulk_modulus: 6e5,
            shear_modulus: 3e5,
            yield_strength: None,
        }),
        setup: Setup::Bodies {
            bodies: vec![SphereBody {
                radius: 1.0,
                centre: [0.0; 3],
                velocity: [0.0; 3],
                angular_velocity: [0.0, 0.0, omega],
            }],
        },
        resolution: Resolution { particles: Some(n), ..Resolution::default() },
        numerics: Numerics {
            integrator,
            courant,
            correction_tensor: args.get(5).map(String::as_str) != Some("nocorr"),
            corrected_momentum: args.get(5).map(String::as_str) == Some("consistent"),
            ..Numerics::default()
        },
    };
    let mut sim = Simulation::new(&scenario).unwrap();
    let l0 = sim.initial_diagnostics().angular_momentum[2];
    let mut k = 0;
    while !sim.is_finished() {
        let d = sim.step().unwrap().clone();
        k += 1;
        if k % 2000 == 0 {
            println!(
                "t {:.3} dL/L {:+.3e} |S| {:.1}",
                d.time,
                (d.angular_momentum[2] - l0) / l0,
                d.deviatoric_stress_max
            );
        }
    }
    let d = sim.diagnostics();
    println!("final: steps {} dL/L {:+.3e}", d.step, (d.angular_momentum[2] - l0) / l0);
}
