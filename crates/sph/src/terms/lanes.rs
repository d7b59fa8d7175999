//! Pairs in groups of `LANES`, for pair sums the compiler can vectorise.
//!
//! Each pass collects the indices of a particle's neighbours inside the kernel support
//! (the Verlet list holds a skin beyond it), then sums over them `LANES` pairs at a time,
//! one [`Lane`] per quantity loaded straight from the neighbours' records, with one partial
//! sum per lane, added in a fixed order at the end. Written by hand because the compiler may
//! not reorder a floating-point sum by itself: with one running sum per quantity the loop is
//! a chain of dependent additions with branches in it; in lanes it is branch-free
//! arithmetic. Nothing is stored per pair but its index: copying each neighbour's state into
//! lane buffers first cost as much as the arithmetic (docs/benchmarks.md §16).
//! The per-pair arithmetic is that of `momentum`, `artificial_viscosity` and
//! `velocity_gradient`; only the order of the sums differs from a plain loop over the
//! neighbours, and it is fixed by the neighbour list, so results are the same for any
//! thread count.

/// Pairs summed together; partial sums are kept per lane (pair index mod `LANES`).
pub const LANES: usize = 4;

/// One value per lane.
pub type Lane = [f64; LANES];

/// A lane-by-lane expression as a whole lane (written as a plain loop: `array::from_fn`
/// kept large bodies out of line).
#[inline(always)]
pub fn lanes(value: impl Fn(usize) -> f64) -> Lane {
    let mut out = [0.0; LANES];
    for (l, o) in out.iter_mut().enumerate() {
        *o = value(l);
    }
    out
}

/// `lane + value`, lane by lane.
#[inline(always)]
pub fn add(sum: &mut Lane, value: &Lane) {
    for l in 0..LANES {
        sum[l] += value[l];
    }
}

/// The lanes' partial sums added in a fixed order (a pairwise tree, written for 4 lanes).
#[inline(always)]
pub fn lane_total(v: &Lane) -> f64 {
    const _: () = assert!(LANES == 4);
    (v[0] + v[1]) + (v[2] + v[3])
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
