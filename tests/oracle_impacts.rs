//! Impact traces against an independent engine: MuJoCo 4.0.1 dynamics
//! integrated by SciPy's DOP853 at rtol 1e-12 / atol 1e-14, restarted at
//! every force breakpoint and output sample (`tools/oracle/gen_impacts.py`,
//! fixtures `tests/fixtures/impacts.json`; the generator measured its own
//! error below 4e-13 of each trace's peak).
//!
//! Tolerance: every sample of every trace within 1e-6 of that trace's
//! peak |value| (the criterion), at the service's default
//! integrator tolerances.

use headneck::{
    model::{Anatomy, AnatomyParams, Configuration, Direction, HeadPoint, JointParams, Torso},
    sim::{
        Dopri5, ForceProfile, ImpactSpec, ImpactTrace, Preload, Setup, Tolerances, sample_times,
        simulate, simulate_with,
    },
};
use serde_json::Value;

const TOL: f64 = 1e-6;

fn f(v: &Value) -> f64 {
    v.as_f64().expect("number")
}
fn vecf(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

fn spec(s: &Value) -> ImpactSpec {
    let a = &s["anatomy"];
    let anatomy = Anatomy::new(AnatomyParams {
        head_mass: f(&a["head_mass"]),
        body_mass: f(&a["body_mass"]),
        neck_mass: f(&a["neck_mass"]),
        lower_link_length: f(&a["lower_link_length"]),
        upper_link_length: f(&a["upper_link_length"]),
        head_inertia: f(&a["head_inertia"]),
        neck_inertia: f(&a["neck_inertia"]),
        torso: if a["torso"] == "fixed" {
            Torso::Fixed
        } else {
            Torso::Sliding
        },
        gravity: f(&a["gravity"]),
    })
    .unwrap();
    let j = &s["joints"];
    let joints = JointParams {
        k_c7: f(&j["k_c7"]),
        k_oc: f(&j["k_oc"]),
        b_c7: f(&j["b_c7"]),
        b_oc: f(&j["b_oc"]),
    };
    let initial =
        Configuration::from_degrees(f(&s["initial"]["c7_deg"]), f(&s["initial"]["oc_deg"]));
    let p = vecf(&s["point_head"]);
    let fo = &s["force"];
    let dir = || {
        let d = vecf(&s["direction"]);
        Direction::new(d[0], d[1]).unwrap()
    };
    let start = fo.get("start").map(f).unwrap_or(0.0);
    let force = match fo["type"].as_str().unwrap() {
        "half_sine" => {
            ForceProfile::half_sine(f(&fo["peak"]), f(&fo["duration"]), start, dir()).unwrap()
        }
        "impulse" => {
            ForceProfile::impulse(f(&fo["impulse"]), f(&fo["duration"]), start, dir()).unwrap()
        }
        "trace" => ForceProfile::trace(vecf(&fo["t"]), vecf(&fo["fx"]), vecf(&fo["fy"])).unwrap(),
        other => panic!("unknown force type {other}"),
    };
    let preload = if s["gravity_preload"].as_bool().unwrap() {
        Preload::Gravity
    } else {
        Preload::None
    };
    ImpactSpec {
        setup: Setup {
            preload,
            ..Setup::at_rest(anatomy, joints, initial, HeadPoint { x: p[0], y: p[1] })
        },
        force,
        duration: f(&s["duration"]),
        sample_rate: f(&s["sample_rate"]),
        time_limit: None,
    }
}

fn compare(limit: f64, name: &str, what: &str, ours: &[f64], theirs: &[f64]) -> f64 {
    assert_eq!(ours.len(), theirs.len(), "{name} {what}: sample count");
    let peak = theirs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = ours
        .iter()
        .zip(theirs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let rel = if peak > 0.0 { err / peak } else { err };
    assert!(
        rel <= limit,
        "{name}: {what} differs by {rel:e} of its peak {peak}"
    );
    rel
}

/// The fixture file's scenarios.
fn scenarios() -> Vec<Value> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/impacts.json"
    ))
    .unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    fx["scenarios"].as_array().unwrap().clone()
}

#[test]
fn impact_traces_match_mujoco_scipy() {
    let scenarios = &scenarios();
    assert!(scenarios.len() >= 8);
    // The default engine (DOP853) through `simulate`, and the crate's
    // DOPRI5 that can be swapped in, each against the oracle.
    for engine in ["DOP853", "DOPRI5"] {
        let worst = match engine {
            "DOP853" => compare_all(scenarios, TOL, |s| simulate(s, &|| false).unwrap()),
            _ => compare_all(scenarios, TOL, |s| {
                let dopri = Dopri5 {
                    tol: s.setup.tolerances,
                };
                simulate_with(&dopri, s, sample_times(s), &|| false).unwrap()
            }),
        };
        println!("{engine}: worst difference from MuJoCo+SciPy: {worst:e} of peak");
    }
    // For the record (not asserted): how the default DOP853 fares at
    // looser tolerances, the figures quoted for `Tolerances::default`.
    for rtol in [3e-9, 1e-8] {
        let worst = compare_all(scenarios, f64::INFINITY, |s| {
            let mut s = s.clone();
            s.setup.tolerances = Tolerances {
                rtol,
                atol: rtol / 100.0,
                ..s.setup.tolerances
            };
            simulate(&s, &|| false).unwrap()
        });
        println!("DOP853 at rtol {rtol:e}: worst difference {worst:e} of peak");
    }
}

