//! Outcome classification on synthetic end states with known answers.

mod common;

use accrete_analysis::{analyse, Analysis, AnalysisParams, CollisionContext, OutcomeClass, SubLabel};
use common::{fcc_points, Cloud, SPACING};
use nalgebra::Vector3;

const IMPACT_SPEED: f64 = 20.0;

fn run(cloud: &Cloud, body_masses: Vec<f64>) -> Analysis {
    let mut params = AnalysisParams::for_spacing(SPACING);
    params.solid_density = Some(1000.0);
    let ctx = CollisionContext { body_masses, impact_speed: Some(IMPACT_SPEED), ..Default::default() };
    analyse(&cloud.state(), &params, &ctx).unwrap()
}

fn masses(cloud: &Cloud) -> Vec<f64> {
    vec![cloud.body_mass(0), cloud.body_mass(1)]
}

/// Two equal lattice spheres of radius 0.5 whose nearest particles are at least `gap`
/// apart along x (the second is the first translated), moving apart along x with relative
/// speed `speed`.
fn two_spheres(gap: f64, speed: f64) -> Cloud {
    let points = fcc_points(|p| p.norm() <= 0.5, 0.5);
    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.x), hi.max(p.x)));
    let shift = Vector3::new(hi - lo + gap, 0.0, 0.0);
    let mut cloud = Cloud::default();
    for p in &points {
        cloud.push(*p, Vector3::new(-speed / 2.0, 0.0, 0.0), 0);
    }
    for p in &points {
        cloud.push(p + shift, Vector3::new(speed / 2.0, 0.0, 0.0), 1);
    }
    cloud
}

/// Scatter `count` particles of `body` as isolated debris far away (1 m apart on a line).
fn debris(cloud: &mut Cloud, count: usize, body: u32, start: f64) {
    for k in 0..count {
        cloud.push(Vector3::new(start + k as f64, 50.0, 0.0), Vector3::new(0.0, 3.0, 0.0), body);
    }
}

#[test]
fn separated_spheres_moving_apart_bounce() {
    // Half the impact speed after: restitution 0.5 along the line of centres. Both remnants
    // hold exactly half the mass (same lattice, mirrored), far from every threshold.
    let cloud = two_spheres(5.0 * SPACING, 0.5 * IMPACT_SPEED);
    let a = run(&cloud, masses(&cloud));
    assert_eq!(a.outcome.class, OutcomeClass::Bouncing, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::Bouncing);
    let e = &a.outcome.evidence;
    assert!((e.largest_fraction - 0.5).abs() < 1e-12 && (e.second_fraction - 0.5).abs() < 1e-12);
    assert!(!e.touching, "a 5-spacing gap is beyond the 2.2-spacing interaction range");
    let r = a.restitution.expect("two large remnants");
    // Rigid translation: tolerance 1e-12 on ratios of equal sums.
    assert!((r.coefficient - 0.5).abs() < 1e-12 && (r.normal.abs() - 0.5).abs() < 1e-12, "{r:?}");
    assert!(e.normal_speed.unwrap() > 0.0, "separating");
}

#[test]
fn separate_spheres_closing_in_have_not_finished_colliding() {
    // Negative speed: moving towards each other at half the impact speed.
    let cloud = two_spheres(5.0 * SPACING, -0.5 * IMPACT_SPEED);
    let a = run(&cloud, masses(&cloud));
    // In flight towards each other: no final class.
    assert_eq!(a.outcome.class, OutcomeClass::Unresolved, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::StillApproaching);
    assert!(!a.outcome.class.is_final());
    assert!(a.restitution.unwrap().normal < 0.0);
}

#[test]
fn spheres_at_rest_side_by_side_are_the_fourth_case() {
    // A gap of 1.8 spacings along x: not linked (> 1.5 d) but within the kernel support
    // (2.2 d, touching); relative speed 2 % of the impact speed (< 5 %): at rest without
    // sticking.
    let cloud = two_spheres(1.8 * SPACING, 0.02 * IMPACT_SPEED);
    let a = run(&cloud, masses(&cloud));
    assert_eq!(a.outcome.class, OutcomeClass::AtRestWithoutSticking, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::AtRestWithoutSticking);
    assert!(a.outcome.evidence.touching);
    let gap = a.outcome.evidence.gap.unwrap();
    // The x gap is 1.8 d; the closest pair may be offset sideways, but lies within range.
    assert!((1.8 * SPACING - 1e-12..=2.2 * SPACING).contains(&gap), "gap {gap}");
}

