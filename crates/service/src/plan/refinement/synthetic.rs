//! Refinement against a classifier whose boundary is known: a circle in the unit square.
//! The refined points must gather at the circle, the recovered boundary must lie within
//! one finest cell of it, and the map they give must misclassify far less area than a
//! regular grid of as many points. (The numbers are quoted in crates/service/README.md;
//! `cargo test -p accrete-service synthetic -- --nocapture` prints them.)

use std::collections::BTreeMap;

use super::boundary::boundaries;
use super::*;

const CENTRE: [f64; 2] = [0.42, 0.37];
const RADIUS: f64 = 0.31;

fn truth(p: [f64; 2]) -> &'static str {
    if (p[0] - CENTRE[0]).hypot(p[1] - CENTRE[1]) < RADIUS {
        "sticking"
    } else {
        "bouncing"
    }
}

fn distance_to_curve(p: [f64; 2]) -> f64 {
    ((p[0] - CENTRE[0]).hypot(p[1] - CENTRE[1]) - RADIUS).abs()
}

/// A 5 × 5 grid on [0, 1]², refined to `depth` with `budget` points, the classifier
/// answering each step's points (as the workers would). Returns the lattice, every point
/// with its position, and the order the points were added in.
fn refine(
    depth: u32,
    budget: u64,
    classify: impl Fn([f64; 2]) -> Status,
) -> (Lattice, BTreeMap<PointId, Status>, Vec<NewPoint>) {
    let axis = LatticeAxis::new(&[0.0, 0.25, 0.5, 0.75, 1.0], false);
    let lattice = Lattice { axes: vec![axis.clone(), axis], depth };
    let at = |id: &PointId| [0, 1].map(|k| lattice.axes[k].value_at(id.coord[k] as f64, depth));
    let mut known = BTreeMap::new();
    for i in 0..5u64 {
        for j in 0..5u64 {
            let id = PointId { slice: vec![], coord: vec![i << depth, j << depth] };
            known.insert(id.clone(), classify(at(&id)));
        }
    }
    let mut order = Vec::new();
    loop {
        let new = next_points(&lattice, &known, budget - order.len() as u64);
        if new.is_empty() {
            break;
        }
        for p in &new {
            assert!(known.insert(p.id.clone(), classify(at(&p.id))).is_none(), "a point was added twice");
        }
        order.extend(new);
    }
    (lattice, known, order)
}

fn settled(p: [f64; 2]) -> Status {
    Status::Class { class: truth(p).into(), settled: true }
}

/// Fraction of [0, 1]² whose nearest sample has another class than the truth there.
fn misclassified(samples: &[([f64; 2], &str)]) -> f64 {
    let n = 300;
    let mut wrong = 0;
    for i in 0..n {
        for j in 0..n {
            let p = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64];
            let d = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
            let nearest = samples.iter().min_by(|a, b| d(a.0).total_cmp(&d(b.0))).expect("samples");
            wrong += (nearest.1 != truth(p)) as u32;
        }
    }
    wrong as f64 / (n * n) as f64
}

