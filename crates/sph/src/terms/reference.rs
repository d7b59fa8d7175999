//! The lane sums against a plain loop over the neighbours (the passes as they were written
//! before the lanes, pair by pair with the terms' own functions), for every interface rule
//! and both momentum forms. Only the order of the sums differs, so they must agree to
//! round-off: the tolerance is 1e-10 of the largest value of each quantity over all
//! particles (a sum of ~100 terms in another order differs by ~1e-14 of the terms; a
//! missing, doubled or wrongly signed pair changes a result by ~1e-2 of that scale).

use nalgebra::{Matrix3, Vector3};

use super::rates::{evaluate_rates, InterfaceRule, ParticleRates, StageInput, TermsConfig};
use super::{artificial_viscosity, continuity, momentum, stress_rate, velocity_gradient};
use super::{force_pass, gradient_pass};
use crate::kernel::{CubicSpline, SmoothingKernel};
use crate::neighbours::NeighbourList;
use crate::numerics::ArtificialViscosity;

struct Cloud {
    position: Vec<Vector3<f64>>,
    velocity: Vec<Vector3<f64>>,
    mass: Vec<f64>,
    density: Vec<f64>,
    stress: Vec<Matrix3<f64>>,
    pressure: Vec<f64>,
    sound_speed: Vec<f64>,
    shear_modulus: Vec<f64>,
    merged: Vec<bool>,
    body: Vec<u32>,
}

/// 512 particles on a jittered cubic lattice (spacing 0.05), two bodies meeting at x = 0.2,
/// random state with pressures of both signs (contacts in tension and in compression) and
/// fast approaching pairs.
fn cloud() -> Cloud {
    let mut s = 99u64;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut c = Cloud {
        position: vec![],
        velocity: vec![],
        mass: vec![],
        density: vec![],
        stress: vec![],
        pressure: vec![],
        sound_speed: vec![],
        shear_modulus: vec![],
        merged: vec![],
        body: vec![],
    };
    for k in 0..512 {
        let site = Vector3::new((k % 8) as f64, (k / 8 % 8) as f64, (k / 64) as f64) * 0.05;
        let x = site + Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.015;
        c.body.push(u32::from(site.x > 0.2));
        c.position.push(x);
        c.velocity.push(Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 40.0);
        c.mass.push(0.5 + rnd());
        c.density.push(500.0 + 500.0 * rnd());
        let (a, b, d, e, f, g) = (rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
        c.stress.push(Matrix3::new(a, b, d, b, e, f, d, f, g) * 1e4);
        c.pressure.push((rnd() - 0.4) * 1e4);
        c.sound_speed.push(5.0 + 20.0 * rnd());
        c.shear_modulus.push(1e5 * (1.0 + rnd()));
        c.merged.push(rnd() < 0.5);
    }
    c
}

fn input(c: &Cloud) -> StageInput<'_> {
    StageInput {
        position: &c.position,
        velocity: &c.velocity,
        mass: &c.mass,
        density: &c.density,
        deviatoric_stress: &c.stress,
        pressure: &c.pressure,
        sound_speed: &c.sound_speed,
        shear_modulus: &c.shear_modulus,
        merged: &c.merged,
        body: &c.body,
    }
}

fn interacts(rule: InterfaceRule, s: &StageInput<'_>, i: usize, j: usize) -> bool {
    let pressed = |limit: f64| 0.5 * (s.pressure[i] + s.pressure[j]) >= -limit;
    s.body[i] == s.body[j]
        || match rule {
            InterfaceRule::Continuum => true,
            InterfaceRule::Pressure { tension_limit } => pressed(tension_limit),
            InterfaceRule::Merging => (s.merged[i] && s.merged[j]) || pressed(0.0),
            InterfaceRule::Frictionless => pressed(0.0),
        }
}

