//! Speed of the sweep kernel on a 1000 × 1000 grid (C7 ±20°, OC ±20°),
//! point mode and plane mode (human_face, vertical plane in front), on the
//! default rayon pool (all cores). Compare with the NumPy peer:
//! `python3 tools/peer/sweep_numpy.py` (same grid, same closed form).

/// The service's allocator (see `src/main.rs`), so the figures are the
/// service's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use headneck::{
    model::{Anatomy, BuiltinProfile, Direction, HeadPoint},
    study::sweep::{AngleRange, Contact, SweepSpec, sweep},
};
use std::hint::black_box;

fn spec(contact: Contact) -> SweepSpec {
    SweepSpec {
        anatomy: Anatomy::human(),
        c7: AngleRange {
            from: -20.0,
            to: 20.0,
            steps: 1000,
        },
        oc: AngleRange {
            from: -20.0,
            to: 20.0,
            steps: 1000,
        },
        contact,
        direction: Direction::BACKWARD,
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep_1000x1000");
    g.throughput(Throughput::Elements(1_000_000));
    g.sample_size(20);
    let point = spec(Contact::Point(HeadPoint {
        x: 0.093,
        y: -0.116,
    }));
    g.bench_function("point", |b| {
        b.iter(|| black_box(sweep(&point, &|| false).unwrap()))
    });
    let plane = spec(Contact::Plane {
        normal: Direction::new(-1.0, 0.0).unwrap(),
        profile: BuiltinProfile::HumanFace.profile(),
    });
    g.bench_function("plane_human_face", |b| {
        b.iter(|| black_box(sweep(&plane, &|| false).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
