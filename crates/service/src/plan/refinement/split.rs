//! Which cells to split next, and the points that adds. Pure: the same points and
//! statuses always give the same new points in the same order.

use std::collections::{BTreeMap, BTreeSet};

use super::lattice::{by_slice, Cell, Lattice, PointId};

/// What is known about a point, as refinement sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// A result with this class; `settled` false marks a provisional class.
    Class {
        /// The outcome class.
        class: String,
        /// Whether the bodies had settled by the end of the run.
        settled: bool,
    },
    /// Failed for good.
    Failed,
    /// Pending or running: no answer yet.
    Open,
    /// Cancelled: no answer, and none coming.
    Cancelled,
}

/// A point a refinement step adds, with the level of the cells it splits into.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NewPoint {
    /// Where it is.
    pub id: PointId,
    /// Its refinement level (1 for points splitting cells of the initial grid).
    pub level: u32,
}

/// Why a cell wants splitting: two classes meet in it (first), or a point in it failed or
/// has not settled (after, as budget allows).
fn urgency(cell: &Cell, points: &BTreeMap<Vec<u64>, Status>) -> Option<u8> {
    let mut classes = BTreeSet::new();
    let mut doubtful = false;
    for p in cell.half_points() {
        match points.get(&p) {
            Some(Status::Class { class, settled }) => {
                classes.insert(class.as_str());
                doubtful |= !settled;
            }
            Some(Status::Failed) => doubtful = true,
            _ => {}
        }
    }
    match (classes.len() > 1, doubtful) {
        (true, _) => Some(0),
        (false, true) => Some(1),
        _ => None,
    }
}

/// The next refinement step: among the leaves that want splitting, those of the lowest
/// level, most urgent first, then in lattice order; each split adds the points of its
/// children's corners that are not yet there. A split that does not fit the budget left is
/// skipped whole (never half a cell). Empty when refinement is over.
pub fn next_points(lattice: &Lattice, known: &BTreeMap<PointId, Status>, budget_left: u64) -> Vec<NewPoint> {
    let mut wanted: Vec<(u32, u8, Vec<u32>, Cell)> = Vec::new();
    for (slice, points) in by_slice(known) {
        for cell in lattice.leaves(|c| points.contains_key(c)) {
            if cell.level >= lattice.depth {
                continue;
            }
            if let Some(u) = urgency(&cell, &points) {
                wanted.push((cell.level, u, slice.clone(), cell));
            }
        }
    }
    let Some(level) = wanted.iter().map(|w| w.0).min() else { return Vec::new() };
    wanted.retain(|w| w.0 == level);
    wanted.sort();
    let mut added: BTreeSet<PointId> = BTreeSet::new();
    let mut out = Vec::new();
    for (_, _, slice, cell) in wanted {
        let fresh: Vec<PointId> = cell
            .half_points()
            .into_iter()
            .map(|coord| PointId { slice: slice.clone(), coord })
            .filter(|id| !known.contains_key(id) && !added.contains(id))
            .collect();
        if fresh.len() as u64 > budget_left - out.len() as u64 {
            continue;
        }
        for id in fresh {
            added.insert(id.clone());
            out.push(NewPoint { id, level: level + 1 });
        }
    }
    out
}
