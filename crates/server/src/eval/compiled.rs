//! The models compiled for evaluation, kept for the requests that follow: a live view, a deck
//! of slides, a cost measurement and a mesh of one model compile it once. Models are known by
//! their [`ModelKey`] (source, parameter values, object); a request for a model being compiled
//! waits for that compile instead of starting its own, so a burst of requests for one model
//! compiles it once. The models kept are bounded in number and in an estimate of their memory,
//! and dropped least recently used first. A compile that fails is not kept: the next request
//! tries again (and gets the same diagnostics).

use std::collections::HashMap;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

use frep::Cancel;

use crate::eval::error::EvalError;
use crate::eval::model::{ModelKey, Prepared};

/// How often a request waiting for another's compile looks at its own token.
const WAIT_POLL: Duration = Duration::from_millis(20);

pub(crate) struct CompiledModels {
    max_models: usize,
    max_bytes: usize,
    inner: Mutex<Inner>,
    /// Signalled whenever a compile ends.
    compiled: Condvar,
}

enum Slot {
    Compiling,
    Ready { model: Arc<Prepared>, bytes: usize, used: u64 },
}

#[derive(Default)]
struct Inner {
    /// A clock of uses, for the least recently used.
    tick: u64,
    /// The estimated bytes of the models ready.
    bytes: usize,
    slots: HashMap<ModelKey, Slot>,
}

/// Removes a slot left `Compiling` by a compile that did not finish (it panicked), so that
/// the requests waiting for it compile themselves.
struct Unfinished<'a> {
    models: &'a CompiledModels,
    key: Option<ModelKey>,
}

impl Drop for Unfinished<'_> {
    fn drop(&mut self) {
        if let Some(key) = self.key.take() {
            self.models.lock().slots.remove(&key);
            self.models.compiled.notify_all();
        }
    }
}

