//! The PostgreSQL job store, shared by every replica of the service.
//!
//! - **Claiming**: `UPDATE … WHERE id = (SELECT … FOR UPDATE SKIP LOCKED)`,
//!   so concurrent replicas never take the same job.
//! - **Leases**: a claimed job carries its claim token (`owner`: the
//!   replica's `host:pid:suffix` and a claim counter) and a `lease_until`,
//!   renewed by that replica's heartbeat; finish and release are fenced by
//!   the token; a job whose lease
//!   ran out (its replica died) goes back to the queue at the next claim,
//!   or fails after [`MAX_ATTEMPTS`].
//! - **Cancellation** is a status change any replica can make; the running
//!   replica's heartbeat sees it and stops the computation.
//! - **New work**: `NOTIFY headneck_jobs` on every submission wakes idle
//!   workers of all replicas (`LISTEN`); they also poll.
//! - **Result files** live in the database (`headneck_job_files`), so any
//!   replica serves them.
//! - **Migrations** run at start under an advisory lock, each once
//!   (`headneck_migrations`), so replicas may start together.
//!
//! Every time in the table is the database server's clock (Unix ms), so
//! replicas' clocks need not agree. TLS as libpq's `sslmode` and
//! `sslrootcert` in the URL say ([`super::pg_tls`]).

use std::{
    sync::Arc,
    time::{Duration, Instant},
};

use postgres::{Row, fallible_iterator::FallibleIterator};
use r2d2_postgres::PostgresConnectionManager;

use super::{
    COLUMNS, Claim, Job, JobError, JobStore, LIST_COLUMNS, MAX_ATTEMPTS, Status, StoredFile,
    SubmitError,
    pg_tls::{self, PgTls},
};

type Manager = PostgresConnectionManager<PgTls>;

/// The database server's clock, Unix ms.
const NOW: &str = "(EXTRACT(EPOCH FROM clock_timestamp()) * 1000)::BIGINT";

/// Key of the advisory lock that serialises migrations across replicas.
const MIGRATION_LOCK: i64 = 0x6865_6164_6e65_636b; // "headneck"

/// Key of the advisory lock under which a job is counted into the queue
/// ([`JobStore::create_within`]).
const QUEUE_LOCK: i64 = 0x6865_6164_6e65_6371; // "headnecq"

/// The jobs waiting for a worker.
const QUEUED: &str = "SELECT COUNT(*) FROM headneck_jobs WHERE status = 'queued'";

/// A transaction that holds the advisory lock `key` until it ends: those
/// that take it (every replica's) run one at a time, and under READ
/// COMMITTED, whatever the server's default, each statement after the
/// lock sees what the one before committed.
fn taking_turns(c: &mut postgres::Client, key: i64) -> Result<postgres::Transaction<'_>, JobError> {
    let mut tx = c
        .build_transaction()
        .isolation_level(postgres::IsolationLevel::ReadCommitted)
        .start()
        .map_err(db)?;
    tx.execute("SELECT pg_advisory_xact_lock($1)", &[&key])
        .map_err(db)?;
    Ok(tx)
}

/// Schema versions, applied in order, each once.
const MIGRATIONS: &[(i32, &str)] = &[
    (
        1,
        "CREATE TABLE headneck_jobs (
        seq BIGSERIAL UNIQUE,
        id TEXT PRIMARY KEY,
        kind TEXT NOT NULL,
        status TEXT NOT NULL,
        progress DOUBLE PRECISION NOT NULL DEFAULT 0,
        request TEXT NOT NULL,
        result TEXT,
        error TEXT,
        created_at BIGINT NOT NULL,
        started_at BIGINT,
        finished_at BIGINT,
        attempts INTEGER NOT NULL DEFAULT 0,
        owner TEXT,
        lease_until BIGINT
    );
    CREATE INDEX headneck_jobs_status_seq ON headneck_jobs (status, seq);
    CREATE TABLE headneck_job_files (
        job_id TEXT NOT NULL REFERENCES headneck_jobs (id) ON DELETE CASCADE,
        name TEXT NOT NULL,
        data BYTEA NOT NULL,
        PRIMARY KEY (job_id, name)
    );",
    ),
    // Result files are read a slice at a time: kept uncompressed
    // out of line, a slice reads only its own pages (compressed, each
    // slice would decompress everything before it). Applies to files
    // stored from then on; older ones read as before, only slower.
    (
        2,
        "ALTER TABLE headneck_job_files ALTER COLUMN data SET STORAGE EXTERNAL;",
    ),
];

