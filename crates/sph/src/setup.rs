//! Building bodies: close-packed lattice spheres and bars, and the two-body collision.

use std::f64::consts::{PI, SQRT_2};

use nalgebra::Vector3;

use crate::particles::Particles;
use crate::scenario::{Collision, Lattice, Scenario, Setup};

/// Volume per particle of a close-packed lattice with nearest-neighbour spacing d: d³/√2.
pub fn lattice_cell_volume(spacing: f64) -> f64 {
    spacing * spacing * spacing / SQRT_2
}

/// Points of a close-packed lattice (nearest-neighbour spacing `d`) inside the axis-aligned
/// box [lo, hi], for which `inside` holds. Layers are stacked along z; one lattice site sits
/// at the origin.
fn lattice_points(
    lattice: Lattice,
    d: f64,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    inside: impl Fn(&Vector3<f64>) -> bool,
) -> Vec<Vector3<f64>> {
    let row = d * 3f64.sqrt() / 2.0; // distance between rows in a layer
    let layer = d * (2.0f64 / 3.0).sqrt(); // distance between layers
                                           // In-plane offsets of the A, B, C stacking positions.
    let offsets = [(0.0, 0.0), (0.5 * d, d / (2.0 * 3f64.sqrt())), (0.0, d / 3f64.sqrt())];
    let k_range = ((lo.z / layer).floor() as i64 - 1)..=((hi.z / layer).ceil() as i64 + 1);
    let j_range = ((lo.y / row).floor() as i64 - 2)..=((hi.y / row).ceil() as i64 + 2);
    let mut points = Vec::new();
    for k in k_range {
        let stack = match lattice {
            Lattice::Hcp => k.rem_euclid(2) as usize,
            Lattice::Fcc => k.rem_euclid(3) as usize,
        };
        let (ox, oy) = offsets[stack];
        let z = k as f64 * layer;
        for j in j_range.clone() {
            let y = j as f64 * row + oy;
            let shift = if j.rem_euclid(2) == 1 { 0.5 * d } else { 0.0 };
            let i_lo = ((lo.x - shift - ox) / d).floor() as i64 - 1;
            let i_hi = ((hi.x - shift - ox) / d).ceil() as i64 + 1;
            for i in i_lo..=i_hi {
                let p = Vector3::new(i as f64 * d + shift + ox, y, z);
                if p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z && inside(&p)
                {
                    points.push(p);
                }
            }
        }
    }
    points
}

/// Lattice points inside a sphere of `radius` centred on the origin.
pub fn lattice_sphere(lattice: Lattice, spacing: f64, radius: f64) -> Vec<Vector3<f64>> {
    let r = Vector3::repeat(radius);
    lattice_points(lattice, spacing, -r, r, |p| p.norm_squared() <= radius * radius)
}

/// Spacing for which a close-packed sphere of `radius` holds about `particles` particles.
/// Starts from N = √2·V/d³ and corrects for the surface with a few fixed-point steps.
pub fn spacing_for_sphere(lattice: Lattice, radius: f64, particles: u64) -> f64 {
    let volume = 4.0 / 3.0 * PI * radius.powi(3);
    let mut d = (SQRT_2 * volume / particles as f64).cbrt();
    for _ in 0..4 {
        let n = lattice_sphere(lattice, d, radius).len().max(1) as f64;
        d *= (n / particles as f64).cbrt();
    }
    d
}

/// The lattice spacing a scenario asks for.
pub fn scenario_spacing(s: &Scenario) -> f64 {
    if let Some(d) = s.resolution.spacing {
        return d;
    }
    let n = s.resolution.particles.unwrap_or(11_500).max(1);
    match &s.setup {
        Setup::Bar(b) => (b.size[0] * b.size[1] * b.size[2] * SQRT_2 / n as f64).cbrt(),
        _ => {
            let r_max = s.body_radii().into_iter().fold(0.0, f64::max);
            spacing_for_sphere(s.resolution.lattice, r_max, n)
        }
    }
}

/// Particles of a scenario at rest density, and the time the bodies need to close their
/// initial gap (zero where there is no approach).
pub struct Built {
    /// All particles, unstressed at the initial density.
    pub particles: Particles,
    /// Nearest-neighbour lattice spacing [m].
    pub spacing: f64,
    /// Number of bodies (with the contact plane's mirror including the image body, which is
    /// not built).
    pub body_count: usize,
    /// Time the initial gap of a collision needs to close [s] (0 for the other setups).
    pub approach_time: f64,
}

/// Build all particles of a scenario.
pub fn build(s: &Scenario) -> Built {
    let d = scenario_spacing(s);
    let rho0 = s.material.initial_density();
    let mass = rho0 * lattice_cell_volume(d);
    let lattice = s.resolution.lattice;
    let mut p = Particles::default();
    let mut approach_time = 0.0;
    let body_count = match &s.setup {
        Setup::Collision(c) => {
            let halves = Halves { only_first: s.uses_mirror_symmetry(), only_lower: s.uses_motion_plane_symmetry() };
            approach_time = build_collision(&mut p, c, lattice, d, mass, rho0, halves);
            2
        }
        Setup::Bodies { bodies } => {
            for (k, b) in bodies.iter().enumerate() {
                let c = Vector3::from(b.centre);
                let v = Vector3::from(b.velocity);
                let w = Vector3::from(b.angular_velocity);
                for q in lattice_sphere(lattice, d, b.radius) {
                    p.push(c + q, v + w.cross(&q), mass, rho0, k as u32);
                }
            }
            bodies.len()
        }
        Setup::Bar(b) => {
            let half = Vector3::from(b.size) * 0.5;
            let pulse_end = -half.x + b.pulse_length;
            for q in lattice_points(lattice, d, -half, half, |_| true) {
                let v = if q.x < pulse_end { Vector3::new(b.pulse_velocity, 0.0, 0.0) } else { Vector3::zeros() };
                p.push(q, v, mass, rho0, 0);
            }
            1
        }
    };
    if s.resolution.jitter > 0.0 {
        jitter(&mut p.position, s.resolution.jitter * d);
    }
    Built { particles: p, spacing: d, body_count, approach_time }
}

