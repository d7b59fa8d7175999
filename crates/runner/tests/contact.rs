//! Touching is not sticking, through the kernel: the test pull on bodies whose interface
//! can or cannot carry tension, settledness of an unfinished collision, and the stability
//! of the contact-only interface in a real collision.

use std::sync::atomic::AtomicBool;

use accrete_analysis::{
    analyse, friends_of_friends, main_parts_motion, AnalysisParams, CollisionContext, OutcomeClass, ParticleState,
    SubLabel,
};
use accrete_runner::evidence::test_pull;
use accrete_runner::{presets, run, RunOptions};
use accrete_sph::material::SironoPorous;
use accrete_sph::numerics::J2Convention;
use accrete_sph::scenario::{BodyInterface, Collision, MaterialSpec, Numerics, Resolution, Setup};
use accrete_sph::{Scenario, Simulation};

/// Two study-material spheres of radius 0.5 m at rest, their surfaces one lattice spacing
/// apart (inside the linking length and the kernel support: touching).
fn touching_at_rest(body_interface: BodyInterface) -> Scenario {
    Scenario {
        name: "touching".into(),
        t_end: 0.01,
        material: MaterialSpec::Sirono(SironoPorous::default()),
        setup: Setup::Collision(Collision {
            radii: [0.5, 0.5],
            relative_speed: 0.0,
            impact_parameter: 0.0,
            gap_spacings: 1.0,
        }),
        resolution: Resolution { particles: Some(300), ..Resolution::default() },
        numerics: Numerics { body_interface, ..Numerics::default() },
        stop: Default::default(),
    }
}

/// Pull the two spheres apart at 0.2 m/s and classify the state before the pull with the
/// pull's result (nominal impact speed 10 m/s, so the pull is the default 2 %).
fn pull_and_classify(body_interface: BodyInterface) -> (accrete_analysis::ContactProbe, accrete_analysis::Outcome) {
    let scenario = touching_at_rest(body_interface);
    let mut sim = Simulation::new(&scenario).unwrap();
    let params = AnalysisParams::for_spacing(sim.spacing());
    let range = 2.0 * sim.smoothing_length();
    // To t_end first, as a run does (the pull acts on the end state).
    sim.run(&mut (), &AtomicBool::new(false)).unwrap();
    let p = sim.particles().clone();
    let state = ParticleState::new(&p.position, &p.velocity, &p.mass, &p.density, &p.body).unwrap();
    let groups = friends_of_friends(&p.position, params.linking_length());
    let (motion, a, b) = main_parts_motion(&state, &groups, sim.body_masses(), range).unwrap();
    assert!(motion.same_fragment && motion.touching(), "{motion:?}");
    let probe = test_pull(&mut sim, &scenario, &a, &b, 0.2, range, &AtomicBool::new(false)).unwrap();
    let ctx = CollisionContext {
        body_masses: sim.body_masses().to_vec(),
        impact_speed: Some(10.0),
        contact_probe: Some(probe.clone()),
        settledness: None,
    };
    let analysis = analyse(&state, &params, &ctx).unwrap();
    (probe, analysis.outcome)
}

#[test]
fn touching_spheres_at_rest_are_not_stuck() {
    // Lattice spheres that only touch share a few pairs of particles: whether the interface
    // carries tension (one continuum) or not (compressive), the 0.2 m/s pull separates them
    // at its full speed (5 % tolerance: the few pairs of the point contact pull back little).
    for interface in [BodyInterface::Compressive, BodyInterface::Continuum] {
        let (probe, outcome) = pull_and_classify(interface);
        eprintln!("{interface:?}: {probe:?}\n{}", outcome.reason);
        assert!((probe.separation_speed / probe.pull_speed - 1.0).abs() < 0.05, "{interface:?}: {probe:?}");
        assert!((probe.duration - 0.02).abs() < 1e-9, "second half of 8 wave crossings of 0.5 m at 100 m/s");
        assert_eq!(outcome.class, OutcomeClass::AtRestWithoutSticking, "{}", outcome.reason);
        assert!(outcome.evidence.split_by_probe);
    }
}