/// Bytes read from the database per query when a result file is
/// streamed (and at most what a read asks for).
const FILE_SLICE: u64 = 1 << 20;

/// Jobs in a PostgreSQL database, through a small connection pool. Call
/// it from blocking threads only: the `postgres` client blocks on its own
/// runtime (it is dropped off any async runtime, see `OffThread`).
pub struct PgStore {
    pool: OffThread<r2d2::Pool<Manager>>,
    config: postgres::Config,
    tls: PgTls,
}

/// Drops its value on a thread of its own: a `postgres` client closing
/// (and its runtime ending) panics on an async runtime's thread, where the
/// service's last reference to the store may go.
struct OffThread<T: Send + 'static>(Option<T>);

impl<T: Send + 'static> std::ops::Deref for OffThread<T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.0.as_ref().expect("present until dropped")
    }
}

impl<T: Send + 'static> Drop for OffThread<T> {
    fn drop(&mut self) {
        if let Some(v) = self.0.take() {
            let _ = std::thread::spawn(move || drop(v)).join();
        }
    }
}

/// A result file read from the database a slice per query (one pooled
/// connection per slice, so a slow download holds none between reads).
struct FileSlices {
    pool: OffThread<r2d2::Pool<Manager>>,
    id: String,
    name: String,
    /// Bytes read so far.
    at: u64,
    len: u64,
}

impl std::io::Read for FileSlices {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let want = (buf.len() as u64).min(self.len - self.at).min(FILE_SLICE);
        if want == 0 {
            return Ok(0);
        }
        // `substring` counts from 1; bytea values are under 1 GB, so
        // both fit an i32.
        let from = (self.at + 1) as i32;
        let count = want as i32;
        let row = self
            .pool
            .get()
            .map_err(std::io::Error::other)?
            .query_opt(
                "SELECT substring(data FROM $3 FOR $4) FROM headneck_job_files
                 WHERE job_id = $1 AND name = $2",
                &[&self.id, &self.name, &from, &count],
            )
            .map_err(std::io::Error::other)?
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!(
                        "{} of job {} was deleted while being read",
                        self.name, self.id
                    ),
                )
            })?;
        let slice: &[u8] = row.try_get(0).map_err(std::io::Error::other)?;
        if slice.is_empty() || slice.len() as u64 > want {
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                format!("{} of job {} changed while being read", self.name, self.id),
            ));
        }
        buf[..slice.len()].copy_from_slice(slice);
        self.at += slice.len() as u64;
        Ok(slice.len())
    }
}

/// First pause between connection attempts at start; it doubles up to
/// [`RETRY_MAX`].
const RETRY_FIRST: Duration = Duration::from_millis(250);
const RETRY_MAX: Duration = Duration::from_secs(5);

/// How long a wait watches one connection attempt before counting it as
/// unanswered: the connect timeout covers each address's TCP connect only,
/// not a name lookup or a peer that accepts and then says nothing (a proxy
/// waiting for its database). The attempt is not abandoned: the next
/// round watches it again rather than start another beside it, so one
/// thread at most works on it, and it goes on to a second address.
const ATTEMPT_MAX: Duration = Duration::from_secs(5);

/// How often a wait checks whether to stop.
const STOP_POLL: Duration = Duration::from_millis(50);

/// Whether a failed connection may succeed if tried again: the server is
/// not reachable (an I/O error: refused, unreachable, a host name not
/// resolving yet, reset), or closed the connection during start-up (a
/// proxy accepting before its database is up), or answered SQLSTATE
/// 08000, 08001 or 08006 (connection exception, failure, unable to
/// connect), or class 53 (too many connections) or 57 (`57P03`, the
/// database system is starting up). Anything else (a wrong password, an
/// unknown role or database, pgbouncer's `08P01` for those, a TLS
/// refusal such as a certificate that does not check out, though it
/// arrives as an I/O error) fails at once.
fn transient(e: &postgres::Error) -> bool {
    match e.as_db_error() {
        Some(d) => {
            let code = d.code().code();
            matches!(code, "08000" | "08001" | "08006")
                || matches!(code.get(..2), Some("53" | "57"))
        }
        None => {
            e.is_closed()
                || std::error::Error::source(e)
                    .is_some_and(|s| s.is::<std::io::Error>() && !pg_tls::is_tls_refusal(s))
        }
    }
}

