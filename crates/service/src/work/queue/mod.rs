//! The durable job queue, River-style: a run is claimed with a lease in one statement,
//! kept alive by heartbeats, re-queued by the rescuer when its lease expires, and retried
//! with backoff up to a maximum. Each mechanism has its own module; the state lives only
//! in the database, so any process can pick up where another stopped.

pub mod claim;
pub mod heartbeat;
pub mod rescue;
pub mod retry;

pub use claim::claim;
pub use heartbeat::{Heartbeat, RunControl, StopReason};
pub use rescue::{recover_node, rescue_expired, Rescuer};
pub use retry::RetryPolicy;
