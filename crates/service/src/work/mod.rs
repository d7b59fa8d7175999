//! The work layer: everything that moves runs through the queue. The queue's mechanisms
//! ([`queue`]: claim, heartbeat, rescue, retry), the [`worker`] loop that computes a
//! claimed run through [`engine`] (the only module that runs a simulation) and keeps its
//! [`artifacts`], and the refinement step ([`refinement_step`]) that queues the next
//! points of a sweep with refinement. Its state lives only in the database (`storage`).

pub mod artifacts;
pub mod engine;
pub mod queue;
pub mod refinement_step;
pub mod worker;
