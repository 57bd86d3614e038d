//! The bounded pool that model evaluation runs on: at most `workers` jobs at once on blocking
//! threads, at most `queue` more waiting (503 beyond that), and a deadline per job (504). A job
//! sees a [`Deadline`] that also trips when its request goes away (the client cancelled), and
//! checks it as it works. A job that panics answers 500 and the server carries on.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::Semaphore;
use tokio::time::Instant;

use crate::error::ApiError;
use crate::state::Limits;

/// How long past its deadline a job that does not check it is waited for before the request
/// gets its 504; the job keeps its worker until it really ends, so the bound holds.
const GRACE: Duration = Duration::from_secs(2);

pub struct Pool {
    workers: Arc<Semaphore>,
    /// Jobs running or waiting.
    admitted: Arc<Semaphore>,
    time: Duration,
}

/// When a job should stop: its deadline has passed or its request was dropped.
#[derive(Clone)]
pub struct Deadline {
    at: Instant,
    cancelled: Arc<AtomicBool>,
    time: Duration,
}

impl Deadline {
    pub fn expired(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed) || Instant::now() >= self.at
    }

    /// `Err(504)` once expired, for `?` in loops.
    pub fn check(&self) -> Result<(), ApiError> {
        if self.expired() {
            Err(ApiError::time_limit(self.time.as_secs_f64()))
        } else {
            Ok(())
        }
    }

    /// The flag a job polls, for libraries that take an `AtomicBool`.
    pub fn flag(&self) -> &AtomicBool {
        &self.cancelled
    }
}

/// Raises the cancel flag when the request's future ends, finished or dropped.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl Pool {
    pub fn new(limits: &Limits) -> Pool {
        Pool {
            workers: Arc::new(Semaphore::new(limits.workers.max(1))),
            admitted: Arc::new(Semaphore::new(limits.workers.max(1) + limits.queue)),
            time: limits.time,
        }
    }

    /// Runs `job` on a worker, within the time limit.
    pub async fn run<T: Send + 'static>(
        &self,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let admitted = self.admitted.clone().try_acquire_owned().map_err(|_| ApiError::busy())?;
        let deadline =
            Deadline { at: Instant::now() + self.time, cancelled: Arc::new(AtomicBool::new(false)), time: self.time };
        let worker = tokio::time::timeout_at(deadline.at, self.workers.clone().acquire_owned())
            .await
            .map_err(|_| ApiError::busy())?
            .map_err(ApiError::internal)?;
        let _cancel = CancelOnDrop(deadline.cancelled.clone());
        // A timer raises the flag too, for jobs that poll only the flag.
        let (flag, at) = (deadline.cancelled.clone(), deadline.at);
        let timer = tokio::spawn(async move {
            tokio::time::sleep_until(at).await;
            flag.store(true, Ordering::Relaxed);
        });
        let seen = deadline.clone();
        let task = tokio::task::spawn_blocking(move || {
            let _held = (admitted, worker);
            job(&seen)
        });
        let outcome = tokio::time::timeout_at(deadline.at + GRACE, task).await;
        timer.abort();
        match outcome {
            Err(_) => Err(ApiError::time_limit(self.time.as_secs_f64())),
            Ok(Ok(result)) => result,
            Ok(Err(join)) if join.is_panic() => {
                let payload = join.into_panic();
                let message = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                tracing::error!("an evaluation panicked: {message}");
                Err(ApiError::new(
                    axum::http::StatusCode::INTERNAL_SERVER_ERROR,
                    "the evaluation failed inside the server",
                )
                .with_detail(message))
            }
            Ok(Err(join)) => Err(ApiError::internal(join)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_panicking_job_answers_500_and_frees_its_worker() {
        let pool = Pool::new(&Limits { workers: 1, queue: 0, ..Limits::default() });
        let panicked = pool.run(|_| -> Result<(), ApiError> { panic!("index out of bounds") }).await.unwrap_err();
        assert_eq!(panicked.status, axum::http::StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(panicked.detail, Some("index out of bounds".into()));
        assert_eq!(pool.run(|_| Ok(7)).await.unwrap(), 7);
    }

    #[tokio::test]
    async fn a_job_that_never_looks_at_its_deadline_still_times_out() {
        let limits = Limits { workers: 1, time: Duration::from_millis(50), ..Limits::default() };
        let pool = Pool::new(&limits);
        let started = std::time::Instant::now();
        let sleeper = |_: &Deadline| {
            std::thread::sleep(GRACE + Duration::from_millis(300));
            Ok(())
        };
        let late = pool.run(sleeper).await.unwrap_err();
        assert_eq!(late.status, axum::http::StatusCode::GATEWAY_TIMEOUT);
        assert!(started.elapsed() < Duration::from_millis(50) + GRACE + Duration::from_millis(500));
    }
}
