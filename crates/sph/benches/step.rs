//! One full step of the study's head-on collision (porous Sirono material, 20 m/s) at
//! about 10 000 and 25 000 particles in total. Run with `cargo bench -p accrete-sph`.
//! Threads follow RAYON_NUM_THREADS (default: all cores).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use accrete_sph::scenario::{Collision, MaterialSpec, Resolution, Setup};
use accrete_sph::{material::SironoPorous, Scenario, Simulation};

fn collision(particles_per_body: u64) -> Scenario {
    Scenario {
        name: "bench".into(),
        t_end: 1.0,
        material: MaterialSpec::Sirono(SironoPorous::default()),
        setup: Setup::Collision(Collision {
            radii: [1.0, 1.0],
            relative_speed: 20.0,
            impact_parameter: 0.0,
            gap_spacings: 1.0,
        }),
        resolution: Resolution { particles: Some(particles_per_body), ..Resolution::default() },
        numerics: Default::default(),
    }
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    for per_body in [5_000u64, 12_500] {
        let mut sim = Simulation::new(&collision(per_body)).expect("valid scenario");
        // Into the contact phase, so the artificial viscosity and plastic branches are live.
        for _ in 0..20 {
            sim.step().expect("stable");
        }
        let n = sim.particles().len() as u64;
        eprintln!("{n} particles, mean neighbours {:.1}", sim.diagnostics().neighbours_mean);
        group.throughput(Throughput::Elements(n));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                sim.step().expect("stable");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
