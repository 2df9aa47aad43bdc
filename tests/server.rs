//! The real binary: starts on its defaults' shape, serves, shuts down
//! gracefully on SIGTERM with exit status 0.

mod common;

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
