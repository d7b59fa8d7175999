//! Touching is not sticking: synthetic end states whose answer is known, with the test
//! pull's result given as the caller would measure it, and settledness from samples.

mod common;

use accrete_analysis::{
    analyse, assess_settledness, Analysis, AnalysisParams, CollisionContext, ContactProbe, MotionSample, OutcomeClass,
    PartsMotion, SettleThresholds, SubLabel,
};
use common::{fcc_points, Cloud, SPACING};
use nalgebra::Vector3;

const IMPACT_SPEED: f64 = 20.0;

/// One lattice sphere of radius 0.6 m cut by the plane x = `offset`: body 0 at x < offset,
/// body 1 beyond, moving apart along x at `speed`. Its union is a sphere, so by shape it
/// is one body whatever the pull says.
fn pressed_discs(speed: f64, offset: f64) -> Cloud {
    let mut cloud = Cloud::default();
    for p in fcc_points(|p| p.norm() <= 0.6, 0.6) {
        let body = u32::from(p.x > offset);
        let v = if body == 0 { -0.5 * speed } else { 0.5 * speed };
        cloud.push(p, Vector3::new(v, 0.0, 0.0), body);
    }
    cloud
}

/// Two lattice spheres of radius `r0` and `r1` whose surfaces overlap by `overlap` along
/// x (one spacing is enough for friends-of-friends to join them), the lens they share
/// filled once: a waist at the contact.
fn touching_spheres(r0: f64, r1: f64, overlap: f64) -> Cloud {
    let mut cloud = Cloud::default();
    let c0 = Vector3::new(-r0 + 0.5 * overlap, 0.0, 0.0);
    let c1 = Vector3::new(r1 - 0.5 * overlap, 0.0, 0.0);
    for p in fcc_points(|p| p.norm() <= r0, r0) {
        cloud.push(c0 + p, Vector3::zeros(), 0);
    }
    for p in fcc_points(|p| p.norm() <= r1, r1) {
        if (c1 + p - c0).norm() > r0 {
            cloud.push(c1 + p, Vector3::zeros(), 1);
        }
    }
    cloud
}

fn masses(cloud: &Cloud) -> Vec<f64> {
    vec![cloud.body_mass(0), cloud.body_mass(1)]
}

fn analyse_with(cloud: &Cloud, probe: Option<ContactProbe>) -> Analysis {
    let params = AnalysisParams::for_spacing(SPACING);
    let ctx = CollisionContext {
        body_masses: masses(cloud),
        impact_speed: Some(IMPACT_SPEED),
        contact_probe: probe,
        settledness: None,
    };
    analyse(&cloud.state(), &params, &ctx).unwrap()
}

fn pull(separation_speed: f64) -> ContactProbe {
    ContactProbe { pull_speed: 0.4, duration: 0.08, separation_speed, touching_after: true, steps: 100 }
}

#[test]
fn touching_bodies_whose_contact_does_not_hold_are_at_rest_without_sticking() {
    // Two spheres touching through a narrow neck; the pull drifted them apart at 95 % of
    // the pull speed: nothing binds them, and the shape shows two bodies.
    let cloud = touching_spheres(0.5, 0.5, SPACING);
    let a = analyse_with(&cloud, Some(pull(0.38)));
    let o = &a.outcome;
    assert_eq!(o.class, OutcomeClass::AtRestWithoutSticking, "{}", o.reason);
    assert!(o.evidence.split_by_probe && o.evidence.contact_held == Some(false));
    let shape = o.evidence.shape.as_ref().expect("the parts touch, so the shape is measured");
    assert!(!shape.one_body && shape.waist_depth_spacings > 1.5, "{shape:?}");
    // The one group was split into the two bodies: two remnants of exactly their masses.
    let m = masses(&cloud);
    let total = m[0] + m[1];
    assert!((o.evidence.largest_fraction - m[0].max(m[1]) / total).abs() < 1e-12);
    assert!((o.evidence.largest_fraction + o.evidence.second_fraction - 1.0).abs() < 1e-12);
    assert!(o.evidence.touching, "still within the kernel support of each other");
    assert!(o.reason.contains("test pull") && o.reason.contains("waist"), "{}", o.reason);
}

#[test]
fn a_union_without_a_waist_is_one_body_even_when_the_pull_separates_it() {
    // A sphere cut in two: a contact without tension lets the pull part it, but its shape
    // is one body's, which decides (docs of the outcome module).
    let a = analyse_with(&pressed_discs(0.0, 0.0), Some(pull(0.38)));
    let o = &a.outcome;
    assert_eq!((o.class, o.sub_label), (OutcomeClass::Sticking, SubLabel::PerfectSticking), "{}", o.reason);
    assert_eq!(o.evidence.contact_held, Some(false));
    assert!(!o.evidence.split_by_probe);
    assert!(o.evidence.shape.as_ref().is_some_and(|s| s.one_body));
    assert!(o.reason.contains("no waist") && o.reason.contains("which decides"), "{}", o.reason);
}

