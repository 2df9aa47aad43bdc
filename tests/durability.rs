//! Jobs survive `kill -9`: with one worker, a fit finishes, a second is
//! killed mid-run while a third waits; after a restart on the same data
//! directory every job succeeds and the finished one's result is unchanged.

mod common;

use std::time::Duration;

use common::{lab_fit_body, server::Server};

const LONG: Duration = Duration::from_secs(180);

#[test]
fn jobs_survive_kill_9() {
    let dir = std::env::temp_dir().join(format!("headneck-durable-{}", common::uuid_like()));
    let s = Server::start_with(&dir, &["--workers", "1"]);
    let a = s.submit("/v1/fits", &lab_fit_body(3, 1));
    let done_a = s.wait_job(&a, "succeeded", LONG);
    let b = s.submit("/v1/fits", &lab_fit_body(400, 2));
    let c = s.submit("/v1/fits", &lab_fit_body(3, 3));
    s.wait_job(&b, "running", LONG);
    assert_eq!(s.job(&c)["status"], "queued");
    s.kill9();

    let s = Server::start_with(&dir, &["--workers", "1"]);
    let done_b = s.wait_job(&b, "succeeded", LONG);
    assert_eq!(done_b["attempts"], 2, "re-queued once after the kill");
    s.wait_job(&c, "succeeded", LONG);
    let again_a = s.job(&a);
    assert_eq!(
        again_a["result"], done_a["result"],
        "a finished job's result changed"
    );
    assert_eq!(again_a["finished_at"], done_a["finished_at"]);
    let status = s.terminate();
    assert!(status.success());
    let _ = std::fs::remove_dir_all(dir);
}

/// A second process on a data directory in use is refused at start, with
/// a reason, and leaves the first one's running job alone (it would have
/// re-queued it as a crash's and computed it too).
#[test]
fn a_second_process_on_the_same_data_directory_is_refused() {
    let dir = std::env::temp_dir().join(format!("headneck-shared-{}", common::uuid_like()));
    let s = Server::start_with(&dir, &["--workers", "1"]);
    let b = s.submit("/v1/fits", &lab_fit_body(400, 2));
    s.wait_job(&b, "running", LONG);
    let second = std::process::Command::new(env!("CARGO_BIN_EXE_headneck"))
        .args(["--addr", "127.0.0.1:0", "--data-dir"])
        .arg(&dir)
        .output()
        .expect("binary runs");
    assert!(!second.status.success(), "the second process started");
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(
        stderr.contains("in use by another headneck process"),
        "stderr: {stderr}"
    );
    let job = s.job(&b);
    assert_eq!(job["status"], "running");
    assert_eq!(job["attempts"], 1, "the job was taken from its process");
    let status = s.terminate();
    assert!(status.success());
    let _ = std::fs::remove_dir_all(dir);
}
