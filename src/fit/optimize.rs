//! Differential evolution (global) then Levenberg–Marquardt (local) on the
//! fitting objective, and the uncertainty by profiling the cost about the
//! optimum.

use nalgebra::{DMatrix, DVector, Matrix4};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use rayon::prelude::*;

use super::{FitProblem, joints_of};
use crate::model::JointParams;

/// Settings of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Seed of the global stage: the same problem and seed give the same
    /// answer.
    pub seed: u64,
    /// Candidates per generation (default 32, 8 per parameter).
    pub population: usize,
    /// Most generations of the global stage (default 30).
    pub generations: usize,
    /// Most Levenberg–Marquardt iterations (default 40).
    pub local_iterations: usize,
    /// Further starts of the local stage (default 8, what
    /// [`FitOptions::default_local_starts`] gives for the default budget):
    /// the best candidates of the global stage's initial population, each
    /// refined as the global stage's best is; the lowest cost found wins.
    pub local_starts: usize,
}

/// Objective evaluations the global stage may spend per further local
/// start by default: a start costs about 130 (the survey
/// `local_minima_over_seeds` in `tests/fit_recovery.rs`: 8 starts added
/// 1 064 search evaluations per fit), so the starts cost about what the
/// global stage does.
pub const EVALUATIONS_PER_LOCAL_START: usize = 120;

impl FitOptions {
    /// The default number of further local starts for a global stage of
    /// `population` candidates over at most `generations`: one per
    /// [`EVALUATIONS_PER_LOCAL_START`] evaluations that stage may spend
    /// (`population × (generations + 1)`), at most 8. The default budget
    /// (32 × 31 = 992) gets 8; a small one, say population 16 over 12
    /// generations (208), gets 1, so the starts do not make a fit chosen
    /// to be cheap cost several times its global stage.
    pub fn default_local_starts(population: usize, generations: usize) -> usize {
        (population.saturating_mul(generations.saturating_add(1)) / EVALUATIONS_PER_LOCAL_START)
            .min(8)
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        let (population, generations) = (32, 30);
        FitOptions {
            seed: 1,
            population,
            generations,
            local_iterations: 40,
            local_starts: FitOptions::default_local_starts(population, generations),
        }
    }
}

/// One fitted parameter with its approximate 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Best value.
    pub value: f64,
    /// 95 % interval `[lo, hi]`, clipped to the bounds, widened to hold
    /// the region of any other minimum found within its cost rise.
    pub interval: [f64; 2],
    /// Whether the data determine it: the interval is narrower than the
    /// value's magnitude (±50 % when symmetric; a relaxed subject's
    /// near-zero stiffness is not, nor is any value at 0).
    pub determined: bool,
    /// Whether the interval was widened beyond the profile's ends: to hold
    /// a point a local start reached within the cost rise (which need not
    /// be a listed minimum) or, with profiled intervals, the region about
    /// a listed minimum within it ([`FitResult::other_minima`]).
    pub widened: bool,
}

impl Parameter {
    /// `value` with its `interval`, determined when the interval is
    /// narrower than the value's magnitude.
    fn new(value: f64, interval: [f64; 2], widened: bool) -> Self {
        Parameter {
            value,
            interval,
            determined: interval[1] - interval[0] < value.abs(),
            widened,
        }
    }
}

/// Result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    /// Best joint parameters.
    pub joints: JointParams,
    /// Per parameter `[k_c7, k_oc, b_c7, b_oc]`: value, interval, flag.
    pub parameters: [Parameter; 4],
    /// VAF of each trial, %.
    pub vaf: Vec<f64>,
    /// Mean VAF, %.
    pub mean_vaf: f64,
    /// Final cost `Σ (ω_sim − ω_exp)²`, (rad/s)².
    pub cost: f64,
    /// Objective evaluations (each simulates every trial), the intervals'
    /// included.
    pub evaluations: usize,
    /// Of `evaluations`, those spent on the intervals (the Jacobian, the
    /// finer re-simulation, the profiles, the searches about other
    /// minima).
    pub interval_evaluations: usize,
    /// How the intervals were found.
    pub basis: IntervalBasis,
    /// RMS over every sample of the integrator's error in `ω` at the
    /// optimum (the change when re-simulated at 1/100 of the tolerances),
    /// rad/s; `None` if that re-simulation failed.
    pub integration_error: Option<f64>,
    /// Generations of the global stage run.
    pub generations: usize,
    /// The cost rise above [`FitResult::cost`] that bounds a profiled
    /// interval, (rad/s)²: `χ²₁(0.95)·σ²·N/N_eff` (with
    /// [`IntervalBasis::IntegrationError`] the same figure, though the
    /// intervals are then the Gauss–Newton ones at the floor); `None`
    /// with [`IntervalBasis::Bounds`].
    pub interval_rise: Option<f64>,
    /// Starts of the local stage run: the global stage's best and the
    /// further ones ([`FitOptions::local_starts`]).
    pub local_starts: usize,
    /// Other minima those starts reached, lowest cost first: where
    /// Levenberg–Marquardt converged, not at a corner of the box, outside
    /// the optimum's intervals and distinct from it and from each other
    /// (by more than 0.1 % plus 1e-8 of the bounds' span in some
    /// parameter). One whose cost is within [`FitResult::interval_rise`]
    /// of [`FitResult::cost`] fits the data about as well, and the
    /// intervals are widened to hold it, and with profiled intervals its
    /// region ([`Parameter::widened`]). Always empty with
    /// [`IntervalBasis::Bounds`].
    pub other_minima: Vec<OtherMinimum>,
}

/// A local minimum other than the fit's optimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OtherMinimum {
    /// Its joint parameters.
    pub joints: JointParams,
    /// Its cost, (rad/s)².
    pub cost: f64,
}