#[test]
fn a_welded_contact_holds_the_test_pull_and_sticks() {
    // The study's head-on case in one continuum (the kernel's default interface, not the
    // preset's) at 300 per body: the bodies press into one lump with a contact as wide as
    // the body (a neck of the full cross-section). At rest at the end, the pull of 2 % of
    // the impact speed is held: sticking, by the probe.
    let mut scenario = presets::resolve("study-v20-b0", Some(300), None).unwrap();
    scenario.numerics.body_interface = BodyInterface::Continuum;
    scenario.numerics.mirror_symmetry = true;
    let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false)).unwrap();
    let o = &result.outcome;
    eprintln!("{:?}/{:?}: {}\n{:?}", o.class, o.sub_label, o.reason, o.evidence.contact_probe);
    assert_eq!(o.class, OutcomeClass::Sticking, "{}", o.reason);
    assert_eq!(o.evidence.contact_held, Some(true), "{:?}", o.evidence.contact_probe);
    let probe = o.evidence.contact_probe.as_ref().unwrap();
    assert!((probe.pull_speed - 0.4).abs() < 1e-9);
    // The interface carried tension at some time (positive force), the evidence of a weld.
    let tension = result.motion_history.iter().filter_map(|s| s.interface_force).fold(0.0, f64::max);
    assert!(tension > 0.0, "largest interface tension {tension} N");
}

#[test]
fn an_unfinished_collision_is_reported_as_unsettled() {
    // 0.05 s after contact at 20 m/s the bodies are still pressing into each other.
    let scenario = presets::resolve("study-v20-b0", Some(300), Some(0.05)).unwrap();
    let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false)).unwrap();
    let o = &result.outcome;
    eprintln!("{:?}/{:?} settled {:?}: {}", o.class, o.sub_label, o.settled, o.reason);
    assert_eq!(o.settled, Some(false), "{:?}", o.settledness);
    // No final class for a collision in its compression phase.
    assert_eq!((o.class, o.sub_label), (OutcomeClass::Unresolved, SubLabel::StillApproaching), "{}", o.reason);
    let s = o.settledness.as_ref().unwrap();
    assert!(!s.unsettled_by.is_empty() && s.samples >= 2);
    // 21 samples from contact to t_end, in time order.
    assert_eq!(result.motion_history.len(), 21);
    assert!(result.motion_history.windows(2).all(|w| w[0].time_after_contact < w[1].time_after_contact));
}

#[test]
fn every_interface_runs_an_oblique_collision_conserving_mass_and_momentum() {
    // Series 1 at b = 0.8 m, 300 per body, to 0.3 s after contact (through the contact and
    // the break-up) with each contact rule and both J₂ conventions of the von Mises limiter
    // (the presets' printed J₂ = S:S and the usual ½ S:S): no typed failure, mass exact,
    // momentum to rounding, angular momentum to the level the deviatoric stress's
    // non-central pair forces allow at this resolution (measured with J₂ = ½ S:S: one
    // continuum 1.1 %, compressive 0.6 %, frictionless 0.7 %, merging 1.7 %; bound 3 %).
    for j2 in [J2Convention::Full, J2Convention::Half] {
        for interface in [
            BodyInterface::Continuum,
            BodyInterface::Compressive,
            BodyInterface::Frictionless,
            BodyInterface::Merging { merge_fraction: 0.5 },
        ] {
            let mut scenario = presets::resolve("study-v20-b0.8", Some(300), Some(0.3)).unwrap();
            scenario.numerics.body_interface = interface;
            scenario.numerics.j2_convention = j2;
            let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false))
                .unwrap_or_else(|e| panic!("{interface:?} {j2:?}: {e:?}"));
            let d = &result.diagnostics;
            eprintln!(
                "{interface:?} {j2:?}: Q {:.3e} {:?}, drifts P {:.1e} L {:.1e}",
                result.q, result.outcome.class, d.momentum_drift_relative, d.angular_momentum_drift_relative
            );
            let case = format!("{interface:?} {j2:?}");
            assert!(d.mass_drift.abs() < 1e-12, "{case}");
            assert!(d.momentum_drift_relative < 1e-8, "{case}: {}", d.momentum_drift_relative);
            assert!(d.angular_momentum_drift_relative < 0.03, "{case}: {}", d.angular_momentum_drift_relative);
            assert!(result.q > 0.0 && result.q < 1.0, "{case}: kinetic energy cannot grow: {}", result.q);
        }
    }
}

#[test]
fn a_contact_only_interface_runs_a_head_on_collision_to_the_end() {
    // The study's head-on case with the compressive interface and mirror symmetry, 300 per
    // body, to the full 0.662 s: no typed failure, mass exact, momentum to rounding.
    let mut scenario = presets::resolve("study-v20-b0", Some(300), None).unwrap();
    scenario.numerics.body_interface = BodyInterface::Compressive;
    scenario.numerics.mirror_symmetry = true;
    let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false)).unwrap();
    let d = &result.diagnostics;
    eprintln!("Q {:.3e} {:?}: {}", result.q, result.outcome.class, result.outcome.reason);
    assert!(d.mass_drift.abs() < 1e-12);
    assert!(d.momentum_drift_relative < 1e-8, "{}", d.momentum_drift_relative);
    assert!(result.q > 0.0 && result.q < 1.0);
    assert!(d.density_max < 5.0 * 100.0, "no runaway compaction: {}", d.density_max);
}
