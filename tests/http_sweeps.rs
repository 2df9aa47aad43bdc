//! `POST /v1/sweeps` and `POST /v1/profile-admittance` through the router.

mod common;

use common::{app, app_with, post, post_raw, send};
use headneck::config::Limits;
use headneck::model::BuiltinProfile;
use serde_json::{Value, json};

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

#[tokio::test]
async fn point_grid_equals_the_admittance_endpoint_cell_by_cell() {
    let app = app();
    let point = json!({"x": 0.09, "y": -0.1});
    let body = json!({"c7_deg": {"from": -10, "to": 10, "steps": 5}, "oc_deg": {"from": 20, "to": -20, "steps": 7},
        "contact": {"point": point}, "direction": [-1, 0.2]});
    let r = post(&app, "/v1/sweeps", &body).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let g = r.json();
    let c7: Vec<f64> = g["c7_deg"].as_array().unwrap().iter().map(f).collect();
    let oc: Vec<f64> = g["oc_deg"].as_array().unwrap().iter().map(f).collect();
    assert_eq!(c7, vec![-10.0, -5.0, 0.0, 5.0, 10.0]);
    assert_eq!(oc.first(), Some(&20.0));
    assert_eq!(
        oc.last(),
        Some(&-20.0),
        "from > to is allowed: the axis descends"
    );
    let mut cases = Vec::new();
    for a in &c7 {
        for b in &oc {
            cases.push(json!({"configuration": {"c7_deg": a, "oc_deg": b}, "point": point, "direction": [-1, 0.2]}));
        }
    }
    let one = post(&app, "/v1/admittance", &json!({"cases": cases}))
        .await
        .json();
    for (i, _) in c7.iter().enumerate() {
        for (j, _) in oc.iter().enumerate() {
            let cell = &one["results"][i * oc.len() + j];
            for key in ["fra", "fla", "ratio"] {
                let (a, b) = (f(&g[key][i][j]), f(&cell[key]));
                // The grid builds θ+φ by angle addition, the endpoint by
                // sin/cos of the sum: round-off only.
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1e-9),
                    "{key} at ({i},{j}): {a} vs {b}"
                );
            }
        }
    }
    let s = &g["summary"];
    assert!(f(&s["min_abs_fra"]["fra"]).abs() <= f(&s["max_abs_fra"]["fra"]).abs());
    assert_eq!(g["settings"]["contact"], "point");
}

