//! `GET /v1/presets` and `POST /v1/admittance` through the real router.

mod common;

use common::{app, app_with, get, post, post_raw, send};
use headneck::{
    config::Limits,
    model::{
        Anatomy, AnatomyParams, Configuration, Direction, HeadPoint, Preset, Torso, admittance,
    },
};
use serde_json::{Value, json};

fn lib(anat: &Anatomy, c7: f64, oc: f64, p: HeadPoint, u: [f64; 2]) -> headneck::model::Admittance {
    admittance(
        anat,
        &Configuration::from_degrees(c7, oc),
        &p,
        &Direction::new(u[0], u[1]).unwrap(),
    )
    .unwrap()
}

fn assert_same(r: &Value, a: &headneck::model::Admittance) {
    // The service calls the same library function: bitwise equal.
    assert_eq!(r["fra"].as_f64().unwrap(), a.fra, "{r}");
    assert_eq!(r["fla"].as_f64().unwrap(), a.fla);
    assert_eq!(r["ratio"].as_f64(), a.ratio);
    assert_eq!(r["lambda_vw"][0].as_f64().unwrap(), a.lambda_vw.x);
    assert_eq!(r["lambda_vw"][1].as_f64().unwrap(), a.lambda_vw.y);
    assert_eq!(r["lambda_v"][0][1].as_f64().unwrap(), a.lambda_v[(0, 1)]);
    assert_eq!(r["lambda_v"][1][1].as_f64().unwrap(), a.lambda_v[(1, 1)]);
    assert_eq!(r["point_world"][0].as_f64().unwrap(), a.point_world.x);
    assert_eq!(r["point_world"][1].as_f64().unwrap(), a.point_world.y);
}

#[tokio::test]
async fn presets_list_models_subjects_and_landmarks() {
    let r = get(&app(), "/v1/presets").await;
    assert_eq!(r.status, 200);
    let v = r.json();
    let models = v["models"].as_array().unwrap();
    assert_eq!(models[0]["preset"], "human");
    assert_eq!(models[0]["head_mass"], 4.0);
    assert_eq!(models[0]["torso"], "sliding");
    assert_eq!(models[1]["preset"], "woodpecker");
    assert_eq!(models[1]["torso"], "fixed");
    assert_eq!(models[1]["head_inertia"], 1.25e-4);
    assert!(
        models[0]["landmarks"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l["name"] == "com")
    );
    let subjects = v["subjects"].as_array().unwrap();
    assert_eq!(subjects.len(), 5);
    assert_eq!(subjects[4]["tensed"]["k_oc"], 46.72);
    assert_eq!(subjects[0]["relaxed_vaf"], 90.6);
    assert_eq!(v["defaults"]["direction"], json!([-1.0, 0.0]));
    assert_eq!(v["limits"]["max_batch"], 100_000);
}

