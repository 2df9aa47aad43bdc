//! Helpers shared by the HTTP tests: the real router driven in process.
#![allow(dead_code)]

pub mod server;

use axum::{
    Router,
    body::Body,
    http::{Request, StatusCode, header},
};
use http_body_util::BodyExt;
use serde_json::Value;
use tower::ServiceExt;

use headneck::{
    config::Limits,
    http::{AppState, router},
};

/// The application with default limits and a temporary data directory.
pub fn app() -> Router {
    app_with(Limits::default())
}

/// The application with the given limits.
pub fn app_with(limits: Limits) -> Router {
    let dir = std::env::temp_dir().join(format!("headneck-test-{}", uuid_like()));
    router(AppState::new(limits, dir).expect("test state opens"))
}

/// A unique name per call (process id + counter + time).
pub fn uuid_like() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    format!(
        "{}-{}-{t}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// A loopback port nothing listens on (bound, then closed): connections
/// to it are refused until someone binds it.
pub fn closed_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A response: status, content type, body bytes.
pub struct Reply {
    pub status: StatusCode,
    pub content_type: String,
    pub body: Vec<u8>,
    pub headers: axum::http::HeaderMap,
}

impl Reply {
    /// The body as JSON (panics if it is not).
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "body is not JSON ({e}): {}",
                String::from_utf8_lossy(&self.body)
            )
        })
    }

    /// The body as text.
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    /// Assert this is a problem+json with `status` naming `field` among its
    /// errors (or, for `field == None`, any problem).
    /// [`Self::assert_problem`] with a 422 naming `field`, whose message
    /// for that field contains `hint`.
    pub fn assert_problem_says(&self, field: &str, hint: &str) {
        let p = self.assert_problem(422, Some(field));
        let msg = p["errors"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|e| e["field"] == field)
            .and_then(|e| e["message"].as_str())
            .unwrap_or_default();
        assert!(msg.contains(hint), "{field}: {msg:?} lacks {hint:?}");
    }

    pub fn assert_problem(&self, status: u16, field: Option<&str>) -> Value {
        assert_eq!(self.status.as_u16(), status, "body: {}", self.text());
        assert_eq!(
            self.content_type,
            "application/problem+json",
            "body: {}",
            self.text()
        );
        let p = self.json();
        assert_eq!(p["status"], status);
        for k in ["type", "title", "detail"] {
            assert!(p[k].is_string(), "problem lacks {k}: {p}");
        }
        if let Some(field) = field {
            let fields: Vec<&str> = p["errors"]
                .as_array()
                .unwrap_or_else(|| panic!("no errors array: {p}"))
                .iter()
                .map(|e| e["field"].as_str().unwrap())
                .collect();
            assert!(
                fields.contains(&field),
                "expected field {field}, got {fields:?}: {p}"
            );
        }
        p
    }
}

/// Send a request.
pub async fn send(app: &Router, req: Request<Body>) -> Reply {
    let res = app.clone().oneshot(req).await.expect("infallible");
    let status = res.status();
    let headers = res.headers().clone();
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string();
    let body = res.into_body().collect().await.unwrap().to_bytes().to_vec();
    Reply {
        status,
        content_type,
        body,
        headers,
    }
}

/// GET a path.
pub async fn get(app: &Router, path: &str) -> Reply {
    send(app, Request::get(path).body(Body::empty()).unwrap()).await
}

/// POST raw bytes as JSON.
pub async fn post_raw(app: &Router, path: &str, body: impl Into<Body>) -> Reply {
    send(
        app,
        Request::post(path)
            .header(header::CONTENT_TYPE, "application/json")
            .body(body.into())
            .unwrap(),
    )
    .await
}

/// POST a JSON value.
pub async fn post(app: &Router, path: &str, body: &Value) -> Reply {
    post_raw(app, path, serde_json::to_vec(body).unwrap()).await
}

/// A synthetic fit trial as API JSON: the model's own response (human,
/// upright, force at the CoM pushing backward) to a half-sine of `peak` N
/// over `pulse` s, recorded for `record` s at `rate` Hz.
pub fn synthetic_trial(
    joints: headneck::model::JointParams,
    peak: f64,
    pulse: f64,
    record: f64,
    rate: f64,
) -> Value {
    use headneck::{
        model::{Anatomy, Configuration, Direction, HeadPoint},
        sim::{ForceProfile, ImpactSpec, Setup, simulate},
    };
    let tr = simulate(
        &ImpactSpec::new(
            Setup::at_rest(
                Anatomy::human(),
                joints,
                Configuration::default(),
                HeadPoint::COM,
            ),
            ForceProfile::half_sine(peak, pulse, 0.0, Direction::BACKWARD).unwrap(),
            record,
            rate,
        ),
        &|| false,
    )
    .unwrap();
    serde_json::json!({"force": {"type": "half_sine", "peak": peak, "duration": pulse},
           "measured": {"t": tr.t, "angular_velocity": tr.angular_velocity}})
}

/// A fit that would compute for many minutes: 1000 generations of 256
/// candidates, each simulating four 3 s trials (about 1 s a generation in
/// an optimised build). For tests that a stop stops it: one that did not
/// would outlast any of their deadlines.
pub fn endless_fit_body() -> Value {
    let tensed = headneck::model::Subject::get(2).unwrap().tensed;
    let trials: Vec<Value> = [(150.0, 0.06), (200.0, 0.08), (120.0, 0.05), (180.0, 0.07)]
        .iter()
        .map(|&(peak, dur)| synthetic_trial(tensed, peak, dur, 3.0, 500.0))
        .collect();
    serde_json::json!({"trials": trials, "seed": 3,
           "options": {"population": 256, "generations": 1000}})
}

/// A fit request over three laboratory trials of subject 1 tensed
/// (150/180/200 N half-sines of 60/70/80 ms, 0.5 s records at 1 kHz),
/// population 16, `generations` generations.
pub fn lab_fit_body(generations: u32, seed: u64) -> String {
    let tensed = headneck::model::Subject::get(1).unwrap().tensed;
    let trials: Vec<Value> = [(150.0, 0.06), (180.0, 0.07), (200.0, 0.08)]
        .iter()
        .map(|&(peak, dur)| synthetic_trial(tensed, peak, dur, 0.5, 1000.0))
        .collect();
    serde_json::json!({"trials": trials, "seed": seed,
           "options": {"population": 16, "generations": generations}})
    .to_string()
}