#[tokio::test]
async fn plane_grid_equals_a_brute_force_contact_search() {
    let app = app();
    let presets = common::get(&app, "/v1/presets").await.json();
    let face: Vec<[f64; 2]> = presets["profiles"][0]["vertices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| [f(&v[0]), f(&v[1])])
        .collect();
    let body = json!({"c7_deg": {"from": -10, "to": 10, "steps": 11}, "oc_deg": {"from": -10, "to": 10, "steps": 11},
        "contact": {"plane": {"normal": [-2, 0]}, "profile": "human_face"}});
    let g = post(&app, "/v1/sweeps", &body).await.json();
    assert_eq!(
        g["settings"]["direction"],
        json!([-1.0, 0.0]),
        "direction defaults to the normal"
    );
    let mut contacts = std::collections::BTreeSet::new();
    for i in 0..11 {
        for j in 0..11 {
            let (c7, oc) = (f(&g["c7_deg"][i]), f(&g["oc_deg"][j]));
            // Brute force: world x of every vertex through the admittance
            // endpoint; the contact is the most anterior (min p·n, n = −x).
            let cases: Vec<Value> = face
                .iter()
                .map(|v| json!({"configuration": {"c7_deg": c7, "oc_deg": oc}, "point": {"x": v[0], "y": v[1]}}))
                .collect();
            let res = post(&app, "/v1/admittance", &json!({"cases": cases}))
                .await
                .json();
            let res = res["results"].as_array().unwrap();
            let best = (0..res.len()).fold(0, |b, k| {
                if -f(&res[k]["point_world"][0]) < -f(&res[b]["point_world"][0]) {
                    k
                } else {
                    b
                }
            });
            let got = &g["contact"][i][j];
            assert_eq!([f(&got[0]), f(&got[1])], face[best], "cell ({c7}, {oc})");
            let want = f(&res[best]["fra"]);
            assert!((f(&g["fra"][i][j]) - want).abs() <= 1e-12 * want.abs().max(1e-9));
            contacts.insert(best);
        }
    }
    // The grid crosses the chin ↔ forehead boundary: both ends of the face
    // are contacted (human_face: chin is vertex 15, forehead 4–6).
    assert!(
        contacts.iter().any(|&k| k >= 15) && contacts.iter().any(|&k| (4..=6).contains(&k)),
        "{contacts:?}"
    );
}

#[tokio::test]
async fn encodings() {
    let app = app();
    let body = json!({"c7_deg": {"from": -10, "to": 10, "steps": 3}, "oc_deg": {"from": -5, "to": 5, "steps": 4},
        "contact": {"plane": {"normal": [-1, 0]}}});
    let r = post_raw(
        &app,
        "/v1/sweeps?format=csv",
        serde_json::to_vec(&body).unwrap(),
    )
    .await;
    assert_eq!(r.status, 200);
    assert!(r.content_type.starts_with("text/csv"));
    let text = r.text();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "c7_deg,oc_deg,fra,fla,ratio,contact_x,contact_y");
    assert_eq!(lines.len(), 1 + 12);
    let r = post_raw(
        &app,
        "/v1/sweeps?format=npy&field=fla",
        serde_json::to_vec(&body).unwrap(),
    )
    .await;
    assert_eq!(r.status, 200);
    assert_eq!(&r.body[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&r.body[10..]);
    assert!(header.contains("'shape': (3, 4)"), "{header}");
    assert_eq!(
        (r.body.len() - 128) / 8,
        12,
        "12 little-endian f64 after a 128-byte header"
    );
    let r = post_raw(
        &app,
        "/v1/sweeps?format=svg",
        serde_json::to_vec(&body).unwrap(),
    )
    .await;
    assert_eq!(r.content_type, "image/svg+xml");
    assert!(r.text().contains("<svg"));
    let req = axum::http::Request::post("/v1/sweeps")
        .header("content-type", "application/json")
        .header("accept", "image/png")
        .body(axum::body::Body::from(serde_json::to_vec(&body).unwrap()))
        .unwrap();
    let r = send(&app, req).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.content_type, "image/png");
    assert_eq!(&r.body[..8], b"\x89PNG\r\n\x1a\n");
    let req = axum::http::Request::post("/v1/sweeps")
        .header("content-type", "application/json")
        .header("accept", "application/xml")
        .body(axum::body::Body::from(serde_json::to_vec(&body).unwrap()))
        .unwrap();
    send(&app, req).await.assert_problem(406, None);
}

/// One axis holds at most 10⁶ steps (every angle is listed in the result,
/// a job's too: a 1 × 20 000 000 job grid had been accepted, 400 MB of
/// JSON read whole on every `GET /v1/jobs/{id}`), while any grid up to
/// 10⁶ cells stays answerable (API.md).
#[tokio::test]
async fn an_axis_holds_at_most_a_million_steps() {
    let app = app_with(Limits::default());
    let point = json!({"point": {"landmark": "com"}});
    for (c7, oc, field) in [
        (1, 1_000_001, "/oc_deg/steps"),
        (20_000_000, 1, "/c7_deg/steps"),
    ] {
        let axis = |n: i64| {
            if n == 1 {
                json!({"from": 0, "to": 0, "steps": 1})
            } else {
                json!({"from": -90, "to": 90, "steps": n})
            }
        };
        post(
            &app,
            "/v1/sweeps",
            &json!({"c7_deg": axis(c7), "oc_deg": axis(oc), "contact": point}),
        )
        .await
        .assert_problem_says(field, "steps an axis may have");
    }
}

