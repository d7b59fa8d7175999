//! The rule of the module documentation, stage by stage: the masses it compares, the
//! evidence it reports, then sticking, two remnants (bouncing or at rest) and
//! fragmentation in that order, each with its sub-label and the sentence that says why.

use super::{ClassificationThresholds, Outcome, OutcomeClass, OutcomeEvidence, PairContext, SubLabel};
use crate::fragment::Fragment;

/// A class, its sub-label and the reason.
type Verdict = (OutcomeClass, SubLabel, String);

/// The masses the rule compares: the two largest parent bodies (L, S) and the two largest
/// fragments (1, 2) with the parent body that contributed most to each (d).
struct Masses<'f> {
    total: f64,
    b_large: Option<usize>,
    b_small: Option<usize>,
    m_large: f64,
    m_small: f64,
    first: Option<&'f Fragment>,
    second: Option<&'f Fragment>,
    m1: f64,
    m2: f64,
    d1: Option<usize>,
    d2: Option<usize>,
}

impl<'f> Masses<'f> {
    fn of(fragments: &'f [Fragment], body_masses: &[f64]) -> Self {
        let (b_large, b_small) = two_largest_bodies(body_masses);
        let (first, second) = (fragments.first(), fragments.get(1));
        Masses {
            total: fragments.iter().map(|f| f.mass).sum(),
            b_large,
            b_small,
            m_large: b_large.map_or(0.0, |b| body_masses[b]),
            m_small: b_small.map_or(0.0, |b| body_masses[b]),
            first,
            second,
            m1: first.map_or(0.0, |f| f.mass),
            m2: second.map_or(0.0, |f| f.mass),
            d1: first.and_then(Fragment::dominant_body),
            d2: second.and_then(Fragment::dominant_body),
        }
    }

