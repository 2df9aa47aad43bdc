//! Speed of one three-trial fit (paper §II.C): subject 2 tensed, synthetic
//! half-sine trials (150/175/200 N, 60/70/80 ms) at the head CoM, 0.5 s
//! records at 2 kHz, default optimiser budget (DE population 32 × up to 60
//! generations, then Levenberg–Marquardt), all cores. Then the same with
//! the loads as the 2 kHz traces a CSV upload gives: exact (zero outside
//! the pulse) and with sensor noise.

/// The service's allocator (see `src/main.rs`), so the figures are the
/// service's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use headneck::{
    fit::{DEFAULT_BOUNDS, FitOptions, FitProblem, Trial, fit},
    model::{Anatomy, Configuration, Direction, HeadPoint, Subject},
    sim::{ForceProfile, Preload, Tolerances},
};
use std::hint::black_box;

/// The trials' loads as a multipart CSV upload gives them: a trace at the
/// records' 2 kHz, exactly zero outside the pulse (`noise = 0`), or with
/// a tension sensor's noise of `noise` N RMS (deterministic), which makes
/// every sample a kink and so a breakpoint.
fn as_traces(mut p: FitProblem, noise: f64) -> FitProblem {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64 - 0.5
    };
    for trial in &mut p.trials {
        let fx: Vec<f64> = trial
            .t
            .iter()
            .map(|&t| trial.force.at(t).x + noise * 12f64.sqrt() * u())
            .collect();
        let fy = vec![0.0; fx.len()];
        trial.force = ForceProfile::trace(trial.t.clone(), fx, fy).unwrap();
    }
    p
}

fn problem() -> FitProblem {
    let t: Vec<f64> = (0..=1000).map(|i| i as f64 / 2000.0).collect();
    let mut p = FitProblem {
        anatomy: Anatomy::human(),
        initial: Configuration::default(),
        point: HeadPoint::COM,
        preload: Preload::Gravity,
        trials: Vec::new(),
        lower: DEFAULT_BOUNDS.0,
        upper: DEFAULT_BOUNDS.1,
        tolerances: Tolerances::default(),
    };
    let s = Subject::get(2).unwrap().tensed;
    for (k, (peak, dur)) in [(150.0, 0.06), (175.0, 0.07), (200.0, 0.08)]
        .into_iter()
        .enumerate()
    {
        let force = ForceProfile::half_sine(peak, dur, 0.0, Direction::BACKWARD).unwrap();
        p.trials.push(Trial {
            force,
            t: t.clone(),
            omega: vec![0.0; t.len()],
        });
        p.trials[k].omega = p
            .simulate_trial(k, &[s.k_c7, s.k_oc, s.b_c7, s.b_oc])
            .unwrap();
    }
    p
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
    let clean = as_traces(problem(), 0.0);
    let noisy = as_traces(problem(), 0.5);
    g.bench_function("three_trials_2kHz, loads as CSV traces", |b| {
        b.iter(|| {
            black_box(
                fit(&clean, FitOptions::default(), &mut |_| true)
                    .unwrap()
                    .cost,
            )
        })
    });
    g.bench_function("one_objective_evaluation, loads as CSV traces", |b| {
        b.iter(|| black_box(clean.cost(&[20.0, 30.0, 2.8, 3.0])))
    });
    g.bench_function(
        "one_objective_evaluation, loads as CSV traces, 0.5 N noise",
        |b| b.iter(|| black_box(noisy.cost(&[20.0, 30.0, 2.8, 3.0]))),
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
