//! Neighbour search: a sparse cell list and Verlet neighbour lists with a skin.
//!
//! Cells of size equal to the search radius are keyed by their integer coordinates and
//! stored only where particles are (a sorted list plus a hash map), so debris flying far
//! away costs one cell each instead of a grid over the empty space between.

use std::collections::HashMap;

use nalgebra::Vector3;
use rayon::prelude::*;

type CellKey = (i32, i32, i32);

fn cell_key(x: &Vector3<f64>, inv_size: f64) -> CellKey {
    // `as` saturates, so particles at absurd distances share an edge cell instead of
    // overflowing; they are then simply checked against more candidates.
    ((x.x * inv_size).floor() as i32, (x.y * inv_size).floor() as i32, (x.z * inv_size).floor() as i32)
}

/// Occupied cells, particles sorted by cell.
pub struct CellList {
    /// Particle indices sorted by (cell key, index).
    pub order: Vec<u32>,
    /// Cell `c` holds `order[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    keys: Vec<CellKey>,
    lookup: HashMap<CellKey, u32>,
}

impl CellList {
    /// Sort `positions` into cubic cells of edge `cell_size` [m] (the search radius).
    pub fn build(positions: &[Vector3<f64>], cell_size: f64) -> Self {
        let inv = 1.0 / cell_size;
        let mut keyed: Vec<(CellKey, u32)> =
            positions.par_iter().enumerate().map(|(i, x)| (cell_key(x, inv), i as u32)).collect();
        keyed.par_sort_unstable();
        let mut order = Vec::with_capacity(keyed.len());
        let mut start = Vec::new();
        let mut keys = Vec::new();
        for (k, (key, i)) in keyed.iter().enumerate() {
            if keys.last() != Some(key) {
                keys.push(*key);
                start.push(k as u32);
            }
            order.push(*i);
        }
        start.push(keyed.len() as u32);
        let lookup = keys.iter().enumerate().map(|(c, k)| (*k, c as u32)).collect();
        CellList { order, start, keys, lookup }
    }

    /// Number of occupied cells.
    pub fn cell_count(&self) -> usize {
        self.keys.len()
    }

    fn members(&self, cell: u32) -> &[u32] {
        &self.order[self.start[cell as usize] as usize..self.start[cell as usize + 1] as usize]
    }

    /// The occupied cells among the 27 around (and including) `cell`.
    fn surrounding(&self, cell: usize) -> Vec<u32> {
        let (x, y, z) = self.keys[cell];
        let mut out = Vec::with_capacity(27);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = (x.saturating_add(dx), y.saturating_add(dy), z.saturating_add(dz));
                    if let Some(&c) = self.lookup.get(&key) {
                        out.push(c);
                    }
                }
            }
        }
        out
    }
}

/// Neighbour lists in compressed rows: the neighbours of `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, sorted, without `i` itself.
pub struct NeighbourList {
    /// Row starts: `n + 1` entries, the last one the total number of pairs.
    pub offsets: Vec<u32>,
    /// Neighbour indices of all particles, row after row.
    pub indices: Vec<u32>,
    /// Search radius used (kernel support plus skin).
    pub radius: f64,
    /// Positions at build time, to decide when the skin is used up.
    anchor: Vec<Vector3<f64>>,
}

impl NeighbourList {
    /// All pairs closer than `radius`.
    pub fn build(positions: &[Vector3<f64>], radius: f64) -> Self {
        let cells = CellList::build(positions, radius);
        Self::from_cells(positions, radius, &cells)
    }

