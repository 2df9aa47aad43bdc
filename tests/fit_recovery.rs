//! Recovery of known joint parameters from synthetic laboratory data
//! (MODEL.md §6, paper §II.B–C): three trials per subject, horizontal
//! half-sines at the head CoM (150–200 N, 60–80 ms), 0.5 s records at
//! 2 kHz, 1 % band-limited sensor noise; a tensed and a relaxed subject of
//! Table II.
//!
//! Criteria: the fitted VAF is at least the true parameters' VAF on the
//! same noisy data minus 0.01 points (the optimiser found the optimum);
//! the dampers come back within 10 %; the 95 % intervals hold the truth
//! as often as 95 % intervals should, and are as wide as the estimates'
//! spread over noise realisations ([`Coverage::check`]; "every interval
//! holds", asked of 80 intervals, is what calibrated 95 % intervals fail
//! about 4 times, and it was met only by intervals 7× too wide); the flag
//! says which parameters the data do not determine. Stiffnesses are not
//! held to a point value: they trade off along a valley.
//!
//! "1 % noise" is read two ways:
//! - [`Level::OfRms`]: noise RMS = 1 % of the trace's RMS, a 40 dB
//!   signal-to-noise ratio (the usual meaning of a percentage noise level).
//!   All criteria are asserted on ten noise realisations per subject, so
//!   no single lucky realisation carries them.
//! - [`Level::OfPeak`]: noise RMS = 1 % of the trace's *peak*, 1.1–3×
//!   more noise (a 0.5 s record is mostly decay, its RMS 0.34–0.88 of its
//!   peak). The optimum is asserted; the dampers are reported only: the
//!   tensed b_oc is 11 % off on the realisation used here, within 10 % on
//!   9 of 10 others (the ignored survey below).
//!
//! The flag is asserted at 20 dB (10 % of the RMS), where the relaxed
//! stiffnesses are no longer determined.

mod common;

use headneck::{
    fit::{FitOptions, FitProblem, IntervalBasis, fit, vaf},
    model::{JointParams, Subject},
    testkit::{Xorshift, lab_fit_problem},
};

/// What the 1 % noise level is 1 % of.
#[derive(Clone, Copy, Debug)]
enum Level {
    /// Of the clean trace's RMS (40 dB signal-to-noise).
    OfRms,
    /// Of the clean trace's peak magnitude.
    OfPeak,
}

/// Deterministic Gaussian noise (xorshift + Box–Muller), band-limited to
/// the paper's sensor filter (300 Hz, here two cascaded first-order
/// low-passes at 2 kHz sampling), scaled to an RMS of 1 % of the clean
/// trace's RMS or peak.
fn noisy(clean: &[f64], level: Level, amount: f64, seed: u64) -> Vec<f64> {
    let mut rng = Xorshift::new(seed);
    let white: Vec<f64> = (0..clean.len() + 8).map(|_| rng.normal()).collect();
    let a = 1.0 - (-2.0 * std::f64::consts::PI * 300.0 / 2000.0).exp();
    let (mut y1, mut y2) = (0.0, 0.0);
    let band: Vec<f64> = white
        .iter()
        .map(|w| {
            y1 += a * (w - y1);
            y2 += a * (y1 - y2);
            y2
        })
        .skip(8)
        .collect();
    let rms = (band.iter().map(|x| x * x).sum::<f64>() / band.len() as f64).sqrt();
    let reference = match level {
        Level::OfRms => (clean.iter().map(|x| x * x).sum::<f64>() / clean.len() as f64).sqrt(),
        Level::OfPeak => clean.iter().fold(0.0f64, |m, x| m.max(x.abs())),
    };
    clean
        .iter()
        .zip(&band)
        .map(|(c, n)| c + amount * reference * n / rms)
        .collect()
}

fn problem(truth: &JointParams, level: Level, seed: u64) -> FitProblem {
    noisier(truth, level, 0.01, seed)
}

/// The laboratory problem with noise of RMS `amount` × the trace's RMS or
/// peak.
fn noisier(truth: &JointParams, level: Level, amount: f64, seed: u64) -> FitProblem {
    let mut p = lab_fit_problem(truth);
    for (k, trial) in p.trials.iter_mut().enumerate() {
        trial.omega = noisy(&trial.omega, level, amount, seed + k as u64);
    }
    p
}

