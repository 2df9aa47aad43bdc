//! Speed of one three-trial fit (paper §II.C): subject 2 tensed, synthetic
//! half-sine trials (150/175/200 N, 60/70/80 ms) at the head CoM, 0.5 s
//! records at 2 kHz, default optimiser budget (DE population 32 × up to 30
//! generations, then Levenberg–Marquardt from its best and from the
//! initial population's 8 best), all cores. Then the same with
//! the loads as the 2 kHz traces a CSV upload gives: exact (zero outside
//! the pulse) and with sensor noise.

/// The service's allocator (see `src/main.rs`), so the figures are the
/// service's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use headneck::{
    fit::{FitOptions, FitProblem, fit},
    model::Subject,
    sim::ForceProfile,
    testkit::{Xorshift, lab_fit_problem},
};
use std::hint::black_box;

/// The trials' loads as a multipart CSV upload gives them: a trace at the
/// records' 2 kHz, exactly zero outside the pulse (`noise = 0`), or with
/// a tension sensor's noise of `noise` N RMS (deterministic), which makes
/// every sample a kink and so a breakpoint.
fn as_traces(mut p: FitProblem, noise: f64) -> FitProblem {
    let mut rng = Xorshift::new(1);
    for trial in &mut p.trials {
        let fx: Vec<f64> = trial
            .t
            .iter()
            .map(|&t| trial.force.at(t).x + noise * 12f64.sqrt() * (rng.uniform() - 0.5))
            .collect();
        let fy = vec![0.0; fx.len()];
        trial.force = ForceProfile::trace(trial.t.clone(), fx, fy).unwrap();
    }
    p
}

/// The three half-sine trials of subject 2 tensed.
fn problem() -> FitProblem {
    lab_fit_problem(&Subject::get(2).unwrap().tensed)
}

fn bench(c: &mut Criterion) {
    let p = problem();
    let mut g = c.benchmark_group("fit");
    g.sample_size(10);
    g.bench_function("three_trials_2kHz", |b| {
        b.iter(|| black_box(fit(&p, FitOptions::default(), &mut |_| true).unwrap().cost))
    });
    g.bench_function("one_objective_evaluation", |b| {
        b.iter(|| black_box(p.cost(&[20.0, 30.0, 2.8, 3.0])))
    });
    // The same two rows for the loads as traces: exact, then noisy (the
    // row names are the ones the README quotes).
    for (suffix, noise) in [("", 0.0), (", 0.5 N noise", 0.5)] {
        let q = as_traces(problem(), noise);
        g.bench_function(
            format!("three_trials_2kHz, loads as CSV traces{suffix}"),
            |b| b.iter(|| black_box(fit(&q, FitOptions::default(), &mut |_| true).unwrap().cost)),
        );
        g.bench_function(
            format!("one_objective_evaluation, loads as CSV traces{suffix}"),
            |b| b.iter(|| black_box(q.cost(&[20.0, 30.0, 2.8, 3.0]))),
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
