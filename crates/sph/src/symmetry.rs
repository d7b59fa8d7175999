//! Mirror symmetry: a head-on collision of equal bodies is symmetric about the contact
//! plane x = 0, so only body 0 (x < 0) is simulated and body 1 is its mirror image.
//!
//! Near the plane, ghost particles carry the mirrored state (x → −x, v_x → −v_x,
//! S → P S P with P = diag(−1, 1, 1), the same ρ, p, c, μ) into the pair loops, so every
//! real particle sees exactly the neighbourhood it would have in the full run. Ghosts are
//! chosen at each neighbour rebuild among the particles closer to the plane than the
//! neighbour-list radius; the Verlet skin covers the motion until the next rebuild.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::particles::Particles;
use crate::terms::StageInput;

#[inline]
fn mirror_position(x: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-x.x, x.y, x.z)
}

/// P S P with P = diag(−1, 1, 1): the xy and xz components change sign.
#[inline]
fn mirror_stress(s: &Matrix3<f64>) -> Matrix3<f64> {
    let mut m = *s;
    for k in 1..3 {
        m[(0, k)] = -m[(0, k)];
        m[(k, 0)] = -m[(k, 0)];
    }
    m
}

/// The real particles that have a ghost, fixed between neighbour rebuilds.
pub(crate) struct MirrorGhosts {
    source: Vec<u32>,
}

/// Real particles followed by their ghosts: what the pair loops read in mirror mode.
pub(crate) struct Extended {
    position: Vec<Vector3<f64>>,
    velocity: Vec<Vector3<f64>>,
    mass: Vec<f64>,
    density: Vec<f64>,
    deviatoric_stress: Vec<Matrix3<f64>>,
    pressure: Vec<f64>,
    sound_speed: Vec<f64>,
    shear_modulus: Vec<f64>,
    merged: Vec<bool>,
    body: Vec<u32>,
}

impl Extended {
    pub(crate) fn input(&self) -> StageInput<'_> {
        StageInput {
            position: &self.position,
            velocity: &self.velocity,
            mass: &self.mass,
            density: &self.density,
            deviatoric_stress: &self.deviatoric_stress,
            pressure: &self.pressure,
            sound_speed: &self.sound_speed,
            shear_modulus: &self.shear_modulus,
            merged: &self.merged,
            body: &self.body,
        }
    }
}

impl MirrorGhosts {
    /// Ghosts for every particle that can be within `radius` of another's ghost: the pair
    /// (i, j′) is as far apart as (j, i′), so both ghosts must exist or neither pair is
    /// summed (else the real half's momentum drifts). Their separation along x is
    /// |x_i + x_j|, so once particles have crossed the plane (x > 0, where the compressive
    /// contact lets them pass) the band reaches `radius` beyond the farthest crossing.
    pub(crate) fn select(positions: &[Vector3<f64>], radius: f64) -> Self {
        let crossed = positions.iter().map(|x| x.x).fold(0.0, f64::max);
        let band = radius + crossed;
        let source = (0..positions.len() as u32).filter(|&i| positions[i as usize].x > -band).collect();
        MirrorGhosts { source }
    }

    /// The real particle whose image is particle `k` of the extended system (`n` real ones
    /// first, then the ghosts): `k` itself for a real particle.
    pub(crate) fn real_of(&self, k: usize, n: usize) -> usize {
        if k < n {
            k
        } else {
            self.source[k - n] as usize
        }
    }

    /// Real positions followed by the ghosts' (for the neighbour search).
    pub(crate) fn extend_positions(&self, position: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let mut out = position.to_vec();
        out.extend(self.source.iter().map(|&i| mirror_position(&position[i as usize])));
        out
    }

