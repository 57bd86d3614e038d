//! The bounded pool that model evaluation runs on: at most `workers` jobs at once on blocking
//! threads, at most `queue` more waiting ([`EvalError::Busy`] beyond that), and a deadline per
//! job ([`EvalError::TimeLimit`]). A job is handed a `frep::Cancel` with that deadline, which is
//! also cancelled when its request goes away (the client cancelled), and checks it as it works.
//! A job that panics gives [`EvalError::Panicked`] and the server carries on.
//!
//! Request jobs are served fairly: each counts for its client (the signed-in user or the
//! address, [`crate::fair`]), a client has at most `jobs_per_client` jobs admitted (busy
//! beyond), and a worker that frees goes to the waiting job of the client served longest ago,
//! so one client's flood waits behind itself and a client with one job waits for one worker.
//!
//! Background jobs (slides rendered ahead) take a worker only while no request's job is
//! admitted, after a short pause of quiet, and are stopped as soon as one is: the work a client
//! waits for always comes first.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use frep::Cancel;
use tokio::sync::{oneshot, watch, OwnedSemaphorePermit, Semaphore};
use tokio::task::JoinError;
use tokio::time::Instant;

use crate::eval::error::EvalError;
use crate::limits::ServerLimits;

/// How long past its deadline a job that does not check it is waited for before the request
/// gets its time limit; the job keeps its worker until it really ends, so the bound holds.
const GRACE: Duration = Duration::from_secs(2);
/// How long the pool must have had no request's job before a background job starts, so that
/// the gaps between the frames of a live view are not filled with work stopped at once.
const QUIET: Duration = Duration::from_millis(150);

thread_local! {
    /// The token of the job running on this thread, for work handed to a job from outside
    /// the evaluation layer (a route's encoder) to look at.
    static JOB: std::cell::RefCell<Option<Cancel>> = const { std::cell::RefCell::new(None) };
}

/// The token of the pool job running on this thread (never raised outside a job).
pub(crate) fn job_cancel() -> Cancel {
    JOB.with(|job| job.borrow().clone()).unwrap_or_else(Cancel::never)
}

/// Sets this thread's job token while it lives.
struct JobToken;

impl JobToken {
    fn set(cancel: &Cancel) -> JobToken {
        JOB.with(|job| *job.borrow_mut() = Some(cancel.clone()));
        JobToken
    }
}

impl Drop for JobToken {
    fn drop(&mut self) {
        JOB.with(|job| *job.borrow_mut() = None);
    }
}

/// Hands the workers to request jobs in turn by client.
struct Turns {
    workers: Arc<Semaphore>,
    per_client: usize,
    inner: Mutex<TurnsInner>,
}

#[derive(Default)]
struct TurnsInner {
    clock: u64,
    /// The jobs waiting for a worker, per client, in arrival order.
    waiting: HashMap<String, VecDeque<oneshot::Sender<OwnedSemaphorePermit>>>,
    /// When each client with jobs admitted last got a worker.
    served: HashMap<String, u64>,
    /// The jobs admitted per client.
    jobs: HashMap<String, usize>,
}

/// A worker held by a job; when it is dropped the worker goes to the next job in turn.
struct Worker {
    permit: Option<OwnedSemaphorePermit>,
    turns: Arc<Turns>,
}

impl Drop for Worker {
    fn drop(&mut self) {
        if let Some(permit) = self.permit.take() {
            self.turns.release(permit);
        }
    }
}

/// A job admitted for a client, counted while it lives.
struct ClientJob {
    turns: Arc<Turns>,
    client: String,
}

impl Drop for ClientJob {
    fn drop(&mut self) {
        let mut inner = self.turns.lock();
        if let Some(n) = inner.jobs.get_mut(&self.client) {
            *n -= 1;
            if *n == 0 {
                inner.jobs.remove(&self.client);
                inner.served.remove(&self.client);
            }
        }
    }
}

impl Turns {
    fn lock(&self) -> std::sync::MutexGuard<'_, TurnsInner> {
        // A poisoned lock still guards consistent queues: each update is made whole under it.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Counts a job for `client`, unless it has its most already (`client` "" is no client
    /// and is not capped).
    fn admit(self: &Arc<Turns>, client: &str) -> Result<ClientJob, EvalError> {
        let mut inner = self.lock();
        let n = inner.jobs.entry(client.to_string()).or_insert(0);
        if !client.is_empty() && *n >= self.per_client {
            return Err(EvalError::Busy);
        }
        *n += 1;
        Ok(ClientJob { turns: self.clone(), client: client.to_string() })
    }