#[tokio::test]
async fn human_cases_in_every_point_form_equal_the_library() {
    let body = json!({"cases": [
        {"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}},
        {"configuration": {"c7_deg": 10, "oc_deg": -20}, "point": {"x": 0.09, "y": -0.07}, "direction": [-3, 1]},
        {"configuration": {"c7_deg": -15, "oc_deg": 5}, "point": {"rho": 0.1, "gamma_deg": -60}, "direction": [0, -2]},
        {"configuration": {"c7_deg": 30, "oc_deg": 30}, "point": {"landmark": "oc"}, "direction": [1, 0]}
    ]});
    let r = post(&app(), "/v1/admittance", &body).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let res = r.json()["results"].as_array().unwrap().clone();
    assert_eq!(res.len(), 4);
    let h = Anatomy::human();
    assert_same(&res[0], &lib(&h, 0.0, 0.0, HeadPoint::COM, [-1.0, 0.0]));
    assert_same(
        &res[1],
        &lib(
            &h,
            10.0,
            -20.0,
            HeadPoint { x: 0.09, y: -0.07 },
            [-3.0, 1.0],
        ),
    );
    assert_same(
        &res[2],
        &lib(
            &h,
            -15.0,
            5.0,
            HeadPoint::from_polar(0.1, (-60f64).to_radians()),
            [0.0, -2.0],
        ),
    );
    assert_same(
        &res[3],
        &lib(&h, 30.0, 30.0, HeadPoint { x: 0.0, y: -0.06 }, [1.0, 0.0]),
    );
    // Upright, force at the CoM pushing backward: the head tips backward
    // (positive FRA) and the point sits at (0, L + h).
    assert!(res[0]["fra"].as_f64().unwrap() > 0.0);
    assert_eq!(res[0]["point_world"], json!([0.0, 0.18]));
    let d = &res[1]["direction"];
    assert!((d[0].as_f64().unwrap() + 3.0 / 10f64.sqrt()).abs() < 1e-15);
}

#[tokio::test]
async fn woodpecker_and_custom_anatomies_equal_the_library() {
    let body = json!({"model": {"preset": "woodpecker"}, "cases": [
        {"configuration": {"c7_deg": 40, "oc_deg": -30}, "point": {"x": 0.03, "y": 0.0}}
    ]});
    let r = post(&app(), "/v1/admittance", &body).await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_same(
        &r.json()["results"][0],
        &lib(
            &Anatomy::woodpecker(),
            40.0,
            -30.0,
            HeadPoint { x: 0.03, y: 0.0 },
            [-1.0, 0.0],
        ),
    );

    let body = json!({"model": {"head_mass": 5.0, "upper_link_length": 0.07, "torso": "fixed", "neck_mass": 0},
        "cases": [{"configuration": {"c7_deg": 5, "oc_deg": 12}, "point": {"x": 0.1, "y": 0.02}, "direction": [-1, -0.5]}]});
    let r = post(&app(), "/v1/admittance", &body).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let anat = Anatomy::new(AnatomyParams {
        head_mass: 5.0,
        upper_link_length: 0.07,
        torso: Torso::Fixed,
        neck_mass: 0.0,
        ..Preset::Human.params()
    })
    .unwrap();
    assert_same(
        &r.json()["results"][0],
        &lib(
            &anat,
            5.0,
            12.0,
            HeadPoint { x: 0.1, y: 0.02 },
            [-1.0, -0.5],
        ),
    );
}

#[tokio::test]
async fn vertical_force_on_the_upright_column_has_a_null_ratio() {
    let body = json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}, "direction": [0, -1]}]});
    let r = post(&app(), "/v1/admittance", &body).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.json()["results"][0]["ratio"], Value::Null);
}

