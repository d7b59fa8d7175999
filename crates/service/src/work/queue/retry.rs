//! Retry policy: which failures are retried, and after how long.

use std::time::Duration;

use crate::storage::{FailureKind, Millis};

/// Exponential backoff: `base · 2^(failures − 1)`, at most `cap`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RetryPolicy {
    /// Delay after the first failure.
    pub base: Duration,
    /// Longest delay.
    pub cap: Duration,
}

impl RetryPolicy {
    /// Delay before the next attempt after the `failures`-th failure (1 for the first).
    pub fn delay(&self, failures: i64) -> Duration {
        let doublings = (failures.max(1) - 1).min(30) as u32;
        self.base.saturating_mul(1u32 << doublings).min(self.cap)
    }

    /// When to try again after a failure of `kind`, given the failures before this one;
    /// `None` when the failure is final (not retryable, or the attempts are used up).
    pub fn next_attempt(
        &self,
        kind: FailureKind,
        failures_before: i64,
        max_attempts: i64,
        now: Millis,
    ) -> Option<Millis> {
        let failures = failures_before + 1;
        (is_retryable(kind) && failures < max_attempts).then(|| now + self.delay(failures).as_millis() as Millis)
    }
}

/// Worth another attempt: the run did not fail on its own physics. Kernel failures
/// (non-finite values, step collapse, runaway density), invalid scenarios and results that
/// cannot be stored are deterministic, so they fail at once (a person can still retry
/// them); a cancelled run was meant to stop.
pub fn is_retryable(kind: FailureKind) -> bool {
    matches!(kind, FailureKind::Panic | FailureKind::LeaseExpired | FailureKind::WorkerLost)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_up_to_the_cap() {
        let p = RetryPolicy { base: Duration::from_secs(5), cap: Duration::from_secs(30) };
        let delays: Vec<u64> = (1..=5).map(|f| p.delay(f).as_secs()).collect();
        assert_eq!(delays, [5, 10, 20, 30, 30]);
        assert_eq!(p.delay(1000), Duration::from_secs(30));
    }

    #[test]
    fn only_retryable_kinds_within_the_budget_are_retried() {
        let p = RetryPolicy { base: Duration::from_secs(1), cap: Duration::from_secs(60) };
        assert_eq!(p.next_attempt(FailureKind::Panic, 0, 3, 1000), Some(2000));
        assert_eq!(p.next_attempt(FailureKind::LeaseExpired, 1, 3, 1000), Some(3000));
        assert_eq!(p.next_attempt(FailureKind::Panic, 2, 3, 1000), None, "third failure of three is final");
        assert_eq!(p.next_attempt(FailureKind::NonFinite, 0, 3, 1000), None, "kernel failures are deterministic");
        assert_eq!(p.next_attempt(FailureKind::InvalidScenario, 0, 3, 1000), None);
        assert_eq!(p.next_attempt(FailureKind::InvalidResult, 0, 3, 1000), None);
        assert_eq!(p.next_attempt(FailureKind::WorkerLost, 0, 3, 1000), Some(2000));
    }
}
