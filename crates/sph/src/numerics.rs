//! The numerical parameters of a scenario (`[numerics]`): integrator, time-step factors,
//! viscosity, plasticity conventions, how bodies touch, skips. Missing fields take the
//! production defaults of [`Numerics::default`].

use serde::{Deserialize, Serialize};

use crate::skips::Symmetry;

fn is_false(x: &bool) -> bool {
    !*x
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

/// How particles of *different* bodies interact (docs/model.md §7: in the ordinary sums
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
    LimitedTension {
        /// The bond strength as a fraction of T₀ (0 is `compressive`).
        tension_fraction: f64,
    },
    /// As `compressive` where the bodies merely touch; where their material has flowed
    /// into a common region the interface is gone and the pair is an ordinary continuum
    /// pair. A particle counts as merged (a history flag, never reset) once the SPH
    /// estimate of the other body's volume fraction at it, Σ_other V_j W_ij / Σ_j V_j W_ij
    /// (itself included, V = m/ρ), reaches `merge_fraction`; a cross-body pair of two
    /// merged particles then interacts like a pair inside one body. The fraction is the
    /// SPH colour field of the other body: ½ on the interface between two bodies that fill
    /// space on either side, below ½ on each body's own side, so the default ½ marks a
    /// particle that has crossed into the other body's material.
    Merging {
        /// Other-body volume fraction at which a particle counts as merged (default ½).
        #[serde(default = "default_merge_fraction")]
        merge_fraction: f64,
    },
    /// As `compressive`, but the pressed contact carries no shear either: a cross-body
    /// pair sees only the normal part of the relative velocity in the velocity gradient
    /// and exchanges only the normal traction n̂ᵀσn̂ (a central force). The bodies slide on
    /// each other without friction; `compressive` is the no-slip extreme.
    Frictionless,
}

fn default_merge_fraction() -> f64 {
    0.5
}

/// Individual (block) time steps: hierarchical power-of-two bins (as in GADGET, SWIFT and
/// Phantom). Particle i steps with dt_min · 2^k_i, k_i from its own limits, so the far
/// side of a body does not take the compacted contact's step. Off (`max_level = 0`) by
/// default; docs/benchmarks.md measures it against the global step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeBinning {
    /// The highest bin: no particle steps longer than 2^max_level global steps (0: every
    /// particle takes the global step).
    pub max_level: u32,
    /// Neighbour limiter (Saitoh & Makino 2009): no particle more than this many bins
    /// above any of its neighbours, so a signal cannot cross a sleeping particle.
    pub limiter_levels: u32,
    /// Each particle's bin is also capped at every neighbour's wave bin (the bin of the
    /// neighbour's Courant limit): a pair exchanges signals at the faster of its two wave
    /// speeds. Without it a particle beside the compacting contact steps through the
    /// compaction its neighbour brings, and the contact over-compacts
    /// (docs/benchmarks.md §14). Not written when off, so existing scenarios keep their
    /// content hash.
    #[serde(skip_serializing_if = "is_false")]
    pub pair_signal: bool,
}

impl TimeBinning {
    /// Whether every particle takes the global step.
    pub fn is_off(&self) -> bool {
        self.max_level == 0
    }

    /// Off and without the pair signal (which [`crate::Simulation::time_bins`] reads even
    /// with the global step): not written then, so existing scenarios keep their content
    /// hash.
    pub fn is_unused(&self) -> bool {
        self.is_off() && !self.pair_signal
    }
}

impl Default for TimeBinning {
    fn default() -> Self {
        TimeBinning { max_level: 0, limiter_levels: 1, pair_signal: false }
    }
}

/// Monaghan–Gingold artificial viscosity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArtificialViscosity {
    /// Whether Π_ij is applied at all (and its signal speed enters the time step).
    pub enabled: bool,
    /// α: weight of the term linear in μ_ij (bulk viscosity, damps oscillations).
    pub alpha: f64,
    /// β: weight of the term quadratic in μ_ij (von Neumann–Richtmyer, stops interpenetration).
    pub beta: f64,
    /// Sirono's switch: apply only to pairs approaching faster than the sound speed.
    pub sirono_switch: bool,
}