fn case() -> Value {
    json!({"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}})
}

/// Each bad input gets the right 4xx problem+json naming the field.
#[tokio::test]
async fn bad_inputs_are_problems_naming_the_field() {
    let app = app();
    let cases: Vec<(&str, Value, u16, Option<&str>)> = vec![
        (
            "zero direction",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}, "direction": [0, 0]}]}),
            422,
            Some("/cases/0/direction"),
        ),
        (
            "negative head mass",
            json!({"model": {"head_mass": -1}, "cases": [case()]}),
            422,
            Some("/model/head_mass"),
        ),
        (
            "zero body mass",
            json!({"model": {"body_mass": 0}, "cases": [case()]}),
            422,
            Some("/model/body_mass"),
        ),
        (
            "zero link length",
            json!({"model": {"lower_link_length": 0}, "cases": [case()]}),
            422,
            Some("/model/lower_link_length"),
        ),
        (
            "zero head inertia",
            json!({"model": {"head_inertia": 0.0}, "cases": [case()]}),
            422,
            Some("/model/head_inertia"),
        ),
        (
            "negative neck mass",
            json!({"model": {"neck_mass": -0.1}, "cases": [case()]}),
            422,
            Some("/model/neck_mass"),
        ),
        (
            "negative gravity",
            json!({"model": {"gravity": -9.81}, "cases": [case()]}),
            422,
            Some("/model/gravity"),
        ),
        (
            "unknown preset",
            json!({"model": {"preset": "giraffe"}, "cases": [case()]}),
            422,
            Some("/model/preset"),
        ),
        (
            "unknown torso",
            json!({"model": {"torso": "floating"}, "cases": [case()]}),
            422,
            Some("/model/torso"),
        ),
        (
            "string for number",
            json!({"cases": [{"configuration": {"c7_deg": "ten", "oc_deg": 0}, "point": {"landmark": "com"}}]}),
            422,
            Some("/cases/0/configuration/c7_deg"),
        ),
        ("missing cases", json!({"model": {}}), 422, Some("/cases")),
        (
            "missing oc_deg",
            json!({"cases": [{"configuration": {"c7_deg": 0}, "point": {"landmark": "com"}}]}),
            422,
            Some("/cases/0/configuration/oc_deg"),
        ),
        (
            "missing point",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}}]}),
            422,
            Some("/cases/0/point"),
        ),
        (
            "unknown field",
            json!({"cases": [case()], "modle": {}}),
            422,
            Some("/modle"),
        ),
        (
            "angle out of range",
            json!({"cases": [{"configuration": {"c7_deg": 190, "oc_deg": 0}, "point": {"landmark": "com"}}]}),
            422,
            Some("/cases/0/configuration/c7_deg"),
        ),
        (
            "unknown landmark",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "nose_tip_x"}}]}),
            422,
            Some("/cases/0/point/landmark"),
        ),
        (
            "two point forms",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"x": 0.1, "y": 0, "landmark": "com"}}]}),
            422,
            Some("/cases/0/point"),
        ),
        (
            "half a point",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"x": 0.1}}]}),
            422,
            Some("/cases/0/point/y"),
        ),
        (
            "negative rho",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"rho": -0.1, "gamma_deg": 0}}]}),
            422,
            Some("/cases/0/point/rho"),
        ),
        (
            "point in millimetres",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"x": 93, "y": -116}}]}),
            422,
            Some("/cases/0/point/x"),
        ),
        (
            "radius past overflow",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"rho": 1e308, "gamma_deg": 30}}]}),
            422,
            Some("/cases/0/point/rho"),
        ),
        (
            "short direction",
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}, "direction": [1]}]}),
            422,
            Some("/cases/0/direction"),
        ),
        ("empty batch", json!({"cases": []}), 422, Some("/cases")),
        (
            "cases not an array",
            json!({"cases": {"a": 1}}),
            422,
            Some("/cases"),
        ),
        ("body not an object", json!("text"), 422, Some("")),
    ];
    for (name, body, status, field) in cases {
        let r = post(&app, "/v1/admittance", &body).await;
        eprintln!("{name}: {}", r.text());
        r.assert_problem(status, field);
    }
    // A point's bound says what it is and why, and the value echoed stays
    // short (Rust prints 1e308 in full: 309 digits).
    let r = post(
        &app,
        "/v1/admittance",
        &json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"x": 1e308, "y": 0}}]}),
    )
    .await;
    r.assert_problem_says(
        "/cases/0/point/x",
        "±10 m of the head CoM (got 1e308): coordinates are metres",
    );
    // Every echoed number stays short, however large or small.
    for (body, field, shown) in [
        (
            json!({"model": {"head_mass": -1e300}, "cases": [case()]}),
            "/model/head_mass",
            "(got -1e300)",
        ),
        (
            json!({"model": {"gravity": -1e-300}, "cases": [case()]}),
            "/model/gravity",
            "(got -1e-300)",
        ),
        (
            json!({"cases": [{"configuration": {"c7_deg": 1e300, "oc_deg": 0}, "point": {"landmark": "com"}}]}),
            "/cases/0/configuration/c7_deg",
            "(got 1e300)",
        ),
        (
            json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"x": 0.093, "y": -116}}]}),
            "/cases/0/point/y",
            "(got -116)",
        ),
    ] {
        let r = post(&app, "/v1/admittance", &body).await;
        r.assert_problem_says(field, shown);
        assert!(r.text().len() < 600, "{}", r.text());
    }
    // Errors in several cases are all reported, each with its own pointer.
    let r = post(&app, "/v1/admittance", &json!({"cases": [case(),
        {"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}, "direction": [0, 0]},
        {"configuration": {"c7_deg": 0, "oc_deg": -200}, "point": {"landmark": "com"}}]})).await;
    r.assert_problem(422, Some("/cases/1/direction"));
    r.assert_problem(422, Some("/cases/2/configuration/oc_deg"));
}

