//! The worker pool: its own threads (never the async runtime), a bounded
//! queue, cancellation flags, leases renewed by a heartbeat, periodic
//! retention.

use std::{
    collections::HashMap,
    sync::{
        Arc, Condvar, Mutex,
        atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering},
    },
    time::{Duration, Instant},
};

use super::{Claim, Job, JobError, JobStore, SubmitError};

/// Runs jobs of the kinds the service knows.
pub trait Executor: Send + Sync + 'static {
    /// Compute `job`. Call `progress(fraction)` now and then; when it
    /// returns `false` the job was cancelled: stop and return `Err`.
    /// `stopped()` says the same from any thread (a parallel loop's
    /// items), without reporting progress.
    /// `Ok` holds the result as JSON, `Err` a message for the client.
    fn run(
        &self,
        job: &Job,
        progress: &mut dyn FnMut(f64) -> bool,
        stopped: &(dyn Fn() -> bool + Sync),
    ) -> Result<String, String>;
}

/// Pool settings.
#[derive(Debug, Clone)]
pub struct PoolConfig {
    /// Worker threads (each runs one job at a time).
    pub workers: usize,
    /// Most queued jobs; more are refused.
    pub max_queued: usize,
    /// Finished jobs older than this are deleted.
    pub retention: Duration,
    /// How long a claimed job stays this process's without a heartbeat
    /// (a shared store gives it to another process after that).
    pub lease: Duration,
}

impl PoolConfig {
    /// How often running jobs' leases are renewed and checked for a cancel
    /// made through another process: every 250 ms (a cancel lands within a
    /// second), or a third of a shorter lease.
    fn heartbeat_every(&self) -> Duration {
        (self.lease / 3).clamp(Duration::from_millis(50), Duration::from_millis(250))
    }
}

/// A running pool.
pub struct Pool {
    store: Arc<dyn JobStore>,
    /// This process's name in the store's leases: host, pid, random suffix.
    owner: String,
    /// Claims made so far (the counter in claim tokens).
    claims: AtomicU64,
    config: PoolConfig,
    /// The runs in progress here, by claim token.
    runs: Mutex<HashMap<String, Run>>,
    wake: (Mutex<u64>, Condvar),
    stopping: AtomicBool,
    running: AtomicUsize,
    threads: Mutex<Vec<std::thread::JoinHandle<()>>>,
    /// The jobs' own rayon threads: a fit's parallel generations never
    /// queue synchronous requests (sweeps, studies) behind them in the
    /// global rayon pool, where a request would wait for a generation to end.
    compute: rayon::ThreadPool,
}

/// One run in progress.
struct Run {
    id: String,
    /// Set to stop the computation (cancelled, claim lost, lease lapsed).
    stop: Arc<AtomicBool>,
    /// The lease lapsed unrenewed: hand the job back, record no failure.
    lost: bool,
    /// When the lease was last renewed (or claimed): a request sent then.
    renewed: Instant,
    /// The computation's latest progress (f64 bits), written by the
    /// heartbeat: a slow store never stalls the computation.
    progress: Arc<AtomicU64>,
    /// The progress last written to the store.
    written: f64,
}

