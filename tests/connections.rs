//! The real binary's connection bounds: a connection that sends its
//! headers too slowly, or idles between requests, is closed after
//! `--header-timeout-s`; beyond `--max-connections` a new connection
//! serves probes only, and beyond `--probe-connections` more it waits
//! until one closes. (The deadlines below are liveness bounds, far above
//! the 1 s timeout, not timings.)

mod common;

use std::{
    io::{ErrorKind, Read, Write},
    net::TcpStream,
    time::{Duration, Instant},
};

use common::server::Server;

fn data_dir(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("headneck-{name}-{}", common::uuid_like()))
}

/// SIGTERM the server, which must exit cleanly; remove its data.
fn stop(server: Server, dir: &std::path::Path) {
    let status = server.terminate();
    assert!(status.success(), "exit status {status:?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Read until the server closes the connection (or the 60 s bound);
/// what it sent, and whether it closed.
fn read_until_closed(s: &mut TcpStream) -> (Vec<u8>, bool) {
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let mut out = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return (out, true),
            Ok(n) => out.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == ErrorKind::ConnectionReset => return (out, true),
            Err(_) => return (out, false),
        }
    }
}

/// Read a response's head (to its blank line), within 60 s.
fn read_head(s: &mut TcpStream) -> Vec<u8> {
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let mut out = Vec::new();
    let mut byte = [0u8; 1];
    while !out.ends_with(b"\r\n\r\n") {
        match s.read(&mut byte) {
            Ok(1) => out.push(byte[0]),
            other => panic!("response head cut short ({other:?}): {out:?}"),
        }
    }
    out
}

const HEALTHZ: &str = "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n";

#[test]
fn slow_headers_and_idle_connections_are_closed() {
    let dir = data_dir("slow-headers");
    let server = Server::start_with(&dir, &["--header-timeout-s", "1"]);
    // Half a request's headers, then nothing: closed, nothing answered.
    let mut slow = TcpStream::connect(&server.addr).unwrap();
    slow.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\n")
        .unwrap();
    let started = Instant::now();
    let (sent, closed) = read_until_closed(&mut slow);
    assert!(closed, "a half-sent request held its connection");
    assert!(
        sent.is_empty() || sent.starts_with(b"HTTP/1.1 408"),
        "{}",
        String::from_utf8_lossy(&sent)
    );
    eprintln!("half-sent headers closed after {:?}", started.elapsed());
    // One whole request, answered, then idle: closed too.
    let mut idle = TcpStream::connect(&server.addr).unwrap();
    idle.write_all(HEALTHZ.as_bytes()).unwrap();
    let (sent, closed) = read_until_closed(&mut idle);
    assert!(closed, "an idle keep-alive connection was kept");
    assert!(
        sent.starts_with(b"HTTP/1.1 200"),
        "{}",
        String::from_utf8_lossy(&sent)
    );
    // A connection that sent nothing at all: closed.
    let mut silent = TcpStream::connect(&server.addr).unwrap();
    assert!(
        read_until_closed(&mut silent).1,
        "a silent connection was kept"
    );
    // The server still serves, and counts only the connection asking
    // (the closed ones' tasks end just after they close: asked again).
    server.await_scraped(
        "headneck_http_connections_open",
        1.0,
        Duration::from_secs(5),
    );
    stop(server, &dir);
}

/// With `--max-connections` open, probes are served on a spare
/// connection and `/v1/*` there gets 503 at once; with the spares taken
/// too, a new connection waits until one closes.
#[test]
fn connections_beyond_the_cap_get_probes_only_then_wait() {
    let dir = data_dir("connection-cap");
    let server = Server::start_with(
        &dir,
        &[
            "--max-connections",
            "1",
            "--probe-connections",
            "1",
            "--header-timeout-s",
            "600",
        ],
    );
    // The one full connection, kept open (idle, well within its timeout).
    let mut held = TcpStream::connect(&server.addr).unwrap();
    held.write_all(HEALTHZ.as_bytes()).unwrap();
    let head = read_head(&mut held);
    assert!(head.starts_with(b"HTTP/1.1 200"));
    // The spare one: a probe is served, once (the connection is then
    // closed though the request asked to keep it), and an API request
    // refused at once.
    let mut probe = TcpStream::connect(&server.addr).unwrap();
    probe.write_all(HEALTHZ.as_bytes()).unwrap();
    let (sent, closed) = read_until_closed(&mut probe);
    let sent = String::from_utf8_lossy(&sent).to_lowercase();
    assert!(closed && sent.starts_with("http/1.1 200"), "{sent}");
    assert!(sent.contains("connection: close"), "{sent}");
    let (st, body) = server.request(
        "POST",
        "/v1/admittance",
        Some(r#"{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"com"}}]}"#),
    );
    assert_eq!(st, 503, "{body}");
    assert!(body.contains("--max-connections"), "{body}");
    assert!(body.contains("\"status\":503"), "problem+json: {body}");
    // The spare taken too (by a connection that sends nothing, well
    // within the spare's 5 s header timeout): the next waits in the
    // backlog.
    let spare = TcpStream::connect(&server.addr).unwrap();
    let mut waiting = TcpStream::connect(&server.addr).unwrap();
    waiting.write_all(HEALTHZ.as_bytes()).unwrap();
    waiting
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let mut buf = [0u8; 512];
    match waiting.read(&mut buf) {
        Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
        other => panic!("a connection beyond both caps was served: {other:?}"),
    }
    // Once the full one closes, the waiting one is served.
    drop(held);
    let head = read_head(&mut waiting);
    assert!(
        head.starts_with(b"HTTP/1.1 200"),
        "served once a connection closed: {}",
        String::from_utf8_lossy(&head)
    );
    drop((spare, waiting));
    stop(server, &dir);
}

/// A connection whose headers are half sent at the signal holds the stop
/// for `--shutdown-timeout-s` only (not its 600 s header timeout): the
/// process exits cleanly within `terminate`'s 20 s bound.
#[test]
fn a_half_sent_request_holds_the_stop_for_the_shutdown_timeout_only() {
    let dir = data_dir("drain");
    let server = Server::start_with(
        &dir,
        &["--shutdown-timeout-s", "1", "--header-timeout-s", "600"],
    );
    let mut half = TcpStream::connect(&server.addr).unwrap();
    half.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\n")
        .unwrap();
    // Let the server take the connection and its bytes before the signal.
    assert_eq!(server.request("GET", "/healthz", None).0, 200);
    stop(server, &dir);
    drop(half);
}
