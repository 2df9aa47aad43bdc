//! DAMAGE against the UVA-CAB/DAMAGE reference (MODEL.md §7): the example
//! trace of that repository (BSD-3, `tests/fixtures/uva-damage/LICENSE`),
//! whose own Newmark-β code gives 0.2166 for the sagittal (Y) axis alone.
//! Tolerance ±0.001, as the issue states. (This crate steps the oscillator
//! exactly for the trace read as linear between samples; at this trace's
//! 0.1 ms the two differ in the sixth digit.)

use headneck::sim::damage;

/// The example trace's time and Y-axis angular acceleration.
fn uva_y() -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/uva-damage/example_data.csv"
    ))
    .unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').map(str::trim).collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.to_ascii_lowercase().contains(name))
            .unwrap()
    };
    let (it, iy) = (col("t"), col("y"));
    let (mut t, mut ay) = (Vec::new(), Vec::new());
    for l in lines.filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
        t.push(v[it]);
        ay.push(v[iy]);
    }
    (t, ay)
}

#[test]
fn damage_of_the_uva_example_y_axis() {
    let (t, ay) = uva_y();
    assert_eq!(t.len(), 1051);
    let d = damage(&t, &ay).unwrap();
    eprintln!("DAMAGE of the UVA example, Y axis: {d:.9} (reference 0.2166)");
    // The issue asks 0.2166 ± 0.001. The reference is printed to four
    // digits (±5e-5), and the exact oscillator (SciPy, the test below)
    // gives 0.2165791, 2.1e-5 from it: 1e-4 leaves room for that rounding
    // and the reference's Newmark-β scheme, and no more.
    assert!((d - 0.2166).abs() <= 1e-4, "DAMAGE {d}");
}

/// DAMAGE against SciPy (`tools/oracle/gen_damage.py` →
/// `tests/fixtures/damage.json`): the same oscillator integrated by
/// DOP853 at rtol 1e-12, its maximum over 4 000 001 instants of the
/// record (between samples too), α linear between samples. Tolerance
/// 1e-9 relative: the oracle's rtol and its grid's sampling of the peak
/// (≈ 1e-12) leave it far inside; Newmark-β at the samples, as the UVA
/// code steps (this crate before), is 2.4e-5 (UVA trace: 0.216574) and
/// 7 % (the 5 ms example: 0.160335) away.
#[test]
fn damage_equals_scipy_on_the_interpolated_record() {
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/damage.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let (t, ay) = uva_y();
    let readme = damage(
        &[0.0, 0.005, 0.01, 0.015, 0.02],
        &[0.0, 2000.0, 1500.0, 0.0, -500.0],
    )
    .unwrap();
    for (name, got) in [
        ("uva_example_y", damage(&t, &ay).unwrap()),
        ("readme_example", readme),
    ] {
        let want = fixture[name].as_f64().unwrap();
        eprintln!(
            "{name}: {got} vs SciPy {want} ({:.1e})",
            (got - want) / want
        );
        assert!((got - want).abs() <= 1e-9 * want, "{name}: {got} vs {want}");
    }
}
