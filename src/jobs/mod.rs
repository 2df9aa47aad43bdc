//! Durable background jobs: a store behind a small trait (SQLite by
//! default, in the data directory, WAL; PostgreSQL when replicas share
//! the queue), a bounded worker pool on its own
//! threads (off the async runtime), cancellation flags checked by the
//! running computation, crash recovery on start and retention of finished
//! jobs.

use std::time::Duration;

mod pg_tls;
mod postgres;
mod sqlite;
mod worker;

pub use postgres::PgStore;
pub use sqlite::SqliteStore;
pub use worker::{Executor, Pool, PoolConfig};

use serde::Serialize;

/// Job states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Waiting for a worker.
    Queued,
    /// Being computed.
    Running,
    /// Finished with a result.
    Succeeded,
    /// Finished with an error.
    Failed,
    /// Cancelled by a client.
    Cancelled,
}

impl Status {
    /// API name.
    pub fn name(self) -> &'static str {
        match self {
            Status::Queued => "queued",
            Status::Running => "running",
            Status::Succeeded => "succeeded",
            Status::Failed => "failed",
            Status::Cancelled => "cancelled",
        }
    }

    /// Parse an API name.
    pub fn from_name(s: &str) -> Option<Status> {
        [
            Status::Queued,
            Status::Running,
            Status::Succeeded,
            Status::Failed,
            Status::Cancelled,
        ]
        .into_iter()
        .find(|x| x.name() == s)
    }

    /// Whether the job has ended.
    pub fn is_final(self) -> bool {
        matches!(self, Status::Succeeded | Status::Failed | Status::Cancelled)
    }
}

/// A stored job.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Random UUID.
    pub id: String,
    /// Kind, e.g. `fit`.
    pub kind: String,
    /// State.
    pub status: Status,
    /// Progress, 0–1.
    pub progress: f64,
    /// The request, JSON.
    pub request: String,
    /// The result, JSON, when succeeded.
    pub result: Option<String>,
    /// The error message, when failed.
    pub error: Option<String>,
    /// Creation time, Unix ms.
    pub created_at: i64,
    /// Start of the last attempt, Unix ms.
    pub started_at: Option<i64>,
    /// End time, Unix ms.
    pub finished_at: Option<i64>,
    /// Attempts started (re-queued after a crash: +1 each).
    pub attempts: u32,
}

/// Errors of the job layer.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// No such job.
    #[error("no job with id {0}")]
    NotFound(String),
    /// The job has already ended.
    #[error("the job has already ended ({0})")]
    Finished(&'static str),
    /// The store failed.
    #[error("job store: {0}")]
    Store(String),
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

/// A job's columns, in the order both stores read them by index.
const COLUMNS: &str = "id, kind, status, progress, request, result, error, created_at, started_at, finished_at, attempts";

/// [`COLUMNS`] with the request left out (`''`): a listing never shows it,
/// and a page of 1000 fits' requests could be gigabytes.
const LIST_COLUMNS: &str = "id, kind, status, progress, '' AS request, result, error, created_at, started_at, finished_at, attempts";

/// Most attempts before a job left running by crashes is failed.
pub const MAX_ATTEMPTS: u32 = 3;

/// A claimed job: its id and the claim token it runs under.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Claim {
    /// The job.
    pub id: String,
    /// The claim.
    pub token: String,
}