    fn from_cells(positions: &[Vector3<f64>], radius: f64, cells: &CellList) -> Self {
        let r2 = radius * radius;
        // Per cell: the candidates of the 27 cells around it gathered once, sorted by index,
        // positions split by axis; then for every member one branch-free pass over them
        // (the distance loop vectorises, and a pair inside the radius only advances the
        // write position, so the 1-in-5 hits cost no mispredicted branch), which keeps
        // each member's list sorted without a sort of its own. (Hand-written: a list per
        // particle cost an allocation each and a walk over the cells' scattered members
        // per particle; a sort per member was a fifth of a rebuild.)
        let per_cell: Vec<(Vec<u32>, Vec<u32>)> = (0..cells.cell_count())
            .into_par_iter()
            .map_init(Candidates::default, |cand, c| {
                cand.gather(cells, c, positions);
                let members = cells.members(c as u32);
                let mut counts = Vec::with_capacity(members.len());
                let mut flat = Vec::with_capacity(members.len() * cand.index.len() / 4);
                for &i in members {
                    let start = flat.len();
                    cand.within(positions[i as usize], i, r2, &mut flat);
                    counts.push((flat.len() - start) as u32);
                }
                (counts, flat)
            })
            .collect();
        let n = positions.len();
        let mut count_of = vec![0u32; n];
        for (c, (counts, _)) in per_cell.iter().enumerate() {
            for (&i, &k) in cells.members(c as u32).iter().zip(counts) {
                count_of[i as usize] = k;
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        for c in &count_of {
            offsets.push(offsets.last().unwrap() + c);
        }
        let mut indices = vec![0u32; *offsets.last().unwrap() as usize];
        for (c, (counts, flat)) in per_cell.iter().enumerate() {
            let mut from = 0;
            for (&i, &k) in cells.members(c as u32).iter().zip(counts) {
                let at = offsets[i as usize] as usize;
                indices[at..at + k as usize].copy_from_slice(&flat[from..from + k as usize]);
                from += k as usize;
            }
        }
        NeighbourList { offsets, indices, radius, anchor: positions.to_vec() }
    }

    /// The neighbours of particle `i` within the search radius, sorted.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of particles the list was built for (mirror ghosts included).
    pub fn len(&self) -> usize {
        self.anchor.len()
    }

    /// Whether the list was built for no particle at all.
    pub fn is_empty(&self) -> bool {
        self.anchor.is_empty()
    }

    /// Largest displacement of any particle since the list was built (the first
    /// `positions.len()` of the build; mirror ghosts follow their source particles).
    pub fn max_displacement(&self, positions: &[Vector3<f64>]) -> f64 {
        if positions.len() > self.anchor.len() {
            return f64::INFINITY;
        }
        positions.par_iter().zip(&self.anchor).map(|(x, a)| (x - a).norm_squared()).reduce(|| 0.0, f64::max).sqrt()
    }
}

/// The candidates of one cell's neighbourhood, reused from cell to cell by a thread.
#[derive(Default)]
struct Candidates {
    index: Vec<u32>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Squared distances to the member at hand.
    r2: Vec<f64>,
    /// Hits of the member at hand, written branch-free (every candidate is written, the
    /// hits advance the write position).
    hits: Vec<u32>,
}

impl Candidates {
    /// The members of the cells around `cell`, by index.
    fn gather(&mut self, cells: &CellList, cell: usize, positions: &[Vector3<f64>]) {
        self.index.clear();
        for &n in &cells.surrounding(cell) {
            self.index.extend_from_slice(cells.members(n));
        }
        // Members of a cell are sorted and, right after a re-sort, whole cells are runs of
        // consecutive indices: this sort then only merges a few runs.
        self.index.sort_unstable();
        let index = &self.index;
        for (axis, a) in [&mut self.x, &mut self.y, &mut self.z].into_iter().zip(0..) {
            axis.clear();
            axis.extend(index.iter().map(|&j| positions[j as usize][a]));
        }
        self.r2.resize(index.len(), 0.0);
        self.hits.resize(index.len(), 0);
    }

    /// Append to `out`, in index order, the candidates closer than √`r2` to `xi` other than
    /// `i` itself.
    fn within(&mut self, xi: Vector3<f64>, i: u32, r2: f64, out: &mut Vec<u32>) {
        // (x_j − x_i)² summed x, y, z as `norm_squared` does: the same lists to the bit.
        for (((d, x), y), z) in self.r2.iter_mut().zip(&self.x).zip(&self.y).zip(&self.z) {
            let (dx, dy, dz) = (x - xi.x, y - xi.y, z - xi.z);
            *d = dx * dx + dy * dy + dz * dz;
        }
        let mut k = 0;
        for (&j, &d) in self.index.iter().zip(&self.r2) {
            self.hits[k] = j;
            k += usize::from((d < r2) & (j != i));
        }
        out.extend_from_slice(&self.hits[..k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cell list finds exactly the pairs a brute-force O(N²) search finds, also with a
    /// particle far away (debris) that must not blow up the grid.
    #[test]
    fn matches_brute_force() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..600 {
            pts.push(Vector3::new(rnd(), rnd(), rnd()));
        }
        pts.push(Vector3::new(1e7, -3e6, 2.0));
        let radius = 0.13;
        let list = NeighbourList::build(&pts, radius);
        for i in 0..pts.len() {
            let brute: Vec<u32> =
                (0..pts.len()).filter(|&j| j != i && (pts[j] - pts[i]).norm() < radius).map(|j| j as u32).collect();
            assert_eq!(list.of(i), &brute[..], "particle {i}");
        }
    }
}
