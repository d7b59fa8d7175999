//! Mirror symmetry: a collision that is symmetric about a plane is simulated on one side of
//! it, and ghost particles carry the mirrored state into the pair loops, so every real
//! particle sees exactly the neighbourhood it would have in the whole system.
//!
//! Two planes are used where they are exact ([`crate::Scenario::uses_mirror_symmetry`],
//! [`crate::Scenario::uses_motion_plane_symmetry`]):
//! - the **contact plane** x = 0 of a head-on collision of equal bodies: body 1 is body 0's
//!   image (x → −x, v_x → −v_x, S → P S P with P = diag(−1, 1, 1));
//! - the **plane of motion** z = 0 of any two-sphere collision on a hexagonal close-packed
//!   lattice: the centres, velocities and impact parameter lie in it and a lattice layer
//!   runs through both centres, so every body's z > 0 half is the image of its z < 0 half
//!   (P = diag(1, 1, −1)). The particles of that layer lie on the plane and are their own
//!   images: they have no ghost there, and their z velocity and the S_xz, S_yz they would
//!   gather from round-off are set back to zero after each step.
//!
//! With both, a quarter of the system is simulated and a third image (both reflections, a
//! half-turn about y) fills the corner. Ghosts are chosen at each neighbour rebuild among
//! the particles closer to a plane than the neighbour-list radius; the Verlet skin covers
//! the motion until the next rebuild.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::particles::Particles;
use crate::terms::StageInput;

/// One reflection of the system onto itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Image {
    /// Across the contact plane x = 0 (into the other body).
    Contact,
    /// Across the plane of motion z = 0 (within the same body).
    Motion,
    /// Across both (a half-turn about the y axis).
    Both,
}

impl Image {
    /// The signs of the x and z axes under the reflection.
    #[inline]
    fn signs(self) -> (f64, f64) {
        match self {
            Image::Contact => (-1.0, 1.0),
            Image::Motion => (1.0, -1.0),
            Image::Both => (-1.0, -1.0),
        }
    }

    /// The image of a position or a velocity.
    #[inline]
    pub(crate) fn vector(self, v: &Vector3<f64>) -> Vector3<f64> {
        let (sx, sz) = self.signs();
        Vector3::new(sx * v.x, v.y, sz * v.z)
    }

    /// P S P with P = diag(sx, 1, sz): component (a, b) takes the sign p_a p_b.
    #[inline]
    pub(crate) fn tensor(self, s: &Matrix3<f64>) -> Matrix3<f64> {
        let (sx, sz) = self.signs();
        let p = [sx, 1.0, sz];
        Matrix3::from_fn(|a, b| p[a] * p[b] * s[(a, b)])
    }

    /// The body an image of a particle of `body` belongs to: the contact plane swaps the
    /// two bodies (body 0 is the simulated one), the plane of motion keeps them.
    #[inline]
    fn body(self, body: u32) -> u32 {
        if self.signs().0 < 0.0 {
            1
        } else {
            body
        }
    }

    fn crosses_contact(self) -> bool {
        self.signs().0 < 0.0
    }

    fn crosses_motion(self) -> bool {
        self.signs().1 < 0.0
    }
}

/// The mirror planes of a run, and which particles lie on the plane of motion.
#[derive(Clone, Debug, Default)]
pub(crate) struct Mirrors {
    contact: bool,
    motion: bool,
    /// By particle id: the particle lies on the plane of motion (its own image there).
    on_motion_plane: Vec<bool>,
}

