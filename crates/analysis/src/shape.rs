//! Whether two touching bodies have become one body, read from the shape of their union.
//!
//! The study describes its outcomes from the final configuration: "the two spheres stick
//! together into one disc-like structure" against "two solid half-spheres" at rest side by
//! side. What tells these apart is the **waist** of the union along the line of centres.
//! Cut the union of the two parts by planes perpendicular to that line and let A(s) be the
//! area of the cut at distance s from the first part's centre. A single convex body has no
//! waist: by the Brunn–Minkowski inequality √A(s) is concave along any line, so between two
//! points inside the body the cross-section never dips below the smaller of the sections
//! on either side. Two bodies that merely touch show a waist: the section through the
//! contact (the **neck**) is narrower than the bodies on either side of it.
//!
//! A porous aggregate has no surface tension that would round a neck off; the only way a
//! waist between two aggregates disappears is that their material flows into a common
//! region, and then the union *is* one body (its grains are in contact across what was the
//! interface). So the rule reads: take the narrowest section of the union between the two
//! centres (the neck) and the widest section between it and each centre; **one body** when
//! the neck's equivalent radius √(A/π) is at most one lattice spacing d smaller than that
//! of the narrower of the two widest sections. For a convex union the narrowest section
//! lies at a centre and the depth is zero. The spacing is the tolerance because a waist
//! shallower than one particle layer is below what the particle shape resolves; it shrinks
//! with resolution, so the rule converges to "no waist".
//!
//! A(s) is the particles' SPH volume mᵢ/ρᵢ spread along s with the 1-D cubic spline of
//! smoothing length d (width at half height 1.3 d), so it is exact in the mean for a
//! uniform medium: wide enough to average over the lattice's layers (at most 0.82 d apart
//! on a close-packed lattice), which would otherwise ripple the profile into false waists,
//! and no wider, because the smoothing also fills a real waist in.
//! Besides the verdict the module reports the neck's area and position, the parts' own
//! largest sections, the waist depth, and the **interpenetration**: how much of each part
//! lies on the other's side of the plane (perpendicular to the line of centres) that
//! separates them best — zero across a contact surface, large where their material mixed.

use serde::{Deserialize, Serialize};

use crate::contact::BodyPart;
use crate::state::ParticleState;

/// Samples of A(s) per spacing: fine enough that the minimum between the centres is found
/// to a few per cent of d.
const SAMPLES_PER_SPACING: f64 = 8.0;

/// The shape of the union of two parts along their line of centres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnionShape {
    /// Distance of the parts' centres of mass \[m\].
    pub separation: f64,
    /// Narrowest cross-section of the union between the two centres \[m²\] ...
    pub neck_area: f64,
    /// ... and where it lies, as distance from the first part's centre along the line \[m\].
    pub neck_position: f64,
    /// Largest cross-section of each part on its own \[m²\] (first part first).
    pub largest_sections: [f64; 2],
    /// Equivalent radius √(A/π) of the neck \[m\].
    pub neck_radius: f64,
    /// Equivalent radius of the narrower of the union's widest sections between the neck
    /// and each centre \[m\].
    pub section_radius: f64,
    /// section_radius − neck_radius \[m\]; ≤ 0: no waist.
    pub waist_depth: f64,
    /// `waist_depth` over the lattice spacing d: one body below 1.
    pub waist_depth_spacings: f64,
    /// neck_area over the smaller of `largest_sections`.
    pub neck_ratio: f64,
    /// Mass fraction of each part on the other's side of the plane that separates them best.
    pub interpenetration: [f64; 2],
    /// The union is one body: its waist is less than one spacing deep.
    pub one_body: bool,
}

/// The 1-D cubic spline with support 2h, normalised to ∫ W ds = 1 [1/m].
fn spline_1d(s: f64, h: f64) -> f64 {
    let q = s.abs() / h;
    let w = if q < 1.0 {
        1.0 - 1.5 * q * q + 0.75 * q * q * q
    } else if q < 2.0 {
        0.25 * (2.0 - q).powi(3)
    } else {
        0.0
    };
    w * 2.0 / (3.0 * h)
}

/// A(s) of the particles at axial coordinates `s` with volumes `v`, on the grid
/// s_k = origin + k · step.
fn section_profile(s: &[f64], v: &[f64], h: f64, origin: f64, step: f64, len: usize) -> Vec<f64> {
    let mut area = vec![0.0; len];
    let reach = (2.0 * h / step).ceil() as isize;
    for (&si, &vi) in s.iter().zip(v) {
        let centre = ((si - origin) / step).round() as isize;
        for k in (centre - reach).max(0)..=(centre + reach).min(len as isize - 1) {
            area[k as usize] += vi * spline_1d(origin + k as f64 * step - si, h);
        }
    }
    area
}