    /// A worker for a job of `client`: at once if one is free and no job waits, else in turn.
    async fn acquire(self: &Arc<Turns>, client: &str) -> Result<Worker, EvalError> {
        let turn = {
            let mut inner = self.lock();
            if inner.waiting.is_empty() {
                if let Ok(permit) = self.workers.clone().try_acquire_owned() {
                    inner.clock += 1;
                    let now = inner.clock;
                    inner.served.insert(client.to_string(), now);
                    return Ok(Worker { permit: Some(permit), turns: self.clone() });
                }
            }
            let (tx, rx) = oneshot::channel();
            inner.waiting.entry(client.to_string()).or_default().push_back(tx);
            rx
        };
        let permit = turn.await.map_err(EvalError::internal)?;
        Ok(Worker { permit: Some(permit), turns: self.clone() })
    }

    /// A worker for a background job, which only runs when no request job waits.
    async fn acquire_background(self: &Arc<Turns>) -> Option<Worker> {
        let permit = self.workers.clone().acquire_owned().await.ok()?;
        Some(Worker { permit: Some(permit), turns: self.clone() })
    }

    /// Gives a freed worker to the waiting job of the client served longest ago, or back.
    fn release(&self, mut permit: OwnedSemaphorePermit) {
        let mut inner = self.lock();
        loop {
            let next =
                inner.waiting.keys().min_by_key(|client| inner.served.get(*client).copied().unwrap_or(0)).cloned();
            let Some(client) = next else { return };
            let queue = inner.waiting.get_mut(&client).expect("the key was just found");
            let waiter = queue.pop_front().expect("queues in the map are not empty");
            if queue.is_empty() {
                inner.waiting.remove(&client);
            }
            match waiter.send(permit) {
                Ok(()) => {
                    inner.clock += 1;
                    let now = inner.clock;
                    if inner.jobs.contains_key(&client) {
                        inner.served.insert(client, now);
                    }
                    return;
                }
                // That job stopped waiting (its deadline, or its request went away).
                Err(back) => permit = back,
            }
        }
    }
}

pub(crate) struct WorkerPool {
    turns: Arc<Turns>,
    /// Jobs running or waiting.
    admitted: Arc<Semaphore>,
    /// How many request jobs are admitted and not finished; background jobs watch it.
    foreground: watch::Sender<usize>,
    time: Duration,
    /// The jobs on a worker, by number, with their deadlines.
    running: Arc<Mutex<HashMap<u64, Instant>>>,
    next_job: AtomicU64,
    /// Request jobs waiting for a worker.
    queued: AtomicUsize,
    size: usize,
}

/// What the pool is doing, for `/api/health`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub(crate) struct PoolState {
    pub(crate) workers: usize,
    /// Jobs on a worker.
    pub(crate) busy: usize,
    /// Request jobs waiting for a worker.
    pub(crate) queued: usize,
    /// Jobs on a worker past their deadline: they do not look at their token.
    pub(crate) stuck: usize,
}

/// What a job holds until it ends: its worker and, for a request, its place in the queue and
/// its count for its client.
struct Held {
    _worker: Worker,
    _admitted: Option<(OwnedSemaphorePermit, ClientJob)>,
}

/// A job's entry among those running, removed when the job ends.
struct OnWorker {
    running: Arc<Mutex<HashMap<u64, Instant>>>,
    job: u64,
}

impl Drop for OnWorker {
    fn drop(&mut self) {
        self.running.lock().unwrap_or_else(|e| e.into_inner()).remove(&self.job);
    }
}

/// Counts a request job as waiting for a worker while it lives.
struct Waiting<'a>(&'a AtomicUsize);

impl Drop for Waiting<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Cancels a job's token when the request's future ends, finished or dropped.
struct CancelOnDrop(Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// Counts a request job as admitted for as long as its future lives.
struct Admitted<'a>(&'a watch::Sender<usize>);

impl Drop for Admitted<'_> {
    fn drop(&mut self) {
        self.0.send_modify(|n| *n -= 1);
    }
}

impl WorkerPool {
    pub(crate) fn new(limits: &ServerLimits) -> WorkerPool {
        WorkerPool {
            turns: Arc::new(Turns {
                workers: Arc::new(Semaphore::new(limits.workers.max(1))),
                per_client: limits.jobs_per_client.max(1),
                inner: Mutex::default(),
            }),
            admitted: Arc::new(Semaphore::new(limits.workers.max(1) + limits.queue)),
            foreground: watch::Sender::new(0),
            time: limits.time,
            running: Arc::default(),
            next_job: AtomicU64::new(0),
            queued: AtomicUsize::new(0),
            size: limits.workers.max(1),
        }
    }

