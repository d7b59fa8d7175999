//! Whether two bodies that touch are one body: the main part of each parent body, how two
//! parts move relative to each other, the test pull that decides whether their contact
//! holds, and whether the outcome had settled by the end of the run.
//!
//! Friends-of-friends puts two bodies that merely touch into one group, so it cannot tell
//! sticking from "no sticking but vanishing relative velocity" (docs/model.md §5, §7).
//! The evidence used instead is physical:
//! - **relative motion** of the two parent parts (their centres of mass), along the line of
//!   centres: approaching, separating, or at rest;
//! - a **test pull** ([`ContactProbe`]): the caller (who owns the dynamics) gives the two
//!   parts a small separating velocity u and lets the contact act for a while. A bond that
//!   holds turns the pull into an oscillation about the joint state, so the mean separation
//!   speed over the probe is ≈ 0; a contact without tension lets the parts drift apart at
//!   ≈ u. Held means a mean separation speed below `probe_hold_fraction` · u;
//! - **settledness** ([`Settledness`]) over the last part of the run, from sampled
//!   [`MotionSample`]s: the parts' relative speed, the two largest fragments and the
//!   kinetic energy no longer changing.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::fof::Groups;
use crate::grid::closest_approach;
use crate::state::ParticleState;

/// The particles of one parent body inside the fragment that holds most of its mass.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPart {
    /// The parent body (index into the body masses).
    pub body: usize,
    /// Index of the fragment (friends-of-friends group) it lies in.
    pub group: usize,
    /// Particle indices, ascending.
    pub members: Vec<u32>,
    /// Mass of the part \[kg\].
    pub mass: f64,
    /// Its centre of mass \[m\].
    pub centre: Vector3<f64>,
    /// Its centre-of-mass velocity [m/s].
    pub velocity: Vector3<f64>,
}

/// The main part of each body `0..n_bodies` (`None` for a body without particles). Ties
/// between groups go to the lower group index, so the choice is deterministic.
pub fn body_parts(state: &ParticleState, groups: &Groups, n_bodies: usize) -> Vec<Option<BodyPart>> {
    let mut best: Vec<Option<(usize, f64)>> = vec![None; n_bodies];
    for (g, members) in groups.members.iter().enumerate() {
        let mut mass = vec![0.0; n_bodies];
        for &i in members {
            if let Some(m) = mass.get_mut(state.body[i as usize] as usize) {
                *m += state.mass[i as usize];
            }
        }
        for (b, m) in mass.into_iter().enumerate() {
            if m > 0.0 && best[b].is_none_or(|(_, top)| m > top) {
                best[b] = Some((g, m));
            }
        }
    }
    best.iter()
        .enumerate()
        .map(|(b, choice)| {
            let (g, _) = (*choice)?;
            let members: Vec<u32> =
                groups.members[g].iter().copied().filter(|&i| state.body[i as usize] as usize == b).collect();
            Some(part_of(state, b, g, members))
        })
        .collect()
}

/// Mass, centre and velocity of the given members of body `body`.
fn part_of(state: &ParticleState, body: usize, group: usize, members: Vec<u32>) -> BodyPart {
    let (mut mass, mut x, mut v) = (0.0, Vector3::zeros(), Vector3::zeros());
    for &i in &members {
        let m = state.mass[i as usize];
        mass += m;
        x += state.position[i as usize] * m;
        v += state.velocity[i as usize] * m;
    }
    let (centre, velocity) = if mass > 0.0 { (x / mass, v / mass) } else { (x, v) };
    BodyPart { body, group, members, mass, centre, velocity }
}

/// How part `b` moves relative to part `a`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartsMotion {
    /// The bodies of the two parts (the larger body first).
    pub bodies: [usize; 2],
    /// Distance of their centres of mass \[m\].
    pub separation: f64,
    /// Unit vector from the first part's centre to the second's.
    pub normal: [f64; 3],
    /// v₂ − v₁ [m/s].
    pub relative_velocity: [f64; 3],
    /// (v₂ − v₁)·n̂, positive while separating [m/s].
    pub normal_speed: f64,
    /// |v₂ − v₁| [m/s].
    pub relative_speed: f64,
    /// Both parts lie in one friends-of-friends group.
    pub same_fragment: bool,
    /// Closest distance between particles of the two parts \[m\], when within the
    /// interaction range (they touch); `None` otherwise.
    pub gap: Option<f64>,
}

