//! The worker pool: its own threads (never the async runtime), a bounded
//! queue, cancellation flags, periodic retention.

use std::{
    collections::HashMap,
    sync::{
        Arc, Condvar, Mutex,
        atomic::{AtomicBool, AtomicUsize, Ordering},
    },
    time::{Duration, Instant},
};

use super::{Job, JobError, JobStore, now_ms};

/// Runs jobs of the kinds the service knows.
pub trait Executor: Send + Sync + 'static {
    /// Compute `job`. Call `progress(fraction)` now and then; when it
    /// returns `false` the job was cancelled: stop and return `Err`.
    /// `Ok` holds the result as JSON, `Err` a message for the client.
    fn run(&self, job: &Job, progress: &mut dyn FnMut(f64) -> bool) -> Result<String, String>;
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

/// Why a submission was refused.
#[derive(Debug, thiserror::Error)]
pub enum SubmitError {
    /// The queue holds `max_queued` jobs.
    #[error("the job queue is full ({0} queued)")]
    Full(usize),
    /// The store failed.
    #[error(transparent)]
    Store(#[from] JobError),
}

/// A running pool.
pub struct Pool {
    store: Arc<dyn JobStore>,
    /// This process's name in the store's leases: host, pid, random suffix.
    owner: String,
    config: PoolConfig,
    flags: Mutex<HashMap<String, Arc<AtomicBool>>>,
    wake: (Mutex<u64>, Condvar),
    stopping: AtomicBool,
    running: AtomicUsize,
    threads: Mutex<Vec<std::thread::JoinHandle<()>>>,
    /// The jobs' own rayon threads: a fit's parallel generations never
    /// queue synchronous requests (sweeps, studies) behind them in the
    /// global rayon pool, where a request would wait for a generation to end.
    compute: rayon::ThreadPool,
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
            store,
            config: config.clone(),
            flags: Mutex::new(HashMap::new()),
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

    /// Queue a job, unless the queue is full.
    pub fn submit(&self, kind: &str, request: &str) -> Result<Job, SubmitError> {
        let queued = self.store.queued()?;
        if queued >= self.config.max_queued {
            return Err(SubmitError::Full(queued));
        }
        let job = self.store.create(kind, request)?;
        metrics::counter!("headneck_jobs_submitted_total", "kind" => kind.to_string()).increment(1);
        self.notify();
        Ok(job)
    }

    /// Cancel a queued job at once, or a running one (its computation
    /// sees the flag at its next progress report).
    pub fn cancel(&self, id: &str) -> Result<Job, JobError> {
        let job = self.store.cancel(id)?;
        if let Ok(flags) = self.flags.lock()
            && let Some(f) = flags.get(id)
        {
            f.store(true, Ordering::Relaxed);
        }
        Ok(job)
    }

    /// Stop taking jobs; running computations are told to stop and stay
    /// `running` in the store, so the next start re-queues them.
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

    /// Renew the leases of the jobs running here; stop those cancelled
    /// through another process (or lost with their lease).
    fn heartbeat(&self) {
        let every = self.config.heartbeat_every();
        while !self.stopping.load(Ordering::Relaxed) {
            std::thread::sleep(every);
            let ids: Vec<String> = self
                .flags
                .lock()
                .map(|f| f.keys().cloned().collect())
                .unwrap_or_default();
            if ids.is_empty() {
                continue;
            }
            match self.store.heartbeat(&self.owner, &ids, self.config.lease) {
                Ok(gone) => {
                    if let Ok(flags) = self.flags.lock() {
                        for id in gone {
                            if let Some(f) = flags.get(&id) {
                                f.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                }
                Err(e) => tracing::warn!(error = %e, "cannot renew job leases"),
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
                let cutoff = now_ms() - self.config.retention.as_millis() as i64;
                if let Ok(ids) = self.store.purge(cutoff)
                    && !ids.is_empty()
                {
                    tracing::info!(deleted = ids.len(), "purged finished jobs past retention");
                }
            }
            let job = match self.store.claim(&self.owner, self.config.lease) {
                Ok(Some(job)) => job,
                Ok(None) => {
                    let guard = self.wake.0.lock();
                    if let Ok(g) = guard {
                        let _ = self
                            .wake
                            .1
                            .wait_timeout(g, every.min(Duration::from_millis(500)));
                    }
                    continue;
                }
                Err(e) => {
                    tracing::error!(error = %e, "job store unavailable");
                    std::thread::sleep(Duration::from_secs(1));
                    continue;
                }
            };
            self.run_one(executor, job);
        }
    }

    fn run_one(&self, executor: &dyn Executor, job: Job) {
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut f) = self.flags.lock() {
            f.insert(job.id.clone(), flag.clone());
        }
        self.running.fetch_add(1, Ordering::Relaxed);
        metrics::gauge!("headneck_jobs_running").increment(1.0);
        let started = Instant::now();
        let mut last = Instant::now();
        let store = &self.store;
        let id = job.id.clone();
        let mut progress = |p: f64| {
            if last.elapsed() > Duration::from_millis(200) {
                last = Instant::now();
                let _ = store.progress(&id, p.clamp(0.0, 1.0));
            }
            !flag.load(Ordering::Relaxed) && !self.stopping.load(Ordering::Relaxed)
        };
        let outcome = self.compute.install(|| executor.run(&job, &mut progress));
        let stopped = self.stopping.load(Ordering::Relaxed) && !flag.load(Ordering::Relaxed);
        if stopped {
            if let Err(e) = store.release(&self.owner, std::slice::from_ref(&job.id)) {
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
            if let Err(e) = store.finish(&job.id, &self.owner, outcome) {
                tracing::error!(error = %e, job = %job.id, "cannot record a job's outcome");
            }
        }
        self.running.fetch_sub(1, Ordering::Relaxed);
        metrics::gauge!("headneck_jobs_running").decrement(1.0);
        if let Ok(mut f) = self.flags.lock() {
            f.remove(&job.id);
        }
    }
}

/// The host's name, for lease owners (`HOSTNAME`, else `/etc/hostname`).
fn hostname() -> String {
    std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "host".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// Reports the names of the threads its parallel loop ran on.
    struct ThreadNames;

    impl Executor for ThreadNames {
        fn run(&self, _: &Job, _: &mut dyn FnMut(f64) -> bool) -> Result<String, String> {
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
            PoolConfig {
                workers: 1,
                max_queued: 10,
                retention: Duration::from_secs(3600),
                lease: Duration::from_secs(30),
            },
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
