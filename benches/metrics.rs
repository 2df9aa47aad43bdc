//! Speed of the injury metrics (`src/sim/metrics.rs`), on the traces the
//! `impact` bench simulates (the 300 ms laboratory impact at 10 kHz and
//! 2 kHz output), and HIC on the worst records its cost bound admits.
//!
//! - `damage`: the exact oscillator (closed-form steps and every turning
//!   point), beside `newmark`, the Newmark-β average-acceleration scheme
//!   of the UVA reference code that it replaced (written here from its
//!   recurrence, only to time it: it is 2.2 % off at 5 ms sampling).
//! - `hic15 + hic36` over the lab trace's resultant linear acceleration,
//!   beside the same without the block hulls (`hics_without_hulls`, the
//!   search before 2026-12-21: the same result).
//! - `all metrics`: `kinematic_metrics`, as a simulation's answer runs it.
//! - `hic_worst`: 1 000 000 samples at 83 kHz (just inside the service's
//!   bound) of a spike train drawn from {0, 0, 0, 1000, 10⁶} g, which
//!   defeats HIC's start bounds, so every sample pair within the windows
//!   is judged (`hic_pairs`), and a sawtooth of 32-sample teeth, which defeats the
//!   block hulls too; the service refuses records over 3·10⁹ HIC36
//!   pairs (`MAX_HIC_PAIRS`).

/// The service's allocator (see `src/main.rs`), so the figures are the
/// service's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use headneck::{
    sim::{
        damage, kinematic_metrics,
        metrics::{
            DAMAGE_BETA, DAMAGE_C, DAMAGE_K, G0, MAX_HIC_PAIRS, hic_pairs, hics, hics_without_hulls,
        },
        simulate,
    },
    testkit::{self, Xorshift},
};
use std::{hint::black_box, time::Duration};

/// Newmark-β, γ = ½, β = ¼, on the samples (the UVA DAMAGE code's scheme).
fn newmark(t: &[f64], alpha: &[f64]) -> f64 {
    let (k, c) = (DAMAGE_K, DAMAGE_C);
    let (mut d, mut v, mut a) = (0.0, 0.0, alpha[0]);
    let mut max: f64 = 0.0;
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let pv = v + 0.5 * h * a;
        let pd = d + h * v + 0.25 * h * h * a;
        a = (alpha[i] - c * pv - k * pd) / (1.0 + 0.5 * c * h + 0.25 * k * h * h);
        v = pv + 0.5 * h * a;
        d = pd + 0.25 * h * h * a;
        max = max.max(d.abs());
    }
    DAMAGE_BETA * max
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("metrics");
    for rate in [10_000.0, 2_000.0] {
        let trace = simulate(&testkit::lab_impact(rate), &|| false).unwrap();
        let (t, alpha) = (&trace.t, &trace.angular_acceleration);
        let lin: Vec<f64> = trace
            .linear_acceleration
            .iter()
            .map(|a| a[0].hypot(a[1]))
            .collect();
        let lin_g: Vec<f64> = lin.iter().map(|a| a / G0).collect();
        let n = t.len();
        g.bench_function(format!("damage, {n} samples"), |b| {
            b.iter(|| black_box(damage(black_box(t), black_box(alpha))))
        });
        g.bench_function(format!("newmark (replaced), {n} samples"), |b| {
            b.iter(|| black_box(newmark(black_box(t), black_box(alpha))))
        });
        g.bench_function(format!("hic15 + hic36, {n} samples"), |b| {
            b.iter(|| black_box(hics(black_box(t), black_box(&lin_g), [0.015, 0.036])))
        });
        g.bench_function(
            format!("hic15 + hic36 without the block hulls, {n} samples"),
            |b| {
                b.iter(|| {
                    black_box(hics_without_hulls(
                        black_box(t),
                        black_box(&lin_g),
                        [0.015, 0.036],
                    ))
                })
            },
        );
        g.bench_function(format!("all metrics, {n} samples"), |b| {
            b.iter(|| {
                black_box(kinematic_metrics(
                    black_box(t),
                    Some(&trace.angular_velocity),
                    Some(alpha),
                    Some(&lin),
                ))
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("hic_worst");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(15));
    // 1 000 000 samples at 83 kHz: just inside `MAX_HIC_PAIRS`.
    let n = 1_000_000;
    let rate = 83_000.0;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    assert!(hic_pairs(&t, 0.036) <= MAX_HIC_PAIRS);
    let pairs = hic_pairs(&t, 0.015) + hic_pairs(&t, 0.036);
    let mut rng = Xorshift::new(7);
    let levels = [0.0, 0.0, 0.0, 1000.0, 1e6];
    let spikes: Vec<f64> = (0..n)
        .map(|_| levels[((rng.uniform() * 5.0) as usize).min(4)])
        .collect();
    let sawtooth: Vec<f64> = (0..n)
        .map(|i| 1e6 * (1.0 - (i % 32) as f64 / 32.0))
        .collect();
    for (name, a) in [("spike train", &spikes), ("32-sample sawtooth", &sawtooth)] {
        g.bench_function(
            format!("hic15 + hic36, {name}, 1e6 samples at 83 kHz, {pairs} pairs"),
            |b| b.iter(|| black_box(hics(black_box(&t), a, [0.015, 0.036]))),
        );
        g.bench_function(format!("the same without the block hulls, {name}"), |b| {
            b.iter(|| black_box(hics_without_hulls(black_box(&t), a, [0.015, 0.036])))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