/// Both passes pair by pair, in list order.
fn reference(config: &TermsConfig, s: &StageInput<'_>, list: &NeighbourList) -> Vec<ParticleRates> {
    let (kernel, h) = (CubicSpline, config.smoothing_length);
    let scale = kernel.scale(h);
    let n = s.position.len();
    let sliding = |i: usize, j: usize| config.interface == InterfaceRule::Frictionless && s.body[i] != s.body[j];
    let pairs = |i: usize| {
        list.of(i).iter().map(|&j| j as usize).filter(move |&j| {
            let r = (s.position[i] - s.position[j]).norm();
            r > 0.0 && r < 2.0 * h
        })
    };
    let mut out = vec![ParticleRates::default(); n];
    for (i, rates) in out.iter_mut().enumerate() {
        let (mut g, mut b) = (Matrix3::zeros(), Matrix3::zeros());
        let (mut w_other, mut w_all) = (0.0, s.mass[i] / s.density[i] * kernel.value(0.0, h));
        for j in pairs(i) {
            let x = s.position[i] - s.position[j];
            let vol = s.mass[j] / s.density[j];
            let w = vol * kernel.value(x.norm(), h);
            w_all += w;
            if s.body[j] != s.body[i] {
                w_other += w;
                rates.touches_other_body = true;
            }
            if !interacts(config.interface, s, i, j) {
                continue;
            }
            rates.neighbours += 1;
            let u = vol * kernel.derivative_over_r(x.norm(), &scale) * x;
            let mut v = s.velocity[i] - s.velocity[j];
            if sliding(i, j) {
                v = x * (v.dot(&x) / x.norm_squared());
            }
            g -= v * u.transpose();
            b -= x * u.transpose();
        }
        let c = if config.correction_tensor { velocity_gradient::correction_tensor(&b) } else { Matrix3::identity() };
        rates.correction = c;
        rates.velocity_gradient = g * c;
        rates.density_rate = continuity::density_rate(s.density[i], &rates.velocity_gradient);
        rates.stress_rate =
            stress_rate::jaumann_stress_rate(&rates.velocity_gradient, &s.deviatoric_stress[i], s.shear_modulus[i]);
        rates.other_body_fraction = if config.interface == InterfaceRule::Merging { w_other / w_all } else { 0.0 };
    }
    let sigma: Vec<Matrix3<f64>> = (0..n)
        .map(|i| {
            if config.corrected_momentum {
                momentum::stress(s.pressure[i], &s.deviatoric_stress[i]) * out[i].correction.transpose()
            } else {
                momentum::stress_over_density_squared(s.pressure[i], &s.deviatoric_stress[i], s.density[i])
            }
        })
        .collect();
    for i in 0..n {
        let (mut acc, mut interface, mut max_mu) = (Vector3::zeros(), Vector3::zeros(), 0.0f64);
        for j in pairs(i).filter(|&j| interacts(config.interface, s, i, j)) {
            let x = s.position[i] - s.position[j];
            let (r2, r) = (x.norm_squared(), x.norm());
            let f = kernel.derivative_over_r(r, &scale);
            let (pi, mu) = artificial_viscosity::viscous_pressure(
                &config.artificial_viscosity,
                h,
                &x,
                &(s.velocity[i] - s.velocity[j]),
                r2,
                r,
                0.5 * (s.sound_speed[i] + s.sound_speed[j]),
                0.5 * (s.density[i] + s.density[j]),
            );
            max_mu = max_mu.max(mu);
            let weight = if config.corrected_momentum { s.mass[j] / (s.density[i] * s.density[j]) } else { s.mass[j] };
            let a = if sliding(i, j) {
                momentum::normal_pair_acceleration(weight, s.mass[j], &sigma[i], &sigma[j], pi, &x, f)
            } else {
                momentum::pair_acceleration(weight, s.mass[j], &sigma[i], &sigma[j], pi, &(f * x))
            };
            acc += a;
            if s.body[i] != s.body[j] {
                interface += a;
            }
        }
        out[i].acceleration = acc;
        out[i].interface_acceleration = interface;
        out[i].max_viscous_mu = max_mu;
    }
    out
}

/// Every quantity of `got` within 1e-10 of its largest value in `want` (over all particles).
fn assert_close(what: &str, got: &[ParticleRates], want: &[ParticleRates]) {
    type Field = fn(&ParticleRates) -> Vec<f64>;
    let fields: [(&str, Field); 7] = [
        ("acceleration", |r| r.acceleration.iter().copied().collect()),
        ("interface_acceleration", |r| r.interface_acceleration.iter().copied().collect()),
        ("max_viscous_mu", |r| vec![r.max_viscous_mu]),
        ("velocity_gradient", |r| r.velocity_gradient.iter().copied().collect()),
        ("density_rate", |r| vec![r.density_rate]),
        ("stress_rate", |r| r.stress_rate.iter().copied().collect()),
        ("other_body_fraction", |r| vec![r.other_body_fraction]),
    ];
    for (name, field) in fields {
        let scale = want.iter().flat_map(field).fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (a, b)) in got.iter().zip(want).enumerate() {
            for (x, y) in field(a).iter().zip(field(b)) {
                assert!((x - y).abs() <= 1e-10 * scale, "{what}: {name} of particle {i}: {x} against {y}");
            }
        }
    }
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert_eq!((a.neighbours, a.touches_other_body), (b.neighbours, b.touches_other_body), "{what}: particle {i}");
    }
}