#[test]
fn one_merged_body_is_perfect_sticking() {
    // A single lattice sphere whose halves are labelled as the two parent bodies.
    let mut cloud = Cloud::default();
    for p in fcc_points(|p| p.norm() <= 0.63, 0.63) {
        cloud.push(p, Vector3::zeros(), u32::from(p.x > 0.0));
    }
    let a = run(&cloud, masses(&cloud));
    assert_eq!(a.outcome.class, OutcomeClass::Sticking, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::PerfectSticking);
    assert_eq!(a.fragments.len(), 1);
    assert!((a.outcome.evidence.largest_fraction - 1.0).abs() < 1e-12);
    assert_eq!(a.restitution, None, "one remnant has no restitution");
    // Welded: across the labelling plane the nearest particles are lattice neighbours, one
    // spacing apart (rounding 1e-12); the body moves as one.
    let e = &a.outcome.evidence;
    assert!((e.parent_gap.unwrap() - SPACING).abs() < 1e-12, "{:?}", e.parent_gap);
    assert_eq!(e.parent_relative_speed, Some(0.0));
}

#[test]
fn merged_body_that_shed_a_fifth_of_a_parent_sticks_partially() {
    // Merged body of 90 % of the mass, 10 % of the total (a fifth of one body) as debris:
    // still above the 75 % sticking threshold, but the loss exceeds 5 % of the smaller body.
    let mut cloud = Cloud::default();
    for p in fcc_points(|p| p.norm() <= 0.63, 0.63) {
        cloud.push(p, Vector3::zeros(), u32::from(p.x > 0.0));
    }
    let n_debris = cloud.position.len() / 9; // debris/(merged + debris) = 1/10
    debris(&mut cloud, n_debris, 1, 10.0);
    let a = run(&cloud, masses(&cloud));
    assert_eq!(a.outcome.class, OutcomeClass::Sticking, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::PartialSticking);
    assert!((a.counts.single_particle_mass_fraction - 0.1).abs() < 0.01, "{:?}", a.counts);
}

#[test]
fn cloud_of_small_clumps_is_fragmentation() {
    // 60 tetrahedra of edge d, 5 d apart, alternating parent body: nothing resolved remains.
    let mut cloud = Cloud::default();
    let tetra = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        Vector3::new(0.5, 3f64.sqrt() / 6.0, (2.0f64 / 3.0).sqrt()),
    ];
    for k in 0..60 {
        let base = Vector3::new((k % 6) as f64, ((k / 6) % 5) as f64, (k / 30) as f64) * 5.0 * SPACING;
        for t in &tetra {
            cloud.push(base + t * SPACING, Vector3::new(k as f64, 0.0, 0.0), (k % 2) as u32);
        }
    }
    let a = run(&cloud, masses(&cloud));
    assert_eq!(a.outcome.class, OutcomeClass::Fragmentation, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::Fragmentation);
    assert_eq!(a.counts.total, 60);
    assert!(a.fragments.iter().all(|f| f.particles == 4));
    assert_eq!(a.counts.large, 0);
    assert!((a.counts.debris_mass_fraction - 1.0).abs() < 1e-12);
}

/// Target of radius 1 (body 1) at the origin and, from the same lattice, a projectile of
/// radius 0.3 (body 0; Sirono's 3:10 setup, mass ratio ≈ 0.027) centred at x = 1.25 less
/// the part inside the target, so that where it is left in place it is welded on. `place`
/// puts the projectile's particles (sorted by x, nearest the target first).
fn unequal(place: impl Fn(&mut Cloud, Vec<Vector3<f64>>)) -> (Cloud, Vec<f64>) {
    let mut cloud = Cloud::default();
    for p in fcc_points(|p| p.norm() <= 1.0, 1.0) {
        cloud.push(p, Vector3::zeros(), 1);
    }
    let centre = Vector3::new(1.25, 0.0, 0.0);
    let mut projectile = fcc_points(|p| (p - centre).norm() <= 0.3 && p.norm() > 1.0, 1.6);
    projectile.sort_by(|a, b| a.x.total_cmp(&b.x));
    let m = cloud.mass[0];
    let body_masses = vec![projectile.len() as f64 * m, cloud.body_mass(1)];
    place(&mut cloud, projectile);
    (cloud, body_masses)
}

#[test]
fn unequal_masses_projectile_accreted_is_sticking() {
    let (cloud, bodies) = unequal(|c, proj| {
        for p in proj {
            c.push(p, Vector3::zeros(), 0);
        }
    });
    let a = run(&cloud, bodies);
    assert_eq!(a.outcome.class, OutcomeClass::Sticking, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::PerfectSticking);
}

