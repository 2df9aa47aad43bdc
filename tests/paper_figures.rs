//! The paper's qualitative findings (MODEL.md §8, Figs. 3, 4a, 6, 7) with
//! the built-in profiles, through the library the service uses.

use headneck::{
    model::{Anatomy, Configuration, Direction, HeadPoint, Preset, admittance, landmarks},
    reproduce,
    study::sweep::{Contact, SweepGrids, SweepSpec, sweep},
};

fn landmark(preset: Preset, name: &str) -> HeadPoint {
    let anat = Anatomy::preset(preset);
    landmarks(preset, &anat)
        .into_iter()
        .find(|l| l.name == name)
        .unwrap()
        .point
}

/// Fig. 3's setting (the reproduction's): a vertical plane in front of the
/// face, horizontal force (the plane normal, pushing backward), 20° × 20°
/// of C7 × OC about upright, 32 × 32 ≈ 1000 configurations.
fn fig3() -> (SweepSpec, SweepGrids) {
    let spec = reproduce::fig3_spec();
    let g = sweep(&spec, &|| false).unwrap();
    (spec, g)
}

#[test]
fn fig3_small_posture_changes_change_fra_by_more_than_100_percent() {
    let (spec, g) = fig3();
    let n = 32;
    let step = 20.0 / 31.0;
    let mut worst: f64 = 0.0;
    for i in 0..n {
        for j in 0..n {
            for di in 0..n - i {
                for dj in 0..n - j {
                    if (di, dj) == (0, 0) || (di as f64 * step).hypot(dj as f64 * step) > 5.0 {
                        continue;
                    }
                    let a = g.fra[i * n + j];
                    let b = g.fra[(i + di) * n + j + dj];
                    worst = worst.max((a - b).abs() / a.abs().min(b.abs()));
                }
            }
        }
    }
    assert!(worst > 1.0, "largest relative change within 5°: {worst}");
    // "by orders of magnitude": the FRA spans more than 10× over the grid.
    let s = g.summary();
    assert!(s.max_abs_fra.value.abs() > 10.0 * s.min_abs_fra.value.abs());
    assert_eq!(spec.c7.steps * spec.oc.steps, 1024);
}

#[test]
fn fig3_contact_jumps_from_chin_to_forehead() {
    let (spec, g) = fig3();
    let Contact::Plane { profile, .. } = &spec.contact else {
        unreachable!()
    };
    let chin = landmark(Preset::Human, "chin");
    let contact = g.contact.as_ref().unwrap();
    let region = |k: usize| {
        let v = profile.vertices()[contact[k] as usize];
        if v.y < chin.y + 0.02 {
            "chin"
        } else if v.y > 0.0 {
            "forehead"
        } else {
            "mid-face"
        }
    };
    // Two neighbouring cells whose contacts are chin and forehead.
    let n = 32;
    let jump = (0..n).any(|i| {
        (0..n - 1).any(|j| {
            let (a, b) = (region(i * n + j), region(i * n + j + 1));
            (a == "chin" && b == "forehead") || (a == "forehead" && b == "chin")
        })
    });
    assert!(jump, "no chin↔forehead boundary in the Fig. 3 grid");
}

#[test]
fn fig4a_chin_rotates_the_head_more_than_the_forehead() {
    let anat = Anatomy::human();
    let q = Configuration::default();
    let fra = |name: &str| {
        admittance(
            &anat,
            &q,
            &landmark(Preset::Human, name),
            &Direction::BACKWARD,
        )
        .unwrap()
        .fra
    };
    assert!(
        fra("chin").abs() > fra("forehead").abs(),
        "chin {} forehead {}",
        fra("chin"),
        fra("forehead")
    );
}

fn woodpecker_grid() -> SweepGrids {
    sweep(&reproduce::fig6_spec(), &|| false).unwrap()
}

#[test]
fn fig6_woodpecker_nominal_posture_is_in_the_lowest_quarter_of_fra() {
    let g = woodpecker_grid();
    let nominal = g.fra[20 * 41 + 20].abs();
    let below = g.fra.iter().filter(|f| f.abs() < nominal).count() as f64 / g.fra.len() as f64;
    assert!(
        below < 0.25,
        "nominal |FRA| {nominal} exceeds {:.0}% of the ±20° map",
        below * 100.0
    );
}

#[test]
fn fig7_woodpecker_ratio_stays_near_paper_value() {
    let r = woodpecker_grid().summary().max_ratio.unwrap().value;
    // Paper: ≤ 1.84 rad/m within ±20° of nominal.
    assert!((1.0..=3.0).contains(&r), "max FRA/FLA {r} rad/m");
}

/// Joint limits used: C7 ±50° (the T1–C2 range "over 100 degrees", paper
/// §II.E, ref. [31]) and OC ±10° (a 20° flexion–extension range, ref.
/// [30]); horizontal force at every vertex of the face.
#[test]
fn fig7_human_max_ratio_over_the_joint_limits() {
    let max = reproduce::fig7_human_ratios()
        .unwrap()
        .into_iter()
        .fold(0.0f64, f64::max);
    // Paper: up to 12.27 rad/m.
    assert!((5.0..=25.0).contains(&max), "max FRA/FLA {max} rad/m");
}

#[test]
fn sweeps_are_bitwise_identical_for_any_thread_count() {
    let (spec, _) = fig3();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sweep(&spec, &|| false).unwrap())
    };
    let one = run(1);
    for t in [2, 4] {
        let other = run(t);
        assert!(
            one.fra
                .iter()
                .zip(&other.fra)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(
            one.fla
                .iter()
                .zip(&other.fla)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(
            one.ratio
                .iter()
                .zip(&other.ratio)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(one.contact, other.contact);
    }
}