/// The fit every recovery runs: default budget, optimiser seed 42.
fn fit_seed_42(p: &FitProblem) -> headneck::fit::FitResult {
    fit(
        p,
        FitOptions {
            seed: 42,
            ..FitOptions::default()
        },
        &mut |_| true,
    )
    .unwrap()
}

/// The criteria on one realisation (the optimum; the dampers when
/// `damper_tol` is given); returns the fit and its damper deviations
/// `[b_c7, b_oc]` (relative). `damper_tol`: the relative tolerance the
/// dampers are held to, or `None` to report them only. The intervals are
/// judged over many realisations ([`Coverage`]), not on one.
fn recover(
    name: &str,
    truth: JointParams,
    level: Level,
    amount: f64,
    seed: u64,
    damper_tol: Option<f64>,
) -> (headneck::fit::FitResult, [f64; 2]) {
    let p = noisier(&truth, level, amount, seed);
    let tv = [truth.k_c7, truth.k_oc, truth.b_c7, truth.b_oc];
    let true_vaf: Vec<f64> = p.vafs(&tv).unwrap();
    let true_mean = true_vaf.iter().sum::<f64>() / 3.0;
    let r = fit_seed_42(&p);
    eprintln!(
        "{name}, noise {amount} {level:?} seed {seed}: truth {tv:?} (VAF {true_mean:.4}) → fit [{:.3}, {:.3}, {:.4}, {:.4}] VAF {:.4}, cost {:.4e}, {} evaluations ({} searching, {} on the intervals), {} generations",
        r.joints.k_c7,
        r.joints.k_oc,
        r.joints.b_c7,
        r.joints.b_oc,
        r.mean_vaf,
        r.cost,
        r.evaluations,
        r.evaluations.saturating_sub(r.interval_evaluations),
        r.interval_evaluations,
        r.generations
    );
    // Noisy residuals are far above the integrator's error: profiled.
    assert_eq!(r.basis, IntervalBasis::Profile, "{name}");
    assert!(r.integration_error.is_some_and(|e| e > 0.0), "{name}");
    // The reported cost is the fitted point's, to the bit.
    let fitted = [r.joints.k_c7, r.joints.k_oc, r.joints.b_c7, r.joints.b_oc];
    assert_eq!(r.cost.to_bits(), p.cost(&fitted).to_bits(), "{name}");
    // The search: the initial population, one per candidate per
    // generation, then the local stage (its first point at least); the
    // intervals: the Gauss–Newton guess's four, then at least one per end.
    let population = FitOptions::default().population;
    let searched = r.evaluations.saturating_sub(r.interval_evaluations);
    assert!(
        searched > population * (r.generations + 1) && r.interval_evaluations >= 4 + 8,
        "{name}: {searched} evaluations searching, {} on the intervals",
        r.interval_evaluations
    );
    for (i, (prm, t)) in r.parameters.iter().zip(tv).enumerate() {
        eprintln!(
            "  param {i}: {:.4} in [{:.4}, {:.4}] determined={}, truth {t} {}",
            prm.value,
            prm.interval[0],
            prm.interval[1],
            prm.determined,
            if prm.interval[0] <= t && t <= prm.interval[1] {
                "inside"
            } else {
                "OUTSIDE"
            }
        );
    }
    assert!(
        r.mean_vaf >= true_mean - 0.01,
        "{name}, seed {seed}: VAF {} < truth's {true_mean} − 0.01",
        r.mean_vaf
    );
    let dev = [
        (r.joints.b_c7 - truth.b_c7) / truth.b_c7,
        (r.joints.b_oc - truth.b_oc) / truth.b_oc,
    ];
    eprintln!(
        "  damper deviations: b_c7 {:+.1}%, b_oc {:+.1}%",
        dev[0] * 100.0,
        dev[1] * 100.0
    );
    if let Some(tol) = damper_tol {
        assert!(
            dev.iter().all(|d| d.abs() <= tol),
            "{name}, seed {seed}: dampers off by {dev:?}"
        );
    }
    (r, dev)
}

