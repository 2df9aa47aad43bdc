//! The PostgreSQL job store, against a real server: the store itself
//! (migrations from several processes at once, leases, `SKIP LOCKED`
//! claiming) and three replicas of the real binary sharing one database
//! (30 fits run exactly once each, `kill -9` of the replica running a job,
//! cancellation through another replica, result files from any replica).
//!
//! They run when `HEADNECK_TEST_DATABASE_URL` (e.g.
//! `postgres://postgres@127.0.0.1:5432/postgres`, a role that may create
//! databases) is set when the tests are built; each test works in a fresh
//! database of its own and drops it. Without the variable they are reported
//! as ignored, with that reason. `.ci/run` sets it.
//!
//! The fleet test writes its throughput figures into the README, between
//! the `scale-out` markers.

mod common;

use std::{
    sync::{Arc, Barrier, Mutex},
    time::{Duration, Instant},
};

use common::server::Server;
use headneck::jobs::{Claim, JobStore, PgStore, Status};

const NEEDS_PG: &str = "set HEADNECK_TEST_DATABASE_URL=postgres://… (a role that may create databases) to run the PostgreSQL tests";

/// Replica tests share the CPUs: one at a time, so their timings are fair.
static FLEET: Mutex<()> = Mutex::new(());

/// A database of its own for one test, dropped at the end.
struct Db {
    admin: String,
    name: String,
    url: String,
}

impl Db {
    fn fresh() -> Db {
        let admin = std::env::var("HEADNECK_TEST_DATABASE_URL").expect(NEEDS_PG);
        let name = format!("headneck_test_{}", common::uuid_like().replace('-', "_"));
        let mut c = postgres::Client::connect(&admin, postgres::NoTls)
            .expect("HEADNECK_TEST_DATABASE_URL answers");
        c.batch_execute(&format!("CREATE DATABASE {name}"))
            .expect("the test role may create databases");
        let (base, query) = admin.split_once('?').unwrap_or((&admin, ""));
        let scheme_end = base.find("://").expect("a URL") + 3;
        let host_end = base[scheme_end..]
            .find('/')
            .map_or(base.len(), |i| scheme_end + i);
        let mut url = format!("{}/{name}", &base[..host_end]);
        if !query.is_empty() {
            url = format!("{url}?{query}");
        }
        Db { admin, name, url }
    }

    fn client(&self) -> postgres::Client {
        postgres::Client::connect(&self.url, postgres::NoTls).unwrap()
    }
}

impl Drop for Db {
    fn drop(&mut self) {
        if let Ok(mut c) = postgres::Client::connect(&self.admin, postgres::NoTls) {
            let _ = c.batch_execute(&format!(
                "DROP DATABASE IF EXISTS {} WITH (FORCE)",
                self.name
            ));
        }
    }
}

const LEASE: Duration = Duration::from_secs(30);

