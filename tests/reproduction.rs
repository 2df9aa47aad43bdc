//! `headneck reproduce` (issue: the paper reproduced): the committed
//! `docs/reproduction.md`, `docs/numbers.json` and `docs/figures/` are what
//! the library computes now, and the trends of MODEL.md §8 hold.
//!
//! After a deliberate change to the model, refresh the committed copy with
//! `cargo run --release -- reproduce --out docs` and review the diff.

use std::path::Path;

use headneck::reproduce::{self, DURATIONS_MS, Numbers};

fn docs() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/docs"))
}

const REFRESH: &str =
    "refresh with `cargo run --release -- reproduce --out docs` and review the diff";

#[test]
fn committed_reproduction_is_what_the_library_computes_now() {
    let r = reproduce::run().unwrap();
    let committed = std::fs::read_to_string(docs().join("reproduction.md")).unwrap();
    assert!(
        committed == reproduce::report(&r.numbers),
        "docs/reproduction.md is stale: {REFRESH}"
    );
    let json = serde_json::to_string_pretty(&r.numbers).unwrap() + "\n";
    let committed = std::fs::read_to_string(docs().join("numbers.json")).unwrap();
    assert!(committed == json, "docs/numbers.json is stale: {REFRESH}");
    assert_eq!(r.figures.len(), 11, "Figs. 2, 3, 4a, 4b, 5a–e, 6, 7");
    for f in &r.figures {
        let committed = std::fs::read_to_string(docs().join("figures").join(f.file))
            .unwrap_or_else(|e| panic!("docs/figures/{}: {e}; {REFRESH}", f.file));
        assert!(
            committed == f.svg,
            "docs/figures/{} is stale: {REFRESH}",
            f.file
        );
        assert!(f.svg.starts_with("<svg") || f.svg.starts_with("<?xml"));
    }
    // Every figure is linked from the report.
    for f in &r.figures {
        assert!(
            reproduce::report(&r.numbers).contains(&format!("(figures/{})", f.file)),
            "{} not linked",
            f.file
        );
    }
}

