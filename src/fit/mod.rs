//! Fitting neck stiffness and damping to measured head angular velocity
//! (MODEL.md §6, paper §II.C): the least-squares objective over all trials
//! of one activation, a seeded global stage (differential evolution), a
//! local Levenberg–Marquardt refinement, VAF per trial, and approximate
//! 95 % intervals by profiling the cost about the optimum.
//!
//! The optimiser is a value you can step (`next_generation`), observe
//! (`progress`, `best`) and stop, so a job can report progress and honour
//! cancellation. Results are identical for any rayon pool size: random
//! draws happen sequentially, candidates are evaluated independently.

mod optimize;

pub use optimize::{
    DifferentialEvolution, EVALUATIONS_PER_LOCAL_START, FitOptions, FitResult, FitStop,
    IntervalBasis, OtherMinimum, Parameter, fit, fit_stoppable,
};

use crate::{
    model::{Anatomy, Configuration, HeadPoint, JointParams},
    sim::{ForceProfile, Preload, Setup, SimError, Tolerances, angular_velocity_under},
};

/// One measured trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// The applied load.
    pub force: ForceProfile,
    /// Sample times, s (strictly increasing, ≥ 0).
    pub t: Vec<f64>,
    /// Measured head angular velocity `θ̇ + φ̇`, rad/s.
    pub omega: Vec<f64>,
}

/// A fitting problem: the model, the trials, the bounds.
#[derive(Debug, Clone)]
pub struct FitProblem {
    /// Model.
    pub anatomy: Anatomy,
    /// Posture at the start of every trial (at rest).
    pub initial: Configuration,
    /// Point of application of the loads (head frame).
    pub point: HeadPoint,
    /// Pre-impact posture holding.
    pub preload: Preload,
    /// The trials (one activation level).
    pub trials: Vec<Trial>,
    /// Lower bounds `[k_c7, k_oc, b_c7, b_oc]` (default `[0, 0, 0, 0]`).
    pub lower: [f64; 4],
    /// Upper bounds (default `[1000, 1000, 30, 30]`, paper §II.C).
    pub upper: [f64; 4],
    /// Integrator settings of every simulation.
    pub tolerances: Tolerances,
}

/// Default bounds of paper §II.C: springs in [0, 1000] N·m/rad, dampers in
/// [0, 30] N·m·s/rad.
pub const DEFAULT_BOUNDS: ([f64; 4], [f64; 4]) = ([0.0; 4], [1000.0, 1000.0, 30.0, 30.0]);

/// Variance accounted for, %: `(1 − Σ(ω_exp − ω_sim)² / Σ ω_exp²)·100`.
pub fn vaf(measured: &[f64], simulated: &[f64]) -> f64 {
    let num: f64 = measured
        .iter()
        .zip(simulated)
        .map(|(e, s)| (e - s) * (e - s))
        .sum();
    let den: f64 = measured.iter().map(|e| e * e).sum();
    (1.0 - num / den) * 100.0
}

/// Joint parameters from `[k_c7, k_oc, b_c7, b_oc]`.
pub fn joints_of(p: &[f64; 4]) -> JointParams {
    JointParams {
        k_c7: p[0],
        k_oc: p[1],
        b_c7: p[2],
        b_oc: p[3],
    }
}

impl FitProblem {
    /// The simulation of trial `i` at `p`: its angular velocity handed to
    /// `each(j, ω)` at every sample `j` of the trial, in order
    /// ([`angular_velocity_under`]: the integration alone, the trial's load
    /// borrowed, not copied).
    fn each_omega(
        &self,
        i: usize,
        p: &[f64; 4],
        tolerances: Tolerances,
        each: impl FnMut(usize, f64),
    ) -> Result<(), SimError> {
        let tr = &self.trials[i];
        let setup = Setup {
            anatomy: self.anatomy,
            joints: joints_of(p),
            initial: self.initial,
            rest: (self.initial.theta, self.initial.phi),
            preload: self.preload,
            point: self.point,
            tolerances,
        };
        angular_velocity_under(&setup, &tr.force, &tr.t, each)?;
        Ok(())
    }

