//! Access control (bearer tokens), CORS and response compression.

mod common;

use axum::{Router, body::Body, http::Request};
use common::{get, send};
use headneck::{
    config::Limits,
    http::{AppState, access::Access, router},
};
use serde_json::json;

fn app(access: Access, cors: &[&str]) -> Router {
    let dir = std::env::temp_dir().join(format!("headneck-test-{}", common::uuid_like()));
    let cors: Vec<String> = cors.iter().map(|s| s.to_string()).collect();
    router(
        AppState::new(Limits::default(), dir)
            .unwrap()
            .with_access(access, &cors)
            .unwrap(),
    )
}

fn with_auth(path: &str, auth: &str) -> Request<Body> {
    Request::get(path)
        .header("authorization", auth)
        .body(Body::empty())
        .unwrap()
}

#[tokio::test]
async fn v1_needs_the_token_and_the_probes_stay_open() {
    let app = app(Access::new(Some("s3cret-token"), None, false).unwrap(), &[]);
    let r = get(&app, "/v1/presets").await;
    r.assert_problem(401, None);
    assert_eq!(r.headers["www-authenticate"], "Bearer realm=\"headneck\"");
    for bad in [
        "Bearer wrong",
        "Bearer s3cret-toke",
        "Bearer s3cret-tokenX",
        "Basic s3cret-token",
        "s3cret-token",
        "Bearer",
        "",
    ] {
        send(&app, with_auth("/v1/presets", bad))
            .await
            .assert_problem(401, None);
    }
    for good in [
        "Bearer s3cret-token",
        "bearer s3cret-token",
        "Bearer  s3cret-token ",
    ] {
        let r = send(&app, with_auth("/v1/presets", good)).await;
        assert_eq!(r.status, 200, "{good:?}: {}", r.text());
    }
    // POSTs too, before the body is looked at.
    let r = send(
        &app,
        Request::post("/v1/admittance")
            .header("content-type", "application/json")
            .body(Body::from("{not json"))
            .unwrap(),
    )
    .await;
    r.assert_problem(401, None);
    for open in ["/healthz", "/readyz", "/metrics", "/openapi.yaml"] {
        assert_eq!(get(&app, open).await.status, 200, "{open}");
    }
    // Unknown paths outside /v1 are 404 without a token, inside 401.
    assert_eq!(get(&app, "/nope").await.status, 404);
    assert_eq!(get(&app, "/v1/nope").await.status, 401);
}

#[tokio::test]
async fn metrics_can_require_the_token() {
    let app = app(Access::new(Some("m-token"), None, true).unwrap(), &[]);
    get(&app, "/metrics").await.assert_problem(401, None);
    assert_eq!(
        send(&app, with_auth("/metrics", "Bearer m-token"))
            .await
            .status,
        200
    );
    assert_eq!(get(&app, "/healthz").await.status, 200);
}

#[tokio::test]
async fn without_a_token_everything_is_open() {
    let app = app(Access::open(), &[]);
    assert_eq!(get(&app, "/v1/presets").await.status, 200);
}

#[tokio::test]
async fn cors_only_for_configured_origins() {
    let preflight = |origin: &str| {
        Request::options("/v1/admittance")
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .header(
                "access-control-request-headers",
                "content-type, authorization",
            )
            .body(Body::empty())
            .unwrap()
    };
    let app_cors = app(
        Access::new(Some("t0ken"), None, false).unwrap(),
        &["https://lab.example.org"],
    );
    let r = send(&app_cors, preflight("https://lab.example.org")).await;
    assert!(r.status.is_success(), "{}", r.status);
    assert_eq!(
        r.headers["access-control-allow-origin"],
        "https://lab.example.org"
    );
    let allowed = r.headers["access-control-allow-headers"]
        .to_str()
        .unwrap()
        .to_ascii_lowercase();
    assert!(allowed.contains("authorization"), "{allowed}");
    let r = send(&app_cors, preflight("https://elsewhere.example.com")).await;
    assert!(!r.headers.contains_key("access-control-allow-origin"));
    // A simple request from the allowed origin gets the header too.
    let r = send(
        &app_cors,
        Request::get("/healthz")
            .header("origin", "https://lab.example.org")
            .body(Body::empty())
            .unwrap(),
    )
    .await;
    assert_eq!(
        r.headers["access-control-allow-origin"],
        "https://lab.example.org"
    );
    // Default: no CORS at all.
    let app = app(Access::open(), &[]);
    let r = send(&app, preflight("https://lab.example.org")).await;
    assert!(!r.headers.contains_key("access-control-allow-origin"));
    assert!(
        AppState::new(
            Limits::default(),
            std::env::temp_dir().join(common::uuid_like())
        )
        .unwrap()
        .with_access(Access::open(), &["bad\norigin".to_string()])
        .is_err()
    );
}

#[tokio::test]
async fn large_text_is_gzipped_when_accepted_and_binary_is_not() {
    let app = app(Access::open(), &[]);
    let sweep = json!({"c7_deg": {"from": -10, "to": 10, "steps": 50},
                       "oc_deg": {"from": -10, "to": 10, "steps": 50},
                       "contact": {"point": {"landmark": "com"}}});
    let req = |accept: &str| {
        Request::post("/v1/sweeps")
            .header("content-type", "application/json")
            .header("accept", accept)
            .header("accept-encoding", "gzip")
            .body(Body::from(sweep.to_string()))
            .unwrap()
    };
    let r = send(&app, req("application/json")).await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.headers["content-encoding"], "gzip");
    let r = send(&app, req("application/x-npy")).await;
    assert_eq!(r.status, 200);
    assert!(!r.headers.contains_key("content-encoding"));
    // Without Accept-Encoding: plain.
    let r = send(
        &app,
        Request::post("/v1/sweeps")
            .header("content-type", "application/json")
            .body(Body::from(sweep.to_string()))
            .unwrap(),
    )
    .await;
    assert!(!r.headers.contains_key("content-encoding"));
    assert!(r.json()["fra"].is_array());
}