#[tokio::test]
async fn sweep_bad_inputs_name_the_field() {
    let app = app_with(Limits {
        max_grid_cells: 10_000,
        max_job_grid_cells: 10_000,
        ..Limits::default()
    });
    let ok_range = json!({"from": -10, "to": 10, "steps": 5});
    let point = json!({"point": {"landmark": "com"}});
    let cases: Vec<(&str, Value, &str, &str)> = vec![
        (
            "steps 0",
            json!({"c7_deg": {"from": 0, "to": 1, "steps": 0}, "oc_deg": ok_range, "contact": point}),
            "",
            "/c7_deg/steps",
        ),
        (
            "negative steps",
            json!({"c7_deg": ok_range, "oc_deg": {"from": 0, "to": 1, "steps": -3}, "contact": point}),
            "",
            "/oc_deg/steps",
        ),
        (
            "steps over limit",
            json!({"c7_deg": {"from": 0, "to": 1, "steps": 20000}, "oc_deg": ok_range, "contact": point}),
            "",
            "/c7_deg/steps",
        ),
        (
            "cells over limit",
            json!({"c7_deg": {"from": 0, "to": 1, "steps": 101}, "oc_deg": {"from": 0, "to": 1, "steps": 100}, "contact": point}),
            "",
            "/c7_deg/steps",
        ),
        (
            // Named at the longer axis: the one to shorten.
            "cells over limit, oc the longer axis",
            json!({"c7_deg": {"from": 0, "to": 1, "steps": 2}, "oc_deg": {"from": 0, "to": 1, "steps": 9000}, "contact": point}),
            "",
            "/oc_deg/steps",
        ),
        (
            // It answered [5, 5, 5] in JSON and a 500 as a heatmap.
            "an axis repeating one angle",
            json!({"c7_deg": ok_range, "oc_deg": {"from": 5, "to": 5, "steps": 3}, "contact": point}),
            "",
            "/oc_deg/steps",
        ),
        (
            "an axis repeating one angle, as a heatmap",
            json!({"c7_deg": {"from": 5, "to": 5, "steps": 2}, "oc_deg": ok_range, "contact": point}),
            "?format=png",
            "/c7_deg/steps",
        ),
        (
            "points closer than the grid resolves",
            json!({"c7_deg": ok_range, "oc_deg": {"from": 5, "to": 5.000000000000001, "steps": 3}, "contact": point}),
            "?format=svg",
            "/oc_deg/steps",
        ),
        (
            "angle out of range",
            json!({"c7_deg": {"from": -200, "to": 1, "steps": 3}, "oc_deg": ok_range, "contact": point}),
            "",
            "/c7_deg/from",
        ),
        (
            "empty profile",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": []}}),
            "",
            "/contact/profile",
        ),
        (
            "one-vertex profile",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": [[0.1, 0.0]]}}),
            "",
            "/contact/profile",
        ),
        (
            "degenerate profile",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": [[0.1, 0.0], [0.1, 0.0]]}}),
            "",
            "/contact/profile",
        ),
        (
            "bad vertex",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": [[0.1, 0.0], [0.1]]}}),
            "",
            "/contact/profile/1",
        ),
        (
            "profile in millimetres",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": [[93.0, -116.0], [88.0, -86.0]]}}),
            "",
            "/contact/profile",
        ),
        (
            "point beyond 10 m",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"point": {"x": 1e308, "y": 0}}}),
            "",
            "/contact/point/x",
        ),
        (
            "unknown profile",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": "elephant"}}),
            "",
            "/contact/profile",
        ),
        (
            "zero normal",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [0, 0]}}}),
            "",
            "/contact/plane/normal",
        ),
        (
            "point and plane",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"point": {"landmark": "com"}, "plane": {"normal": [-1, 0]}}}),
            "",
            "/contact",
        ),
        (
            "no contact",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {}}),
            "",
            "/contact",
        ),
        (
            "profile with point",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"point": {"landmark": "com"}, "profile": "human_face"}}),
            "",
            "/contact/profile",
        ),
        (
            "zero direction",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": point, "direction": [0, 0]}),
            "",
            "/direction",
        ),
        (
            "missing oc_deg",
            json!({"c7_deg": ok_range, "contact": point}),
            "",
            "/oc_deg",
        ),
        (
            "unknown field name",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": point}),
            "?format=npy&field=speed",
            "?field",
        ),
        (
            "unknown format",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": point}),
            "?format=xlsx",
            "?format",
        ),
        (
            "unknown query parameter",
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": point}),
            "?colour=red",
            "?colour",
        ),
    ];
    for (name, body, query, field) in cases {
        let r = post(&app, &format!("/v1/sweeps{query}"), &body).await;
        eprintln!("{name}: {}", r.text());
        r.assert_problem(422, Some(field));
    }
    // A range as `[from, to]` or a contact as a landmark name is answered
    // with the object's shape (serde alone said "expected a JSON object
    // with 3 elements").
    let shapes = [
        (
            json!({"c7_deg": [-40, 40], "oc_deg": ok_range, "contact": point}),
            "/c7_deg",
            r#"{"from": -40, "to": 40, "steps": 81}"#,
        ),
        (
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": "com"}),
            "/contact",
            r#"{"plane": {"normal": [-1, 0]}}"#,
        ),
        (
            json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": "vertical"}}),
            "/contact/plane",
            r#"{"normal": [-1, 0]}"#,
        ),
    ];
    for (body, field, hint) in shapes {
        post(&app, "/v1/sweeps", &body)
            .await
            .assert_problem_says(field, hint);
    }
    post(
        &app,
        "/v1/sweeps",
        &json!({"c7_deg": ok_range, "oc_deg": {"from": 5, "to": 5, "steps": 3}, "contact": point}),
    )
    .await
    .assert_problem_says(
        "/oc_deg/steps",
        "from and to are both 5°: 3 steps would repeat one angle; use steps 1",
    );
    // One step cannot include two different ends: `to` would be dropped
    // unseen.
    post(
        &app,
        "/v1/sweeps",
        &json!({"c7_deg": {"from": -10, "to": 10, "steps": 1}, "oc_deg": ok_range, "contact": point}),
    )
    .await
    .assert_problem_says(
        "/c7_deg/steps",
        "1 step is one angle, so it cannot include both ends -10° and 10°: set to = from, or steps ≥ 2",
    );
    post(
        &app,
        "/v1/sweeps",
        &json!({"c7_deg": ok_range, "oc_deg": {"from": 3, "to": 2, "steps": 1}, "contact": point}),
    )
    .await
    .assert_problem_says(
        "/oc_deg/steps",
        "1 step is one angle, so it cannot include both ends 3° and 2°: set to = from, or steps ≥ 2",
    );
    // One step at one angle is a grid of one row.
    let r = post(
        &app,
        "/v1/sweeps",
        &json!({"c7_deg": {"from": 5, "to": 5, "steps": 1}, "oc_deg": ok_range, "contact": point}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["c7_deg"], json!([5.0]));
    // A profile vertex beyond the bound is refused in the words a point
    // gets (one check, `model::check_coordinate`), naming the vertex and
    // its coordinate.
    post(
        &app,
        "/v1/sweeps",
        &json!({"c7_deg": ok_range, "oc_deg": ok_range, "contact": {"plane": {"normal": [-1, 0]}, "profile": [[0.09, -0.1], [0.08, -86.0]]}}),
    )
    .await
    .assert_problem_says(
        "/contact/profile",
        "vertex 1 y must be within ±10 m of the head CoM (got -86): coordinates are metres",
    );
}

