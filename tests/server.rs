//! The real binary: starts on its defaults' shape, serves, shuts down
//! gracefully on SIGTERM with exit status 0.

mod common;

use std::time::{Duration, Instant};

use common::server::Server;

#[test]
fn serves_and_stops_gracefully() {
    let dir = std::env::temp_dir().join(format!("headneck-server-{}", std::process::id()));
    let server = Server::start(&dir);
    assert!(dir.is_dir(), "data directory created");
    let (st, body) = server.request("GET", "/healthz", None);
    assert_eq!(st, 200, "{body}");
    let (st, body) = server.request(
        "POST",
        "/v1/admittance",
        Some(r#"{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"com"}}]}"#),
    );
    assert_eq!(st, 200, "{body}");
    assert!(body.contains("\"fra\""));
    let (st, _) = server.request("POST", "/v1/admittance", Some("{\"cases\": [1"));
    assert_eq!(st, 400);
    // The server is still alive after bad input.
    assert_eq!(server.request("GET", "/readyz", None).0, 200);
    let status = server.terminate();
    assert!(status.success(), "exit status {status:?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A server that accepts connections and never says a word (a proxy
/// waiting for its database); its address, and a channel told of each
/// connection.
fn silent_server() -> (std::net::SocketAddr, std::sync::mpsc::Receiver<()>) {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for c in l.incoming().map_while(Result::ok) {
            held.push(c);
            let _ = tx.send(());
        }
    });
    (addr, rx)
}

/// The binary with `args`, its stdout (the log) and stderr in files.
struct Run {
    child: std::process::Child,
    base: std::path::PathBuf,
    out: std::path::PathBuf,
    err: std::path::PathBuf,
}

impl Run {
    fn start(args: &[&str]) -> Run {
        Self::start_under("", args)
    }

    /// Start after the shell commands `pre` (such as `ulimit -n 256`).
    fn start_under(pre: &str, args: &[&str]) -> Run {
        let base = std::env::temp_dir().join(format!("headneck-run-{}", common::uuid_like()));
        let (out, err) = (base.with_extension("out"), base.with_extension("err"));
        let child = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("set -e\n{pre}\nexec \"$0\" \"$@\""))
            .arg(env!("CARGO_BIN_EXE_headneck"))
            .args(["--addr", "127.0.0.1:0", "--data-dir"])
            .arg(&base)
            .args(args)
            .stdout(std::fs::File::create(&out).unwrap())
            .stderr(std::fs::File::create(&err).unwrap())
            .spawn()
            .expect("binary starts");
        Run {
            child,
            base,
            out,
            err,
        }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.out).unwrap_or_default()
    }

    /// Wait until the log shows `text`, at most `within`.
    fn wait_log(&self, text: &str, within: Duration) {
        let deadline = Instant::now() + within;
        while !self.log().contains(text) {
            assert!(
                Instant::now() < deadline,
                "no {text:?} in the log within {within:?}: {}",
                self.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The exit status, the log and stderr; the process must end `within`.
    fn finish(mut self, within: Duration) -> (std::process::ExitStatus, String, String) {
        let deadline = Instant::now() + within;
        let status = loop {
            if let Some(st) = self.child.try_wait().unwrap() {
                break st;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("still running after {within:?}: {}", self.log());
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let err = std::fs::read_to_string(&self.err).unwrap_or_default();
        (status, self.log(), err)
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.out);
        let _ = std::fs::remove_file(&self.err);
        let _ = std::fs::remove_dir_all(&self.base);
    }
}

/// A job database that does not answer at start is retried for
/// `--database-wait-s`, each attempt logged, then the service exits with a
/// reason naming the flag; neither the URL nor its password is shown.
#[test]
fn an_unreachable_database_is_retried_for_the_wait_then_named() {
    let url = format!(
        "postgres://alice:hunter2@127.0.0.1:{}/jobs",
        common::closed_port()
    );
    let run = Run::start(&["--database-url", &url, "--database-wait-s", "1"]);
    let (status, log, err) = run.finish(Duration::from_secs(30));
    assert!(!status.success(), "it started without its database");
    // Attempts at 0, 0.25, 0.75 and 1 s (the last pause cut to the wait).
    let retries = log.matches("retrying (--database-wait-s 1)").count();
    assert!(retries >= 2, "{retries} retries logged: {log}");
    assert!(
        err.contains("cannot reach the job database (attempt ")
            && err.contains(" of --database-wait-s 1 s): error connecting to server: "),
        "stderr: {err}"
    );
    for secret in ["hunter2", "alice", "postgres://"] {
        assert!(
            !log.contains(secret) && !err.contains(secret),
            "{secret} was shown: {log}{err}"
        );
    }
}

/// A database that accepts the connection and then says nothing (a proxy
/// waiting for its own) is given up on at the end of the wait, and its
/// one attempt is watched on rather than a second started beside it
/// (each would hold a thread and a socket for as long as the peer is
/// silent).
#[test]
fn a_silent_database_is_given_up_on() {
    let (addr, accepted) = silent_server();
    let url = format!("postgres://alice@{addr}/jobs");
    // Watched 5 s, a pause, watched 5 s more: past the 6 s.
    let run = Run::start(&["--database-url", &url, "--database-wait-s", "6"]);
    let (status, log, err) = run.finish(Duration::from_secs(60));
    assert!(!status.success(), "{log}");
    assert!(
        err.contains("cannot reach the job database (attempt 2, ")
            && err.contains("no answer within 5 s"),
        "stderr: {err}"
    );
    assert_eq!(accepted.try_iter().count(), 1, "connections made");
}

/// SIGTERM while the service waits for its database (here in the middle
/// of an attempt on a silent one) ends the wait at once, not after the
/// 600 s given nor the attempt's 5 s, with exit status 0.
#[test]
fn a_signal_ends_the_wait_for_the_database() {
    let (addr, accepted) = silent_server();
    let url = format!("postgres://headneck@{addr}/jobs");
    let run = Run::start(&["--database-url", &url, "--database-wait-s", "600"]);
    accepted
        .recv_timeout(Duration::from_secs(30))
        .expect("the service tried the database");
    let pid = run.child.id().to_string();
    std::process::Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap();
    // The stop is checked every 50 ms; 3 s is under the attempt's 5 s.
    let (status, log, err) = run.finish(Duration::from_secs(3));
    assert!(status.success(), "exit {status:?}: {log}{err}");
    assert!(log.contains("headneck stopped"), "{log}");
}

/// The open-file limits of process `pid` (soft, hard), from `/proc`.
#[cfg(target_os = "linux")]
fn open_file_limits(pid: u32) -> (String, String) {
    let limits = std::fs::read_to_string(format!("/proc/{pid}/limits")).unwrap();
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max open files"))
        .expect("an open-file line");
    let mut words = line["Max open files".len()..].split_whitespace();
    (
        words.next().unwrap().to_string(),
        words.next().unwrap().to_string(),
    )
}

/// A soft open-file limit below the hard one is raised to it at start (a
/// shell's 1024 is below the default connection limits); where the hard
/// limit itself is too low, the log says so, naming the flags.
#[cfg(target_os = "linux")]
#[test]
fn the_open_file_limit_is_raised_or_its_shortfall_logged() {
    let run = Run::start_under("ulimit -Sn 256", &[]);
    run.wait_log("listening on", Duration::from_secs(30));
    let (soft, hard) = open_file_limits(run.child.id());
    assert_eq!(soft, hard, "the soft limit was not raised");
    if hard.parse::<u64>().map_or(true, |h| h >= 1216) {
        assert!(!run.log().contains("open-file limit"), "{}", run.log());
    }

    let run = Run::start_under("ulimit -n 256", &[]);
    run.wait_log("listening on", Duration::from_secs(30));
    assert_eq!(
        open_file_limits(run.child.id()),
        ("256".to_string(), "256".to_string())
    );
    let log = run.log();
    assert!(
        log.contains("open-file limit is below --max-connections + --probe-connections")
            && log.contains("needed=1344"),
        "{log}"
    );
    // It still serves.
    let answer = get(logged_addr(&log, "listening on http://"), "/healthz");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
}

/// The address the log gives after `marker`.
fn logged_addr<'a>(log: &'a str, marker: &str) -> &'a str {
    let after = log.split(marker).nth(1).expect("the marker is logged");
    let end = after
        .find(|c: char| c.is_whitespace() || c == '"')
        .unwrap_or(after.len());
    after[..end].trim_end_matches(':')
}

/// The whole answer, head and body, to `GET path` at `addr`.
fn get(addr: &str, path: &str) -> String {
    request(addr, "GET", path, "")
}

/// The whole answer to `method path` at `addr` with the header lines
/// `headers` (each ending `\r\n`).
fn request(addr: &str, method: &str, path: &str, headers: &str) -> String {
    let mut c = std::net::TcpStream::connect(addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    std::io::Write::write_all(
        &mut c,
        format!("{method} {path} HTTP/1.1\r\nHost: x\r\n{headers}Connection: close\r\n\r\n")
            .as_bytes(),
    )
    .unwrap();
    let mut answer = String::new();
    std::io::Read::read_to_string(&mut c, &mut answer).unwrap();
    answer
}

/// While the service waits for its database, its port answers at once:
/// `/healthz` 200 (a liveness probe sees a live process), `/readyz` and
/// `/v1/*` 503 problem+json with `Retry-After`, each with a request id
/// and the CORS the flags ask; and a signal still ends the wait.
#[test]
fn while_the_database_is_waited_for_health_answers_and_the_rest_is_503() {
    let (addr, accepted) = silent_server();
    let url = format!("postgres://headneck@{addr}/jobs");
    let run = Run::start(&[
        "--database-url",
        &url,
        "--database-wait-s",
        "600",
        "--cors-origins",
        "https://helmets.example",
    ]);
    accepted
        .recv_timeout(Duration::from_secs(30))
        .expect("the service tried the database");
    run.wait_log("accepting on http://", Duration::from_secs(30));
    let log = run.log();
    assert!(
        !log.contains("listening on"),
        "ready without a store: {log}"
    );
    let at = logged_addr(&log, "accepting on http://");
    let alive = get(at, "/healthz");
    assert!(alive.starts_with("HTTP/1.1 200"), "{alive}");
    assert!(alive.contains(r#"{"status":"ok"}"#), "{alive}");
    for path in ["/readyz", "/v1/presets", "/metrics"] {
        let origin = "Origin: https://helmets.example\r\n";
        let answer = request(at, "GET", path, origin);
        let head = answer.to_ascii_lowercase();
        assert!(head.starts_with("http/1.1 503"), "{path}: {answer}");
        assert!(head.contains("retry-after: 5"), "{path}: {answer}");
        assert!(head.contains("x-request-id: "), "{path}: {answer}");
        assert!(
            head.contains("access-control-allow-origin: https://helmets.example"),
            "{path}: {answer}"
        );
        assert!(
            head.contains("content-type: application/problem+json"),
            "{path}: {answer}"
        );
        assert!(
            answer.contains("job store is not open yet"),
            "{path}: {answer}"
        );
    }
    std::process::Command::new("kill")
        .args(["-TERM", &run.child.id().to_string()])
        .status()
        .unwrap();
    let (status, log, err) = run.finish(Duration::from_secs(10));
    assert!(status.success(), "exit {status:?}: {log}{err}");
    // Each 503 is logged as an answer, not as a failure at ERROR (a
    // readiness probe would write one every few seconds of the wait).
    assert_eq!(log.matches("status=503").count(), 3, "{log}");
    assert!(!log.contains("ERROR"), "{log}");
}

/// A client that sends its request and goes away before the answer stops
/// the computation it started: `headneck_computations_stopped_total`
/// counts a computation that ended early for nobody, and
/// `headneck_computations_running` falls back to 0. Two routes: a
/// simulation that would run for hours (so its end within a minute is the
/// stop), and HIC of the costliest measured record the service admits
/// (≈ 1 s of work that would end with an answer, and then not be counted,
/// had the route not handed its search the request's cancel). The request
/// timeout is far beyond the test's waits, so the client's going away is
/// what stops them.
#[test]
fn a_client_that_goes_away_stops_its_computation() {
    let dir = std::env::temp_dir().join(format!("headneck-gone-{}", std::process::id()));
    let server = Server::start_with(
        &dir,
        &[
            "--request-timeout-s",
            "3600",
            "--max-integrator-steps",
            "1000000000000",
            "--max-sim-seconds",
            "3600",
        ],
    );
    // An undamped neck rings forever: 10⁷ s of it is ~3·10⁹ steps.
    let endless = r#"{"joints": {"k_c7": 20, "k_oc": 30, "b_c7": 0, "b_oc": 0},
        "force": {"type": "half_sine", "peak": 150, "duration": 0.05},
        "duration": 10000000, "sample_rate": 0.0001}"#;
    // 500 000 samples at 160 kHz (2.9·10⁹ pairs, just inside
    // MAX_HIC_PAIRS) of 32-sample teeth, which defeat the search's pruning.
    let mut sawtooth = String::from("t,linear_acceleration\n");
    for i in 0..500_000 {
        let a = 1e6 * (1.0 - (i % 32) as f64 / 32.0);
        sawtooth.push_str(&format!("{:.8},{a}\n", i as f64 / 160_000.0));
    }
    let cases = [
        ("/v1/simulations", "application/json", endless.to_string()),
        ("/v1/kinematics/metrics", "text/csv", sawtooth),
    ];
    for (n, (path, content_type, body)) in cases.into_iter().enumerate() {
        let mut c = std::net::TcpStream::connect(&server.addr).unwrap();
        std::io::Write::write_all(
            &mut c,
            format!(
                "POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: {content_type}\r\n\
                 Content-Length: {}\r\n\r\n{body}",
                body.len()
            )
            .as_bytes(),
        )
        .unwrap();
        server.await_scraped(
            "headneck_computations_running",
            1.0,
            Duration::from_secs(60),
        );
        drop(c);
        server.await_scraped(
            "headneck_computations_stopped_total",
            (n + 1) as f64,
            Duration::from_secs(60),
        );
        assert_eq!(server.scraped("headneck_computations_running"), 0.0);
    }
    assert!(server.terminate().success());
    let _ = std::fs::remove_dir_all(dir);
}
