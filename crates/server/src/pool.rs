//! The bounded pool that model evaluation runs on: at most `workers` jobs at once on blocking
//! threads, at most `queue` more waiting (503 beyond that), and a deadline per job (504). A job
//! sees a [`Deadline`] that also trips when its request goes away (the client cancelled), and
//! checks it as it works. A job that panics answers 500 and the server carries on.
//!
//! Background jobs (slides rendered ahead) take a worker only while no request's job is
//! admitted, after a short pause of quiet, and are stopped as soon as one is: the work a client
//! waits for always comes first.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{watch, OwnedSemaphorePermit, Semaphore};
use tokio::task::JoinError;
use tokio::time::Instant;

use crate::error::ApiError;
use crate::state::Limits;

/// How long past its deadline a job that does not check it is waited for before the request
/// gets its 504; the job keeps its worker until it really ends, so the bound holds.
const GRACE: Duration = Duration::from_secs(2);
/// How long the pool must have had no request's job before a background job starts, so that
/// the gaps between the frames of a live view are not filled with work stopped at once.
const QUIET: Duration = Duration::from_millis(150);

pub struct Pool {
    workers: Arc<Semaphore>,
    /// Jobs running or waiting.
    admitted: Arc<Semaphore>,
    /// How many request jobs are admitted and not finished; background jobs watch it.
    foreground: watch::Sender<usize>,
    time: Duration,
}

/// When a job should stop: its deadline has passed or its request was dropped.
#[derive(Clone)]
pub struct Deadline {
    at: Instant,
    cancelled: Arc<AtomicBool>,
    /// Raised with `cancelled`, for libraries that take a [`frep::Cancel`].
    cancel: frep::Cancel,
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

    /// The token a job polls, for libraries that take a [`frep::Cancel`]: raised with the flag.
    pub fn cancel(&self) -> &frep::Cancel {
        &self.cancel
    }

    /// Raises the flag and the token.
    fn raise(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
        self.cancel.cancel();
    }
}

/// Raises the cancel flag when the request's future ends, finished or dropped.
struct CancelOnDrop(Deadline);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.raise();
    }
}

/// Counts a request job as admitted for as long as its future lives.
struct Admitted<'a>(&'a watch::Sender<usize>);

impl Drop for Admitted<'_> {
    fn drop(&mut self) {
        self.0.send_modify(|n| *n -= 1);
    }
}

impl Pool {
    pub fn new(limits: &Limits) -> Pool {
        Pool {
            workers: Arc::new(Semaphore::new(limits.workers.max(1))),
            admitted: Arc::new(Semaphore::new(limits.workers.max(1) + limits.queue)),
            foreground: watch::Sender::new(0),
            time: limits.time,
        }
    }

    fn deadline(&self) -> Deadline {
        let cancelled = Arc::new(AtomicBool::new(false));
        Deadline { at: Instant::now() + self.time, cancelled, cancel: frep::Cancel::new(), time: self.time }
    }