#[tokio::test]
async fn profile_admittance_finds_the_minimum_and_encodes() {
    let app = app();
    let body = json!({"configuration": {"c7_deg": 0, "oc_deg": 0}, "profile": "human_face", "samples": 50});
    let r = post(&app, "/v1/profile-admittance", &body).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 50);
    let k = v["min_abs_fra"].as_u64().unwrap() as usize;
    assert!(
        pts.iter()
            .all(|p| f(&p["fra"]).abs() >= f(&pts[k]["fra"]).abs())
    );
    // Fig. 4a: an optimal contact height with minimal FRA between the
    // forehead (positive, tips back) and the chin (negative, tips forward).
    assert!(f(&pts[0]["fra"]) > 0.0 && f(&pts[49]["fra"]) < 0.0);
    assert!(k > 0 && k < 49);
    assert!((f(&pts[0]["arc_length"])).abs() < 1e-15);
    // Samples equally spaced along the arc: their arc lengths are k·L/49
    // along the polyline (not sums of chords between samples, which cut
    // its corners), and one sample is the midpoint at L/2.
    let face = BuiltinProfile::HumanFace.profile();
    let total = face.length();
    for (k, p) in pts.iter().enumerate() {
        let want = total * k as f64 / 49.0;
        assert!((f(&p["arc_length"]) - want).abs() < 1e-15, "{k}: {p}");
    }
    let one = post(
        &app,
        "/v1/profile-admittance",
        &json!({"configuration": {"c7_deg": 5, "oc_deg": -5}, "samples": 1}),
    )
    .await
    .json();
    assert_eq!(f(&one["points"][0]["arc_length"]), 0.5 * total);
    // Default sampling: the profile's vertices.
    let r = post(
        &app,
        "/v1/profile-admittance",
        &json!({"configuration": {"c7_deg": 5, "oc_deg": -5}}),
    )
    .await
    .json();
    assert_eq!(r["profile"], "human_face");
    assert_eq!(r["points"].as_array().unwrap().len(), 20);
    let r = post(&app, "/v1/profile-admittance?format=csv", &body).await;
    assert!(
        r.text()
            .starts_with("arc_length,head_x,head_y,world_x,world_y,fra,fla,ratio\n")
    );
    assert_eq!(r.text().lines().count(), 51);
    let r = post(&app, "/v1/profile-admittance?format=svg", &body).await;
    assert_eq!(r.content_type, "image/svg+xml");
    // A user profile (a helmet shell) and the woodpecker's beak.
    let r = post(
        &app,
        "/v1/profile-admittance",
        &json!({"configuration": {"c7_deg": 0, "oc_deg": 0},
        "profile": [[0.12, 0.12], [0.14, 0.0], [0.12, -0.12]]}),
    )
    .await
    .json();
    assert_eq!(r["profile"], "custom");
    let r = post(
        &app,
        "/v1/profile-admittance",
        &json!({"model": {"preset": "woodpecker"},
        "configuration": {"c7_deg": 30, "oc_deg": -41}}),
    )
    .await
    .json();
    assert_eq!(r["profile"], "woodpecker_beak");
}

#[tokio::test]
async fn profile_admittance_bad_inputs() {
    let app = app();
    for (body, query, field) in [
        (
            json!({"configuration": {"c7_deg": 0, "oc_deg": 0}, "samples": 0}),
            "",
            "/samples",
        ),
        (
            json!({"configuration": {"c7_deg": 0, "oc_deg": 0}, "samples": 10_000_000}),
            "",
            "/samples",
        ),
        (
            json!({"configuration": {"c7_deg": 0, "oc_deg": 0}, "profile": [[0, 0]]}),
            "",
            "/profile",
        ),
        (
            json!({"configuration": {"c7_deg": 0, "oc_deg": 0}, "direction": [0, 0]}),
            "",
            "/direction",
        ),
        (
            json!({"configuration": {"c7_deg": 0}}),
            "",
            "/configuration/oc_deg",
        ),
        (
            json!({"configuration": {"c7_deg": 0, "oc_deg": 0}}),
            "?format=npy",
            "?format",
        ),
    ] {
        let r = post(&app, &format!("/v1/profile-admittance{query}"), &body).await;
        r.assert_problem(422, Some(field));
    }
}
