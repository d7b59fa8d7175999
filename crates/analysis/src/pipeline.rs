//! The analysis of one state, stage by stage: friends-of-friends groups, the main parts of
//! the two bodies and the shape of their union, the split of a group that a failed test
//! pull and a waist say is two bodies, the fragments measured and counted, then the
//! outcome classified ([`analyse`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::contact::{body_parts, BodyPart, ContactProbe, PartsMotion, SettleThresholds, Settledness};
use crate::energy::Restitution;
use crate::fof::{friends_of_friends, Groups};
use crate::fragment::{measure, Fragment};
use crate::grid::closest_approach;
use crate::outcome::{self, classify, ClassificationThresholds, Outcome, PairContext};
use crate::shape::union_shape;
use crate::state::{AnalysisError, ParticleState};

/// Parameters of [`analyse`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalysisParams {
    /// Nearest-neighbour spacing d of the initial lattice \[m\].
    pub spacing: f64,
    /// Friends-of-friends linking length over d. Default 1.5: on the close-packed lattice
    /// the nearest shell sits at d and the next at √2 d ≈ 1.41 d, so 1.5 d links each
    /// particle to its first two shells with room for the local stretching of a strained or
    /// dilated remnant (tensile yield happens at ~1 % strain, plastic dilation is limited by
    /// the tensile cap), yet stays below √3 d ≈ 1.73 d and well below the kernel support
    /// 2h = 2.2 d. Two bodies therefore count as separate as soon as a gap of half a spacing
    /// opens between their surface layers — a flattened remnant that lies at rest beside
    /// another is not merged with it — while a body keeps its identity through its own
    /// deformation.
    pub linking_factor: f64,
    /// Range within which two fragments still interact (touching), over d. Default 2.2, the
    /// kernel support 2h for h = 1.1 d; a caller that knows h should pass 2h/d.
    pub interaction_range_factor: f64,
    /// Density of the solid matrix ρ_s for porosity 1 − ρ/ρ_s [kg/m³].
    pub solid_density: Option<f64>,
    /// Fragments with at least this many particles count as resolved fragments. Default
    /// 10: smaller clumps hold a fifth of one kernel's neighbour set or less, so their
    /// internal stress is not resolved and they are debris in all but name.
    pub large_fragment_min_particles: usize,
    /// Thresholds of the outcome rule.
    pub thresholds: ClassificationThresholds,
    /// Tolerances of the settledness test (used by the caller that samples the run).
    #[serde(default)]
    pub settle: SettleThresholds,
    /// Speed of the test pull over the impact speed (default 0.02: 0.4 m/s at 20 m/s, so
    /// the pull adds 4e-4 of the impact energy and a tensile stress ρ₀c₀u/2 ≈ 1.5 kPa in
    /// the study's material, a quarter of T₀ — a welded contact holds it, an unbonded one
    /// drifts apart).
    #[serde(default = "default_pull_fraction")]
    pub pull_speed_fraction: f64,
}

fn default_pull_fraction() -> f64 {
    0.02
}

impl AnalysisParams {
    /// Defaults for a lattice of spacing `spacing`.
    pub fn for_spacing(spacing: f64) -> Self {
        AnalysisParams {
            spacing,
            linking_factor: 1.5,
            interaction_range_factor: 2.2,
            solid_density: None,
            large_fragment_min_particles: 10,
            thresholds: ClassificationThresholds::default(),
            settle: SettleThresholds::default(),
            pull_speed_fraction: default_pull_fraction(),
        }
    }

    /// The friends-of-friends linking length, `linking_factor` · d \[m\].
    pub fn linking_length(&self) -> f64 {
        self.linking_factor * self.spacing
    }

    /// The distance within which fragments touch, `interaction_range_factor` · d \[m\].
    pub fn interaction_range(&self) -> f64 {
        self.interaction_range_factor * self.spacing
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        let positive = |field: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(AnalysisError::Parameter { field, problem: format!("must be finite and > 0, got {x}") })
            }
        };
        positive("spacing", self.spacing)?;
        positive("linking_factor", self.linking_factor)?;
        positive("interaction_range_factor", self.interaction_range_factor)?;
        if let Some(rho_s) = self.solid_density {
            positive("solid_density", rho_s)?;
        }
        Ok(())
    }
}