/// `e` and its causes (a connection error's own text is only "error
/// connecting to server").
fn with_causes(e: &postgres::Error) -> String {
    let mut text = e.to_string();
    let mut cause = std::error::Error::source(e);
    while let Some(c) = cause {
        text = format!("{text}: {c}");
        cause = c.source();
    }
    text
}

/// How watching a connection attempt ended.
enum Attempt {
    Connected,
    Failed(postgres::Error),
    /// No answer within [`ATTEMPT_MAX`]: still going, watched again next.
    Silent,
    Stopped,
}

/// The answer of a connection attempt running on its own thread.
type Pending = std::sync::mpsc::Receiver<Result<(), postgres::Error>>;

/// Watch the connection attempt in `pending`, or start one there (on a
/// thread of its own), for at most [`ATTEMPT_MAX`], checking `stop()`
/// every [`STOP_POLL`]. `pending` is left holding an attempt still going.
fn attempt(
    config: &postgres::Config,
    tls: &PgTls,
    pending: &mut Option<Pending>,
    stop: &dyn Fn() -> bool,
) -> Result<Attempt, JobError> {
    let rx = match pending.take() {
        Some(rx) => rx,
        None => {
            let (tx, rx) = std::sync::mpsc::channel();
            let (config, tls) = (config.clone(), tls.clone());
            std::thread::Builder::new()
                .name("headneck-db-wait".into())
                .spawn(move || {
                    let _ = tx.send(config.connect(tls).map(drop));
                })
                .map_err(|e| JobError::Store(format!("cannot start a thread: {e}")))?;
            rx
        }
    };
    let until = Instant::now() + ATTEMPT_MAX;
    loop {
        match rx.recv_timeout(STOP_POLL) {
            Ok(Ok(())) => return Ok(Attempt::Connected),
            Ok(Err(e)) => return Ok(Attempt::Failed(e)),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(JobError::Store("the connection attempt panicked".into()));
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        if stop() {
            return Ok(Attempt::Stopped);
        }
        if Instant::now() >= until {
            *pending = Some(rx);
            return Ok(Attempt::Silent);
        }
    }
}

/// Connect once to check the database answers, retrying transient
/// failures until `wait` has passed (the last round starts at its end, so
/// the whole may take `wait` + [`ATTEMPT_MAX`]), each logged.
fn wait_for(
    config: &postgres::Config,
    tls: &PgTls,
    wait: Duration,
    stop: &dyn Fn() -> bool,
) -> Result<(), JobError> {
    let stopped = || JobError::Store("stopped while waiting for the job database".into());
    let start = Instant::now();
    let mut pause = RETRY_FIRST;
    let mut attempt_no = 0u32;
    let mut pending = None;
    loop {
        attempt_no += 1;
        let why = match attempt(config, tls, &mut pending, stop)? {
            Attempt::Connected => return Ok(()),
            Attempt::Stopped => return Err(stopped()),
            Attempt::Failed(e) if !transient(&e) => {
                return Err(JobError::Store(format!(
                    "connecting to the job database failed (not retried): {}",
                    with_causes(&e)
                )));
            }
            Attempt::Failed(e) => with_causes(&e),
            Attempt::Silent => format!("no answer within {} s", ATTEMPT_MAX.as_secs()),
        };
        let waited = start.elapsed();
        if waited >= wait {
            let within = if wait.is_zero() {
                String::new()
            } else {
                format!(
                    " (attempt {attempt_no}, {:.1} s of --database-wait-s {} s)",
                    waited.as_secs_f64(),
                    wait.as_secs()
                )
            };
            return Err(JobError::Store(format!(
                "cannot reach the job database{within}: {why}"
            )));
        }
        let pause_now = pause.min(wait - waited);
        tracing::warn!(
            attempt = attempt_no,
            retry_in_ms = pause_now.as_millis() as u64,
            error = %why,
            "the job database does not answer yet; retrying (--database-wait-s {})",
            wait.as_secs()
        );
        let until = Instant::now() + pause_now;
        loop {
            if stop() {
                return Err(stopped());
            }
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            std::thread::sleep(left.min(STOP_POLL));
        }
        pause = (pause * 2).min(RETRY_MAX);
    }
}

fn db(e: impl std::fmt::Display) -> JobError {
    JobError::Store(e.to_string())
}

fn job(r: &Row) -> Result<Job, JobError> {
    let status: String = r.try_get(2).map_err(db)?;
    let attempts: i32 = r.try_get(10).map_err(db)?;
    Ok(Job {
        id: r.try_get(0).map_err(db)?,
        kind: r.try_get(1).map_err(db)?,
        status: Status::from_name(&status).unwrap_or(Status::Failed),
        progress: r.try_get(3).map_err(db)?,
        request: r.try_get(4).map_err(db)?,
        result: r.try_get(5).map_err(db)?,
        error: r.try_get(6).map_err(db)?,
        created_at: r.try_get(7).map_err(db)?,
        started_at: r.try_get(8).map_err(db)?,
        finished_at: r.try_get(9).map_err(db)?,
        attempts: attempts.max(0) as u32,
    })
}

fn millis(d: Duration) -> i64 {
    d.as_millis().min(i64::MAX as u128) as i64
}

impl PgStore {
    /// Connect to `url` (`postgres://user:password@host:port/database`) and
    /// bring the schema up to date.
    pub fn connect(url: &str) -> Result<PgStore, JobError> {
        Self::connect_waiting(url, Duration::ZERO, &|| false)
    }

    /// [`PgStore::connect`], retrying for up to `wait` while the database
    /// cannot be reached yet (see `transient`: refused, silent, a name that
    /// does not resolve, a server starting up or out of connections), as
    /// when the service and its database start together; other refusals
    /// (a wrong password, no such role or database) fail at once.
    /// `stop()` true, checked every 50 ms, gives up.
    pub fn connect_waiting(
        url: &str,
        wait: Duration,
        stop: &dyn Fn() -> bool,
    ) -> Result<PgStore, JobError> {
        let settings =
            pg_tls::settings(url).map_err(|e| JobError::Store(format!("--database-url: {e}")))?;
        let tls =
            PgTls::new(&settings).map_err(|e| JobError::Store(format!("--database-url: {e}")))?;
        let mut config: postgres::Config = settings
            .url
            .parse()
            .map_err(|e| JobError::Store(format!("--database-url is not a PostgreSQL URL: {e}")))?;
        // Addresses without host names (`hostaddr` only): their IPs are
        // the names TLS checks (the crate will not start TLS without a
        // name).
        if config.get_hosts().is_empty() {
            for ip in config.get_hostaddrs().to_vec() {
                config.host(&ip.to_string());
            }
        }
        // Named in the server's pg_stat_activity, unless the URL names it.
        if config.get_application_name().is_none() {
            config.application_name("headneck");
        }
        // A silent network partition must fail calls within seconds, not
        // after TCP's retransmissions (~15 min): the heartbeat then stops
        // jobs whose lease it cannot renew.
        config
            .connect_timeout(Duration::from_secs(5))
            .tcp_user_timeout(Duration::from_secs(10))
            .keepalives(true)
            .keepalives_idle(Duration::from_secs(10))
            .keepalives_interval(Duration::from_secs(5))
            .keepalives_retries(2);
        let options = format!(
            "{} -c statement_timeout=10000 -c lock_timeout=10000",
            config.get_options().unwrap_or("")
        );
        config.options(options.trim());
        wait_for(&config, &tls, wait, stop)?;
        let pool = r2d2::Pool::builder()
            .max_size(24)
            .min_idle(Some(1))
            .connection_timeout(Duration::from_secs(5))
            .error_handler(Box::new(r2d2::LoggingErrorHandler))
            .build(PostgresConnectionManager::new(config.clone(), tls.clone()))
            .map_err(|e| JobError::Store(format!("cannot reach the job database: {e}")))?;
        let store = PgStore {
            pool: OffThread(Some(pool)),
            config,
            tls,
        };
        store.migrate()?;
        Ok(store)
    }

    fn conn(&self) -> Result<r2d2::PooledConnection<Manager>, JobError> {
        self.pool
            .get()
            .map_err(|e| JobError::Store(format!("no connection to the job database: {e}")))
    }

    /// Apply the migrations not applied yet, one replica at a time.
    fn migrate(&self) -> Result<(), JobError> {
        let mut c = self.conn()?;
        let mut tx = taking_turns(&mut c, MIGRATION_LOCK)?;
        tx.batch_execute(
            "CREATE TABLE IF NOT EXISTS headneck_migrations (
                version INTEGER PRIMARY KEY,
                applied_at BIGINT NOT NULL
            )",
        )
        .map_err(db)?;
        let done: Vec<i32> = tx
            .query("SELECT version FROM headneck_migrations", &[])
            .map_err(db)?
            .iter()
            .map(|r| r.try_get(0))
            .collect::<Result<_, _>>()
            .map_err(db)?;
        for (version, sql) in MIGRATIONS {
            if done.contains(version) {
                continue;
            }
            tx.batch_execute(sql).map_err(db)?;
            tx.execute(
                &format!(
                    "INSERT INTO headneck_migrations (version, applied_at) VALUES ($1, {NOW})"
                ),
                &[version],
            )
            .map_err(db)?;
            tracing::info!(version, "applied job-store migration");
        }
        tx.commit().map_err(db)
    }

    /// Running jobs whose lease has run out: back to the queue, or failed
    /// after [`MAX_ATTEMPTS`].
    fn expire(&self, c: &mut postgres::Client) -> Result<(usize, usize), JobError> {
        let failed = c
            .execute(
                &format!(
                    "UPDATE headneck_jobs SET status = 'failed', finished_at = {NOW}, owner = NULL,
                        error = 'abandoned: the service stopped while running it ' || attempts || ' times'
                     WHERE status = 'running' AND lease_until < {NOW} AND attempts >= $1"
                ),
                &[&(MAX_ATTEMPTS as i32)],
            )
            .map_err(db)?;
        let requeued = c
            .execute(
                &format!(
                    "UPDATE headneck_jobs SET status = 'queued', progress = 0, owner = NULL, lease_until = NULL
                     WHERE status = 'running' AND lease_until < {NOW}"
                ),
                &[],
            )
            .map_err(db)?;
        Ok((requeued as usize, failed as usize))
    }
}