#[test]
fn reproduction_is_deterministic_and_written_as_documented() {
    let a = reproduce::run().unwrap();
    let dir = std::env::temp_dir().join(format!("headneck-reproduce-{}", std::process::id()));
    reproduce::write(&a, &dir).unwrap();
    let b = reproduce::run().unwrap();
    assert_eq!(a.numbers, b.numbers);
    assert_eq!(
        std::fs::read_to_string(dir.join("reproduction.md")).unwrap(),
        reproduce::report(&b.numbers)
    );
    for f in &b.figures {
        assert_eq!(
            std::fs::read_to_string(dir.join("figures").join(f.file)).unwrap(),
            f.svg
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn numbers() -> Numbers {
    reproduce::run().unwrap().numbers
}

fn at(ms: f64) -> usize {
    DURATIONS_MS.iter().position(|&d| d == ms).unwrap()
}

/// MODEL.md §8, Fig. 5a: at 6 N·s the mean reduction of peak angular
/// velocity grows with duration and exceeds 25 % at 160 ms.
#[test]
fn fig5a_velocity_reduction_grows_with_duration() {
    let n = numbers();
    let v = &n.fig5a.reduction_velocity;
    assert!(v.windows(2).all(|w| w[1] > w[0]), "{v:?}");
    assert!(v[at(160.0)] > 25.0, "{v:?}");
}

/// Fig. 5b: at 50 N·s the reduction is between 5 % and 25 % for 10–40 ms.
#[test]
fn fig5b_velocity_reduction_is_modest_for_football_durations() {
    let n = numbers();
    for ms in [10.0, 15.0, 20.0, 25.0, 30.0, 40.0] {
        let r = n.fig5b.reduction_velocity[at(ms)];
        assert!((5.0..=25.0).contains(&r), "{ms} ms: {r} %");
    }
}

/// Fig. 5a/b: peak angular acceleration *increases* with activation
/// (negative reduction) for 5 ms impacts, at both impulses — by more than
/// 30 %, the departure from the paper's "< 30 %" the report states.
#[test]
fn short_impacts_raise_peak_acceleration_with_activation() {
    let n = numbers();
    let report = reproduce::report(&n);
    for f in [&n.fig5a, &n.fig5b] {
        let r = f.reduction_acceleration[at(5.0)];
        assert!(r < -30.0, "{} N·s, 5 ms: {r} %", f.impulse);
    }
    assert!(report.contains("by more than 30 % at 5 ms"), "{report}");
}

/// The paper's central claim: across the Fig. 3 grid the FRA varies by
/// more than 10×, while for 25–160 ms impacts at 6 and 50 N·s activation
/// changes the mean peak angular acceleration by less than 30 %.
#[test]
fn posture_matters_more_than_activation() {
    let n = numbers();
    assert_eq!(n.fig3.cells, 1024, "Fig. 3's ≈ 1000 configurations");
    assert!(n.fig3.span > 10.0, "FRA span {}", n.fig3.span);
    assert!(n.fig3.max_change_within_5deg > 100.0);
    // The report says the > 100 % holds near the FRA's zeros only: away
    // from them the largest change within 5° is below 100 %.
    let away = n.fig3.max_change_away_from_zeros;
    assert!(
        away.is_finite() && away > 0.0 && away < 100.0,
        "away from the zeros: {away} %"
    );
    for f in [&n.fig5a, &n.fig5b] {
        for (d, r) in DURATIONS_MS.iter().zip(&f.reduction_acceleration) {
            if (25.0..=160.0).contains(d) {
                assert!(r.abs() < 30.0, "{} N·s, {d} ms: {r} %", f.impulse);
            }
        }
    }
}

/// Figs. 3, 4, 6, 7: the qualitative findings the report quotes.
#[test]
fn figure_findings_hold() {
    let n = numbers();
    assert!(n.fig3.chin_forehead_jump);
    assert!(
        n.fig3.iso_spread < 5.0,
        "iso-ψ spread {} %",
        n.fig3.iso_spread
    );
    assert!(n.fig4a.chin.abs() > n.fig4a.forehead.abs());
    assert!(n.fig4a.interior_minimum);
    assert!(n.fig4b.r > 0.9, "Fig. 4b r = {}", n.fig4b.r);
    assert!(n.fig6.nominal_percentile < 25.0);
    assert!(n.fig7.woodpecker_max < n.fig7.human_max / 3.0);
    assert!((1.0..=3.0).contains(&n.fig7.woodpecker_max));
    assert!((5.0..=25.0).contains(&n.fig7.human_max));
}

/// The README's reproduction figures are the committed `docs/numbers.json`
/// (which the test above ties to the code) at the README's precision: a
/// refresh that moves a number fails here until the README says it too.
#[test]
fn readme_quotes_the_committed_numbers() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let n: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(docs().join("numbers.json")).unwrap())
            .unwrap();
    let f = |path: &str| {
        n.pointer(path)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or_else(|| panic!("numbers.json lacks {path}"))
    };
    let signed = |v: f64| {
        let s = format!("{:.1}", v.abs());
        if v < 0.0 && s != "0.0" {
            format!("−{s}")
        } else {
            s
        }
    };
    let mut quotes = vec![
        format!(
            "(measured: {:.0}×)",
            f("/fig3/max_change_within_5deg") / 100.0
        ),
        format!(
            "largest it is at most\n  {:.0} % —",
            f("/fig3/max_change_away_from_zeros")
        ),
        format!("the FRA spans {:.0}×", f("/fig3/span")),
        format!(
            "({:.2} vs {:.2} rad/s² per N)",
            f("/fig4a/chin").abs(),
            f("/fig4a/forehead").abs()
        ),
        format!("({:.0} %)", f("/fig6/nominal_percentile")),
        format!("{:.2} rad/m (paper 1.84)", f("/fig7/woodpecker_max")),
        format!("{:.1} rad/m (paper 12.27)", f("/fig7/human_max")),
        format!(
            "**r = {:.3}, slope {:.2}**",
            f("/fig4b/r"),
            f("/fig4b/slope")
        ),
    ];
    // The activation table's columns: these durations of numbers.json's.
    let durations: Vec<f64> = n["durations_ms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let columns: Vec<usize> = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 80.0, 160.0]
        .iter()
        .map(|d| durations.iter().position(|x| x == d).unwrap())
        .collect();
    for (fig, impulse) in [("fig5a", "6 N·s"), ("fig5b", "50 N·s")] {
        for (series, what) in [("reduction_velocity", "ω"), ("reduction_acceleration", "α")] {
            let cells: Vec<String> = columns
                .iter()
                .map(|&k| signed(f(&format!("/{fig}/{series}/{k}"))))
                .collect();
            quotes.push(format!(
                "| {impulse}, {what} reduction % | {} |",
                cells.join(" | ")
            ));
        }
    }
    for q in &quotes {
        assert!(
            readme.contains(q.as_str()),
            "README.md does not say {q:?} (docs/numbers.json's figure at the README's precision)"
        );
    }
}