impl PartsMotion {
    /// How `second` moves relative to `first`; they touch when two of their particles are
    /// within `range` \[m\] (the kernel support). Coincident centres take n̂ = x̂.
    pub fn between(state: &ParticleState, first: &BodyPart, second: &BodyPart, range: f64) -> Self {
        let d = second.centre - first.centre;
        let separation = d.norm();
        let normal = d.try_normalize(0.0).unwrap_or_else(Vector3::x);
        let dv = second.velocity - first.velocity;
        PartsMotion {
            bodies: [first.body, second.body],
            separation,
            normal: normal.into(),
            relative_velocity: dv.into(),
            normal_speed: dv.dot(&normal),
            relative_speed: dv.norm(),
            same_fragment: first.group == second.group,
            gap: closest_approach(state.position, &first.members, &second.members, range),
        }
    }

    /// Whether the parts touch (`gap` is known): some pair of their particles is within
    /// the interaction range.
    pub fn touching(&self) -> bool {
        self.gap.is_some()
    }
}

/// The result of a test pull on two touching parts, measured by the caller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactProbe {
    /// Separating relative speed u added along the line of centres [m/s].
    pub pull_speed: f64,
    /// How long the drift was measured \[s\] (the second half of the probe; the first lets
    /// a pressed contact unload).
    pub duration: f64,
    /// Mean normal separation speed of the parts' centres over `duration`, minus their
    /// normal speed before the pull [m/s]: ≈ u when nothing holds them, ≈ 0 for a bond.
    pub separation_speed: f64,
    /// The parts still touch (within the interaction range) at the end of the probe.
    pub touching_after: bool,
    /// Time steps the probe took.
    pub steps: u64,
}

impl ContactProbe {
    /// The contact held: the mean separation speed stayed below `hold_fraction` · u.
    pub fn held(&self, hold_fraction: f64) -> bool {
        self.separation_speed < hold_fraction * self.pull_speed
    }
}

/// The state of the collision at one moment, for settledness and the interface's history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionSample {
    /// Simulated time after first contact \[s\].
    pub time_after_contact: f64,
    /// Kinetic energy in the centre-of-mass frame \[J\].
    pub kinetic_energy: f64,
    /// The two main parts' relative motion (`None` with fewer than two bodies).
    pub parts: Option<PartsMotion>,
    /// M₁/M: mass of the largest fragment over the total mass.
    pub largest_fraction: f64,
    /// M₂/M: mass of the second largest fragment over the total (0 with one fragment).
    pub second_fraction: f64,
    /// Force the interface (all pairs of particles of different bodies) exerts on the
    /// first part's body along the line of centres \[N\]: positive pulls it towards the
    /// other body (the interface carries tension), negative pushes it away (compression).
    pub interface_force: Option<f64>,
}

/// Tolerances of the settledness test; defaults as documented on each field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SettleThresholds {
    /// The window is the last this fraction of the run after contact (default 0.2).
    pub window_fraction: f64,
    /// Largest change of the parts' relative velocity over the window, over the impact
    /// speed (default 0.02: 0.4 m/s at 20 m/s, 4e-4 of the impact energy).
    pub speed_change_fraction: f64,
    /// Largest change of M₁/M or M₂/M over the window (default 0.01).
    pub mass_change_fraction: f64,
    /// Largest loss of kinetic energy over the window, over the initial kinetic energy
    /// (default 0.005: the study's head-on Q < 0.003 must not be still falling by more).
    pub energy_change_fraction: f64,
}

impl Default for SettleThresholds {
    fn default() -> Self {
        SettleThresholds {
            window_fraction: 0.2,
            speed_change_fraction: 0.02,
            mass_change_fraction: 0.01,
            energy_change_fraction: 0.005,
        }
    }
}

/// Whether the outcome had stopped changing at the end of the run, and by how much it
/// still changed over the window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settledness {
    /// Nothing was still changing (`unsettled_by` is empty); false with fewer than two
    /// samples in the window.
    pub settled: bool,
    /// The window [start, end] in time after contact \[s\].
    pub window: [f64; 2],
    /// Number of samples in the window.
    pub samples: usize,
    /// Change of the main parts' relative speed |v₂ − v₁| over the window [m/s].
    pub relative_speed_change: Option<f64>,
    /// |ΔM₁/M|: change of the largest fragment's mass fraction over the window.
    pub largest_fraction_change: f64,
    /// |ΔM₂/M|: the same for the second largest fragment.
    pub second_fraction_change: f64,
    /// (E(start of window) − E(end)) / E(initial): positive while energy is still lost.
    pub energy_loss_fraction: f64,
    /// The parts joined or parted within the window.
    pub contact_changed: bool,
    /// What is still changing; empty when settled.
    pub unsettled_by: Vec<String>,
}

