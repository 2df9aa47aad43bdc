//! The SQLite job store (bundled library; nothing to install).

use std::{
    path::{Path, PathBuf},
    sync::Mutex,
    time::Duration,
};

use rusqlite::{Connection, OptionalExtension, params};

use super::{
    COLUMNS, Claim, Job, JobError, JobStore, LIST_COLUMNS, MAX_ATTEMPTS, Status, StoredFile,
    SubmitError, now_ms,
};

/// Jobs in one SQLite file, WAL mode, for one process. One connection
/// behind a mutex: every operation is a short statement. Result files live
/// beside it in `results/<job id>/`.
///
/// The store is one process's: it holds an exclusive lock on
/// `jobs.lock` in the directory for as long as it is open, so a second
/// process opening the same directory is refused (it would take the first
/// one's running jobs for a crash's and re-queue them, and both would
/// compute them).
pub struct SqliteStore {
    conn: Mutex<Connection>,
    files: PathBuf,
    /// Held for the lock; released when the store is dropped (or the
    /// process ends, however it ends).
    _lock: std::fs::File,
}

/// Lock `dir/jobs.lock` for this process, or say who to blame.
fn lock(dir: &Path) -> Result<std::fs::File, JobError> {
    let path = dir.join("jobs.lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| JobError::Store(format!("cannot open {}: {e}", path.display())))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(JobError::Store(format!(
            "the data directory {} is in use by another headneck process (it holds {}); \
             give each process its own --data-dir, or share jobs between processes \
             through PostgreSQL (--database-url)",
            dir.display(),
            path.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) => Err(JobError::Store(format!(
            "cannot lock {}: {e}",
            path.display()
        ))),
    }
}

fn db(e: rusqlite::Error) -> JobError {
    JobError::Store(e.to_string())
}

fn row(r: &rusqlite::Row) -> rusqlite::Result<Job> {
    let status: String = r.get(2)?;
    Ok(Job {
        id: r.get(0)?,
        kind: r.get(1)?,
        status: Status::from_name(&status).unwrap_or(Status::Failed),
        progress: r.get(3)?,
        request: r.get(4)?,
        result: r.get(5)?,
        error: r.get(6)?,
        created_at: r.get(7)?,
        started_at: r.get(8)?,
        finished_at: r.get(9)?,
        attempts: r.get(10)?,
    })
}

impl SqliteStore {
    /// Open (creating) `dir/jobs.sqlite3`.
    pub fn open(dir: &Path) -> Result<SqliteStore, JobError> {
        std::fs::create_dir_all(dir).map_err(|e| JobError::Store(e.to_string()))?;
        let lock = lock(dir)?;
        let conn = Connection::open(dir.join("jobs.sqlite3")).map_err(db)?;
        conn.busy_timeout(std::time::Duration::from_secs(5))
            .map_err(db)?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(db)?;
        conn.pragma_update(None, "synchronous", "NORMAL")
            .map_err(db)?;
        conn.execute_batch(
            "CREATE TABLE IF NOT EXISTS jobs (
                id TEXT PRIMARY KEY,
                kind TEXT NOT NULL,
                status TEXT NOT NULL,
                progress REAL NOT NULL DEFAULT 0,
                request TEXT NOT NULL,
                result TEXT,
                error TEXT,
                created_at INTEGER NOT NULL,
                started_at INTEGER,
                finished_at INTEGER,
                attempts INTEGER NOT NULL DEFAULT 0,
                seq INTEGER NOT NULL
            );
            CREATE INDEX IF NOT EXISTS jobs_status_seq ON jobs(status, seq);",
        )
        .map_err(db)?;
        Ok(SqliteStore {
            conn: Mutex::new(conn),
            files: dir.join("results"),
            _lock: lock,
        })
    }

    fn with<T>(
        &self,
        f: impl FnOnce(&mut Connection) -> Result<T, JobError>,
    ) -> Result<T, JobError> {
        let mut c = self
            .conn
            .lock()
            .map_err(|_| JobError::Store("store lock poisoned".into()))?;
        f(&mut c)
    }
}

/// The jobs waiting for a worker.
const QUEUED: &str = "SELECT COUNT(*) FROM jobs WHERE status = 'queued'";

