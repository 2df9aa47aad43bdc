//! `POST /v1/simulations` and `POST /v1/kinematics/metrics` through the
//! router, and the paper's Fig. 4b check.

mod common;

use common::{app, app_with, post, post_raw, send};
use headneck::{
    config::Limits,
    model::{Anatomy, BuiltinProfile, Configuration, Direction, Subject, admittance},
    sim::{ForceProfile, ImpactSpec, Setup, simulate},
    testkit,
};
use serde_json::{Value, json};

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn lab() -> Value {
    json!({"joints": {"subject": 2, "activation": 1},
           "force": {"type": "half_sine", "peak": 180, "duration": 0.07},
           "duration": 0.3, "sample_rate": 2000})
}

#[tokio::test]
async fn simulation_equals_the_library_and_reports_metrics() {
    let r = post(&app(), "/v1/simulations", &lab()).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    // The service's step limit (`--max-integrator-steps`, 1 000 000 by
    // default; the library's own default is 200 000).
    let mut spec = testkit::lab_impact(2000.0);
    spec.setup.tolerances.max_steps = 1_000_000;
    let tr = simulate(&spec, &|| false).unwrap();
    assert_eq!(v["t"].as_array().unwrap().len(), 601);
    for i in [0, 100, 333, 600] {
        assert_eq!(f(&v["angular_velocity"][i]), tr.angular_velocity[i]);
        assert_eq!(f(&v["angular_acceleration"][i]), tr.angular_acceleration[i]);
        assert_eq!(
            f(&v["linear_acceleration"][i][0]),
            tr.linear_acceleration[i][0]
        );
        assert_eq!(f(&v["c7_deg"][i]), tr.theta[i].to_degrees());
    }
    // A backward push extends the neck: positive angular velocity.
    assert!(f(&v["peaks"]["angular_velocity"]["value"]) > 0.0);
    let m = &v["metrics"];
    for k in ["hic15", "hic36", "bric", "damage", "concussion_probability"] {
        assert!(m[k].is_number(), "metric {k} missing: {m}");
    }
    assert_eq!(v["settings"]["gravity_preload"], true);
    assert_eq!(v["settings"]["torso"], "sliding");
    assert_eq!(v["settings"]["samples"], 601);
    assert!(v["settings"]["steps"].as_u64().unwrap() > 10);
    // At rest before the load (preload holds the posture): zero at t = 0.
    assert_eq!(f(&v["angular_acceleration"][0]), 0.0);
}

#[tokio::test]
async fn simulation_encodings() {
    let app = app();
    let r = post(&app, "/v1/simulations?format=csv", &lab()).await;
    assert_eq!(r.status, 200);
    let text = r.text();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,c7_deg,oc_deg,torso_x,angular_velocity,angular_acceleration,linear_acceleration_x,linear_acceleration_y,force_x,force_y"
    );
    // Every cell is the JSON body's number, as text and so to the bit, and
    // short: tiny values (the torso's first displacements, 1e-13 m) in
    // exponent form, not as a run of zeros.
    let v = post(&app, "/v1/simulations", &lab()).await.json();
    let col = |name: &str, i: usize| f(&v[name][i]);
    let pair = |name: &str, i: usize, k: usize| f(&v[name][i][k]);
    let mut rows = 0;
    for (i, line) in lines.enumerate() {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let want = [
            col("t", i),
            col("c7_deg", i),
            col("oc_deg", i),
            col("torso_x", i),
            col("angular_velocity", i),
            col("angular_acceleration", i),
            pair("linear_acceleration", i, 0),
            pair("linear_acceleration", i, 1),
            pair("force", i, 0),
            pair("force", i, 1),
        ];
        assert_eq!(cells, want, "row {i}: {line}");
        let text: Vec<String> = want
            .iter()
            .map(|w| serde_json::to_string(w).unwrap())
            .collect();
        assert_eq!(line, text.join(","), "row {i}");
        assert!(line.split(',').all(|c| c.len() <= 24), "row {i}: {line}");
        rows += 1;
    }
    assert_eq!(rows, 601);
    let r = post(&app, "/v1/simulations?format=svg", &lab()).await;
    assert_eq!(r.content_type, "image/svg+xml");
    let r = post(&app, "/v1/simulations?format=png", &lab()).await;
    assert_eq!(&r.body[..4], b"\x89PNG");
    // By `Accept`, weights honoured (q = 0 refused PNG, yet PNG came).
    for (accept, want) in [
        ("image/png;q=0, application/json", "application/json"),
        ("image/svg+xml;q=0.2, image/png;q=0.9", "image/png"),
        ("text/*", "text/csv; charset=utf-8"),
    ] {
        let req = axum::http::Request::post("/v1/simulations")
            .header("content-type", "application/json")
            .header("accept", accept)
            .body(axum::body::Body::from(lab().to_string()))
            .unwrap();
        let r = send(&app, req).await;
        assert_eq!(r.status, 200, "{accept}: {}", r.text());
        assert_eq!(r.content_type, want, "Accept: {accept}");
    }
}

