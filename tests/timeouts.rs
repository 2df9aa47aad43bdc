//! A request that outlives `--request-timeout-s` is answered 503 and its
//! computation stops: with one concurrency slot, the next request does not
//! wait for the abandoned one. (The bounds below are not timings: the
//! abandoned simulation would need hours, so any wait under a minute shows
//! it stopped.)

mod common;

use std::time::{Duration, Instant};

use common::{app_with, post};
use headneck::config::Limits;
use serde_json::json;

/// Limits under which [`endless_simulation`] runs until stopped: no step
/// cap, and a wall-time limit (which without cancellation would still end
/// it) far beyond the request timeouts used here.
fn endless_limits() -> Limits {
    Limits {
        max_integrator_steps: usize::MAX,
        max_sim_seconds: 120.0,
        ..Limits::default()
    }
}

/// An undamped neck rings forever: 10⁷ s of it is ~3·10⁹ steps, hours.
fn endless_simulation() -> serde_json::Value {
    json!({
        "joints": {"k_c7": 20, "k_oc": 30, "b_c7": 0, "b_oc": 0},
        "force": {"type": "half_sine", "peak": 150, "duration": 0.05},
        "duration": 10000000, "sample_rate": 0.0001
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn timed_out_simulation_stops_and_frees_its_slot() {
    let app = app_with(Limits {
        request_timeout_s: 1,
        max_concurrent: 1,
        ..endless_limits()
    });
    let endless = endless_simulation();
    let started = Instant::now();
    let r = post(&app, "/v1/simulations", &endless).await;
    let waited = started.elapsed();
    r.assert_problem(503, None);
    assert!(r.headers.contains_key("retry-after"));
    assert!(waited < Duration::from_secs(60), "timeout took {waited:?}");
    // The slot is free again within a poll interval of the integrator.
    let quick = json!({
        "joints": {"subject": 2, "activation": 1},
        "force": {"type": "half_sine", "peak": 150, "duration": 0.05},
        "duration": 0.1, "sample_rate": 1000
    });
    let started = Instant::now();
    let r = post(&app, "/v1/simulations", &quick).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let waited = started.elapsed();
    assert!(
        waited < Duration::from_secs(60),
        "the next request waited {waited:?}: the abandoned simulation kept its slot"
    );
}

/// Beyond `--max-in-flight`, a `/v1/*` request is answered 503 with
/// `Retry-After` at once (its body unread), while health and readiness
/// still answer; once the request in flight ends, the next is served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_beyond_the_in_flight_limit_are_shed() {
    let app = app_with(Limits {
        max_in_flight: 1,
        request_timeout_s: 2,
        ..endless_limits()
    });
    // Hours of work, cut by the 2 s timeout: in flight meanwhile.
    let endless = endless_simulation();
    let quick = json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0},
        "point": {"landmark": "com"}}]});
    let hold = || {
        let (app, endless) = (app.clone(), endless.clone());
        tokio::spawn(async move { post(&app, "/v1/simulations", &endless).await })
    };
    // Until the long one is admitted, a quick one may get in first (and
    // the long one is then the one shed: send it again).
    let t0 = Instant::now();
    let mut held = hold();
    let shed = loop {
        assert!(t0.elapsed() < Duration::from_secs(60), "never shed");
        if held.is_finished() {
            held.await.unwrap().assert_problem(503, None);
            held = hold();
        }
        let r = post(&app, "/v1/admittance", &quick).await;
        if r.status == 503 {
            break r;
        }
        assert_eq!(r.status, 200, "{}", r.text());
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    let p = shed.assert_problem(503, None);
    assert!(shed.headers.contains_key("retry-after"));
    assert!(
        p["detail"].as_str().unwrap().contains("--max-in-flight"),
        "{p}"
    );
    assert_eq!(common::get(&app, "/healthz").await.status, 200);
    assert_eq!(common::get(&app, "/readyz").await.status, 200);
    // The held request ends (its timeout); then the next is served.
    held.await.unwrap().assert_problem(503, None);
    let r = post(&app, "/v1/admittance", &quick).await;
    assert_eq!(r.status, 200, "{}", r.text());
}

/// A request that came on a spare connection (every one of
/// `--max-connections` open) is refused 503 with `Retry-After: 5` inside
/// the app's middleware (its request id set) unless it is a probe.
#[tokio::test]
async fn a_request_on_a_spare_connection_is_refused_unless_a_probe() {
    use axum::{body::Body, http::Request};
    use headneck::http::listen::SpareLane;
    use tower::ServiceExt;
    let app = common::app();
    let on_spare = |mut req: Request<Body>| {
        req.extensions_mut().insert(SpareLane);
        req
    };
    let req = Request::post("/v1/admittance")
        .header("content-type", "application/json")
        .body(Body::from(r#"{"cases":[]}"#))
        .unwrap();
    let res = app.clone().oneshot(on_spare(req)).await.unwrap();
    assert_eq!(res.status(), 503);
    assert_eq!(res.headers()["retry-after"], "5");
    assert!(res.headers().contains_key("x-request-id"));
    assert_eq!(res.headers()["content-type"], "application/problem+json");
    for path in ["/healthz", "/readyz", "/metrics", "/openapi.yaml"] {
        let req = Request::get(path).body(Body::empty()).unwrap();
        let res = app.clone().oneshot(on_spare(req)).await.unwrap();
        assert_eq!(res.status(), 200, "{path}");
    }
}