/// Why a fit ended without a result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitStop {
    /// `progress` said stop.
    #[error("cancelled")]
    Cancelled,
    /// Every candidate's simulation failed (the integrator's step limit,
    /// say): the message names a trial that fails and why.
    #[error("no candidate could be simulated: {0}")]
    Unsimulable(String),
}

/// Parameters live in the unit cube; `p = lo + (hi − lo)·x²` spends the
/// search where physiological values are (stiffness tens of N·m/rad in a
/// [0, 1000] range).
fn to_params(problem: &FitProblem, x: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| problem.lower[i] + (problem.upper[i] - problem.lower[i]) * x[i] * x[i])
}

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The global stage: DE/rand/1/bin, steppable.
#[derive(Debug, Clone)]
pub struct DifferentialEvolution {
    pop: Vec<[f64; 4]>,
    cost: Vec<f64>,
    rng: ChaCha8Rng,
    generation: usize,
    evaluations: usize,
    options: FitOptions,
}

/// The cost of the unit-cube candidate `x`, or infinity without
/// evaluating it once `stop()` holds.
fn cost_unless(problem: &FitProblem, x: &[f64; 4], stop: &(dyn Fn() -> bool + Sync)) -> f64 {
    if stop() {
        f64::INFINITY
    } else {
        problem.cost(&to_params(problem, x))
    }
}

impl DifferentialEvolution {
    /// Seeded initial population, evaluated in parallel.
    pub fn new(problem: &FitProblem, options: FitOptions) -> DifferentialEvolution {
        Self::new_stoppable(problem, options, &|| false)
    }

    /// [`Self::new`], each evaluation skipped (its cost infinite) once
    /// `stop()` holds: the population is then meaningless, for a fit that
    /// is being abandoned (a cancelled job: it need not finish a
    /// population whose evaluation may take minutes).
    pub fn new_stoppable(
        problem: &FitProblem,
        options: FitOptions,
        stop: &(dyn Fn() -> bool + Sync),
    ) -> DifferentialEvolution {
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let n = options.population.max(8);
        let pop: Vec<[f64; 4]> = (0..n)
            .map(|_| std::array::from_fn(|_| unit(&mut rng)))
            .collect();
        let cost = pop
            .par_iter()
            .map(|x| cost_unless(problem, x, stop))
            .collect();
        DifferentialEvolution {
            pop,
            cost,
            rng,
            generation: 0,
            evaluations: n,
            options: FitOptions {
                population: n,
                ..options
            },
        }
    }

    /// One generation: trial vectors drawn sequentially, evaluated in
    /// parallel, kept where they improve.
    pub fn next_generation(&mut self, problem: &FitProblem) {
        self.next_generation_stoppable(problem, &|| false)
    }

    /// [`Self::next_generation`], each evaluation skipped once `stop()`
    /// holds (the population is then meaningless: see
    /// [`Self::new_stoppable`]).
    pub fn next_generation_stoppable(
        &mut self,
        problem: &FitProblem,
        stop: &(dyn Fn() -> bool + Sync),
    ) {
        let n = self.pop.len();
        let (f, cr) = (0.7, 0.9);
        let trials: Vec<[f64; 4]> = (0..n)
            .map(|i| {
                let pick = |rng: &mut ChaCha8Rng, not: &[usize]| loop {
                    let k = (rng.next_u64() % n as u64) as usize;
                    if !not.contains(&k) {
                        return k;
                    }
                };
                let a = pick(&mut self.rng, &[i]);
                let b = pick(&mut self.rng, &[i, a]);
                let c = pick(&mut self.rng, &[i, a, b]);
                let forced = (self.rng.next_u64() % 4) as usize;
                std::array::from_fn(|d| {
                    let r = unit(&mut self.rng);
                    if d == forced || r < cr {
                        (self.pop[a][d] + f * (self.pop[b][d] - self.pop[c][d])).clamp(0.0, 1.0)
                    } else {
                        self.pop[i][d]
                    }
                })
            })
            .collect();
        let costs: Vec<f64> = trials
            .par_iter()
            .map(|x| cost_unless(problem, x, stop))
            .collect();
        for i in 0..n {
            if costs[i] <= self.cost[i] {
                self.pop[i] = trials[i];
                self.cost[i] = costs[i];
            }
        }
        self.evaluations += n;
        self.generation += 1;
    }

    /// Best candidate so far (first on ties) and its cost.
    pub fn best(&self, problem: &FitProblem) -> ([f64; 4], f64) {
        let k = (0..self.pop.len()).fold(0, |b, i| if self.cost[i] < self.cost[b] { i } else { b });
        (to_params(problem, &self.pop[k]), self.cost[k])
    }

    /// Whether the population has collapsed (relative cost spread < 1e-6).
    pub fn converged(&self) -> bool {
        let (lo, hi) = self
            .cost
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &c| {
                (a.min(c), b.max(c))
            });
        hi.is_finite() && hi - lo <= 1e-6 * lo.abs().max(1e-300)
    }

    /// Fraction of the generation budget used, 0–1.
    pub fn progress(&self) -> f64 {
        (self.generation as f64 / self.options.generations.max(1) as f64).min(1.0)
    }

    /// Generations run.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// Objective evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }
}

/// Forward-difference Jacobian of the residuals in the parameters `free`
/// (N × `free.len()`), columns in parallel; steps inward at an upper
/// bound.
fn jacobian(
    problem: &FitProblem,
    p: &[f64; 4],
    r0: &[f64],
    free: &[usize],
) -> Option<DMatrix<f64>> {
    let cols: Vec<Option<Vec<f64>>> = free
        .par_iter()
        .map(|&k| {
            let scale = (problem.upper[k] - problem.lower[k]).max(1e-12);
            let mut h = 1e-6 * p[k].abs().max(1e-3 * scale);
            if p[k] + h > problem.upper[k] {
                h = -h;
            }
            let mut q = *p;
            q[k] += h;
            let r = problem.residuals(&q)?;
            Some(r.iter().zip(r0).map(|(a, b)| (a - b) / h).collect())
        })
        .collect();
    let n = r0.len();
    let mut j = DMatrix::zeros(n, free.len());
    for (c, col) in cols.into_iter().enumerate() {
        j.set_column(c, &DVector::from_vec(col?));
    }
    Some(j)
}

