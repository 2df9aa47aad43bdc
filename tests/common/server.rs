//! A real `headneck` process for tests (bound to port 0).
#![allow(dead_code)]

use std::{
    io::{BufRead, BufReader, Read, Write},
    net::TcpStream,
    process::{Child, Command, Stdio},
    sync::mpsc,
    time::{Duration, Instant},
};

/// A `headneck` started and not yet serving ([`Server::spawn_with`]).
pub struct Starting {
    child: Option<Child>,
    accepting: mpsc::Receiver<String>,
    listening: mpsc::Receiver<String>,
}

impl Starting {
    /// The address it accepts on (logged at once, before its job store
    /// is open).
    pub fn accepting(&self, within: Duration) -> String {
        self.accepting
            .recv_timeout(within)
            .expect("server announced where it accepts")
    }

    /// The server, once it serves (its job store open).
    pub fn listening(mut self, within: Duration) -> Server {
        let addr = self
            .listening
            .recv_timeout(within)
            .expect("server announced its address");
        Server {
            child: self.child.take().expect("not yet taken"),
            addr,
        }
    }
}

impl Drop for Starting {
    fn drop(&mut self) {
        if let Some(c) = &mut self.child {
            let _ = c.kill();
        }
    }
}

/// A running `headneck` on an ephemeral port.
pub struct Server {
    child: Child,
    pub addr: String,
}

impl Server {
    pub fn start(data_dir: &std::path::Path) -> Server {
        Self::start_with(data_dir, &[])
    }

    /// Start with extra arguments.
    pub fn start_with(data_dir: &std::path::Path, extra: &[&str]) -> Server {
        Self::spawn_with(data_dir, extra).listening(Duration::from_secs(30))
    }

    /// Start with extra arguments, not waiting for it to serve.
    pub fn spawn_with(data_dir: &std::path::Path, extra: &[&str]) -> Starting {
        let mut child = Command::new(env!("CARGO_BIN_EXE_headneck"))
            .args(["--addr", "127.0.0.1:0", "--data-dir"])
            .arg(data_dir)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("binary starts");
        let stdout = child.stdout.take().unwrap();
        let (accepting, accepting_rx) = mpsc::channel();
        let (listening, listening_rx) = mpsc::channel();
        std::thread::spawn(move || {
            let addr_after = |line: &str, marker: &str| {
                let i = line.find(marker)?;
                let rest = line[i + marker.len()..].split_whitespace().next()?;
                Some(rest.trim_end_matches(':').to_string())
            };
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if let Some(addr) = addr_after(&line, "accepting on http://") {
                    let _ = accepting.send(addr);
                }
                if let Some(addr) = addr_after(&line, "listening on http://") {
                    let _ = listening.send(addr);
                }
            }
        });
        Starting {
            child: Some(child),
            accepting: accepting_rx,
            listening: listening_rx,
        }
    }

    /// One HTTP/1.1 request with a binary answer; returns (status, body).
    pub fn request_bytes(&self, method: &str, path: &str) -> (u16, Vec<u8>) {
        let mut s = TcpStream::connect(&self.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        write!(
            s,
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
            self.addr
        )
        .unwrap();
        let mut out = Vec::new();
        s.read_to_end(&mut out).unwrap();
        let status = std::str::from_utf8(&out[9..12]).unwrap().parse().unwrap();
        let at = out
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .map_or(out.len(), |i| i + 4);
        (status, out[at..].to_vec())
    }

    /// One HTTP/1.1 request; returns (status, body).
    pub fn request(&self, method: &str, path: &str, body: Option<&str>) -> (u16, String) {
        let mut s = TcpStream::connect(&self.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        let body = body.unwrap_or("");
        write!(
            s,
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            self.addr,
            body.len()
        )
        .unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).unwrap();
        let status = out[9..12].parse().unwrap();
        let body = out
            .split_once("\r\n\r\n")
            .map(|x| x.1.to_string())
            .unwrap_or_default();
        (status, body)
    }

    /// The value of the unlabelled series `name` in a `/metrics` scrape
    /// (0 where it is missing).
    pub fn scraped(&self, name: &str) -> f64 {
        let (st, text) = self.request("GET", "/metrics", None);
        assert_eq!(st, 200, "{text}");
        text.lines()
            .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.trim().parse().ok())
            .unwrap_or(0.0)
    }

    /// Poll until the scraped `name` is `value`, at most `within`.
    pub fn await_scraped(&self, name: &str, value: f64, within: Duration) {
        let t0 = Instant::now();
        loop {
            let now = self.scraped(name);
            if now == value {
                return;
            }
            assert!(
                t0.elapsed() < within,
                "{name} is {now}, not {value}, after {within:?}"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// `POST path` that must answer 202; the job's id.
    pub fn submit(&self, path: &str, body: &str) -> String {
        let (st, b) = self.request("POST", path, Some(body));
        assert_eq!(st, 202, "{b}");
        serde_json::from_str::<serde_json::Value>(&b).unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string()
    }

    /// `GET /v1/jobs/{id}`.
    pub fn job(&self, id: &str) -> serde_json::Value {
        let (st, b) = self.request("GET", &format!("/v1/jobs/{id}"), None);
        assert_eq!(st, 200, "{b}");
        serde_json::from_str(&b).unwrap()
    }

    /// Poll job `id` until it has `status`, at most `within`.
    pub fn wait_job(&self, id: &str, status: &str, within: Duration) -> serde_json::Value {
        let deadline = Instant::now() + within;
        loop {
            let j = self.job(id);
            if j["status"] == status {
                return j;
            }
            assert!(Instant::now() < deadline, "job {id} never {status}: {j}");
            std::thread::sleep(Duration::from_millis(25));
        }
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL, no cleanup.
    pub fn kill9(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    pub fn terminate(mut self) -> std::process::ExitStatus {
        let pid = self.child.id().to_string();
        Command::new("kill").args(["-TERM", &pid]).status().unwrap();
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            if let Some(st) = self.child.try_wait().unwrap() {
                return st;
            }
            assert!(
                Instant::now() < deadline,
                "server did not stop after SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
    }
}
