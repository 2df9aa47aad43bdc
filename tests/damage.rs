//! DAMAGE against the UVA-CAB/DAMAGE reference (MODEL.md §7): the example
//! trace of that repository (BSD-3, `tests/fixtures/uva-damage/LICENSE`),
//! whose own Newmark-β code gives 0.2166 for the sagittal (Y) axis alone.
//! Tolerance ±0.001, as the issue states.

use headneck::sim::damage;

#[test]
fn damage_of_the_uva_example_y_axis() {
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
    assert_eq!(t.len(), 1051);
    let d = damage(&t, &ay).unwrap();
    eprintln!("DAMAGE of the UVA example, Y axis: {d:.5} (reference 0.2166)");
    assert!((d - 0.2166).abs() <= 0.001, "DAMAGE {d}");
}
