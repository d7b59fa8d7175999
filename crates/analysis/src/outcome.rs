//! Outcome classification: the study's four outcomes — sticking, at rest without sticking,
//! bouncing, fragmentation — with a finer sub-label, whether the outcome had settled, and
//! the evidence behind it; or **unresolved** when the collision was not over.
//!
//! # Touching is not sticking: what makes two bodies one
//!
//! Friends-of-friends joins two bodies that merely touch. Before the rule below runs, the
//! caller decides whether such a group is one body. Two kinds of evidence count, and
//! either is enough:
//! - **the shape** ([`crate::shape`]): the union of the two parts has no waist — its
//!   narrowest cross-section between their centres is less than one lattice spacing
//!   narrower (in radius) than the parts themselves. This is what the study reads from its
//!   final states ("one disc-like structure" against "two solid half-spheres"), and it is
//!   what "one body" means for a porous aggregate: without surface tension, a waist between
//!   two aggregates only disappears when their material flows into a common region, after
//!   which grains are in contact across the former interface everywhere.
//! - **the test pull** ([`crate::contact`]): pulled apart gently, the contact holds. This
//!   is mechanical sticking through a neck or a dent (Sirono's sticking by penetration).
//!
//! The group is split into the two parts, which then count as two remnants, only when a
//! test pull separated them *and* the shape shows a waist. The shape decides against a
//! failed pull because the pull tests the interface model, not the body: a contact that
//! carries no tension (`body_interface = compressive`) can never hold a flat contact, even
//! one whose two sides have flowed into one disc; the pull still decides for a body with a
//! waist, which is one body only if its neck holds. Without a pull the group stays joined.
//! Both kinds of evidence are reported ([`OutcomeEvidence::shape`],
//! [`OutcomeEvidence::contact_probe`]) and the reason names the one that decided.
//!
//! # Not over yet
//!
//! Two bodies (or the two parts of one group) that still approach each other faster than
//! f_rest · v_impact are in flight or in their compression phase: the class is
//! **unresolved** (`still_approaching`), never a final class, whatever the masses say.
//! Such a run is also never settled.
//!
//! # The rule
//!
//! Let m_L ≥ m_S be the masses of the two most massive parent bodies (the larger and the
//! smaller body; further bodies only add to the total), M₁ ≥ M₂ the masses of the two
//! largest fragments, and d₁, d₂ the parent bodies that contributed most of each. The
//! published rule for equal masses m (Planes et al. 2023) is: sticking if M₁ > 1.5 m,
//! bouncing if M₁ > 0.75 m and M₂ > 0.75 m, fragmentation otherwise. Generalised to unequal
//! masses, in this order:
//!
//! 1. **sticking** if M₁ > m_L + f_stick · m_S (f_stick = ½): the largest fragment holds all
//!    of the larger body's mass plus at least half of the smaller one's — the projectile
//!    was mostly accreted. For m_L = m_S = m this is Planes' 1.5 m.
//!    Inside it, the parts' normal speed decides first: **unresolved** / `still_approaching`
//!    below −f_rest · v_impact, class **bouncing** / `separating` above +f_rest · v_impact.
//! 2. Two separate fragments with d₁ ≠ d₂ the two bodies, M₁ ≥ f_bounce · m_{d₁} and
//!    M₂ ≥ f_bounce · m_{d₂} (f_bounce = ¾): each keeps most of the mass of the body it came
//!    from. For equal masses this is Planes' bouncing rule; the parent check keeps a large
//!    shard of the target from passing for the projectile's remnant when the masses differ
//!    a lot. Then **at rest without sticking** when their relative speed is at most
//!    f_rest · v_impact (5 %: their relative motion carries at most 0.25 % of the impact
//!    energy — the study's "no sticking but vanishing relative velocity"), else
//!    **bouncing**.
//! 3. **fragmentation** otherwise.
//!
//! Sub-labels (after the taxonomy of Güttler et al. 2010):
//! - sticking → `perfect_sticking` when the mass outside the largest fragment is at most
//!   f_perfect · m_S (5 %, Güttler's S1: the projectile sticks with no mass loss), else
//!   `partial_sticking`;
//! - at rest without sticking → `at_rest_without_sticking`;
//! - bouncing → **unresolved** / `still_approaching` when they close in along the line of
//!   centres (the run ended before the collision did), else `bouncing_with_mass_transfer` when the two
//!   remnants hold, between them, at least f_transfer · m_S of each other's material
//!   (Güttler's B2), else `bouncing`;
//! - fragmentation, judged by the largest fragment and its parent body p (the body that
//!   contributed most to it): `fragmentation` when it kept less than f_disrupt (½) of p
//!   (disruption; Güttler's F1 — this includes a welded neck of both bodies with the rest
//!   of each flying off); otherwise, with p surviving, `mass_transfer` when the survivor
//!   also holds at least f_transfer · m_S of the other bodies' material (the projectile was
//!   destroyed and part of it stuck — Güttler's S4 growth mode, but with less than f_stick
//!   of it accreted), else `one_body_disrupted` when it kept at least 1 − f_transfer of p
//!   (one body intact, the other broke up), else `erosion` (Güttler's F2: the survivor lost
//!   a notable part of itself).
//!
//! Whether the two largest fragments touch is reported as evidence (`touching`, `gap`).
//!
//! # Settled
//!
//! [`Outcome::settled`] says whether the outcome had stopped changing at the end of the run
//! ([`crate::Settledness`]); a class with `settled: false` is provisional.