/// The smoothing length the cloud is evaluated with [m].
const SMOOTHING_LENGTH: f64 = 0.055;

/// The cloud's neighbour lists: support 2h with a 10 % skin, as the kernel builds them.
fn cloud_neighbours(c: &Cloud) -> NeighbourList {
    NeighbourList::build(&c.position, 2.0 * SMOOTHING_LENGTH * 1.1)
}

/// The passes' settings for the cloud: correction tensor on, default viscosity.
fn terms_config(h: f64, interface: InterfaceRule, corrected_momentum: bool) -> TermsConfig {
    TermsConfig {
        smoothing_length: h,
        correction_tensor: true,
        corrected_momentum,
        artificial_viscosity: ArtificialViscosity::default(),
        interface,
    }
}

#[test]
fn lane_sums_equal_the_pair_by_pair_loop() {
    let c = cloud();
    let s = input(&c);
    let (h, list) = (SMOOTHING_LENGTH, cloud_neighbours(&c));
    let rules = [
        InterfaceRule::Continuum,
        InterfaceRule::Pressure { tension_limit: 0.0 },
        InterfaceRule::Pressure { tension_limit: 1e3 },
        InterfaceRule::Merging,
        InterfaceRule::Frictionless,
    ];
    let mut touching = 0;
    for interface in rules {
        for corrected_momentum in [false, true] {
            let config = terms_config(h, interface, corrected_momentum);
            let mut got = Vec::new();
            evaluate_rates(&CubicSpline, &config, &s, &list, &mut got);
            let want = reference(&config, &s, &list);
            assert_close(&format!("{interface:?}, corrected {corrected_momentum}"), &got, &want);
            touching = want.iter().filter(|r| r.touches_other_body).count();
        }
    }
    // The cloud exercises what the lanes must get right: contact pairs, viscous pairs and
    // particles whose pair count is not a multiple of the lane width.
    let config = terms_config(h, InterfaceRule::Continuum, false);
    let want = reference(&config, &s, &list);
    assert!(touching > 40, "{touching} particles at the contact");
    assert!(want.iter().filter(|r| r.max_viscous_mu > 0.0).count() > 40);
    assert!(want.iter().any(|r| r.neighbours % 4 != 0) && want.iter().map(|r| r.neighbours).max() > Some(20));
}

/// With individual time steps a pass evaluates only the active particles, in place: their
/// rates must be those of the pass over all particles (to the bit: the same sums), and
/// every other entry must be left exactly as it was.
#[test]
fn active_particles_get_the_full_pass_and_the_rest_is_untouched() {
    let c = cloud();
    let s = input(&c);
    let (h, list) = (SMOOTHING_LENGTH, cloud_neighbours(&c));
    let config = terms_config(h, InterfaceRule::Pressure { tension_limit: 0.0 }, false);
    let mut all = Vec::new();
    evaluate_rates(&CubicSpline, &config, &s, &list, &mut all);
    // First, last, neighbours of each other and a gap: every case of the split borrows.
    let active: Vec<u32> = vec![0, 1, 2, 17, 100, 101, 300, 511];
    let stale = ParticleRates { density_rate: 7.0, neighbours: 3, ..ParticleRates::default() };
    let mut some = vec![stale; c.position.len()];
    gradient_pass(&CubicSpline, &config, &s, &list, &mut some, Some(&active));
    force_pass(&CubicSpline, &config, &s, &list, &mut some, Some(&active));
    for (i, (got, full)) in some.iter().zip(&all).enumerate() {
        let want = if active.contains(&(i as u32)) { full } else { &stale };
        assert_eq!(format!("{got:?}"), format!("{want:?}"), "particle {i}");
    }
}