#[tokio::test]
async fn unparseable_bodies_are_400() {
    let app = app();
    for (name, body) in [
        ("truncated", &b"{\"cases\": [{\"configuration\": {\"c7_deg\": 0"[..]),
        ("not json", b"hello"),
        ("binary", &[0xff, 0xfe, 0x00, 0x12][..]),
        ("NaN literal", b"{\"cases\": [{\"configuration\": {\"c7_deg\": NaN, \"oc_deg\": 0}, \"point\": {\"landmark\": \"com\"}}]}"),
        ("trailing garbage", b"{\"cases\": []} xyz"),
        ("empty", b""),
    ] {
        let r = post_raw(&app, "/v1/admittance", body.to_vec()).await;
        eprintln!("{name}: {}", r.text());
        r.assert_problem(400, None);
    }
    // A number too large for f64 is valid JSON but would be infinite: a
    // 422 at its field (API.md: non-finite numbers), never infinite, and
    // not a 400 calling the JSON invalid.
    for (body, field) in [
        (
            &b"{\"cases\": [{\"configuration\": {\"c7_deg\": 1e999, \"oc_deg\": 0}, \"point\": {\"landmark\": \"com\"}}]}"[..],
            "/cases/0/configuration/c7_deg",
        ),
        (
            &b"{\"cases\": [{\"configuration\": {\"c7_deg\": 0, \"oc_deg\": 0}, \"point\": {\"landmark\": \"com\"}, \"direction\": [-1, -1e400]}]}"[..],
            "/cases/0/direction/1",
        ),
    ] {
        let r = post_raw(&app, "/v1/admittance", body).await;
        r.assert_problem_says(field, "beyond a double's range");
    }
    // Out of range inside a body that is also malformed later: the
    // syntax error wins (400).
    let r = post_raw(
        &app,
        "/v1/admittance",
        &b"{\"cases\": [{\"configuration\": {\"c7_deg\": 1e999, \"oc_deg\": 0"[..],
    )
    .await;
    r.assert_problem(400, None);
    // Deep nesting stops at serde_json's recursion limit, with a 400; a
    // body that is a deep array is refused as an array (its syntax read
    // without recursion), never a stack overflow.
    let deep = |open: &str, close: &str| {
        format!(
            "{open}{}{}{close}",
            "[".repeat(100_000),
            "]".repeat(100_000)
        )
    };
    post_raw(
        &app,
        "/v1/kinematics/metrics",
        deep("{\"t\": [0, 0.001], \"linear_acceleration\": ", "}"),
    )
    .await
    .assert_problem(400, None);
    post_raw(&app, "/v1/admittance", deep("{\"cases\": ", "}"))
        .await
        .assert_problem(422, Some("/cases/0"));
    post_raw(&app, "/v1/admittance", deep("", ""))
        .await
        .assert_problem_says("", "not an array");
}

#[tokio::test]
async fn wrong_content_type_is_415() {
    let req = axum::http::Request::post("/v1/admittance")
        .header("content-type", "text/plain")
        .body(axum::body::Body::from("{}"))
        .unwrap();
    send(&app(), req).await.assert_problem(415, None);
    let req = axum::http::Request::post("/v1/admittance")
        .body(axum::body::Body::from("{}"))
        .unwrap();
    send(&app(), req).await.assert_problem(415, None);
}

/// A compressed body is refused by name, on every body-reading path
/// (JSON, CSV and multipart): it used to be parsed as its compressed
/// bytes and answered 400 "invalid UTF-8". `identity` is accepted.
#[tokio::test]
async fn content_encoded_bodies_are_415() {
    let app = app();
    let cases = [
        ("/v1/admittance", "application/json"),
        ("/v1/kinematics/metrics", "text/csv"),
        ("/v1/fits", "multipart/form-data; boundary=x"),
    ];
    // A compressed body with a wrong media type too: its 415 names the
    // coding, on each reader (JSON, the kinematics' JSON or CSV, the
    // fits' JSON or multipart).
    let cases = cases.into_iter().chain([
        ("/v1/simulations", "text/plain"),
        ("/v1/kinematics/metrics", "text/plain"),
        ("/v1/fits", "text/plain"),
    ]);
    for (path, ct) in cases {
        for coding in ["gzip", "identity, br"] {
            let req = axum::http::Request::post(path)
                .header("content-type", ct)
                .header("content-encoding", coding)
                .body(axum::body::Body::from(&b"\x1f\x8b\x08\x00"[..]))
                .unwrap();
            let r = send(&app, req).await;
            r.assert_problem(415, None);
            assert_eq!(
                r.headers
                    .get("accept-encoding")
                    .map(|v| v.to_str().unwrap()),
                Some("identity"),
                "{path} {coding}"
            );
            assert!(
                r.json()["detail"]
                    .as_str()
                    .unwrap()
                    .contains("Content-Encoding"),
                "{path} {coding}: {}",
                r.text()
            );
        }
    }
    let req = axum::http::Request::post("/v1/admittance")
        .header("content-type", "application/json")
        .header("content-encoding", "identity")
        .body(axum::body::Body::from(
            json!({"cases": [case()]}).to_string(),
        ))
        .unwrap();
    assert_eq!(send(&app, req).await.status, 200);
}