/// Displace every point by a deterministic pseudo-random offset, each coordinate uniform in
/// ±`amplitude` (SplitMix64 of the particle index, so the same scenario gives the same bits).
fn jitter(positions: &mut [Vector3<f64>], amplitude: f64) {
    let uniform = |seed: u64| {
        let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    for (i, x) in positions.iter_mut().enumerate() {
        let k = 3 * i as u64;
        *x += amplitude * Vector3::new(uniform(k), uniform(k + 1), uniform(k + 2));
    }
}

/// Which parts of a collision are built (the rest are mirror images, `symmetry.rs`).
struct Halves {
    /// Body 0 only (the contact plane's mirror).
    only_first: bool,
    /// Only z ≤ 0 (the plane of motion's mirror; the centres lie at z = 0 exactly, so the
    /// layer through them has z = 0 exactly).
    only_lower: bool,
}

/// Two spheres in the centre-of-mass frame, approaching along x with impact parameter b
/// along y, surfaces `gap_spacings` spacings apart along the approach. Equal spheres are
/// built as exact images of each other (mirror in x for b = 0, a half-turn about z
/// otherwise) so that symmetric collisions start exactly symmetric. Returns the time the
/// gap takes to close.
fn build_collision(
    p: &mut Particles,
    c: &Collision,
    lattice: Lattice,
    d: f64,
    mass: f64,
    rho0: f64,
    halves: Halves,
) -> f64 {
    let [r0, r1] = c.radii;
    let b = c.impact_parameter;
    let gap = c.gap_spacings * d;
    let touch = ((r0 + r1).powi(2) - b * b).max(0.0).sqrt();
    let dx = touch + gap;
    let (m0, m1) = (r0.powi(3), r1.powi(3));
    let mt = m0 + m1;
    let centre0 = Vector3::new(-dx * m1 / mt, -b * m1 / mt, 0.0);
    let centre1 = Vector3::new(dx * m0 / mt, b * m0 / mt, 0.0);
    let vel0 = Vector3::new(c.relative_speed * m1 / mt, 0.0, 0.0);
    let vel1 = Vector3::new(-c.relative_speed * m0 / mt, 0.0, 0.0);
    let kept = |x: &Vector3<f64>| !halves.only_lower || x.z <= 0.0;
    let sphere0 = lattice_sphere(lattice, d, r0);
    for q in sphere0.iter().map(|q| centre0 + q).filter(kept) {
        p.push(q, vel0, mass, rho0, 0);
    }
    if halves.only_first {
        // Mirror symmetry: body 1 is body 0's image, supplied by ghosts (symmetry.rs).
        return approach_time(gap, c.relative_speed);
    }
    if r0 == r1 {
        for q in &sphere0 {
            let x = centre0 + q;
            let image = if b == 0.0 { Vector3::new(-x.x, x.y, x.z) } else { Vector3::new(-x.x, -x.y, x.z) };
            if kept(&image) {
                p.push(image, vel1, mass, rho0, 1);
            }
        }
    } else {
        for q in lattice_sphere(lattice, d, r1).iter().map(|q| centre1 + q).filter(kept) {
            p.push(q, vel1, mass, rho0, 1);
        }
    }
    approach_time(gap, c.relative_speed)
}

fn approach_time(gap: f64, speed: f64) -> f64 {
    if speed > 0.0 {
        gap / speed
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_distance(points: &[Vector3<f64>]) -> f64 {
        let mut best = f64::INFINITY;
        for (i, a) in points.iter().enumerate() {
            for b in &points[i + 1..] {
                best = best.min((a - b).norm());
            }
        }
        best
    }

    /// Both lattices have nearest-neighbour distance d exactly (to round-off) and the
    /// close-packed density √2/d³ (within 8 % for ~1000 particles, where the surface layer
    /// still matters).
    #[test]
    fn close_packed_spheres_have_the_right_spacing_and_density() {
        for lattice in [Lattice::Hcp, Lattice::Fcc] {
            let d = 0.1;
            let pts = lattice_sphere(lattice, d, 0.6);
            assert!((min_distance(&pts) - d).abs() < 1e-12);
            let expected = SQRT_2 * 4.0 / 3.0 * PI * 0.6f64.powi(3) / d.powi(3);
            assert!((pts.len() as f64 / expected - 1.0).abs() < 0.08, "{lattice:?}: {} vs {expected}", pts.len());
        }
    }

    /// The study: ~11 500 particles in a 1 m sphere means a spacing of about 0.08 m.
    #[test]
    fn spacing_for_the_study_resolution() {
        let d = spacing_for_sphere(Lattice::Hcp, 1.0, 11_500);
        assert!((d - 0.08).abs() < 0.002, "d = {d}");
        let n = lattice_sphere(Lattice::Hcp, d, 1.0).len() as f64;
        assert!((n / 11_500.0 - 1.0).abs() < 0.01, "n = {n}");
    }
}