impl Mirrors {
    /// The planes of a run whose simulated particles are `built` (at their initial
    /// positions, where the layer on the plane of motion has z = 0 exactly).
    pub(crate) fn new(contact: bool, motion: bool, built: &Particles) -> Self {
        let mut on_motion_plane = Vec::new();
        if motion {
            on_motion_plane = vec![false; built.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0)];
            for (x, &id) in built.position.iter().zip(&built.id) {
                on_motion_plane[id as usize] = x.z == 0.0;
            }
        }
        Mirrors { contact, motion, on_motion_plane }
    }

    /// Whether any plane is used.
    pub(crate) fn any(&self) -> bool {
        self.contact || self.motion
    }

    /// The images of the system in a fixed order (the order of the whole system's parts).
    fn images(&self) -> Vec<Image> {
        let mut out = Vec::new();
        if self.motion {
            out.push(Image::Motion);
        }
        if self.contact {
            out.push(Image::Contact);
        }
        if self.motion && self.contact {
            out.push(Image::Both);
        }
        out
    }

    /// Whether a particle (by id) has an image of its own under `image`: a particle on the
    /// plane of motion is its own image there, and its image across both planes is its
    /// contact image.
    fn has_image(&self, image: Image, id: u32) -> bool {
        !(image.crosses_motion() && self.on_motion_plane[id as usize])
    }

    /// Put the particles of the plane of motion back onto it: z, v_z, S_xz and S_yz are
    /// zero there by symmetry and only round-off moves them.
    pub(crate) fn hold_on_motion_plane(&self, p: &mut Particles) {
        if !self.motion {
            return;
        }
        let on = &self.on_motion_plane;
        (&mut p.position, &mut p.velocity, &mut p.deviatoric_stress, &p.id).into_par_iter().for_each(
            |(x, v, s, &id)| {
                if on[id as usize] {
                    x.z = 0.0;
                    v.z = 0.0;
                    for k in 0..2 {
                        s[(k, 2)] = 0.0;
                        s[(2, k)] = 0.0;
                    }
                }
            },
        );
    }

    /// The part of a velocity change that keeps the symmetry of the plane of motion (no z
    /// component); a kick across the contact plane must be symmetric by the caller.
    pub(crate) fn symmetric_kick(&self, dv: &Vector3<f64>) -> Vector3<f64> {
        if self.motion {
            Vector3::new(dv.x, dv.y, 0.0)
        } else {
            *dv
        }
    }

    /// The ghosts for the neighbour lists of `positions` (ids `ids`) with `radius`.
    ///
    /// Every particle that can be within `radius` of another's image gets that image: the
    /// pair (i, g j) is as far apart as (j, g i), so both ghosts must exist or neither pair
    /// is summed (else the simulated part's momentum drifts). Across a plane their
    /// separation is |x_i + x_j| along its normal, so once particles have crossed it (the
    /// compressive contact lets them pass the contact plane) the band reaches `radius`
    /// beyond the farthest crossing.
    pub(crate) fn ghosts(&self, positions: &[Vector3<f64>], ids: &[u32], radius: f64) -> MirrorGhosts {
        let band = |axis: usize| radius + positions.iter().map(|x| x[axis]).fold(0.0, f64::max);
        let (band_x, band_z) = (band(0), band(2));
        let near = |image: Image, x: &Vector3<f64>| {
            (!image.crosses_contact() || x.x > -band_x) && (!image.crosses_motion() || x.z > -band_z)
        };
        Images::select(&self.images(), positions.len(), |g, i| near(g, &positions[i]) && self.has_image(g, ids[i]))
    }

    /// The whole system: the simulated particles followed by their images (in the order of
    /// [`Mirrors::images`]); image ids are the real id plus (k + 1) times the number of
    /// simulated particles for the k-th image. Also gives the images, to map per-particle
    /// values of the simulated part onto the whole.
    pub(crate) fn whole(&self, part: &Particles) -> (Particles, WholeMap) {
        let n = part.len();
        let order = self.images();
        let map = Images::select(&order, n, |g, i| self.has_image(g, part.id[i]));
        let rank = |g: Image| order.iter().position(|&o| o == g).unwrap() as u32 + 1;
        let same = |_: Image, v: &f64| *v;
        let whole = Particles {
            position: map.append(&part.position, |g, x| g.vector(x)),
            velocity: map.append(&part.velocity, |g, v| g.vector(v)),
            mass: map.append(&part.mass, same),
            density: map.append(&part.density, same),
            deviatoric_stress: map.append(&part.deviatoric_stress, |g, t| g.tensor(t)),
            reference_density: map.append(&part.reference_density, same),
            pressure: map.append(&part.pressure, same),
            sound_speed: map.append(&part.sound_speed, same),
            branch: map.append(&part.branch, |_, b| *b),
            yield_factor: map.append(&part.yield_factor, same),
            merged: map.append(&part.merged, |_, m| *m),
            body: map.append(&part.body, |g, b| g.body(*b)),
            id: map.append(&part.id, |g, id| id + rank(g) * n as u32),
        };
        (whole, map)
    }
}