impl Pool {
    /// Recover jobs left running by a crash, then start the workers.
    pub fn start(
        store: Arc<dyn JobStore>,
        executor: Arc<dyn Executor>,
        config: PoolConfig,
    ) -> Result<Arc<Pool>, JobError> {
        let (requeued, failed) = store.recover()?;
        if requeued + failed > 0 {
            tracing::warn!(
                requeued,
                failed,
                "recovered jobs left running by a previous process"
            );
        }
        let compute = rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("headneck-job-compute-{i}"))
            .build()
            .map_err(|e| JobError::Store(format!("cannot start the job threads: {e}")))?;
        let owner = format!(
            "{}:{}:{}",
            hostname(),
            std::process::id(),
            &uuid::Uuid::new_v4().simple().to_string()[..8]
        );
        let pool = Arc::new(Pool {
            compute,
            owner,
            claims: AtomicU64::new(0),
            store,
            config: config.clone(),
            runs: Mutex::new(HashMap::new()),
            wake: (Mutex::new(0), Condvar::new()),
            stopping: AtomicBool::new(false),
            running: AtomicUsize::new(0),
            threads: Mutex::new(Vec::new()),
        });
        for i in 0..pool.config.workers.max(1) {
            let p = pool.clone();
            let ex = executor.clone();
            let h = std::thread::Builder::new()
                .name(format!("headneck-job-{i}"))
                .spawn(move || p.work(&*ex))
                .map_err(|e| JobError::Store(format!("cannot start a worker: {e}")))?;
            pool.threads
                .lock()
                .map_err(|_| JobError::Store("poisoned".into()))?
                .push(h);
        }
        // Joined last by `shutdown`: it renews leases until every run ended.
        let p = pool.clone();
        let h = std::thread::Builder::new()
            .name("headneck-job-heartbeat".into())
            .spawn(move || p.heartbeat())
            .map_err(|e| JobError::Store(format!("cannot start the heartbeat: {e}")))?;
        pool.threads
            .lock()
            .map_err(|_| JobError::Store("poisoned".into()))?
            .push(h);
        let weak = Arc::downgrade(&pool);
        pool.store.watch(Arc::new(move || {
            if let Some(p) = weak.upgrade() {
                p.notify();
            }
        }));
        Ok(pool)
    }

    /// This process's name in the store's leases.
    pub fn owner(&self) -> &str {
        &self.owner
    }

    /// The store.
    pub fn store(&self) -> &dyn JobStore {
        &*self.store
    }

    /// Jobs being computed now.
    pub fn running(&self) -> usize {
        self.running.load(Ordering::Relaxed)
    }

    /// Queue a job, unless the queue is full (`max_queued`, counted and
    /// created at once: submissions at the same moment, here or in another
    /// replica, cannot overfill it).
    pub fn submit(&self, kind: &str, request: &str) -> Result<Job, SubmitError> {
        let job = self
            .store
            .create_within(kind, request, self.config.max_queued)?;
        metrics::counter!("headneck_jobs_submitted_total", "kind" => kind.to_string()).increment(1);
        self.notify();
        Ok(job)
    }

    /// Cancel a queued job at once, or a running one (its computation
    /// sees the flag at its next progress report; a run in another process
    /// sees it through that process's heartbeat).
    pub fn cancel(&self, id: &str) -> Result<Job, JobError> {
        let job = self.store.cancel(id)?;
        if let Ok(runs) = self.runs.lock() {
            for r in runs.values().filter(|r| r.id == id) {
                r.stop.store(true, Ordering::Relaxed);
            }
        }
        Ok(job)
    }

    /// Stop taking jobs; running computations are told to stop and are
    /// handed back to the queue, the attempt not counted.
    pub fn shutdown(&self) {
        self.stopping.store(true, Ordering::Relaxed);
        self.notify();
        let handles: Vec<_> = self
            .threads
            .lock()
            .map(|mut t| t.drain(..).collect())
            .unwrap_or_default();
        for h in handles {
            let _ = h.join();
        }
    }

    /// Renew the leases of the runs here; stop those cancelled through
    /// another process or taken over, and, with a shared store, those whose
    /// lease has gone a whole lease unrenewed (another process may hold
    /// them by then). Runs until stopping and no run is left.
    fn heartbeat(&self) {
        let every = self.config.heartbeat_every();
        loop {
            let claims: Vec<Claim> = match self.runs.lock() {
                Ok(runs) => {
                    if runs.is_empty() && self.stopping.load(Ordering::Relaxed) {
                        return;
                    }
                    runs.iter()
                        .filter(|(_, r)| !r.lost)
                        .map(|(token, r)| Claim {
                            id: r.id.clone(),
                            token: token.clone(),
                        })
                        .collect()
                }
                Err(_) => return,
            };
            std::thread::sleep(every);
            if claims.is_empty() {
                continue;
            }
            let sent = Instant::now();
            let answer = self.store.heartbeat(&claims, self.config.lease);
            self.write_progress();
            let Ok(mut runs) = self.runs.lock() else {
                return;
            };
            match answer {
                Ok(gone) => {
                    for c in &claims {
                        if let Some(r) = runs.get_mut(&c.token) {
                            if gone.contains(&c.token) {
                                r.stop.store(true, Ordering::Relaxed);
                            } else {
                                r.renewed = sent;
                            }
                        }
                    }
                }
                Err(e) => tracing::warn!(error = %e, "cannot renew job leases"),
            }
            if self.store.shared() {
                for (token, r) in runs.iter_mut() {
                    if !r.lost && r.renewed.elapsed() >= self.config.lease {
                        tracing::error!(job = %r.id, claim = %token,
                            "job lease lapsed unrenewed; stopping its computation");
                        r.lost = true;
                        r.stop.store(true, Ordering::Relaxed);
                    }
                }
            }
        }
    }

    /// Write the progress of runs that moved since the last write.
    fn write_progress(&self) {
        let moved: Vec<(String, String, f64)> = match self.runs.lock() {
            Ok(runs) => runs
                .iter()
                .filter_map(|(token, r)| {
                    let p = f64::from_bits(r.progress.load(Ordering::Relaxed));
                    (p != r.written).then(|| (token.clone(), r.id.clone(), p))
                })
                .collect(),
            Err(_) => return,
        };
        for (token, id, p) in moved {
            if self.store.progress(&id, p).is_ok()
                && let Ok(mut runs) = self.runs.lock()
                && let Some(r) = runs.get_mut(&token)
            {
                r.written = p;
            }
        }
    }

    fn notify(&self) {
        if let Ok(mut n) = self.wake.0.lock() {
            *n += 1;
        }
        self.wake.1.notify_all();
    }

    fn work(&self, executor: &dyn Executor) {
        // Purge every minute, or more often for a short retention.
        let every =
            (self.config.retention / 2).clamp(Duration::from_millis(100), Duration::from_secs(60));
        let mut last_purge = Instant::now();
        while !self.stopping.load(Ordering::Relaxed) {
            if last_purge.elapsed() >= every {
                last_purge = Instant::now();
                if let Ok(ids) = self.store.purge(self.config.retention)
                    && !ids.is_empty()
                {
                    tracing::info!(deleted = ids.len(), "purged finished jobs past retention");
                }
            }
            let token = format!(
                "{}:{}",
                self.owner,
                self.claims.fetch_add(1, Ordering::Relaxed)
            );
            let asked = Instant::now();
            let seen = self.wake.0.lock().map(|n| *n).unwrap_or(0);
            let job = match self.store.claim(&token, self.config.lease) {
                Ok(Some(job)) => job,
                Ok(None) => {
                    // Sleep unless a submission came in since we asked.
                    if let Ok(g) = self.wake.0.lock() {
                        let _ = self.wake.1.wait_timeout_while(
                            g,
                            every.min(Duration::from_millis(500)),
                            |n| *n == seen && !self.stopping.load(Ordering::Relaxed),
                        );
                    }
                    continue;
                }
                Err(e) => {
                    tracing::error!(error = %e, "job store unavailable");
                    std::thread::sleep(Duration::from_secs(1));
                    continue;
                }
            };
            self.run_one(executor, job, token, asked);
        }
    }

    fn run_one(&self, executor: &dyn Executor, job: Job, token: String, claimed: Instant) {
        let stop = Arc::new(AtomicBool::new(false));
        let progress_now = Arc::new(AtomicU64::new(0f64.to_bits()));
        if let Ok(mut runs) = self.runs.lock() {
            runs.insert(
                token.clone(),
                Run {
                    id: job.id.clone(),
                    stop: stop.clone(),
                    lost: false,
                    renewed: claimed,
                    progress: progress_now.clone(),
                    written: 0.0,
                },
            );
        }
        self.running.fetch_add(1, Ordering::Relaxed);
        metrics::gauge!("headneck_jobs_running").increment(1.0);
        let started = Instant::now();
        let store = &self.store;
        // Whether the computation was told to stop: only then is an error
        // during a shutdown the stop's (a real failure is recorded, not
        // handed back to fail again on the next start).
        let told = AtomicBool::new(false);
        let stopped = || {
            let halt = stop.load(Ordering::Relaxed) || self.stopping.load(Ordering::Relaxed);
            if halt {
                told.store(true, Ordering::Relaxed);
            }
            halt
        };
        let mut progress = |p: f64| {
            if p.is_finite() {
                progress_now.store(p.clamp(0.0, 1.0).to_bits(), Ordering::Relaxed);
            }
            !stopped()
        };
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.compute
                .install(|| executor.run(&job, &mut progress, &stopped))
        }))
        .unwrap_or_else(|_| {
            tracing::error!(job = %job.id, kind = %job.kind, "a job's computation panicked");
            Err("internal error: the computation failed unexpectedly".into())
        });
        let lost = self
            .runs
            .lock()
            .is_ok_and(|runs| runs.get(&token).is_some_and(|r| r.lost));
        // Stopped by this process (shutting down, or its lease lapsed) rather
        // than finished, failed or cancelled: hand the job back.
        // A lapsed lease hands back whatever the error (another process may
        // hold the job, and a store outage may be the cause); a shutdown
        // only a run that was told.
        let interrupted = outcome.is_err()
            && (lost
                || (told.load(Ordering::Relaxed)
                    && self.stopping.load(Ordering::Relaxed)
                    && !stop.load(Ordering::Relaxed)));
        let claim = Claim {
            id: job.id.clone(),
            token: token.clone(),
        };
        if interrupted {
            if let Err(e) = store.release(std::slice::from_ref(&claim)) {
                tracing::warn!(error = %e, job = %job.id, "cannot hand a job back");
            }
        } else {
            let label = if outcome.is_ok() {
                "succeeded"
            } else {
                "failed"
            };
            metrics::histogram!("headneck_job_duration_seconds", "kind" => job.kind.clone(), "outcome" => label)
                .record(started.elapsed().as_secs_f64());
            self.record(&claim, outcome);
        }
        self.running.fetch_sub(1, Ordering::Relaxed);
        metrics::gauge!("headneck_jobs_running").decrement(1.0);
        if let Ok(mut runs) = self.runs.lock() {
            runs.remove(&token);
        }
    }

    /// Record an outcome, retrying through a store outage. A shared store:
    /// for up to a lease (the heartbeat keeps renewing it meanwhile; past
    /// it another replica may take the job over, and the write is fenced by
    /// the claim, so a late one cannot overwrite another run). One
    /// process's store: until it takes the outcome, this process stops, or
    /// [`RECORD_PATIENCE`] has passed (no one else will ever record the
    /// job; given up after a lease it showed `running` until the next
    /// start re-queued it; an error that never clears, a corrupt database
    /// say, must not hold the worker for ever either).
    fn record(&self, claim: &Claim, outcome: Result<String, String>) {
        let t0 = Instant::now();
        let mut wait = Duration::from_millis(100);
        let retry = |wait: Duration| {
            if self.store.shared() {
                t0.elapsed() + wait < self.config.lease
            } else {
                !self.stopping.load(Ordering::Relaxed) && t0.elapsed() + wait < RECORD_PATIENCE
            }
        };
        loop {
            match self.store.finish(&claim.id, &claim.token, outcome.clone()) {
                Ok(()) => return,
                Err(e) if retry(wait) => {
                    tracing::warn!(error = %e, job = %claim.id, "cannot record a job's outcome yet; retrying");
                    std::thread::sleep(wait);
                    wait = (wait * 2).min(Duration::from_secs(2));
                }
                Err(e) => {
                    tracing::error!(error = %e, job = %claim.id, "cannot record a job's outcome");
                    return;
                }
            }
        }
    }
}