/// How many jobs wait for a worker.
fn queued(c: &mut Connection) -> Result<usize, JobError> {
    c.query_row(QUEUED, [], |r| r.get::<_, i64>(0))
        .map(|n| n.max(0) as usize)
        .map_err(db)
}

impl JobStore for SqliteStore {
    fn create_within(
        &self,
        kind: &str,
        request: &str,
        max_queued: usize,
    ) -> Result<Job, SubmitError> {
        let id = uuid::Uuid::new_v4().to_string();
        let now = now_ms();
        let max = i64::try_from(max_queued).unwrap_or(i64::MAX);
        // One statement, under the connection's lock and SQLite's write
        // lock: the count is the one the insert is judged by (and the one
        // a refusal reports, under the same lock).
        let full = self.with(|c| {
            let created = c
                .execute(
                    &format!(
                        "INSERT INTO jobs (id, kind, status, request, created_at, seq)
                         SELECT ?1, ?2, 'queued', ?3, ?4, COALESCE((SELECT MAX(seq) FROM jobs), 0) + 1
                         WHERE ({QUEUED}) < ?5"
                    ),
                    params![id, kind, request, now, max],
                )
                .map_err(db)?;
            if created == 1 {
                return Ok(None);
            }
            queued(c).map(Some)
        })?;
        if let Some(n) = full {
            return Err(SubmitError::Full(n));
        }
        Ok(self.get(&id)?)
    }

    fn get(&self, id: &str) -> Result<Job, JobError> {
        self.with(|c| {
            c.query_row(
                &format!("SELECT {COLUMNS} FROM jobs WHERE id = ?1"),
                [id],
                row,
            )
            .optional()
            .map_err(db)?
            .ok_or_else(|| JobError::NotFound(id.to_string()))
        })
    }

    fn list(
        &self,
        status: Option<Status>,
        limit: usize,
        offset: usize,
    ) -> Result<(Vec<Job>, usize), JobError> {
        self.with(|c| {
            let filter = status.map(|s| s.name()).unwrap_or("%");
            let total: usize = c
                .query_row("SELECT COUNT(*) FROM jobs WHERE status LIKE ?1", [filter], |r| r.get::<_, i64>(0))
                .map_err(db)? as usize;
            let mut st = c
                .prepare(&format!("SELECT {LIST_COLUMNS} FROM jobs WHERE status LIKE ?1 ORDER BY seq DESC LIMIT ?2 OFFSET ?3"))
                .map_err(db)?;
            let jobs = st
                .query_map(params![filter, limit as i64, offset as i64], row)
                .map_err(db)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(db)?;
            Ok((jobs, total))
        })
    }

    fn queued(&self) -> Result<usize, JobError> {
        self.with(queued)
    }

    fn claim(&self, _token: &str, _lease: Duration) -> Result<Option<Job>, JobError> {
        let id: Option<String> = self.with(|c| {
            let tx = c.transaction().map_err(db)?;
            let id: Option<String> = tx
                .query_row("SELECT id FROM jobs WHERE status = 'queued' ORDER BY seq LIMIT 1", [], |r| r.get(0))
                .optional()
                .map_err(db)?;
            if let Some(id) = &id {
                tx.execute(
                    "UPDATE jobs SET status = 'running', started_at = ?2, attempts = attempts + 1, progress = 0 WHERE id = ?1",
                    params![id, now_ms()],
                )
                .map_err(db)?;
            }
            tx.commit().map_err(db)?;
            Ok(id)
        })?;
        id.map(|id| self.get(&id)).transpose()
    }

    fn progress(&self, id: &str, progress: f64) -> Result<(), JobError> {
        self.with(|c| {
            c.execute(
                "UPDATE jobs SET progress = ?2 WHERE id = ?1 AND status = 'running'",
                params![id, progress],
            )
            .map_err(db)?;
            Ok(())
        })
    }

    fn finish(
        &self,
        id: &str,
        _token: &str,
        outcome: Result<String, String>,
    ) -> Result<(), JobError> {
        let now = now_ms();
        self.with(|c| {
            match outcome {
                Ok(result) => c.execute(
                    "UPDATE jobs SET status = 'succeeded', result = ?2, progress = 1, finished_at = ?3
                     WHERE id = ?1 AND status = 'running'",
                    params![id, result, now],
                ),
                Err(error) => c.execute(
                    "UPDATE jobs SET status = 'failed', error = ?2, finished_at = ?3 WHERE id = ?1 AND status = 'running'",
                    params![id, error, now],
                ),
            }
            .map_err(db)?;
            Ok(())
        })
    }

