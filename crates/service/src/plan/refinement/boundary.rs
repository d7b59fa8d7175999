//! Boundaries between classes on a refined 2-D map: a marching-squares variant on the
//! quadtree's leaves. Walking round each leaf through every point on its edges (its
//! corners and the points of finer neighbours), a change of class between two neighbours
//! on the walk places a crossing half-way between them; a leaf with two crossings joins
//! them, one with more (a saddle, or three classes) joins each to its centre. Two leaves
//! sharing an edge see the same points on it, so their segments meet.

use std::collections::BTreeMap;

use super::lattice::Lattice;

/// A piece of boundary, in (fractional) lattice coordinates, with the classes it separates
/// (in alphabetical order).
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// One end.
    pub from: [f64; 2],
    /// The other end.
    pub to: [f64; 2],
    /// The classes on either side.
    pub classes: [String; 2],
}

/// The boundary segments of a 2-D lattice whose points have the given classes (`None`:
/// present, but without a class: failed, pending or cancelled; such points still shape
/// the tree but separate nothing).
pub fn boundaries(lattice: &Lattice, points: &BTreeMap<[u64; 2], Option<String>>) -> Vec<Segment> {
    assert_eq!(lattice.axes.len(), 2, "a boundary is drawn on a plane");
    let mut out = Vec::new();
    for cell in lattice.leaves(|c| points.contains_key(&[c[0], c[1]])) {
        let (x0, y0, s) = (cell.corner[0], cell.corner[1], cell.size);
        // Counter-clockwise from the lowest corner, one finest step at a time.
        let walk = (0..s)
            .map(|i| [x0 + i, y0])
            .chain((0..s).map(|i| [x0 + s, y0 + i]))
            .chain((0..s).map(|i| [x0 + s - i, y0 + s]))
            .chain((0..s).map(|i| [x0, y0 + s - i]));
        let ring: Vec<([u64; 2], &str)> =
            walk.filter_map(|p| points.get(&p).and_then(|c| c.as_deref()).map(|c| (p, c))).collect();
        let mut crossings: Vec<([f64; 2], [String; 2])> = Vec::new();
        for (i, &(a, ca)) in ring.iter().enumerate() {
            let (b, cb) = ring[(i + 1) % ring.len()];
            if ca != cb {
                let mid = [(a[0] + b[0]) as f64 / 2.0, (a[1] + b[1]) as f64 / 2.0];
                let mut pair = [ca.to_string(), cb.to_string()];
                pair.sort();
                crossings.push((mid, pair));
            }
        }
        match crossings.len() {
            0 => {}
            2 => out.push(Segment { from: crossings[0].0, to: crossings[1].0, classes: crossings[0].1.clone() }),
            _ => {
                let centre = [x0 as f64 + s as f64 / 2.0, y0 as f64 + s as f64 / 2.0];
                for (at, classes) in crossings {
                    out.push(Segment { from: at, to: centre, classes });
                }
            }
        }
    }
    out
}
