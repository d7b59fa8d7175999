//! The force pass's pairs evaluated once: each pair's two parts stored by pair number
//! ([`NeighbourList::upper`]), then each particle's sum over its own parts in list order,
//! taken into lanes exactly as the per-particle gather takes its pairs, so the result is
//! the same bit for bit and for any number of threads. Rows are taken in blocks,
//! evaluation then sums, so most parts a block reads were written moments before.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::lanes::{add, groups, lane_total, lanes, Lane, LANES};
use super::rates::ParticleRates;
use crate::neighbours::NeighbourList;

/// Each pair's part for the particle of the lower index (`first`) and for the other one
/// (`second`), by pair number ([`NeighbourList::upper`]): acceleration and |μ_ij|, or
/// [`NOT_A_PAIR`] for the list's entries outside the support.
#[derive(Default)]
pub struct PairParts {
    first: Vec<Part>,
    second: Vec<Part>,
}

/// A pair part: acceleration (x, y, z) and |μ_ij|.
pub(super) type Part = [f64; 4];

/// The |μ_ij| of a list entry that is not a pair of the sums (|μ| itself is ≥ 0 or NaN).
pub(super) const NOT_A_PAIR: f64 = -1.0;

/// Rows of the pair-once pass taken together: evaluation of the block, then its sums.
const BLOCK_ROWS: usize = 256;

/// Evaluate every pair of the rows of `out` once with `evaluate_upper` (row i's upper
/// entries into i's parts and the other particles'), then sum each row's parts into `out`.
pub(super) fn pair_once<G: Default + Send>(
    list: &NeighbourList,
    body: &[u32],
    out: &mut [ParticleRates],
    parts: &mut PairParts,
    evaluate_upper: impl Fn(&mut G, usize, &mut [Part], &mut [Part]) + Sync,
) {
    let n = out.len();
    let pairs = list.pairs_before(n);
    parts.first.resize(pairs, [0.0; 4]);
    parts.second.resize(pairs, [0.0; 4]);
    for start in (0..n).step_by(BLOCK_ROWS) {
        let rows = start..n.min(start + BLOCK_ROWS);
        // Each pair of the block's upper entries, evaluated once, into both parts.
        let span = list.pairs_before(rows.start)..list.pairs_before(rows.end);
        let lengths = || rows.clone().map(|i| list.upper(i).0.len());
        let first = split_rows(&mut parts.first[span.clone()], lengths());
        let second = split_rows(&mut parts.second[span], lengths());
        first.into_par_iter().zip(second).zip(rows.clone()).for_each_init(
            G::default,
            |buffer, ((first, second), i)| {
                evaluate_upper(buffer, i, first, second);
            },
        );
        // The block's sums: its lower entries' parts are from this block or the ones before.
        let (first, second) = (&parts.first[..], &parts.second[..]);
        out[rows.clone()].par_iter_mut().zip(rows).for_each_init(Vec::new, |buffer, (rates, i)| {
            sum_parts(list, body, buffer, i, first, second).write(rates);
        });
    }
}

/// `parts` cut into consecutive rows of the given lengths.
fn split_rows(mut parts: &mut [Part], lengths: impl Iterator<Item = usize>) -> Vec<&mut [Part]> {
    lengths
        .map(|n| {
            let (row, rest) = std::mem::take(&mut parts).split_at_mut(n);
            parts = rest;
            row
        })
        .collect()
}

/// `LANES` pair parts of one particle, as [`sum_parts`] collects them.
#[derive(Clone, Copy, Default)]
struct PartGroup {
    acceleration: [Lane; 3],
    abs_mu: Lane,
    other: Lane,
}

/// Particle i's sums from the stored pair parts: its lower entries' from `second` (the
/// rows before it evaluated them), its upper entries' from `first`, taken in list order
/// into lanes exactly as the gather takes the pairs inside the support, so the sums are
/// those of the per-particle pass to the bit.
fn sum_parts(
    list: &NeighbourList,
    body: &[u32],
    buffer: &mut Vec<PartGroup>,
    i: usize,
    first: &[Part],
    second: &[Part],
) -> Totals {
    let row = list.of(i);
    if buffer.len() < groups(row.len() + 1) {
        buffer.resize(groups(row.len() + 1), PartGroup::default());
    }
    let (lower, (upper, first_pair)) = (list.lower_pairs(i), list.upper(i));
    let mut m = 0;
    // Every entry is written, only pairs advance the slot (no branch on the skin's misses).
    let mut put = |j: u32, part: &Part| {
        let (group, l) = (&mut buffer[m / LANES], m % LANES);
        for (lane, value) in group.acceleration.iter_mut().zip(part) {
            lane[l] = *value;
        }
        group.abs_mu[l] = part[3];
        group.other[l] = f64::from(u8::from(body[j as usize] != body[i]));
        m += usize::from(part[3] != NOT_A_PAIR);
    };
    for (&j, &p) in row.iter().zip(lower) {
        put(j, &second[p as usize]);
    }
    for (&j, part) in row[lower.len()..].iter().zip(&first[first_pair..first_pair + upper.len()]) {
        put(j, part);
    }
    // The padding adds nothing (the gather's has f = 0).
    let last = &mut buffer[m / LANES];
    for l in m % LANES..LANES {
        for lane in &mut last.acceleration {
            lane[l] = 0.0;
        }
        (last.abs_mu[l], last.other[l]) = (0.0, 0.0);
    }
    let mut totals = Totals::default();
    for group in &buffer[..groups(m)] {
        totals.add(&group.acceleration, &group.other, &group.abs_mu);
    }
    totals
}

/// Σ_j of the acceleration and of its part from other bodies, and max |μ_ij|, with one
/// partial sum per lane, added in a fixed order at the end.
#[derive(Default)]
pub(super) struct Totals {
    acceleration: [Lane; 3],
    interface: [Lane; 3],
    max_mu: Lane,
}

impl Totals {
    #[inline(always)]
    pub(super) fn add(&mut self, acceleration: &[Lane; 3], other: &Lane, abs_mu: &Lane) {
        for (d, a) in acceleration.iter().enumerate() {
            add(&mut self.acceleration[d], a);
            add(&mut self.interface[d], &lanes(|l| a[l] * other[l]));
        }
        self.max_mu = lanes(|l| if abs_mu[l] > self.max_mu[l] { abs_mu[l] } else { self.max_mu[l] });
    }

    pub(super) fn write(&self, rates: &mut ParticleRates) {
        let total = |v: &[Lane; 3]| Vector3::new(lane_total(&v[0]), lane_total(&v[1]), lane_total(&v[2]));
        rates.acceleration = total(&self.acceleration);
        rates.interface_acceleration = total(&self.interface);
        rates.max_viscous_mu = self.max_mu.iter().fold(0.0, |a, &b| if b > a { b } else { a });
    }
}
