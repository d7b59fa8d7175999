//! Synthetic particle sets for the output tests.

use accrete_output::{OwnedSnapshot, PlasticState};

/// A disc of particles on a square lattice: radius `r`, `layers` thick along x, centred
/// at `centre`, every particle with density `rho` and velocity `v`, parent body `body`.
#[allow(clippy::too_many_arguments)] // a test fixture: every argument is a plain number
pub fn disc(
    s: &mut OwnedSnapshot,
    centre: [f64; 3],
    r: f64,
    layers: usize,
    spacing: f64,
    rho: f64,
    v: [f64; 3],
    body: u32,
) {
    let n = (r / spacing).ceil() as i64;
    for l in 0..layers {
        for j in -n..=n {
            for k in -n..=n {
                let (y, z) = (j as f64 * spacing, k as f64 * spacing);
                if y * y + z * z > r * r {
                    continue;
                }
                let x = (l as f64 - 0.5 * (layers as f64 - 1.0)) * spacing;
                let id = s.position.len() as u32;
                s.position.push([centre[0] + x, centre[1] + y, centre[2] + z]);
                s.velocity.push(v);
                s.density.push(rho);
                s.porosity.push(1.0 - rho / 1000.0);
                s.pressure.push(rho * 3.0 - 250.0);
                s.stress_norm.push(0.25 * y.abs() * 1e3);
                s.plastic_state.push(match id % 3 {
                    0 => PlasticState::Elastic,
                    1 => PlasticState::Compaction,
                    _ => PlasticState::Tension,
                });
                s.body.push(body);
                s.id.push(id * 7 + 3);
            }
        }
    }
}

/// Two flattened discs side by side along x, like the end of a head-on collision.
pub fn two_discs(time: f64) -> OwnedSnapshot {
    let mut s = OwnedSnapshot { time, ..Default::default() };
    disc(&mut s, [-0.35, 0.0, 0.0], 1.2, 4, 0.08, 100.0, [-0.3, 0.0, 0.0], 0);
    disc(&mut s, [0.35, 0.1, 0.0], 1.2, 4, 0.08, 140.0, [0.3, 0.0, 0.01], 1);
    s
}

/// Displace every position and velocity by a deterministic full-precision jitter, as in a
/// real simulation state (lattice values would print unrealistically short in ASCII).
#[allow(dead_code)]
pub fn jitter(s: &mut OwnedSnapshot) {
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for p in s.position.iter_mut().chain(s.velocity.iter_mut()) {
        for c in p.iter_mut() {
            *c += 1e-3 * next();
        }
    }
    for d in s.density.iter_mut() {
        *d *= 1.0 + 0.01 * next();
    }
}