impl JobStore for PgStore {
    fn create_within(
        &self,
        kind: &str,
        request: &str,
        max_queued: usize,
    ) -> Result<Job, SubmitError> {
        let id = uuid::Uuid::new_v4().to_string();
        let max = i64::try_from(max_queued).unwrap_or(i64::MAX);
        let mut c = self.conn()?;
        // Submissions take turns (every replica's): the count sees every
        // job the one before created, where two counting at once would
        // both see room for one.
        let mut tx = taking_turns(&mut c, QUEUE_LOCK)?;
        let queued: i64 = tx
            .query_one(QUEUED, &[])
            .and_then(|r| r.try_get(0))
            .map_err(db)?;
        if queued >= max {
            return Err(SubmitError::Full(queued as usize));
        }
        let row = tx
            .query_one(
                &format!(
                    "INSERT INTO headneck_jobs (id, kind, status, request, created_at)
                     VALUES ($1, $2, 'queued', $3, {NOW}) RETURNING {COLUMNS}"
                ),
                &[&id, &kind, &request],
            )
            .map_err(db)?;
        // Wakes idle workers of every replica (delivered at the commit).
        tx.batch_execute("NOTIFY headneck_jobs").map_err(db)?;
        tx.commit().map_err(db)?;
        Ok(job(&row)?)
    }