impl Default for ArtificialViscosity {
    fn default() -> Self {
        ArtificialViscosity { enabled: true, alpha: 1.0, beta: 2.0, sirono_switch: true }
    }
}

/// Numerical parameters. The defaults are the production settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Smoothing length over lattice spacing. 1.1 puts the support 2h = 2.2 spacings just
    /// inside the fifth close-packed shell (√5 ≈ 2.24), i.e. 54 neighbours in fcc.
    pub smoothing_length_factor: f64,
    /// Courant factor on h / (longitudinal wave speed + viscous signal speed).
    pub courant: f64,
    /// Factor on √(h/|a|).
    pub acceleration_factor: f64,
    /// Largest relative change of stress (against ‖S‖ + μ) or density in one step.
    pub rate_factor: f64,
    /// The run fails when the step falls below this [s].
    pub dt_floor: f64,
    /// Upper limit of the step [s] (also the first step's cap).
    pub dt_max: f64,
    /// The run fails when any density exceeds this multiple of the initial density.
    pub density_runaway_factor: f64,
    /// The time integrator (leapfrog or Heun's RK2).
    pub integrator: IntegratorKind,
    /// Use the correction tensor C = B⁻¹ in the velocity gradient.
    pub correction_tensor: bool,
    /// Also use it in the momentum equation (energy-consistent form; the study did not).
    pub corrected_momentum: bool,
    /// Simulate a head-on collision of equal bodies as one body against its mirror image
    /// (ghost particles across the contact plane): about half the work, same result.
    /// Not written when off, so existing scenarios keep their content hash.
    #[serde(skip_serializing_if = "is_false")]
    pub mirror_symmetry: bool,
    /// `auto`: mirror symmetry across every plane where it is exact: the contact plane
    /// ([`crate::Scenario::uses_mirror_symmetry`]) and the plane of motion
    /// ([`crate::Scenario::uses_motion_plane_symmetry`]); a quarter of the work for a
    /// head-on collision, half for an oblique one.
    #[serde(skip_serializing_if = "Symmetry::is_off")]
    pub symmetry: Symmetry,
    /// Monaghan–Gingold artificial viscosity and Sirono's switch.
    pub artificial_viscosity: ArtificialViscosity,
    /// Which J₂ the von Mises limiter compares with Y² / 3.
    pub j2_convention: J2Convention,
    /// How a yielding deviator is scaled back (inside or onto the yield surface).
    pub plastic_return: PlasticReturn,
    /// How particles of different bodies interact (docs/model.md §3).
    pub body_interface: BodyInterface,
    /// Extra neighbour-list radius as a fraction of 2h (Verlet skin).
    pub neighbour_skin: f64,
    /// Re-sort particles by cell every this many neighbour rebuilds (cache locality).
    pub reorder_interval: u32,
    /// Largest number of particles this scenario may create.
    pub max_particles: u64,
    /// Individual time steps (off by default).
    #[serde(skip_serializing_if = "TimeBinning::is_unused")]
    pub time_bins: TimeBinning,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            smoothing_length_factor: 1.1,
            courant: 0.3,
            acceleration_factor: 0.25,
            rate_factor: 0.1,
            dt_floor: 1e-9,
            dt_max: 1e-2,
            density_runaway_factor: 50.0,
            integrator: IntegratorKind::default(),
            correction_tensor: true,
            corrected_momentum: false,
            mirror_symmetry: false,
            symmetry: Symmetry::Off,
            artificial_viscosity: ArtificialViscosity::default(),
            j2_convention: J2Convention::default(),
            plastic_return: PlasticReturn::default(),
            body_interface: BodyInterface::default(),
            neighbour_skin: 0.1,
            reorder_interval: 10,
            max_particles: 2_000_000,
            time_bins: TimeBinning::default(),
        }
    }
}