mod rule;

pub use rule::classify;
pub(crate) use rule::two_largest_bodies;

use serde::{Deserialize, Serialize};

use crate::contact::{ContactProbe, PartsMotion, Settledness};
use crate::shape::UnionShape;

/// The thresholds of the rule (module documentation); defaults as given there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClassificationThresholds {
    /// f_stick: fraction of the smaller body the largest fragment must hold beyond the larger.
    pub sticking_smaller_fraction: f64,
    /// f_bounce: fraction of its parent's mass each of two remnants must keep to bounce.
    pub bouncing_retained_fraction: f64,
    /// f_perfect: largest mass outside the merged body, over the smaller body's mass.
    pub perfect_sticking_loss: f64,
    /// f_rest: relative speed over impact speed below which bounced bodies are at rest.
    pub rest_speed_fraction: f64,
    /// f_transfer: exchanged or gained mass over the smaller body's mass for mass transfer;
    /// also the loss below which a survivor counts as intact.
    pub mass_transfer_fraction: f64,
    /// f_disrupt: fraction of its parent the largest fragment keeps at least in erosion.
    pub disruption_fraction: f64,
    /// A test pull held when the parts' mean separation speed stayed below this fraction
    /// of the pull speed (default ½: free parts drift apart at the full pull speed, a bond
    /// turns the pull into an oscillation with a mean near zero).
    pub probe_hold_fraction: f64,
}

impl Default for ClassificationThresholds {
    fn default() -> Self {
        ClassificationThresholds {
            sticking_smaller_fraction: 0.5,
            bouncing_retained_fraction: 0.75,
            perfect_sticking_loss: 0.05,
            rest_speed_fraction: 0.05,
            mass_transfer_fraction: 0.05,
            disruption_fraction: 0.5,
            probe_hold_fraction: 0.5,
        }
    }
}

/// The outcome of a collision: one of the study's four (docs/model.md §6), or why there is
/// none. The rule is in the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeClass {
    /// The largest fragment holds the larger body and at least f_stick of the smaller one:
    /// the projectile was mostly accreted (rule 1).
    Sticking,
    /// Two remnants that do not stick but end with vanishing relative velocity.
    AtRestWithoutSticking,
    /// Two remnants that each keep most of their parent body and move apart (rule 2), or
    /// the parts of one group that separate while still in contact.
    Bouncing,
    /// Neither sticking nor two remnants: at least one body broke up (rule 3; the sub-label
    /// says how).
    Fragmentation,
    /// Fewer than two parent bodies: there was no collision to classify.
    NotACollision,
    /// The collision was not over at the end: the bodies still approach each other (in
    /// flight or in their compression phase). No final class; run longer.
    Unresolved,
}

