//! `POST /v1/studies/activation` (paper Fig. 5a/b), synchronous and as a
//! job, and the first of the paper's activation trends.

mod common;

use std::time::{Duration, Instant};

use common::{app, app_with, get, post};
use headneck::config::Limits;
use serde_json::json;

/// Each distinct simulation runs once: relaxed and tensed are not run
/// again when they are among the levels (every study ran them twice), and
/// a repeated level or duration is answered from the same run. The count
/// answered (and the job threshold) is of simulations run.
#[tokio::test]
async fn a_study_runs_each_distinct_simulation_once() {
    let app = app();
    let study = |extra: serde_json::Value| {
        let mut b = json!({"impulse": 6, "durations": [0.005, 0.16], "subjects": [1, 2]});
        b.as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        b
    };
    let plain = post(&app, "/v1/studies/activation", &study(json!({}))).await;
    assert_eq!(plain.status, 200, "{}", plain.text());
    let plain = plain.json();
    // 2 subjects × 2 durations × levels 0 and 1 (it said 16).
    assert_eq!(plain["simulations"], 8, "{plain}");
    let half = post(
        &app,
        "/v1/studies/activation",
        &study(json!({"levels": [0.5]})),
    )
    .await
    .json();
    assert_eq!(half["simulations"], 12, "{half}");
    // Repeats: the same runs, answered at each entry, to the bit.
    let r = post(
        &app,
        "/v1/studies/activation",
        &study(json!({"levels": [1, 0, 1], "durations": [0.005, 0.16, 0.005]})),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert_eq!(v["simulations"], 8, "{v}");
    for key in ["peak_angular_velocity", "peak_angular_acceleration"] {
        for (l, want) in [(0, 1), (1, 0), (2, 1)] {
            for (d, from) in [(0, 0), (1, 1), (2, 0)] {
                assert_eq!(v[key][l][d], plain[key][want][from], "{key}[{l}][{d}]");
            }
        }
    }
    for key in ["reduction_velocity", "reduction_acceleration"] {
        assert_eq!(v[key], json!([plain[key][0], plain[key][1], plain[key][0]]));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn activation_study_sync_and_as_a_job() {
    let app = app_with(Limits {
        workers: 1,
        ..Limits::default()
    });
    let r = post(
        &app,
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": [0.005, 0.16], "subjects": [1, 2, 3, 4, 5]}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert_eq!(v["levels"], json!([0.0, 1.0]));
    assert_eq!(v["settings"]["gravity_preload"], true, "{v}");
    assert_eq!(v["settings"]["torso"], "sliding", "{v}");
    assert_eq!(v["peak_angular_velocity"].as_array().unwrap().len(), 2);
    assert_eq!(v["peak_angular_velocity"][0].as_array().unwrap().len(), 2);
    let red_v = v["reduction_velocity"].as_array().unwrap();
    let red_a = v["reduction_acceleration"].as_array().unwrap();
    // MODEL.md §8: at 6 N·s activation lowers the long impact's peak
    // velocity by > 25 %, and raises the 5 ms impact's peak acceleration.
    assert!(red_v[1].as_f64().unwrap() > 25.0, "{v}");
    assert!(red_a[0].as_f64().unwrap() < 0.0, "{v}");
    assert!(red_v[1].as_f64().unwrap() > red_v[0].as_f64().unwrap());
    // Explicit subject pairs and levels.
    let r = post(&app, "/v1/studies/activation", &json!({"impulse": 50, "durations": [0.02],
        "subjects": [{"relaxed": {"k_c7": 1, "k_oc": 1, "b_c7": 2, "b_oc": 1}, "tensed": {"k_c7": 20, "k_oc": 40, "b_c7": 3, "b_oc": 4}}],
        "levels": [0, 0.5, 1]})).await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(
        r.json()["peak_angular_acceleration"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    // A pair's sides are `<joints>` objects as anywhere (API.md): subject
    // 3 relaxed and tensed as a pair of `{subject, activation}` is subject
    // 3, to the bit.
    let study = |subjects: serde_json::Value| json!({"impulse": 6, "durations": [0.01, 0.05], "levels": [0, 0.25, 1], "subjects": subjects});
    let by_number = post(&app, "/v1/studies/activation", &study(json!([3]))).await;
    let by_pair = post(
        &app,
        "/v1/studies/activation",
        &study(json!([{"relaxed": {"subject": 3}, "tensed": {"subject": 3, "activation": 1}}])),
    )
    .await;
    assert_eq!(by_pair.status, 200, "{}", by_pair.text());
    for k in [
        "peak_angular_velocity",
        "peak_angular_acceleration",
        "reduction_velocity",
    ] {
        assert_eq!(by_pair.json()[k], by_number.json()[k], "{k}");
    }
    // Between activations 0.2 and 0.6 of subject 3: not subject 3's ends.
    let partial = post(
        &app,
        "/v1/studies/activation",
        &study(json!([{"relaxed": {"subject": 3, "activation": 0.2}, "tensed": {"subject": 3, "activation": 0.6}}])),
    )
    .await;
    assert_eq!(partial.status, 200, "{}", partial.text());
    assert_ne!(
        partial.json()["peak_angular_velocity"],
        by_number.json()["peak_angular_velocity"]
    );
    // A large study becomes a job with the same result shape.
    let durations: Vec<f64> = (1..=30).map(|i| i as f64 * 0.005).collect();
    let r = post(
        &app,
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": durations}),
    )
    .await;
    assert_eq!(r.status, 202, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    let deadline = Instant::now() + Duration::from_secs(120);
    let job = loop {
        let j = get(&app, &format!("/v1/jobs/{id}")).await.json();
        if j["status"] == "succeeded" || j["status"] == "failed" {
            break j;
        }
        assert!(Instant::now() < deadline, "{j}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(
        job["result"]["reduction_velocity"]
            .as_array()
            .unwrap()
            .len(),
        30
    );
    // Bad input names the field.
    for (body, field) in [
        (json!({"impulse": 0, "durations": [0.01]}), "/impulse"),
        (json!({"impulse": -6, "durations": [0.01]}), "/impulse"),
        (
            json!({"impulse": 6, "durations": [0.01, 0]}),
            "/durations/1",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [0]}),
            "/subjects/0",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "levels": [0.5, -0.1]}),
            "/levels/1",
        ),
        (json!({"impulse": 6, "durations": []}), "/durations"),
        (json!({"impulse": 6, "durations": [-0.01]}), "/durations/0"),
        // 6 N·s over 1 ns is a 9.4e9 N half-sine: beyond any blow (it
        // failed inside the study, at /durations, before the force bound
        // was checked here).
        (
            json!({"impulse": 6, "durations": [0.01, 1e-9]}),
            "/durations/1",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [7]}),
            "/subjects/0",
        ),
        // A subject's joints as an array of its six fields: read by
        // position before (serde_json::from_value), now refused.
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{
                "relaxed": [1, 1, 2, 1, null, null],
                "tensed": {"k_c7": 20, "k_oc": 40, "b_c7": 3, "b_oc": 4}}]}),
            "/subjects/0/relaxed",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "levels": [1.5]}),
            "/levels/0",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{"relaxed": {"k_c7": 1}}]}),
            "/subjects/0/relaxed/k_oc",
        ),
        // ... and the missing side is named too.
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{"relaxed": {"subject": 1}}]}),
            "/subjects/0/tensed",
        ),
        // A problem inside a side is named at its own field (it had been
        // "needs explicit {k_c7, …}" at the side).
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{
                "relaxed": {"k_c7": "stiff", "k_oc": 1, "b_c7": 2, "b_oc": 1},
                "tensed": {"subject": 2}}]}),
            "/subjects/0/relaxed/k_c7",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{
                "relaxed": {"subject": 2, "activation": 1.5}, "tensed": {"subject": 2}}]}),
            "/subjects/0/relaxed/activation",
        ),
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{
                "relaxed": {"subject": 2}, "tensed": {"subject": 2, "stiffness": 3}}]}),
            "/subjects/0/tensed/stiffness",
        ),
        // A key beside `relaxed` and `tensed` is refused, as in any body
        // (it had been ignored).
        (
            json!({"impulse": 6, "durations": [0.01], "subjects": [{
                "relaxed": {"subject": 2}, "tensed": {"subject": 2, "activation": 1},
                "medium": {"subject": 2, "activation": 0.5}}]}),
            "/subjects/0/medium",
        ),
    ] {
        post(&app, "/v1/studies/activation", &body)
            .await
            .assert_problem(422, Some(field));
    }
    // Every problem is named: a pair's extra key does not hide its side's
    // range error (each side judged on its own problems, not the
    // request's).
    let r = post(
        &app,
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": [0.01], "subjects": [{
            "relaxed": {"k_c7": -1, "k_oc": 1, "b_c7": 2, "b_oc": 1},
            "tensed": {"subject": 2}, "medium": {}}]}),
    )
    .await;
    r.assert_problem(422, Some("/subjects/0/medium"));
    r.assert_problem(422, Some("/subjects/0/relaxed/k_c7"));
    // A subject listed twice would count twice in the means: refused at
    // the repeat, naming the first (as numbers, or as explicit joints).
    let pair = json!({"relaxed": {"k_c7": 1, "k_oc": 1, "b_c7": 2, "b_oc": 1}, "tensed": {"k_c7": 20, "k_oc": 40, "b_c7": 3, "b_oc": 4}});
    for (subjects, field, says) in [
        (json!([1, 2, 1]), "/subjects/2", "repeats /subjects/0"),
        (json!([pair, 3, pair]), "/subjects/2", "repeats /subjects/0"),
        (json!([7, 4, 4]), "/subjects/2", "repeats /subjects/1"),
    ] {
        post(
            &app,
            "/v1/studies/activation",
            &json!({"impulse": 6, "durations": [0.01], "subjects": subjects}),
        )
        .await
        .assert_problem_says(field, says);
    }
    // Out-of-range durations and levels echo the value and the unit.
    post(
        &app,
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": [10]}),
    )
    .await
    .assert_problem_says("/durations/0", "(got 10): durations are seconds");
    post(
        &app,
        "/v1/studies/activation",
        &json!({"impulse": 6, "durations": [0.01], "levels": [0, 50]}),
    )
    .await
    .assert_problem_says("/levels/1", "(got 50): levels are fractions, not percent");
}

/// An impulse too small to move the head in floating point: the
/// reductions are undefined and answered `null`, not a number (found by
/// schemathesis).
#[tokio::test]
async fn vanishing_impulse_gives_null_reductions() {
    let app = app();
    let r = post(
        &app,
        "/v1/studies/activation",
        &json!({"impulse": 5e-324, "durations": [1.0]}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert_eq!(v["reduction_velocity"], json!([null]));
    assert_eq!(v["reduction_acceleration"], json!([null]));
}