/// The worst difference over every trace of every scenario, each asserted
/// within `limit` of its peak.
fn compare_all(scenarios: &[Value], limit: f64, run: impl Fn(&ImpactSpec) -> ImpactTrace) -> f64 {
    let mut worst: f64 = 0.0;
    for s in scenarios {
        let name = s["name"].as_str().unwrap();
        let tr = run(&spec(s));
        let t = vecf(&s["t"]);
        assert_eq!(tr.t.len(), t.len(), "{name}: samples");
        for (a, b) in tr.t.iter().zip(&t) {
            assert!((a - b).abs() < 1e-12);
        }
        let q: Vec<Vec<f64>> = s["q"].as_array().unwrap().iter().map(vecf).collect();
        let col = |k: usize| q.iter().map(|r| r[k]).collect::<Vec<_>>();
        worst = worst.max(compare(limit, name, "theta", &tr.theta, &col(0)));
        worst = worst.max(compare(limit, name, "phi", &tr.phi, &col(1)));
        if q[0].len() == 3 {
            worst = worst.max(compare(limit, name, "torso x", &tr.torso_x, &col(2)));
        }
        worst = worst.max(compare(
            limit,
            name,
            "angular velocity",
            &tr.angular_velocity,
            &vecf(&s["angular_velocity"]),
        ));
        worst = worst.max(compare(
            limit,
            name,
            "angular acceleration",
            &tr.angular_acceleration,
            &vecf(&s["angular_acceleration"]),
        ));
        let lin: Vec<Vec<f64>> = s["linear_acceleration"]
            .as_array()
            .unwrap()
            .iter()
            .map(vecf)
            .collect();
        for k in 0..2 {
            let ours: Vec<f64> = tr.linear_acceleration.iter().map(|a| a[k]).collect();
            let theirs: Vec<f64> = lin.iter().map(|a| a[k]).collect();
            worst = worst.max(compare(limit, name, "linear acceleration", &ours, &theirs));
        }
        let fs: Vec<Vec<f64>> = s["force_samples"]
            .as_array()
            .unwrap()
            .iter()
            .map(vecf)
            .collect();
        // Both components (the chin impulse has a y one). The force is
        // the input, so it is held to the limit but not reported as the
        // worst difference of the response.
        for (k, what) in [(0, "force x"), (1, "force y")] {
            let ours: Vec<f64> = tr.force.iter().map(|a| a[k]).collect();
            compare(
                limit,
                name,
                what,
                &ours,
                &fs.iter().map(|a| a[k]).collect::<Vec<_>>(),
            );
        }
        eprintln!(
            "{name}: {} steps, {} evaluations",
            tr.stats.steps, tr.stats.evaluations
        );
    }
    worst
}

/// The README's "equal accuracy" speed row: the peers' protocol of
/// `tools/peer/impact_peers.py` (rtol scanned by half decades from 1e-3,
/// atol = rtol / 100; error = max |ω − ω_ref| / peak |ω_ref| of the head
/// angular velocity at the fixture's samples) applied to our DOP853 on the
/// laboratory impact. The loosest rtol meeting 1e-6 must be the one
/// `benches/impact.rs` times as `testkit::LAB_RTOL_AT_1E6`; the scan is
/// printed.
#[test]
fn loosest_rtol_meeting_1e6_on_the_lab_impact() {
    let all = scenarios();
    let s = all
        .iter()
        .find(|s| s["name"] == "lab_tensed")
        .expect("lab_tensed scenario");
    let w_ref = vecf(&s["angular_velocity"]);
    // The benchmark's impact is this scenario (same trace at 2 kHz).
    let fixture = simulate(&spec(s), &|| false).unwrap();
    let bench = simulate(&headneck::testkit::lab_impact(2000.0), &|| false).unwrap();
    assert_eq!(
        fixture, bench,
        "testkit::lab_impact is the lab_tensed fixture"
    );
    let mut loosest = None;
    for j in 6..=24 {
        let rtol: f64 = format!("{:.0e}", 10f64.powf(-(j as f64) / 2.0))
            .parse()
            .unwrap();
        let mut sp = headneck::testkit::lab_impact(2000.0);
        sp.setup.tolerances = Tolerances {
            rtol,
            atol: rtol / 100.0,
            ..sp.setup.tolerances
        };
        let tr = simulate(&sp, &|| false).unwrap();
        let err = compare(
            f64::INFINITY,
            "lab_tensed",
            "angular velocity",
            &tr.angular_velocity,
            &w_ref,
        );
        println!(
            "rtol {rtol:e}: error {err:.3e} of peak, {} steps, {} evaluations",
            tr.stats.steps, tr.stats.evaluations
        );
        if err <= TOL && loosest.is_none() {
            loosest = Some(rtol);
        }
    }
    assert_eq!(loosest, Some(headneck::testkit::LAB_RTOL_AT_1E6));
}