#[test]
fn refined_points_gather_at_the_boundary_and_trace_it_within_one_finest_cell() {
    let depth = 4;
    let (lattice, known, order) = refine(depth, 400, settled);
    let h = 0.25 / (1 << depth) as f64;
    let at = |c: &[u64]| [0, 1].map(|k| lattice.axes[k].value_at(c[k] as f64, depth));
    assert!(!order.is_empty() && order.len() <= 400);
    assert_eq!(order.iter().map(|p| p.level).max(), Some(depth), "refinement reached the finest level");

    // Concentration: the refined points lie in the band within 4 finest cells of the curve,
    // which is about a tenth of the square.
    let near = order.iter().filter(|p| distance_to_curve(at(&p.id.coord)) <= 4.0 * h).count();
    let band = 2.0 * 4.0 * h * std::f64::consts::TAU * RADIUS;
    println!("refined: {} points, {near} within 4 finest cells of the curve (band area {band:.3})", order.len());
    assert!(near as f64 >= 0.8 * order.len() as f64, "{near} of {} near the curve", order.len());

    // The boundary: every segment within one finest cell (its diagonal) of the curve.
    let plane: BTreeMap<[u64; 2], Option<String>> = known
        .iter()
        .map(|(id, s)| {
            let class = match s {
                Status::Class { class, .. } => Some(class.clone()),
                _ => None,
            };
            ([id.coord[0], id.coord[1]], class)
        })
        .collect();
    let segments = boundaries(&lattice, &plane);
    assert!(segments.len() > 20, "{} segments", segments.len());
    let mut worst: f64 = 0.0;
    for s in &segments {
        for t in 0..=10 {
            let f = t as f64 / 10.0;
            let c = [0, 1].map(|k| s.from[k] + f * (s.to[k] - s.from[k]));
            worst = worst.max(distance_to_curve([c[0] * h, c[1] * h]));
        }
        assert_eq!(s.classes, ["bouncing".to_string(), "sticking".to_string()]);
    }
    println!(
        "boundary: {} segments, at most {:.4} from the curve (finest cell {h:.4}, diagonal {:.4})",
        segments.len(),
        worst,
        h * 2f64.sqrt()
    );
    assert!(worst <= h * 2f64.sqrt(), "a segment is {worst} from the curve");
    // It goes all the way round: some segment comes near every point of the circle.
    for k in 0..64 {
        let a = k as f64 / 64.0 * std::f64::consts::TAU;
        let p = [CENTRE[0] + RADIUS * a.cos(), CENTRE[1] + RADIUS * a.sin()];
        let close = segments.iter().any(|s| {
            let m = [(s.from[0] + s.to[0]) * h / 2.0, (s.from[1] + s.to[1]) * h / 2.0];
            (m[0] - p[0]).hypot(m[1] - p[1]) <= 2.0 * h
        });
        assert!(close, "no boundary near {p:?}");
    }

    // Against a regular grid of (at most) as many points.
    let total = known.len();
    let m = (total as f64).sqrt().floor() as usize;
    let regular: Vec<([f64; 2], &str)> = (0..m * m)
        .map(|k| {
            let p = [(k / m) as f64 / (m - 1) as f64, (k % m) as f64 / (m - 1) as f64];
            (p, truth(p))
        })
        .collect();
    let refined: Vec<([f64; 2], &str)> = known
        .iter()
        .map(|(id, s)| match s {
            Status::Class { class, .. } => (at(&id.coord), if class == "sticking" { "sticking" } else { "bouncing" }),
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    let (e_refined, e_regular) = (misclassified(&refined), misclassified(&regular));
    println!(
        "misclassified area: refined {total} points {:.2} %, regular {m} × {m} = {} points {:.2} %",
        100.0 * e_refined,
        m * m,
        100.0 * e_regular
    );
    assert!(e_refined < 0.5 * e_regular, "refined {e_refined} vs regular {e_regular}");
}

#[test]
fn refinement_is_deterministic_and_respects_budget_and_depth() {
    let a = refine(3, 57, settled);
    let b = refine(3, 57, settled);
    assert_eq!(a.2, b.2, "same results, same points in the same order");
    assert!(a.2.len() <= 57);
    assert!(a.2.iter().all(|p| (1..=3).contains(&p.level)));
    // One class everywhere: nothing to refine.
    let (_, _, none) = refine(4, 100, |_| Status::Class { class: "sticking".into(), settled: true });
    assert!(none.is_empty());
}

#[test]
fn unsettled_and_failed_points_are_refined_around_after_class_changes() {
    // One failed point at the centre of a region of one class draws refinement to itself.
    let (lattice, _, order) = refine(2, 1000, |p| {
        if (p[0] - 0.5).abs() < 1e-9 && (p[1] - 0.5).abs() < 1e-9 {
            Status::Failed
        } else {
            Status::Class { class: "bouncing".into(), settled: true }
        }
    });
    assert!(!order.is_empty());
    let at = |c: &[u64]| [0, 1].map(|k| lattice.axes[k].value_at(c[k] as f64, 2));
    assert!(order.iter().all(|p| {
        let q = at(&p.id.coord);
        (q[0] - 0.5).abs() <= 0.25 && (q[1] - 0.5).abs() <= 0.25
    }));
    // Everything unsettled: every cell is doubtful, so all are split, level by level.
    let (_, _, all) = refine(1, 1000, |_| Status::Class { class: "sticking".into(), settled: false });
    assert_eq!(all.len(), 9 * 9 - 25);
}
