//! Synthetic particle sets with known answers, shared by the analysis tests.
#![allow(dead_code)]

use accrete_analysis::ParticleState;
use nalgebra::Vector3;

/// Nearest-neighbour spacing of the synthetic lattices [m].
pub const SPACING: f64 = 0.1;
/// Density of the synthetic material [kg/m³] (the study's ρ₀).
pub const DENSITY: f64 = 100.0;

/// Particle arrays owned by a test.
#[derive(Clone, Default)]
pub struct Cloud {
    pub position: Vec<Vector3<f64>>,
    pub velocity: Vec<Vector3<f64>>,
    pub mass: Vec<f64>,
    pub density: Vec<f64>,
    pub body: Vec<u32>,
}

impl Cloud {
    pub fn state(&self) -> ParticleState<'_> {
        ParticleState::new(&self.position, &self.velocity, &self.mass, &self.density, &self.body).unwrap()
    }

    pub fn push(&mut self, x: Vector3<f64>, v: Vector3<f64>, body: u32) {
        self.position.push(x);
        self.velocity.push(v);
        // Mass of one fcc lattice site: ρ d³/√2.
        self.mass.push(DENSITY * SPACING.powi(3) / 2f64.sqrt());
        self.density.push(DENSITY);
        self.body.push(body);
    }

    /// Add an fcc lattice sphere moving rigidly with `velocity` and spin `omega`.
    pub fn sphere(
        &mut self,
        radius: f64,
        centre: Vector3<f64>,
        velocity: Vector3<f64>,
        omega: Vector3<f64>,
        body: u32,
    ) {
        for r in fcc_points(|p| p.norm() <= radius, radius) {
            self.push(centre + r, velocity + omega.cross(&r), body);
        }
    }

    /// Mass of all particles of `body`.
    pub fn body_mass(&self, body: u32) -> f64 {
        self.mass.iter().zip(&self.body).filter(|(_, b)| **b == body).map(|(m, _)| m).sum()
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

/// FCC lattice sites with nearest-neighbour spacing SPACING, within `extent` of the origin
/// in every coordinate, that satisfy `inside`. The lattice is shifted by a quarter cell so
/// that no site sits exactly on a symmetry plane of the test shapes.
pub fn fcc_points(inside: impl Fn(&Vector3<f64>) -> bool, extent: f64) -> Vec<Vector3<f64>> {
    let a = SPACING * 2f64.sqrt();
    let basis = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    let n = (extent / a).ceil() as i64 + 1;
    let mut out = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                for b in &basis {
                    let p = Vector3::new(i as f64 + b[0] + 0.25, j as f64 + b[1] + 0.25, k as f64 + b[2] + 0.25) * a;
                    if inside(&p) {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// Deterministic pseudo-random numbers (SplitMix64), so tests need no extra crate and
/// always see the same points.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