#[test]
fn touching_bodies_whose_contact_holds_stick() {
    // Mean separation speed 2 % of the pull: the bond turned the pull into oscillation,
    // and it decides even though the union has a waist.
    let a = analyse_with(&touching_spheres(0.5, 0.5, SPACING), Some(pull(0.008)));
    let o = &a.outcome;
    assert_eq!((o.class, o.sub_label), (OutcomeClass::Sticking, SubLabel::PerfectSticking), "{}", o.reason);
    assert_eq!(o.evidence.contact_held, Some(true));
    assert!(!o.evidence.split_by_probe);
    assert!(o.evidence.shape.as_ref().is_some_and(|s| !s.one_body));
    assert_eq!(a.fragments.len(), 1);
    assert!(o.reason.contains("held"), "{}", o.reason);
}

#[test]
fn without_a_pull_the_joined_group_sticks_and_says_so() {
    let a = analyse_with(&touching_spheres(0.5, 0.5, SPACING), None);
    assert_eq!(a.outcome.class, OutcomeClass::Sticking);
    assert!(a.outcome.reason.contains("no test pull"), "{}", a.outcome.reason);
}

#[test]
fn bodies_in_contact_moving_apart_are_separating_not_stuck() {
    // 4 m/s apart (20 % of the impact speed) while still in one group.
    let a = analyse_with(&pressed_discs(4.0, 0.0), None);
    let o = &a.outcome;
    assert_eq!((o.class, o.sub_label), (OutcomeClass::Bouncing, SubLabel::Separating), "{}", o.reason);
    let parts = o.evidence.parts.as_ref().unwrap();
    assert!(parts.same_fragment && (parts.normal_speed - 4.0).abs() < 1e-9, "{parts:?}");
}

#[test]
fn bodies_still_approaching_in_one_group_are_unresolved_not_stuck() {
    // 4 m/s towards each other in one group: the compression phase, no final class.
    let a = analyse_with(&pressed_discs(-4.0, 0.0), None);
    let o = &a.outcome;
    assert_eq!((o.class, o.sub_label), (OutcomeClass::Unresolved, SubLabel::StillApproaching), "{}", o.reason);
    assert!(!o.class.is_final());
}

#[test]
fn unequal_bodies_split_by_the_pull_keep_their_own_masses() {
    // A 0.4 m sphere touching a 0.7 m one: after a failed pull each remnant is exactly one
    // body; with vanishing relative speed that is at rest without sticking.
    let cloud = touching_spheres(0.7, 0.4, SPACING);
    let (m0, m1) = (cloud.body_mass(0), cloud.body_mass(1));
    assert!(m1 < 0.25 * m0, "{m1} vs {m0}");
    let a = analyse_with(&cloud, Some(pull(0.4)));
    let o = &a.outcome;
    assert_eq!(o.class, OutcomeClass::AtRestWithoutSticking, "{}", o.reason);
    assert_eq!(o.evidence.largest_parent, Some(0));
    assert_eq!(o.evidence.second_parent, Some(1));
    assert!((o.evidence.second_fraction - m1 / (m0 + m1)).abs() < 1e-12);
}

#[test]
fn a_small_body_pressed_into_a_large_one_is_one_body_by_shape() {
    // Sirono's sticking by penetration: the 0.3 m sphere sits 0.3 m deep in the 0.6 m one
    // (particles of the large one inside the small one removed), so no waist is left.
    let mut cloud = Cloud::default();
    let small_centre = Vector3::new(0.45, 0.0, 0.0);
    for p in fcc_points(|p| p.norm() <= 0.6, 0.6) {
        if (p - small_centre).norm() > 0.3 {
            cloud.push(p, Vector3::zeros(), 0);
        }
    }
    for p in fcc_points(|p| p.norm() <= 0.3, 0.3) {
        cloud.push(small_centre + p + Vector3::new(0.01, 0.0, 0.0), Vector3::zeros(), 1);
    }
    let a = analyse_with(&cloud, Some(pull(0.4)));
    let o = &a.outcome;
    assert_eq!(o.class, OutcomeClass::Sticking, "{}", o.reason);
    assert!(o.evidence.shape.as_ref().is_some_and(|s| s.one_body), "{:?}", o.evidence.shape);
}

fn sample(t: f64, energy: f64, normal_speed: f64, largest: f64, same: bool) -> MotionSample {
    MotionSample {
        time_after_contact: t,
        kinetic_energy: energy,
        parts: Some(PartsMotion {
            bodies: [0, 1],
            separation: 1.0,
            normal: [1.0, 0.0, 0.0],
            relative_velocity: [normal_speed, 0.0, 0.0],
            normal_speed,
            relative_speed: normal_speed.abs(),
            same_fragment: same,
            gap: Some(0.1),
        }),
        largest_fraction: largest,
        second_fraction: 1.0 - largest,
        interface_force: Some(0.0),
    }
}