/// Images of some of the simulated particles: each one's particle (`source`) and its
/// reflection. As ghosts they extend the pair loops' input; as the whole system's images
/// they follow the simulated particles in [`crate::Simulation::particles`].
#[derive(Clone, Debug, Default)]
pub(crate) struct Images {
    source: Vec<u32>,
    image: Vec<Image>,
}

/// The ghosts of one neighbour list.
pub(crate) type MirrorGhosts = Images;

/// The images that make the whole system.
pub(crate) type WholeMap = Images;

impl Images {
    /// For each reflection in `order`, the particles `0..n` for which `keep` holds.
    fn select(order: &[Image], n: usize, keep: impl Fn(Image, usize) -> bool) -> Self {
        let (mut source, mut image) = (Vec::new(), Vec::new());
        for &g in order {
            for i in (0..n).filter(|&i| keep(g, i)) {
                source.push(i as u32);
                image.push(g);
            }
        }
        Images { source, image }
    }

    /// A per-particle value of the simulated particles, for every particle they and their
    /// images make.
    pub(crate) fn values<T: Copy + Send + Sync>(&self, real: &[T]) -> Vec<T> {
        self.append(real, |_, v| *v)
    }

    /// A per-particle vector of the simulated particles, reflected for the images.
    pub(crate) fn vectors(&self, real: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        self.append(real, |g, v| g.vector(v))
    }
}

/// Real particles followed by their ghosts: what the pair loops read with mirror symmetry.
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