    /// Simulated angular velocity of trial `i` at its sample times.
    pub fn simulate_trial(&self, i: usize, p: &[f64; 4]) -> Result<Vec<f64>, SimError> {
        let mut omega = Vec::with_capacity(self.trials[i].t.len());
        self.each_omega(i, p, self.tolerances, |_, w| omega.push(w))?;
        Ok(omega)
    }

    /// Each residual `ω_sim − ω_exp` of all trials in turn, simulated at
    /// `tolerances`, handed to `f` as it comes (samples past the measured
    /// ones, had `omega` fewer than `t`, are dropped, as a zip of the two
    /// would).
    fn each_residual(
        &self,
        p: &[f64; 4],
        tolerances: Tolerances,
        mut f: impl FnMut(f64),
    ) -> Result<(), SimError> {
        for (i, tr) in self.trials.iter().enumerate() {
            self.each_omega(i, p, tolerances, |j, s| {
                if let Some(e) = tr.omega.get(j) {
                    f(s - e);
                }
            })?;
        }
        Ok(())
    }

    /// Residuals `ω_sim − ω_exp` of all trials, concatenated; `None` if a
    /// simulation fails.
    pub fn residuals(&self, p: &[f64; 4]) -> Option<Vec<f64>> {
        self.residuals_at(p, self.tolerances)
    }

    /// [`Self::residuals`] with the trials simulated at `tolerances`
    /// instead of the problem's.
    pub fn residuals_at(&self, p: &[f64; 4], tolerances: Tolerances) -> Option<Vec<f64>> {
        let mut out = Vec::with_capacity(self.trials.iter().map(|t| t.t.len()).sum());
        self.each_residual(p, tolerances, |r| out.push(r)).ok()?;
        Some(out)
    }

    /// Least-squares cost `Σ (ω_sim − ω_exp)²` over all trials, (rad/s)²;
    /// infinite if a simulation fails. Summed as the residuals come, in
    /// [`Self::residuals`]' order (the same bits as summing those), with
    /// no buffer.
    pub fn cost(&self, p: &[f64; 4]) -> f64 {
        let mut sum = 0.0;
        match self.each_residual(p, self.tolerances, |r| sum += r * r) {
            Ok(()) => sum,
            Err(_) => f64::INFINITY,
        }
    }

