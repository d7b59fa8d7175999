//! A sparse uniform cell grid keyed by integer cell coordinates.
//!
//! After a collision, debris can fly many body radii away, so the bounding box of the
//! particles can be huge and nearly empty. A hash map from occupied cells to their particles
//! costs memory proportional to the particle count, never to the box volume.

use std::collections::HashMap;

use nalgebra::Vector3;

/// Integer coordinates of a cell.
pub(crate) type CellKey = [i64; 3];

/// Occupied cells of edge `cell` and the particle indices in each.
pub(crate) struct CellGrid {
    cell: f64,
    cells: HashMap<CellKey, Vec<u32>>,
}

impl CellGrid {
    /// Bin the particles `members` (indices into `positions`) into cells of edge `cell` (> 0).
    pub(crate) fn new(positions: &[Vector3<f64>], members: impl Iterator<Item = u32>, cell: f64) -> Self {
        debug_assert!(cell > 0.0 && cell.is_finite());
        let mut cells: HashMap<CellKey, Vec<u32>> = HashMap::new();
        for i in members {
            cells.entry(key(&positions[i as usize], cell)).or_default().push(i);
        }
        CellGrid { cell, cells }
    }

    /// The cell containing `x`.
    pub(crate) fn key_of(&self, x: &Vector3<f64>) -> CellKey {
        key(x, self.cell)
    }

    /// Occupied cells and their particles.
    pub(crate) fn cells(&self) -> impl Iterator<Item = (&CellKey, &Vec<u32>)> {
        self.cells.iter()
    }

    /// Particles in the 27 cells around (and including) `k`.
    pub(crate) fn neighbourhood(&self, k: CellKey) -> impl Iterator<Item = u32> + '_ {
        NEIGHBOUR_OFFSETS.iter().flat_map(move |d| {
            let nk = [k[0].wrapping_add(d[0]), k[1].wrapping_add(d[1]), k[2].wrapping_add(d[2])];
            self.cells.get(&nk).into_iter().flatten().copied()
        })
    }
}

fn key(x: &Vector3<f64>, cell: f64) -> CellKey {
    // `as` saturates for out-of-range floats; positions are checked finite before binning.
    [(x.x / cell).floor() as i64, (x.y / cell).floor() as i64, (x.z / cell).floor() as i64]
}

const NEIGHBOUR_OFFSETS: [[i64; 3]; 27] = {
    let mut out = [[0i64; 3]; 27];
    let mut n = 0;
    let mut i = -1;
    while i <= 1 {
        let mut j = -1;
        while j <= 1 {
            let mut k = -1;
            while k <= 1 {
                out[n] = [i, j, k];
                n += 1;
                k += 1;
            }
            j += 1;
        }
        i += 1;
    }
    out
};

/// Smallest distance between a particle of group `a` and one of group `b`, if it is at most
/// `range`; `None` when the groups are farther apart than `range` (or one is empty).
///
/// O(|a| + |b|): only `a` is binned, each particle of `b` looks at its 27 cells.
pub fn closest_approach(positions: &[Vector3<f64>], a: &[u32], b: &[u32], range: f64) -> Option<f64> {
    if a.is_empty() || b.is_empty() || range.is_nan() || range <= 0.0 {
        return None;
    }
    let grid = CellGrid::new(positions, a.iter().copied(), range);
    let mut best = f64::INFINITY;
    for &j in b {
        let xj = &positions[j as usize];
        for i in grid.neighbourhood(grid.key_of(xj)) {
            let d2 = (positions[i as usize] - xj).norm_squared();
            if d2 < best {
                best = d2;
            }
        }
    }
    let d = best.sqrt();
    (d <= range).then_some(d)
}