/// The intervals of many fits of one subject on independent noise
/// realisations, against the truth.
#[derive(Default)]
struct Coverage {
    fits: usize,
    /// Per parameter: intervals holding the truth.
    held: [usize; 4],
    /// Per parameter: Σ reported standard deviation (width / 3.92).
    sd: [f64; 4],
    /// Per parameter: Σ (estimate − truth)².
    dev2: [f64; 4],
}

impl Coverage {
    fn add(&mut self, r: &headneck::fit::FitResult, truth: &JointParams) {
        let tv = [truth.k_c7, truth.k_oc, truth.b_c7, truth.b_oc];
        self.fits += 1;
        for (k, (prm, t)) in r.parameters.iter().zip(tv).enumerate() {
            self.held[k] += usize::from(prm.interval[0] <= t && t <= prm.interval[1]);
            self.sd[k] += (prm.interval[1] - prm.interval[0]) / 3.92;
            self.dev2[k] += (prm.value - t).powi(2);
        }
    }

    /// 95 % intervals hold the truth 95 % of the time, and their width is
    /// the estimates' spread: over n = 10 fits of 4 parameters, at least
    /// 35 of 40 hold (a calibrated interval fails that with probability
    /// 1.4 %) and at least 7 of 10 for each parameter (0.1 %); the mean
    /// reported standard deviation is 0.5–3× the estimates' RMS deviation
    /// from the truth. For calibrated intervals that ratio would lie in
    /// 0.70–1.75 (the RMS of 10 draws: √(χ²₁₀/10) between its 2.5 and
    /// 97.5 % points, 0.57 and 1.43); the band is wider on purpose, and so
    /// is a looser check than calibration: profile intervals widened to
    /// hold other minima about as good (README) are conservative, and the
    /// tensed subjects' ratios read 1.4–2.0. What it does catch: intervals
    /// counting the residuals' autocorrelation twice were 7× too wide, and
    /// too-narrow Gauss–Newton ones (which missed a curved valley) fell
    /// under 0.5.
    fn check(&self, name: &str) {
        let n = self.fits as f64;
        for k in 0..4 {
            let ratio = (self.sd[k] / n) / (self.dev2[k] / n).sqrt();
            eprintln!(
                "{name} parameter {k}: {}/{} intervals hold the truth; reported SD / RMS deviation = {ratio:.2}",
                self.held[k], self.fits
            );
            assert!(
                10 * self.held[k] >= 7 * self.fits,
                "{name}: parameter {k} held in {}/{}",
                self.held[k],
                self.fits
            );
            assert!(
                (0.5..=3.0).contains(&ratio),
                "{name}: parameter {k} reported SD / RMS deviation {ratio}"
            );
        }
        let held: usize = self.held.iter().sum();
        assert!(
            8 * held >= 7 * 4 * self.fits,
            "{name}: {held}/{} intervals hold",
            4 * self.fits
        );
    }
}

#[test]
fn vaf_of_a_perfect_fit_is_100() {
    assert!((vaf(&[1.0, 2.0], &[1.0, 2.0]) - 100.0).abs() < 1e-12);
}

/// Every criterion on ten noise realisations (seeds 100–1000) of each
/// subject at 40 dB: the optimum and the dampers within 10 % on each; the
/// intervals' coverage and width over the ten ([`Coverage::check`]).
#[test]
fn recovers_tensed_and_relaxed_subjects_over_ten_noise_realisations() {
    for (name, truth) in [
        ("subject 2 tensed", Subject::get(2).unwrap().tensed),
        ("subject 2 relaxed", Subject::get(2).unwrap().relaxed),
    ] {
        let mut coverage = Coverage::default();
        let mut worst = 0.0f64;
        for s in 1..=10u64 {
            let (r, dev) = recover(name, truth, Level::OfRms, 0.01, s * 100, Some(0.10));
            coverage.add(&r, &truth);
            worst = dev.iter().fold(worst, |m, d| m.max(d.abs()));
        }
        eprintln!("{name}: worst damper deviation {:.1} %", worst * 100.0);
        coverage.check(name);
    }
}