/// At a rate whose samples are farther apart than a HIC window, that HIC
/// is left out (it read 0, window [0, 0], "no injury"), and the other
/// metrics are still answered.
#[tokio::test]
async fn hic_is_absent_when_the_samples_are_sparser_than_its_window() {
    let app = app();
    let at = |rate: f64| {
        let mut req = lab();
        req["sample_rate"] = json!(rate);
        req
    };
    let m = |v: &Value| v["metrics"].clone();
    // 50 Hz: 20 ms apart, wider than 15 ms, within 36 ms.
    let v = post(&app, "/v1/simulations", &at(50.0)).await;
    assert_eq!(v.status, 200, "{}", v.text());
    let v = m(&v.json());
    for k in ["hic15", "hic15_window"] {
        assert!(v.get(k).is_none(), "{k} answered from 20 ms samples: {v}");
    }
    assert!(f(&v["hic36"]) > 0.0, "{v}");
    // 20 Hz: 50 ms apart, neither.
    let v = m(&post(&app, "/v1/simulations", &at(20.0)).await.json());
    for k in ["hic15", "hic36", "hic15_window", "hic36_window"] {
        assert!(v.get(k).is_none(), "{k} answered from 50 ms samples: {v}");
    }
    for k in ["bric", "damage", "concussion_probability"] {
        assert!(v[k].is_number(), "{k} missing: {v}");
    }
    // 100 Hz: 10 ms apart, both.
    let v = m(&post(&app, "/v1/simulations", &at(100.0)).await.json());
    assert!(f(&v["hic15"]) > 0.0 && f(&v["hic36"]) > 0.0, "{v}");
}

/// HIC judges every pair of samples within 36 ms: a request whose
/// samples hold more than `MAX_HIC_PAIRS` such pairs is refused before
/// any work, naming the field that makes them (a spike train of that many
/// would hold a core for minutes; measured in `MAX_HIC_PAIRS`'s docs).
#[tokio::test]
async fn hic_pairs_are_bounded() {
    use headneck::sim::metrics::{MAX_HIC_PAIRS, hic_pairs_of};
    let app = app();
    // 100 MHz over 1.5 ms: 150 001 samples, all within 36 ms of each other.
    let mut req = lab();
    req["sample_rate"] = json!(1e8);
    req["duration"] = json!(0.0015);
    assert!(hic_pairs_of(150_001, |i| i as f64 / 1e8, 0.036) > MAX_HIC_PAIRS);
    post(&app, "/v1/simulations", &req)
        .await
        .assert_problem_says(
            "/sample_rate",
            "HIC judges every pair of samples within 36 ms",
        );
    // Without metrics (CSV), the same samples are answered.
    let r = post(&app, "/v1/simulations?format=csv", &req).await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.text().lines().count(), 150_002);
    // Measured kinematics: 130 000 samples 0.1 µs apart (8.45e9 pairs)
    // with a linear acceleration are refused on `/t`; with an angular
    // velocity only (no HIC) they are answered.
    let n = 130_000;
    let mut lin = String::from("t,linear_acceleration\n");
    let mut omega = String::from("t,angular_velocity\n");
    for i in 0..n {
        let t = i as f64 * 1e-7;
        lin.push_str(&format!("{t},100\n"));
        omega.push_str(&format!("{t},1\n"));
    }
    send(&app, metrics_csv(lin))
        .await
        .assert_problem_says("/t", "these 130000 times give 8449935000 pairs");
    let r = send(&app, metrics_csv(omega)).await;
    assert_eq!(r.status, 200, "{}", r.text());
}

