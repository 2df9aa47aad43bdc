//! Jobs survive `kill -9`: with one worker, a fit finishes, a second is
//! killed mid-run while a third waits; after a restart on the same data
//! directory every job succeeds and the finished one's result is unchanged.

mod common;

use std::time::{Duration, Instant};

use common::{lab_fit_body, server::Server};
use serde_json::Value;

fn job(s: &Server, id: &str) -> Value {
    let (st, b) = s.request("GET", &format!("/v1/jobs/{id}"), None);
    assert_eq!(st, 200, "{b}");
    serde_json::from_str(&b).unwrap()
}

fn submit(s: &Server, body: &str) -> String {
    let (st, b) = s.request("POST", "/v1/fits", Some(body));
    assert_eq!(st, 202, "{b}");
    serde_json::from_str::<Value>(&b).unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string()
}

fn wait(s: &Server, id: &str, status: &str) -> Value {
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        let j = job(s, id);
        if j["status"] == status {
            return j;
        }
        assert!(Instant::now() < deadline, "job {id} never {status}: {j}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn jobs_survive_kill_9() {
    let dir = std::env::temp_dir().join(format!("headneck-durable-{}", common::uuid_like()));
    let s = Server::start_with(&dir, &["--workers", "1"]);
    let a = submit(&s, &lab_fit_body(3, 1));
    let done_a = wait(&s, &a, "succeeded");
    let b = submit(&s, &lab_fit_body(400, 2));
    let c = submit(&s, &lab_fit_body(3, 3));
    wait(&s, &b, "running");
    assert_eq!(job(&s, &c)["status"], "queued");
    s.kill9();

    let s = Server::start_with(&dir, &["--workers", "1"]);
    let done_b = wait(&s, &b, "succeeded");
    assert_eq!(done_b["attempts"], 2, "re-queued once after the kill");
    wait(&s, &c, "succeeded");
    let again_a = job(&s, &a);
    assert_eq!(
        again_a["result"], done_a["result"],
        "a finished job's result changed"
    );
    assert_eq!(again_a["finished_at"], done_a["finished_at"]);
    let status = s.terminate();
    assert!(status.success());
    let _ = std::fs::remove_dir_all(dir);
}
