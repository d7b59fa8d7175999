//! Friends-of-friends on the sparse grid against the O(N²) definition.

mod common;

use accrete_analysis::{closest_approach, friends_of_friends, friends_of_friends_brute_force};
use common::{SplitMix, SPACING};
use nalgebra::Vector3;

/// Clustered random points: `clumps` Gaussian-ish blobs (sum of three uniforms) in a box,
/// plus uniform background points, plus a few far-flung debris particles.
fn clustered_points(seed: u64, n: usize) -> Vec<Vector3<f64>> {
    let mut rng = SplitMix(seed);
    let clumps: Vec<Vector3<f64>> =
        (0..12).map(|_| Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 4.0).collect();
    let mut points = Vec::with_capacity(n);
    for k in 0..n {
        let p = if k % 5 == 0 {
            Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 4.0
        } else {
            let c = clumps[k % clumps.len()];
            let mut blob = || (rng.uniform() + rng.uniform() + rng.uniform() - 1.5) * 0.3;
            c + Vector3::new(blob(), blob(), blob())
        };
        points.push(p);
    }
    // Debris far away (and at negative coordinates) must not need a dense grid.
    points.push(Vector3::new(1.0e6, -3.0e5, 2.0e4));
    points.push(Vector3::new(1.0e6 + 0.5 * SPACING, -3.0e5, 2.0e4));
    points.push(Vector3::new(-7.5e5, 4.0e5, -1.0e6));
    points
}

#[test]
fn grid_matches_brute_force_on_random_clustered_points() {
    // Exact equality: both test the same predicate |xᵢ − xⱼ|² ≤ l² with the same arithmetic
    // and label groups canonically (by smallest member), so the partitions must be identical.
    for (seed, linking) in [(1, 0.05), (2, 0.1), (3, 0.15), (4, 0.3)] {
        let points = clustered_points(seed, 2500);
        let fast = friends_of_friends(&points, linking);
        let slow = friends_of_friends_brute_force(&points, linking);
        assert_eq!(fast, slow, "seed {seed}, linking length {linking}");
        // The sample must be non-trivial: neither all singletons nor one group.
        assert!(fast.members.len() > 10 && fast.members.len() < points.len(), "{} groups", fast.members.len());
    }
}

#[test]
fn far_debris_pair_links_and_lone_particle_stays_alone() {
    let points = clustered_points(5, 200);
    let groups = friends_of_friends(&points, SPACING);
    let n = points.len();
    // The two debris particles half a spacing apart form one group; the third is alone.
    assert_eq!(groups.label[n - 3], groups.label[n - 2]);
    assert_eq!(groups.members[groups.label[n - 1] as usize], vec![(n - 1) as u32]);
}

#[test]
fn a_chain_links_transitively_and_a_gap_breaks_it() {
    // Particles 0.9 l apart along x: every neighbour pair links, so one group; a single gap
    // of 1.1 l splits it in two.
    let l = 1.0;
    let mut points: Vec<Vector3<f64>> = (0..50).map(|k| Vector3::new(0.9 * k as f64, 0.0, 0.0)).collect();
    assert_eq!(friends_of_friends(&points, l).members.len(), 1);
    for p in points.iter_mut().skip(25) {
        p.x += 0.2;
    }
    let groups = friends_of_friends(&points, l);
    assert_eq!(groups.members.len(), 2);
    assert_eq!(groups.members[0], (0..25).collect::<Vec<u32>>());
}

#[test]
fn closest_approach_finds_the_gap_between_two_groups() {
    // Two straight rows along x; the nearest pair is the end of one and the start of the
    // other, 0.37 apart. Tolerance 1e-12: a single subtraction of values ~1.
    let a: Vec<Vector3<f64>> = (0..20).map(|k| Vector3::new(-(k as f64) * 0.1, 0.0, 0.0)).collect();
    let b: Vec<Vector3<f64>> = (0..20).map(|k| Vector3::new(0.37 + k as f64 * 0.1, 0.0, 0.0)).collect();
    let positions: Vec<Vector3<f64>> = a.iter().chain(&b).copied().collect();
    let ia: Vec<u32> = (0..20).collect();
    let ib: Vec<u32> = (20..40).collect();
    let gap = closest_approach(&positions, &ia, &ib, 0.5).expect("within range");
    assert!((gap - 0.37).abs() < 1e-12, "gap {gap}");
    assert_eq!(closest_approach(&positions, &ia, &ib, 0.3), None, "0.37 is beyond a range of 0.3");
}
