//! Deterministic synthetic data shared by the tests and the benchmarks, so
//! each draws its noise and builds the laboratory protocol the same way.
//! Not part of the library's API (hidden from its documentation).

use crate::{
    fit::{DEFAULT_BOUNDS, FitProblem, Trial},
    model::{Anatomy, Configuration, Direction, HeadPoint, JointParams, Subject},
    sim::{ForceProfile, ImpactSpec, Preload, Setup, Tolerances},
};

/// Marsaglia's xorshift64 generator: reproducible, no dependency, good
/// enough for test noise (not for anything cryptographic or statistical
/// beyond that).
#[derive(Debug, Clone)]
pub struct Xorshift(u64);

impl Xorshift {
    /// A generator for `seed` (any value: it is scrambled, and made odd so
    /// the state is never zero).
    pub fn new(seed: u64) -> Xorshift {
        Xorshift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next uniform draw in the open interval `(0, 1)` (53 bits).
    pub fn uniform(&mut self) -> f64 {
        let s = &mut self.0;
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        ((*s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// The next standard normal draw (Box–Muller, cosine branch).
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// The laboratory impact of the README and the impact benchmark (paper
/// §II.B): subject 2 tensed, upright, springs resting there, gravity with
/// preload, a 180 N half-sine over 70 ms from `t = 0` at the head CoM
/// pushing backward, 0.3 s sampled at `sample_rate`, default tolerances.
pub fn lab_impact(sample_rate: f64) -> ImpactSpec {
    ImpactSpec::new(
        Setup::at_rest(
            Anatomy::human(),
            Subject::get(2).expect("subject 2 exists").tensed,
            Configuration::default(),
            HeadPoint::COM,
        ),
        ForceProfile::half_sine(180.0, 0.07, 0.0, Direction::BACKWARD).expect("the pulse is valid"),
        0.3,
        sample_rate,
    )
}

/// The loosest rtol (atol = rtol / 100) in a half-decade scan from 1e-3 at
/// which [`lab_impact`]'s head angular velocity is within 1e-6 of its peak
/// of the independent reference (the protocol `tools/peer/impact_peers.py`
/// applies to SciPy), checked by `tests/oracle_impacts.rs`: the benchmark's
/// setting for timing at the peers' accuracy.
pub const LAB_RTOL_AT_1E6: f64 = 1e-7;

/// The laboratory protocol of paper §II.B–C as the fit tests and
/// benchmarks use it: three horizontal half-sines at the head CoM of an
/// upright subject (150 N over 60 ms, 175 N over 70 ms, 200 N over
/// 80 ms), 0.5 s records at 2 kHz, gravity with preload, default bounds
/// and tolerances; the measured angular velocity is `truth`'s simulated
/// one, noise-free.
pub fn lab_fit_problem(truth: &JointParams) -> FitProblem {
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
    for (peak, dur) in [(150.0, 0.060), (175.0, 0.070), (200.0, 0.080)] {
        let force = ForceProfile::half_sine(peak, dur, 0.0, Direction::BACKWARD)
            .expect("the protocol's pulses are valid");
        p.trials.push(Trial {
            force,
            t: t.clone(),
            omega: vec![0.0; t.len()],
        });
    }
    let truth = [truth.k_c7, truth.k_oc, truth.b_c7, truth.b_oc];
    for k in 0..p.trials.len() {
        p.trials[k].omega = p
            .simulate_trial(k, &truth)
            .expect("the protocol simulates for Table II's subjects");
    }
    p
}

/// `threads` submissions at once (released together by a barrier) to
/// `stores` in turn, each asking for room within `max_queued`: how many
/// were created, and every refusal's count (each must say `max_queued`).
pub fn submit_at_once(
    stores: &[std::sync::Arc<dyn crate::jobs::JobStore>],
    threads: usize,
    max_queued: usize,
) -> (usize, Vec<usize>) {
    use crate::jobs::SubmitError;
    let start = std::sync::Arc::new(std::sync::Barrier::new(threads));
    let handles: Vec<_> = (0..threads)
        .map(|i| {
            let (store, start) = (stores[i % stores.len()].clone(), start.clone());
            std::thread::spawn(move || {
                start.wait();
                store.create_within("fit", &format!("{{\"i\":{i}}}"), max_queued)
            })
        })
        .collect();
    let (mut created, mut full) = (0, Vec::new());
    for h in handles {
        match h.join().expect("a submitting thread panicked") {
            Ok(_) => created += 1,
            Err(SubmitError::Full(n)) => full.push(n),
            Err(SubmitError::Store(e)) => panic!("the store failed: {e}"),
        }
    }
    (created, full)
}