    fn cancel(&self, id: &str) -> Result<Job, JobError> {
        // One statement, so a job finishing meanwhile (a worker's `finish`
        // between a read and the update) is a 409, never a 200 showing it
        // finished.
        self.with(|c| {
            let cancelled = c
                .query_row(
                    &format!(
                        "UPDATE jobs SET status = 'cancelled', finished_at = ?2
                         WHERE id = ?1 AND status IN ('queued', 'running') RETURNING {COLUMNS}"
                    ),
                    params![id, now_ms()],
                    row,
                )
                .optional()
                .map_err(db)?;
            if let Some(job) = cancelled {
                return Ok(job);
            }
            let status: String = c
                .query_row("SELECT status FROM jobs WHERE id = ?1", [id], |r| r.get(0))
                .optional()
                .map_err(db)?
                .ok_or_else(|| JobError::NotFound(id.to_string()))?;
            Err(JobError::Finished(
                Status::from_name(&status).unwrap_or(Status::Failed).name(),
            ))
        })
    }

    fn recover(&self) -> Result<(usize, usize), JobError> {
        self.with(|c| {
            let failed = c
                .execute(
                    "UPDATE jobs SET status = 'failed', finished_at = ?2,
                        error = 'abandoned: the service stopped while running it ' || attempts || ' times'
                     WHERE status = 'running' AND attempts >= ?1",
                    params![MAX_ATTEMPTS, now_ms()],
                )
                .map_err(db)?;
            let requeued = c
                .execute("UPDATE jobs SET status = 'queued', progress = 0 WHERE status = 'running'", [])
                .map_err(db)?;
            Ok((requeued, failed))
        })
    }

    fn heartbeat(&self, claims: &[Claim], _lease: Duration) -> Result<Vec<String>, JobError> {
        // One process: no leases to renew. A cancel comes through this
        // process's `Pool::cancel`, which stops a run it knows of; but one
        // landing between a claim and its run's registration finds none
        // (found by review: the job then computed to its end). So report
        // every claimed job no longer running here.
        self.with(|c| {
            let mut st = c
                .prepare_cached("SELECT status FROM jobs WHERE id = ?1")
                .map_err(db)?;
            let mut gone = Vec::new();
            for cl in claims {
                let status: Option<String> = st
                    .query_row([&cl.id], |r| r.get(0))
                    .optional()
                    .map_err(db)?;
                if status.as_deref() != Some("running") {
                    gone.push(cl.token.clone());
                }
            }
            Ok(gone)
        })
    }

    fn release(&self, claims: &[Claim]) -> Result<(), JobError> {
        // One process: the job is ours; back to the queue, attempt uncounted.
        self.with(|c| {
            for cl in claims {
                c.execute(
                    "UPDATE jobs SET status = 'queued', progress = 0, attempts = MAX(attempts - 1, 0)
                     WHERE id = ?1 AND status = 'running'",
                    [&cl.id],
                )
                .map_err(db)?;
            }
            Ok(())
        })
    }

