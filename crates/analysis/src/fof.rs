//! Friends-of-friends grouping: two particles belong to the same fragment when a chain of
//! particles, each within the linking length of the next, joins them.
//!
//! Pairs are found on a sparse cell grid with cells one linking length wide (so every
//! partner of a particle lies in its own or one of the 26 adjacent cells) and joined with a
//! union-find forest (path halving, union by size). Expected cost O(N) for bounded cell
//! occupancy, with no memory spent on empty space.

use nalgebra::Vector3;

use crate::grid::CellGrid;

/// Disjoint-set forest over particle indices.
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind { parent: (0..n as u32).collect(), size: vec![1; n] }
    }

    pub(crate) fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let grandparent = self.parent[self.parent[i as usize] as usize];
            self.parent[i as usize] = grandparent;
            i = grandparent;
        }
        i
    }

    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (big, small) = if self.size[ra as usize] >= self.size[rb as usize] { (ra, rb) } else { (rb, ra) };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
    }
}

/// The groups found by friends-of-friends.
#[derive(Clone, Debug, PartialEq)]
pub struct Groups {
    /// Group index of every particle.
    pub label: Vec<u32>,
    /// Members of each group, ascending; groups ordered by their smallest member, so the
    /// labelling depends only on the positions, not on hashing order.
    pub members: Vec<Vec<u32>>,
}

/// Friends-of-friends groups of `positions` with linking length `linking_length` (> 0).
/// Positions must be finite (checked by [`crate::ParticleState::new`]).
pub fn friends_of_friends(positions: &[Vector3<f64>], linking_length: f64) -> Groups {
    assert!(linking_length > 0.0 && linking_length.is_finite(), "linking length must be positive and finite");
    let n = positions.len();
    let l2 = linking_length * linking_length;
    let grid = CellGrid::new(positions, 0..n as u32, linking_length);
    let mut forest = UnionFind::new(n);
    for (key, here) in grid.cells() {
        for j in grid.neighbourhood(*key) {
            let xj = &positions[j as usize];
            for &i in here {
                // Each unordered pair is seen from both of its cells; test it once.
                if i < j && (positions[i as usize] - xj).norm_squared() <= l2 {
                    forest.union(i, j);
                }
            }
        }
    }
    groups_from_forest(&mut forest, n)
}

pub(crate) fn groups_from_forest(forest: &mut UnionFind, n: usize) -> Groups {
    const UNSEEN: u32 = u32::MAX;
    let mut group_of_root = vec![UNSEEN; n];
    let mut label = vec![0u32; n];
    let mut members: Vec<Vec<u32>> = Vec::new();
    // Ascending particle order makes each group's first member its smallest index.
    for i in 0..n as u32 {
        let root = forest.find(i) as usize;
        if group_of_root[root] == UNSEEN {
            group_of_root[root] = members.len() as u32;
            members.push(Vec::new());
        }
        let g = group_of_root[root];
        label[i as usize] = g;
        members[g as usize].push(i);
    }
    Groups { label, members }
}

/// The O(N²) definition, for testing the grid version against.
#[doc(hidden)]
pub fn friends_of_friends_brute_force(positions: &[Vector3<f64>], linking_length: f64) -> Groups {
    let n = positions.len();
    let l2 = linking_length * linking_length;
    let mut forest = UnionFind::new(n);
    for i in 0..n {
        for j in i + 1..n {
            if (positions[i] - positions[j]).norm_squared() <= l2 {
                forest.union(i as u32, j as u32);
            }
        }
    }
    groups_from_forest(&mut forest, n)
}
