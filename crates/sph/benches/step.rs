//! One full step of the study's head-on collision (porous Sirono material, 20 m/s) at
//! about 10 000 and 25 000 particles in total. Run with `cargo bench -p accrete-sph`.
//! Threads follow RAYON_NUM_THREADS (default: all cores).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use accrete_sph::scenario::MaterialSpec;
use accrete_sph::{builders, material::SironoPorous, Scenario, Simulation};

fn collision(particles_per_body: u64) -> Scenario {
    builders::collision(MaterialSpec::Sirono(SironoPorous::default()), particles_per_body, [1.0, 1.0], 20.0, 0.0, 1.0)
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