impl CompiledModels {
    /// A cache of at most `max_models` models of about `max_bytes` in all.
    pub(crate) fn new(max_models: usize, max_bytes: usize) -> CompiledModels {
        CompiledModels { max_models, max_bytes, inner: Mutex::default(), compiled: Condvar::new() }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A poisoned lock still guards a consistent map: every update is made under it at once.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The model `key`, kept or compiled by `compile`, or waited for while another request
    /// compiles it (until `cancel` stops the wait).
    pub(crate) fn get_or_compile(
        &self,
        key: ModelKey,
        cancel: &Cancel,
        compile: impl FnOnce() -> Result<Prepared, EvalError>,
    ) -> Result<Arc<Prepared>, EvalError> {
        let mut inner = self.lock();
        loop {
            inner.tick += 1;
            let now = inner.tick;
            match inner.slots.get_mut(&key) {
                Some(Slot::Ready { model, used, .. }) => {
                    *used = now;
                    return Ok(model.clone());
                }
                Some(Slot::Compiling) => {
                    cancel.check()?;
                    inner = self.compiled.wait_timeout(inner, WAIT_POLL).unwrap_or_else(|e| e.into_inner()).0;
                }
                None => break,
            }
        }
        inner.slots.insert(key.clone(), Slot::Compiling);
        drop(inner);
        let mut unfinished = Unfinished { models: self, key: Some(key.clone()) };
        let compiled = compile().map(Arc::new);
        unfinished.key = None;
        let mut inner = self.lock();
        match &compiled {
            Ok(model) => {
                let bytes = model.estimated_bytes() + key.bytes();
                inner.bytes += bytes;
                let used = inner.tick;
                inner.slots.insert(key.clone(), Slot::Ready { model: model.clone(), bytes, used });
                self.evict(&mut inner, &key);
            }
            Err(_) => {
                inner.slots.remove(&key);
            }
        }
        drop(inner);
        self.compiled.notify_all();
        compiled
    }

    /// Drops the least recently used models but `keep` while past a bound.
    fn evict(&self, inner: &mut Inner, keep: &ModelKey) {
        loop {
            let ready = inner.slots.values().filter(|s| matches!(s, Slot::Ready { .. })).count();
            if ready <= self.max_models && inner.bytes <= self.max_bytes {
                return;
            }
            let oldest = inner
                .slots
                .iter()
                .filter_map(|(k, s)| match s {
                    Slot::Ready { used, .. } if k != keep => Some((k, *used)),
                    _ => None,
                })
                .min_by_key(|(_, used)| *used)
                .map(|(k, _)| k.clone());
            let Some(oldest) = oldest else { return };
            if let Some(Slot::Ready { bytes, .. }) = inner.slots.remove(&oldest) {
                inner.bytes -= bytes;
            }
        }
    }

    /// The models kept and their estimated bytes.
    pub(crate) fn usage(&self) -> (usize, usize) {
        let inner = self.lock();
        (inner.slots.values().filter(|s| matches!(s, Slot::Ready { .. })).count(), inner.bytes)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::eval::model::ModelRequest;

    fn request(radius: f64) -> ModelRequest {
        let source = "ball(x[3], a[1]) { ball = a[1] - sqrt(x[1]^2 + x[2]^2 + x[3]^2); }";
        ModelRequest::new(source.to_string(), Some(vec![radius]), None, 1 << 20).unwrap()
    }

    #[test]
    fn a_burst_of_requests_for_one_model_compiles_it_once() {
        let models = CompiledModels::new(8, usize::MAX);
        let compiles = AtomicUsize::new(0);
        let req = request(2.0);
        let got: Vec<Arc<Prepared>> = std::thread::scope(|scope| {
            let burst: Vec<_> = (0..8)
                .map(|_| {
                    scope.spawn(|| {
                        models
                            .get_or_compile(req.key(), &Cancel::never(), || {
                                compiles.fetch_add(1, Ordering::SeqCst);
                                // A slow compile, so that the whole burst arrives while it runs.
                                std::thread::sleep(Duration::from_millis(200));
                                req.prepare(usize::MAX, &Cancel::never())
                            })
                            .unwrap()
                    })
                })
                .collect();
            burst.into_iter().map(|t| t.join().unwrap()).collect()
        });
        assert_eq!(compiles.load(Ordering::SeqCst), 1);
        assert!(got.iter().all(|p| Arc::ptr_eq(p, &got[0])));
        // Other parameter values are another model.
        let other = request(3.0);
        models.get_or_compile(other.key(), &Cancel::never(), || other.prepare(usize::MAX, &Cancel::never())).unwrap();
        assert_eq!(models.usage().0, 2);
    }

    #[test]
    fn the_least_recently_used_go_first_past_the_count() {
        let models = CompiledModels::new(2, usize::MAX);
        let compile = |radius: f64| {
            let req = request(radius);
            models.get_or_compile(req.key(), &Cancel::never(), || req.prepare(usize::MAX, &Cancel::never())).unwrap()
        };
        let first = compile(1.0);
        compile(2.0);
        assert!(Arc::ptr_eq(&first, &compile(1.0))); // 1 is now the more recent
        compile(3.0);
        assert_eq!(models.usage().0, 2);
        assert!(Arc::ptr_eq(&first, &compile(1.0)));
        let recompiled = AtomicUsize::new(0);
        let req = request(2.0);
        models
            .get_or_compile(req.key(), &Cancel::never(), || {
                recompiled.fetch_add(1, Ordering::SeqCst);
                req.prepare(usize::MAX, &Cancel::never())
            })
            .unwrap();
        assert_eq!(recompiled.load(Ordering::SeqCst), 1, "2 was the least recently used and was dropped");
    }

    #[test]
    fn the_memory_bound_keeps_the_newest_model_only() {
        let models = CompiledModels::new(8, 1);
        for radius in [1.0, 2.0, 3.0] {
            let req = request(radius);
            models.get_or_compile(req.key(), &Cancel::never(), || req.prepare(usize::MAX, &Cancel::never())).unwrap();
        }
        let (count, bytes) = models.usage();
        assert_eq!(count, 1);
        assert!(bytes > 0);
    }

    #[test]
    fn a_failed_compile_is_not_kept_and_a_waiter_stops_at_its_token() {
        let models = CompiledModels::new(8, usize::MAX);
        let req = request(1.0);
        let failed = models.get_or_compile(req.key(), &Cancel::never(), || Err(EvalError::Invalid("no".into())));
        assert_eq!(failed.err(), Some(EvalError::Invalid("no".into())));
        assert_eq!(models.usage().0, 0);
        let (started, waiting) = (std::sync::Barrier::new(2), Cancel::with_timeout(Duration::from_millis(100)));
        std::thread::scope(|scope| {
            scope.spawn(|| {
                models.get_or_compile(req.key(), &Cancel::never(), || {
                    started.wait();
                    std::thread::sleep(Duration::from_millis(400));
                    req.prepare(usize::MAX, &Cancel::never())
                })
            });
            started.wait();
            let gave_up = models.get_or_compile(req.key(), &waiting, || unreachable!("the other compiles it"));
            assert_eq!(gave_up.err(), Some(EvalError::Cancelled));
        });
    }
}
