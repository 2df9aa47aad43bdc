//! Background fits over HTTP: submission, progress and result, listing,
//! cancellation, queue-full and retention behaviour, bad input.

mod common;

use std::time::{Duration, Instant};

use common::{app_with, get, post, send};
use headneck::{config::Limits, model::Subject};
use serde_json::{Value, json};

/// A synthetic trial of subject 2 tensed (0.3 s at 500 Hz).
fn trial(peak: f64, dur: f64) -> Value {
    common::synthetic_trial(Subject::get(2).unwrap().tensed, peak, dur, 0.3, 500.0)
}

fn fit_body(generations: u32) -> Value {
    json!({"trials": [trial(150.0, 0.06), trial(200.0, 0.08)], "seed": 3,
           "options": {"population": 8, "generations": generations}})
}

async fn wait_for(app: &axum::Router, id: &str, done: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let j = get(app, &format!("/v1/jobs/{id}")).await.json();
        if done(&j) {
            return j;
        }
        assert!(Instant::now() < deadline, "job {id} did not get there: {j}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn limits(workers: usize, max_queued: usize) -> Limits {
    Limits {
        workers,
        max_queued,
        ..Limits::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fit_runs_to_a_result() {
    let app = app_with(limits(1, 8));
    let r = post(&app, "/v1/fits", &fit_body(3)).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let job = r.json();
    let id = job["id"].as_str().unwrap().to_string();
    assert_eq!(r.headers["location"], format!("/v1/jobs/{id}").as_str());
    assert_eq!(job["kind"], "fit");
    let done = wait_for(&app, &id, |j| {
        j["status"] == "succeeded" || j["status"] == "failed"
    })
    .await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["progress"], 1.0);
    let res = &done["result"];
    // The model choices are stated (MODEL.md §3), as a simulation's are.
    assert_eq!(
        res["settings"],
        json!({"gravity": 9.81, "gravity_preload": true, "torso": "sliding",
               "point": [0.0, 0.0], "initial_deg": [0.0, 0.0]}),
        "{res}"
    );
    assert_eq!(res["vaf"].as_array().unwrap().len(), 2);
    assert!(res["mean_vaf"].as_f64().unwrap() > 50.0, "{res}");
    assert_eq!(res["parameters"].as_array().unwrap().len(), 4);
    assert!(res["joints"]["b_c7"].is_number());
    assert!(res["evaluations"].as_u64().unwrap() >= 8 * 4);
    // The search (population 8, each generation, the local stage's first
    // point) and the intervals counted apart. The trials are noise-free
    // (simulated at the truth): the residuals are the integrator's error,
    // so the intervals are the Gauss–Newton ones at its floor (the
    // Jacobian's 4 evaluations and the finer re-simulation), not
    // profiled, and hold the truth.
    let profiled = res["interval_evaluations"].as_u64().unwrap();
    let searched = res["evaluations"].as_u64().unwrap().checked_sub(profiled);
    let generations = res["generations"].as_u64().unwrap();
    assert!(
        searched.is_some_and(|s| s > 8 * (generations + 1)) && profiled == 4 + 1,
        "{res}"
    );
    assert_eq!(res["intervals"], "integration_error", "{res}");
    // The global stage's best only: this budget (population 8 over 3
    // generations, at most 32 evaluations) gets no further starts by
    // default (one per 120; an explicit number below). The list of other
    // minima they reached (the HTTP case with one is in
    // `tests/fit_recovery.rs`), the cost rise that judges them, whether
    // an interval was widened to hold one.
    assert_eq!(res["local_starts"], 1, "{res}");
    assert!(res["other_minima"].is_array(), "{res}");
    assert!(
        res["interval_cost_rise"].as_f64().is_some_and(|x| x > 0.0),
        "{res}"
    );
    assert!(
        res["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["widened"].is_boolean()),
        "{res}"
    );
    assert!(
        res["integration_error_rms"]
            .as_f64()
            .is_some_and(|e| e > 0.0 && e < 1e-4),
        "{res}"
    );
    let truth = Subject::get(2).unwrap().tensed;
    for (prm, t) in res["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .zip([truth.k_c7, truth.k_oc, truth.b_c7, truth.b_oc])
    {
        let (lo, hi) = (prm["interval"][0].as_f64(), prm["interval"][1].as_f64());
        assert!(
            lo.is_some_and(|lo| lo <= t) && hi.is_some_and(|hi| t <= hi),
            "{prm} against {t}"
        );
    }
    // Listed, with a status filter.
    let l = get(&app, "/v1/jobs?status=succeeded&limit=10").await.json();
    assert_eq!(l["total"], 1);
    assert_eq!(l["jobs"][0]["id"], id.as_str());
    assert_eq!(get(&app, "/v1/jobs?status=queued").await.json()["total"], 0);
    // Cancelling a finished job is a conflict.
    let r = send(
        &app,
        axum::http::Request::delete(format!("/v1/jobs/{id}"))
            .body(axum::body::Body::empty())
            .unwrap(),
    )
    .await;
    r.assert_problem(409, None);
    // An explicit number of further starts is run whatever the budget.
    let mut body = fit_body(3);
    body["options"]["local_starts"] = json!(2);
    let id = post(&app, "/v1/fits", &body).await.json()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let done = wait_for(&app, &id, |j| {
        j["status"] == "succeeded" || j["status"] == "failed"
    })
    .await;
    assert_eq!(done["result"]["local_starts"], 3, "{done}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancellation_queue_full_and_unknown_ids() {
    let app = app_with(limits(1, 1));
    let long = post(&app, "/v1/fits", &common::endless_fit_body())
        .await
        .json();
    let long_id = long["id"].as_str().unwrap().to_string();
    wait_for(&app, &long_id, |j| j["status"] == "running").await;
    let queued = post(&app, "/v1/fits", &fit_body(1000)).await;
    assert_eq!(queued.status, 202);
    let queued_id = queued.json()["id"].as_str().unwrap().to_string();
    // The queue holds one job: the next submission is refused.
    let full = post(&app, "/v1/fits", &fit_body(3)).await;
    full.assert_problem(503, None);
    assert!(full.headers.get("retry-after").is_some());
    // Cancel the queued job at once, and the running one.
    let del = |id: String| {
        axum::http::Request::delete(format!("/v1/jobs/{id}"))
            .body(axum::body::Body::empty())
            .unwrap()
    };
    let c = send(&app, del(queued_id.clone())).await;
    assert_eq!(c.status, 200);
    assert_eq!(c.json()["status"], "cancelled");
    let c = send(&app, del(long_id.clone())).await;
    assert_eq!(c.json()["status"], "cancelled");
    // The worker lets go of it: a new job starts running on the one
    // worker long before the cancelled fit could have finished (minutes;
    // wait_for gives up after 120 s). The latency is printed, not bounded.
    let t0 = Instant::now();
    let next = post(&app, "/v1/fits", &fit_body(3)).await.json();
    let next_id = next["id"].as_str().unwrap().to_string();
    wait_for(&app, &next_id, |j| j["status"] != "queued").await;
    println!("the next job started {:?} after the cancel", t0.elapsed());
    assert_eq!(
        get(&app, &format!("/v1/jobs/{long_id}")).await.json()["status"],
        "cancelled"
    );
    get(&app, "/v1/jobs/00000000-0000-0000-0000-000000000000")
        .await
        .assert_problem(404, None);
    send(&app, del("nope".into()))
        .await
        .assert_problem(404, None);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn finished_jobs_are_deleted_after_the_retention() {
    let app = app_with(Limits {
        job_retention_hours: 1.0 / 3600.0,
        ..limits(1, 8)
    });
    let id = post(&app, "/v1/fits", &fit_body(1)).await.json()["id"]
        .as_str()
        .unwrap()
        .to_string();
    wait_for(&app, &id, |j| j["status"] == "succeeded").await;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if get(&app, &format!("/v1/jobs/{id}")).await.status == 404 {
            break;
        }
        assert!(Instant::now() < deadline, "job kept past a 1 s retention");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn multipart_trials_as_csv() {
    let app = app_with(limits(1, 8));
    let t = trial(180.0, 0.07);
    let ts = t["measured"]["t"].as_array().unwrap();
    let w = t["measured"]["angular_velocity"].as_array().unwrap();
    let mut csv = String::from("t,force_x,force_y,angular_velocity\n");
    for (i, (a, b)) in ts.iter().zip(w).enumerate() {
        let time = a.as_f64().unwrap();
        let f = if time <= 0.07 {
            -180.0 * (std::f64::consts::PI * time / 0.07).sin()
        } else {
            0.0
        };
        let _ = i;
        csv.push_str(&format!("{time},{f},0,{}\n", b.as_f64().unwrap()));
    }
    let boundary = "XyZ";
    let body = format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"trial\"; filename=\"a.csv\"\r\nContent-Type: text/csv\r\n\r\n{csv}\r\n\
         --{boundary}\r\nContent-Disposition: form-data; name=\"settings\"\r\nContent-Type: application/json\r\n\r\n{{\"seed\": 5, \"options\": {{\"population\": 8, \"generations\": 2}}}}\r\n--{boundary}--\r\n"
    );
    let upload = |body: String| {
        axum::http::Request::post("/v1/fits")
            .header(
                "content-type",
                format!("multipart/form-data; boundary={boundary}"),
            )
            .body(axum::body::Body::from(body))
            .unwrap()
    };
    let fit = async |body: String| {
        let r = send(&app, upload(body)).await;
        assert_eq!(r.status, 202, "{}", r.text());
        let id = r.json()["id"].as_str().unwrap().to_string();
        wait_for(&app, &id, |j| {
            j["status"] == "succeeded" || j["status"] == "failed"
        })
        .await
    };
    let done = fit(body.clone()).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    // The same trial tab-separated is taken alike (same seed: same fit).
    let tabbed = fit(body.replace(&csv, &csv.replace(',', "\t"))).await;
    for k in ["joints", "cost", "evaluations", "vaf"] {
        assert_eq!(tabbed["result"][k], done["result"][k], "{k}: {tabbed}");
    }
    // A CSV without the required columns, one with a bad cell, and one
    // with a decimal comma.
    for (bad, field, says) in [
        (
            body.replace("t,force_x,force_y,angular_velocity", "t,fx,fy,w"),
            "/trials/0/force_x",
            "lacks the `force_x` column",
        ),
        (
            body.replacen("\n0.002,", "\n0.002x,", 1),
            "/trials/0/t/1",
            "`0.002x` is not a finite number",
        ),
        (
            body.replace(
                &csv,
                &csv.replace(',', ";").replacen("\n0.002;", "\n0,002;", 1),
            ),
            "/trials/0/t/1",
            "decimal comma; write a decimal point (`0.002`)",
        ),
    ] {
        send(&app, upload(bad))
            .await
            .assert_problem_says(field, says);
    }
    // What the fit's own checks find is named as the upload wrote it: a
    // CSV column and row, not the JSON object the trial became
    // (`/trials/0/measured/t/5`), and a time out of order once, not also
    // as the trace force's (`/trials/0/force/t`).
    let in_ms: String = csv
        .lines()
        .enumerate()
        .map(|(row, line)| match line.split_once(',') {
            Some((t, rest)) if row > 0 => {
                format!("{},{rest}\n", t.parse::<f64>().unwrap() * 1000.0)
            }
            _ => format!("{line}\n"),
        })
        .collect();
    let last = csv.lines().count() - 2;
    let still: String = csv
        .lines()
        .enumerate()
        .map(|(row, line)| match line.rsplit_once(',') {
            Some((rest, _)) if row > 0 => format!("{rest},0\n"),
            _ => format!("{line}\n"),
        })
        .collect();
    let unloaded: String = csv
        .lines()
        .enumerate()
        .map(|(row, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            if row > 0 {
                format!("{},0,0,{}\n", cells[0], cells[3])
            } else {
                format!("{line}\n")
            }
        })
        .collect();
    for (bad, field, says) in [
        (
            body.replacen("\n0.01,", "\n0.008,", 1),
            "/trials/0/t/5".to_string(),
            "CSV line 7: times must be strictly increasing",
        ),
        // Blank lines are skipped but counted, as an editor counts them.
        (
            body.replacen("\n0.01,", "\n\n\n0.008,", 1),
            "/trials/0/t/5".to_string(),
            "CSV line 9: times must be strictly increasing",
        ),
        (
            body.replace(&csv, &in_ms),
            format!("/trials/0/t/{last}"),
            "ends by 10 s",
        ),
        (
            body.replace(&csv, &still),
            "/trials/0/angular_velocity".to_string(),
            "is all zero",
        ),
        (
            body.replace(&csv, &unloaded),
            "/trials/0/force_x".to_string(),
            "force_x and force_y: is zero at every sample",
        ),
        (
            body.replace(&csv, &csv.replacen("\n", "\n0,0,0,0\n", 1)),
            "/trials/0/t/1".to_string(),
            "CSV line 3: times must be strictly increasing",
        ),
    ] {
        let r = send(&app, upload(bad)).await;
        r.assert_problem_says(&field, says);
        assert_eq!(
            r.json()["errors"].as_array().unwrap().len(),
            1,
            "{}",
            r.text()
        );
    }
    // Too many trials, one of them also bad: both said (the count is no
    // column of a trial).
    let part = |csv: &str| {
        format!(
            "--{boundary}\r\nContent-Disposition: form-data; name=\"trial\"; filename=\"a.csv\"\r\nContent-Type: text/csv\r\n\r\n{csv}\r\n"
        )
    };
    let mut many: String = (0..21)
        .map(|k| {
            if k == 1 {
                part(&csv.replacen("\n0.01,", "\n0.008,", 1))
            } else {
                part(&csv)
            }
        })
        .collect();
    many.push_str(&format!("--{boundary}--\r\n"));
    let r = send(&app, upload(many)).await;
    r.assert_problem_says("/trials", "21 trials; at most 20");
    r.assert_problem_says("/trials/1/t/5", "CSV line 7");
    assert_eq!(
        r.json()["errors"].as_array().unwrap().len(),
        2,
        "{}",
        r.text()
    );
    // The settings part is read as a JSON body is: fields inside it are
    // JSON pointers (they read `/options.generations`), a key given twice
    // is refused (the last one won), and so is a second settings part (it
    // replaced the first).
    let settings = r#"{"seed": 5, "options": {"population": 8, "generations": 2}}"#;
    for (replacement, field, says) in [
        (
            r#"{"seed": 5, "options": {"population": 8, "generations": "2"}}"#.to_string(),
            "/options/generations",
            "invalid type",
        ),
        (
            r#"{"seed": 5, "options": {"population": 8, "generations": 2, "generations": 3}}"#
                .to_string(),
            "/options/generations",
            "duplicate field `generations`",
        ),
        (
            format!(
                "{settings}\r\n--{boundary}\r\nContent-Disposition: form-data; name=\"settings\"\r\n\r\n{settings}"
            ),
            "/settings",
            "given twice",
        ),
    ] {
        send(&app, upload(body.replace(settings, &replacement)))
            .await
            .assert_problem_says(field, says);
    }
    // An unparseable settings part is a 400 naming the part (it said "the
    // body is not valid JSON", of a multipart body).
    let r = send(&app, upload(body.replace(settings, r#"{"seed": 5,"#))).await;
    let p = r.assert_problem(400, None);
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .starts_with("the `settings` part is not valid JSON"),
        "{p}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fit_bad_inputs_name_the_field() {
    let app = app_with(limits(1, 8));
    let good = fit_body(3);
    let mut mismatched = good.clone();
    mismatched["trials"][0]["measured"]["angular_velocity"] = json!([0.1, 0.2]);
    let mut backwards = good.clone();
    backwards["trials"][0]["measured"]["t"][3] = json!(0.0);
    let mut bounds = good.clone();
    bounds["bounds"] = json!({"k": [10, 1]});
    // A record in ms: the last sample at 300 "s" (each of some 2 000
    // simulations would run 1 000 times a laboratory record's span).
    let mut in_ms = good.clone();
    let t: Vec<f64> = in_ms["trials"][0]["measured"]["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() * 1000.0)
        .collect();
    let in_ms_field = format!("/trials/0/measured/t/{}", t.len() - 1);
    in_ms["trials"][0]["measured"]["t"] = json!(t);
    // A load starting after the 0.3 s measurement (60 ms sent as 60).
    let mut late = good.clone();
    late["trials"][1]["force"]["start"] = json!(60);
    // A direction with a trace force was taken and ignored (a simulation
    // refuses it).
    let mut traced = good.clone();
    traced["trials"][1]["force"] =
        json!({"type": "trace", "t": [0, 0.01, 0.02], "fx": [0, -100, 0], "fy": [0, 0, 0]});
    traced["trials"][1]["direction"] = json!([1, 0]);
    // A zero load was fitted (to a random candidate, VAF 0).
    let mut zero = good.clone();
    zero["trials"][0]["force"] =
        json!({"type": "trace", "t": [0, 0.01, 0.02], "fx": [0, 0, 0], "fy": [0, 0, 0]});
    for (body, field) in [
        (zero, "/trials/0/force"),
        (traced, "/trials/1/direction"),
        (late, "/trials/1/force/start"),
        (json!({"trials": []}), "/trials"),
        (mismatched, "/trials/0/measured/angular_velocity"),
        (backwards, "/trials/0/measured/t/3"),
        (in_ms, in_ms_field.as_str()),
        (bounds, "/bounds/k"),
        (
            json!({"trials": [trial(150.0, 0.06)], "options": {"population": 2}}),
            "/options/population",
        ),
        (
            json!({"trials": [trial(150.0, 0.06)], "options": {"local_starts": 33}}),
            "/options/local_starts",
        ),
        (
            json!({"trials": [trial(150.0, 0.06)], "options": {"local_starts": -1}}),
            "/options/local_starts",
        ),
        // Seeds past 2^53 - 1 would not read back exactly in JavaScript.
        (
            json!({"trials": [trial(150.0, 0.06)], "seed": 9_007_199_254_740_992_u64}),
            "/seed",
        ),
        (
            json!({"trials": [trial(150.0, 0.06)], "seed": u64::MAX}),
            "/seed",
        ),
        (json!({"trials": [trial(150.0, 0.06)], "seed": -1}), "/seed"),
        (
            json!({"trials": [trial(150.0, 0.06)], "bounds": {"k": [0, 1e300]}}),
            "/bounds/k",
        ),
        (
            json!({"trials": [{"force": {"type": "half_sine", "peak": 1, "duration": 0.01}}]}),
            "/trials/0/measured",
        ),
    ] {
        post(&app, "/v1/fits", &body)
            .await
            .assert_problem(422, Some(field));
    }
    // A record of 10 s (its last time a sum of steps, an ulp past 10) is
    // taken; just past it, not.
    for (end, taken) in [(10.0, true), (10.0 + 2e-15, true), (10.01, false)] {
        let mut body = fit_body(1);
        let t: Vec<f64> = (0..=150).map(|i| end * i as f64 / 150.0).collect();
        body["trials"][0]["measured"]["t"] = json!(t);
        let r = post(&app, "/v1/fits", &body).await;
        if taken {
            assert_eq!(r.status, 202, "{end}: {}", r.text());
            let id = r.json()["id"].as_str().unwrap().to_string();
            let del = axum::http::Request::delete(format!("/v1/jobs/{id}"))
                .body(axum::body::Body::empty())
                .unwrap();
            send(&app, del).await;
        } else {
            r.assert_problem_says("/trials/0/measured/t/150", "ends by 10 s");
        }
    }
    get(&app, "/v1/jobs?status=lost")
        .await
        .assert_problem(422, Some("?status"));
    get(&app, "/v1/jobs?limit=0")
        .await
        .assert_problem(422, Some("?limit"));
    // A parameter given twice is named (it read `?.`), and a number that
    // is not a whole number says what was expected.
    let mut seed = fit_body(3);
    seed["seed"] = json!(-1);
    post(&app, "/v1/fits", &seed)
        .await
        .assert_problem_says("/seed", "expected a whole number ≥ 0");
    get(&app, "/v1/jobs?limit=1&limit=2")
        .await
        .assert_problem_says("?limit", "duplicate field `limit`");
    get(&app, "/v1/jobs?offset=1e3").await.assert_problem_says(
        "?offset",
        "must be a whole number (invalid digit found in string: got `1e3`)",
    );
}

/// A sweep above the synchronous limit becomes a job whose NPY grids equal
/// the synchronous answer bit for bit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn large_sweeps_run_as_jobs() {
    let small = app_with(Limits {
        max_grid_cells: 100,
        max_job_grid_cells: 100_000,
        ..limits(1, 8)
    });
    let body = json!({"c7_deg": {"from": -10, "to": 10, "steps": 60}, "oc_deg": {"from": -10, "to": 10, "steps": 50},
        "contact": {"plane": {"normal": [-1, 0]}}});
    // A grid run as a job is answered as JSON, and never in the place of
    // another encoding asked for: a 422 on an explicit `?format`, a 406
    // where Accept refuses JSON (both had queued a job and answered 202
    // JSON); an Accept taking JSON at any weight gets the job.
    for format in ["npy", "csv", "png", "svg"] {
        post(&small, &format!("/v1/sweeps?format={format}"), &body)
            .await
            .assert_problem_says("?format", "runs as a background job");
    }
    let with_accept = |accept: &[&str]| {
        let mut req =
            axum::http::Request::post("/v1/sweeps").header("content-type", "application/json");
        for a in accept {
            req = req.header("accept", *a);
        }
        req.body(axum::body::Body::from(serde_json::to_vec(&body).unwrap()))
            .unwrap()
    };
    let refused = send(&small, with_accept(&["image/png"])).await;
    let p = refused.assert_problem(406, None);
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("runs as a background job"),
        "{p}"
    );
    // Two Accept lines are one list (RFC 9110): JSON is acceptable.
    let r = send(
        &small,
        with_accept(&["image/png", "application/json;q=0.1"]),
    )
    .await;
    assert_eq!(r.status, 202, "{}", r.text());
    assert_eq!(r.json()["status"], "queued");
    let r = post(&small, "/v1/sweeps", &body).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    assert_eq!(r.headers["location"], format!("/v1/jobs/{id}").as_str());
    let done = wait_for(&small, &id, |j| {
        j["status"] == "succeeded" || j["status"] == "failed"
    })
    .await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["result"]["shape"], json!([60, 50]));
    let url = done["result"]["files"]["fra"].as_str().unwrap().to_string();
    let job_npy = get(&small, &url).await;
    assert_eq!(job_npy.status, 200);
    let big = app_with(limits(1, 8));
    let sync_npy = post(&big, "/v1/sweeps?format=npy&field=fra", &body).await;
    assert_eq!(
        job_npy.body, sync_npy.body,
        "job and synchronous grids differ"
    );
    // Plane mode: each cell's contact point, as the synchronous JSON gives
    // it, to the bit (a job answered none).
    assert_eq!(
        done["result"]["files"]
            .as_object()
            .unwrap()
            .keys()
            .collect::<Vec<_>>(),
        ["contact", "fla", "fra", "ratio"]
    );
    let url = done["result"]["files"]["contact"].as_str().unwrap();
    let npy = get(&small, url).await;
    assert_eq!(npy.status, 200);
    let header_len = u16::from_le_bytes([npy.body[8], npy.body[9]]) as usize;
    let header = std::str::from_utf8(&npy.body[10..10 + header_len]).unwrap();
    assert!(header.contains("'shape': (60, 50, 2)"), "{header}");
    let xy: Vec<f64> = npy.body[10 + header_len..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let sync = post(&big, "/v1/sweeps", &body).await.json();
    let want: Vec<f64> = sync["contact"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().iter())
        .flat_map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect();
    assert_eq!(xy.len(), 60 * 50 * 2);
    assert_eq!(xy, want);
    get(&small, &format!("/v1/jobs/{id}/result/other.npy"))
        .await
        .assert_problem(404, None);
    // Beyond the job limit: 422 naming the limit.
    let huge = json!({"c7_deg": {"from": -10, "to": 10, "steps": 1000}, "oc_deg": {"from": -10, "to": 10, "steps": 1000},
        "contact": {"point": {"landmark": "com"}}});
    let p = post(&small, "/v1/sweeps", &huge)
        .await
        .assert_problem(422, Some("/c7_deg/steps"));
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("--max-job-grid-cells"),
        "{p}"
    );
}

/// A result file of several streamed pieces (1 MiB each) arrives whole,
/// with its length, equal to the synchronous answer bit for bit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_result_file_of_several_pieces_streams_whole() {
    let small = app_with(Limits {
        max_grid_cells: 100,
        ..limits(1, 8)
    });
    // 400 × 400 cells: a 1.28 MB fra.npy, two pieces.
    let body = json!({"c7_deg": {"from": -20, "to": 20, "steps": 400},
        "oc_deg": {"from": -10, "to": 10, "steps": 400},
        "contact": {"point": {"landmark": "com"}}});
    let r = post(&small, "/v1/sweeps", &body).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    let done = wait_for(&small, &id, |j| {
        j["status"] == "succeeded" || j["status"] == "failed"
    })
    .await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let url = done["result"]["files"]["fra"].as_str().unwrap().to_string();
    let job_npy = get(&small, &url).await;
    assert_eq!(job_npy.status, 200);
    assert!(job_npy.body.len() > 1 << 20, "{} bytes", job_npy.body.len());
    assert_eq!(
        job_npy.headers["content-length"],
        job_npy.body.len().to_string().as_str()
    );
    assert_eq!(job_npy.headers["content-type"], "application/octet-stream");
    let sync = post(
        &app_with(limits(1, 8)),
        "/v1/sweeps?format=npy&field=fra",
        &body,
    )
    .await;
    assert!(job_npy.body == sync.body, "the streamed file differs");
}