impl OutcomeClass {
    /// Every class, in the order figures list them.
    pub const ALL: [OutcomeClass; 6] = [
        OutcomeClass::Sticking,
        OutcomeClass::AtRestWithoutSticking,
        OutcomeClass::Bouncing,
        OutcomeClass::Fragmentation,
        OutcomeClass::NotACollision,
        OutcomeClass::Unresolved,
    ];

    /// The name the API, `result.json` and the figures use (its serde name).
    pub fn as_str(&self) -> &'static str {
        match self {
            OutcomeClass::Sticking => "sticking",
            OutcomeClass::AtRestWithoutSticking => "at_rest_without_sticking",
            OutcomeClass::Bouncing => "bouncing",
            OutcomeClass::Fragmentation => "fragmentation",
            OutcomeClass::NotACollision => "not_a_collision",
            OutcomeClass::Unresolved => "unresolved",
        }
    }

    /// Whether this is one of the final outcomes (not unresolved, not "no collision").
    pub fn is_final(&self) -> bool {
        !matches!(self, OutcomeClass::Unresolved | OutcomeClass::NotACollision)
    }
}

/// The finer label within a class, after Güttler et al. (2010); the thresholds are those of
/// the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SubLabel {
    /// Sticking with at most f_perfect · m_S outside the largest fragment: the projectile
    /// sticks with no mass loss (Güttler's S1).
    PerfectSticking,
    /// Sticking with more mass lost than that.
    PartialSticking,
    /// Two remnants at rest relative to each other, not stuck: the study's "no sticking but
    /// vanishing relative velocity".
    AtRestWithoutSticking,
    /// Two remnants (or two parts of one group) that still close in on each other: the run
    /// ended too early.
    StillApproaching,
    /// The two bodies' parts are still in contact but move apart.
    Separating,
    /// Bouncing remnants that hold, between them, at least f_transfer · m_S of each other's
    /// material (Güttler's B2).
    BouncingWithMassTransfer,
    /// Bouncing without notable exchange of mass.
    Bouncing,
    /// The largest fragment's parent survived and gained at least f_transfer · m_S of the
    /// other bodies' material, less than sticking needs (Güttler's S4).
    MassTransfer,
    /// The largest fragment kept at least 1 − f_transfer of its parent: one body intact,
    /// the other broke up.
    OneBodyDisrupted,
    /// The largest fragment kept between f_disrupt and 1 − f_transfer of its parent: the
    /// survivor lost a notable part of itself (Güttler's F2).
    Erosion,
    /// The largest fragment kept less than f_disrupt of its parent, or no fragment remains:
    /// disruption (Güttler's F1).
    Fragmentation,
    /// Fewer than two parent bodies (class `not_a_collision`).
    SingleBody,
}

impl SubLabel {
    /// The name the API and `result.json` use (its serde name).
    pub fn as_str(&self) -> &'static str {
        match self {
            SubLabel::PerfectSticking => "perfect_sticking",
            SubLabel::PartialSticking => "partial_sticking",
            SubLabel::AtRestWithoutSticking => "at_rest_without_sticking",
            SubLabel::StillApproaching => "still_approaching",
            SubLabel::Separating => "separating",
            SubLabel::BouncingWithMassTransfer => "bouncing_with_mass_transfer",
            SubLabel::Bouncing => "bouncing",
            SubLabel::MassTransfer => "mass_transfer",
            SubLabel::OneBodyDisrupted => "one_body_disrupted",
            SubLabel::Erosion => "erosion",
            SubLabel::Fragmentation => "fragmentation",
            SubLabel::SingleBody => "single_body",
        }
    }
}