/// The shape of the union of parts `a` and `b` (both non-empty) of `state`, for a lattice
/// of spacing `spacing`.
pub fn union_shape(state: &ParticleState, a: &BodyPart, b: &BodyPart, spacing: f64) -> Option<UnionShape> {
    let axis = b.centre - a.centre;
    let separation = axis.norm();
    let n = axis.try_normalize(0.0)?;
    if a.members.is_empty() || b.members.is_empty() || spacing.is_nan() || spacing <= 0.0 {
        return None;
    }
    let h = spacing;
    let coordinate = |i: u32| (state.position[i as usize] - a.centre).dot(&n);
    let volume = |i: u32| state.mass[i as usize] / state.density[i as usize];
    let (sa, va): (Vec<f64>, Vec<f64>) = a.members.iter().map(|&i| (coordinate(i), volume(i))).unzip();
    let (sb, vb): (Vec<f64>, Vec<f64>) = b.members.iter().map(|&i| (coordinate(i), volume(i))).unzip();
    let lo = sa.iter().chain(&sb).copied().fold(f64::INFINITY, f64::min) - 2.0 * h;
    let hi = sa.iter().chain(&sb).copied().fold(f64::NEG_INFINITY, f64::max) + 2.0 * h;
    let step = h / SAMPLES_PER_SPACING;
    let len = ((hi - lo) / step).ceil() as usize + 1;
    let area_a = section_profile(&sa, &va, h, lo, step, len);
    let area_b = section_profile(&sb, &vb, h, lo, step, len);
    let at = |k: usize| lo + k as f64 * step;
    let union = |k: usize| area_a[k] + area_b[k];
    let between: Vec<usize> = (0..len).filter(|&k| at(k) >= 0.0 && at(k) <= separation).collect();
    let &neck_k = between.iter().min_by(|x, y| union(**x).total_cmp(&union(**y)))?;
    let neck_area = union(neck_k);
    let widest = |ks: &mut dyn Iterator<Item = &usize>| ks.map(|&k| union(k)).fold(0.0, f64::max);
    let widest_sides = widest(&mut between.iter().filter(|&&k| k <= neck_k))
        .min(widest(&mut between.iter().filter(|&&k| k >= neck_k)));
    let largest = |area: &[f64]| area.iter().copied().fold(0.0, f64::max);
    let largest_sections = [largest(&area_a), largest(&area_b)];
    let radius = |area: f64| (area.max(0.0) / std::f64::consts::PI).sqrt();
    let (neck_radius, section_radius) = (radius(neck_area), radius(widest_sides));
    let waist_depth = section_radius - neck_radius;
    let narrower = largest_sections[0].min(largest_sections[1]);
    let interpenetration = crossed_fractions(state, &sa, &a.members, &sb, &b.members);
    Some(UnionShape {
        separation,
        neck_area,
        neck_position: at(neck_k),
        largest_sections,
        neck_radius,
        section_radius,
        waist_depth,
        waist_depth_spacings: waist_depth / spacing,
        neck_ratio: if narrower > 0.0 { neck_area / narrower } else { 0.0 },
        interpenetration,
        one_body: waist_depth < spacing,
    })
}

/// The plane s = s_c that leaves the least mass on the wrong side (part a's particles with
/// s > s_c, part b's with s < s_c), and the fraction of each part's mass on the wrong side.
fn crossed_fractions(state: &ParticleState, sa: &[f64], a: &[u32], sb: &[f64], b: &[u32]) -> [f64; 2] {
    let mass = |i: u32| state.mass[i as usize];
    // Sweep the plane through every particle position: events sorted by s.
    let mut events: Vec<(f64, f64, bool)> = sa.iter().zip(a).map(|(s, &i)| (*s, mass(i), true)).collect();
    events.extend(sb.iter().zip(b).map(|(s, &i)| (*s, mass(i), false)));
    events.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (total_a, total_b): (f64, f64) = (a.iter().map(|&i| mass(i)).sum(), b.iter().map(|&i| mass(i)).sum());
    // Plane below everything: all of a is on the wrong side, none of b.
    let (mut wrong_a, mut wrong_b) = (total_a, 0.0);
    let mut best = (wrong_a + wrong_b, wrong_a, wrong_b);
    for (_, m, of_a) in events {
        if of_a {
            wrong_a -= m;
        } else {
            wrong_b += m;
        }
        if wrong_a + wrong_b < best.0 {
            best = (wrong_a + wrong_b, wrong_a, wrong_b);
        }
    }
    let frac = |m: f64, total: f64| if total > 0.0 { (m / total).max(0.0) } else { 0.0 };
    [frac(best.1, total_a), frac(best.2, total_b)]
}