    /// What the pool is doing now.
    pub(crate) fn state(&self) -> PoolState {
        let now = Instant::now();
        let running = self.running.lock().unwrap_or_else(|e| e.into_inner());
        PoolState {
            workers: self.size,
            busy: running.len(),
            queued: self.queued.load(Ordering::Relaxed),
            stuck: running.values().filter(|deadline| **deadline < now).count(),
        }
    }

    /// The deadline of a job admitted now.
    fn deadline(&self) -> Instant {
        Instant::now() + self.time
    }

    fn time_limit(&self) -> EvalError {
        EvalError::TimeLimit { seconds: self.time.as_secs_f64() }
    }

    /// Runs `job` on a worker, within the time limit.
    pub(crate) async fn run<T: Send + 'static>(
        &self,
        work: impl FnOnce(&Cancel) -> Result<T, EvalError> + Send + 'static,
    ) -> Result<T, EvalError> {
        let admitted = self.admitted.clone().try_acquire_owned().map_err(|_| EvalError::Busy)?;
        let client = crate::fair::current_client().unwrap_or_default();
        let job = self.turns.admit(&client)?;
        self.foreground.send_modify(|n| *n += 1);
        let _counted = Admitted(&self.foreground);
        let deadline = self.deadline();
        self.queued.fetch_add(1, Ordering::Relaxed);
        let waiting = Waiting(&self.queued);
        let worker =
            tokio::time::timeout_at(deadline, self.turns.acquire(&client)).await.map_err(|_| EvalError::Busy)??;
        drop(waiting);
        let cancel = Cancel::with_deadline(deadline.into_std());
        self.execute(Held { _worker: worker, _admitted: Some((admitted, job)) }, deadline, cancel, work).await
    }

    /// Runs a background `job` once the pool has been quiet for a moment, within the time
    /// limit. `None` when a request's job was admitted meanwhile and the job was stopped for
    /// it (its token cancelled): the caller tries again later.
    pub(crate) async fn run_background<T: Send + 'static>(
        &self,
        job: impl FnOnce(&Cancel) -> Result<T, EvalError> + Send + 'static,
    ) -> Option<Result<T, EvalError>> {
        let mut load = self.foreground.subscribe();
        loop {
            load.wait_for(|n| *n == 0).await.ok()?;
            tokio::time::sleep(QUIET).await;
            if !load.has_changed().ok()? {
                break;
            }
        }
        let worker = self.turns.acquire_background().await?;
        let deadline = self.deadline();
        let cancel = Cancel::with_deadline(deadline.into_std());
        let preempted = Arc::new(AtomicBool::new(false));
        let (token, stopped) = (cancel.clone(), preempted.clone());
        let watcher = tokio::spawn(async move {
            if load.wait_for(|n| *n > 0).await.is_ok() {
                stopped.store(true, Ordering::Relaxed);
                token.cancel();
            }
        });
        let outcome = self.execute(Held { _worker: worker, _admitted: None }, deadline, cancel, job).await;
        watcher.abort();
        (!preempted.load(Ordering::Relaxed)).then_some(outcome)
    }

    /// Runs `job` on a blocking thread holding `held` (its worker and, for a request, its
    /// place in the queue) until it ends, and answers within the deadline and its grace. A
    /// job that stopped for its token answers the time limit: the token is cancelled only by
    /// the deadline or by the request going away, which no longer waits for an answer.
    async fn execute<T: Send + 'static>(
        &self,
        held: Held,
        deadline: Instant,
        cancel: Cancel,
        job: impl FnOnce(&Cancel) -> Result<T, EvalError> + Send + 'static,
    ) -> Result<T, EvalError> {
        let _cancel = CancelOnDrop(cancel.clone());
        let job_number = self.next_job.fetch_add(1, Ordering::Relaxed);
        self.running.lock().unwrap_or_else(|e| e.into_inner()).insert(job_number, deadline);
        let on_worker = OnWorker { running: self.running.clone(), job: job_number };
        let task = tokio::task::spawn_blocking(move || {
            let _held = (held, on_worker);
            let _token = JobToken::set(&cancel);
            job(&cancel)
        });
        match tokio::time::timeout_at(deadline + GRACE, task).await {
            Err(_) | Ok(Ok(Err(EvalError::Cancelled))) => Err(self.time_limit()),
            Ok(joined) => finished(joined),
        }
    }
}

