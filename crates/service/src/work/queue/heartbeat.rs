//! Heartbeats: while a run computes, extend its lease and write its progress at a bounded
//! rate, and turn a cancellation request, a lost lease or a shutdown into the kernel's
//! cooperative stop flag.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;

use crate::storage::{now_millis, DynStore, HeartbeatReply, Lease};
use crate::work::engine::ProgressCell;

/// Why a run was told to stop (the first reason wins).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum StopReason {
    /// Not asked to stop.
    None = 0,
    /// A user cancelled the run's sweep.
    Cancelled = 1,
    /// Another attempt owns the run now (our lease expired and it was rescued).
    LeaseLost = 2,
    /// This process is shutting down: give the claim back.
    Shutdown = 3,
}

/// The stop flag the kernel checks every step, with the reason it was raised.
#[derive(Default)]
pub struct RunControl {
    /// The flag the kernel polls.
    pub cancel: AtomicBool,
    reason: AtomicU8,
}

impl RunControl {
    /// Raise the flag; the first reason given is kept.
    pub fn stop(&self, reason: StopReason) {
        let _ = self.reason.compare_exchange(0, reason as u8, Ordering::SeqCst, Ordering::SeqCst);
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Why the flag was raised.
    pub fn reason(&self) -> StopReason {
        match self.reason.load(Ordering::SeqCst) {
            1 => StopReason::Cancelled,
            2 => StopReason::LeaseLost,
            3 => StopReason::Shutdown,
            _ => StopReason::None,
        }
    }
}

/// The heartbeat of one claimed run.
pub struct Heartbeat {
    /// Where the lease is kept.
    pub store: DynStore,
    /// The run and attempt this heartbeat keeps alive.
    pub lease: Lease,
    /// Time between beats.
    pub interval: Duration,
    /// How far each beat extends the lease.
    pub lease_length: Duration,
    /// The run's progress, written with each beat.
    pub progress: Arc<ProgressCell>,
    /// The run's stop flag.
    pub control: Arc<RunControl>,
}

impl Heartbeat {
    /// Beat every `interval` until `finished` turns true. A shutdown raises the stop flag
    /// at once; database errors are logged and retried on the next beat (the lease is long
    /// enough to ride out a few).
    pub async fn run(self, mut finished: watch::Receiver<bool>, mut shutdown: watch::Receiver<bool>) {
        let mut ticker = tokio::time::interval(self.interval);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        ticker.tick().await; // the first tick is immediate; the claim just set the lease
        let mut stopping = false;
        loop {
            tokio::select! {
                _ = ticker.tick() => {}
                _ = finished.wait_for(|f| *f) => return,
                // Keep beating after this: giving the claim back needs the lease to be ours.
                _ = shutdown.wait_for(|s| *s), if !stopping => {
                    self.control.stop(StopReason::Shutdown);
                    stopping = true;
                    continue;
                }
            }
            let now = now_millis();
            let until = now + self.lease_length.as_millis() as i64;
            match self.store.heartbeat(self.lease, now, until, self.progress.get()).await {
                Ok(HeartbeatReply::Held { cancel_requested: true }) => self.control.stop(StopReason::Cancelled),
                Ok(HeartbeatReply::Held { cancel_requested: false }) => {}
                Ok(HeartbeatReply::Lost) => {
                    tracing::warn!(run = self.lease.run_id, attempt = self.lease.attempt, "lease lost; stopping");
                    self.control.stop(StopReason::LeaseLost);
                    return;
                }
                Err(e) => tracing::warn!(run = self.lease.run_id, "heartbeat failed: {e}"),
            }
        }
    }
}