/// Persistence of jobs, shared by every process that uses the same store.
///
/// A process claims a job under a claim token of its own (its name plus a
/// counter, unique per claim) with a lease; it keeps the lease alive with
/// [`JobStore::heartbeat`] while it computes, and every later write of that
/// run (finish, release) is fenced by the token, so a run that lost its
/// claim can never overwrite the run that took over. A store
/// shared by several processes (PostgreSQL) gives a job whose lease ran out
/// to the next claimant; the embedded SQLite store belongs to one process
/// and re-queues its running jobs at start ([`JobStore::recover`]).
pub trait JobStore: Send + Sync {
    /// Store a new queued job, however many are queued.
    fn create(&self, kind: &str, request: &str) -> Result<Job, JobError> {
        self.create_within(kind, request, usize::MAX)
            .map_err(|e| match e {
                SubmitError::Store(e) => e,
                SubmitError::Full(n) => JobError::Store(format!("unbounded, yet full at {n}")),
            })
    }
    /// Store a new queued job unless `max_queued` jobs are queued
    /// ([`SubmitError::Full`]), the count and the creation one step: of
    /// submissions at the same moment, from any process sharing the
    /// store, only those that fit are created.
    fn create_within(
        &self,
        kind: &str,
        request: &str,
        max_queued: usize,
    ) -> Result<Job, SubmitError>;
    /// One job.
    fn get(&self, id: &str) -> Result<Job, JobError>;
    /// Jobs, newest first, optionally of one status, with paging; their
    /// `request` left empty (a listing never shows it).
    fn list(
        &self,
        status: Option<Status>,
        limit: usize,
        offset: usize,
    ) -> Result<(Vec<Job>, usize), JobError>;
    /// Number of queued jobs.
    fn queued(&self) -> Result<usize, JobError>;
    /// Take the oldest queued job under claim `token`: mark it running,
    /// count the attempt, lease it for `lease`. Exactly one claimant gets
    /// each job.
    fn claim(&self, token: &str, lease: Duration) -> Result<Option<Job>, JobError>;
    /// Renew the leases of `claims`; returns the tokens no longer held (the
    /// job was cancelled, or taken over after its lease lapsed): their
    /// computations should stop.
    fn heartbeat(&self, claims: &[Claim], lease: Duration) -> Result<Vec<String>, JobError>;
    /// Record progress of a running job.
    fn progress(&self, id: &str, progress: f64) -> Result<(), JobError>;
    /// Finish job `id` run under claim `token` (no effect if it was
    /// cancelled meanwhile or the claim was lost).
    fn finish(
        &self,
        id: &str,
        token: &str,
        outcome: Result<String, String>,
    ) -> Result<(), JobError>;
    /// Cancel a queued or running job.
    fn cancel(&self, id: &str) -> Result<Job, JobError>;
    /// Jobs left running by a crash go back to the queue, or fail after
    /// [`MAX_ATTEMPTS`]; returns (requeued, failed). SQLite: every running
    /// job, at start. A shared store: those whose lease has run out.
    fn recover(&self) -> Result<(usize, usize), JobError>;
    /// A process that stops computing `claims` without an outcome hands
    /// them back to the queue, the attempt not counted (default: nothing;
    /// [`JobStore::recover`] re-queues them at the next start).
    fn release(&self, _claims: &[Claim]) -> Result<(), JobError> {
        Ok(())
    }
    /// Delete finished jobs that ended more than `retention` ago (by the
    /// store's clock), with their files; their ids.
    fn purge(&self, retention: Duration) -> Result<Vec<String>, JobError>;
    /// Keep a result file of job `id` (replacing one of the same name).
    fn put_file(&self, id: &str, name: &str, bytes: &[u8]) -> Result<(), JobError>;
    /// A result file of job `id`, if it has one of that name, to be read in
    /// pieces.
    fn file(&self, id: &str, name: &str) -> Result<Option<StoredFile>, JobError>;
    /// Whether the store answers.
    fn ping(&self) -> bool;
    /// Whether other processes share this store (and so may take over a
    /// job whose lease lapses). Default: no.
    fn shared(&self) -> bool {
        false
    }
    /// Call `wake` whenever another process queues a job (default: never;
    /// idle workers poll the store).
    fn watch(&self, _wake: std::sync::Arc<dyn Fn() + Send + Sync>) {}
}

/// A stored result file, read in pieces rather than whole: a 20M-cell
/// plane sweep's `contact.npy` is 320 MB, and each download would hold it.
pub struct StoredFile {
    /// Its size, bytes.
    pub len: u64,
    /// Its bytes from the first; reads may block (call off the async
    /// runtime). A read fails if the file goes (its job purged) before
    /// `len` bytes were read from a store that cannot keep it open.
    pub reader: Box<dyn std::io::Read + Send>,
}

impl StoredFile {
    /// All of it (tests and small files).
    pub fn into_bytes(self) -> std::io::Result<Vec<u8>> {
        let mut out = Vec::with_capacity(self.len.min(1 << 20) as usize);
        std::io::Read::read_to_end(&mut std::io::Read::take(self.reader, self.len), &mut out)?;
        if (out.len() as u64) < self.len {
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                format!("the file ended after {} of {} bytes", out.len(), self.len),
            ));
        }
        Ok(out)
    }
}

impl std::fmt::Debug for StoredFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StoredFile")
            .field("len", &self.len)
            .finish_non_exhaustive()
    }
}

/// Now, Unix ms.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

/// Unix ms as RFC 3339 (UTC, milliseconds).
pub fn rfc3339(ms: i64) -> String {
    let t = std::time::UNIX_EPOCH + std::time::Duration::from_millis(ms.max(0) as u64);
    humantime::format_rfc3339_millis(t).to_string()
}
