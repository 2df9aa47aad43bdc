//! Every request-body parser (JSON, CSV, multipart) and its validation,
//! through the real router: the first input byte picks the endpoint and
//! content type, the rest is the body. Any 5xx other than the job queue's
//! documented 503, or a panic, is a crash.
//!
//! `tools/fuzz.sh SECONDS` runs it from the seeds in `fuzz/seeds/bodies` (cargo-fuzz; the sanitizer-coverage flags need
//! `RUSTC_BOOTSTRAP=1` on a stable toolchain).

#![no_main]

use std::sync::OnceLock;

use axum::{Router, body::Body, http::Request};
use headneck::{
    config::Limits,
    http::{AppState, router},
};
use libfuzzer_sys::fuzz_target;
use tower::ServiceExt;

const TARGETS: [(&str, &str); 10] = [
    ("/v1/admittance", "application/json"),
    ("/v1/sweeps", "application/json"),
    ("/v1/profile-admittance", "application/json"),
    ("/v1/simulations", "application/json"),
    ("/v1/kinematics/metrics", "application/json"),
    ("/v1/kinematics/metrics", "text/csv"),
    ("/v1/studies/activation", "application/json"),
    ("/v1/fits", "application/json"),
    ("/v1/fits", "multipart/form-data; boundary=XyZ"),
    ("/v1/sweeps?format=csv", "application/json"),
];

fn app() -> &'static (tokio::runtime::Runtime, Router) {
    static APP: OnceLock<(tokio::runtime::Runtime, Router)> = OnceLock::new();
    APP.get_or_init(|| {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        let dir = std::env::temp_dir().join(format!("headneck-fuzz-{}", std::process::id()));
        // Small limits keep accepted inputs cheap. Queued fits do run, on the
        // one job worker, so their executors see fuzzed input too.
        let limits = Limits {
            max_grid_cells: 10_000,
            max_job_grid_cells: 10_000,
            max_samples: 10_000,
            max_sim_seconds: 0.2,
            max_integrator_steps: 20_000,
            max_batch: 200,
            max_queued: 1_000_000,
            workers: 1,
            ..Limits::default()
        };
        let app = rt.block_on(async { router(AppState::new(limits, dir).expect("state")) });
        (rt, app)
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, body)) = data.split_first() else {
        return;
    };
    let (path, content_type) = TARGETS[pick as usize % TARGETS.len()];
    let (rt, app) = app();
    let res = rt.block_on(async {
        app.clone()
            .oneshot(
                Request::post(path)
                    .header("content-type", content_type)
                    .body(Body::from(body.to_vec()))
                    .expect("request"),
            )
            .await
            .expect("infallible")
    });
    let status = res.status();
    let is_problem = res
        .headers()
        .get("content-type")
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if status.is_client_error() || status.is_server_error() {
        assert!(is_problem, "{path}: {status} without problem+json");
    }
    assert!(
        !status.is_server_error() || status.as_u16() == 503,
        "{path}: {status}"
    );
});