/// A body that is a JSON array is refused at `/` on every JSON path:
/// serde reads a struct's fields from an array by position, so
/// `[[0, 0.001], [1, 2]]` was a kinematics record's `t` and
/// `angular_velocity`. An unparseable array stays a 400.
#[tokio::test]
async fn array_bodies_are_refused_by_name() {
    let app = app();
    let bodies = [
        ("/v1/kinematics/metrics", "[[0, 0.001, 0.002], [1, 2, 3]]"),
        ("/v1/simulations", " [null, {\"subject\": 1}]"),
        ("/v1/admittance", "[[]]"),
        ("/v1/sweeps", "[]"),
        ("/v1/fits", "\n[]"),
    ];
    for (path, body) in bodies {
        let r = post_raw(&app, path, body).await;
        r.assert_problem_says("", "not an array");
    }
    post_raw(&app, "/v1/kinematics/metrics", "[[0, 1], [1, 2]")
        .await
        .assert_problem(400, None);
    // Nor is a nested object read from an array: `joints` as its six
    // fields, `initial` as its two (both were taken by position,
    // silently), a case as its first two fields (an "invalid length"
    // before).
    let sim = |joints: Value, initial: Value| {
        json!({"joints": joints, "initial": initial,
               "force": {"type": "half_sine", "peak": 100, "duration": 0.01},
               "duration": 0.05, "sample_rate": 1000})
    };
    let ok = sim(json!({"subject": 2}), json!({"c7_deg": 5, "oc_deg": 0}));
    assert_eq!(post(&app, "/v1/simulations", &ok).await.status, 200);
    for (body, field) in [
        (
            sim(json!([20, 30, 3, 3, null, null]), json!(null)),
            "/joints",
        ),
        (sim(json!({"subject": 2}), json!([5, 0])), "/initial"),
    ] {
        post(&app, "/v1/simulations", &body)
            .await
            .assert_problem_says(field, "invalid type: sequence");
    }
    let c = case();
    let positional = json!({"cases": [[c["configuration"], c["point"]]]});
    post(&app, "/v1/admittance", &positional)
        .await
        .assert_problem_says("/cases/0", "invalid type: sequence");
}

#[tokio::test]
async fn batch_and_body_limits() {
    let app = app_with(Limits {
        max_batch: 3,
        max_body_bytes: 2000,
        ..Limits::default()
    });
    let r = post(
        &app,
        "/v1/admittance",
        &json!({"cases": [case(), case(), case()]}),
    )
    .await;
    assert_eq!(r.status, 200);
    let r = post(
        &app,
        "/v1/admittance",
        &json!({"cases": [case(), case(), case(), case()]}),
    )
    .await;
    let p = r.assert_problem(422, Some("/cases"));
    assert!(p["detail"].as_str().unwrap().contains("limit of 3"), "{p}");
    let big = json!({"cases": vec![case(); 40]});
    let r = post(&app, "/v1/admittance", &big).await;
    let p = r.assert_problem(413, None);
    assert!(p["detail"].as_str().unwrap().contains("2000"), "{p}");
}

#[tokio::test]
async fn unknown_routes_and_methods_are_problems() {
    get(&app(), "/v1/nothing").await.assert_problem(404, None);
    get(&app(), "/v1/admittance")
        .await
        .assert_problem(405, None);
}

#[tokio::test]
async fn responses_carry_a_request_id() {
    let r = get(&app(), "/healthz").await;
    assert_eq!(r.status, 200);
    assert!(r.headers.get("x-request-id").is_some());
    let req = axum::http::Request::get("/healthz")
        .header("x-request-id", "abc-123")
        .body(axum::body::Body::empty())
        .unwrap();
    let r = send(&app(), req).await;
    assert_eq!(r.headers["x-request-id"], "abc-123");
}

