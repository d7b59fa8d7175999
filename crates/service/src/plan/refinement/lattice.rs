//! The refinement lattice: integer coordinates at the finest level over the refined axes.
//! Between two neighbouring values of an axis's initial grid there are `2^depth` finest
//! steps, evenly spaced in the axis's scale (linear or logarithmic), so a cell of level `L`
//! spans `2^(depth - L)` steps and every point a refinement can add has whole coordinates.

use std::collections::BTreeMap;

/// One refined axis: its initial values in increasing order, and its scale.
#[derive(Clone, Debug, PartialEq)]
pub struct LatticeAxis {
    /// Increasing, at least two.
    pub values: Vec<f64>,
    /// Bisect in `ln(value)` instead of `value`.
    pub log: bool,
}

impl LatticeAxis {
    /// The axis over `values` (any order; duplicates are rejected earlier by the spec).
    pub fn new(values: &[f64], log: bool) -> LatticeAxis {
        let mut values = values.to_vec();
        values.sort_by(f64::total_cmp);
        LatticeAxis { values, log }
    }

    /// Finest steps from the first value to the last.
    pub fn extent(&self, depth: u32) -> u64 {
        ((self.values.len() as u64).saturating_sub(1)) << depth
    }

    /// The coordinate of an initial value (exact match, tolerating float round trips).
    pub fn coord_of(&self, v: f64, depth: u32) -> Option<u64> {
        let close = |a: f64| a == v || (a - v).abs() <= 1e-9 * a.abs().max(v.abs());
        self.values.iter().position(|&a| close(a)).map(|j| (j as u64) << depth)
    }

    /// The axis value at a (possibly fractional) coordinate, interpolated in the scale
    /// within the initial interval that holds it.
    pub fn value_at(&self, c: f64, depth: u32) -> f64 {
        let step = (1u64 << depth) as f64;
        let last = self.values.len() - 1;
        let j = ((c / step).floor().max(0.0) as usize).min(last.saturating_sub(1));
        let t = c / step - j as f64;
        let (a, b) = (self.values[j], self.values[(j + 1).min(last)]);
        if t == 0.0 {
            return a;
        }
        if t == 1.0 {
            return b;
        }
        if self.log {
            (a.ln() + t * (b.ln() - a.ln())).exp()
        } else {
            a + t * (b - a)
        }
    }
}

/// The lattice of a refinement: its axes and the deepest level.
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    /// One per refined axis, in the order of the refinement request.
    pub axes: Vec<LatticeAxis>,
    /// `max_depth`: cells of this level are never split.
    pub depth: u32,
}

/// Where a point is: the index of its value on every axis that is not refined (in sweep
/// axis order), and its lattice coordinates on the refined ones. Ordered, so that every
/// walk over points is deterministic.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PointId {
    /// Value indices on the other axes.
    pub slice: Vec<u32>,
    /// Finest-level coordinates on the refined axes.
    pub coord: Vec<u64>,
}

impl PointId {
    /// The stored form, `"SLICE|COORD"` with comma-separated numbers (`"0|16,48"`):
    /// unique per point of a sweep, so storing a point twice is refused by the database.
    pub fn key(&self) -> String {
        let join = |v: Vec<String>| v.join(",");
        format!(
            "{}|{}",
            join(self.slice.iter().map(u32::to_string).collect()),
            join(self.coord.iter().map(u64::to_string).collect())
        )
    }

    /// The inverse of [`PointId::key`].
    pub fn parse(key: &str) -> Option<PointId> {
        let (s, c) = key.split_once('|')?;
        let nums = |t: &str| -> Option<Vec<u64>> {
            if t.is_empty() {
                return Some(Vec::new());
            }
            t.split(',').map(|x| x.parse().ok()).collect()
        };
        let slice = nums(s)?.into_iter().map(u32::try_from).collect::<Result<_, _>>().ok()?;
        Some(PointId { slice, coord: nums(c)? })
    }
}

/// A cell of the quadtree (or octree): its lowest corner, its side in finest steps and
/// its level (0: a cell of the initial grid).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cell {
    /// Lowest corner, finest coordinates.
    pub corner: Vec<u64>,
    /// Side length in finest steps, `2^(depth - level)`.
    pub size: u64,
    /// Its level.
    pub level: u32,
}