    /// Runs `job` on a worker, within the time limit.
    pub async fn run<T: Send + 'static>(
        &self,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let admitted = self.admitted.clone().try_acquire_owned().map_err(|_| ApiError::busy())?;
        self.foreground.send_modify(|n| *n += 1);
        let _counted = Admitted(&self.foreground);
        let deadline = self.deadline();
        let worker = tokio::time::timeout_at(deadline.at, self.workers.clone().acquire_owned())
            .await
            .map_err(|_| ApiError::busy())?
            .map_err(ApiError::internal)?;
        self.execute((worker, Some(admitted)), deadline, job).await
    }

    /// Runs a background `job` once the pool has been quiet for a moment, within the time
    /// limit. `None` when a request's job was admitted meanwhile and the job was stopped for
    /// it (its deadline's flag raised): the caller tries again later.
    pub async fn run_background<T: Send + 'static>(
        &self,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Option<Result<T, ApiError>> {
        let mut load = self.foreground.subscribe();
        loop {
            load.wait_for(|n| *n == 0).await.ok()?;
            tokio::time::sleep(QUIET).await;
            if !load.has_changed().ok()? {
                break;
            }
        }
        let worker = self.workers.clone().acquire_owned().await.ok()?;
        let deadline = self.deadline();
        let preempted = Arc::new(AtomicBool::new(false));
        let (flag, stopped) = (deadline.clone(), preempted.clone());
        let watcher = tokio::spawn(async move {
            if load.wait_for(|n| *n > 0).await.is_ok() {
                stopped.store(true, Ordering::Relaxed);
                flag.raise();
            }
        });
        let outcome = self.execute((worker, None), deadline, job).await;
        watcher.abort();
        (!preempted.load(Ordering::Relaxed)).then_some(outcome)
    }

    /// Runs `job` on a blocking thread holding `held` (its worker and, for a request, its
    /// place in the queue) until it ends, and answers within the deadline and its grace.
    async fn execute<T: Send + 'static>(
        &self,
        held: (OwnedSemaphorePermit, Option<OwnedSemaphorePermit>),
        deadline: Deadline,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let _cancel = CancelOnDrop(deadline.clone());
        // A timer raises the flag too, for jobs that poll only the flag.
        let (flag, at) = (deadline.clone(), deadline.at);
        let timer = tokio::spawn(async move {
            tokio::time::sleep_until(at).await;
            flag.raise();
        });
        let seen = deadline.clone();
        let task = tokio::task::spawn_blocking(move || {
            let _held = held;
            job(&seen)
        });
        let outcome = tokio::time::timeout_at(deadline.at + GRACE, task).await;
        timer.abort();
        match outcome {
            Err(_) => Err(ApiError::time_limit(self.time.as_secs_f64())),
            Ok(joined) => finished(joined),
        }
    }
}

/// The answer of a job that ended: its own, or 500 for one that panicked.
fn finished<T>(joined: Result<Result<T, ApiError>, JoinError>) -> Result<T, ApiError> {
    match joined {
        Ok(result) => result,
        Err(join) if join.is_panic() => {
            let payload = join.into_panic();
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            tracing::error!("an evaluation panicked: {message}");
            Err(ApiError::new(axum::http::StatusCode::INTERNAL_SERVER_ERROR, "the evaluation failed inside the server")
                .with_detail(message))
        }
        Err(join) => Err(ApiError::internal(join)),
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

    #[tokio::test]
    async fn a_request_stops_a_background_job_and_goes_first() {
        let pool = Arc::new(Pool::new(&Limits { workers: 1, queue: 0, ..Limits::default() }));
        let (started, running) = (Arc::new(tokio::sync::Notify::new()), Arc::new(AtomicBool::new(false)));
        let background = tokio::spawn({
            let (pool, started, running) = (pool.clone(), started.clone(), running.clone());
            async move {
                pool.run_background(move |deadline| {
                    running.store(true, Ordering::Relaxed);
                    started.notify_one();
                    while !deadline.expired() {
                        std::thread::sleep(Duration::from_millis(1));
                    }
                    Ok("finished")
                })
                .await
            }
        });
        started.notified().await;
        assert!(running.load(Ordering::Relaxed));
        // The only worker is the background job's; the request gets it as soon as that stops.
        let asked = std::time::Instant::now();
        assert_eq!(pool.run(|_| Ok(7)).await.unwrap(), 7);
        assert!(asked.elapsed() < Duration::from_millis(500), "{:?}", asked.elapsed());
        assert!(background.await.unwrap().is_none(), "the background job was not reported as stopped");
        // Left alone, a background job runs to its end.
        assert_eq!(pool.run_background(|_| Ok(3)).await.unwrap().unwrap(), 3);
    }

    #[tokio::test]
    async fn a_background_job_waits_while_requests_keep_the_pool_busy() {
        let pool = Arc::new(Pool::new(&Limits { workers: 2, ..Limits::default() }));
        let busy = tokio::spawn({
            let pool = pool.clone();
            async move {
                pool.run(|_| {
                    std::thread::sleep(Duration::from_millis(400));
                    Ok(())
                })
                .await
            }
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
        let asked = std::time::Instant::now();
        // A free worker is not enough: the background job waits for the request to end.
        let ran_at = pool.run_background(|_| Ok(std::time::Instant::now())).await.unwrap().unwrap();
        assert!(ran_at.duration_since(asked) >= Duration::from_millis(300) + QUIET, "{:?}", ran_at.duration_since(asked));
        busy.await.unwrap().unwrap();
    }
}