impl Images {
    /// No images (no ghosts before the first neighbour list).
    pub(crate) fn none() -> Self {
        Images::default()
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

    /// `real` followed by each ghost's `map` of its real particle's value.
    fn append<T: Copy + Send + Sync>(&self, real: &[T], map: impl Fn(Image, &T) -> T + Sync) -> Vec<T> {
        let mut out = real.to_vec();
        out.par_extend(self.source.par_iter().zip(&self.image).map(|(&i, &g)| map(g, &real[i as usize])));
        out
    }

    /// Real positions followed by the ghosts' (for the neighbour search).
    pub(crate) fn extend_positions(&self, position: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        self.append(position, |g, x| g.vector(x))
    }

    /// The stage state with the ghosts appended.
    pub(crate) fn extend(&self, s: &StageInput<'_>) -> Extended {
        let same = |_: Image, v: &f64| *v;
        Extended {
            position: self.append(s.position, |g, x| g.vector(x)),
            velocity: self.append(s.velocity, |g, v| g.vector(v)),
            mass: self.append(s.mass, same),
            density: self.append(s.density, same),
            deviatoric_stress: self.append(s.deviatoric_stress, |g, t| g.tensor(t)),
            pressure: self.append(s.pressure, same),
            sound_speed: self.append(s.sound_speed, same),
            shear_modulus: self.append(s.shear_modulus, same),
            merged: self.append(s.merged, |_, m| *m),
            body: self.append(s.body, |g, b| g.body(*b)),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn particles(positions: &[Vector3<f64>]) -> Particles {
        let mut p = Particles::default();
        for x in positions {
            p.push(*x, Vector3::new(1.0, 2.0, 3.0), 1.0, 100.0, 0);
        }
        p
    }

    /// Every pair of a real particle and a ghost within `radius` has its mirror pair, for
    /// each plane and both together: with a particle across a plane, a particle farther
    /// than `radius` from it sees its image, so it must have a ghost too.
    #[test]
    fn ghost_pairs_come_in_mirror_pairs() {
        let radius = 1.0;
        let positions = vec![
            Vector3::new(0.3, 0.0, -0.5),  // crossed the contact plane
            Vector3::new(-1.2, 0.1, -0.4), // 1.2 from the plane, 0.9 from the first one's ghost
            Vector3::new(-0.5, 2.0, -2.0),
            Vector3::new(-1.4, 0.0, -0.5), // 1.1 from the first one's ghost: no pair
            Vector3::new(-5.0, 0.0, -0.2),
            Vector3::new(-0.4, 0.5, 0.0), // on the plane of motion
            Vector3::new(-0.2, 0.3, 0.1), // crossed the plane of motion
        ];
        let p = particles(&positions);
        for (contact, motion) in [(true, false), (false, true), (true, true)] {
            let mirrors = Mirrors::new(contact, motion, &p);
            let ghosts = mirrors.ghosts(&positions, &p.id, radius);
            let has =
                |i: usize, g: Image| ghosts.source.iter().zip(&ghosts.image).any(|(&s, &h)| s as usize == i && h == g);
            for g in mirrors.images() {
                for (i, xi) in positions.iter().enumerate() {
                    for (j, xj) in positions.iter().enumerate() {
                        if !(mirrors.has_image(g, p.id[i]) && mirrors.has_image(g, p.id[j])) {
                            continue;
                        }
                        if (xi - g.vector(xj)).norm() < radius {
                            assert!(has(i, g) && has(j, g), "{g:?}: pair ({i}, {j}′) without ({j}, {i}′)");
                        }
                    }
                }
            }
            if contact && !motion {
                assert!(has(1, Image::Contact), "the particle that sees the crossed one's ghost has a ghost");
                assert!(!has(4, Image::Contact), "far particles have none");
            }
            if motion {
                assert!(!has(5, Image::Motion) && !has(5, Image::Both), "on the plane: its own image");
                assert!(has(4, Image::Motion), "0.2 from the plane of motion");
            }
        }
        // Without a crossing the band is the radius itself.
        let behind: Vec<_> = positions.iter().map(|x| Vector3::new(-x.x.abs(), x.y, x.z)).collect();
        let ghosts = Mirrors::new(true, false, &particles(&behind)).ghosts(&behind, &p.id, radius);
        assert_eq!(ghosts.source, vec![0, 2, 5, 6]);
    }

    /// The mirrored stress is what P S Pᵀ gives, for each reflection.
    #[test]
    fn stress_image_is_the_reflection() {
        let s = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0);
        for (g, d) in
            [(Image::Contact, [-1.0, 1.0, 1.0]), (Image::Motion, [1.0, 1.0, -1.0]), (Image::Both, [-1.0, 1.0, -1.0])]
        {
            let p = Matrix3::from_diagonal(&Vector3::from(d));
            assert_eq!(g.tensor(&s), p * s * p.transpose(), "{g:?}");
            assert_eq!(g.vector(&Vector3::new(1.0, 2.0, 3.0)), p * Vector3::new(1.0, 2.0, 3.0), "{g:?}");
        }
    }

    /// The whole system of a quarter: every off-plane particle four times, a particle of
    /// the plane of motion twice (itself and its contact image), ids unique, the contact
    /// images in body 1, and each one's source the particle it images.
    #[test]
    fn the_whole_system_counts_the_plane_once() {
        let positions = [Vector3::new(-1.0, 0.5, -0.3), Vector3::new(-0.5, -0.2, 0.0)];
        let part = particles(&positions);
        let mirrors = Mirrors::new(true, true, &part);
        let (whole, map) = mirrors.whole(&part);
        assert_eq!(whole.len(), 4 + 2);
        assert_eq!(map.values(&[0u32, 1]), vec![0, 1, 0, 0, 1, 0]);
        assert_eq!(map.vectors(&part.velocity), whole.velocity);
        assert_eq!(map.values(&part.mass), whole.mass);
        let mut ids = whole.id.clone();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), whole.len(), "unique ids: {:?}", whole.id);
        assert_eq!(whole.body, vec![0, 0, 0, 1, 1, 1]);
        assert_eq!(whole.position[2], Vector3::new(-1.0, 0.5, 0.3));
        assert_eq!(whole.position[5], Vector3::new(1.0, 0.5, 0.3));
        assert_eq!(whole.velocity[5], Vector3::new(-1.0, 2.0, -3.0));
        let mass: f64 = whole.mass.iter().sum();
        assert_eq!(mass, 6.0);
    }
}
