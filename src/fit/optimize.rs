//! Differential evolution (global) then Levenberg–Marquardt (local) on the
//! fitting objective, and the Gauss–Newton uncertainty at the optimum.

use nalgebra::{DMatrix, DVector, Matrix4, Vector4};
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
    /// Most generations of the global stage (default 60).
    pub generations: usize,
    /// Most Levenberg–Marquardt iterations (default 40).
    pub local_iterations: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            seed: 1,
            population: 32,
            generations: 60,
            local_iterations: 40,
        }
    }
}

/// One fitted parameter with its approximate 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Best value.
    pub value: f64,
    /// 95 % interval `[lo, hi]`, clipped to the bounds.
    pub interval: [f64; 2],
    /// Whether the data determine it: the interval's half-width is under
    /// half the value (a relaxed subject's near-zero stiffness is not).
    pub determined: bool,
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
    /// Objective evaluations (each simulates every trial).
    pub evaluations: usize,
    /// Generations of the global stage run.
    pub generations: usize,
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

impl DifferentialEvolution {
    /// Seeded initial population, evaluated in parallel.
    pub fn new(problem: &FitProblem, options: FitOptions) -> DifferentialEvolution {
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let n = options.population.max(8);
        let pop: Vec<[f64; 4]> = (0..n)
            .map(|_| std::array::from_fn(|_| unit(&mut rng)))
            .collect();
        let cost = pop
            .par_iter()
            .map(|x| problem.cost(&to_params(problem, x)))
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
            .map(|x| problem.cost(&to_params(problem, x)))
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

/// Forward-difference Jacobian of the residuals (N × 4), columns in
/// parallel; steps inward at an upper bound.
fn jacobian(problem: &FitProblem, p: &[f64; 4], r0: &[f64]) -> Option<DMatrix<f64>> {
    let cols: Vec<Option<Vec<f64>>> = (0..4)
        .into_par_iter()
        .map(|k| {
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
    let mut j = DMatrix::zeros(n, 4);
    for (k, c) in cols.into_iter().enumerate() {
        j.set_column(k, &DVector::from_vec(c?));
    }
    Some(j)
}

/// Levenberg–Marquardt within the bounds (projected steps); `None` when
/// `go_on` says stop.
fn refine(
    problem: &FitProblem,
    mut p: [f64; 4],
    iterations: usize,
    evaluations: &mut usize,
    go_on: &mut dyn FnMut() -> bool,
) -> Option<[f64; 4]> {
    let Some(mut r) = problem.residuals(&p) else {
        return Some(p);
    };
    *evaluations += 1;
    let mut cost: f64 = r.iter().map(|x| x * x).sum();
    let mut lambda = 1e-3;
    for _ in 0..iterations {
        if !go_on() {
            return None;
        }
        let Some(j) = jacobian(problem, &p, &r) else {
            break;
        };
        *evaluations += 4;
        let jtj: Matrix4<f64> = Matrix4::from_iterator((j.transpose() * &j).iter().copied());
        let jtr: Vector4<f64> = Vector4::from_iterator(
            (j.transpose() * DVector::from_vec(r.clone()))
                .iter()
                .copied(),
        );
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj;
            for d in 0..4 {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let q: [f64; 4] =
                std::array::from_fn(|d| (p[d] + step[d]).clamp(problem.lower[d], problem.upper[d]));
            *evaluations += 1;
            if let Some(rq) = problem.residuals(&q) {
                let cq: f64 = rq.iter().map(|x| x * x).sum();
                if cq < cost {
                    let gain = (cost - cq) / cost.max(1e-300);
                    p = q;
                    r = rq;
                    cost = cq;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = gain > 1e-12;
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    Some(p)
}

/// Approximate 95 % intervals: `cov = s² (JᵀJ)⁻¹` with `s²` the residual
/// variance, inflated by the residuals' lag-1 autocorrelation (band-limited
/// sensor noise and model error are not white: an AR(1) effective sample
/// size `N (1 − ρ)/(1 + ρ)` replaces `N`).
fn intervals(problem: &FitProblem, p: &[f64; 4], evaluations: &mut usize) -> [Parameter; 4] {
    let undetermined = |k: usize| Parameter {
        value: p[k],
        interval: [problem.lower[k], problem.upper[k]],
        determined: false,
    };
    let Some(r) = problem.residuals(p) else {
        return std::array::from_fn(undetermined);
    };
    let Some(j) = jacobian(problem, p, &r) else {
        return std::array::from_fn(undetermined);
    };
    *evaluations += 5;
    let n = r.len() as f64;
    let ss: f64 = r.iter().map(|x| x * x).sum();
    let rho = if ss > 0.0 {
        (r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ss).clamp(0.0, 0.999)
    } else {
        0.0
    };
    let n_eff = (n * (1.0 - rho) / (1.0 + rho)).max(5.0);
    let s2 = ss / (n_eff - 4.0).max(1.0);
    let jtj: Matrix4<f64> = Matrix4::from_iterator((j.transpose() * &j).iter().copied());
    let Some(inv) = jtj.try_inverse() else {
        return std::array::from_fn(undetermined);
    };
    std::array::from_fn(|k| {
        let var = s2 * inv[(k, k)] * (n / n_eff);
        if !(var.is_finite() && var >= 0.0) {
            return undetermined(k);
        }
        let half = 1.96 * var.sqrt();
        Parameter {
            value: p[k],
            interval: [
                (p[k] - half).max(problem.lower[k]),
                (p[k] + half).min(problem.upper[k]),
            ],
            determined: half < 0.5 * p[k].abs(),
        }
    })
}

/// Fit: differential evolution until converged or out of generations,
/// then Levenberg–Marquardt from the best candidate, then the intervals.
/// `progress(fraction)` is called after every generation; returning
/// `false` stops the fit (`None`).
pub fn fit(
    problem: &FitProblem,
    options: FitOptions,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Option<FitResult> {
    let mut de = DifferentialEvolution::new(problem, options);
    while de.generation() < options.generations && !de.converged() {
        de.next_generation(problem);
        if !progress(0.9 * de.progress()) {
            return None;
        }
    }
    let (start, _) = de.best(problem);
    let mut evaluations = de.evaluations();
    // The local stage checks for cancellation at every iteration too.
    let p = refine(
        problem,
        start,
        options.local_iterations,
        &mut evaluations,
        &mut || progress(0.9),
    )?;
    if !progress(0.97) {
        return None;
    }
    let parameters = intervals(problem, &p, &mut evaluations);
    let vaf = problem.vafs(&p)?;
    let mean_vaf = vaf.iter().sum::<f64>() / vaf.len().max(1) as f64;
    progress(1.0);
    Some(FitResult {
        joints: joints_of(&p),
        parameters,
        mean_vaf,
        vaf,
        cost: problem.cost(&p),
        evaluations,
        generations: de.generation(),
    })
}
