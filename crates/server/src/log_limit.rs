//! Rate limiting for a warning that can repeat thousands of times a minute (every 503 of a
//! full worker pool): the first is logged, then at most one line per interval, saying how many
//! were left out since the last line.

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a repeated warning is logged at most.
pub const LOG_INTERVAL: Duration = Duration::from_secs(10);

/// The decisions for one repeated warning. Each occurrence asks [`RateLimit::check`] with the
/// time it happened; the limiter has no clock of its own, so it is tested with explicit instants.
#[derive(Debug)]
pub struct RateLimit {
    interval: Duration,
    state: Mutex<State>,
}

#[derive(Debug, Default)]
struct State {
    /// When the last line was written.
    last: Option<Instant>,
    /// Occurrences left out since then.
    suppressed: u64,
}

impl RateLimit {
    pub const fn new(interval: Duration) -> RateLimit {
        RateLimit { interval, state: Mutex::new(State { last: None, suppressed: 0 }) }
    }

    /// Whether the occurrence at `now` is to be logged: `Some(n)` with the number left out since
    /// the last line written (0 for the first), or `None` to leave it out.
    pub fn check(&self, now: Instant) -> Option<u64> {
        let mut state = self.state.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        match state.last {
            Some(last) if now.saturating_duration_since(last) < self.interval => {
                state.suppressed += 1;
                None
            }
            _ => {
                state.last = Some(now);
                Some(std::mem::take(&mut state.suppressed))
            }
        }
    }
}

/// A warning through `limit`: written with the count left out since the last one, or left out.
pub(crate) fn warn(limit: &RateLimit, message: std::fmt::Arguments<'_>) {
    match limit.check(Instant::now()) {
        Some(0) => tracing::warn!("{message}"),
        Some(n) => tracing::warn!("{message} ({n} more like it since the last line, not logged)"),
        None => {}
    }
}