/// What is known about the collision besides its final state.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CollisionContext {
    /// Initial mass of each parent body \[kg\]; body indices in the state index this.
    pub body_masses: Vec<f64>,
    /// Relative speed of approach of the two bodies before contact [m/s].
    pub impact_speed: Option<f64>,
    /// A test pull on the two largest bodies' main parts, made by the caller on this state
    /// (see [`crate::contact`]); `None` when none was made.
    pub contact_probe: Option<ContactProbe>,
    /// Whether the run had settled at this state (see [`crate::assess_settledness`]).
    pub settledness: Option<Settledness>,
}

/// Fragment census.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FragmentCounts {
    /// Number of fragments (friends-of-friends groups, after any split of two bodies).
    pub total: usize,
    /// Fragments with at least `min_particles` particles.
    pub large: usize,
    /// The particle count from which a fragment counts as large
    /// ([`AnalysisParams::large_fragment_min_particles`]).
    pub min_particles: usize,
    /// Fragments of a single particle.
    pub single_particle: usize,
    /// Mass in single-particle fragments \[kg\].
    pub single_particle_mass: f64,
    /// `single_particle_mass` over the total mass.
    pub single_particle_mass_fraction: f64,
    /// Mass in fragments below `min_particles` (single particles included) \[kg\]: the debris.
    pub debris_mass: f64,
    /// `debris_mass` over the total mass.
    pub debris_mass_fraction: f64,
}

/// Everything [`analyse`] finds in one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// The friends-of-friends linking length used \[m\].
    pub linking_length: f64,
    /// Kinetic energy in the centre-of-mass frame \[J\].
    pub kinetic_energy: f64,
    /// All fragments, most massive first.
    pub fragments: Vec<Fragment>,
    /// The fragment census.
    pub counts: FragmentCounts,
    /// The outcome class and the evidence behind it.
    pub outcome: Outcome,
    /// Restitution of the two largest fragments, when both have at least
    /// `large_fragment_min_particles` particles and the impact speed is known.
    pub restitution: Option<Restitution>,
}

/// Find the fragments of `state`, measure them, count them and classify the outcome.
pub fn analyse(
    state: &ParticleState,
    params: &AnalysisParams,
    ctx: &CollisionContext,
) -> Result<Analysis, AnalysisError> {
    params.validate()?;
    let bodies = ctx.body_masses.len();
    if let Some(index) = state.body.iter().position(|b| *b as usize >= bodies) {
        return Err(AnalysisError::UnknownBody { index, body: state.body[index], bodies });
    }
    let mut groups = friends_of_friends(state.position, params.linking_length());
    let range = params.interaction_range();
    let parts = main_parts_motion(state, &groups, &ctx.body_masses, range);
    // The shape of the union, wherever the two parts touch.
    let shape = parts
        .as_ref()
        .filter(|(m, _, _)| m.same_fragment || m.touching())
        .and_then(|(_, a, b)| union_shape(state, a, b, params.spacing));
    let held = ctx.contact_probe.as_ref().map(|p| p.held(params.thresholds.probe_hold_fraction));
    let split = parts
        .as_ref()
        .is_some_and(|(m, _, _)| m.same_fragment && !shape.as_ref().is_some_and(|s| s.one_body) && held == Some(false));
    if split {
        if let Some((_, a, b)) = &parts {
            split_group(&mut groups, a, b);
        }
    }
    let mut measured: Vec<(Fragment, &[u32])> =
        groups.members.iter().map(|m| (measure(state, m, bodies, params.solid_density), m.as_slice())).collect();
    // Most massive first; the stable sort keeps the canonical group order on ties, so the
    // result is deterministic.
    measured.sort_by(|a, b| b.0.mass.total_cmp(&a.0.mass));
    let (fragments, members): (Vec<Fragment>, Vec<&[u32]>) = measured.into_iter().unzip();

    let counts = census(&fragments, params.large_fragment_min_particles);
    let gap = match (members.first(), members.get(1)) {
        (Some(a), Some(b)) => closest_approach(state.position, a, b, range),
        _ => None,
    };
    let (parent_gap, parent_relative_speed) = match members.first() {
        Some(largest) => parent_contact(state, largest, &ctx.body_masses, range),
        None => (None, None),
    };
    let pair = PairContext {
        body_masses: &ctx.body_masses,
        impact_speed: ctx.impact_speed,
        gap,
        interaction_range: range,
        parent_gap,
        parent_relative_speed,
        parts: parts.map(|(m, _, _)| m),
        contact_probe: ctx.contact_probe.clone(),
        shape,
        split_by_probe: split,
        settledness: ctx.settledness.clone(),
    };
    let outcome = classify(&fragments, &pair, &params.thresholds);
    let restitution = match (fragments.first(), fragments.get(1), ctx.impact_speed) {
        (Some(f1), Some(f2), Some(v)) if f2.particles >= params.large_fragment_min_particles => {
            Restitution::new(f1.position_vector(), f1.velocity_vector(), f2.position_vector(), f2.velocity_vector(), v)
        }
        _ => None,
    };
    Ok(Analysis {
        linking_length: params.linking_length(),
        kinetic_energy: state.kinetic_energy(),
        fragments,
        counts,
        outcome,
        restitution,
    })
}

