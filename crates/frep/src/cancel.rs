//! The one cancellation mechanism of every long computation in wrmr (compiling, meshing,
//! rendering, measuring): a [`Cancel`] token that someone else raises (a request that went
//! away, a user who stopped a job) or that trips by itself at a deadline. Work polls it at
//! its own grain (a slab, a tile, a block) and stops with [`Cancelled`].
//!
//! A token is cheap to clone and every clone sees the same flag, so the server can keep one
//! and hand another to the worker; [`Cancel::child`] gives a token that stops when its parent
//! does or at an earlier deadline of its own.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A cancellation flag shared by its clones, with an optional deadline. The default token
/// never stops.
#[derive(Clone, Debug, Default)]
pub struct Cancel {
    flags: Vec<Arc<AtomicBool>>,
    deadline: Option<Instant>,
}

/// Why a computation stopped early: its token was cancelled or its deadline passed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("the computation was cancelled or ran out of time")
    }
}

impl std::error::Error for Cancelled {}

impl Cancel {
    /// A token that stops only when [`Cancel::cancel`] is called on it or a clone.
    pub fn new() -> Cancel {
        Cancel { flags: vec![Arc::new(AtomicBool::new(false))], deadline: None }
    }

    /// A token that also stops by itself at `deadline`.
    pub fn with_deadline(deadline: Instant) -> Cancel {
        Cancel { deadline: Some(deadline), ..Cancel::new() }
    }

    /// A token that also stops by itself `time` from now.
    pub fn with_timeout(time: Duration) -> Cancel {
        Cancel::with_deadline(Instant::now() + time)
    }

    /// A token that never stops, for callers that run to the end.
    pub fn never() -> Cancel {
        Cancel { flags: Vec::new(), deadline: None }
    }

    /// A token of its own that stops when this one does, when it is cancelled itself, or at
    /// `deadline` if that comes first; cancelling it leaves this one running.
    pub fn child(&self, deadline: Option<Instant>) -> Cancel {
        let mut flags = self.flags.clone();
        flags.push(Arc::new(AtomicBool::new(false)));
        let deadline = match (self.deadline, deadline) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        Cancel { flags, deadline }
    }

    /// Stops every holder of this token and of its children.
    pub fn cancel(&self) {
        if let Some(own) = self.flags.last() {
            own.store(true, Ordering::Relaxed);
        }
    }

    /// Whether work should stop: the token or a parent was cancelled or the deadline passed.
    pub fn is_cancelled(&self) -> bool {
        self.flags.iter().any(|f| f.load(Ordering::Relaxed)) || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// `Err(Cancelled)` once [`Cancel::is_cancelled`], for `?` in loops.
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }

    /// The instant the token stops by itself, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_flag() {
        let a = Cancel::new();
        let b = a.clone();
        assert!(!b.is_cancelled());
        a.cancel();
        assert!(b.is_cancelled());
        assert_eq!(b.check(), Err(Cancelled));
    }

    #[test]
    fn a_deadline_trips_by_itself() {
        let past = Cancel::with_deadline(Instant::now());
        assert!(past.is_cancelled());
        let later = Cancel::with_timeout(Duration::from_secs(3600));
        assert!(!later.is_cancelled());
        assert_eq!(later.check(), Ok(()));
    }

    #[test]
    fn a_child_stops_with_its_parent_but_not_the_reverse() {
        let parent = Cancel::new();
        let child = parent.child(None);
        child.cancel();
        assert!(child.is_cancelled());
        assert!(!parent.is_cancelled());
        let other = parent.child(Some(Instant::now() + Duration::from_secs(3600)));
        parent.cancel();
        assert!(other.is_cancelled());
    }

    #[test]
    fn a_child_keeps_the_earlier_deadline() {
        let soon = Instant::now() + Duration::from_secs(10);
        let late = soon + Duration::from_secs(10);
        assert_eq!(Cancel::with_deadline(soon).child(Some(late)).deadline(), Some(soon));
        assert_eq!(Cancel::with_deadline(late).child(Some(soon)).deadline(), Some(soon));
        assert_eq!(Cancel::new().child(Some(late)).deadline(), Some(late));
    }

    #[test]
    fn never_never_stops() {
        let never = Cancel::never();
        never.cancel();
        assert!(!never.is_cancelled());
    }
}
