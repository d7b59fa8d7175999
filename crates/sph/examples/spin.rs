//! Angular-momentum drift of a freely spinning elastic sphere (one revolution):
//! `cargo run --release -p accrete-sph --example spin -- PARTICLES INTEGRATOR COURANT`.
use accrete_sph::scenario::{IntegratorKind, Numerics};
use accrete_sph::{builders, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(500);
    let integrator =
        if args.get(2).map(String::as_str) == Some("rk2") { IntegratorKind::Rk2 } else { IntegratorKind::Leapfrog };
    let courant: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.3);
    let omega = 2.0;
    let revolutions = args.get(4).map(|s| s.parse::<f64>().unwrap()).unwrap_or(1.0);
    let mut scenario =
        builders::spinning_sphere(builders::elastic(), n, omega, revolutions * 2.0 * std::f64::consts::PI / omega);
    scenario.numerics = Numerics {
        integrator,
        courant,
        correction_tensor: args.get(5).map(String::as_str) != Some("nocorr"),
        corrected_momentum: args.get(5).map(String::as_str) == Some("consistent"),
        ..Numerics::default()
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
