//! Speed of one admittance evaluation (mass matrix, Cholesky, Jacobians,
//! Gram products) at varying postures.

/// The service's allocator (see `src/main.rs`), so the figures are the
/// service's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use headneck::model::{Anatomy, Configuration, Direction, HeadPoint, admittance};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let anat = Anatomy::human();
    let p = HeadPoint { x: 0.09, y: -0.07 };
    let u = Direction::BACKWARD;
    let mut i = 0u32;
    c.bench_function("admittance/one_case", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let q = Configuration::from_degrees(f64::from(i % 40) - 20.0, f64::from(i % 37) - 18.0);
            black_box(admittance(&anat, black_box(&q), &p, &u).unwrap().fra)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