#[tokio::test]
async fn health_readiness_and_metrics() {
    let app = app();
    assert_eq!(get(&app, "/healthz").await.json()["status"], "ok");
    assert_eq!(get(&app, "/readyz").await.json()["status"], "ok");
    post(&app, "/v1/admittance", &json!({"cases": [case()]})).await;
    let m = get(&app, "/metrics").await;
    assert_eq!(m.status, 200);
    assert!(m.content_type.starts_with("text/plain"));
    let text = m.text();
    assert!(
        text.lines()
            .any(|l| l.starts_with("headneck_http_requests_total")
                && l.contains("route=\"/v1/admittance\"")
                && l.contains("status=\"200\"")),
        "{text}"
    );
    assert!(
        text.contains("headneck_http_request_duration_seconds_bucket"),
        "{text}"
    );
    assert!(
        text.lines().any(|l| l.starts_with("headneck_jobs_queued ")),
        "{text}"
    );
}

#[tokio::test]
async fn readiness_fails_when_the_data_directory_is_unusable() {
    // A data directory under a regular file cannot be created: the state
    // (its job store) refuses to open.
    let file = std::env::temp_dir().join(format!("headneck-notadir-{}", common::uuid_like()));
    std::fs::write(&file, b"x").unwrap();
    assert!(headneck::http::AppState::new(Limits::default(), file.join("data")).is_err());
    std::fs::remove_file(&file).unwrap();
    // Opened, then the directory is replaced by a file: not ready.
    let dir = std::env::temp_dir().join(format!("headneck-gone-{}", common::uuid_like()));
    let app = headneck::http::router(
        headneck::http::AppState::new(Limits::default(), dir.clone()).unwrap(),
    );
    assert_eq!(get(&app, "/readyz").await.status, 200);
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::write(&dir, b"x").unwrap();
    let r = get(&app, "/readyz").await;
    r.assert_problem(503, None);
    assert!(r.headers.get("retry-after").is_some());
    std::fs::remove_file(dir).unwrap();
}