    fn put_file(&self, id: &str, name: &str, bytes: &[u8]) -> Result<(), JobError> {
        let dir = self.files.join(id);
        std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(dir.join(name), bytes))
            .map_err(|e| JobError::Store(format!("cannot write result file {name}: {e}")))
    }

    fn file(&self, id: &str, name: &str) -> Result<Option<StoredFile>, JobError> {
        // Open, the file stays readable to its end even if its job is
        // purged meanwhile (the directory entry goes, not the data).
        let fail =
            |e: std::io::Error| JobError::Store(format!("cannot read result file {name}: {e}"));
        let file = match std::fs::File::open(self.files.join(id).join(name)) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(fail(e)),
        };
        let len = file.metadata().map_err(fail)?.len();
        Ok(Some(StoredFile {
            len,
            reader: Box::new(file),
        }))
    }

    fn purge(&self, retention: Duration) -> Result<Vec<String>, JobError> {
        let before_ms = now_ms().saturating_sub(retention.as_millis().min(i64::MAX as u128) as i64);
        let ids = self.with(|c| {
            let mut st = c
                .prepare(
                    "DELETE FROM jobs WHERE status IN ('succeeded', 'failed', 'cancelled') AND finished_at < ?1 \
                     RETURNING id",
                )
                .map_err(db)?;
            st.query_map([before_ms], |r| r.get::<_, String>(0))
                .map_err(db)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(db)
        })?;
        for id in &ids {
            let _ = std::fs::remove_dir_all(self.files.join(id));
        }
        Ok(ids)
    }

    fn ping(&self) -> bool {
        self.with(|c| c.query_row("SELECT 1", [], |_| Ok(())).map_err(db))
            .is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEASE: Duration = Duration::from_secs(30);

    fn store() -> (SqliteStore, std::path::PathBuf) {
        let dir = std::env::temp_dir().join(format!("headneck-store-{}", uuid::Uuid::new_v4()));
        (SqliteStore::open(&dir).unwrap(), dir)
    }

    /// Submissions at the same moment fill the queue to `max_queued` and
    /// no further: the count and the insert are one statement.
    #[test]
    fn simultaneous_submissions_never_overfill_the_queue() {
        let (s, dir) = store();
        let s: std::sync::Arc<dyn JobStore> = std::sync::Arc::new(s);
        s.create("fit", "{}").unwrap();
        let (created, full) = crate::testkit::submit_at_once(std::slice::from_ref(&s), 48, 8);
        assert_eq!(created, 7, "{full:?}");
        assert_eq!(full, vec![8; 41]);
        assert_eq!(s.queued().unwrap(), 8);
        let _ = std::fs::remove_dir_all(dir);
    }

    /// A second store on the same directory is refused while the first is
    /// open (it would re-queue the first one's running jobs as a crash's),
    /// and opens once the first is gone.
    #[test]
    fn one_store_per_directory() {
        let (s, dir) = store();
        let job = s.create("fit", "{}").unwrap();
        s.claim("me", LEASE).unwrap().unwrap();
        let Err(JobError::Store(why)) = SqliteStore::open(&dir) else {
            panic!("a second store opened the same directory");
        };
        assert!(why.contains("in use by another headneck process"), "{why}");
        assert!(why.contains("--database-url"), "{why}");
        assert_eq!(s.get(&job.id).unwrap().status, Status::Running);
        drop(s);
        let again = SqliteStore::open(&dir).unwrap();
        assert_eq!(again.get(&job.id).unwrap().status, Status::Running);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn lifecycle_and_recovery() {
        let (s, dir) = store();
        let a = s.create("fit", "{}").unwrap();
        let b = s.create("fit", "{\"x\":1}").unwrap();
        assert_eq!(s.queued().unwrap(), 2);
        let claimed = s.claim("me", LEASE).unwrap().unwrap();
        assert_eq!(claimed.id, a.id, "oldest first");
        assert_eq!(claimed.status, Status::Running);
        assert_eq!(claimed.attempts, 1);
        s.progress(&a.id, 0.5).unwrap();
        assert_eq!(s.get(&a.id).unwrap().progress, 0.5);
        // A crash leaves `a` running: recovery re-queues it.
        assert_eq!(s.recover().unwrap(), (1, 0));
        assert_eq!(s.get(&a.id).unwrap().status, Status::Queued);
        // Second crash.
        assert_eq!(s.claim("me", LEASE).unwrap().unwrap().attempts, 2);
        assert_eq!(s.recover().unwrap(), (1, 0));
        // Third crash: failed with a reason.
        let c = s.claim("me", LEASE).unwrap().unwrap();
        assert_eq!(c.id, a.id);
        assert_eq!(c.attempts, 3);
        assert_eq!(s.recover().unwrap(), (0, 1));
        let a2 = s.get(&a.id).unwrap();
        assert_eq!(a2.status, Status::Failed);
        assert!(a2.error.unwrap().contains("3 times"));
        // A graceful stop hands a job back, the attempt not counted.
        let d = s.create("fit", "{}").unwrap();
        // (a is failed, b queued: b is claimed first; hand it back.)
        let cb = s.claim("me", LEASE).unwrap().unwrap();
        assert_eq!((cb.id.as_str(), cb.attempts), (b.id.as_str(), 1));
        s.release(&[Claim {
            id: b.id.clone(),
            token: "me".into(),
        }])
        .unwrap();
        let b2 = s.get(&b.id).unwrap();
        assert_eq!((b2.status, b2.attempts), (Status::Queued, 0));
        s.cancel(&d.id).unwrap();
        // Cancel queued b; cancelling again is a conflict.
        assert_eq!(s.cancel(&b.id).unwrap().status, Status::Cancelled);
        assert!(matches!(
            s.cancel(&b.id),
            Err(JobError::Finished("cancelled"))
        ));
        assert!(matches!(s.get("nope"), Err(JobError::NotFound(_))));
        let (list, total) = s.list(Some(Status::Failed), 10, 0).unwrap();
        assert_eq!((list.len(), total), (1, 1));
        std::thread::sleep(std::time::Duration::from_millis(2));
        assert_eq!(s.purge(Duration::ZERO).unwrap().len(), 3);
        let _ = std::fs::remove_dir_all(dir);
    }

    /// Cancelling is one statement (it had been a read, then an update,
    /// then a read: a worker finishing between them made `cancel` answer
    /// 200 with the succeeded job). Its answers: the cancelled job, a
    /// conflict naming the final state, or not found; a run's `finish`
    /// after the cancel changes nothing. (The race itself is microseconds
    /// wide and was not reproduced by a test: 6 000 raced rounds against
    /// the two-step version all came out consistent.)
    #[test]
    fn cancel_answers_in_one_step() {
        let (s, dir) = store();
        assert!(matches!(s.cancel("nope"), Err(JobError::NotFound(_))));
        let done = s.create("fit", "{}").unwrap();
        s.claim("me", LEASE).unwrap().unwrap();
        s.finish(&done.id, "me", Ok("{}".into())).unwrap();
        assert!(matches!(
            s.cancel(&done.id),
            Err(JobError::Finished("succeeded"))
        ));
        let running = s.create("fit", "{}").unwrap();
        assert_eq!(s.claim("me", LEASE).unwrap().unwrap().id, running.id);
        let c = s.cancel(&running.id).unwrap();
        assert_eq!(
            (c.id.as_str(), c.status),
            (running.id.as_str(), Status::Cancelled)
        );
        assert!(c.finished_at.is_some(), "{c:?}");
        s.finish(&running.id, "me", Ok("{}".into())).unwrap();
        let after = s.get(&running.id).unwrap();
        assert_eq!((after.status, after.result), (Status::Cancelled, None));
        let queued = s.create("fit", "{}").unwrap();
        assert_eq!(s.cancel(&queued.id).unwrap().status, Status::Cancelled);
        assert!(matches!(
            s.cancel(&queued.id),
            Err(JobError::Finished("cancelled"))
        ));
        let _ = std::fs::remove_dir_all(dir);
    }

    /// The heartbeat reports a claimed job no longer running (a cancel
    /// between the claim and its run's registration with the pool, which
    /// then had no run to stop: the job computed to its end).
    #[test]
    fn heartbeat_reports_claims_cancelled_meanwhile() {
        let (s, dir) = store();
        let a = s.create("fit", "{}").unwrap();
        let b = s.create("fit", "{}").unwrap();
        let claim = |token: &str| {
            let j = s.claim(token, LEASE).unwrap().unwrap();
            Claim {
                id: j.id,
                token: token.into(),
            }
        };
        let (ca, cb) = (claim("me:1"), claim("me:2"));
        assert_eq!(
            (ca.id.as_str(), cb.id.as_str()),
            (a.id.as_str(), b.id.as_str())
        );
        let both = [ca, cb];
        assert!(s.heartbeat(&both, LEASE).unwrap().is_empty());
        s.cancel(&b.id).unwrap();
        assert_eq!(s.heartbeat(&both, LEASE).unwrap(), ["me:2"]);
        s.finish(&a.id, "me:1", Ok("{}".into())).unwrap();
        assert_eq!(s.heartbeat(&both, LEASE).unwrap(), ["me:1", "me:2"]);
        let _ = std::fs::remove_dir_all(dir);
    }
}