    /// The stage state with the ghosts appended.
    pub(crate) fn extend(&self, s: &StageInput<'_>) -> Extended {
        fn append<T: Copy + Send + Sync>(real: &[T], source: &[u32], map: impl Fn(&T) -> T + Sync) -> Vec<T> {
            let mut out = real.to_vec();
            out.par_extend(source.par_iter().map(|&i| map(&real[i as usize])));
            out
        }
        let src = &self.source;
        Extended {
            position: append(s.position, src, mirror_position),
            velocity: append(s.velocity, src, mirror_position),
            mass: append(s.mass, src, |m| *m),
            density: append(s.density, src, |r| *r),
            deviatoric_stress: append(s.deviatoric_stress, src, mirror_stress),
            pressure: append(s.pressure, src, |p| *p),
            sound_speed: append(s.sound_speed, src, |c| *c),
            shear_modulus: append(s.shear_modulus, src, |m| *m),
            merged: append(s.merged, src, |m| *m),
            body: append(s.body, src, |_| 1),
        }
    }
}

/// Run a pair pass on `input`, with the ghosts appended when mirror symmetry is on.
pub(crate) fn with_ghosts<R>(
    mirror: &Option<MirrorGhosts>,
    input: StageInput<'_>,
    pass: impl FnOnce(&StageInput<'_>) -> R,
) -> R {
    match mirror {
        Some(ghosts) => pass(&ghosts.extend(&input).input()),
        None => pass(&input),
    }
}

/// The full system: the simulated half followed by its mirror image (body 1, ids shifted
/// by the half's particle count).
pub(crate) fn mirrored_whole(half: &Particles) -> Particles {
    let n = half.len() as u32;
    let mut full = half.clone();
    full.position.extend(half.position.iter().map(mirror_position));
    full.velocity.extend(half.velocity.iter().map(mirror_position));
    full.mass.extend_from_slice(&half.mass);
    full.density.extend_from_slice(&half.density);
    full.deviatoric_stress.extend(half.deviatoric_stress.iter().map(mirror_stress));
    full.reference_density.extend_from_slice(&half.reference_density);
    full.pressure.extend_from_slice(&half.pressure);
    full.sound_speed.extend_from_slice(&half.sound_speed);
    full.branch.extend_from_slice(&half.branch);
    full.yield_factor.extend_from_slice(&half.yield_factor);
    full.merged.extend_from_slice(&half.merged);
    full.body.extend(half.body.iter().map(|_| 1));
    full.id.extend(half.id.iter().map(|i| i + n));
    full
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair of a real particle and a ghost within `radius` has its mirror pair: with a
    /// particle across the plane, a particle farther than `radius` from the plane sees its
    /// ghost, so it must have a ghost too.
    #[test]
    fn ghost_pairs_come_in_mirror_pairs() {
        let radius = 1.0;
        let positions = vec![
            Vector3::new(0.3, 0.0, 0.0),  // crossed the plane
            Vector3::new(-1.2, 0.1, 0.0), // 1.2 from the plane, 0.9 from the first one's ghost
            Vector3::new(-0.5, 2.0, 0.0),
            Vector3::new(-1.4, 0.0, 0.0), // 1.1 from the first one's ghost: no pair
            Vector3::new(-5.0, 0.0, 0.0),
        ];
        let ghosts = MirrorGhosts::select(&positions, radius);
        let has = |i: u32| ghosts.source.contains(&i);
        for (i, xi) in positions.iter().enumerate() {
            for (j, xj) in positions.iter().enumerate() {
                if (xi - mirror_position(xj)).norm() < radius {
                    assert!(has(i as u32) && has(j as u32), "pair ({i}, {j}′) without ({j}, {i}′)");
                }
            }
        }
        assert!(has(1), "the particle that sees the crossed one's ghost has a ghost");
        assert!(!has(4), "far particles have none");
        // Without a crossing the band is the radius itself.
        let behind: Vec<_> = positions.iter().map(|x| Vector3::new(-x.x.abs(), x.y, x.z)).collect();
        assert_eq!(MirrorGhosts::select(&behind, radius).source, vec![0, 2]);
    }

    /// The mirrored stress is what P S Pᵀ gives with P = diag(−1, 1, 1).
    #[test]
    fn stress_mirror_is_the_reflection() {
        let s = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0);
        let p = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        assert_eq!(mirror_stress(&s), p * s * p.transpose());
    }
}