/// Every parameter free.
const ALL: [usize; 4] = [0, 1, 2, 3];

/// Where Levenberg–Marquardt stopped.
struct Refined {
    /// The point.
    p: [f64; 4],
    /// Its cost `Σr²` (infinite if its simulation failed).
    cost: f64,
    /// Its residuals (`None` if its simulation failed).
    residuals: Option<Vec<f64>>,
    /// Whether it stopped at a minimum (the last step gained under
    /// `gain`, or ten ever more damped ones did not lower the cost, or
    /// every parameter is held at a bound the gradient pushes it out of),
    /// not at the iteration limit or where the trial points failed to
    /// simulate.
    converged: bool,
}

/// Levenberg–Marquardt within the bounds (each step the model's minimiser
/// in the box, a parameter at a bound held while the gradient pushes it
/// out) over the parameters
/// `free`, the others held; stops when an accepted step gains
/// less than `gain` of the cost. Returns where it stopped, or `None` when
/// `go_on` says stop.
fn refine(
    problem: &FitProblem,
    mut p: [f64; 4],
    free: &[usize],
    iterations: usize,
    gain: f64,
    evaluations: &mut usize,
    go_on: &mut dyn FnMut() -> bool,
) -> Option<Refined> {
    // Counted whether or not it simulates, as every trial point of the
    // steps is (a failed Jacobian, whose columns run in parallel, is not
    // counted). It fails only for profile and region points: the local
    // stage's starts simulated.
    *evaluations += 1;
    let Some(mut r) = problem.residuals(&p) else {
        return Some(Refined {
            p,
            cost: f64::INFINITY,
            residuals: None,
            converged: false,
        });
    };
    let mut cost: f64 = r.iter().map(|x| x * x).sum();
    let mut lambda = 1e-3;
    let m = free.len();
    let mut converged = false;
    for _ in 0..iterations {
        if !go_on() {
            return None;
        }
        let Some(j) = jacobian(problem, &p, &r, free) else {
            break;
        };
        *evaluations += m;
        // The active set: a parameter at a bound that the gradient pushes
        // out of the box is held for this step (a step clipped back to
        // the bound in one coordinate is not the model's best in the
        // others, and stalled the search along a valley that runs beside
        // a bound: a relaxed neck's k_c7 at 0).
        let gradient = j.transpose() * DVector::from_column_slice(&r);
        let moving: Vec<usize> = (0..m)
            .filter(|&c| {
                let k = free[c];
                !(p[k] <= problem.lower[k] && gradient[c] > 0.0
                    || p[k] >= problem.upper[k] && gradient[c] < 0.0)
            })
            .collect();
        if moving.is_empty() {
            converged = true;
            break;
        }
        let j = j.select_columns(&moving);
        let jtj = j.transpose() * &j;
        let jtr = gradient.select_rows(&moving);
        let mut improved = false;
        // Whether any trial point simulated: ten that all failed say
        // nothing of a minimum.
        let mut simulated = false;
        let ks: Vec<usize> = moving.iter().map(|&c| free[c]).collect();
        for _ in 0..10 {
            let Some(q) = bounded_step(problem, &p, &ks, &jtj, &jtr, lambda) else {
                lambda *= 10.0;
                continue;
            };
            *evaluations += 1;
            if let Some(rq) = problem.residuals(&q) {
                simulated = true;
                let cq: f64 = rq.iter().map(|x| x * x).sum();
                if cq < cost {
                    let gained = (cost - cq) / cost.max(1e-300);
                    p = q;
                    r = rq;
                    cost = cq;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = gained > gain;
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            // At a minimum: the step accepted gained under `gain`, or
            // none of ten, each 10× more damped, lowered the cost.
            converged = simulated;
            break;
        }
    }
    Some(Refined {
        p,
        cost,
        residuals: Some(r),
        converged,
    })
}

/// The damped Gauss–Newton step over the parameters `ks` (`jtj`, `jtr` in
/// their order), kept in the box: the minimiser of the step's quadratic
/// model `gᵀδ + ½δᵀAδ`, `A = JᵀJ + λ·diag JᵀJ`, `g = Jᵀr`, over the
/// points `p + δ` inside the bounds. Where the unconstrained step
/// `Aδ = −g` stays inside it is that step; otherwise the model, convex,
/// has its minimiser in one face of the box (some parameters on a bound,
/// the others free), and every other face is tried: at most 3⁴ − 1 = 80
/// (64 with a solve of at most 3 unknowns), tens of µs, less than one
/// simulation. Parameters the active set of `refine` holds are not among
/// `ks`. (A step merely
/// clipped at the bound is not the model's best in the other coordinates:
/// along a valley beside a bound the clipped steps failed, λ grew, and
/// the search crept.) `None` when `A` is not positive definite.
fn bounded_step(
    problem: &FitProblem,
    p: &[f64; 4],
    ks: &[usize],
    jtj: &DMatrix<f64>,
    jtr: &DVector<f64>,
    lambda: f64,
) -> Option<[f64; 4]> {
    let m = ks.len();
    let mut a = jtj.clone();
    for d in 0..m {
        a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
    }
    let (lo, hi): (Vec<f64>, Vec<f64>) = ks
        .iter()
        .map(|&k| (problem.lower[k] - p[k], problem.upper[k] - p[k]))
        .unzip();
    // `state[c]`: 0 free, 1 on the lower bound, 2 on the upper. A
    // parameter on a bound is put exactly there (`p + (bound − p)` may
    // miss it by an ulp, and the active set compares exactly).
    let apply = |delta: &[f64], state: &[usize]| -> [f64; 4] {
        let mut q = *p;
        for (c, &k) in ks.iter().enumerate() {
            q[k] = match state[c] {
                1 => problem.lower[k],
                2 => problem.upper[k],
                _ => (p[k] + delta[c]).clamp(problem.lower[k], problem.upper[k]),
            };
        }
        q
    };
    let free = a.clone().cholesky()?.solve(&(-jtr));
    if (0..m).all(|c| lo[c] <= free[c] && free[c] <= hi[c]) {
        return Some(apply(free.as_slice(), &[0; 4][..m]));
    }
    let model = |d: &[f64]| -> f64 {
        (0..m)
            .map(|c| d[c] * (jtr[c] + 0.5 * (0..m).map(|f| a[(c, f)] * d[f]).sum::<f64>()))
            .sum()
    };
    let mut best: Option<(f64, Vec<f64>, Vec<usize>)> = None;
    // Each parameter free (0), on its lower bound (1) or its upper (2);
    // face 0, all free, is the step above.
    for face in 1..3usize.pow(m as u32) {
        let state: Vec<usize> = (0..m).map(|c| face / 3usize.pow(c as u32) % 3).collect();
        let mut delta: Vec<f64> = (0..m)
            .map(|c| match state[c] {
                1 => lo[c],
                2 => hi[c],
                _ => 0.0,
            })
            .collect();
        let open: Vec<usize> = (0..m).filter(|&c| state[c] == 0).collect();
        if !open.is_empty() {
            // The free parameters' best with the others held: principal
            // submatrices of a positive definite `A` are.
            let sub = a.select_rows(&open).select_columns(&open);
            let rhs = DVector::from_iterator(
                open.len(),
                open.iter().map(|&c| {
                    -jtr[c]
                        - (0..m)
                            .filter(|&f| state[f] != 0)
                            .map(|f| a[(c, f)] * delta[f])
                            .sum::<f64>()
                }),
            );
            let Some(step) = sub.cholesky().map(|ch| ch.solve(&rhs)) else {
                continue;
            };
            if !open
                .iter()
                .enumerate()
                .all(|(d, &c)| lo[c] <= step[d] && step[d] <= hi[c])
            {
                continue;
            }
            for (d, &c) in open.iter().enumerate() {
                delta[c] = step[d];
            }
        }
        let value = model(&delta);
        if value.is_finite() && best.as_ref().is_none_or(|(v, ..)| value < *v) {
            best = Some((value, delta, state));
        }
    }
    best.map(|(_, delta, state)| apply(&delta, &state))
}

/// `χ²₁` at 0.95: the rise of `Σr²/σ²` that bounds a 95 % profile
/// interval of one parameter (1.96²).
const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// How a fit's intervals were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntervalBasis {
    /// By profiling the cost.
    Profile,
    /// The Gauss–Newton intervals widened to the integration error's
    /// floor: their half-width is under 10× that floor, where the cost
    /// differences a profile follows are within the integrator's reach.
    IntegrationError,
    /// None could be found (at most 4 samples that the parameters move,
    /// for 4 parameters): every interval is the bounds.
    Bounds,
}

/// The intervals, and how they were found.
struct Intervals {
    parameters: [Parameter; 4],
    basis: IntervalBasis,
    /// RMS of the integrator's error at the optimum, rad/s.
    integration_error: Option<f64>,
    /// The cost rise that bounds an interval, (rad/s)² (`None` with the
    /// bounds).
    rise: Option<f64>,
}

/// How much finer the tolerances of the re-simulation that measures the
/// integrator's error are.
const FINER: f64 = 100.0;

/// The Gauss–Newton half-width under which, in units of the integration
/// error's floor, the intervals are not profiled.
const FLOOR_RATIO: f64 = 10.0;

/// Approximate 95 % intervals by profiling the cost: for each parameter
/// `k` and side, the value `v` at which the cost minimised over the other
/// three parameters (with `k` held at `v`) has risen by
/// `χ²₁(0.95)·σ²·N/N_eff` above the optimum's. `σ² = Σr²/(N − 4)` is the
/// residual variance and `N/N_eff` the variance inflation of residuals
/// that are not white (band-limited sensor noise, model error): an AR(1)
/// effective sample size `N_eff = N (1 − ρ)/(1 + ρ)`, `ρ` the residuals'
/// lag-1 autocorrelation.
///
/// A profile follows the valley in which the parameters trade off (a
/// relaxed neck's stiffnesses lie on a curved one), where the Gauss–Newton
/// interval `±1.96 √(σ² N/N_eff (JᵀJ)⁻¹ₖₖ)` is too narrow; that interval
/// is only the search's first guess. An interval reaching a bound is
/// clipped there. `progress(fraction)` runs at every Levenberg–Marquardt
/// iteration of the profiles, its fraction from 0.92 to 0.955 over the
/// eight ends; `None` when it says stop.
///
/// The model is itself computed with an error: the integrator's, `e`,
/// measured at the optimum as the residuals' change when the trials are
/// re-simulated at 1/100 of the tolerances. No interval is narrower than
/// the largest shift of the optimum an error of that size could cause,
/// `‖e‖·√((JᵀJ)⁻¹ₖₖ)` (the linearised least-squares shift
/// `(JᵀJ)⁻¹Jᵀe`, bounded by Cauchy–Schwarz: a worst case over every error
/// of `e`'s size). Where the Gauss–Newton half-width is under 10× that
/// floor, the cost differences a profile would follow are within the
/// integrator's reach: the intervals are then the Gauss–Newton ones,
/// widened to the floor, and no profile is searched. The ratio of the two
/// is `1.96 σ √(N/N_eff) / ‖e‖` for every parameter alike, so this takes
/// residuals whose RMS is under about `5 √N_eff` times the integrator
/// error's RMS (noise-free synthetic data, whose residuals are
/// integrator noise; at most 280× for 3 000 white samples). Without an
/// invertible `JᵀJ` or the finer re-simulation there is no floor, and the
/// profiles are searched. At most 4 samples that the parameters move
/// (the start at rest is not one): the bounds
/// ([`IntervalBasis::Bounds`]), the data fitted exactly whatever the
/// noise.
fn intervals(
    problem: &FitProblem,
    optimum: &Refined,
    evaluations: &mut usize,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Option<Intervals> {
    let (p, cost) = (&optimum.p, optimum.cost);
    // Not `Parameter::new`: bounds narrower than a value would pass its
    // rule, and the bounds are no finding of the data.
    let undetermined = Intervals {
        parameters: std::array::from_fn(|k| Parameter {
            value: p[k],
            interval: [problem.lower[k], problem.upper[k]],
            determined: false,
            widened: false,
        }),
        basis: IntervalBasis::Bounds,
        integration_error: None,
        rise: None,
    };
    let Some(r) = &optimum.residuals else {
        return Some(undetermined);
    };
    let n = r.len() as f64;
    let ss: f64 = r.iter().map(|x| x * x).sum();
    if !(cost.is_finite() && n > 4.0) {
        return Some(undetermined);
    }
    let jac = jacobian(problem, p, r, &ALL);
    if jac.is_some() {
        *evaluations += 4;
    }
    // The samples the parameters move (not the start at rest, where ω is
    // 0 whatever they are): with at most 4 of them the 4 parameters can
    // pass through the data exactly, and a zero cost says nothing of the
    // noise.
    let informative = jac.as_ref().map_or(r.len(), |j| {
        j.row_iter()
            .filter(|row| row.iter().any(|&x| x != 0.0))
            .count()
    });
    if informative <= 4 {
        return Some(undetermined);
    }
    let rho = if ss > 0.0 {
        (r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ss).clamp(0.0, 0.999)
    } else {
        0.0
    };
    let inflation = (1.0 + rho) / (1.0 - rho);
    let s2 = ss / (n - 4.0);
    let rise = CHI2_1_95 * s2 * inflation;
    // `(JᵀJ)⁻¹ₖₖ`: with the rise, the Gauss–Newton half-widths (the
    // profile search's first steps).
    let inverse: Option<[f64; 4]> = jac.and_then(|j| {
        Matrix4::from_iterator((j.transpose() * &j).iter().copied())
            .try_inverse()
            .map(|inv| std::array::from_fn(|k| inv[(k, k)]))
            // An inverse too ill-conditioned to be positive on its
            // diagonal is no inverse.
            .filter(|d: &[f64; 4]| d.iter().all(|&x| x.is_finite() && x > 0.0))
    });
    // `‖e‖²`, the integrator's error at the optimum.
    let finer = crate::sim::Tolerances {
        rtol: problem.tolerances.rtol / FINER,
        atol: problem.tolerances.atol / FINER,
        max_steps: problem.tolerances.max_steps.saturating_mul(2),
    };
    *evaluations += 1;
    let error2 = problem.residuals_at(p, finer).map(|fine| {
        r.iter()
            .zip(&fine)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
    });
    let half = |rise: f64| -> [f64; 4] {
        inverse.map_or([f64::NAN; 4], |inv| {
            std::array::from_fn(|k| (rise * inv[k]).sqrt())
        })
    };
    let guess = half(rise);
    let floor = half(error2.unwrap_or(0.0));
    let clip = |k: usize, lo: f64, hi: f64| [lo.max(problem.lower[k]), hi.min(problem.upper[k])];
    let at_floor = matches!(
        (inverse, error2),
        (Some(_), Some(e2)) if rise < FLOOR_RATIO * FLOOR_RATIO * e2
    );
    let mut out = [Parameter::new(0.0, [0.0; 2], false); 4];
    for k in 0..4 {
        let ends = if at_floor {
            let h = guess[k].max(floor[k]);
            clip(k, p[k] - h, p[k] + h)
        } else {
            let mut ends = [0.0; 2];
            for (e, side) in [-1.0, 1.0].into_iter().enumerate() {
                let search = Edge {
                    problem,
                    best: p,
                    cost,
                    rise,
                    k,
                    free: std::array::from_fn(|i| if i < k { i } else { i + 1 }),
                    side,
                };
                let done = 0.92 + 0.005 * (2 * k + e) as f64;
                ends[e] = search.find(guess[k], evaluations, &mut || progress(done))?;
            }
            let f = if floor[k].is_finite() { floor[k] } else { 0.0 };
            clip(k, ends[0].min(p[k] - f), ends[1].max(p[k] + f))
        };
        out[k] = Parameter::new(p[k], ends, false);
    }
    Some(Intervals {
        parameters: out,
        basis: if at_floor {
            IntervalBasis::IntegrationError
        } else {
            IntervalBasis::Profile
        },
        integration_error: error2.map(|e2| (e2 / n).sqrt()),
        rise: Some(rise),
    })
}

/// The search for one end of one parameter's profile interval.
struct Edge<'a> {
    problem: &'a FitProblem,
    /// The optimum (or another minimum, whose region is searched).
    best: &'a [f64; 4],
    /// Its cost (the rise is measured from it).
    cost: f64,
    /// The cost rise that bounds the interval.
    rise: f64,
    /// The parameter.
    k: usize,
    /// The other three, re-fitted at every profile point.
    free: [usize; 3],
    /// −1 (lower end) or +1 (upper end).
    side: f64,
}

impl Edge<'_> {
    /// The most profile points one end costs.
    const POINTS: usize = 12;

    /// The cost rise at `best[k] + side·d`, minimised over the other
    /// parameters from `start`, and the minimiser.
    fn rise_at(
        &self,
        d: f64,
        start: &[f64; 4],
        evaluations: &mut usize,
        go_on: &mut dyn FnMut() -> bool,
    ) -> Option<(f64, [f64; 4])> {
        let mut q = *start;
        q[self.k] = self.best[self.k] + self.side * d;
        // The rise is wanted to ±2 %: a step gaining under 0.01 % of it is
        // not worth another Jacobian. (A fixed 1e-10 of the cost spent
        // 18 211 evaluations on the 28 recovery fits' intervals, this
        // 11 100, every end within 1e-4 of its width of the same; 0.1 %
        // spent 9 545 but narrowed one end by 6 %, Levenberg–Marquardt
        // crawling along a valley.)
        // (`refine` judges a gain against the current point's cost, near
        // `cost + rise` at an end: the rise is large beside the cost when
        // the residuals are strongly autocorrelated.)
        let gain = 1e-4 * self.rise / (self.cost + self.rise).max(f64::MIN_POSITIVE);
        let at = refine(self.problem, q, &self.free, 30, gain, evaluations, go_on)?;
        // A lower cost than the optimum's means the optimum was not quite
        // the minimum; the point is inside either way.
        Some(((at.cost - self.cost).max(0.0), at.p))
    }

    /// The end: the distance `d` from the optimum at which the profile's
    /// rise crosses `rise`, by secant steps on `√rise(d)` (linear in `d`
    /// near the optimum) kept inside the bracket found so far, starting
    /// from the Gauss–Newton half-width `guess`. The bound if the profile
    /// stays under `rise` up to it.
    fn find(
        &self,
        guess: f64,
        evaluations: &mut usize,
        go_on: &mut dyn FnMut() -> bool,
    ) -> Option<f64> {
        let k = self.k;
        let bound = if self.side > 0.0 {
            self.problem.upper[k]
        } else {
            self.problem.lower[k]
        };
        let room = (bound - self.best[k]).abs();
        let at = |d: f64| self.best[k] + self.side * d.min(room);
        if room <= 0.0 {
            return Some(bound);
        }
        let target = self.rise.sqrt();
        let mut d = if guess.is_finite() && guess > 0.0 {
            guess.min(room)
        } else {
            0.05 * room
        };
        // Largest distance known inside (with its minimiser), smallest
        // known outside, and the last two (d, √rise) for the secant.
        let (mut inside, mut start) = (0.0, *self.best);
        let mut outside = f64::INFINITY;
        let mut last: Option<(f64, f64)> = None;
        for _ in 0..Self::POINTS {
            let (rise, q) = self.rise_at(d, &start, evaluations, go_on)?;
            let g = rise.sqrt();
            if rise <= self.rise {
                inside = d;
                start = q;
                if d >= room {
                    return Some(bound);
                }
            } else {
                outside = d;
            }
            if (rise / self.rise - 1.0).abs() < 0.02 || outside - inside < 1e-3 * outside {
                return Some(at(d));
            }
            // Secant on √rise through the last two points, or through
            // the optimum (√rise = 0 at d = 0) at first.
            let (d0, g0) = last.unwrap_or((0.0, 0.0));
            let mut next = if g != g0 {
                d + (target - g) * (d - d0) / (g - g0)
            } else {
                f64::NAN
            };
            last = Some((d, g));
            if !(next > inside && next < outside) {
                next = if outside.is_finite() {
                    0.5 * (inside + outside)
                } else {
                    4.0 * d
                };
            }
            d = next.min(4.0 * d).min(room);
        }
        // Out of points: the nearest distance known outside, or the bound.
        Some(at(outside))
    }
}

