//! The model against an independent rigid-body engine: MuJoCo 4.0.1, via the
//! committed generator `tools/oracle/gen_dynamics.py` (fixtures in
//! `tests/fixtures/dynamics.json`; 300 random states: human preset,
//! woodpecker with fixed torso, random anatomies with either torso).
//!
//! Tolerance: 1e-9 relative to each quantity's scale (the largest entry of
//! the matrix or vector compared). MuJoCo's recursive algorithms and the
//! closed forms here differ only by round-off (the generator measured
//! ≤ 3e-13 between them); 1e-9 leaves four orders of margin for ill-scaled
//! random anatomies while still catching any wrong term (a typo such as the
//! paper's `L cos φ` in M13 is a change of order 1e-1).

use headneck::model::{
    ANGULAR_JACOBIAN, Anatomy, AnatomyParams, Configuration, Direction, HeadPoint, Pose, Torso,
    admittance, dynamics,
};
use nalgebra::Vector3;
use serde_json::Value;

const TOL: f64 = 1e-9;

fn f(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(f).collect()
}

fn mat_of(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("array").iter().map(vec_of).collect()
}

fn anatomy(v: &Value) -> Anatomy {
    Anatomy::new(AnatomyParams {
        head_mass: f(&v["head_mass"]),
        body_mass: f(&v["body_mass"]),
        neck_mass: f(&v["neck_mass"]),
        lower_link_length: f(&v["lower_link_length"]),
        upper_link_length: f(&v["upper_link_length"]),
        head_inertia: f(&v["head_inertia"]),
        neck_inertia: f(&v["neck_inertia"]),
        torso: match v["torso"].as_str() {
            Some("fixed") => Torso::Fixed,
            _ => Torso::Sliding,
        },
        gravity: f(&v["gravity"]),
    })
    .expect("fixture anatomy is valid")
}

/// Largest absolute difference relative to the reference's largest entry.
fn rel_err(ours: &[f64], theirs: &[f64]) -> f64 {
    assert_eq!(ours.len(), theirs.len());
    let scale = theirs
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    ours.iter()
        .zip(theirs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

fn load() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/dynamics.json"
    ))
    .expect("fixture present");
    serde_json::from_str(&text).expect("fixture parses")
}

#[test]
fn matches_mujoco_on_300_states() {
    let fx = load();
    assert!(fx["engine"].as_str().unwrap().starts_with("mujoco"));
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() >= 300, "{} cases", cases.len());
    let mut labels = std::collections::BTreeMap::new();
    let mut worst: f64 = 0.0;
    for (i, c) in cases.iter().enumerate() {
        *labels
            .entry(c["label"].as_str().unwrap().to_string())
            .or_insert(0) += 1;
        let anat = anatomy(&c["anatomy"]);
        let n = anat.dof();
        let q = vec_of(&c["q"]);
        let qd = vec_of(&c["qd"]);
        assert_eq!(q.len(), n);
        let cfg = Configuration {
            theta: q[0],
            phi: q[1],
            x: if n == 3 { q[2] } else { 0.0 },
        };
        let qdv = Vector3::new(qd[0], qd[1], if n == 3 { qd[2] } else { 0.0 });
        let pose = Pose::new(&cfg);
        let ph = vec_of(&c["point_head"]);
        let p = HeadPoint { x: ph[0], y: ph[1] };
        let d = vec_of(&c["direction"]);
        let u = Direction::new(d[0], d[1]).unwrap();

        let mut check = |what: &str, ours: Vec<f64>, theirs: Vec<f64>| {
            let e = rel_err(&ours, &theirs);
            worst = worst.max(e);
            assert!(
                e <= TOL,
                "case {i} ({}): {what} differs by {e:e}\nours   {ours:?}\nmujoco {theirs:?}",
                c["label"]
            );
        };

        let m = dynamics::mass_matrix(&anat, &pose);
        let mm = mat_of(&c["mass_matrix"]);
        let ours: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |k| (r, k)))
            .map(|(r, k)| m[(r, k)])
            .collect();
        check("mass matrix", ours, mm.concat());

        let cor = dynamics::coriolis(&anat, &pose, &qdv);
        check(
            "coriolis",
            cor.as_slice()[..n].to_vec(),
            vec_of(&c["coriolis"]),
        );
        let g = dynamics::gravity_force(&anat, &pose);
        if anat.g() > 0.0 {
            check(
                "gravity",
                g.as_slice()[..n].to_vec(),
                vec_of(&c["gravity_force"]),
            );
        }

        let pw = pose.point_world(&anat, &p);
        check("point_world", vec![pw.x, pw.y], vec_of(&c["point_world"]));
        let cw = pose.point_world(&anat, &HeadPoint::COM);
        check("com_world", vec![cw.x, cw.y], vec_of(&c["com_world"]));
        let ow = pose.oc_world(&anat);
        check("oc_world", vec![ow.x, ow.y], vec_of(&c["oc_world"]));

        let jv = pose.point_jacobian(&anat, &p);
        let jref = mat_of(&c["jv_point"]);
        let ours: Vec<f64> = (0..2)
            .flat_map(|r| (0..n).map(move |k| (r, k)))
            .map(|(r, k)| jv[(r, k)])
            .collect();
        check("point Jacobian", ours, jref.concat());
        let jc = pose.point_jacobian(&anat, &HeadPoint::COM);
        let ours: Vec<f64> = (0..2)
            .flat_map(|r| (0..n).map(move |k| (r, k)))
            .map(|(r, k)| jc[(r, k)])
            .collect();
        check("CoM Jacobian", ours, mat_of(&c["jv_com"]).concat());
        check(
            "angular Jacobian",
            ANGULAR_JACOBIAN.as_slice()[..n].to_vec(),
            vec_of(&c["jw"]),
        );

        let a = admittance(&anat, &cfg, &p, &u).unwrap();
        check(
            "lambda_vw",
            vec![a.lambda_vw.x, a.lambda_vw.y],
            vec_of(&c["lambda_vw"]),
        );
        check(
            "lambda_v",
            a.lambda_v.transpose().as_slice().to_vec(),
            mat_of(&c["lambda_v"]).concat(),
        );
        check(
            "com_admittance",
            a.com_admittance.transpose().as_slice().to_vec(),
            mat_of(&c["com_admittance"]).concat(),
        );
        // Scalars: compare relative to the vector they are projected from, so
        // that an FRA near zero (a force through the rotation centre) is not
        // held to a relative error it cannot have.
        let lvw_scale = rel_scale(&vec_of(&c["lambda_vw"]));
        let lv_scale = rel_scale(&mat_of(&c["lambda_v"]).concat());
        check(
            "fra",
            vec![a.fra / lvw_scale],
            vec![f(&c["fra"]) / lvw_scale],
        );
        check("fla", vec![a.fla / lv_scale], vec![f(&c["fla"]) / lv_scale]);
        check("com_fla", vec![a.com_fla], vec![f(&c["com_fla"])]);
        if let Some(r) = a.ratio {
            let rr = f(&c["ratio"]);
            let e = (r - rr).abs() / (lvw_scale / a.fla).max(rr.abs());
            assert!(e <= TOL, "case {i}: ratio {r} vs {rr}");
        }
    }
    for label in ["human", "woodpecker", "random"] {
        assert!(
            labels.get(label).copied().unwrap_or(0) >= 50,
            "too few {label} cases: {labels:?}"
        );
    }
    eprintln!(
        "worst relative difference from MuJoCo over {} cases: {worst:e}",
        cases.len()
    );
}

fn rel_scale(v: &[f64]) -> f64 {
    v.iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE)
}
