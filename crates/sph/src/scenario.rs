//! The scenario: everything that defines a run (bodies, material, numerics, end time).
//!
//! A scenario is plain data (serde, TOML or JSON). Unknown fields are rejected and every
//! value is checked by [`Scenario::validate`], so a run's result depends only on its
//! scenario and the code version.

use std::f64::consts::{PI, SQRT_2};

use serde::{Deserialize, Serialize};

pub use crate::material::MaterialSpec;
pub use crate::numerics::{
    ArtificialViscosity, BodyInterface, IntegratorKind, J2Convention, Numerics, PlasticReturn, TimeBinning,
};

use crate::skips::{StopRule, Symmetry};
pub use crate::validate::ScenarioError;
use crate::validate::{finite3, non_negative, positive};

/// Highest `numerics.time_bins.max_level` (a step of 2^10 global steps is far beyond what
/// any collision's spread of sound speeds needs).
pub const MAX_TIME_BIN: u32 = 10;

/// Everything that defines one simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free-form label (not part of the physics).
    #[serde(default)]
    pub name: String,
    /// Simulated time after first contact at which the run ends [s].
    pub t_end: f64,
    /// The bodies' material (all bodies share one).
    pub material: MaterialSpec,
    /// Which bodies are built, where, and how they move.
    pub setup: Setup,
    /// How finely the bodies are resolved into particles.
    #[serde(default)]
    pub resolution: Resolution,
    /// Integrator, time-step factors and the other numerical choices.
    #[serde(default)]
    pub numerics: Numerics,
    /// When the run ends (default: at `t_end`). Not written when default, so existing
    /// scenarios keep their content hash.
    #[serde(default, skip_serializing_if = "StopRule::is_end_time")]
    pub stop: StopRule,
}

/// How the bodies are built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Setup {
    /// Two spheres approaching each other along x.
    Collision(Collision),
    /// Any number of lattice spheres with given positions and motions.
    Bodies {
        /// The spheres, body index in list order.
        bodies: Vec<SphereBody>,
    },
    /// A rectangular bar (for wave tests), optionally with an initial velocity pulse.
    Bar(Bar),
}

/// Two-body collision in the centre-of-mass frame: body 0 moves in +x, body 1 in −x.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Collision {
    /// Radii of the two spheres [m]; the first is the projectile (moving in +x).
    pub radii: [f64; 2],
    /// Relative speed of approach [m/s].
    pub relative_speed: f64,
    /// Offset of the centres perpendicular to the approach (along y) [m].
    #[serde(default)]
    pub impact_parameter: f64,
    /// Surface gap at the start, in lattice spacings (about one, so contact happens at once).
    #[serde(default = "default_gap")]
    pub gap_spacings: f64,
}

fn default_gap() -> f64 {
    1.0
}

/// A free lattice sphere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereBody {
    /// Radius [m].
    pub radius: f64,
    /// Position of the centre [m].
    #[serde(default)]
    pub centre: [f64; 3],
    /// Velocity of the centre [m/s].
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Rigid-body angular velocity about the sphere's centre [rad/s].
    #[serde(default)]
    pub angular_velocity: [f64; 3],
}

/// A bar along x, centred on the origin, with a velocity pulse at its left end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bar {
    /// Edge lengths [m].
    pub size: [f64; 3],
    /// Particles with x < −size/2 + pulse_length get velocity `pulse_velocity` along x.
    #[serde(default)]
    pub pulse_length: f64,
    /// Velocity along x given to the particles of the pulse [m/s].
    #[serde(default)]
    pub pulse_velocity: f64,
}

/// Close-packed lattice used to fill bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Lattice {
    /// Hexagonal close packing (ABAB stacking).
    #[default]
    Hcp,
    /// Face-centred cubic (ABCABC stacking).
    Fcc,
}