/// The numbers the rule looked at. Mass fractions are of the total mass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutcomeEvidence {
    /// M_total, the mass of all fragments \[kg\].
    pub total_mass: f64,
    /// m_L / M_total: the larger parent body's share of the mass.
    pub larger_body_fraction: f64,
    /// m_S / M_total: the smaller parent body's share.
    pub smaller_body_fraction: f64,
    /// M₁ / M_total: the largest fragment's share.
    pub largest_fraction: f64,
    /// M₂ / M_total: the second largest fragment's share (0 when only one fragment exists).
    pub second_fraction: f64,
    /// (m_L + f_stick · m_S) / M_total: what M₁ / M_total must exceed for sticking.
    pub sticking_threshold: f64,
    /// d₁, the parent body that contributed most to the largest fragment.
    pub largest_parent: Option<usize>,
    /// d₂, the same for the second largest fragment.
    pub second_parent: Option<usize>,
    /// Mass each of the two largest holds from the other's parent, summed, over m_S.
    pub exchanged_fraction: f64,
    /// Mass outside the two largest fragments over M_total.
    pub debris_fraction: f64,
    /// |v₁ − v₂| of the two largest fragments [m/s].
    pub relative_speed: Option<f64>,
    /// (v₁ − v₂)·n̂ along the line of centres, positive while separating [m/s].
    pub normal_speed: Option<f64>,
    /// v_impact, the bodies' relative speed of approach before contact [m/s], when known
    /// and positive.
    pub impact_speed: Option<f64>,
    /// relative_speed / impact_speed.
    pub relative_speed_ratio: Option<f64>,
    /// Closest distance between particles of the two largest fragments \[m\], when within
    /// the interaction range; `None` when farther apart.
    pub gap: Option<f64>,
    /// The two largest fragments are within the interaction range (kernel support).
    pub touching: bool,
    /// Distance within which particles of different fragments still interact \[m\] (the
    /// kernel support 2h).
    pub interaction_range: f64,
    /// Inside the largest fragment, the closest distance between particles of the larger
    /// and of the smaller body \[m\] (`None` when one of them is absent or farther than the
    /// interaction range): about one spacing where the bodies are welded together, near the
    /// linking length where they barely touch.
    pub parent_gap: Option<f64>,
    /// Inside the largest fragment, the speed of the smaller body's part relative to the
    /// larger body's part [m/s]; ≈ 0 for a body that moves as one.
    pub parent_relative_speed: Option<f64>,
    /// The main parts of the two largest bodies at the end, before any split.
    pub parts: Option<PartsMotion>,
    /// The test pull on the two parts, when one was made (they touched, at rest).
    pub contact_probe: Option<ContactProbe>,
    /// Whether the pull held; `None` without a pull.
    pub contact_held: Option<bool>,
    /// The shape of the union of the two parts, when they touch ([`crate::union_shape`]).
    #[serde(default)]
    pub shape: Option<UnionShape>,
    /// The parts' group was split: the pull did not hold and the union has a waist.
    pub split_by_probe: bool,
}

/// The classified outcome of one state of a collision, with the evidence behind it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Which of the study's outcomes, or unresolved / not a collision.
    pub class: OutcomeClass,
    /// The finer label within the class.
    pub sub_label: SubLabel,
    /// Whether the outcome had settled at the end (`None`: not assessed). A class with
    /// `false` is provisional.
    pub settled: Option<bool>,
    /// One sentence: which condition decided.
    pub reason: String,
    /// The numbers the rule looked at.
    pub evidence: OutcomeEvidence,
    /// The settledness test behind `settled`, when one was made.
    pub settledness: Option<Settledness>,
}

/// What the classifier needs besides the fragments.
#[derive(Clone, Debug, PartialEq)]
pub struct PairContext<'a> {
    /// Initial mass of each parent body \[kg\].
    pub body_masses: &'a [f64],
    /// Relative speed of approach before contact [m/s].
    pub impact_speed: Option<f64>,
    /// Closest distance of the two largest fragments \[m\], if within `interaction_range`.
    pub gap: Option<f64>,
    /// Distance within which particles interact \[m\] (the kernel support 2h).
    pub interaction_range: f64,
    /// See [`OutcomeEvidence::parent_gap`].
    pub parent_gap: Option<f64>,
    /// See [`OutcomeEvidence::parent_relative_speed`].
    pub parent_relative_speed: Option<f64>,
    /// The main parts of the two largest bodies and how they move, when both exist.
    pub parts: Option<PartsMotion>,
    /// The test pull on those parts, when one was made.
    pub contact_probe: Option<ContactProbe>,
    /// The shape of their union, when they touch.
    pub shape: Option<UnionShape>,
    /// The caller split the parts' group in two: the pull did not hold and the union has
    /// a waist.
    pub split_by_probe: bool,
    /// Whether the run had settled, when that was assessed.
    pub settledness: Option<Settledness>,
}