    /// VAF of each trial at `p`, %.
    pub fn vafs(&self, p: &[f64; 4]) -> Option<Vec<f64>> {
        (0..self.trials.len())
            .map(|i| {
                self.simulate_trial(i, p)
                    .ok()
                    .map(|s| vaf(&self.trials[i].omega, &s))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{model::Subject, testkit::lab_fit_problem};

    /// The streamed cost is the sum of the residuals' squares to the bit,
    /// and the residuals are the trials' simulated angular velocity minus
    /// the measured one, for half-sine loads and for the same loads as
    /// traces.
    #[test]
    fn the_streamed_cost_is_the_residuals_sum_of_squares() {
        let mut p = lab_fit_problem(&Subject::get(2).unwrap().tensed);
        let q = [25.0, 22.0, 2.0, 3.5];
        for as_trace in [false, true] {
            if as_trace {
                for trial in &mut p.trials {
                    let fx = trial.t.iter().map(|&t| trial.force.at(t).x).collect();
                    let fy = trial.t.iter().map(|&t| trial.force.at(t).y).collect();
                    trial.force = ForceProfile::trace(trial.t.clone(), fx, fy).unwrap();
                }
            }
            let r = p.residuals(&q).unwrap();
            let sum: f64 = r.iter().map(|x| x * x).sum();
            assert!(sum > 0.0);
            assert_eq!(p.cost(&q).to_bits(), sum.to_bits());
            let mut k = 0;
            for (i, tr) in p.trials.iter().enumerate() {
                let sim = p.simulate_trial(i, &q).unwrap();
                assert_eq!(sim.len(), tr.t.len());
                for (s, e) in sim.iter().zip(&tr.omega) {
                    assert_eq!((s - e).to_bits(), r[k].to_bits());
                    k += 1;
                }
            }
            assert_eq!(k, r.len());
        }
    }

    /// A stopped fit evaluates no further candidates, in the initial
    /// population too (it had no check there), and ends `Cancelled`, not
    /// "no candidate could be simulated" (the skipped candidates' costs
    /// are infinite); an unstopped one is the plain fit to the bit.
    #[test]
    fn a_stopped_fit_evaluates_no_more_candidates() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let p = lab_fit_problem(&Subject::get(2).unwrap().tensed);
        let options = FitOptions {
            population: 16,
            generations: 2,
            ..FitOptions::default()
        };
        let de = DifferentialEvolution::new_stoppable(&p, options, &|| true);
        let plain = DifferentialEvolution::new(&p, options);
        assert!(plain.best(&p).1.is_finite());
        assert_eq!(de.best(&p).1, f64::INFINITY, "no candidate evaluated");
        // Stopped after 5 candidates: the rest are never evaluated.
        let asked = AtomicUsize::new(0);
        let after_five = || asked.fetch_add(1, Ordering::Relaxed) >= 5;
        let mut de = DifferentialEvolution::new_stoppable(&p, options, &after_five);
        let before = de.best(&p);
        assert!(before.1.is_finite(), "the first five were evaluated");
        de.next_generation_stoppable(&p, &|| true);
        assert_eq!(de.best(&p), before, "a stopped generation changes nothing");
        let mut reports = 0;
        let e = fit_stoppable(
            &p,
            options,
            &mut |_| {
                reports += 1;
                true
            },
            &|| true,
        )
        .unwrap_err();
        assert_eq!((e, reports), (FitStop::Cancelled, 0));
        let a = fit(&p, options, &mut |_| true).unwrap();
        let b = fit_stoppable(&p, options, &mut |_| true, &|| false).unwrap();
        assert_eq!(a.joints, b.joints);
    }

    /// A fit whose every simulation fails says so, rather than "cancelled"
    /// (which a job recorded as its error), as soon as its initial
    /// population has failed; one cancelled says cancelled.
    #[test]
    fn a_fit_that_cannot_simulate_says_so() {
        let mut p = lab_fit_problem(&Subject::get(2).unwrap().tensed);
        let options = FitOptions {
            population: 8,
            generations: 1,
            ..FitOptions::default()
        };
        assert_eq!(
            fit(&p, options, &mut |f| f < 0.5).unwrap_err(),
            FitStop::Cancelled
        );
        p.tolerances.max_steps = 2;
        // It stops after the initial population, not after every
        // generation of the budget has failed the same way.
        let mut reports = 0;
        let budget = FitOptions {
            generations: 60,
            ..options
        };
        let e = fit(&p, budget, &mut |_| {
            reports += 1;
            true
        })
        .unwrap_err();
        assert_eq!(reports, 0, "no generation ran");
        assert!(matches!(e, FitStop::Unsimulable(..)), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("no candidate could be simulated: trial 0 at k_c7 "),
            "{e}"
        );
        assert!(e.to_string().contains("step"), "names the step limit: {e}");
        assert!(
            e.to_string()
                .contains("nor could any of the other 7 candidates of the initial population"),
            "{e}"
        );
    }

    /// Four samples the parameters move, for four parameters: no interval
    /// can be found, and the result says so (the bounds, none determined,
    /// no floor), rather than passing them off as an interval of either
    /// kind. Five samples, the first at rest (ω = 0 whatever the
    /// parameters): the fit passes through the other four exactly (cost
    /// 1e-30), which counting samples took for noise-free data (intervals
    /// of ±1e-8 flagged determined, the truth far outside).
    #[test]
    fn too_few_samples_give_the_bounds() {
        let mut p = lab_fit_problem(&Subject::get(2).unwrap().tensed);
        p.trials.truncate(1);
        let tr = &mut p.trials[0];
        let keep = [0, 200, 400, 600, 800];
        tr.t = keep.iter().map(|&i| tr.t[i]).collect();
        tr.omega = keep
            .iter()
            .enumerate()
            .map(|(j, &i)| tr.omega[i] + 0.01 * (j % 3) as f64)
            .collect();
        let options = FitOptions {
            population: 8,
            generations: 2,
            ..FitOptions::default()
        };
        let r = fit(&p, options, &mut |_| true).unwrap();
        assert_eq!(r.basis, IntervalBasis::Bounds);
        assert_eq!(r.integration_error, None);
        assert_eq!(r.interval_evaluations, 4, "the Jacobian's");
        for (k, prm) in r.parameters.iter().enumerate() {
            assert_eq!(prm.interval, [p.lower[k], p.upper[k]]);
            assert!(!prm.determined);
        }
    }
}