/// The main parts of the two largest bodies and how they move, when both exist.
pub fn main_parts_motion(
    state: &ParticleState,
    groups: &Groups,
    body_masses: &[f64],
    range: f64,
) -> Option<(PartsMotion, BodyPart, BodyPart)> {
    let (Some(large), Some(small)) = outcome::two_largest_bodies(body_masses) else { return None };
    let mut parts = body_parts(state, groups, body_masses.len());
    let (a, b) = (parts[large].take()?, parts[small].take()?);
    Some((PartsMotion::between(state, &a, &b, range), a, b))
}

/// Replace the group holding parts `a` and `b` by the two parts and what else it held.
fn split_group(groups: &mut Groups, a: &BodyPart, b: &BodyPart) {
    let g = a.group;
    let rest: Vec<u32> = groups.members[g]
        .iter()
        .copied()
        .filter(|i| a.members.binary_search(i).is_err() && b.members.binary_search(i).is_err())
        .collect();
    groups.members[g] = a.members.clone();
    groups.members.push(b.members.clone());
    if !rest.is_empty() {
        groups.members.push(rest);
    }
    for (k, members) in groups.members.iter().enumerate() {
        for &i in members {
            groups.label[i as usize] = k as u32;
        }
    }
}

/// How the two largest parent bodies meet inside one fragment: closest distance (within
/// `range`) and relative speed of their parts.
fn parent_contact(
    state: &ParticleState,
    members: &[u32],
    body_masses: &[f64],
    range: f64,
) -> (Option<f64>, Option<f64>) {
    let (Some(large), Some(small)) = outcome::two_largest_bodies(body_masses) else {
        return (None, None);
    };
    let part =
        |b: usize| -> Vec<u32> { members.iter().copied().filter(|&i| state.body[i as usize] as usize == b).collect() };
    let (a, b) = (part(large), part(small));
    if a.is_empty() || b.is_empty() {
        return (None, None);
    }
    let velocity = |ids: &[u32]| {
        let (m, mv) = ids.iter().fold((0.0, Vector3::zeros()), |(m, mv), &i| {
            (m + state.mass[i as usize], mv + state.velocity[i as usize] * state.mass[i as usize])
        });
        mv / m
    };
    (closest_approach(state.position, &a, &b, range), Some((velocity(&a) - velocity(&b)).norm()))
}

fn census(fragments: &[Fragment], min_particles: usize) -> FragmentCounts {
    let total_mass: f64 = fragments.iter().map(|f| f.mass).sum();
    let singles = fragments.iter().filter(|f| f.particles == 1);
    // fold from +0.0: `sum` of no f64 is −0.0, which would print as "-0.0".
    let single_particle_mass = singles.clone().fold(0.0, |m, f| m + f.mass);
    let debris_mass = fragments.iter().filter(|f| f.particles < min_particles).fold(0.0, |m, f| m + f.mass);
    let frac = |m: f64| if total_mass > 0.0 { m / total_mass } else { 0.0 };
    FragmentCounts {
        total: fragments.len(),
        large: fragments.iter().filter(|f| f.particles >= min_particles).count(),
        min_particles,
        single_particle: singles.count(),
        single_particle_mass,
        single_particle_mass_fraction: frac(single_particle_mass),
        debris_mass,
        debris_mass_fraction: frac(debris_mass),
    }
}