/// A 422 lists at most 100 field errors and counts the rest: 8 million
/// bad items answered a 750 MB body after 38 s.
#[tokio::test]
async fn a_422_lists_at_most_100_errors() {
    let case = json!({"configuration": {"c7_deg": 500, "oc_deg": 0}, "point": {"landmark": "com"}});
    let body = json!({"cases": vec![case; 300]});
    let p = post(&app(), "/v1/admittance", &body)
        .await
        .assert_problem(422, Some("/cases/0/configuration/c7_deg"));
    assert_eq!(p["errors"].as_array().unwrap().len(), 100, "{p}");
    assert_eq!(
        p["detail"],
        "100 fields are invalid" /* the batch stops judging at 100 */
    );
    // A study's over-long list is one error, its items not judged.
    let p = post(
        &app(),
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": vec![0.0; 5000]}),
    )
    .await
    .assert_problem(422, Some("/durations"));
    assert_eq!(p["errors"].as_array().unwrap().len(), 1, "{p}");
    assert_eq!(
        p["errors"][0]["message"],
        "needs 1 to 100 durations (got 5000)"
    );
    // Past the first 100, the rest are counted: 100 bad durations and 21
    // bad levels.
    let p = post(
        &app(),
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": vec![-1.0; 100], "levels": vec![2.0; 21]}),
    )
    .await
    .assert_problem(422, Some("/durations/0"));
    let errors = p["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 100, "{p}");
    assert_eq!(errors[99]["field"], "/durations/99", "{p}");
    assert_eq!(
        p["detail"],
        "121 fields are invalid; the first 100 are listed"
    );
}

/// Endpoints that answer JSON only say so: `?format=csv` is a 422 on
/// `?format`, an `Accept` refusing JSON a 406, an unknown query parameter
/// a 422 naming it (each answered a JSON 200 before, which a CSV-expecting
/// pipeline took as its table). `?format=json` and an `Accept` that takes
/// JSON at any weight are answered.
#[tokio::test]
async fn json_only_endpoints_refuse_other_encodings() {
    use axum::{
        body::Body,
        http::{Method, Request, header},
    };
    let app = app();
    let id = common::uuid_like();
    let admittance = json!({"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}}]}).to_string();
    let metrics = json!({"t": [0, 0.001, 0.002], "angular_velocity": [0, 1, 0]}).to_string();
    let study = json!({"impulse": 6, "durations": [0.01], "subjects": [1]}).to_string();
    let fit = json!({"trials": []}).to_string();
    let endpoints: Vec<(Method, String, Option<String>)> = vec![
        (Method::POST, "/v1/admittance".into(), Some(admittance)),
        (Method::POST, "/v1/kinematics/metrics".into(), Some(metrics)),
        (Method::POST, "/v1/studies/activation".into(), Some(study)),
        (Method::POST, "/v1/fits".into(), Some(fit)),
        (Method::GET, "/v1/presets".into(), None),
        (Method::GET, "/v1/jobs".into(), None),
        (Method::GET, format!("/v1/jobs/{id}"), None),
        (Method::DELETE, format!("/v1/jobs/{id}"), None),
    ];
    for (method, path, body) in &endpoints {
        let call = |query: &str, accept: Option<&str>| {
            let mut req = Request::builder()
                .method(method.clone())
                .uri(format!("{path}{query}"));
            if let Some(a) = accept {
                req = req.header(header::ACCEPT, a);
            }
            let req = match body {
                Some(b) => req
                    .header(header::CONTENT_TYPE, "application/json")
                    .body(Body::from(b.clone())),
                None => req.body(Body::empty()),
            };
            send(&app, req.unwrap())
        };
        let what = format!("{method} {path}");
        call("?format=csv", None)
            .await
            .assert_problem_says("?format", "`csv` is not offered here; choose one of json");
        call("?colour=red", None)
            .await
            .assert_problem(422, Some("?colour"));
        for accept in ["text/csv", "image/png, text/*", "application/json;q=0, */*"] {
            let r = call("", Some(accept)).await;
            assert_eq!(r.status, 406, "{what} Accept: {accept}: {}", r.text());
        }
        // The encoding is judged on the request's head, before the body:
        // a body that is not even JSON still gets the 406.
        if body.is_some() {
            let req = Request::builder()
                .method(method.clone())
                .uri(path.as_str())
                .header(header::ACCEPT, "text/csv")
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from("{not json"))
                .unwrap();
            let r = send(&app, req).await;
            assert_eq!(r.status, 406, "{what} with a bad body: {}", r.text());
        }
        // Taken: JSON asked for, or acceptable at some weight, answers
        // exactly what a request with neither answers. (The job id is
        // unknown and the fit has no trials: those answer their own 404
        // and 422, past the encoding.)
        let plain = call("", None).await;
        assert_ne!(plain.status.as_u16(), 500, "{what}: {}", plain.text());
        for (query, accept) in [
            ("?format=json", None),
            ("", Some("text/csv, application/json;q=0.1")),
            ("", Some("*/*")),
            ("", Some("application/*")),
        ] {
            let r = call(query, accept).await;
            assert_eq!(
                (r.status, r.text()),
                (plain.status, plain.text()),
                "{what}{query} Accept {accept:?}"
            );
            assert!(
                r.content_type.contains("json"),
                "{what}: {}",
                r.content_type
            );
        }
    }
}

/// Endpoints of several encodings judge `?format` and `Accept` on the
/// request's head too, before the body: a body that was not JSON answered
/// 400 where the `Accept` refused every encoding offered.
#[tokio::test]
async fn multi_encoding_endpoints_judge_the_encoding_before_the_body() {
    use axum::{
        body::Body,
        http::{Request, header},
    };
    let app = app();
    // With an encoding each knows but does not offer (sweeps offer all).
    for (path, unoffered) in [
        ("/v1/sweeps", None),
        ("/v1/simulations", Some("npy")),
        ("/v1/profile-admittance", Some("png")),
    ] {
        let call = |query: &str, accept: &str| {
            let req = Request::post(format!("{path}{query}"))
                .header(header::ACCEPT, accept)
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from("{not json"))
                .unwrap();
            send(&app, req)
        };
        let r = call("", "image/gif").await;
        assert_eq!(r.status, 406, "{path}: {}", r.text());
        call("?format=gif", "*/*")
            .await
            .assert_problem(422, Some("?format"));
        if let Some(f) = unoffered {
            let r = call(&format!("?format={f}"), "*/*").await;
            assert_eq!(r.status, 422, "{path} ?format={f}: {}", r.text());
            assert!(r.text().contains("is not offered here"), "{}", r.text());
        }
        // An acceptable encoding reaches the body, which is refused.
        assert_eq!(call("", "*/*").await.status, 400, "{path}");
    }
}