#[test]
fn settledness_needs_motion_fragments_and_energy_to_stop_changing() {
    let t = SettleThresholds::default();
    let e0 = 1000.0;
    // Window = last 20 % of 1 s: samples at 0.8..1.0 count, the one at 0.5 does not.
    let quiet: Vec<MotionSample> = [0.5, 0.8, 0.9, 1.0].iter().map(|&s| sample(s, 2.0, 0.01, 0.5, false)).collect();
    let s = assess_settledness(&quiet, 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(s.settled, "{:?}", s.unsettled_by);
    assert_eq!(s.samples, 3);

    // Relative speed still changing by 1 m/s (5 % of 20 m/s > 2 %).
    let braking = vec![sample(0.8, 2.0, -1.0, 0.5, false), sample(1.0, 2.0, 0.0, 0.5, false)];
    let s = assess_settledness(&braking, 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(!s.settled && s.unsettled_by[0].contains("relative speed"), "{:?}", s.unsettled_by);

    // Energy still falling by 1 % of the initial (> 0.5 %).
    let ringing = vec![sample(0.8, 12.0, 0.0, 0.5, false), sample(1.0, 2.0, 0.0, 0.5, false)];
    assert!(!assess_settledness(&ringing, 1.0, Some(IMPACT_SPEED), e0, &t).settled);

    // Two bodies turning together: the relative velocity rotates (here by 90°), its
    // magnitude does not — settled.
    let mut turning = vec![sample(0.8, 2.0, 0.0, 0.5, true), sample(1.0, 2.0, 0.0, 0.5, true)];
    for (s, v) in turning.iter_mut().zip([[0.0, 3.0, 0.0], [-3.0, 0.0, 0.0]]) {
        let parts = s.parts.as_mut().unwrap();
        parts.relative_velocity = v;
        parts.relative_speed = 3.0;
    }
    assert!(assess_settledness(&turning, 1.0, Some(IMPACT_SPEED), e0, &t).settled);

    // The bodies parted inside the window.
    let parting = vec![sample(0.8, 2.0, 0.0, 0.5, true), sample(1.0, 2.0, 0.0, 0.5, false)];
    let s = assess_settledness(&parting, 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(!s.settled && s.contact_changed);

    // A fragment shed 5 % of the mass inside the window.
    let shedding = vec![sample(0.8, 2.0, 0.0, 0.5, false), sample(1.0, 2.0, 0.0, 0.45, false)];
    assert!(!assess_settledness(&shedding, 1.0, Some(IMPACT_SPEED), e0, &t).settled);

    // Still approaching at a steady 5 m/s (a run ended in the compression phase): the
    // collision is not over, however constant the speed.
    let approaching = vec![sample(0.8, 2.0, -5.0, 1.0, true), sample(1.0, 2.0, -5.0, 1.0, true)];
    let s = assess_settledness(&approaching, 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(!s.settled && s.unsettled_by[0].contains("approach"), "{:?}", s.unsettled_by);

    // Moving apart at 2 m/s while still touching: about to part, not settled; the same
    // speed once apart (no contact) is free flight, settled.
    let parting_slowly = vec![sample(0.8, 2.0, 2.0, 0.5, false), sample(1.0, 2.0, 2.0, 0.5, false)];
    let s = assess_settledness(&parting_slowly, 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(!s.settled && s.unsettled_by[0].contains("apart"), "{:?}", s.unsettled_by);
    let mut flying = parting_slowly.clone();
    for s in flying.iter_mut() {
        s.parts.as_mut().unwrap().gap = None;
    }
    assert!(assess_settledness(&flying, 1.0, Some(IMPACT_SPEED), e0, &t).settled);

    // In contact, parting counts from half the speed tolerance: 0.3 m/s (1.5 % of 20 m/s,
    // below the 2 % tolerance; the head-on discs at 1000 per body when `skips` stopped
    // them) is parting, 0.08 m/s (0.4 %, stuck bodies' creep) is not.
    let creeping = |speed: f64| vec![sample(0.8, 2.0, speed, 0.5, true), sample(1.0, 2.0, speed, 0.5, true)];
    let s = assess_settledness(&creeping(0.3), 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(!s.settled && s.unsettled_by[0].contains("apart"), "{:?}", s.unsettled_by);
    assert!(assess_settledness(&creeping(0.08), 1.0, Some(IMPACT_SPEED), e0, &t).settled);

    // One sample is not enough to say anything.
    let s = assess_settledness(&quiet[3..], 1.0, Some(IMPACT_SPEED), e0, &t);
    assert!(!s.settled && s.samples == 1);
}