    fn get(&self, id: &str) -> Result<Job, JobError> {
        self.conn()?
            .query_opt(
                &format!("SELECT {COLUMNS} FROM headneck_jobs WHERE id = $1"),
                &[&id],
            )
            .map_err(db)?
            .ok_or_else(|| JobError::NotFound(id.to_string()))
            .and_then(|r| job(&r))
    }

    fn list(
        &self,
        status: Option<Status>,
        limit: usize,
        offset: usize,
    ) -> Result<(Vec<Job>, usize), JobError> {
        let mut conn = self.conn()?;
        // One snapshot for the count and the page: a job created or
        // deleted between them would have made `total` disagree with it.
        let mut c = conn
            .build_transaction()
            .isolation_level(postgres::IsolationLevel::RepeatableRead)
            .read_only(true)
            .start()
            .map_err(db)?;
        let status = status.map(Status::name);
        let total: i64 = c
            .query_one(
                "SELECT COUNT(*) FROM headneck_jobs WHERE ($1::TEXT IS NULL OR status = $1)",
                &[&status],
            )
            .and_then(|r| r.try_get(0))
            .map_err(db)?;
        let (limit, offset) = (
            limit.min(i64::MAX as usize) as i64,
            offset.min(i64::MAX as usize) as i64,
        );
        let jobs = c
            .query(
                &format!(
                    "SELECT {LIST_COLUMNS} FROM headneck_jobs WHERE ($1::TEXT IS NULL OR status = $1)
                     ORDER BY seq DESC LIMIT $2 OFFSET $3"
                ),
                &[&status, &limit, &offset],
            )
            .map_err(db)?
            .iter()
            .map(job)
            .collect::<Result<Vec<_>, _>>()?;
        c.commit().map_err(db)?;
        Ok((jobs, total.max(0) as usize))
    }