/// The JSON metrics are the library's own metrics of the same trace, bit
/// for bit (the plumbing loses or converts nothing); and HIC over HTTP
/// reads `[ax, ay]` pairs in m/s² as the resultant in g: a rectangular
/// pulse of 80 g split over both axes gives its closed form.
#[tokio::test]
async fn metrics_over_http_are_the_librarys() {
    let app = app();
    let v = post(&app, "/v1/simulations", &lab()).await.json();
    let mut spec = testkit::lab_impact(2000.0);
    spec.setup.tolerances.max_steps = 1_000_000;
    let m = simulate(&spec, &|| false).unwrap().metrics();
    let got = &v["metrics"];
    assert_eq!(f(&got["hic15"]), m.hic15.unwrap().value);
    assert_eq!(f(&got["hic15_window"][0]), m.hic15.unwrap().t1);
    assert_eq!(f(&got["hic36"]), m.hic36.unwrap().value);
    assert_eq!(f(&got["bric"]), m.bric.unwrap());
    assert_eq!(f(&got["damage"]), m.damage.unwrap());
    assert_eq!(
        f(&got["concussion_probability"]),
        m.concussion_probability.unwrap()
    );
    assert_eq!(
        f(&got["peak_linear_acceleration"]["value"]),
        m.peak_linear_acceleration.unwrap().value
    );
    // 80 g at 0.05 … 0.0599 s, 0.1 ms apart, as [0.6, 0.8]·80·g0 m/s².
    let g80 = 80.0 * headneck::sim::metrics::G0;
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-4).collect();
    let pairs: Vec<[f64; 2]> = t
        .iter()
        .map(|&x| {
            if (0.05..0.06).contains(&x) {
                [0.6 * g80, 0.8 * g80]
            } else {
                [0.0, 0.0]
            }
        })
        .collect();
    let r = post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": t, "linear_acceleration": pairs}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    // The sampled plateau's HIC (see the library's rectangular-pulse test).
    let want = 0.0099 * 80f64.powf(2.5);
    let hic15 = f(&r.json()["hic15"]);
    assert!((hic15 - want).abs() <= 1e-9 * want, "{hic15} vs {want}");
    assert!((f(&r.json()["peak_linear_acceleration_g"]) - 80.0).abs() < 1e-12);
}

/// A measured value beyond any head motion (here 1.5e308, where DAMAGE's
/// oscillator overflows) is a 422 naming its sample, not a metric left
/// out; an [ax, ay] pair is judged by its resultant.
#[tokio::test]
async fn kinematics_beyond_any_head_motion_are_refused() {
    let app = app();
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-4).collect();
    let mut a = vec![10.0; 100];
    a[7] = 1.5e308;
    post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": t, "angular_acceleration": a}),
    )
    .await
    .assert_problem_says("/angular_acceleration/7", "beyond any head motion");
    let mut lin = vec![json!([1.0, 2.0]); 100];
    lin[3] = json!([8e8, 8e8]);
    post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": t, "linear_acceleration": lin}),
    )
    .await
    .assert_problem_says("/linear_acceleration/3", "at most 1e9");
    let mut w = vec![1.0; 100];
    w[99] = -2e9;
    post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": t, "angular_velocity": w}),
    )
    .await
    .assert_problem_says("/angular_velocity/99", "beyond any head motion");
    a[7] = 1e9;
    let r = post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": t, "angular_acceleration": a}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
}

/// A resultant is a magnitude (a signed component is a pair), and a
/// series is one form throughout; a CSV names each column once (reading
/// either copy would drop the other), its name a JSON pointer token.
#[tokio::test]
async fn kinematics_forms_are_one_thing_each() {
    let app = app();
    let t = [0.0, 1e-3, 2e-3];
    let lin = |v: Value| json!({"t": t, "linear_acceleration": v});
    post(
        &app,
        "/v1/kinematics/metrics",
        &lin(json!([[3, 4], 5, [0, 0]])),
    )
    .await
    .assert_problem_says("/linear_acceleration/1", "mixes a resultant");
    post(&app, "/v1/kinematics/metrics", &lin(json!([5, [3, 4], 0])))
        .await
        .assert_problem_says("/linear_acceleration/1", "mixes an [ax, ay] pair");
    post(&app, "/v1/kinematics/metrics", &lin(json!([5, -1000, 0])))
        .await
        .assert_problem_says("/linear_acceleration/1", "-1000 is negative");
    send(
        &app,
        metrics_csv("t,linear_acceleration,linear_acceleration\n0,1,1000\n0.001,2,2000\n"),
    )
    .await
    .assert_problem_says("/linear_acceleration", "columns 2 and 3");
    send(
        &app,
        metrics_csv("t,angular_velocity,t\n0,1,0\n0.001,2,0.001\n"),
    )
    .await
    .assert_problem_says("/t", "names `t` twice");
    send(&app, metrics_csv("t,a/b~c\n0,1\n0.001,2\n"))
        .await
        .assert_problem_says("/a~1b~0c", "unknown CSV column `a/b~c`");
}