/// At the harsher reading (1 % of peak) the optimum holds, and the
/// dampers: the relaxed within 10 %, the tensed within 25 % (b_oc is +11 %
/// on this realisation, within 10 % on 9 of 10 others: the ignored survey
/// below).
#[test]
fn at_one_percent_of_peak_the_optimum_holds() {
    let (_, dev) = recover(
        "subject 2 tensed",
        Subject::get(2).unwrap().tensed,
        Level::OfPeak,
        0.01,
        7,
        None,
    );
    assert!(dev.iter().all(|d| d.abs() <= 0.25), "{dev:?}");
    recover(
        "subject 2 relaxed",
        Subject::get(2).unwrap().relaxed,
        Level::OfPeak,
        0.01,
        7,
        Some(0.10),
    );
}

/// The flag says what the data cannot determine: at 20 dB (noise RMS 10 %
/// of the trace's) a relaxed neck's stiffnesses (1.2 and 0.55 N·m/rad)
/// are not determined, its dampers are; the tensed neck's k_oc is not, the
/// other three are; on each of three noise realisations. At 40 dB every
/// parameter of both is (the intervals' widths are checked against the
/// estimates' spread above).
#[test]
fn at_twenty_db_the_relaxed_stiffnesses_are_flagged() {
    let s2 = Subject::get(2).unwrap();
    for seed in [1017, 1034, 1051] {
        for (name, truth, expected) in [
            ("subject 2 relaxed", s2.relaxed, [false, false, true, true]),
            ("subject 2 tensed", s2.tensed, [true, false, true, true]),
        ] {
            let (r, _) = recover(name, truth, Level::OfRms, 0.1, seed, None);
            let flags: Vec<bool> = r.parameters.iter().map(|p| p.determined).collect();
            assert_eq!(flags, expected, "{name}, seed {seed}");
        }
    }
}

#[test]
fn same_seed_same_result_for_any_thread_count() {
    let p = problem(&Subject::get(3).unwrap().tensed, Level::OfPeak, 3);
    let opts = FitOptions {
        seed: 9,
        generations: 6,
        local_iterations: 3,
        ..FitOptions::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| fit(&p, opts, &mut |_| true).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(4));
}

/// Survey, not a check: the damper deviations over ten noise realisations
/// (seeds 100–1000) at the harsher 1 %-of-peak reading, for subject 2
/// tensed and relaxed.
/// `cargo test --release --test fit_recovery -- --ignored --nocapture`.
#[test]
#[ignore = "a survey of noise realisations (about 30 s in release)"]
fn damper_deviation_over_noise_realisations_at_one_percent_of_peak() {
    for (name, truth) in [
        ("tensed", Subject::get(2).unwrap().tensed),
        ("relaxed", Subject::get(2).unwrap().relaxed),
    ] {
        let mut worst = Vec::new();
        for seed in 1..=10u64 {
            let p = problem(&truth, Level::OfPeak, seed * 100);
            let r = fit_seed_42(&p);
            let tv = [truth.k_c7, truth.k_oc, truth.b_c7, truth.b_oc];
            let tvaf = p.vafs(&tv).unwrap().iter().sum::<f64>() / 3.0;
            let d = [
                100.0 * (r.joints.b_c7 - truth.b_c7) / truth.b_c7,
                100.0 * (r.joints.b_oc - truth.b_oc) / truth.b_oc,
            ];
            let inside = r
                .parameters
                .iter()
                .zip(tv)
                .all(|(prm, t)| prm.interval[0] <= t && t <= prm.interval[1]);
            eprintln!(
                "{name} noise seed {}: b_c7 {:+.1}%, b_oc {:+.1}%, VAF fit − truth {:+.4}, intervals contain truth: {inside}",
                seed * 100,
                d[0],
                d[1],
                r.mean_vaf - tvaf
            );
            worst.push(d[0].abs().max(d[1].abs()));
        }
        let within = worst.iter().filter(|w| **w <= 10.0).count();
        eprintln!("{name}: {within} of 10 realisations have both dampers within 10 %");
    }
}

