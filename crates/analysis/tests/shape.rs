//! The shape of the union of two parts against geometry with a known answer: the neck of
//! two overlapping spheres is their intersection circle, and a sphere cut in two has no
//! waist (Brunn–Minkowski: the section of a convex body along a line has no interior dip).

mod common;

use accrete_analysis::{body_parts, friends_of_friends, union_shape, AnalysisParams, UnionShape};
use common::{Cloud, SPACING};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The shape of the union of the two bodies of `cloud`.
fn shape_of(cloud: &Cloud) -> UnionShape {
    let state = cloud.state();
    let params = AnalysisParams::for_spacing(SPACING);
    let groups = friends_of_friends(state.position, params.linking_length());
    let mut parts = body_parts(&state, &groups, 2);
    let (a, b) = (parts[0].take().unwrap(), parts[1].take().unwrap());
    union_shape(&state, &a, &b, SPACING).unwrap()
}

/// Two spheres of radius `r` whose centres lie `d` apart, each a body.
fn overlapping_spheres(r: f64, d: f64) -> Cloud {
    let mut cloud = Cloud::default();
    let zero = Vector3::zeros();
    let a = Vector3::new(-0.5 * d, 0.0, 0.0);
    for p in common::fcc_points(|p| p.norm() <= r, r) {
        cloud.push(a + p, zero, 0);
    }
    // The second sphere without the lens the first already fills.
    for p in common::fcc_points(|p| p.norm() <= r, r) {
        let x = -a + p;
        if (x - a).norm() > r {
            cloud.push(x, zero, 1);
        }
    }
    cloud
}

#[test]
fn the_neck_of_two_overlapping_spheres_is_their_intersection_circle() {
    // R = 0.8 m, centres 1.2 m apart: the spheres meet in a circle of radius
    // √(R² − (d/2)²) = 0.529 m; each sphere's largest section has radius R. The smoothing
    // over one spacing widens the neck, and the lattice's surface lies about half a
    // spacing inside R: 1.5 spacings of tolerance on each radius.
    let (r, d) = (0.8, 1.2);
    let s = shape_of(&overlapping_spheres(r, d));
    let neck = (r * r - 0.25 * d * d).sqrt();
    assert!((s.neck_radius - neck).abs() < 1.5 * SPACING, "{s:?} against {neck}");
    assert!((s.section_radius - r).abs() < 1.5 * SPACING, "{s:?}");
    assert!((s.neck_position - 0.5 * s.separation).abs() < SPACING, "the neck is halfway: {s:?}");
    assert!(!s.one_body && s.waist_depth_spacings > 1.0, "{s:?}");
    // The interface is the first sphere's surface, which bulges 0.13 m into the second's
    // side of any plane: only the particles of that thin cap count as crossed.
    assert!(s.interpenetration.iter().all(|f| *f < 0.03), "{s:?}");
}

#[test]
fn a_sphere_cut_in_two_has_no_waist() {
    let mut cloud = Cloud::default();
    for p in common::fcc_points(|p| p.norm() <= 0.7, 0.7) {
        cloud.push(p, Vector3::zeros(), u32::from(p.x > 0.0));
    }
    let s = shape_of(&cloud);
    // The narrowest section between the halves' centres (3R/8 from the equator) lies at a
    // centre, π(R² − (3R/8)²), and nothing between them is narrower: no waist at all.
    assert!(s.one_body && s.waist_depth == 0.0, "{s:?}");
    assert!(s.neck_position.abs() < 0.1 * SPACING || (s.neck_position - s.separation).abs() < 0.1 * SPACING);
    let r = 0.7;
    let centre_section = PI * (r * r - (3.0 * r / 8.0) * (3.0 * r / 8.0));
    assert!((s.neck_area - centre_section).abs() < 0.1 * centre_section, "{s:?} against {centre_section}");
    assert_eq!(s.interpenetration, [0.0, 0.0], "the plane x = 0 separates the halves exactly");
}

#[test]
fn interpenetration_counts_the_mass_on_the_wrong_side() {
    // Every second particle of a slab |x| < 0.15 m across the contact changes body: both
    // bodies then have material on the other's side. The best separating plane leaves at
    // most as much on the wrong side as the contact plane x = 0 does.
    let mut cloud = overlapping_spheres(0.6, 1.0);
    for k in 0..cloud.body.len() {
        if cloud.position[k].x.abs() < 0.15 && k % 2 == 0 {
            cloud.body[k] = 1 - cloud.body[k];
        }
    }
    let s = shape_of(&cloud);
    let wrong_at_zero = |body: u32, wrong: &dyn Fn(f64) -> bool| {
        let of = |k: &usize| cloud.body[*k] == body;
        let total: f64 = (0..cloud.body.len()).filter(of).map(|k| cloud.mass[k]).sum();
        (0..cloud.body.len()).filter(of).filter(|&k| wrong(cloud.position[k].x)).map(|k| cloud.mass[k]).sum::<f64>()
            / total
    };
    let at_zero = [wrong_at_zero(0, &|x| x > 0.0), wrong_at_zero(1, &|x| x < 0.0)];
    assert!(s.interpenetration.iter().all(|f| *f > 0.02), "{s:?}");
    assert!(s.interpenetration[0] + s.interpenetration[1] <= at_zero[0] + at_zero[1] + 1e-12, "{s:?} {at_zero:?}");
}