/// Why the trials cannot be simulated at `p` (one candidate of many that
/// all failed): the first failing trial and its error.
fn unsimulable(problem: &FitProblem, p: &[f64; 4]) -> String {
    (0..problem.trials.len())
        .find_map(|i| problem.simulate_trial(i, p).err().map(|e| (i, e)))
        .map_or_else(
            || "the simulations failed".to_string(),
            |(i, e)| {
                format!(
                    "trial {i} at k_c7 {}, k_oc {}, b_c7 {}, b_oc {}: {e}",
                    p[0], p[1], p[2], p[3]
                )
            },
        )
}

/// The other minima the local stage's further starts reached, lowest
/// cost first, and the intervals widened to hold the 95 % region about
/// those within their cost rise.
///
/// Listed: an end where Levenberg–Marquardt converged, not at a corner of
/// the box (every parameter on a bound: a constrained minimum, not an
/// alternative account of the data), outside the optimum's intervals in
/// some parameter (one inside all four is taken for the optimum's own),
/// and distinct from the optimum and from each end listed before it (by
/// more than 0.1 % plus 1e-8 of the bounds' span in some parameter).
///
/// Widened: a profile interval is searched outwards from the optimum and
/// can miss a second dip of the profile. Every point whose cost is within
/// the rise of the optimum's lies in every parameter's 95 % region, so
/// each interval is widened to hold every end within it, whatever its
/// kind; and about each listed minimum within it the region's own ends
/// are searched as the optimum's are (the profile's crossing of the
/// optimum's cost plus the rise), so that the region beyond that minimum
/// is held too, not only its point. An interval so widened is the hull:
/// values between the two regions may fit worse. The searches run only
/// for profiled intervals (not [`IntervalBasis::IntegrationError`]'s,
/// whose rise is integrator noise). `None` when `progress` says stop.
fn other_minima(
    problem: &FitProblem,
    optimum: &Refined,
    mut ends: Vec<Refined>,
    found: &Intervals,
    evaluations: &mut usize,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Option<(Vec<OtherMinimum>, [Parameter; 4])> {
    let mut parameters = found.parameters;
    let (lower, upper) = (&problem.lower, &problem.upper);
    ends.retain(|e| e.cost.is_finite());
    ends.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let rise = match found.basis {
        IntervalBasis::Profile | IntervalBasis::IntegrationError => found.rise,
        IntervalBasis::Bounds => None,
    };
    let widen = |parameters: &mut [Parameter; 4], k: usize, v: f64| {
        // (A search's end at the bound may miss it by an ulp.)
        let v = v.clamp(lower[k], upper[k]);
        let prm = &mut parameters[k];
        let [lo, hi] = prm.interval;
        if v < lo || v > hi {
            *prm = Parameter::new(prm.value, [lo.min(v), hi.max(v)], true);
        }
    };
    if let Some(rise) = rise {
        for e in ends.iter().filter(|e| e.cost - optimum.cost <= rise) {
            for k in 0..4 {
                widen(&mut parameters, k, e.p[k]);
            }
        }
    }
    let close = |a: &[f64; 4], b: &[f64; 4]| {
        (0..4).all(|k| {
            (a[k] - b[k]).abs() <= 1e-3 * a[k].abs().max(b[k].abs()) + 1e-8 * (upper[k] - lower[k])
        })
    };
    let inside = |q: &[f64; 4]| {
        (0..4).all(|k| {
            let [lo, hi] = found.parameters[k].interval;
            lo <= q[k] && q[k] <= hi
        })
    };
    let mut kept: Vec<&Refined> = Vec::new();
    for e in ends
        .iter()
        .filter(|e| e.converged && !(0..4).all(|k| e.p[k] <= lower[k] || e.p[k] >= upper[k]))
    {
        if !close(&e.p, &optimum.p) && !inside(&e.p) && !kept.iter().any(|m| close(&e.p, &m.p)) {
            kept.push(e);
        }
    }
    if let (Some(rise), IntervalBasis::Profile) = (rise, found.basis) {
        let regions: Vec<&&Refined> = kept
            .iter()
            .filter(|m| m.cost - optimum.cost < rise)
            .collect();
        for (i, m) in regions.iter().enumerate() {
            let own = rise - (m.cost - optimum.cost);
            for k in 0..4 {
                // First guess: the optimum's half-width, scaled to the
                // smaller rise.
                let [lo, hi] = found.parameters[k].interval;
                let guess = 0.5 * (hi - lo) * (own / rise).sqrt();
                for (e, side) in [-1.0, 1.0].into_iter().enumerate() {
                    // 0.96 to 0.99 over every region's 8 searches.
                    let done =
                        0.96 + 0.03 * (8 * i + 2 * k + e) as f64 / (8 * regions.len()) as f64;
                    let search = Edge {
                        problem,
                        best: &m.p,
                        cost: m.cost,
                        rise: own,
                        k,
                        free: std::array::from_fn(|i| if i < k { i } else { i + 1 }),
                        side,
                    };
                    let end = search.find(guess, evaluations, &mut || progress(done))?;
                    widen(&mut parameters, k, end);
                }
            }
        }
    }
    let listed = kept
        .iter()
        .map(|m| OtherMinimum {
            joints: joints_of(&m.p),
            cost: m.cost,
        })
        .collect();
    Some((listed, parameters))
}

/// Fit: differential evolution until converged or out of generations,
/// then Levenberg–Marquardt from its best candidate and from the
/// [`FitOptions::local_starts`] best of its initial population (the
/// lowest cost wins), then the intervals and the other minima.
/// `progress(fraction)` is called after every generation (0 to 0.9) and
/// every iteration of the local stage (0.9 to 0.92), of the profiles (0.92
/// to 0.955) and of the searches about other minima (0.96 to 0.99), then
/// with 1; returning `false` stops the fit ([`FitStop::Cancelled`]).
pub fn fit(
    problem: &FitProblem,
    options: FitOptions,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<FitResult, FitStop> {
    fit_stoppable(problem, options, progress, &|| false)
}

/// [`fit`], also stopped ([`FitStop::Cancelled`]) once `stop()` holds:
/// every stage checks it where it checks `progress`, and the global
/// stage's parallel evaluations before each candidate too: a cancelled job stops within one candidate's simulations,
/// not at the end of a generation (minutes with a large population of
/// long trials; the initial population had no check at all).
pub fn fit_stoppable(
    problem: &FitProblem,
    options: FitOptions,
    progress: &mut dyn FnMut(f64) -> bool,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<FitResult, FitStop> {
    // Every later stage stops through `progress`: it says `false` too once
    // `stop()` holds.
    let progress = &mut |f: f64| !stop() && progress(f);
    let mut de = DifferentialEvolution::new_stoppable(problem, options, stop);
    if stop() {
        return Err(FitStop::Cancelled);
    }
    // No candidate of the initial population simulates (a trial's span
    // beyond what the step limit reaches, say): generations of the same
    // failures would follow, each candidate running to the step limit.
    if de.cost.iter().all(|c| !c.is_finite()) {
        return Err(FitStop::Unsimulable(format!(
            "{}; nor could any of the other {} candidates of the initial population (a \
             trial's span, or the bounds, may reach past the integrator's step limit)",
            unsimulable(problem, &de.best(problem).0),
            de.cost.len() - 1
        )));
    }
    // The local stage's further starts: the initial population's best.
    let mut order: Vec<usize> = (0..de.pop.len())
        .filter(|&i| de.cost[i].is_finite())
        .collect();
    order.sort_by(|&a, &b| de.cost[a].total_cmp(&de.cost[b]));
    let starts: Vec<[f64; 4]> = order
        .iter()
        .take(options.local_starts)
        .map(|&i| to_params(problem, &de.pop[i]))
        .collect();
    while de.generation() < options.generations && !de.converged() {
        de.next_generation_stoppable(problem, stop);
        if stop() || !progress(0.9 * de.progress()) {
            return Err(FitStop::Cancelled);
        }
    }
    let (start, _) = de.best(problem);
    let mut evaluations = de.evaluations();
    // The local stage, from the global stage's best and then from each
    // further start; it checks for cancellation at every iteration too.
    let mut ends: Vec<Refined> = Vec::with_capacity(1 + starts.len());
    for (i, from) in std::iter::once(start).chain(starts).enumerate() {
        let done = 0.9 + 0.02 * i as f64 / (1 + options.local_starts) as f64;
        let end = refine(
            problem,
            from,
            &ALL,
            options.local_iterations,
            1e-12,
            &mut evaluations,
            &mut || progress(done),
        )
        .ok_or(FitStop::Cancelled)?;
        ends.push(end);
    }
    let local_starts = ends.len();
    // The lowest cost (the global stage's own on ties).
    let best = (0..ends.len()).fold(0, |b, i| if ends[i].cost < ends[b].cost { i } else { b });
    let optimum = ends.swap_remove(best);
    let p = optimum.p;
    if optimum.residuals.is_none() {
        return Err(FitStop::Unsimulable(unsimulable(problem, &p)));
    }
    if !progress(0.92) {
        return Err(FitStop::Cancelled);
    }
    let searched = evaluations;
    let found =
        intervals(problem, &optimum, &mut evaluations, progress).ok_or(FitStop::Cancelled)?;
    let (other_minima, parameters) =
        other_minima(problem, &optimum, ends, &found, &mut evaluations, progress)
            .ok_or(FitStop::Cancelled)?;
    let vaf = problem
        .vafs(&p)
        .ok_or_else(|| FitStop::Unsimulable(unsimulable(problem, &p)))?;
    let mean_vaf = vaf.iter().sum::<f64>() / vaf.len().max(1) as f64;
    progress(1.0);
    Ok(FitResult {
        joints: joints_of(&p),
        parameters,
        basis: found.basis,
        integration_error: found.integration_error,
        mean_vaf,
        vaf,
        cost: optimum.cost,
        evaluations,
        interval_evaluations: evaluations - searched,
        generations: de.generation(),
        interval_rise: found.rise,
        local_starts,
        other_minima,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{model::Subject, testkit::Xorshift, testkit::lab_fit_problem};

    /// The default budget gets the default further starts; a small one
    /// few or none; a large one no more than 8.
    #[test]
    fn further_starts_scale_with_the_global_budget() {
        // The default budget's 8, as the docs say.
        assert_eq!(FitOptions::default().local_starts, 8);
        assert_eq!(FitOptions::default_local_starts(16, 12), 1);
        assert_eq!(FitOptions::default_local_starts(8, 3), 0);
        assert_eq!(FitOptions::default_local_starts(256, 1000), 8);
        assert_eq!(FitOptions::default_local_starts(usize::MAX, usize::MAX), 8);
    }

    /// The step is the box-constrained minimiser of its model: on random
    /// positive-definite models, starts and boxes, the Karush–Kuhn–Tucker
    /// conditions hold at it (model gradient zero in a free coordinate,
    /// pointing into the box in one on a bound, which it sits on
    /// exactly) and no clipped step does better. Fixing every parameter
    /// that leaves at once, and never releasing one, broke the first in
    /// about a fifth of such steps (a review's emulation).
    #[test]
    fn the_step_is_the_models_minimiser_in_the_box() {
        let mut problem = lab_fit_problem(&Subject::get(2).unwrap().tensed);
        let mut rng = Xorshift::new(7);
        let (mut leaving, mut checked) = (0, 0);
        for _ in 0..2000 {
            let m = 1 + (rng.uniform() * 4.0) as usize;
            let ks: Vec<usize> = (0..m).collect();
            for k in 0..4 {
                problem.lower[k] = 0.001 * rng.uniform();
                problem.upper[k] = problem.lower[k] + 0.5 + rng.uniform();
            }
            let p: [f64; 4] = std::array::from_fn(|k| {
                let t = rng.uniform();
                problem.lower[k] + t * (problem.upper[k] - problem.lower[k])
            });
            let j = DMatrix::from_fn(6, m, |_, _| rng.normal());
            let jtj = j.transpose() * &j;
            let jtr = DVector::from_fn(m, |_, _| 2.0 * rng.normal());
            let lambda = 1e-3;
            let q = bounded_step(&problem, &p, &ks, &jtj, &jtr, lambda).unwrap();
            let mut a = jtj.clone();
            for d in 0..m {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let delta = DVector::from_fn(m, |c, _| q[ks[c]] - p[ks[c]]);
            let grad = &jtr + &a * &delta;
            let model = |d: &DVector<f64>| jtr.dot(d) + 0.5 * d.dot(&(&a * d));
            let free = a.clone().cholesky().unwrap().solve(&(-&jtr));
            if (0..m).any(|c| {
                let to = p[ks[c]] + free[c];
                to < problem.lower[ks[c]] || to > problem.upper[ks[c]]
            }) {
                leaving += 1;
            }
            let scale = 1e-9 * (1.0 + jtr.amax() + (&a * &delta).amax());
            for c in 0..m {
                let k = ks[c];
                assert!(q[k] >= problem.lower[k] && q[k] <= problem.upper[k]);
                let g = grad[c];
                if q[k] == problem.lower[k] {
                    assert!(
                        g >= -scale,
                        "coordinate {c} on its lower bound, gradient {g}"
                    );
                } else if q[k] == problem.upper[k] {
                    assert!(
                        g <= scale,
                        "coordinate {c} on its upper bound, gradient {g}"
                    );
                } else {
                    assert!(g.abs() <= scale, "free coordinate {c}, gradient {g}");
                }
            }
            let clipped = DVector::from_fn(m, |c, _| {
                let k = ks[c];
                (p[k] + free[c]).clamp(problem.lower[k], problem.upper[k]) - p[k]
            });
            assert!(model(&delta) <= model(&clipped) + scale);
            checked += 1;
        }
        // Most of these steps leave the box, so the faces are exercised.
        assert!(leaving > checked / 2, "{leaving} of {checked} left the box");
    }
}