#[tokio::test]
async fn impulse_trace_fixed_torso_and_switches() {
    let app = app();
    let imp = post(&app, "/v1/simulations", &json!({"joints": {"k_c7": 1, "k_oc": 1, "b_c7": 1, "b_oc": 1},
        "point": {"landmark": "chin"}, "force": {"type": "impulse", "impulse": 6, "duration": 0.02, "start": 0.005},
        "direction": [-0.94, 0.34], "duration": 0.1})).await;
    assert_eq!(imp.status, 200, "{}", imp.text());
    let v = imp.json();
    let peak_force = v["force"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| f(&p[0]).hypot(f(&p[1])))
        .fold(0.0, f64::max);
    // π·I/(2T) = 471.2 N. The crest (start + T/2 = 15 ms) is sample 150
    // of the 10 kHz output, so the sampled peak is the analytic one to
    // rounding (1e-9 relative: the sine's argument and the direction's
    // normalisation, a few ulps each).
    let analytic = 6.0 * std::f64::consts::PI / 0.04;
    assert!(
        (peak_force - analytic).abs() <= 1e-9 * analytic,
        "{peak_force} vs {analytic}"
    );
    let tr = post(&app, "/v1/simulations", &json!({"joints": {"subject": 1},
        "force": {"type": "trace", "t": [0.0, 0.01, 0.02], "fx": [0, -100, 0], "fy": [0, 0, 0]}, "duration": 0.05})).await;
    assert_eq!(tr.status, 200, "{}", tr.text());
    let wp = post(&app, "/v1/simulations", &json!({"model": {"preset": "woodpecker"}, "joints": {"k_c7": 0.05, "k_oc": 0.02, "b_c7": 0.002, "b_oc": 0.001},
        "initial": {"c7_deg": 30, "oc_deg": -41}, "point": {"landmark": "beak_tip"},
        "force": {"type": "half_sine", "peak": 20, "duration": 0.001}, "duration": 0.01, "sample_rate": 20000})).await;
    assert_eq!(wp.status, 200, "{}", wp.text());
    let w = wp.json();
    assert_eq!(w["settings"]["torso"], "fixed");
    assert!(w["torso_x"].as_array().unwrap().iter().all(|x| f(x) == 0.0));
    let off = post(&app, "/v1/simulations", &json!({"model": {"gravity": 0}, "joints": {"subject": 3, "activation": 0.5},
        "initial": {"c7_deg": 20, "oc_deg": 10}, "force": {"type": "half_sine", "peak": 200, "duration": 0.06},
        "gravity_preload": false, "duration": 0.1})).await.json();
    assert_eq!(off["settings"]["gravity"], 0.0);
    assert_eq!(off["settings"]["preload_torque"], json!([0.0, 0.0]));
}

