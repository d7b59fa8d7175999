//! Fast stability stress tests (the long versions: `accrete bench stability`).

use accrete_bench::stability::{collision, grid_case, quiet_case, sirono, sphere};

/// A Sirono sphere at rest on a jittered (disordered) lattice for 10 000 steps. With the
/// continuity equation ρ stays ρ₀ and p = K(ρ/ρ′₀ − 1) = 0 exactly, so any motion or stress
/// would be spurious (surface or disorder forces). Measured: exactly 0 m/s and 0 Pa.
/// Tolerance: 1e-12 m/s and 1e-9 Pa (round-off level, far below any physical signal).
#[test]
fn jittered_sphere_at_rest_stays_at_rest_for_ten_thousand_steps() {
    let case = quiet_case("rest", &sphere(sirono(600.0, 6000.0), 150, 0.0, 0.1, 1e3), 10_000);
    assert!(case.failure.is_none(), "{:?}", case.failure);
    assert_eq!(case.steps, 10_000);
    assert!(case.max_speed < 1e-12, "max speed {:e} m/s", case.max_speed);
    assert!(case.max_stress < 1e-9, "max stress {:e} Pa", case.max_stress);
    assert!(case.max_density_deviation < 1e-12, "density deviation {:e}", case.max_density_deviation);
}

/// Two Sirono spheres meeting at 0.1 m/s (Mach 0.001, below every yield stress) and
/// followed for 4000 steps through contact: the low-stress regime where a tensile
/// instability would clump particles. Tolerances: no failure; no pair closer than half a
/// spacing (the lattice starts at 1.0, clumping drives pairs toward 0); no particle faster
/// than 3 × the impact speed (elastic ringing stays of the order of the impact speed);
/// linear momentum conserved to 1e-10 of Σm|v| (the pair forces are antisymmetric).
#[test]
fn gentle_contact_neither_clumps_nor_rings_up() {
    let s = collision(sirono(600.0, 6000.0), 150, [1.0, 1.0], 0.1, 0.0, 1e3);
    let case = quiet_case("gentle", &s, 4000);
    eprintln!("{case:?}");
    assert!(case.failure.is_none(), "{:?}", case.failure);
    assert!(case.min_pair_distance_end > 0.5, "pairs at {} spacings", case.min_pair_distance_end);
    assert!(case.max_speed < 3.0 * 0.1, "max speed {} m/s", case.max_speed);
    assert!(case.momentum_drift < 1e-10, "momentum drift {:e}", case.momentum_drift);
}

/// Corners of the extreme-input grid at a coarse resolution: every run ends with a result
/// free of NaN or with a typed failure — never a panic.
#[test]
fn extreme_inputs_end_with_a_result_or_a_typed_failure() {
    for (sigma, t0, v, ratio, b) in
        [(1.0, 1e6, 100.0, 1.0, 0.0), (1e6, 1.0, 100.0, 0.1, 0.0), (1.0, 1.0, 100.0, 1.0, 2.0)]
    {
        let radii = [ratio, 1.0];
        let s = collision(sirono(sigma, t0), 120, radii, v, b, 0.02);
        let case = grid_case(&s, [sigma, t0, v, b, ratio]);
        eprintln!("{case:?}");
        assert!(case.ended_with.starts_with("result") || case.ended_with.starts_with("failure"), "{}", case.ended_with);
        assert!(case.ended_with != "failure: panic", "panicked: {case:?}");
        assert!(case.non_finite.is_empty(), "non-finite fields {:?}", case.non_finite);
    }
}