    fn queued(&self) -> Result<usize, JobError> {
        let n: i64 = self
            .conn()?
            .query_one(QUEUED, &[])
            .and_then(|r| r.try_get(0))
            .map_err(db)?;
        Ok(n.max(0) as usize)
    }

    fn claim(&self, token: &str, lease: Duration) -> Result<Option<Job>, JobError> {
        let mut c = self.conn()?;
        let (requeued, failed) = self.expire(&mut c)?;
        if requeued + failed > 0 {
            tracing::warn!(
                requeued,
                failed,
                "took back jobs whose replica stopped renewing their lease"
            );
        }
        c.query_opt(
            &format!(
                "UPDATE headneck_jobs
                 SET status = 'running', owner = $1, lease_until = {NOW} + $2, started_at = {NOW},
                     attempts = attempts + 1, progress = 0
                 WHERE id = (SELECT id FROM headneck_jobs WHERE status = 'queued'
                             ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED)
                 RETURNING {COLUMNS}"
            ),
            &[&token, &millis(lease)],
        )
        .map_err(db)?
        .map(|r| job(&r))
        .transpose()
    }

    fn heartbeat(&self, claims: &[Claim], lease: Duration) -> Result<Vec<String>, JobError> {
        let ids: Vec<&str> = claims.iter().map(|c| c.id.as_str()).collect();
        let tokens: Vec<&str> = claims.iter().map(|c| c.token.as_str()).collect();
        let held: Vec<String> = self
            .conn()?
            .query(
                &format!(
                    "UPDATE headneck_jobs j SET lease_until = {NOW} + $3
                     FROM unnest($1::TEXT[], $2::TEXT[]) AS c (id, owner)
                     WHERE j.id = c.id AND j.owner = c.owner AND j.status = 'running'
                     RETURNING j.owner"
                ),
                &[&ids, &tokens, &millis(lease)],
            )
            .map_err(db)?
            .iter()
            .map(|r| r.try_get(0))
            .collect::<Result<_, _>>()
            .map_err(db)?;
        Ok(tokens
            .into_iter()
            .filter(|t| !held.iter().any(|h| h == t))
            .map(str::to_string)
            .collect())
    }

    fn progress(&self, id: &str, progress: f64) -> Result<(), JobError> {
        self.conn()?
            .execute(
                "UPDATE headneck_jobs SET progress = $2 WHERE id = $1 AND status = 'running'",
                &[&id, &progress],
            )
            .map_err(db)?;
        Ok(())
    }

    fn finish(
        &self,
        id: &str,
        token: &str,
        outcome: Result<String, String>,
    ) -> Result<(), JobError> {
        let mut c = self.conn()?;
        match outcome {
            Ok(result) => c.execute(
                &format!(
                    "UPDATE headneck_jobs SET status = 'succeeded', result = $3, progress = 1,
                        finished_at = {NOW}, lease_until = NULL
                     WHERE id = $1 AND owner = $2 AND status = 'running'"
                ),
                &[&id, &token, &result],
            ),
            Err(error) => c.execute(
                &format!(
                    "UPDATE headneck_jobs SET status = 'failed', error = $3, finished_at = {NOW},
                        lease_until = NULL
                     WHERE id = $1 AND owner = $2 AND status = 'running'"
                ),
                &[&id, &token, &error],
            ),
        }
        .map_err(db)?;
        Ok(())
    }