#[tokio::test]
async fn simulation_bad_inputs_name_the_field() {
    let app = app_with(Limits {
        max_samples: 100_000,
        ..Limits::default()
    });
    let base = lab();
    let with = |patch: Value| {
        let mut b = base.clone();
        for (k, v) in patch.as_object().unwrap() {
            if v.is_null() {
                b.as_object_mut().unwrap().remove(k);
            } else {
                b[k] = v.clone();
            }
        }
        b
    };
    let cases = vec![
        ("zero duration", with(json!({"duration": 0})), "/duration"),
        (
            "negative duration",
            with(json!({"duration": -1})),
            "/duration",
        ),
        (
            "zero sample rate",
            with(json!({"sample_rate": 0})),
            "/sample_rate",
        ),
        (
            "negative pulse duration",
            with(json!({"force": {"type": "half_sine", "peak": 100, "duration": -0.01}})),
            "/force/duration",
        ),
        (
            "zero peak",
            with(json!({"force": {"type": "half_sine", "peak": 0, "duration": 0.01}})),
            "/force/peak",
        ),
        (
            "missing peak",
            with(json!({"force": {"type": "half_sine", "duration": 0.01}})),
            "/force/peak",
        ),
        (
            "unknown force type",
            with(json!({"force": {"type": "sawtooth", "peak": 1, "duration": 0.01}})),
            "/force/type",
        ),
        (
            "non-increasing trace",
            with(
                json!({"force": {"type": "trace", "t": [0, 0.02, 0.01], "fx": [0, 1, 0], "fy": [0, 0, 0]}}),
            ),
            "/force/t",
        ),
        (
            "mismatched trace",
            with(
                json!({"force": {"type": "trace", "t": [0, 0.01, 0.02], "fx": [0, 1], "fy": [0, 0, 0]}}),
            ),
            "/force/fx",
        ),
        (
            "subject 0",
            with(json!({"joints": {"subject": 0}})),
            "/joints/subject",
        ),
        (
            "subject 6",
            with(json!({"joints": {"subject": 6}})),
            "/joints/subject",
        ),
        (
            "activation 1.5",
            with(json!({"joints": {"subject": 1, "activation": 1.5}})),
            "/joints/activation",
        ),
        (
            "negative stiffness",
            with(json!({"joints": {"k_c7": -1, "k_oc": 1, "b_c7": 1, "b_oc": 1}})),
            "/joints/k_c7",
        ),
        (
            "stiffness beyond any neck (overflowed the integration)",
            with(json!({"joints": {"k_c7": 1e300, "k_oc": 1, "b_c7": 1, "b_oc": 1}})),
            "/joints/k_c7",
        ),
        (
            "damping beyond any neck",
            with(json!({"joints": {"k_c7": 1, "k_oc": 1, "b_c7": 1, "b_oc": 1.1e9}})),
            "/joints/b_oc",
        ),
        (
            "peak beyond any blow (overflowed the integration)",
            with(json!({"force": {"type": "half_sine", "peak": 1e300, "duration": 0.07}})),
            "/force/peak",
        ),
        (
            "trace beyond any blow",
            with(
                json!({"force": {"type": "trace", "t": [0, 0.01, 0.02], "fx": [0, 1, 0], "fy": [0, 2e9, 0]}}),
            ),
            "/force/fy/1",
        ),
        (
            "head mass beyond any linkage",
            with(json!({"model": {"head_mass": 1e300}})),
            "/model/head_mass",
        ),
        (
            "gravity beyond any linkage",
            with(json!({"model": {"gravity": 1e300}})),
            "/model/gravity",
        ),
        (
            "half explicit joints",
            with(json!({"joints": {"k_c7": 1}})),
            "/joints/k_oc",
        ),
        ("missing joints", with(json!({"joints": null})), "/joints"),
        (
            "over the sample limit",
            with(json!({"duration": 20, "sample_rate": 10000})),
            "/duration",
        ),
        (
            "zero direction",
            with(json!({"direction": [0, 0]})),
            "/direction",
        ),
        (
            "initial out of range",
            with(json!({"initial": {"c7_deg": 181, "oc_deg": 0}})),
            "/initial/c7_deg",
        ),
        (
            "bad tolerance",
            with(json!({"tolerances": {"rtol": 0.5}})),
            "/tolerances/rtol",
        ),
    ];
    for (name, body, field) in cases {
        let r = post(&app, "/v1/simulations", &body).await;
        eprintln!("{name}: {}", r.text());
        r.assert_problem(422, Some(field));
    }
    // A load that starts after the window would never act (a start in
    // milliseconds, say): refused, not answered with a still head.
    for (patch, field) in [
        (
            json!({"force": {"type": "half_sine", "peak": 180, "duration": 0.07, "start": 5}}),
            "/force/start",
        ),
        (
            json!({"force": {"type": "impulse", "impulse": 3, "duration": 0.01, "start": 0.3}}),
            "/force/start",
        ),
        (
            json!({"direction": null, "force": {"type": "trace", "t": [0.4, 0.5], "fx": [-100, -100], "fy": [0, 0]}}),
            "/force/t/0",
        ),
    ] {
        post(&app, "/v1/simulations", &with(patch))
            .await
            .assert_problem_says(field, "it would never act on the head (times are seconds)");
    }
    // A name where an object is expected (`"model": "human"`, the
    // likeliest slip from curl) is answered with the object's shape, not
    // serde's bare "expected a JSON object".
    let shapes = [
        ("model", json!("human"), r#"{"preset": "human"}"#),
        ("joints", json!("subject 1"), r#"{"subject": 1"#),
        ("initial", json!(10), r#"{"c7_deg": 10"#),
        ("point", json!("com"), r#"{"landmark": "com"}"#),
        ("force", json!("half_sine"), r#"{"type": "half_sine""#),
    ];
    for (key, value, hint) in shapes {
        post(&app, "/v1/simulations", &with(json!({ key: value })))
            .await
            .assert_problem_says(&format!("/{key}"), hint);
    }
    // A model whose arithmetic overflows the state: the integrator's
    // failure is a 422 at /force that says when, in short notation, and
    // that a joint or model value may be the cause. (A force, joint or
    // model value of 1e300 did the same; they are now held to 1e9 and
    // named, above and here.)
    for patch in [json!({"model": {"head_mass": 1e-300, "head_inertia": 1e-300}})] {
        let r = post(&app, "/v1/simulations", &with(patch)).await;
        r.assert_problem_says("/force", "the integration failed at t = ");
        r.assert_problem_says("/force", "or a /joints or /model value is extreme");
        assert!(r.text().len() < 800, "{}", r.text());
    }
    // A key given twice is named at its own field, not at its parent
    // object (serde reports it at the parent).
    let twice = |key: &str, inner: &str| {
        lab().to_string().replacen(
            &format!("\"{key}\":"),
            &format!("\"{key}\":{inner},\"{key}\":"),
            1,
        )
    };
    for (body, field) in [
        (twice("duration", "0.1"), "/duration"),
        (twice("peak", "1"), "/force/peak"),
    ] {
        post_raw(&app, "/v1/simulations", body)
            .await
            .assert_problem_says(field, "duplicate field");
    }
    // A wrong type is answered in JSON's words, not Rust's (`expected f64`).
    let mut text = lab();
    text["sample_rate"] = json!("10 kHz");
    let r = post(&app, "/v1/simulations", &text).await;
    r.assert_problem_says(
        "/sample_rate",
        "invalid type: string \"10 kHz\", expected a number",
    );
    assert!(!r.text().contains("f64"), "{}", r.text());
    // The integrator's step bound also answers 422, never a hang.
    let app = app_with(Limits {
        max_integrator_steps: 20,
        ..Limits::default()
    });
    // Its answer names stiff joints as a cause besides the duration and
    // the tolerances (b_c7 = 1e6 N·m·s/rad, within the parameter bound,
    // reached the default 10⁶ steps over 0.3 s, measured by hand).
    post(&app, "/v1/simulations", &lab())
        .await
        .assert_problem_says("/duration", "Joints far stiffer or more damped");
}

/// `POST /v1/kinematics/metrics` of a CSV table.
fn metrics_csv(table: impl Into<axum::body::Body>) -> axum::http::Request<axum::body::Body> {
    axum::http::Request::post("/v1/kinematics/metrics")
        .header("content-type", "text/csv")
        .body(table.into())
        .unwrap()
}

#[tokio::test]
async fn kinematics_metrics_json_and_csv() {
    let app = app();
    let t: Vec<f64> = (0..=200).map(|i| i as f64 * 1e-4).collect();
    let w: Vec<f64> = t.iter().map(|x| 20.0 * (x * 100.0).sin()).collect();
    let a: Vec<f64> = t.iter().map(|x| 2000.0 * (x * 100.0).cos()).collect();
    let lin: Vec<[f64; 2]> = t.iter().map(|x| [600.0 * (x * 150.0).sin(), 0.0]).collect();
    let r = post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": t, "angular_velocity": w}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let m = r.json();
    assert!(m["bric"].is_number());
    assert!(m.get("hic15").is_none() && m.get("damage").is_none(), "{m}");
    let r = post(&app, "/v1/kinematics/metrics", &json!({"t": t, "angular_velocity": w, "angular_acceleration": a, "linear_acceleration": lin})).await;
    let all = r.json();
    for k in [
        "bric",
        "damage",
        "hic15",
        "hic36",
        "concussion_probability",
        "peak_linear_acceleration",
    ] {
        assert!(!all[k].is_null(), "{k}: {all}");
    }
    // The same data as CSV gives the same metrics.
    let mut csv = String::from(
        "t,angular_velocity,angular_acceleration,linear_acceleration_x,linear_acceleration_y\n",
    );
    for i in 0..t.len() {
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            t[i], w[i], a[i], lin[i][0], lin[i][1]
        ));
    }
    let req = metrics_csv(csv.clone());
    let c = send(&app, req).await;
    assert_eq!(c.status, 200, "{}", c.text());
    assert_eq!(c.json(), all);
    // Tab- and semicolon-separated tables (lab software, spreadsheets in
    // many locales) are read by the separator of their header row.
    for sep in ["\t", ";"] {
        let req = metrics_csv(csv.replace(',', sep));
        let c = send(&app, req).await;
        assert_eq!(c.status, 200, "{sep:?}: {}", c.text());
        assert_eq!(c.json(), all, "{sep:?}");
    }
    // A decimal comma is refused with the fix, not misread.
    let semicolons = csv.replace(',', ";").replacen("\n0.0001;", "\n0,0001;", 1);
    let req = metrics_csv(semicolons);
    send(&app, req)
        .await
        .assert_problem_says("/t/1", "decimal comma; write a decimal point (`0.0001`)");
    // A bad cell names its column and row.
    send(
        &app,
        metrics_csv(csv.replacen("\n0.0001,", "\n0.0001x,", 1)),
    )
    .await
    .assert_problem_says("/t/1", "CSV line 3: `0.0001x` is not a finite number");
    // A time out of order: the message gives its line in the file, blank
    // lines counted (two here, after the header).
    let late = csv
        .replacen('\n', "\n\n\n", 1)
        .replacen("\n0.0002,", "\n0.00005,", 1);
    send(&app, metrics_csv(late))
        .await
        .assert_problem_says("/t/2", "CSV line 6: times must be strictly increasing");
    // A row short of a cell names the first missing column (it was a 400
    // naming no field); lines of spaces or empty cells are skipped as
    // blank lines are, and counted as lines.
    let short =
        csv.replacen('\n', "\n  \n,,,,\n", 1)
            .replacen("\n0.0001,", "\n0.0001\n0.00015,", 1);
    send(&app, metrics_csv(short)).await.assert_problem_says(
        "/angular_velocity/1",
        "CSV line 5 has 1 cell; the header names 5 columns",
    );
    let spaced = csv.replacen('\n', "\n  \n,,,,\n", 1);
    let c = send(&app, metrics_csv(spaced)).await;
    assert_eq!(c.status, 200, "{}", c.text());
    assert_eq!(c.json(), all);
    for (body, field) in [
        (
            json!({"t": [0.0, 0.001, 0.001], "angular_velocity": [1, 2, 3]}),
            "/t/2",
        ),
        (
            json!({"t": [0.0, 0.001, 0.002], "angular_velocity": [1, 2]}),
            "/angular_velocity",
        ),
        (json!({"t": [0.0, 0.001, 0.002]}), ""),
        (json!({"t": [0.0]}), "/t"),
        (
            json!({"t": [0.0, 0.001], "linear_acceleration": [[1, 2], "x"]}),
            "/linear_acceleration/1",
        ),
    ] {
        post(&app, "/v1/kinematics/metrics", &body)
            .await
            .assert_problem(422, Some(field));
    }
    // A bad item is the one error: the series it cut short is not also
    // reported as too short.
    let r = post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": [0.0, 0.001, 0.002], "linear_acceleration": [1, "x", 3]}),
    )
    .await;
    r.assert_problem(422, Some("/linear_acceleration/1"));
    assert_eq!(
        r.json()["errors"].as_array().unwrap().len(),
        1,
        "{}",
        r.text()
    );
    // Times in milliseconds (the same 10 kHz series, 0.1 apart) would
    // read HIC15 = 0 (no two samples in a 15 ms window) and a wrong
    // DAMAGE: refused at `/t` with the reason, for either acceleration,
    // as JSON or CSV. An angular velocity alone (BrIC, a peak) needs no
    // impact-rate sampling and is answered.
    let ms: Vec<f64> = t.iter().map(|x| x * 1e3).collect();
    for body in [
        json!({"t": ms, "linear_acceleration": lin}),
        json!({"t": ms, "angular_acceleration": a}),
    ] {
        post(&app, "/v1/kinematics/metrics", &body)
            .await
            .assert_problem_says(
                "/t",
                "samples are 0.1 s apart on average, wider than HIC15's 15 ms window",
            );
    }
    let mut ms_csv = String::from("t,angular_acceleration\n");
    for i in 0..t.len() {
        ms_csv.push_str(&format!("{},{}\n", ms[i], a[i]));
    }
    let req = metrics_csv(ms_csv);
    send(&app, req)
        .await
        .assert_problem_says("/t", "a series in milliseconds reads 1000 times slow");
    let r = post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": ms, "angular_velocity": w}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["bric"], all["bric"]);
    // At the bound (15 ms apart on average) the metrics are computed.
    let r = post(
        &app,
        "/v1/kinematics/metrics",
        &json!({"t": [0.0, 0.015, 0.03], "linear_acceleration": [0, 300, 0]}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
}

/// Paper Fig. 4b: for 10 ms, 150 N half-sines along the face, the
/// simulated peak angular acceleration tracks FRA·150 N (paper: slope
/// 1.15). Upright, horizontal force, subject 2 relaxed.
#[test]
fn fig4b_fra_predicts_the_simulated_peak() {
    let anat = Anatomy::human();
    let q = Configuration::default();
    let points = BuiltinProfile::HumanFace.profile().resample(12);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for p in &points {
        let fra = admittance(&anat, &q, p, &Direction::BACKWARD).unwrap().fra;
        let tr = simulate(
            &ImpactSpec::new(
                Setup::at_rest(anat, Subject::get(2).unwrap().relaxed, q, *p),
                ForceProfile::half_sine(150.0, 0.010, 0.0, Direction::BACKWARD).unwrap(),
                0.02,
                20_000.0,
            ),
            &|| false,
        )
        .unwrap();
        xs.push((fra * 150.0).abs());
        ys.push(tr.metrics().peak_angular_acceleration.unwrap().value.abs());
    }
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let syy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    let r = sxy / (sxx * syy).sqrt();
    let slope = sxy / sxx;
    eprintln!(
        "Fig. 4b: r = {r:.4}, slope = {slope:.3} (paper 1.15), {} points",
        xs.len()
    );
    assert!(r > 0.9, "r = {r}");
}

/// `peaks.c7_deg` and `peaks.oc_deg` are the samples of `c7_deg` and
/// `oc_deg` farthest from the initial posture: a few degrees under the
/// laboratory load, and past 180° at C7 under the paper's severe Fig. 5d
/// load (subject 1 relaxed, 3000 N over 25 ms), which the linkage, having
/// no joint limits, follows past any neck's range.
#[tokio::test]
async fn peaks_give_the_joint_excursions() {
    let app = app();
    let severe = json!({"joints": {"subject": 1},
        "initial": {"c7_deg": 5, "oc_deg": -3},
        "force": {"type": "half_sine", "peak": 3000, "duration": 0.025},
        "duration": 0.3, "sample_rate": 1000});
    let mut worst = Vec::new();
    for body in [lab(), severe] {
        let r = post(&app, "/v1/simulations", &body).await;
        assert_eq!(r.status, 200, "{}", r.text());
        let v = r.json();
        for key in ["c7_deg", "oc_deg"] {
            let angle: Vec<f64> = v[key].as_array().unwrap().iter().map(f).collect();
            let i = (0..angle.len())
                .max_by(|&a, &b| {
                    (angle[a] - angle[0])
                        .abs()
                        .total_cmp(&(angle[b] - angle[0]).abs())
                })
                .unwrap();
            let p = &v["peaks"][key];
            assert_eq!(f(&p["value"]), angle[i], "{key}");
            assert_eq!(f(&p["time"]), f(&v["t"][i]), "{key}");
            worst.push(angle[i].abs());
        }
    }
    assert!(worst[0] > 1.0 && worst[0] < 30.0, "lab C7 {worst:?}");
    assert!(worst[2] > 180.0, "severe C7 {worst:?}");
}

/// A simulation's own CSV posted back to `POST /v1/kinematics/metrics` as
/// is: its other columns (`c7_deg`, …, `force_y`) are read and ignored
/// (they had been "unknown CSV column `c7_deg`"), and the metrics equal
/// the simulation's (its CSV numbers round-trip exactly); a misspelt
/// column is still refused.
#[tokio::test]
async fn a_simulations_csv_posts_back_to_kinematics_metrics() {
    let app = app();
    let sim = post(&app, "/v1/simulations", &lab()).await.json();
    let csv = post_raw(
        &app,
        "/v1/simulations?format=csv",
        serde_json::to_vec(&lab()).unwrap(),
    )
    .await;
    assert_eq!(csv.status, 200, "{}", csv.text());
    assert!(csv.text().starts_with("t,c7_deg,"), "{}", &csv.text()[..80]);
    let r = send(&app, metrics_csv(csv.body.clone())).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let m = r.json();
    for k in ["hic15", "hic36", "bric", "damage", "concussion_probability"] {
        let (got, want) = (f(&m[k]), f(&sim["metrics"][k]));
        // The same inputs, the CSV's numbers read back exactly: the same
        // metrics to the bit.
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "{k}: {got} from the CSV, {want} in the simulation"
        );
    }
    let misspelt = csv.text().replacen("c7_deg", "c7_dge", 1);
    send(&app, metrics_csv(misspelt))
        .await
        .assert_problem_says("/c7_dge", "unknown CSV column `c7_dge`");
}
