//! Pairs in groups of `LANES`, summed as 4-wide vectors.
//!
//! Each pass collects the indices of a particle's neighbours inside the kernel support
//! (the Verlet list holds a skin beyond it), then sums over them `LANES` pairs at a time:
//! every quantity is a [`Lane`] (one vector of the `wide` crate), loaded straight from the
//! neighbours' records with a 4 × 4 transpose, with one partial sum per lane, added in a
//! fixed order at the end. Written as explicit vectors because the compiler, given the same
//! sums lane by lane in arrays, vectorised only part of them: the rest was scalar and
//! two-wide arithmetic with shuffles between (docs/benchmarks.md §17). Every condition is
//! a mask and a select, so the sums have no branch.
//!
//! Each lane does exactly the scalar arithmetic of `momentum`, `artificial_viscosity` and
//! `velocity_gradient` (IEEE operations, no fused multiply-add): only the order of the sums
//! differs from a plain loop over the neighbours, and it is fixed by the neighbour list, so
//! results are the same for any thread count and any instruction set.

use wide::f64x4;

/// Pairs summed together; partial sums are kept per lane (pair index mod `LANES`).
pub const LANES: usize = 4;

/// One value per lane.
pub type Lane = f64x4;

/// 1.0 where `mask` is set, else 0.0 (a mask is all ones or all zeros in each lane).
#[inline(always)]
pub fn ones_where(mask: Lane) -> Lane {
    mask & Lane::ONE
}

/// The lanes' partial sums added in a fixed order (a pairwise tree, written for 4 lanes).
#[inline(always)]
pub fn lane_total(v: Lane) -> f64 {
    const _: () = assert!(LANES == 4);
    let v = v.to_array();
    (v[0] + v[1]) + (v[2] + v[3])
}

/// The four records `rows` (four values each) as four lanes: value k of every record in
/// lane vector k.
#[inline(always)]
pub fn transpose(rows: [&Lane; LANES]) -> [Lane; 4] {
    Lane::transpose([*rows[0], *rows[1], *rows[2], *rows[3]])
}

/// Groups of `LANES` pairs needed for `n` pairs.
pub fn groups(n: usize) -> usize {
    n.div_ceil(LANES)
}

/// The geometry of `LANES` pairs (i, j), computed in registers from the positions (the
/// passes store nothing per pair but the neighbour's index).
#[derive(Clone, Copy)]
pub struct Geometry {
    /// x_ij = x_i − x_j, r², r and (dW/dr)/r.
    pub x: Lane,
    pub y: Lane,
    pub z: Lane,
    pub r2: Lane,
    pub r: Lane,
    pub f: Lane,
    /// 1 where j belongs to another body, else 0 (0 in the padding).
    pub other: Lane,
    /// 1 where the pair takes part in the sums (the interface rule), else 0; 0 in the
    /// padding after the last pair.
    pub interacts: Lane,
}
