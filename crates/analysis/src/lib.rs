//! Collision analysis: turns the particle arrays of a finished (or running) simulation into
//! the numbers a planetary scientist reads — the dissipated energy Q, friends-of-friends
//! fragments with their mass, composition, density, porosity, motion, spin and shape, the
//! fragment census, and the outcome class (sticking / bouncing / fragmentation with a finer
//! sub-label and its evidence). It owns no I/O and knows nothing of the SPH kernel's types:
//! it works on plain slices ([`ParticleState`]), so any particle source can be analysed.

pub mod contact;
mod energy;
mod fof;
mod fragment;
mod grid;
mod outcome;
mod pipeline;
mod shape;
mod state;

pub use contact::{
    assess_settledness, body_parts, BodyPart, ContactProbe, MotionSample, PartsMotion, SettleThresholds, Settledness,
};
pub use energy::{centre_of_mass_kinetic_energy, dissipation_q, energy_ratio, mass_weighted_mean, Restitution};
pub use fof::{friends_of_friends, friends_of_friends_brute_force, Groups};
pub use fragment::{measure, Fragment};
pub use grid::closest_approach;
pub use outcome::{classify, ClassificationThresholds, Outcome, OutcomeClass, OutcomeEvidence, PairContext, SubLabel};
pub use pipeline::{analyse, main_parts_motion, Analysis, AnalysisParams, CollisionContext, FragmentCounts};
pub use shape::{union_shape, UnionShape};
pub use state::{AnalysisError, ParticleState};