/// Survey, not a check: calibration of the 95 % intervals over
/// `HEADNECK_SURVEY_N` (default 10) noise realisations per subject and
/// noise reading: how often each interval holds the truth, and the
/// reported standard deviation (the interval's width / 3.92) over the
/// estimates' root-mean-square deviation from the truth (1 if calibrated).
/// `cargo test --release --test fit_recovery calibration -- --ignored --nocapture`.
#[test]
#[ignore = "a survey of noise realisations (minutes in release)"]
fn calibration_of_the_intervals_over_noise_realisations() {
    let n: u64 = std::env::var("HEADNECK_SURVEY_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let amount: f64 = std::env::var("HEADNECK_SURVEY_NOISE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.01);
    let first: u64 = std::env::var("HEADNECK_SURVEY_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    for level in [Level::OfRms, Level::OfPeak] {
        for (name, truth) in [
            ("tensed", Subject::get(2).unwrap().tensed),
            ("relaxed", Subject::get(2).unwrap().relaxed),
        ] {
            let mut coverage = Coverage::default();
            let mut flagged = [0usize; 4];
            let (mut searched, mut profiled) = (0, 0);
            let started = std::time::Instant::now();
            for seed in 1..=n {
                let p = noisier(&truth, level, amount, first + seed * 17);
                let r = fit_seed_42(&p);
                coverage.add(&r, &truth);
                searched += r.evaluations - r.interval_evaluations;
                profiled += r.interval_evaluations;
                for (f, prm) in flagged.iter_mut().zip(&r.parameters) {
                    *f += usize::from(prm.determined);
                }
            }
            for (k, f) in flagged.iter().enumerate() {
                let sd = coverage.sd[k] / n as f64;
                let rms = (coverage.dev2[k] / n as f64).sqrt();
                eprintln!(
                    "{level:?} {name} param {k}: holds {}/{n}, determined {f}/{n}, reported SD {sd:.4} / RMS deviation {rms:.4} = {:.2}",
                    coverage.held[k],
                    sd / rms
                );
            }
            eprintln!(
                "{level:?} {name}: {n} fits in {:.1} s; objective evaluations per fit: {} searching, {} profiling the intervals",
                started.elapsed().as_secs_f64(),
                searched / n as usize,
                profiled / n as usize
            );
        }
    }
}

/// Noise-free data (the protocol simulated at the truth with the fit's own
/// integrator settings): the residuals at the optimum are the integrator's
/// error, not noise, so the intervals are floored at what that error
/// cannot tell apart, measured by re-simulating the optimum at a tighter
/// tolerance, and not profiled (profile points' cost differences would be
/// integrator noise). Every interval holds the truth, every parameter is
/// determined, and the intervals cost the Gauss–Newton Jacobian and the
/// re-simulation, not a profile search (a fleet fit of this kind spent
/// 2 203 of 2 495 evaluations on intervals of ±1e-9 that excluded the
/// truth). For every subject, tensed and relaxed, at the default options
/// (seed 1).
///
/// The floor is the one that matters: fitted with the integration 100×
/// finer, the same data (the coarse integration's) put the optimum where
/// the coarse integration's error shifts it, as it shifts a fit of real
/// data; each interval holds that optimum too. The half-widths are 43 to
/// 24 000× that shift (the floor is the worst case over every error of
/// the measured size); the test asks for at least 10×, so a floor 5×
/// smaller fails it.
#[test]
fn noise_free_intervals_are_floored_at_the_integrators_error() {
    let mut closest = f64::INFINITY;
    for id in 1..=5 {
        let s = Subject::get(id).unwrap();
        for (name, truth) in [("tensed", s.tensed), ("relaxed", s.relaxed)] {
            let p = lab_fit_problem(&truth);
            let tv = [truth.k_c7, truth.k_oc, truth.b_c7, truth.b_oc];
            let r = fit(&p, FitOptions::default(), &mut |_| true).unwrap();
            let mut finer = p.clone();
            finer.tolerances.rtol /= 100.0;
            finer.tolerances.atol /= 100.0;
            let f = fit(&finer, FitOptions::default(), &mut |_| true).unwrap();
            let fv = [f.joints.k_c7, f.joints.k_oc, f.joints.b_c7, f.joints.b_oc];
            eprintln!(
                "subject {id} {name}: cost {:.2e}, {} evaluations ({} on the intervals), integration error RMS {:.2e}",
                r.cost,
                r.evaluations,
                r.interval_evaluations,
                r.integration_error.unwrap_or(f64::NAN)
            );
            assert_eq!(
                r.basis,
                IntervalBasis::IntegrationError,
                "subject {id} {name}"
            );
            for (k, (prm, t)) in r.parameters.iter().zip(tv).enumerate() {
                let w = prm.interval[1] - prm.interval[0];
                let shift = (fv[k] - prm.value).abs();
                eprintln!(
                    "  param {k}: {:.9} in [{:.9}, {:.9}] (width {:.1e} of truth), truth {t}; finer fit {:.9}, half-width / its shift {:.1}",
                    prm.value,
                    prm.interval[0],
                    prm.interval[1],
                    w / t,
                    fv[k],
                    0.5 * w / shift
                );
                for (what, v) in [("truth", t), ("finer fit", fv[k])] {
                    assert!(
                        prm.interval[0] <= v && v <= prm.interval[1],
                        "subject {id} {name}: parameter {k} interval {:?} excludes the {what} {v}",
                        prm.interval
                    );
                }
                closest = closest.min(0.5 * w / shift);
                // (A value at 0 is never determined: subject 4 relaxed's k_oc.)
                assert!(
                    prm.determined || t == 0.0,
                    "subject {id} {name}: parameter {k}"
                );
            }
            assert!(
                r.interval_evaluations <= 4 + 1,
                "subject {id} {name}: {} evaluations on the intervals",
                r.interval_evaluations
            );
        }
    }
    eprintln!("the smallest half-width is {closest:.1}× its shift");
    // Measured 43: a floor 5× smaller than the one computed fails here.
    assert!(
        closest > 10.0,
        "the smallest half-width is only {closest:.1}× the shift a finer integration makes"
    );
}

