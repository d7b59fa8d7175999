//! The block-time-step estimate (`Simulation::time_bins`) reads the same per-particle limits
//! as the global step: its smallest step is the step the simulation takes next, every
//! particle is in one bin, and a tighter neighbour limiter never costs less work.

use accrete_sph::{builders, Simulation};

#[test]
fn bins_agree_with_the_global_step_during_a_collision() {
    // 300 per body at 20 m/s, far enough into the contact that the compacted region sets
    // the step and the bins spread (t_end after contact: 0.05 s).
    let scenario = builders::collision(builders::sirono(600.0, 6000.0), 300, [1.0, 1.0], 20.0, 0.4, 0.05);
    let mut sim = Simulation::new(&scenario).unwrap();
    let (mut spread, mut steps, mut equal) = (false, 0, 0);
    while !sim.is_finished() {
        let bins = sim.time_bins(2);
        let tight = sim.time_bins(1);
        let dt = sim.step().unwrap().dt;
        // The step taken is the bins' global step, or shorter where the end time clips it.
        assert!(dt <= bins.global_step, "step {dt} above the bins' global step {}", bins.global_step);
        steps += 1;
        equal += usize::from(dt == bins.global_step);
        assert_eq!(bins.counts.iter().sum::<u64>(), sim.simulated_particles() as u64);
        assert!(bins.counts[0] > 0, "some particle sets the global step");
        assert!(bins.work > 0.0 && bins.work <= 1.0);
        assert!(tight.work >= bins.work && bins.work >= bins.work_unlimited);
        spread |= bins.work < 0.9;
    }
    assert!(equal + 1 >= steps, "{equal} of {steps} steps were the global step");
    assert!(spread, "the compacted contact should set a step well below the rest's");
}
