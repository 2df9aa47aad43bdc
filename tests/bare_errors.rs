//! Regressions from the bad-input corpus (tools/reliability/bad_input.py):
//! rejections axum produces as bare text are problem+json too, and an
//! over-long fixed-size array names its field.

mod common;

use axum::{body::Body, http::Request};
use common::{app, app_with, get, post, send};
use headneck::config::Limits;
use serde_json::json;

#[tokio::test]
async fn path_and_body_limit_rejections_are_problems() {
    let app = app();
    get(&app, "/v1/jobs/%FF").await.assert_problem(400, None);
    get(
        &app,
        "/v1/jobs/00000000-0000-4000-8000-000000000000/result/%C0%AF",
    )
    .await
    .assert_problem(400, None);
    let small = app_with(Limits {
        max_body_bytes: 1024,
        ..Limits::default()
    });
    let csv = "t,angular_velocity\n".to_string() + &"0,0\n".repeat(1000);
    let r = send(
        &small,
        Request::post("/v1/kinematics/metrics")
            .header("content-type", "text/csv")
            .body(Body::from(csv))
            .unwrap(),
    )
    .await;
    let p = r.assert_problem(413, None);
    assert!(
        p["detail"].as_str().unwrap().contains("--max-body-bytes"),
        "{p}"
    );
}

#[tokio::test]
async fn too_long_fixed_arrays_name_the_field() {
    let app = app();
    let r = post(
        &app,
        "/v1/admittance",
        &json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0},
                           "point": {"landmark": "com"}, "direction": [-1, 0, 0]}]}),
    )
    .await;
    r.assert_problem(422, Some("/cases/0/direction"));
}