/// Levenberg–Marquardt moves along a valley beside a bound. On noise-free
/// data of the relaxed subjects 1 (k_c7 0.051, k_oc 0.001 N·m/rad) and 4
/// (0.025, 0), these seeds leave the global stage with a stiffness exactly
/// on its lower bound 0 and a cost of 37–158 (rad/s)² (the test asserts a
/// stiffness at 0 and a cost above 1, so it cannot turn vacuous when the
/// global stage changes); the local stage alone (no further starts) must
/// reach the truth's cost (0) from each. It holds a parameter at its
/// bound while the gradient pushes it out, and takes the step model's
/// minimiser within the box, not the unconstrained step clipped. Without
/// the first, subject 1 relaxed stalled beside k_c7 = 0 in 7 of 20 seeds
/// (the global stage's earlier budget of 60 generations); with it but
/// steps merely clipped back, the search crept along the valley until the
/// iteration limit (subject 4 relaxed: 7 of 20 seeds then; seed 2 here
/// stopped at cost 3.4e-4, checked with the clipping restored).
#[test]
fn the_local_stage_moves_along_a_bound() {
    use headneck::fit::DifferentialEvolution;
    for (id, seeds) in [(1, [1, 3, 5]), (4, [2, 12, 13])] {
        let truth = Subject::get(id).unwrap().relaxed;
        let p = lab_fit_problem(&truth);
        for seed in seeds {
            let options = FitOptions {
                seed,
                local_starts: 0,
                ..FitOptions::default()
            };
            let mut de = DifferentialEvolution::new(&p, options);
            while de.generation() < options.generations && !de.converged() {
                de.next_generation(&p);
            }
            let (start, cost) = de.best(&p);
            assert!(
                start[..2].contains(&0.0) && cost > 1.0,
                "subject {id} relaxed, seed {seed}: the global stage ends at {start:?}, cost {cost:e}"
            );
            let r = fit(&p, options, &mut |_| true).unwrap();
            assert_eq!(r.local_starts, 1);
            assert!(
                r.cost < 1e-12,
                "subject {id} relaxed, seed {seed}: cost {:e}",
                r.cost
            );
        }
    }
}