/// Assess settledness from samples (in time order) over the last `window_fraction` of a
/// run of `t_end` seconds after contact.
pub fn assess_settledness(
    samples: &[MotionSample],
    t_end: f64,
    impact_speed: Option<f64>,
    initial_kinetic_energy: f64,
    t: &SettleThresholds,
) -> Settledness {
    let start = t_end * (1.0 - t.window_fraction);
    let window: Vec<&MotionSample> = samples.iter().filter(|s| s.time_after_contact >= start * (1.0 - 1e-9)).collect();
    let mut unsettled_by = Vec::new();
    let (first, last) = match (window.first(), window.last()) {
        (Some(a), Some(b)) if window.len() >= 2 => (*a, *b),
        _ => {
            return Settledness {
                settled: false,
                window: [start, t_end],
                samples: window.len(),
                relative_speed_change: None,
                largest_fraction_change: 0.0,
                second_fraction_change: 0.0,
                energy_loss_fraction: 0.0,
                contact_changed: false,
                unsettled_by: vec!["fewer than two samples in the settling window".into()],
            }
        }
    };
    let dv = parts_still_moving(first, last, impact_speed, t, &mut unsettled_by);
    let largest_change = (last.largest_fraction - first.largest_fraction).abs();
    let second_change = (last.second_fraction - first.second_fraction).abs();
    if largest_change.max(second_change) > t.mass_change_fraction {
        unsettled_by.push(format!(
            "the two largest fragments changed by {:.1} % and {:.1} % of the mass",
            100.0 * largest_change,
            100.0 * second_change
        ));
    }
    let energy_loss = if initial_kinetic_energy > 0.0 {
        (first.kinetic_energy - last.kinetic_energy) / initial_kinetic_energy
    } else {
        0.0
    };
    if energy_loss > t.energy_change_fraction {
        unsettled_by.push(format!("kinetic energy still fell by {:.2} % of the initial", 100.0 * energy_loss));
    }
    let joined = |s: &MotionSample| s.parts.as_ref().map(|p| p.same_fragment);
    let contact_changed = window.windows(2).any(|w| joined(w[0]) != joined(w[1]));
    if contact_changed {
        unsettled_by.push("the bodies joined or parted within the window".into());
    }
    Settledness {
        settled: unsettled_by.is_empty(),
        window: [start, t_end],
        samples: window.len(),
        relative_speed_change: dv,
        largest_fraction_change: largest_change,
        second_fraction_change: second_change,
        energy_loss_fraction: energy_loss,
        contact_changed,
        unsettled_by,
    }
}

/// The reasons the two bodies' main parts are still moving (their relative speed changed,
/// they still approach, or they part while in contact), added to `unsettled_by`; returns
/// the change of their relative speed over the window.
fn parts_still_moving(
    first: &MotionSample,
    last: &MotionSample,
    impact_speed: Option<f64>,
    t: &SettleThresholds,
    unsettled_by: &mut Vec<String>,
) -> Option<f64> {
    // The speed, not the velocity vector: the relative velocity of two parts that turn
    // together as one body rotates with them, but its magnitude stays constant, as it does
    // for two bodies in free flight.
    let dv = match (&first.parts, &last.parts) {
        (Some(a), Some(b)) => Some((b.relative_speed - a.relative_speed).abs()),
        _ => None,
    };
    if let (Some(dv), Some(v)) = (dv, impact_speed.filter(|v| *v > 0.0)) {
        if dv > t.speed_change_fraction * v {
            unsettled_by.push(format!(
                "the parts' relative speed changed by {dv:.3} m/s ({:.1} % of the impact speed)",
                100.0 * dv / v
            ));
        }
    }
    // Parts that still approach each other have not finished colliding, and parts that
    // move apart while still in contact are about to part, however steady their speed
    // looks over a short window (seen on series 1 at b = 0.2 m: "settled" in contact at
    // a quarter of t_end, separated by t_end). Parting counts from half the speed
    // tolerance (1 % of the impact speed by default): at the end of the study's runs the
    // parts of stuck bodies creep at ≤ 0.5 % of it, while parts that went on to separate
    // or to open a waist moved apart at 1.3–2 % when the stop rule took them for settled
    // at the full tolerance (docs/benchmarks.md §6.3).
    if let (Some(p), Some(v)) = (&last.parts, impact_speed.filter(|v| *v > 0.0)) {
        let tolerance = t.speed_change_fraction * v;
        if -p.normal_speed > tolerance {
            unsettled_by.push(format!("the parts still approach at {:.3} m/s", -p.normal_speed));
        } else if p.normal_speed > 0.5 * tolerance && (p.same_fragment || p.gap.is_some()) {
            unsettled_by.push(format!("the parts move apart at {:.3} m/s while still in contact", p.normal_speed));
        }
    }
    dv
}
