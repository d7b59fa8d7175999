//! Scenario builders shared by the kernel's integration tests.
#![allow(dead_code)]

use accrete_sph::material::{ElasticSolid, SironoPorous};
use accrete_sph::scenario::{Collision, MaterialSpec, Numerics, Resolution, Setup, SphereBody};
use accrete_sph::Scenario;

/// ρ = 100 kg/m³, K = 6e5 Pa, μ = K/2: the study's elastic constants, c_L = 100 m/s.
pub fn elastic() -> MaterialSpec {
    MaterialSpec::Elastic(ElasticSolid { density: 100.0, bulk_modulus: 6e5, shear_modulus: 3e5, yield_strength: None })
}

pub fn sirono(sigma0: f64, t0: f64) -> MaterialSpec {
    MaterialSpec::Sirono(SironoPorous { compressive_strength: sigma0, tensile_strength: t0, ..SironoPorous::default() })
}

pub fn collision(material: MaterialSpec, particles: u64, v: f64, b: f64, t_end: f64) -> Scenario {
    Scenario {
        name: "test".into(),
        t_end,
        material,
        setup: Setup::Collision(Collision {
            radii: [1.0, 1.0],
            relative_speed: v,
            impact_parameter: b,
            gap_spacings: 1.0,
        }),
        resolution: Resolution { particles: Some(particles), ..Resolution::default() },
        numerics: Numerics::default(),
    }
}

pub fn spinning_sphere(particles: u64, omega: f64, t_end: f64) -> Scenario {
    Scenario {
        name: "spin".into(),
        t_end,
        material: elastic(),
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
    }
}
