//! Speed of one 300 ms laboratory impact (paper §II.B): subject 2 tensed,
//! 180 N half-sine over 70 ms at the head CoM, upright, gravity with
//! preload, default tolerances (rtol 1e-9, atol 1e-11), one core; and the
//! same at the loosest rtol reaching the peers' 1e-6 accuracy.
//! Compare with `python3 tools/peer/impact_peers.py` (SciPy DOP853 and
//! MuJoCo RK4 on the same impact).

/// The service's allocator (see `src/main.rs`), so the figures are the
/// service's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use headneck::{sim::simulate, testkit};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("impact_300ms_lab");
    for rate in [10_000.0, 2_000.0] {
        let spec = testkit::lab_impact(rate);
        g.bench_function(format!("simulate, {} Hz output", rate as u32), |b| {
            b.iter(|| black_box(simulate(&spec, &|| false).unwrap().angular_velocity[1]))
        });
        g.bench_function(
            format!("simulate + metrics, {} Hz output", rate as u32),
            |b| b.iter(|| black_box(simulate(&spec, &|| false).unwrap().metrics().bric)),
        );
    }
    // At the peers' accuracy: the loosest rtol meeting 1e-6 of the peak
    // angular velocity, found by the protocol the SciPy peer uses
    // (`testkit::LAB_RTOL_AT_1E6`, checked in `tests/oracle_impacts.rs`).
    let mut spec = testkit::lab_impact(10_000.0);
    spec.setup.tolerances.rtol = testkit::LAB_RTOL_AT_1E6;
    spec.setup.tolerances.atol = testkit::LAB_RTOL_AT_1E6 / 100.0;
    g.bench_function(
        format!(
            "simulate, 10000 Hz output, rtol {:e} (error <= 1e-6, the peers' accuracy)",
            testkit::LAB_RTOL_AT_1E6
        ),
        |b| b.iter(|| black_box(simulate(&spec, &|| false).unwrap().angular_velocity[1])),
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