/// The answer of a job that ended: its own, or [`EvalError::Panicked`].
fn finished<T>(joined: Result<Result<T, EvalError>, JoinError>) -> Result<T, EvalError> {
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
            Err(EvalError::Panicked(message))
        }
        Err(join) => Err(EvalError::internal(join)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_panicking_job_answers_500_and_frees_its_worker() {
        let pool = WorkerPool::new(&ServerLimits { workers: 1, queue: 0, ..ServerLimits::default() });
        let panicked = pool.run(|_| -> Result<(), EvalError> { panic!("index out of bounds") }).await.unwrap_err();
        assert_eq!(panicked, EvalError::Panicked("index out of bounds".into()));
        assert_eq!(pool.run(|_| Ok(7)).await.unwrap(), 7);
    }

    #[tokio::test]
    async fn a_job_that_never_looks_at_its_deadline_still_times_out() {
        let limits = ServerLimits { workers: 1, time: Duration::from_millis(50), ..ServerLimits::default() };
        let pool = WorkerPool::new(&limits);
        let started = std::time::Instant::now();
        let sleeper = |_: &Cancel| {
            std::thread::sleep(GRACE + Duration::from_millis(300));
            Ok(())
        };
        let late = pool.run(sleeper).await.unwrap_err();
        assert_eq!(late, EvalError::TimeLimit { seconds: 0.05 });
        assert!(started.elapsed() < Duration::from_millis(50) + GRACE + Duration::from_millis(500));
        // It still holds its worker, past its deadline: health reports it stuck until it ends.
        assert_eq!(pool.state(), PoolState { workers: 1, busy: 1, queued: 0, stuck: 1 });
        tokio::time::sleep(Duration::from_millis(600)).await;
        assert_eq!(pool.state(), PoolState { workers: 1, busy: 0, queued: 0, stuck: 0 });
    }

    #[tokio::test]
    async fn an_export_past_its_deadline_stops_writing_and_frees_its_worker_at_once() {
        let limits = ServerLimits { workers: 1, queue: 1, time: Duration::from_millis(300), ..ServerLimits::default() };
        let pool = WorkerPool::new(&limits);
        let source = "ball(x[3], a[1]) { ball = 9 - sqrt(x[1]^2 + x[2]^2 + x[3]^2); }";
        let req = crate::eval::model::ModelRequest::new(source.into(), None, None, 1 << 20).unwrap();
        let prepared = req.prepare(usize::MAX, &Cancel::never()).unwrap();
        let over = crate::eval::meshing::MeshBox::new(64, None).unwrap();
        let ball = crate::eval::meshing::polygonise(&prepared, &over, &Cancel::never(), usize::MAX).unwrap();
        /// A slow disk: every block takes 20 ms.
        struct Slow(usize);
        impl std::io::Write for Slow {
            fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
                std::thread::sleep(Duration::from_millis(20));
                self.0 += buf.len();
                Ok(buf.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut whole = Vec::new();
        let bytes = mesh::io::write(&ball, mesh::io::Format::StlAscii, &mut whole).unwrap();
        assert!(bytes > 400 << 10, "{bytes} bytes take under a second to write slowly");
        let started = std::time::Instant::now();
        let stopped = pool
            .run(move |_| {
                mesh::io::write_cancellable(&ball, mesh::io::Format::StlAscii, Slow(0), &job_cancel()).map_err(|e| {
                    match e {
                        mesh::Error::Cancelled => EvalError::Cancelled,
                        other => EvalError::internal(other),
                    }
                })
            })
            .await;
        assert_eq!(stopped.unwrap_err(), EvalError::TimeLimit { seconds: 0.3 });
        assert_eq!(pool.run(|_| Ok(1)).await.unwrap(), 1);
        assert!(started.elapsed() < Duration::from_millis(700), "the worker was held {:?}", started.elapsed());
        assert!(job_cancel().check().is_ok(), "outside a job the token is never raised");
    }

    #[tokio::test]
    async fn a_request_stops_a_background_job_and_goes_first() {
        let pool = Arc::new(WorkerPool::new(&ServerLimits { workers: 1, queue: 0, ..ServerLimits::default() }));
        let (started, running) = (Arc::new(tokio::sync::Notify::new()), Arc::new(AtomicBool::new(false)));
        let background = tokio::spawn({
            let (pool, started, running) = (pool.clone(), started.clone(), running.clone());
            async move {
                pool.run_background(move |cancel| {
                    running.store(true, Ordering::Relaxed);
                    started.notify_one();
                    while !cancel.is_cancelled() {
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
        let pool = Arc::new(WorkerPool::new(&ServerLimits { workers: 2, ..ServerLimits::default() }));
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
        assert!(
            ran_at.duration_since(asked) >= Duration::from_millis(300) + QUIET,
            "{:?}",
            ran_at.duration_since(asked)
        );
        busy.await.unwrap().unwrap();
    }
}