/// How long a worker keeps trying to record an outcome in one process's
/// store (a full disk being cleared, a locked database).
const RECORD_PATIENCE: Duration = Duration::from_secs(600);

/// The host's name, for lease owners (`HOSTNAME`, else `/etc/hostname`).
fn hostname() -> String {
    std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "host".into())
}

/// A pool of one worker with `lease`, for tests.
#[cfg(test)]
fn one_worker(lease: Duration) -> PoolConfig {
    PoolConfig {
        workers: 1,
        max_queued: 10,
        retention: Duration::from_secs(3600),
        lease,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// Reports the names of the threads its parallel loop ran on.
    struct ThreadNames;

    impl Executor for ThreadNames {
        fn run(
            &self,
            _: &Job,
            _: &mut dyn FnMut(f64) -> bool,
            _: &(dyn Fn() -> bool + Sync),
        ) -> Result<String, String> {
            let names: std::collections::BTreeSet<String> = (0..64)
                .into_par_iter()
                .map(|_| std::thread::current().name().unwrap_or("").to_string())
                .collect();
            serde_json::to_string(&names).map_err(|e| e.to_string())
        }
    }

    /// A job's parallel work runs on the jobs' own rayon threads, never in
    /// the global pool that synchronous requests use (the fuzzer found a
    /// 20-cell sweep waiting over 10 s behind fit generations there).
    #[test]
    fn job_parallelism_stays_off_the_global_rayon_pool() {
        let dir = std::env::temp_dir().join(format!("headneck-worker-test-{}", std::process::id()));
        let store: Arc<dyn JobStore> = Arc::new(super::super::SqliteStore::open(&dir).unwrap());
        let pool = Pool::start(
            store,
            Arc::new(ThreadNames),
            one_worker(Duration::from_secs(30)),
        )
        .unwrap();
        let id = pool.submit("test", "{}").unwrap().id;
        let deadline = Instant::now() + Duration::from_secs(30);
        let job = loop {
            let job = pool.store().get(&id).unwrap();
            if job.status.is_final() || Instant::now() > deadline {
                break job;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        pool.shutdown();
        let _ = std::fs::remove_dir_all(&dir);
        let names: Vec<String> = serde_json::from_str(job.result.as_deref().unwrap()).unwrap();
        assert!(!names.is_empty());
        for n in &names {
            assert!(
                n.starts_with("headneck-job-compute-"),
                "job work ran on thread {n:?}"
            );
        }
    }
}

#[cfg(test)]
mod lease_tests {
    use super::*;
    use crate::jobs::{SqliteStore, Status};

    /// SQLite with faults; records finish and release calls.
    struct Faulty {
        inner: SqliteStore,
        calls: Mutex<Vec<&'static str>>,
        /// A shared store cut off: heartbeats fail (the database is
        /// unreachable), releases are recorded but not made.
        partitioned: bool,
        /// The first this many `finish` calls fail (a full disk, say).
        finish_failures: usize,
    }

    impl Faulty {
        fn new(dir: &std::path::Path, partitioned: bool, finish_failures: usize) -> Faulty {
            Faulty {
                inner: SqliteStore::open(dir).unwrap(),
                calls: Mutex::new(Vec::new()),
                partitioned,
                finish_failures,
            }
        }
    }

    impl JobStore for Faulty {
        fn create_within(
            &self,
            kind: &str,
            request: &str,
            max_queued: usize,
        ) -> Result<Job, SubmitError> {
            self.inner.create_within(kind, request, max_queued)
        }
        fn get(&self, id: &str) -> Result<Job, JobError> {
            self.inner.get(id)
        }
        fn list(
            &self,
            status: Option<Status>,
            limit: usize,
            offset: usize,
        ) -> Result<(Vec<Job>, usize), JobError> {
            self.inner.list(status, limit, offset)
        }
        fn queued(&self) -> Result<usize, JobError> {
            self.inner.queued()
        }
        fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Job>, JobError> {
            self.inner.claim(owner, lease)
        }
        fn heartbeat(&self, claims: &[Claim], lease: Duration) -> Result<Vec<String>, JobError> {
            if self.partitioned {
                return Err(JobError::Store("connection refused".into()));
            }
            self.inner.heartbeat(claims, lease)
        }
        fn progress(&self, id: &str, p: f64) -> Result<(), JobError> {
            self.inner.progress(id, p)
        }
        fn finish(&self, id: &str, o: &str, r: Result<String, String>) -> Result<(), JobError> {
            let mut calls = self.calls.lock().unwrap();
            calls.push("finish");
            if calls.iter().filter(|c| **c == "finish").count() <= self.finish_failures {
                return Err(JobError::Store("database or disk is full".into()));
            }
            drop(calls);
            self.inner.finish(id, o, r)
        }
        fn cancel(&self, id: &str) -> Result<Job, JobError> {
            self.inner.cancel(id)
        }
        fn recover(&self) -> Result<(usize, usize), JobError> {
            self.inner.recover()
        }
        fn release(&self, claims: &[Claim]) -> Result<(), JobError> {
            self.calls.lock().unwrap().push("release");
            if self.partitioned {
                return Ok(());
            }
            self.inner.release(claims)
        }
        fn purge(&self, retention: Duration) -> Result<Vec<String>, JobError> {
            self.inner.purge(retention)
        }
        fn put_file(&self, id: &str, name: &str, bytes: &[u8]) -> Result<(), JobError> {
            self.inner.put_file(id, name, bytes)
        }
        fn file(&self, id: &str, name: &str) -> Result<Option<super::super::StoredFile>, JobError> {
            self.inner.file(id, name)
        }
        fn ping(&self) -> bool {
            false
        }
        fn shared(&self) -> bool {
            self.partitioned
        }
    }

    /// Runs until told to stop.
    struct Forever;

    impl Executor for Forever {
        fn run(
            &self,
            _: &Job,
            progress: &mut dyn FnMut(f64) -> bool,
            _: &(dyn Fn() -> bool + Sync),
        ) -> Result<String, String> {
            while progress(0.5) {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err("cancelled".into())
        }
    }

    /// The store calls (`finish`, `release`) a run of `executor` makes when
    /// its shared store is cut off and its 0.3 s lease lapses.
    fn calls_after_a_lapsed_lease(executor: Arc<dyn Executor>) -> Vec<&'static str> {
        let dir =
            std::env::temp_dir().join(format!("headneck-lease-test-{}", uuid::Uuid::new_v4()));
        let store = Arc::new(Faulty::new(&dir, true, 0));
        let pool = Pool::start(
            store.clone(),
            executor,
            one_worker(Duration::from_millis(300)),
        )
        .unwrap();
        pool.submit("test", "{}").unwrap();
        let t0 = Instant::now();
        while store.calls.lock().unwrap().is_empty() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "the run never ended"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        pool.shutdown();
        let _ = std::fs::remove_dir_all(&dir);
        store.calls.lock().unwrap().clone()
    }

    /// A replica cut off from a shared store stops its jobs once their lease
    /// has lapsed unrenewed, and hands them back instead of recording an
    /// outcome (another replica may be running them by then).
    #[test]
    fn lapsed_leases_stop_the_computation_and_record_nothing() {
        assert_eq!(calls_after_a_lapsed_lease(Arc::new(Forever)), ["release"]);
    }

    /// Fails after `.0`, never asking whether to stop.
    struct FailsLate(Duration);

    impl Executor for FailsLate {
        fn run(
            &self,
            _: &Job,
            _: &mut dyn FnMut(f64) -> bool,
            _: &(dyn Fn() -> bool + Sync),
        ) -> Result<String, String> {
            std::thread::sleep(self.0);
            Err("cannot keep results: connection refused".into())
        }
    }

    /// A run whose lease lapsed is handed back even when it fails without
    /// having been told to stop (the store outage that cost the lease may
    /// be its error, and another replica may hold the job by then).
    #[test]
    fn a_lapsed_run_that_fails_is_handed_back() {
        // The lease (0.3 s) lapses long before the run ends (2 s).
        let executor = Arc::new(FailsLate(Duration::from_secs(2)));
        assert_eq!(calls_after_a_lapsed_lease(executor), ["release"]);
    }

    /// Runs until `stopped()` says so, never asking `progress` (as a
    /// parallel loop's items do); counts the runs that saw the stop.
    struct UntilStopped(std::sync::atomic::AtomicUsize);

    impl Executor for UntilStopped {
        fn run(
            &self,
            _: &Job,
            _: &mut dyn FnMut(f64) -> bool,
            stopped: &(dyn Fn() -> bool + Sync),
        ) -> Result<String, String> {
            while !stopped() {
                std::thread::sleep(Duration::from_millis(5));
            }
            self.0.fetch_add(1, Ordering::Relaxed);
            Err("cancelled".into())
        }
    }

    /// A job cancelled in the store with no run of this pool told (as a
    /// cancel landing between a claim and its run's registration is) is
    /// stopped by the SQLite heartbeat, and the executor's `stopped` is the
    /// run's: it had computed to its end.
    #[test]
    fn a_cancel_the_pool_did_not_see_stops_the_run() {
        let dir = std::env::temp_dir().join(format!("headneck-stop-test-{}", uuid::Uuid::new_v4()));
        let store = Arc::new(SqliteStore::open(&dir).unwrap());
        let executor = Arc::new(UntilStopped(Default::default()));
        let pool = Pool::start(
            store.clone(),
            executor.clone(),
            one_worker(Duration::from_secs(30)),
        )
        .unwrap();
        let job = pool.submit("test", "{}").unwrap();
        let t0 = Instant::now();
        while store.get(&job.id).unwrap().status != Status::Running {
            assert!(t0.elapsed() < Duration::from_secs(20), "never ran");
            std::thread::sleep(Duration::from_millis(5));
        }
        // Past the pool: only the store knows.
        store.cancel(&job.id).unwrap();
        while executor.0.load(Ordering::Relaxed) == 0 {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "the cancelled run never stopped"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        pool.shutdown();
        assert_eq!(store.get(&job.id).unwrap().status, Status::Cancelled);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Fails for a reason of its own once `.0` is set, never asking
    /// whether to stop.
    struct FailsOnCue(Arc<AtomicBool>);

    impl Executor for FailsOnCue {
        fn run(
            &self,
            _: &Job,
            _: &mut dyn FnMut(f64) -> bool,
            _: &(dyn Fn() -> bool + Sync),
        ) -> Result<String, String> {
            while !self.0.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err("the trace has a bad cell".into())
        }
    }

    /// At a shutdown, a run stopped by it goes back to the queue, but one
    /// that fails for a reason of its own meanwhile is recorded as failed
    /// (it was handed back too, to fail again at the next start).
    #[test]
    fn a_real_failure_during_a_shutdown_is_recorded() {
        let dir = std::env::temp_dir().join(format!("headneck-fail-stop-{}", uuid::Uuid::new_v4()));
        let store = Arc::new(SqliteStore::open(&dir).unwrap());
        let wait_running = |id: &str| {
            let t0 = Instant::now();
            while store.get(id).unwrap().status != Status::Running {
                assert!(t0.elapsed() < Duration::from_secs(20), "never ran");
                std::thread::sleep(Duration::from_millis(5));
            }
        };

        let fail = Arc::new(AtomicBool::new(false));
        let pool = Pool::start(
            store.clone(),
            Arc::new(FailsOnCue(fail.clone())),
            one_worker(Duration::from_secs(30)),
        )
        .unwrap();
        let failing = pool.submit("test", "{}").unwrap().id;
        wait_running(&failing);
        let stopping = {
            let pool = pool.clone();
            std::thread::spawn(move || pool.shutdown())
        };
        while !pool.stopping.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(1));
        }
        fail.store(true, Ordering::Relaxed);
        stopping.join().unwrap();
        let job = store.get(&failing).unwrap();
        assert_eq!(job.status, Status::Failed);
        assert_eq!(job.error.as_deref(), Some("the trace has a bad cell"));

        let executor = Arc::new(UntilStopped(Default::default()));
        let pool =
            Pool::start(store.clone(), executor, one_worker(Duration::from_secs(30))).unwrap();
        let stopped = pool.submit("test", "{}").unwrap().id;
        wait_running(&stopped);
        pool.shutdown();
        let job = store.get(&stopped).unwrap();
        assert_eq!(
            job.status,
            Status::Queued,
            "the stopped run was handed back"
        );
        assert_eq!(job.attempts, 0, "its attempt not counted");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Succeeds at once.
    struct Quick;

    impl Executor for Quick {
        fn run(
            &self,
            _: &Job,
            _: &mut dyn FnMut(f64) -> bool,
            _: &(dyn Fn() -> bool + Sync),
        ) -> Result<String, String> {
            Ok("{\"ok\":true}".into())
        }
    }

    /// One process's store refusing an outcome for longer than a lease (a
    /// full disk) still gets it once it takes writes again: the worker had
    /// given up after a lease and left the job `running` until a restart.
    #[test]
    fn an_outcome_outlasts_a_store_outage_longer_than_a_lease() {
        let dir = std::env::temp_dir().join(format!("headneck-full-test-{}", uuid::Uuid::new_v4()));
        let store = Arc::new(Faulty::new(&dir, false, 6));
        let pool = Pool::start(
            store.clone(),
            Arc::new(Quick),
            one_worker(Duration::from_millis(300)),
        )
        .unwrap();
        let job = pool.submit("test", "{}").unwrap();
        let t0 = Instant::now();
        while store.get(&job.id).unwrap().status != Status::Succeeded {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "the outcome was never recorded: {:?}",
                store.get(&job.id).unwrap().status
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        pool.shutdown();
        assert_eq!(
            store.get(&job.id).unwrap().result.as_deref(),
            Some("{\"ok\":true}")
        );
        assert!(
            store
                .calls
                .lock()
                .unwrap()
                .iter()
                .filter(|c| **c == "finish")
                .count()
                == 7,
            "retried through the outage: six refusals, then the outcome"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
