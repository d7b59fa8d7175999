//! The scenario: everything that defines a run (bodies, material, numerics, end time).
//!
//! A scenario is plain data (serde, TOML or JSON). Unknown fields are rejected and every
//! value is checked by [`Scenario::validate`], so a run's result depends only on its
//! scenario and the code version.

use serde::{Deserialize, Serialize};

use crate::material::{ElasticSolid, SironoPorous};
use crate::skips::{StopRule, Symmetry};

/// Everything that defines one simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free-form label (not part of the physics).
    #[serde(default)]
    pub name: String,
    /// Simulated time after first contact at which the run ends [s].
    pub t_end: f64,
    pub material: MaterialSpec,
    pub setup: Setup,
    #[serde(default)]
    pub resolution: Resolution,
    #[serde(default)]
    pub numerics: Numerics,
    /// When the run ends (default: at `t_end`). Not written when default, so existing
    /// scenarios keep their content hash.
    #[serde(default, skip_serializing_if = "StopRule::is_end_time")]
    pub stop: StopRule,
}

/// The material of all bodies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialSpec {
    /// Sirono (2004) porous ice with plastic compaction (the study's material).
    Sirono(SironoPorous),
    /// Linear elastic(-perfectly-plastic) solid, for verification.
    Elastic(ElasticSolid),
}

impl MaterialSpec {
    /// Initial (reference) density of the bodies [kg/m³].
    pub fn initial_density(&self) -> f64 {
        match self {
            MaterialSpec::Sirono(m) => m.initial_density,
            MaterialSpec::Elastic(m) => m.density,
        }
    }
}

/// How the bodies are built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Setup {
    /// Two spheres approaching each other along x.
    Collision(Collision),
    /// Any number of lattice spheres with given positions and motions.
    Bodies { bodies: Vec<SphereBody> },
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
    pub radius: f64,
    #[serde(default)]
    pub centre: [f64; 3],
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

/// Time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Kick–drift–kick leapfrog with a velocity predictor: one rate evaluation per step.
    #[default]
    Leapfrog,
    /// Heun's predictor–corrector (RK2): two rate evaluations per step.
    Rk2,
}

/// Convention for the second invariant used in the von Mises limiter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum J2Convention {
    /// J₂ = ½ S:S (the usual definition; Benz & Asphaug).
    #[default]
    Half,
    /// J₂ = S:S (as the study's text writes it).
    Full,
}

/// How the deviator is brought back to the von Mises surface once √(3J₂) > Y.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PlasticReturn {
    /// S → f S with f = min(Y²/(3J₂), 1) (Benz & Asphaug 1994, as in the study): lands
    /// inside the yield surface, so yielding also dissipates the elastic shear energy.
    #[default]
    BenzAsphaug,
    /// S → √f S: the radial return, landing exactly on the yield surface.
    RadialReturn,
}

/// How particles of *different* bodies interact (physics-model.md §7: in the ordinary sums
/// the interface carries the material's full tension and welds). The rule is a pair rule
/// applied identically in both pair passes (velocity gradient and force), so a pair either
/// is part of one continuum or is not there at all; a dropped pair leaves each side with a
/// free surface, which the correction tensor handles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BodyInterface {
    /// One continuum: cross-body pairs are ordinary pairs (the study's equations as stated).
    #[default]
    Continuum,
    /// A cross-body pair interacts only while the pair is in compression, ½(p_i + p_j) ≥ 0:
    /// the interface carries pressure and (while pressed) shear, never tension.
    Compressive,
    /// A cross-body pair interacts while ½(p_i + p_j) ≥ −`tension_fraction` · T₀: the
    /// interface carries tension up to a fraction of the material's tensile strength T₀.
    LimitedTension { tension_fraction: f64 },
}

/// Monaghan–Gingold artificial viscosity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosity {
    #[serde(default = "yes")]
    pub enabled: bool,
    #[serde(default = "one")]
    pub alpha: f64,
    #[serde(default = "two")]
    pub beta: f64,
    /// Sirono's switch: apply only to pairs approaching faster than the sound speed.
    #[serde(default = "yes")]
    pub sirono_switch: bool,
}

impl Default for ArtificialViscosity {
    fn default() -> Self {
        ArtificialViscosity { enabled: true, alpha: 1.0, beta: 2.0, sirono_switch: true }
    }
}