    fn cancel(&self, id: &str) -> Result<Job, JobError> {
        let mut c = self.conn()?;
        let row = c
            .query_opt(
                &format!(
                    "UPDATE headneck_jobs SET status = 'cancelled', finished_at = {NOW}, lease_until = NULL
                     WHERE id = $1 AND status IN ('queued', 'running') RETURNING {COLUMNS}"
                ),
                &[&id],
            )
            .map_err(db)?;
        match row {
            Some(r) => job(&r),
            None => {
                // One connection at a time: reuse this one.
                let status: String = c
                    .query_opt("SELECT status FROM headneck_jobs WHERE id = $1", &[&id])
                    .map_err(db)?
                    .ok_or_else(|| JobError::NotFound(id.to_string()))?
                    .try_get(0)
                    .map_err(db)?;
                Err(JobError::Finished(
                    Status::from_name(&status).unwrap_or(Status::Failed).name(),
                ))
            }
        }
    }

    fn recover(&self) -> Result<(usize, usize), JobError> {
        // Other replicas may be running jobs right now: only lapsed leases.
        self.expire(&mut *self.conn()?)
    }

    fn release(&self, claims: &[Claim]) -> Result<(), JobError> {
        let ids: Vec<&str> = claims.iter().map(|c| c.id.as_str()).collect();
        let tokens: Vec<&str> = claims.iter().map(|c| c.token.as_str()).collect();
        let mut c = self.conn()?;
        c.execute(
            "UPDATE headneck_jobs j SET status = 'queued', progress = 0, owner = NULL, lease_until = NULL,
                attempts = GREATEST(j.attempts - 1, 0)
             FROM unnest($1::TEXT[], $2::TEXT[]) AS c (id, owner)
             WHERE j.id = c.id AND j.owner = c.owner AND j.status = 'running'",
            &[&ids, &tokens],
        )
        .map_err(db)?;
        c.batch_execute("NOTIFY headneck_jobs").map_err(db)
    }

    fn purge(&self, retention: Duration) -> Result<Vec<String>, JobError> {
        self.conn()?
            .query(
                &format!(
                    "DELETE FROM headneck_jobs
                     WHERE status IN ('succeeded', 'failed', 'cancelled') AND finished_at < {NOW} - $1
                     RETURNING id"
                ),
                &[&millis(retention)],
            )
            .map_err(db)?
            .iter()
            .map(|r| r.try_get(0))
            .collect::<Result<_, _>>()
            .map_err(db)
    }

    fn put_file(&self, id: &str, name: &str, bytes: &[u8]) -> Result<(), JobError> {
        self.conn()?
            .execute(
                "INSERT INTO headneck_job_files (job_id, name, data) VALUES ($1, $2, $3)
                 ON CONFLICT (job_id, name) DO UPDATE SET data = EXCLUDED.data",
                &[&id, &name, &bytes],
            )
            .map_err(db)?;
        Ok(())
    }

    fn file(&self, id: &str, name: &str) -> Result<Option<StoredFile>, JobError> {
        let len: Option<i32> = self
            .conn()?
            .query_opt(
                "SELECT octet_length(data) FROM headneck_job_files WHERE job_id = $1 AND name = $2",
                &[&id, &name],
            )
            .map_err(db)?
            .map(|r| r.try_get(0).map_err(db))
            .transpose()?;
        Ok(len.map(|len| StoredFile {
            len: len.max(0) as u64,
            reader: Box::new(FileSlices {
                pool: OffThread(Some((*self.pool).clone())),
                id: id.to_string(),
                name: name.to_string(),
                at: 0,
                len: len.max(0) as u64,
            }),
        }))
    }

    fn ping(&self) -> bool {
        self.conn()
            .and_then(|mut c| c.batch_execute("SELECT 1").map_err(db))
            .is_ok()
    }

    fn shared(&self) -> bool {
        true
    }

    fn watch(&self, wake: Arc<dyn Fn() + Send + Sync>) {
        let (config, tls) = (self.config.clone(), self.tls.clone());
        let spawned = std::thread::Builder::new()
            .name("headneck-job-listen".into())
            .spawn(move || {
                loop {
                    match config.connect(tls.clone()) {
                        Ok(mut c) => {
                            if c.batch_execute("LISTEN headneck_jobs").is_ok() {
                                let mut n = c.notifications();
                                let mut it = n.blocking_iter();
                                while let Ok(Some(_)) = it.next() {
                                    wake();
                                }
                            }
                        }
                        Err(e) => tracing::warn!(error = %e, "cannot LISTEN for new jobs; polling"),
                    }
                    std::thread::sleep(Duration::from_secs(1));
                }
            });
        if let Err(e) = spawned {
            tracing::warn!(error = %e, "cannot start the LISTEN thread; idle workers poll");
        }
    }
}