#[test]
fn unequal_masses_intact_rebound_is_bouncing() {
    // The projectile flies off intact. A naive equal-mass rule with the mean body mass m̄
    // would call this fragmentation (M₂ ≈ 0.05 m̄ < 0.75 m̄); judged against its own parent it
    // kept everything.
    let (cloud, bodies) = unequal(|c, proj| {
        for p in proj {
            c.push(p + Vector3::new(2.0, 0.0, 0.0), Vector3::new(4.0, 0.0, 0.0), 0);
        }
    });
    let a = run(&cloud, bodies);
    assert_eq!(a.outcome.class, OutcomeClass::Bouncing, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::Bouncing);
    assert_eq!(a.outcome.evidence.second_parent, Some(0));
    // 4 m/s of 20: exact for a rigid translation (1e-12).
    assert!((a.restitution.unwrap().coefficient - 0.2).abs() < 1e-12);
}

#[test]
fn unequal_masses_projectile_shattered_or_partly_accreted() {
    // All projectile particles as debris: the target is intact, the projectile destroyed.
    let (cloud, bodies) = unequal(|c, proj| debris(c, proj.len(), 0, 10.0));
    let a = run(&cloud, bodies);
    assert_eq!(a.outcome.class, OutcomeClass::Fragmentation, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::OneBodyDisrupted);

    // A third of the projectile stuck to the target, the rest debris: growth, but less than
    // the half needed for sticking — mass transfer.
    let (cloud, bodies) = unequal(|c, proj| {
        let n = proj.len();
        for p in &proj[..n / 3] {
            c.push(*p, Vector3::zeros(), 0);
        }
        debris(c, n - n / 3, 0, 10.0);
    });
    let a = run(&cloud, bodies);
    assert_eq!(a.outcome.class, OutcomeClass::Fragmentation, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::MassTransfer);
}

#[test]
fn unequal_masses_target_shard_is_not_taken_for_the_projectile() {
    // The target loses a 20 % cap that flies off; the projectile is debris. Mass alone
    // (M₁ ≥ 0.75 m_L, M₂ ≥ 0.75 m_S) would say bouncing; both remnants come from the target,
    // so it is fragmentation, with the target eroded (kept 80 %).
    let (mut cloud, bodies) = unequal(|c, proj| debris(c, proj.len(), 0, 10.0));
    let mut xs: Vec<f64> = cloud.position.iter().zip(&cloud.body).filter(|(_, b)| **b == 1).map(|(p, _)| p.x).collect();
    xs.sort_by(|a, b| a.total_cmp(b));
    let cut = xs[(0.8 * xs.len() as f64) as usize];
    for (p, (v, b)) in cloud.position.iter_mut().zip(cloud.velocity.iter_mut().zip(&cloud.body)) {
        if *b == 1 && p.x >= cut {
            p.x += 2.0;
            v.x = 5.0;
        }
    }
    let a = run(&cloud, bodies);
    assert_eq!(a.outcome.evidence.largest_parent, Some(1));
    assert_eq!(a.outcome.evidence.second_parent, Some(1));
    assert_eq!(a.outcome.class, OutcomeClass::Fragmentation, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::Erosion);
}

#[test]
fn a_single_body_is_not_a_collision() {
    let mut cloud = Cloud::default();
    cloud.sphere(0.4, Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), 0);
    let a = run(&cloud, vec![cloud.body_mass(0)]);
    assert_eq!(a.outcome.class, OutcomeClass::NotACollision);
}

#[test]
fn welded_neck_with_both_outer_parts_flying_off_is_fragmentation() {
    // What a grazing impact can leave: the contact zones of both bodies welded into one
    // fragment (half from each), the outer part of each body flying off on its own. Each
    // body's largest share is under half of it, so neither survived: fragmentation, not
    // mass transfer, although the largest fragment holds much of "the other" body.
    let mut cloud = Cloud::default();
    for p in fcc_points(|p| p.norm() <= 0.5, 0.5) {
        cloud.push(p, Vector3::zeros(), u32::from(p.x > 0.0));
    }
    cloud.sphere(0.45, Vector3::new(-3.0, 1.0, 0.0), Vector3::new(-5.0, 2.0, 0.0), Vector3::zeros(), 0);
    cloud.sphere(0.45, Vector3::new(3.0, -1.0, 0.0), Vector3::new(5.0, -2.0, 0.0), Vector3::zeros(), 1);
    let a = run(&cloud, masses(&cloud));
    assert_eq!(a.fragments.len(), 3);
    assert_eq!(a.outcome.class, OutcomeClass::Fragmentation, "{}", a.outcome.reason);
    assert_eq!(a.outcome.sub_label, SubLabel::Fragmentation, "{}", a.outcome.reason);
    let neck = &a.fragments[0];
    assert!(
        neck.mass_by_body.iter().all(|m| *m > 0.4 * neck.mass),
        "the neck holds both bodies: {:?}",
        neck.mass_by_body
    );
}