/// Survey, not a check: how often a fit stops in another minimum than the
/// truth's, on noise-free data of every subject, tensed and relaxed, over
/// seeds 1–20: at the default options (population 32, 30 generations, 8
/// further local starts), and without the further starts. `cargo test
/// --release --test fit_recovery -- --ignored --nocapture local_minima`.
#[test]
#[ignore = "a survey of 400 fits (several minutes in release)"]
fn local_minima_over_seeds() {
    for local_starts in [8, 0] {
        let (mut total, mut reporting, mut searched) = (0, 0, 0);
        for id in 1..=5 {
            let s = Subject::get(id).unwrap();
            for (name, truth) in [("tensed", s.tensed), ("relaxed", s.relaxed)] {
                let p = lab_fit_problem(&truth);
                let mut stuck = 0;
                for seed in 1..=20 {
                    let options = FitOptions {
                        seed,
                        local_starts,
                        ..FitOptions::default()
                    };
                    let r = fit(&p, options, &mut |_| true).unwrap();
                    searched += r.evaluations - r.interval_evaluations;
                    reporting += usize::from(!r.other_minima.is_empty());
                    if r.cost > 1e-6 {
                        stuck += 1;
                        eprintln!(
                            "  {local_starts} further starts, subject {id} {name}, seed {seed}: cost {:.3e}, VAF {:.3} %, {:?}",
                            r.cost, r.mean_vaf, r.joints
                        );
                    }
                }
                total += stuck;
                eprintln!(
                    "{local_starts} further starts, subject {id} {name}: {stuck} of 20 seeds elsewhere"
                );
            }
        }
        eprintln!(
            "{local_starts} further starts: {total} of 200 fits elsewhere; {reporting} report other minima; {} search evaluations per fit",
            searched / 200
        );
    }
}