impl Cell {
    /// The points at offsets 0, size/2 and size on every axis (3^k of them), in
    /// lexicographic order: the corners and the points a split adds.
    pub fn half_points(&self) -> Vec<Vec<u64>> {
        let half = self.size / 2;
        let mut out = vec![Vec::new()];
        for &c in &self.corner {
            out = out
                .into_iter()
                .flat_map(|p: Vec<u64>| [0, half, 2 * half].map(|o| [p.clone(), vec![c + o]].concat()))
                .collect();
        }
        out
    }

    /// Its centre: present exactly when the cell has been split (no other cell of any
    /// level has this centre).
    pub fn centre(&self) -> Vec<u64> {
        self.corner.iter().map(|c| c + self.size / 2).collect()
    }

    fn children(&self) -> Vec<Cell> {
        let half = self.size / 2;
        let mut out = vec![Vec::new()];
        for &c in &self.corner {
            out =
                out.into_iter().flat_map(|p: Vec<u64>| [0, half].map(|o| [p.clone(), vec![c + o]].concat())).collect();
        }
        out.into_iter().map(|corner| Cell { corner, size: half, level: self.level + 1 }).collect()
    }
}

impl Lattice {
    /// The leaves of the tree that the points `present` imply: a cell is split where its
    /// centre is a point. Deterministic (lexicographic order of the initial cells, children
    /// in corner order), and derived from the points alone, so no tree is stored.
    pub fn leaves(&self, present: impl Fn(&[u64]) -> bool) -> Vec<Cell> {
        let size = 1u64 << self.depth;
        let mut roots = vec![Vec::new()];
        for axis in &self.axes {
            let n = axis.values.len().saturating_sub(1) as u64;
            roots = roots
                .into_iter()
                .flat_map(|p: Vec<u64>| (0..n).map(move |j| [p.clone(), vec![j * size]].concat()))
                .collect();
        }
        let mut stack: Vec<Cell> = roots.into_iter().rev().map(|corner| Cell { corner, size, level: 0 }).collect();
        let mut leaves = Vec::new();
        while let Some(cell) = stack.pop() {
            if cell.level < self.depth && present(&cell.centre()) {
                stack.extend(cell.children().into_iter().rev());
            } else {
                leaves.push(cell);
            }
        }
        leaves
    }
}

/// The points of one slice, by coordinates.
pub fn by_slice<T: Clone>(points: &BTreeMap<PointId, T>) -> BTreeMap<Vec<u32>, BTreeMap<Vec<u64>, T>> {
    let mut out: BTreeMap<Vec<u32>, BTreeMap<Vec<u64>, T>> = BTreeMap::new();
    for (id, v) in points {
        out.entry(id.slice.clone()).or_default().insert(id.coord.clone(), v.clone());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_interpolate_in_the_axis_scale() {
        let lin = LatticeAxis::new(&[30.0, 10.0, 20.0], false);
        assert_eq!(lin.values, [10.0, 20.0, 30.0]);
        assert_eq!(lin.extent(2), 8);
        assert_eq!(lin.value_at(2.0, 2), 15.0);
        assert_eq!(lin.value_at(4.0, 2), 20.0);
        assert_eq!(lin.value_at(8.0, 2), 30.0);
        assert_eq!(lin.coord_of(20.0, 2), Some(4));
        let log = LatticeAxis::new(&[1.0, 100.0], true);
        assert!((log.value_at(1.0, 1) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn keys_round_trip() {
        let id = PointId { slice: vec![0, 3], coord: vec![16, 48] };
        assert_eq!(id.key(), "0,3|16,48");
        assert_eq!(PointId::parse(&id.key()), Some(id));
        let bare = PointId { slice: vec![], coord: vec![1, 2, 3] };
        assert_eq!(PointId::parse(&bare.key()), Some(bare));
        assert_eq!(PointId::parse("x|1"), None);
    }

    #[test]
    fn a_cell_is_split_where_its_centre_is_present() {
        let axis = LatticeAxis::new(&[0.0, 1.0], false);
        let lattice = Lattice { axes: vec![axis.clone(), axis], depth: 2 };
        assert_eq!(lattice.leaves(|_| false).len(), 1);
        let leaves = lattice.leaves(|p| p == [2, 2] || p == [1, 1]);
        assert_eq!(leaves.len(), 7);
        assert_eq!(leaves[0], Cell { corner: vec![0, 0], size: 1, level: 2 });
        assert_eq!(leaves.last().unwrap(), &Cell { corner: vec![2, 2], size: 2, level: 1 });
    }
}