/// Numerical parameters. The defaults are the production settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Smoothing length over lattice spacing. 1.1 puts the support 2h = 2.2 spacings just
    /// inside the fifth close-packed shell (√5 ≈ 2.24), i.e. 54 neighbours in fcc.
    #[serde(default = "default_h_factor")]
    pub smoothing_length_factor: f64,
    /// Courant factor on h / (longitudinal wave speed + viscous signal speed).
    #[serde(default = "default_courant")]
    pub courant: f64,
    /// Factor on √(h/|a|).
    #[serde(default = "default_accel_factor")]
    pub acceleration_factor: f64,
    /// Largest relative change of stress (against ‖S‖ + μ) or density in one step.
    #[serde(default = "default_rate_factor")]
    pub rate_factor: f64,
    /// The run fails when the step falls below this [s].
    #[serde(default = "default_dt_floor")]
    pub dt_floor: f64,
    /// Upper limit of the step [s] (also the first step's cap).
    #[serde(default = "default_dt_max")]
    pub dt_max: f64,
    /// The run fails when any density exceeds this multiple of the initial density.
    #[serde(default = "default_density_runaway")]
    pub density_runaway_factor: f64,
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Use the correction tensor C = B⁻¹ in the velocity gradient.
    #[serde(default = "yes")]
    pub correction_tensor: bool,
    /// Also use it in the momentum equation (energy-consistent form; the study did not).
    #[serde(default)]
    pub corrected_momentum: bool,
    /// Simulate a head-on collision of equal bodies as one body against its mirror image
    /// (ghost particles across the contact plane): about half the work, same result.
    /// Not written when off, so existing scenarios keep their content hash.
    #[serde(default, skip_serializing_if = "is_false")]
    pub mirror_symmetry: bool,
    /// `auto`: mirror symmetry wherever it is exact ([`Scenario::uses_mirror_symmetry`]).
    #[serde(default, skip_serializing_if = "Symmetry::is_off")]
    pub symmetry: Symmetry,
    #[serde(default)]
    pub artificial_viscosity: ArtificialViscosity,
    #[serde(default)]
    pub j2_convention: J2Convention,
    #[serde(default)]
    pub plastic_return: PlasticReturn,
    #[serde(default)]
    pub body_interface: BodyInterface,
    /// Extra neighbour-list radius as a fraction of 2h (Verlet skin).
    #[serde(default = "default_skin")]
    pub neighbour_skin: f64,
    /// Re-sort particles by cell every this many neighbour rebuilds (cache locality).
    #[serde(default = "default_reorder")]
    pub reorder_interval: u32,
    /// Largest number of particles this scenario may create.
    #[serde(default = "default_max_particles")]
    pub max_particles: u64,
}

fn is_false(x: &bool) -> bool {
    !*x
}
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}
fn yes() -> bool {
    true
}
fn one() -> f64 {
    1.0
}
fn two() -> f64 {
    2.0
}
fn default_h_factor() -> f64 {
    1.1
}
fn default_courant() -> f64 {
    0.3
}
fn default_accel_factor() -> f64 {
    0.25
}
fn default_rate_factor() -> f64 {
    0.1
}
fn default_dt_floor() -> f64 {
    1e-9
}
fn default_dt_max() -> f64 {
    1e-2
}
fn default_density_runaway() -> f64 {
    50.0
}
fn default_skin() -> f64 {
    0.1
}
fn default_reorder() -> u32 {
    10
}
fn default_max_particles() -> u64 {
    2_000_000
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            smoothing_length_factor: default_h_factor(),
            courant: default_courant(),
            acceleration_factor: default_accel_factor(),
            rate_factor: default_rate_factor(),
            dt_floor: default_dt_floor(),
            dt_max: default_dt_max(),
            density_runaway_factor: default_density_runaway(),
            integrator: IntegratorKind::default(),
            correction_tensor: true,
            corrected_momentum: false,
            mirror_symmetry: false,
            symmetry: Symmetry::Off,
            artificial_viscosity: ArtificialViscosity::default(),
            j2_convention: J2Convention::default(),
            plastic_return: PlasticReturn::default(),
            body_interface: BodyInterface::default(),
            neighbour_skin: default_skin(),
            reorder_interval: default_reorder(),
            max_particles: default_max_particles(),
        }
    }
}

/// A scenario value that is out of range, with the dotted path of the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error, Serialize, Deserialize)]
#[error("{field}: {problem}")]
pub struct ScenarioError {
    /// Dotted path of the offending field, e.g. `setup.radii[1]`.
    pub field: String,
    pub problem: String,
}

impl ScenarioError {
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        ScenarioError { field: field.into(), problem: problem.into() }
    }
}

/// Why a scenario document could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ParseError {
    #[error("TOML: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Invalid(#[from] ScenarioError),
    #[error("cannot read the file: {0}")]
    Read(#[from] std::io::Error),
}

pub(crate) fn positive(field: &str, x: f64) -> Result<(), ScenarioError> {
    if !x.is_finite() {
        Err(ScenarioError::new(field, format!("must be a finite number, got {x}")))
    } else if x <= 0.0 {
        Err(ScenarioError::new(field, format!("must be > 0, got {x}")))
    } else {
        Ok(())
    }
}

pub(crate) fn non_negative(field: &str, x: f64) -> Result<(), ScenarioError> {
    if !x.is_finite() {
        Err(ScenarioError::new(field, format!("must be a finite number, got {x}")))
    } else if x < 0.0 {
        Err(ScenarioError::new(field, format!("must be >= 0, got {x}")))
    } else {
        Ok(())
    }
}

fn finite3(field: &str, v: &[f64; 3]) -> Result<(), ScenarioError> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(ScenarioError::new(format!("{field}[{k}]"), "must be a finite number"));
        }
    }
    Ok(())
}

impl Scenario {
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
        let estimate = crate::setup::estimate_particle_count(self);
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
        if let BodyInterface::LimitedTension { tension_fraction } = self.body_interface {
            let field = format!("{n}.body_interface.tension_fraction");
            non_negative(&field, tension_fraction)?;
            if tension_fraction > 1.0 {
                return Err(ScenarioError::new(field, "must be at most 1 (1 is the material's full tensile strength)"));
            }
        }
        Ok(())
    }
}