/// Particle resolution: either a target count in the largest body or a lattice spacing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Target number of particles in the largest body (the study: about 11 500).
    #[serde(default)]
    pub particles: Option<u64>,
    /// Nearest-neighbour lattice spacing [m]; overrides `particles` when given.
    #[serde(default)]
    pub spacing: Option<f64>,
    /// The close-packed lattice the bodies are cut from.
    #[serde(default)]
    pub lattice: Lattice,
    /// Random displacement of every lattice site, as a fraction of the spacing (each
    /// coordinate uniform in ±jitter·d, deterministic). 0 (default) keeps the perfect
    /// lattice; stress tests use a disordered start to show the corrected gradient copes.
    /// Not written when 0, so existing scenarios keep their content hash.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jitter: f64,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution { particles: Some(11_500), spacing: None, lattice: Lattice::Hcp, jitter: 0.0 }
    }
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Why a scenario document could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ParseError {
    /// The TOML is malformed or does not match the scenario's fields.
    #[error("TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// The JSON is malformed or does not match the scenario's fields.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The document parsed, but a value is out of range.
    #[error(transparent)]
    Invalid(#[from] ScenarioError),
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Read(#[from] std::io::Error),
}

impl Scenario {
    /// Rough particle count of a scenario (for validation before anything is allocated).
    pub fn particle_count_estimate(&self) -> f64 {
        let s = self;
        let volume: f64 = match &s.setup {
            Setup::Bar(b) => b.size[0] * b.size[1] * b.size[2],
            _ => s.body_radii().iter().map(|r| 4.0 / 3.0 * PI * r.powi(3)).sum(),
        };
        match (s.resolution.spacing, s.resolution.particles) {
            (Some(d), _) => SQRT_2 * volume / d.powi(3),
            (None, Some(n)) => match &s.setup {
                Setup::Bar(_) => n as f64,
                _ => {
                    let r_max = s.body_radii().into_iter().fold(0.0, f64::max);
                    n as f64 * volume / (4.0 / 3.0 * PI * r_max.powi(3))
                }
            },
            (None, None) => 0.0,
        }
    }

    /// Whether the run simulates body 0 against its mirror image: demanded by
    /// `numerics.mirror_symmetry` or chosen by `numerics.symmetry = "auto"` where exact.
    pub fn uses_mirror_symmetry(&self) -> bool {
        self.numerics.mirror_symmetry || (self.numerics.symmetry == Symmetry::Auto && self.mirror_problem().is_none())
    }

    /// Whether the run simulates only the z ≤ 0 half of every body, the z > 0 half being
    /// its mirror image across the plane of motion: chosen by `numerics.symmetry = "auto"`
    /// where exact ([`Scenario::motion_plane_problem`]). With the contact plane's mirror too,
    /// a quarter of the system is simulated.
    pub fn uses_motion_plane_symmetry(&self) -> bool {
        self.numerics.symmetry == Symmetry::Auto && self.motion_plane_problem().is_none()
    }

    /// Why mirror symmetry across the plane of motion z = 0 would not reproduce this
    /// scenario, if it would not. It is exact for a two-sphere collision on the hexagonal
    /// close-packed lattice: the centres, velocities and impact parameter lie in the plane,
    /// each sphere is centred on a lattice site whose layer is that plane, and ABAB stacking
    /// is symmetric about a layer (ABC stacking, `fcc`, is not).
    pub fn motion_plane_problem(&self) -> Option<&'static str> {
        if !matches!(self.setup, Setup::Collision(_)) {
            return Some("needs a two-sphere collision");
        }
        if self.resolution.lattice != Lattice::Hcp {
            return Some("needs the hcp lattice (fcc is not symmetric about a layer)");
        }
        if self.resolution.jitter > 0.0 {
            return Some("cannot be combined with resolution.jitter (not mirror-symmetric)");
        }
        if self.numerics.corrected_momentum {
            return Some("is not supported together with numerics.corrected_momentum yet");
        }
        None
    }

    /// Why mirror symmetry would not reproduce this scenario, if it would not.
    pub fn mirror_problem(&self) -> Option<&'static str> {
        match &self.setup {
            Setup::Collision(c) if c.impact_parameter == 0.0 && c.radii[0] == c.radii[1] => {}
            _ => return Some("needs a head-on collision (impact_parameter = 0) of equal radii"),
        }
        if self.resolution.jitter > 0.0 {
            return Some("cannot be combined with resolution.jitter (not mirror-symmetric)");
        }
        if self.numerics.corrected_momentum {
            return Some("is not supported together with numerics.corrected_momentum yet");
        }
        None
    }

    /// Parse and validate a TOML document.
    pub fn from_toml_str(text: &str) -> Result<Self, ParseError> {
        let s: Scenario = toml::from_str(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Parse and validate a JSON document.
    pub fn from_json_str(text: &str) -> Result<Self, ParseError> {
        let s: Scenario = serde_json::from_str(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Read, parse and validate a scenario file: JSON if its extension is `.json` (in any
    /// case), TOML otherwise. `accrete run` and `accrete check` both read files this way.
    pub fn from_path(path: &std::path::Path) -> Result<Self, ParseError> {
        let text = std::fs::read_to_string(path)?;
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
            Scenario::from_json_str(&text)
        } else {
            Scenario::from_toml_str(&text)
        }
    }

    /// The scenario as TOML (all defaults written out).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("a scenario always serialises")
    }

    /// Radii of all bodies in setup order (for a bar: the half-diagonal).
    pub fn body_radii(&self) -> Vec<f64> {
        match &self.setup {
            Setup::Collision(c) => c.radii.to_vec(),
            Setup::Bodies { bodies } => bodies.iter().map(|b| b.radius).collect(),
            Setup::Bar(b) => vec![0.5 * (b.size[0].powi(2) + b.size[1].powi(2) + b.size[2].powi(2)).sqrt()],
        }
    }

    /// Check every value; the error names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        positive("t_end", self.t_end)?;
        match &self.material {
            MaterialSpec::Sirono(m) => m.validate("material")?,
            MaterialSpec::Elastic(m) => m.validate("material")?,
        }
        if matches!(self.numerics.body_interface, BodyInterface::LimitedTension { .. })
            && !matches!(self.material, MaterialSpec::Sirono(_))
        {
            return Err(ScenarioError::new(
                "numerics.body_interface",
                "limited_tension needs a material with a tensile strength (kind = \"sirono\")",
            ));
        }
        match &self.setup {
            Setup::Collision(c) => {
                positive("setup.radii[0]", c.radii[0])?;
                positive("setup.radii[1]", c.radii[1])?;
                non_negative("setup.relative_speed", c.relative_speed)?;
                non_negative("setup.impact_parameter", c.impact_parameter)?;
                if c.impact_parameter > c.radii[0] + c.radii[1] {
                    return Err(ScenarioError::new(
                        "setup.impact_parameter",
                        format!(
                            "must not exceed the sum of the radii ({}), got {}",
                            c.radii[0] + c.radii[1],
                            c.impact_parameter
                        ),
                    ));
                }
                non_negative("setup.gap_spacings", c.gap_spacings)?;
                if c.gap_spacings > 10.0 {
                    return Err(ScenarioError::new("setup.gap_spacings", "must be at most 10"));
                }
            }
            Setup::Bodies { bodies } => {
                if bodies.is_empty() {
                    return Err(ScenarioError::new("setup.bodies", "needs at least one body"));
                }
                for (k, b) in bodies.iter().enumerate() {
                    positive(&format!("setup.bodies[{k}].radius"), b.radius)?;
                    finite3(&format!("setup.bodies[{k}].centre"), &b.centre)?;
                    finite3(&format!("setup.bodies[{k}].velocity"), &b.velocity)?;
                    finite3(&format!("setup.bodies[{k}].angular_velocity"), &b.angular_velocity)?;
                }
            }
            Setup::Bar(b) => {
                for k in 0..3 {
                    positive(&format!("setup.size[{k}]"), b.size[k])?;
                }
                non_negative("setup.pulse_length", b.pulse_length)?;
                if !b.pulse_velocity.is_finite() {
                    return Err(ScenarioError::new("setup.pulse_velocity", "must be a finite number"));
                }
            }
        }
        self.validate_resolution()?;
        self.validate_symmetry()?;
        self.numerics.validate()
    }

    fn validate_symmetry(&self) -> Result<(), ScenarioError> {
        if let Some(s) = self.stop.settled() {
            s.validate()?;
        }
        match (self.numerics.mirror_symmetry, self.mirror_problem()) {
            (true, Some(problem)) => Err(ScenarioError::new("numerics.mirror_symmetry", problem)),
            _ => Ok(()),
        }
    }

    fn validate_resolution(&self) -> Result<(), ScenarioError> {
        let r = &self.resolution;
        match (r.spacing, r.particles) {
            (Some(d), _) => positive("resolution.spacing", d)?,
            (None, Some(n)) => {
                if n < 10 {
                    return Err(ScenarioError::new("resolution.particles", format!("must be at least 10, got {n}")));
                }
            }
            (None, None) => {
                return Err(ScenarioError::new("resolution", "give either `particles` or `spacing`"));
            }
        }
        non_negative("resolution.jitter", r.jitter)?;
        if r.jitter > 0.3 {
            // Beyond ±0.3 d two sites can nearly coincide (the nearest shell is at d).
            return Err(ScenarioError::new("resolution.jitter", format!("must be at most 0.3, got {}", r.jitter)));
        }
        let estimate = self.particle_count_estimate();
        if estimate > self.numerics.max_particles as f64 {
            return Err(ScenarioError::new(
                "resolution",
                format!(
                    "would create about {estimate:.0} particles, more than the limit of {} (numerics.max_particles)",
                    self.numerics.max_particles
                ),
            ));
        }
        Ok(())
    }
}

impl Numerics {
    fn validate(&self) -> Result<(), ScenarioError> {
        let n = "numerics";
        positive(&format!("{n}.smoothing_length_factor"), self.smoothing_length_factor)?;
        if !(0.5..=3.0).contains(&self.smoothing_length_factor) {
            return Err(ScenarioError::new(format!("{n}.smoothing_length_factor"), "must lie in [0.5, 3]"));
        }
        positive(&format!("{n}.courant"), self.courant)?;
        if self.courant > 1.0 {
            return Err(ScenarioError::new(format!("{n}.courant"), "must be at most 1"));
        }
        positive(&format!("{n}.acceleration_factor"), self.acceleration_factor)?;
        positive(&format!("{n}.rate_factor"), self.rate_factor)?;
        positive(&format!("{n}.dt_floor"), self.dt_floor)?;
        positive(&format!("{n}.dt_max"), self.dt_max)?;
        if self.dt_floor >= self.dt_max {
            return Err(ScenarioError::new(format!("{n}.dt_floor"), "must be smaller than numerics.dt_max"));
        }
        positive(&format!("{n}.density_runaway_factor"), self.density_runaway_factor)?;
        if self.density_runaway_factor <= 1.0 {
            return Err(ScenarioError::new(format!("{n}.density_runaway_factor"), "must be > 1"));
        }
        non_negative(&format!("{n}.artificial_viscosity.alpha"), self.artificial_viscosity.alpha)?;
        non_negative(&format!("{n}.artificial_viscosity.beta"), self.artificial_viscosity.beta)?;
        non_negative(&format!("{n}.neighbour_skin"), self.neighbour_skin)?;
        if self.neighbour_skin > 1.0 {
            return Err(ScenarioError::new(format!("{n}.neighbour_skin"), "must be at most 1"));
        }
        if self.reorder_interval == 0 {
            return Err(ScenarioError::new(format!("{n}.reorder_interval"), "must be at least 1"));
        }
        if self.max_particles == 0 {
            return Err(ScenarioError::new(format!("{n}.max_particles"), "must be at least 1"));
        }
        if self.time_bins.max_level > MAX_TIME_BIN {
            return Err(ScenarioError::new(
                format!("{n}.time_bins.max_level"),
                format!("must be at most {MAX_TIME_BIN} (steps of 2^{MAX_TIME_BIN} global steps)"),
            ));
        }
        if self.time_bins.limiter_levels == 0 {
            return Err(ScenarioError::new(format!("{n}.time_bins.limiter_levels"), "must be at least 1"));
        }
        if !self.time_bins.is_off() && self.integrator != IntegratorKind::Leapfrog {
            return Err(ScenarioError::new(
                format!("{n}.time_bins.max_level"),
                "individual time steps need the leapfrog integrator (numerics.integrator)",
            ));
        }
        if let BodyInterface::LimitedTension { tension_fraction } = self.body_interface {
            let field = format!("{n}.body_interface.tension_fraction");
            non_negative(&field, tension_fraction)?;
            if tension_fraction > 1.0 {
                return Err(ScenarioError::new(field, "must be at most 1 (1 is the material's full tensile strength)"));
            }
        }
        if let BodyInterface::Merging { merge_fraction } = self.body_interface {
            let field = format!("{n}.body_interface.merge_fraction");
            if !(merge_fraction.is_finite() && merge_fraction > 0.0 && merge_fraction <= 1.0) {
                return Err(ScenarioError::new(
                    field,
                    format!("must be in (0, 1] (the other body's share of the kernel weight), got {merge_fraction}"),
                ));
            }
        }
        Ok(())
    }
}