fn claim(id: &str, token: &str) -> [Claim; 1] {
    [Claim {
        id: id.to_string(),
        token: token.to_string(),
    }]
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn migrations_run_once_when_replicas_start_together() {
    /// `n` stores connecting (and migrating) at the same instant.
    fn start_together(url: &str, n: usize) {
        let barrier = Arc::new(Barrier::new(n));
        let handles: Vec<_> = (0..n)
            .map(|_| {
                let (url, b) = (url.to_string(), barrier.clone());
                std::thread::spawn(move || {
                    b.wait();
                    PgStore::connect(&url).map(|_| ())
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap().expect("every replica starts");
        }
    }
    let db = Db::fresh();
    start_together(&db.url, 6);
    // And again, on the migrated schema.
    PgStore::connect(&db.url).unwrap();
    let rows = db
        .client()
        .query("SELECT version FROM headneck_migrations", &[])
        .unwrap();
    let mut versions: Vec<i32> = rows.iter().map(|r| r.get(0)).collect();
    versions.sort_unstable();
    assert_eq!(versions, [1, 2], "each migration applied exactly once");
    // Under a REPEATABLE READ default too (the migration sets its level;
    // at that level a plain transaction fails with "already exists").
    let db2 = Db::fresh();
    db2.client()
        .batch_execute(&format!(
            "ALTER DATABASE {} SET default_transaction_isolation = 'repeatable read'",
            db2.name
        ))
        .unwrap();
    start_together(&db2.url, 6);
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn store_lifecycle_leases_and_files() {
    let db = Db::fresh();
    let s = PgStore::connect(&db.url).unwrap();
    assert!(s.ping());
    let a = s.create("fit", "{}").unwrap();
    let b = s.create("fit", "{\"x\":1}").unwrap();
    assert_eq!((a.status, a.attempts), (Status::Queued, 0));
    assert_eq!(s.queued().unwrap(), 2);

    // Oldest first; a short lease that lapses.
    let claimed = s
        .claim("r1:0", Duration::from_millis(200))
        .unwrap()
        .unwrap();
    assert_eq!((claimed.id.as_str(), claimed.attempts), (a.id.as_str(), 1));
    assert_eq!(claimed.status, Status::Running);
    s.progress(&a.id, 0.5).unwrap();
    assert_eq!(s.get(&a.id).unwrap().progress, 0.5);
    assert!(
        s.heartbeat(&claim(&a.id, "r1:0"), Duration::from_millis(200))
            .unwrap()
            .is_empty(),
        "claim r1:0 still holds a"
    );
    std::thread::sleep(Duration::from_millis(400));
    // The same replica's next claim takes the lapsed job back first (it is
    // older than b): a new claim, fenced from the old one.
    let again = s.claim("r1:1", LEASE).unwrap().unwrap();
    assert_eq!((again.id.as_str(), again.attempts), (a.id.as_str(), 2));
    // The old claim is lost: its heartbeat says so, its writes are ignored.
    assert_eq!(
        s.heartbeat(&claim(&a.id, "r1:0"), LEASE).unwrap(),
        vec!["r1:0".to_string()]
    );
    s.finish(&a.id, "r1:0", Ok("\"stale\"".into())).unwrap();
    s.release(&claim(&a.id, "r1:0")).unwrap();
    let still = s.get(&a.id).unwrap();
    assert_eq!((still.status, still.attempts), (Status::Running, 2));
    s.put_file(&a.id, "fra.npy", b"first").unwrap();
    s.put_file(&a.id, "fra.npy", b"\x93NUMPY").unwrap();
    s.finish(&a.id, "r1:1", Ok("{\"ok\":true}".into())).unwrap();
    let done = s.get(&a.id).unwrap();
    assert_eq!(done.status, Status::Succeeded);
    assert_eq!(done.result.as_deref(), Some("{\"ok\":true}"));
    assert_eq!(
        s.file(&a.id, "fra.npy")
            .unwrap()
            .unwrap()
            .into_bytes()
            .unwrap(),
        b"\x93NUMPY"
    );
    assert!(s.file(&a.id, "fla.npy").unwrap().is_none());
    // A file larger than a slice read back a slice per query, byte for
    // byte, and kept uncompressed (migration 2: slices then read only
    // their own pages).
    let big: Vec<u8> = (0..(2u32 << 20) + 4321).map(|i| (i % 251) as u8).collect();
    s.put_file(&a.id, "contact.npy", &big).unwrap();
    let f = s.file(&a.id, "contact.npy").unwrap().unwrap();
    assert_eq!(f.len, big.len() as u64);
    assert!(f.into_bytes().unwrap() == big, "the slices differ");
    let storage: i8 = db
        .client()
        .query_one(
            "SELECT attstorage::\"char\" FROM pg_attribute
             WHERE attrelid = 'headneck_job_files'::regclass AND attname = 'data'",
            &[],
        )
        .unwrap()
        .get(0);
    assert_eq!(storage as u8, b'e', "result files stored EXTERNAL");

    // Cancellation by anyone reaches the holder's heartbeat.
    let cb = s.claim("r3:0", LEASE).unwrap().unwrap();
    assert_eq!(cb.id, b.id);
    assert_eq!(s.cancel(&b.id).unwrap().status, Status::Cancelled);
    assert_eq!(
        s.heartbeat(&claim(&b.id, "r3:0"), LEASE).unwrap(),
        vec!["r3:0".to_string()]
    );
    assert!(matches!(
        s.cancel(&b.id),
        Err(headneck::jobs::JobError::Finished("cancelled"))
    ));
    assert!(matches!(
        s.get("nope"),
        Err(headneck::jobs::JobError::NotFound(_))
    ));

    // A graceful stop hands a job back without counting the attempt.
    let c = s.create("fit", "{}").unwrap();
    s.claim("r4:0", LEASE).unwrap().unwrap();
    s.release(&claim(&c.id, "r4:0")).unwrap();
    let c2 = s.get(&c.id).unwrap();
    assert_eq!((c2.status, c2.attempts), (Status::Queued, 0));

    // Three lapsed leases: failed with the reason.
    for i in 1..=3 {
        let j = s
            .claim(&format!("r5:{i}"), Duration::from_millis(50))
            .unwrap()
            .unwrap();
        assert_eq!((j.id.as_str(), j.attempts), (c.id.as_str(), i));
        std::thread::sleep(Duration::from_millis(120));
        s.recover().unwrap();
    }
    let failed = s.get(&c.id).unwrap();
    assert_eq!(failed.status, Status::Failed);
    assert!(failed.error.unwrap().contains("3 times"));

    let (list, total) = s.list(Some(Status::Succeeded), 10, 0).unwrap();
    assert_eq!((list.len(), total), (1, 1));
    let (all, total) = s.list(None, 2, 1).unwrap();
    assert_eq!((all.len(), total), (2, 3));
    std::thread::sleep(Duration::from_millis(5));
    let purged = s.purge(Duration::ZERO).unwrap();
    assert_eq!(purged.len(), 3);
    assert!(
        s.file(&a.id, "fra.npy").unwrap().is_none(),
        "files go with their job"
    );
}

/// Submissions at the same moment through three replicas' stores fill
/// the shared queue to `max_queued` and no further (each replica counting
/// on its own would let every one of them take the last place).
#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn simultaneous_submissions_through_replicas_never_overfill_the_queue() {
    let db = Db::fresh();
    let stores: Vec<Arc<dyn headneck::jobs::JobStore>> = (0..3)
        .map(|_| Arc::new(PgStore::connect(&db.url).unwrap()) as _)
        .collect();
    stores[0].create("fit", "{}").unwrap();
    let (created, full) = headneck::testkit::submit_at_once(&stores, 48, 8);
    assert_eq!(created, 7, "{full:?}");
    assert_eq!(full, vec![8; 41]);
    assert_eq!(stores[1].queued().unwrap(), 8);
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn concurrent_claims_take_each_job_once() {
    let db = Db::fresh();
    let s = Arc::new(PgStore::connect(&db.url).unwrap());
    let n = 200;
    for i in 0..n {
        s.create("fit", &format!("{{\"i\":{i}}}")).unwrap();
    }
    let handles: Vec<_> = (0..8)
        .map(|w| {
            let s = s.clone();
            std::thread::spawn(move || {
                let mut got = Vec::new();
                while let Some(j) = s.claim(&format!("w{w}"), LEASE).unwrap() {
                    got.push(j.id);
                }
                got
            })
        })
        .collect();
    let mut ids: Vec<String> = handles
        .into_iter()
        .flat_map(|h| h.join().unwrap())
        .collect();
    assert_eq!(ids.len(), n);
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), n, "a job was claimed twice");
}

/// The service on a PostgreSQL store, in process: when the database goes
/// away, job endpoints answer 503 problem+json (not 500) and readiness
/// fails; dropping the service on the async runtime does not panic (the
/// `postgres` client must not close there).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
async fn a_lost_database_answers_503_and_the_service_drops_cleanly() {
    use axum::{body::Body, http::Request};
    let db = tokio::task::spawn_blocking(Db::fresh).await.unwrap();
    let url = db.url.clone();
    let dir = std::env::temp_dir().join(format!("headneck-pg-outage-{}", common::uuid_like()));
    let state = tokio::task::spawn_blocking(move || {
        headneck::http::AppState::open(headneck::config::Limits::default(), dir, Some(&url))
    })
    .await
    .unwrap()
    .unwrap();
    let pool = state.pool.clone();
    let app = headneck::http::router(state);
    let r = common::get(&app, "/v1/jobs").await;
    assert_eq!(r.status, 200);
    tokio::task::spawn_blocking(move || drop(db)).await.unwrap();
    for path in [
        "/v1/jobs",
        "/v1/jobs/00000000-0000-0000-0000-000000000000",
        "/readyz",
    ] {
        let r = common::send(&app, Request::get(path).body(Body::empty()).unwrap()).await;
        assert_eq!(
            r.status,
            503,
            "{path}: {}",
            String::from_utf8_lossy(&r.body)
        );
        assert!(
            r.content_type.starts_with("application/problem+json"),
            "{path}"
        );
        assert!(r.headers.contains_key("retry-after"), "{path}");
    }
    // As `serve` ends: stop the workers, then the last references to the
    // store go on this async thread.
    let p = pool.clone();
    tokio::task::spawn_blocking(move || p.shutdown())
        .await
        .unwrap();
    drop(app);
    assert_eq!(Arc::strong_count(&pool), 1, "the workers have let go");
    drop(pool);
}

// ---- three replicas of the real binary ----

use common::lab_fit_body as fit_body;

fn replicas(db: &Db, n: usize, extra: &[&str]) -> Vec<Server> {
    let mut args = vec!["--database-url", db.url.as_str()];
    args.extend_from_slice(extra);
    // Start together: their migrations race.
    let handles: Vec<_> = (0..n)
        .map(|_| {
            let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
            std::thread::spawn(move || {
                let dir =
                    std::env::temp_dir().join(format!("headneck-replica-{}", common::uuid_like()));
                let a: Vec<&str> = args.iter().map(String::as_str).collect();
                Server::start_with(&dir, &a)
            })
        })
        .collect();
    handles.into_iter().map(|h| h.join().unwrap()).collect()
}

/// The pid in the lease owner (`host:pid:suffix`) of job `id`.
fn runner_pid(db: &Db, id: &str) -> Option<u32> {
    let owner: Option<String> = db
        .client()
        .query_one("SELECT owner FROM headneck_jobs WHERE id = $1", &[&id])
        .unwrap()
        .get(0);
    owner?.split(':').nth(1)?.parse().ok()
}

/// 30 fits submitted round-robin; returns (jobs per minute, jobs per replica).
fn run_fleet(n_replicas: usize) -> (f64, Vec<usize>) {
    let db = Db::fresh();
    let fleet = replicas(&db, n_replicas, &[]);
    let t0 = Instant::now();
    let ids: Vec<String> = (0..30)
        .map(|i| fleet[i % n_replicas].submit("/v1/fits", &fit_body(12, i as u64 + 1)))
        .collect();
    let mut last = t0;
    for (i, id) in ids.iter().enumerate() {
        // Ask a different replica than the one it was submitted to.
        let j = fleet[(i + 1) % n_replicas].wait_job(id, "succeeded", Duration::from_secs(600));
        assert_eq!(j["attempts"], 1, "job {id} ran more than once: {j}");
        last = last.max(Instant::now());
    }
    let per_min = 30.0 / (last - t0).as_secs_f64() * 60.0;
    // Exactly once: every job ran one attempt, on one of these replicas.
    let pids: Vec<u32> = fleet.iter().map(Server::pid).collect();
    let mut per = vec![0; n_replicas];
    for row in db
        .client()
        .query("SELECT owner, attempts, status FROM headneck_jobs", &[])
        .unwrap()
    {
        let owner: String = row.get(0);
        let attempts: i32 = row.get(1);
        let status: String = row.get(2);
        assert_eq!((attempts, status.as_str()), (1, "succeeded"));
        let pid: u32 = owner.split(':').nth(1).unwrap().parse().unwrap();
        let k = pids
            .iter()
            .position(|&p| p == pid)
            .expect("a replica of this test ran it");
        per[k] += 1;
    }
    assert_eq!(per.iter().sum::<usize>(), 30, "a job was lost");
    for s in fleet {
        assert!(s.terminate().success());
    }
    (per_min, per)
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn thirty_fits_on_three_replicas_run_exactly_once() {
    let _g = FLEET.lock().unwrap_or_else(|e| e.into_inner());
    let (one, _) = run_fleet(1);
    let (three, per) = run_fleet(3);
    assert!(
        per.iter().filter(|&&n| n > 0).count() >= 2,
        "work was not shared: {per:?}"
    );
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let block = format!(
        "<!-- scale-out:begin (written by tests/postgres.rs::thirty_fits_on_three_replicas_run_exactly_once) -->\n\
         Measured by the PostgreSQL fleet test on this {cores}-core machine (30 three-trial fits, \
         population 16, 12 generations, each replica with its default workers): \
         **1 replica: {one:.0} jobs/min; 3 replicas: {three:.0} jobs/min** \
         (jobs per replica {per:?}; every job ran exactly once). The three replicas share the \
         same {cores} cores here (three times the job workers on the same hardware), so these \
         figures show that the queue is shared, not how far it scales across machines; they \
         vary by tens of percent from run to run.\n\
         <!-- scale-out:end -->"
    );
    println!("{block}");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let start = readme
        .find("<!-- scale-out:begin")
        .expect("README has the scale-out block");
    let end = readme[start..].find("<!-- scale-out:end -->").unwrap()
        + start
        + "<!-- scale-out:end -->".len();
    let updated = format!("{}{}{}", &readme[..start], block, &readme[end..]);
    if updated != readme {
        std::fs::write(path, updated).unwrap();
    }
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn a_killed_replicas_job_is_finished_by_another_after_the_lease() {
    let _g = FLEET.lock().unwrap_or_else(|e| e.into_inner());
    let db = Db::fresh();
    let lease = 5.0;
    let mut fleet = replicas(&db, 3, &["--workers", "1", "--job-lease-seconds", "5"]);
    let id = fleet[0].submit("/v1/fits", &fit_body(200, 5));
    fleet[1].wait_job(&id, "running", Duration::from_secs(60));
    let pid = runner_pid(&db, &id).expect("a running job has an owner");
    let k = fleet
        .iter()
        .position(|s| s.pid() == pid)
        .expect("one of ours runs it");
    let killed_at = Instant::now();
    fleet.remove(k).kill9();
    // The dead replica's last renewal: no one can extend it now.
    let lapses: i64 = db
        .client()
        .query_one(
            "SELECT lease_until FROM headneck_jobs WHERE id = $1",
            &[&id],
        )
        .unwrap()
        .get(0);
    let done = fleet[0].wait_job(&id, "succeeded", Duration::from_secs(600));
    assert_eq!(done["attempts"], 2, "taken over once: {done}");
    let new_pid = runner_pid(&db, &id).unwrap();
    assert_ne!(new_pid, pid);
    assert!(fleet.iter().any(|s| s.pid() == new_pid));
    // Taken over only once the lease had run out (same machine, one clock).
    let restarted: i64 = db
        .client()
        .query_one("SELECT started_at FROM headneck_jobs WHERE id = $1", &[&id])
        .unwrap()
        .get(0);
    assert!(
        restarted >= lapses,
        "taken over at {restarted}, before the lease lapsed at {lapses}"
    );
    println!(
        "taken over {:.2} s after the lease lapsed (lease {lease} s), finished {:.1} s after the kill",
        (restarted - lapses) as f64 / 1e3,
        killed_at.elapsed().as_secs_f64()
    );
    for s in fleet {
        assert!(s.terminate().success());
    }
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn cancel_through_another_replica_stops_the_runner() {
    let _g = FLEET.lock().unwrap_or_else(|e| e.into_inner());
    let db = Db::fresh();
    let fleet = replicas(&db, 3, &["--workers", "1"]);
    let id = fleet[0].submit("/v1/fits", &common::endless_fit_body().to_string());
    fleet[0].wait_job(&id, "running", Duration::from_secs(60));
    let pid = runner_pid(&db, &id).unwrap();
    let runner = fleet.iter().position(|s| s.pid() == pid).unwrap();
    let other = (runner + 1) % 3;
    fleet[runner].await_scraped("headneck_jobs_running", 1.0, Duration::from_secs(60));
    let t0 = Instant::now();
    let (st, b) = fleet[other].request("DELETE", &format!("/v1/jobs/{id}"), None);
    assert_eq!(st, 200, "{b}");
    // The fit would run for many minutes: stopped within a minute is
    // stopped (the latency is printed, not bounded).
    while fleet[runner].scraped("headneck_jobs_running") != 0.0 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the runner did not stop within 60 s of a cancel made elsewhere"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    println!(
        "runner stopped {:.0} ms after the cancel through another replica",
        t0.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(fleet[runner].job(&id)["status"], "cancelled");
    for s in fleet {
        assert!(s.terminate().success());
    }
}

#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn any_replica_serves_any_jobs_result_files() {
    let _g = FLEET.lock().unwrap_or_else(|e| e.into_inner());
    let db = Db::fresh();
    // Sweeps above 100 cells become jobs.
    let fleet = replicas(&db, 3, &["--max-grid-cells", "100"]);
    let body = r#"{"c7_deg":{"from":-20,"to":20,"steps":21},"oc_deg":{"from":-10,"to":10,"steps":11},"contact":{"plane":{"normal":[-1,0]}}}"#;
    let id = fleet[0].submit("/v1/sweeps", body);
    fleet[0].wait_job(&id, "succeeded", Duration::from_secs(120));
    let mut seen = Vec::new();
    for s in &fleet {
        for name in ["fra.npy", "fla.npy", "ratio.npy"] {
            let (st, b) = s.request_bytes("GET", &format!("/v1/jobs/{id}/result/{name}"));
            assert_eq!(st, 200, "{name} from {}", s.addr);
            assert!(b.starts_with(b"\x93NUMPY"), "{name} is an NPY file");
            seen.push((name, b));
        }
    }
    assert!(seen.iter().all(|(_, b)| b.len() > 21 * 11 * 8));
    assert_eq!(seen[0..3], seen[3..6]);
    assert_eq!(seen[0..3], seen[6..9]);
    for s in fleet {
        assert!(s.terminate().success());
    }
}

/// `url` with its host and port replaced by `127.0.0.1:port`.
fn through_port(url: &str, port: u16) -> String {
    let start = url.find("://").expect("a URL") + 3;
    let end = url[start..].find('/').map_or(url.len(), |i| start + i);
    let host_at = url[start..end].rfind('@').map_or(start, |i| start + i + 1);
    format!("{}127.0.0.1:{port}{}", &url[..host_at], &url[end..])
}

/// `GET path` on a kept-alive connection; (status, body) read by its
/// `Content-Length`, the connection left open.
fn keep_alive_get(c: &mut std::io::BufReader<std::net::TcpStream>, path: &str) -> (u16, String) {
    use std::io::{BufRead, Read, Write};
    c.get_ref()
        .set_read_timeout(Some(Duration::from_secs(30)))
        .unwrap();
    write!(c.get_mut(), "GET {path} HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
    let mut status = String::new();
    c.read_line(&mut status).unwrap();
    let code = status
        .split_whitespace()
        .nth(1)
        .expect("a status line")
        .parse()
        .unwrap();
    let mut length = None;
    loop {
        let mut line = String::new();
        c.read_line(&mut line).unwrap();
        if line.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = line.split_once(':')
            && k.eq_ignore_ascii_case("content-length")
        {
            length = v.trim().parse::<usize>().ok();
        }
    }
    let mut body = vec![0; length.expect("a Content-Length (the connection is kept)")];
    c.read_exact(&mut body).unwrap();
    (code, String::from_utf8(body).unwrap())
}

/// A replica started before its database is reachable waits for it
/// (`--database-wait-s`) and then serves jobs: the database is reached
/// through a TCP relay on a port that opens only 6 s after the start
/// (past the connection pool's own 5 s of retrying). A connection opened
/// during the wait is answered 503 then, and by the app once it serves.
#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn a_replica_waits_for_a_database_that_comes_up_late() {
    const RELAY_AFTER: Duration = Duration::from_secs(6);
    use std::net::{TcpListener, TcpStream};
    let db = Db::fresh();
    let config: postgres::Config = db.url.parse().unwrap();
    let target = match (&config.get_hosts()[0], config.get_ports().first()) {
        (postgres::config::Host::Tcp(h), port) => format!("{h}:{}", port.copied().unwrap_or(5432)),
        _ => panic!("HEADNECK_TEST_DATABASE_URL must name a TCP host for this test"),
    };
    let port = common::closed_port();
    let t0 = Instant::now();
    std::thread::spawn(move || {
        std::thread::sleep(RELAY_AFTER);
        let relay = TcpListener::bind(("127.0.0.1", port)).expect("the relay's port is free");
        for client in relay.incoming().map_while(Result::ok) {
            let server = TcpStream::connect(&target).unwrap();
            for (mut from, mut to) in [
                (client.try_clone().unwrap(), server.try_clone().unwrap()),
                (server, client),
            ] {
                std::thread::spawn(move || {
                    let _ = std::io::copy(&mut from, &mut to);
                    let _ = to.shutdown(std::net::Shutdown::Write);
                });
            }
        }
    });
    let url = through_port(&db.url, port);
    let dir = std::env::temp_dir().join(format!("headneck-pg-late-{}", common::uuid_like()));
    let starting = Server::spawn_with(&dir, &["--database-url", &url, "--database-wait-s", "60"]);
    // A connection opened while the store opens is answered "not yet"…
    let at = starting.accepting(Duration::from_secs(30));
    let mut early = std::io::BufReader::new(TcpStream::connect(&at).unwrap());
    let (st, body) = keep_alive_get(&mut early, "/readyz");
    assert_eq!(st, 503, "{body}");
    assert!(body.contains("job store is not open yet"), "{body}");
    let s = starting.listening(Duration::from_secs(60));
    let waited = t0.elapsed();
    assert!(
        waited >= RELAY_AFTER,
        "listening after {waited:?}, before the relay"
    );
    assert_eq!(s.addr, at);
    // …and then served by the app, on the same connection.
    for path in ["/readyz", "/v1/presets"] {
        let (st, body) = keep_alive_get(&mut early, path);
        assert_eq!(st, 200, "{path}: {body}");
    }
    // The answer given while opening is in the app's request metrics.
    let (st, scrape) = keep_alive_get(&mut early, "/metrics");
    assert_eq!(st, 200, "{scrape}");
    let starting: Vec<_> = scrape
        .lines()
        .filter(|l| {
            l.starts_with("headneck_http_requests_total{") && l.contains(r#"route="starting""#)
        })
        .collect();
    assert_eq!(
        starting,
        [r#"headneck_http_requests_total{method="GET",route="starting",status="503"} 1"#],
        "{scrape}"
    );
    assert_eq!(s.request("GET", "/readyz", None).0, 200);
    let id = s.submit("/v1/fits", &common::lab_fit_body(2, 1));
    s.wait_job(&id, "succeeded", Duration::from_secs(120));
    assert!(s.terminate().success());
}

/// A refusal that waiting cannot mend (here a role that does not exist)
/// ends the start at once, not after `--database-wait-s`.
#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn a_refusing_database_is_not_waited_for() {
    let db = Db::fresh();
    // The user replaced, a password kept (with password authentication
    // a missing one fails on the client before the role is judged).
    let start = db.url.find("://").unwrap() + 3;
    let authority = &db.url[start..];
    let authority = &authority[..authority.find('/').unwrap_or(authority.len())];
    let url = match authority.rfind('@') {
        Some(at) => {
            let user_info = &authority[..at];
            let password = user_info.find(':').map_or("", |i| &user_info[i..]);
            format!(
                "{}no_such_role{password}{}",
                &db.url[..start],
                &db.url[start + at..]
            )
        }
        None => format!("{}no_such_role@{}", &db.url[..start], &db.url[start..]),
    };
    let (err, log, _) = failed_start(&url, "20");
    assert!(
        err.contains("connecting to the job database failed (not retried)")
            && err.contains("no_such_role"),
        "stderr: {err}"
    );
    assert!(!log.contains("retrying"), "{log}");
}

/// Start a replica on `url` that must fail: (stderr, stdout, how long).
fn failed_start(url: &str, wait_s: &str) -> (String, String, Duration) {
    let dir = std::env::temp_dir().join(format!("headneck-pg-refused-{}", common::uuid_like()));
    let t0 = Instant::now();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_headneck"))
        .args(["--addr", "127.0.0.1:0", "--database-wait-s", wait_s])
        .args(["--database-url", url])
        .arg("--data-dir")
        .arg(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // A start that wrongly succeeds serves until stopped: fail, not hang.
    let limit = Duration::from_secs(wait_s.parse::<u64>().unwrap() + 30);
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            let _ = std::fs::remove_dir_all(&dir);
            panic!(
                "started on {url}: still running after {limit:?}; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let took = t0.elapsed();
    let out = child.wait_with_output().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(!out.status.success(), "started on {url}");
    (
        String::from_utf8_lossy(&out.stderr).into_owned(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        took,
    )
}

/// `url` with its host replaced by `host` (port kept) and `query` added.
fn on_host(url: &str, host: &str, query: &str) -> String {
    let start = url.find("://").expect("a URL") + 3;
    let end = url[start..].find('/').map_or(url.len(), |i| start + i);
    let host_at = url[start..end].rfind('@').map_or(start, |i| start + i + 1);
    let port = url[host_at..end]
        .rfind(':')
        .map_or("", |i| &url[host_at + i..end]);
    let joined = if url.contains('?') { '&' } else { '?' };
    format!(
        "{}{host}{port}{}{joined}{query}",
        &url[..host_at],
        &url[end..]
    )
}

/// The server's certificate file, for a test that trusts it (a
/// self-signed one, as Debian's "snakeoil"; a relative `ssl_cert_file` is
/// the data directory's), and a DNS name it is issued for (Debian makes it
/// for the host name at install, so no one name can be assumed; the tests
/// connect to it at 127.0.0.1 with `hostaddr`). The server must have TLS
/// on (Debian's default) and its certificate must not hold 127.0.0.1 (the
/// tests use that address as a name it does not hold).
fn server_certificate(db: &Db) -> (String, String) {
    use rustls::pki_types::{CertificateDer, ServerName, pem::PemObject};
    let mut c = db.client();
    let ssl: String = c.query_one("SHOW ssl", &[]).unwrap().get(0);
    assert_eq!(
        ssl, "on",
        "the test database server must have TLS on (ssl = on)"
    );
    let file: String = c.query_one("SHOW ssl_cert_file", &[]).unwrap().get(0);
    let data: String = c.query_one("SHOW data_directory", &[]).unwrap().get(0);
    let file = std::path::Path::new(&data).join(file).display().to_string();
    let der = CertificateDer::from_pem_file(&file).unwrap_or_else(|e| panic!("{file}: {e}"));
    let cert = webpki::EndEntityCert::try_from(&der).unwrap_or_else(|e| panic!("{file}: {e}"));
    let ip = ServerName::try_from("127.0.0.1").unwrap();
    assert!(
        cert.verify_is_valid_for_subject_name(&ip).is_err(),
        "{file} is issued for 127.0.0.1"
    );
    let name = cert
        .valid_dns_names()
        .find(|n| !n.contains('*'))
        .unwrap_or_else(|| {
            panic!("{file} names no DNS host (webpki reads names from its subjectAltName only)")
        });
    (file, name.to_string())
}

/// A CA that signed neither certificate of the tests: Let's Encrypt's
/// ISRG Root X1 (from Debian's ca-certificates; valid to 2035).
const UNRELATED_CA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/unrelated_ca_isrg_root_x1.pem"
);

/// (connections, of them encrypted) the server sees from `application`.
fn connections_of(db: &Db, application: &str) -> (i64, i64) {
    let r = db
        .client()
        .query_one(
            "SELECT count(*), count(*) FILTER (WHERE s.ssl) FROM pg_stat_activity a
             JOIN pg_stat_ssl s USING (pid) WHERE a.application_name = $1",
            &[&application],
        )
        .unwrap();
    (r.get(0), r.get(1))
}

/// TLS as `sslmode` says (libpq's meanings): `verify-full` against the
/// server's own certificate connects encrypted and runs a job; the
/// default (`prefer`) encrypts when the server offers it; `disable` does
/// not; `verify-ca`, and `require` with a root certificate, check the
/// chain but not the name (127.0.0.1 is not in the certificate; that the
/// chain is checked, the next test shows). The server's view
/// (`pg_stat_ssl`) says which. The certificate's name is connected to at
/// 127.0.0.1 (`hostaddr`).
#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn tls_is_used_and_checked_as_sslmode_says() {
    let _fleet = FLEET.lock().unwrap_or_else(|e| e.into_inner());
    let db = Db::fresh();
    let (cert, name) = server_certificate(&db);
    let tag = common::uuid_like().replace('-', "");
    let cases = [
        (
            name.as_str(),
            format!("sslmode=verify-full&sslrootcert={cert}&hostaddr=127.0.0.1"),
            true,
        ),
        (
            "127.0.0.1",
            format!("sslmode=verify-ca&sslrootcert={cert}"),
            true,
        ),
        // libpq: require with a root certificate checks as verify-ca.
        (
            "127.0.0.1",
            format!("sslmode=require&sslrootcert={cert}"),
            true,
        ),
        ("127.0.0.1", String::new(), true),
        ("127.0.0.1", "sslmode=disable".to_string(), false),
    ];
    for (i, (host, query, encrypted)) in cases.iter().enumerate() {
        let app = format!("headneck_tls_{tag}_{i}");
        let query = if query.is_empty() {
            format!("application_name={app}")
        } else {
            format!("{query}&application_name={app}")
        };
        let url = on_host(&db.url, host, &query);
        let dir = std::env::temp_dir().join(format!("headneck-pg-tls-{}", common::uuid_like()));
        let s = Server::start_with(&dir, &["--database-url", &url, "--database-wait-s", "0"]);
        assert_eq!(s.request("GET", "/readyz", None).0, 200, "{query}");
        if i == 0 {
            let id = s.submit("/v1/fits", &common::lab_fit_body(2, 1));
            s.wait_job(&id, "succeeded", Duration::from_secs(120));
        }
        let (all, tls) = connections_of(&db, &app);
        assert!(all >= 1, "{query}: no connection seen");
        assert_eq!(
            tls,
            if *encrypted { all } else { 0 },
            "{query}: {tls} of {all} encrypted"
        );
        assert!(s.terminate().success());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A certificate that does not check out ends the start at once, named
/// (waiting does not mend it), as do TLS settings that cannot be
/// honoured; none of the messages shows the URL.
#[test]
#[cfg_attr(not(headneck_pg), ignore = "set HEADNECK_TEST_DATABASE_URL to run")]
fn a_certificate_that_does_not_check_out_is_not_waited_for() {
    let db = Db::fresh();
    let (cert, name) = server_certificate(&db);
    for (host, query, says) in [
        // The certificate is for `name`, not 127.0.0.1.
        (
            "127.0.0.1",
            format!("sslmode=verify-full&sslrootcert={cert}"),
            "not valid for name",
        ),
        // A self-signed certificate is no Mozilla root's.
        (
            name.as_str(),
            "sslrootcert=system&hostaddr=127.0.0.1".to_string(),
            "UnknownIssuer",
        ),
        // verify-ca checks the chain though not the name, and so does
        // require with a root certificate.
        (
            "127.0.0.1",
            format!("sslmode=verify-ca&sslrootcert={UNRELATED_CA}"),
            "UnknownIssuer",
        ),
        (
            "127.0.0.1",
            format!("sslmode=require&sslrootcert={UNRELATED_CA}"),
            "UnknownIssuer",
        ),
    ] {
        let (err, log, took) = failed_start(&on_host(&db.url, host, &query), "20");
        assert!(
            err.contains("connecting to the job database failed (not retried)")
                && err.contains("invalid peer certificate")
                && err.contains(says),
            "{query}: {err}"
        );
        assert!(!log.contains("retrying"), "{query}: {log}");
        assert!(took < Duration::from_secs(10), "{query}: {took:?}");
    }
    for (query, says) in [
        (
            "sslmode=verify-full&sslrootcert=/nonexistent/ca.pem",
            "--database-url: sslrootcert `/nonexistent/ca.pem`",
        ),
        (
            "sslmode=verify-fulll",
            "--database-url: sslmode `verify-fulll` is not one of",
        ),
        ("sslmode=verify-full", "needs sslrootcert"),
        (
            "sslcert=/client.pem",
            "client certificates are not supported",
        ),
    ] {
        let url = on_host(&db.url, "localhost", query);
        let (err, _, _) = failed_start(&url, "20");
        assert!(err.contains(says), "{query}: {err}");
        assert!(!err.contains(&db.name), "{query}: the URL shown: {err}");
    }
}