    /// What M₁ must exceed for sticking: m_L + f_stick · m_S.
    fn sticking_mass(&self, t: &ClassificationThresholds) -> f64 {
        self.m_large + t.sticking_smaller_fraction * self.m_small
    }
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// Classify the outcome from `fragments` sorted by mass, largest first.
pub fn classify(fragments: &[Fragment], ctx: &PairContext, t: &ClassificationThresholds) -> Outcome {
    let m = Masses::of(fragments, ctx.body_masses);
    let evidence = evidence(&m, ctx, t);
    let (class, sub_label, reason) = match (m.b_large, m.b_small) {
        (Some(b_large), Some(b_small)) => {
            if m.m1 > m.sticking_mass(t) {
                sticking(&m, ctx, t, &evidence)
            } else if let Some(verdict) = two_remnants(&m, [b_large, b_small], ctx, t, &evidence) {
                verdict
            } else {
                fragmentation(&m, ctx, t, &evidence)
            }
        }
        _ => (OutcomeClass::NotACollision, SubLabel::SingleBody, "fewer than two parent bodies".into()),
    };
    Outcome {
        class,
        sub_label,
        settled: ctx.settledness.as_ref().map(|s| s.settled),
        reason,
        evidence,
        settledness: ctx.settledness.clone(),
    }
}

/// The numbers the rule looks at.
fn evidence(m: &Masses, ctx: &PairContext, t: &ClassificationThresholds) -> OutcomeEvidence {
    let exchanged = match (m.first, m.second, m.d1, m.d2) {
        (Some(f1), Some(f2), Some(p1), Some(p2)) if p1 != p2 => f1.mass_by_body[p2] + f2.mass_by_body[p1],
        _ => 0.0,
    };
    let (relative_speed, normal_speed) = match (m.first, m.second) {
        (Some(f1), Some(f2)) => {
            let dv = f1.velocity_vector() - f2.velocity_vector();
            let n = (f1.position_vector() - f2.position_vector()).try_normalize(0.0);
            (Some(dv.norm()), n.map(|n| dv.dot(&n)))
        }
        _ => (None, None),
    };
    let impact_speed = ctx.impact_speed.filter(|v| *v > 0.0);
    let frac = |x: f64| if m.total > 0.0 { x / m.total } else { 0.0 };
    OutcomeEvidence {
        total_mass: m.total,
        larger_body_fraction: frac(m.m_large),
        smaller_body_fraction: frac(m.m_small),
        largest_fraction: frac(m.m1),
        second_fraction: frac(m.m2),
        sticking_threshold: frac(m.sticking_mass(t)),
        largest_parent: m.d1,
        second_parent: m.d2,
        exchanged_fraction: if m.m_small > 0.0 { exchanged / m.m_small } else { 0.0 },
        debris_fraction: frac((m.total - m.m1 - m.m2).max(0.0)),
        relative_speed,
        normal_speed,
        impact_speed,
        relative_speed_ratio: relative_speed.zip(impact_speed).map(|(r, v)| r / v),
        gap: ctx.gap,
        touching: ctx.gap.is_some(),
        interaction_range: ctx.interaction_range,
        parent_gap: ctx.parent_gap,
        parent_relative_speed: ctx.parent_relative_speed,
        parts: ctx.parts.clone(),
        contact_probe: ctx.contact_probe.clone(),
        contact_held: ctx.contact_probe.as_ref().map(|p| p.held(t.probe_hold_fraction)),
        shape: ctx.shape.clone(),
        split_by_probe: ctx.split_by_probe,
    }
}

/// Rule 1: the largest fragment holds the larger body and most of the smaller one. The
/// parts' normal speed decides first: still approaching is unresolved, separating bounces.
fn sticking(m: &Masses, ctx: &PairContext, t: &ClassificationThresholds, evidence: &OutcomeEvidence) -> Verdict {
    let lost = m.total - m.m1;
    let perfect = lost <= t.perfect_sticking_loss * m.m_small;
    let joint = match (ctx.parent_gap, ctx.parent_relative_speed) {
        (Some(g), Some(v)) => format!(
            "; inside it the bodies' particles meet within {g:.3} m and their parts move at {v:.3} m/s relative"
        ),
        _ => String::new(),
    };
    let rest = t.rest_speed_fraction * evidence.impact_speed.unwrap_or(0.0);
    let normal = ctx.parts.as_ref().filter(|p| p.same_fragment).map(|p| p.normal_speed);
    let (class, sub_label, how) = match normal {
        Some(vn) if rest > 0.0 && vn < -rest => (
            OutcomeClass::Unresolved,
            SubLabel::StillApproaching,
            format!("; the parts still approach at {:.3} m/s: the collision was not over", -vn),
        ),
        Some(vn) if rest > 0.0 && vn > rest => (
            OutcomeClass::Bouncing,
            SubLabel::Separating,
            format!("; the parts are still in contact but separate at {vn:.3} m/s"),
        ),
        _ => {
            let sub = if perfect { SubLabel::PerfectSticking } else { SubLabel::PartialSticking };
            (OutcomeClass::Sticking, sub, joined_because(ctx, evidence, normal.is_some()))
        }
    };
    let reason = format!(
        "largest fragment holds {} of the mass, above the sticking threshold {} (larger body + {} of the smaller); \
         mass outside it is {} of the smaller body{joint}{how}",
        pct(evidence.largest_fraction),
        pct(evidence.sticking_threshold),
        t.sticking_smaller_fraction,
        pct(lost / m.m_small),
    );
    (class, sub_label, reason)
}

/// Rule 2: two separate fragments of the two bodies that each keep most of their parent;
/// `None` when the fragments are not such a pair.
fn two_remnants(
    m: &Masses,
    [b_large, b_small]: [usize; 2],
    ctx: &PairContext,
    t: &ClassificationThresholds,
    evidence: &OutcomeEvidence,
) -> Option<Verdict> {
    let pair_of_bodies = matches!((m.d1, m.d2), (Some(p1), Some(p2))
        if p1 != p2 && [p1, p2].contains(&b_large) && [p1, p2].contains(&b_small));
    let kept = |mass: f64, parent: Option<usize>| {
        parent.is_some_and(|p| mass >= t.bouncing_retained_fraction * ctx.body_masses[p])
    };
    if !(pair_of_bodies && kept(m.m1, m.d1) && kept(m.m2, m.d2)) {
        return None;
    }
    let (class, sub_label, why) = remnants_motion(ctx, t, evidence);
    let reason = format!(
        "two separate remnants of bodies {} and {} each keep at least {} of their parent's mass \
         ({} and {} of the total); {why}",
        m.d1.unwrap_or(0),
        m.d2.unwrap_or(0),
        pct(t.bouncing_retained_fraction),
        pct(evidence.largest_fraction),
        pct(evidence.second_fraction),
    );
    Some((class, sub_label, reason))
}

/// How two remnants move: at rest, still approaching, bouncing with or without exchange.
fn remnants_motion(ctx: &PairContext, t: &ClassificationThresholds, evidence: &OutcomeEvidence) -> Verdict {
    let relative_speed_ratio = evidence.relative_speed_ratio;
    if relative_speed_ratio.is_some_and(|r| r <= t.rest_speed_fraction) {
        let contact = match (evidence.touching, evidence.contact_probe.as_ref()) {
            (_, Some(p)) if ctx.split_by_probe => format!(
                "; they touch, but a test pull of {:.3} m/s separated them at {:.3} m/s (no bond){}",
                p.pull_speed,
                p.separation_speed,
                ctx.shape.as_ref().map_or(String::new(), |s| format!(
                    ", and their union has a waist {:.1} spacings deep (two bodies)",
                    s.waist_depth_spacings
                ))
            ),
            (true, _) => "; they touch".to_string(),
            (false, _) => "; they are apart".to_string(),
        };
        (
            OutcomeClass::AtRestWithoutSticking,
            SubLabel::AtRestWithoutSticking,
            format!(
                "relative speed {} of the impact speed ≤ {}{contact}",
                pct(relative_speed_ratio.unwrap_or(0.0)),
                pct(t.rest_speed_fraction)
            ),
        )
    } else if evidence.normal_speed.is_some_and(|vn| vn < 0.0) {
        (
            OutcomeClass::Unresolved,
            SubLabel::StillApproaching,
            "they still approach each other: the collision was not over at the end".to_string(),
        )
    } else if evidence.exchanged_fraction >= t.mass_transfer_fraction {
        (
            OutcomeClass::Bouncing,
            SubLabel::BouncingWithMassTransfer,
            format!("they exchanged {} of the smaller body's mass", pct(evidence.exchanged_fraction)),
        )
    } else {
        (OutcomeClass::Bouncing, SubLabel::Bouncing, "they move apart without notable exchange of mass".to_string())
    }
}

/// Rule 3: fragmentation, with the sub-label judged by the largest fragment and its parent.
fn fragmentation(m: &Masses, ctx: &PairContext, t: &ClassificationThresholds, evidence: &OutcomeEvidence) -> Verdict {
    let (sub_label, why) = match (m.first, m.d1) {
        (Some(f1), Some(p1)) => {
            let parent_mass = ctx.body_masses[p1];
            let own = f1.mass_by_body[p1];
            let gained = f1.mass - own;
            let kept = own / parent_mass;
            if kept < t.disruption_fraction {
                (SubLabel::Fragmentation, format!("the largest fragment kept only {} of its parent's mass", pct(kept)))
            } else if gained >= t.mass_transfer_fraction * m.m_small {
                (
                    SubLabel::MassTransfer,
                    format!(
                        "the largest fragment kept {} of its parent and gained {} of the smaller body's mass",
                        pct(kept),
                        pct(gained / m.m_small)
                    ),
                )
            } else if kept >= 1.0 - t.mass_transfer_fraction {
                (
                    SubLabel::OneBodyDisrupted,
                    format!("the largest fragment kept {} of its parent, the other body broke up", pct(kept)),
                )
            } else {
                (SubLabel::Erosion, format!("the largest fragment kept {} of its parent's mass", pct(kept)))
            }
        }
        _ => (SubLabel::Fragmentation, "no fragment remains".to_string()),
    };
    let reason = format!(
        "neither sticking (largest {} ≤ {}) nor two remnants that each keep {} of their parent; {why}",
        pct(evidence.largest_fraction),
        pct(evidence.sticking_threshold),
        pct(t.bouncing_retained_fraction),
    );
    (OutcomeClass::Fragmentation, sub_label, reason)
}

/// Why the two bodies count as one in a sticking outcome: the pull held, the shape has no
/// waist, or (without either) only friends-of-friends joins them.
fn joined_because(ctx: &PairContext, evidence: &OutcomeEvidence, parts_known: bool) -> String {
    let shape = ctx.shape.as_ref().filter(|s| s.one_body).map(|s| {
        format!(
            "their union has no waist (neck radius {:.3} m against {:.3} m of the narrower part, \
             {:.2} spacings: one body)",
            s.neck_radius, s.section_radius, s.waist_depth_spacings
        )
    });
    match (&ctx.contact_probe, evidence.contact_held, shape) {
        (Some(p), Some(true), shape) => format!(
            "; a test pull of {:.3} m/s held (mean separation speed {:.3} m/s){}",
            p.pull_speed,
            p.separation_speed,
            shape.map_or(String::new(), |s| format!(", and {s}"))
        ),
        (Some(p), Some(false), Some(shape)) => format!(
            "; {shape}, which decides: a test pull of {:.3} m/s separated the parts at {:.3} m/s, \
             but a pull tests the interface, and one body has none",
            p.pull_speed, p.separation_speed
        ),
        (_, _, Some(shape)) => format!("; {shape}; no test pull was made"),
        _ if parts_known => {
            "; no test pull was made and the shape is unknown, so friends-of-friends alone joins them".into()
        }
        _ => String::new(),
    }
}

/// Indices of the most and second most massive bodies (lowest index first on ties).
pub(crate) fn two_largest_bodies(masses: &[f64]) -> (Option<usize>, Option<usize>) {
    let mut order: Vec<usize> = (0..masses.len()).filter(|&b| masses[b] > 0.0).collect();
    order.sort_by(|&a, &b| masses[b].total_cmp(&masses[a]).then(a.cmp(&b)));
    (order.first().copied(), order.get(1).copied())
}
