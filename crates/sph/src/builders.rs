//! Scenario builders for tests, benchmarks and examples: the study's two materials and the
//! two set-ups they are tried on (two spheres colliding, one sphere spinning). One place,
//! so that "the study's elastic constants" mean the same in every test.

use crate::material::{ElasticSolid, SironoPorous};
use crate::scenario::{Collision, MaterialSpec, Numerics, Resolution, Setup, SphereBody};
use crate::Scenario;

/// ρ = 100 kg/m³, K = 6e5 Pa, μ = K/2: the study's elastic constants (c_L = 100 m/s).
pub fn elastic() -> MaterialSpec {
    MaterialSpec::Elastic(ElasticSolid { density: 100.0, bulk_modulus: 6e5, shear_modulus: 3e5, yield_strength: None })
}

/// The study's porous material with compressive strength Σ₀ and tensile strength T₀ [Pa].
pub fn sirono(sigma0: f64, t0: f64) -> MaterialSpec {
    MaterialSpec::Sirono(SironoPorous { compressive_strength: sigma0, tensile_strength: t0, ..SironoPorous::default() })
}

/// Two spheres of radii `radii` [m] at relative speed `v` [m/s] and impact parameter `b`
/// [m], one lattice spacing apart, `particles` in the larger one, run until `t_end` [s].
pub fn collision(material: MaterialSpec, particles: u64, radii: [f64; 2], v: f64, b: f64, t_end: f64) -> Scenario {
    Scenario {
        name: "collision".into(),
        t_end,
        material,
        setup: Setup::Collision(Collision { radii, relative_speed: v, impact_parameter: b, gap_spacings: 1.0 }),
        resolution: Resolution { particles: Some(particles), ..Resolution::default() },
        numerics: Numerics::default(),
        stop: Default::default(),
    }
}

/// One sphere of radius 1 m at rest at the origin, spinning at `omega` [rad/s] about z,
/// run until `t_end` [s].
pub fn spinning_sphere(material: MaterialSpec, particles: u64, omega: f64, t_end: f64) -> Scenario {
    Scenario {
        name: "spinning-sphere".into(),
        t_end,
        material,
        setup: Setup::Bodies {
            bodies: vec![SphereBody {
                radius: 1.0,
                centre: [0.0; 3],
                velocity: [0.0; 3],
                angular_velocity: [0.0, 0.0, omega],
            }],
        },
        resolution: Resolution { particles: Some(particles), ..Resolution::default() },
        numerics: Numerics::default(),
        stop: Default::default(),
    }
}