/// A profile interval is searched outwards from the optimum and can miss
/// a second dip of the profile: another minimum that fits the data about
/// as well (cost within the intervals' rise of the optimum's) lies in the
/// 95 % region of every parameter, and so does some of its neighbourhood.
/// Subject 3 relaxed at 20 dB, noise realisation 1034: one of the further
/// local starts reaches such a minimum (cost 0.17 (rad/s)² above the
/// optimum's, the rise 3.15) at k_c7 6.93, outside the profile interval
/// [0.72, 3.01] (a listed minimum is outside in some parameter, by
/// definition). Every interval must hold that minimum's value strictly
/// inside (its own region's ends searched beyond it, not the hull of its
/// point, which a review showed can still exclude the truth), and say it
/// was widened where it was, and reach beyond it by a tenth of its
/// distance from the optimum (the region beyond is held, not only the
/// point); and the same fit over HTTP must report the same minimum, rise
/// and intervals, bit for bit. Found by fitting all ten Table II sets at
/// 20 dB (realisations 1017, 1034, 1051) and 40 dB (100, 200): the only
/// such case among those 50 fits (a throw-away probe, not committed).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn intervals_hold_other_minima_that_fit_about_as_well() {
    let truth = Subject::get(3).unwrap().relaxed;
    let p = noisier(&truth, Level::OfRms, 0.1, 1034);
    let r = fit_seed_42(&p);
    let rise = r.interval_rise.unwrap();
    let close: Vec<_> = r
        .other_minima
        .iter()
        .filter(|m| m.cost - r.cost <= rise)
        .collect();
    assert!(!close.is_empty(), "{:?} (rise {rise})", r.other_minima);
    assert!(r.parameters[0].widened, "{:?}", r.parameters[0]);
    for m in &close {
        let v = [m.joints.k_c7, m.joints.k_oc, m.joints.b_c7, m.joints.b_oc];
        for (k, prm) in r.parameters.iter().enumerate() {
            let bounded = |x: f64| x == p.lower[k] || x == p.upper[k];
            // How far the interval reaches beyond the other minimum, on
            // its side of the optimum, as a fraction of its distance
            // from the optimum.
            let (beyond, far) = if v[k] >= prm.value {
                (prm.interval[1] - v[k], prm.interval[1])
            } else {
                (v[k] - prm.interval[0], prm.interval[0])
            };
            let gap = (v[k] - prm.value).abs();
            eprintln!(
                "parameter {k}: {:?} (widened {}), the optimum's {}, the other minimum's {}: reaches {beyond:.3} beyond it ({:.3} of its distance {gap:.3})",
                prm.interval,
                prm.widened,
                prm.value,
                v[k],
                beyond / gap
            );
            assert!(
                (prm.interval[0] < v[k] || bounded(prm.interval[0]))
                    && (v[k] < prm.interval[1] || bounded(prm.interval[1])),
                "parameter {k}: interval {:?} does not hold {} of a minimum {} above the optimum (rise {rise}) strictly inside",
                prm.interval,
                v[k],
                m.cost - r.cost
            );
            // The region beyond it is held, not only its point (which
            // the hull of the point alone, reaching 0 beyond it, would
            // be): measured 0.25 of the distance for k_c7 (to 8.31), 2.1
            // and 38 for the dampers, whose other minimum is near the
            // optimum; k_oc's is on its bound.
            assert!(
                bounded(far) || beyond >= 0.1 * gap,
                "parameter {k}: interval {:?} reaches only {beyond} beyond {} (its distance from the optimum {gap})",
                prm.interval,
                v[k]
            );
        }
    }
    // The same fit over HTTP says so: the same minimum listed, the rise,
    // the widened intervals, bit for bit.
    let trials: Vec<_> = p
        .trials
        .iter()
        .zip([(150.0, 0.060), (175.0, 0.070), (200.0, 0.080)])
        .map(|(tr, (peak, duration))| {
            serde_json::json!({
                "force": {"type": "half_sine", "peak": peak, "duration": duration},
                "measured": {"t": tr.t, "angular_velocity": tr.omega}})
        })
        .collect();
    assert_eq!(trials.len(), 3);
    let app = common::app();
    let job = common::post(
        &app,
        "/v1/fits",
        &serde_json::json!({"trials": trials, "seed": 42}),
    )
    .await;
    assert_eq!(job.status, 202, "{}", job.text());
    let id = job.json()["id"].as_str().unwrap().to_string();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
    let done = loop {
        let j = common::get(&app, &format!("/v1/jobs/{id}")).await.json();
        if j["status"] == "succeeded" || j["status"] == "failed" {
            break j;
        }
        assert!(std::time::Instant::now() < deadline, "{j}");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    };
    let res = &done["result"];
    assert_eq!(done["status"], "succeeded", "{done}");
    let joints = |j: &headneck::model::JointParams| serde_json::json!({"k_c7": j.k_c7, "k_oc": j.k_oc, "b_c7": j.b_c7, "b_oc": j.b_oc});
    assert_eq!(res["joints"], joints(&r.joints), "{res}");
    assert_eq!(res["cost"], r.cost, "{res}");
    assert_eq!(res["vaf"], serde_json::json!(r.vaf), "{res}");
    assert_eq!(res["evaluations"], r.evaluations, "{res}");
    assert_eq!(res["interval_evaluations"], r.interval_evaluations, "{res}");
    assert_eq!(res["generations"], r.generations, "{res}");
    assert_eq!(res["local_starts"], r.local_starts, "{res}");
    assert_eq!(res["interval_cost_rise"], rise, "{res}");
    assert_eq!(res["intervals"], "profile", "{res}");
    let listed = res["other_minima"].as_array().unwrap();
    assert_eq!(listed.len(), r.other_minima.len(), "{res}");
    for (out, m) in listed.iter().zip(&r.other_minima) {
        assert_eq!(out["cost"], m.cost, "{res}");
        assert_eq!(out["joints"], joints(&m.joints), "{res}");
    }
    let parameters = res["parameters"].as_array().unwrap();
    assert_eq!(parameters.len(), r.parameters.len(), "{res}");
    assert!(!parameters.is_empty(), "{res}");
    for (out, prm) in parameters.iter().zip(&r.parameters) {
        assert_eq!(out["value"], prm.value, "{res}");
        assert_eq!(out["interval"][0], prm.interval[0], "{res}");
        assert_eq!(out["interval"][1], prm.interval[1], "{res}");
        assert_eq!(out["widened"], prm.widened, "{res}");
        assert_eq!(out["determined"], prm.determined, "{res}");
    }
}
