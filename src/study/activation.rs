//! Muscle-activation studies (paper Fig. 5a/b): peak head angular velocity
//! and acceleration over impact durations at several activation levels,
//! averaged over subjects, and the reduction from relaxed to tensed.

use rayon::prelude::*;

use crate::{
    model::{Anatomy, Configuration, Direction, HeadPoint, JointParams},
    sim::{ForceProfile, ImpactSpec, Setup, SimError, simulate},
};

/// A subject's relaxed and tensed joints (activation interpolates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubjectPair {
    /// Activation 0.
    pub relaxed: JointParams,
    /// Activation 1.
    pub tensed: JointParams,
}

/// A study.
#[derive(Debug, Clone)]
pub struct ActivationStudy {
    /// Model.
    pub anatomy: Anatomy,
    /// Subjects.
    pub subjects: Vec<SubjectPair>,
    /// Impulse of every impact, N·s.
    pub impulse: f64,
    /// Impact durations, s.
    pub durations: Vec<f64>,
    /// Activation levels in [0, 1].
    pub levels: Vec<f64>,
    /// Point of application.
    pub point: HeadPoint,
    /// Posture before impact.
    pub initial: Configuration,
    /// Force direction.
    pub direction: Direction,
}

/// Output sample rate of the study's simulations, Hz.
pub const STUDY_SAMPLE_RATE: f64 = 10_000.0;
/// Time after the pulse over which peaks are taken, s (API.md).
pub const AFTER_PULSE: f64 = 0.150;

/// Results, indexed `[level][duration]`; reductions per duration.
#[derive(Debug, Clone, PartialEq)]
pub struct ActivationResult {
    /// Mean over subjects of the largest |ω|, rad/s.
    pub peak_angular_velocity: Vec<Vec<f64>>,
    /// Mean over subjects of the largest |α|, rad/s².
    pub peak_angular_acceleration: Vec<Vec<f64>>,
    /// Mean over subjects of each subject's `(relaxed − tensed)/relaxed`,
    /// %, for |ω| peaks (positive: activation lowered the peak); NaN where a
    /// relaxed peak is zero.
    pub reduction_velocity: Vec<f64>,
    /// The same for |α| peaks.
    pub reduction_acceleration: Vec<f64>,
}

impl ActivationStudy {
    /// Number of simulations the study runs: each subject at each distinct
    /// duration and each distinct level, relaxed (0) and tensed (1)
    /// included once whether or not they were asked for.
    pub fn simulations(&self) -> usize {
        let plan = Plan::of(self);
        self.subjects.len() * plan.durations.len() * plan.levels.len()
    }
}

/// The distinct simulations of a study per subject: each level and
/// duration once, however often it is listed (a repeat gives the same
/// joints and load, so the same answer).
struct Plan {
    /// Distinct levels, the requested ones first, then 0 and 1 where not
    /// requested.
    levels: Vec<f64>,
    /// For each requested level, its index in `levels`.
    level_of: Vec<usize>,
    /// Indices of levels 0 and 1 in `levels`.
    relaxed: usize,
    tensed: usize,
    /// Distinct durations, in first-listed order.
    durations: Vec<f64>,
    /// For each requested duration, its index in `durations`.
    duration_of: Vec<usize>,
}

impl Plan {
    fn of(study: &ActivationStudy) -> Plan {
        let (mut levels, level_of) = distinct(&study.levels);
        let mut index_of = |x: f64| match levels.iter().position(|&l| l == x) {
            Some(i) => i,
            None => {
                levels.push(x);
                levels.len() - 1
            }
        };
        let (relaxed, tensed) = (index_of(0.0), index_of(1.0));
        let (durations, duration_of) = distinct(&study.durations);
        Plan {
            levels,
            level_of,
            relaxed,
            tensed,
            durations,
            duration_of,
        }
    }
}

/// The distinct values of `xs` (by value, so `-0.0` is `0.0`) in
/// first-seen order, and each entry's index among them.
fn distinct(xs: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut seen = std::collections::HashMap::with_capacity(xs.len());
    let mut values = Vec::new();
    let index = xs
        .iter()
        .map(|&x| {
            // `+ 0.0` turns -0.0 into 0.0, so the two share a key.
            *seen.entry((x + 0.0).to_bits()).or_insert_with(|| {
                values.push(x);
                values.len() - 1
            })
        })
        .collect();
    (values, index)
}

/// Peaks `(|ω|max, |α|max)` of one impact from its start to 150 ms after
/// its end.
fn peaks(
    study: &ActivationStudy,
    joints: JointParams,
    duration: f64,
) -> Result<(f64, f64), SimError> {
    let force =
        ForceProfile::impulse(study.impulse, duration, 0.0, study.direction).map_err(|e| {
            SimError::Integrate(crate::sim::integrate::IntegrateError::Failed {
                t: 0.0,
                reason: e.to_string(),
            })
        })?;
    let spec = ImpactSpec::new(
        Setup::at_rest(study.anatomy, joints, study.initial, study.point),
        force,
        duration + AFTER_PULSE,
        STUDY_SAMPLE_RATE,
    );
    let tr = simulate(&spec, &|| false)?;
    let w = tr
        .angular_velocity
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let a = tr
        .angular_acceleration
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    Ok((w, a))
}

/// Run a study, parallel over simulations; `progress` sees the fraction
/// done after each block and may stop the study (`None`).
pub fn run(
    study: &ActivationStudy,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Option<ActivationResult>, SimError> {
    // Tasks: (subject, distinct level, distinct duration).
    let plan = Plan::of(study);
    let (nl, nd) = (plan.levels.len(), plan.durations.len());
    let tasks: Vec<(usize, usize, usize)> = (0..study.subjects.len())
        .flat_map(|s| (0..nl).flat_map(move |l| (0..nd).map(move |d| (s, l, d))))
        .collect();
    let mut out = vec![(0.0, 0.0); tasks.len()];
    let block = 64;
    for (b, chunk) in tasks.chunks(block).enumerate() {
        if !progress((b * block) as f64 / tasks.len() as f64) {
            return Ok(None);
        }
        let res: Result<Vec<(f64, f64)>, SimError> = chunk
            .par_iter()
            .map(|&(s, l, d)| {
                let pair = &study.subjects[s];
                peaks(
                    study,
                    pair.relaxed.lerp(&pair.tensed, plan.levels[l]),
                    plan.durations[d],
                )
            })
            .collect();
        out[b * block..b * block + chunk.len()].copy_from_slice(&res?);
    }
    let ns = study.subjects.len() as f64;
    let at = |s: usize, l: usize, d: usize| out[(s * nl + l) * nd + d];
    let mean = |l: usize, d: usize, pick: fn((f64, f64)) -> f64| {
        (0..study.subjects.len())
            .map(|s| pick(at(s, l, d)))
            .sum::<f64>()
            / ns
    };
    let reduction = |d: usize, pick: fn((f64, f64)) -> f64| {
        (0..study.subjects.len())
            .map(|s| {
                let (r, t) = (pick(at(s, plan.relaxed, d)), pick(at(s, plan.tensed, d)));
                100.0 * (r - t) / r
            })
            .sum::<f64>()
            / ns
    };
    progress(1.0);
    // Answered per requested entry, repeats included.
    let grid = |pick: fn((f64, f64)) -> f64| {
        plan.level_of
            .iter()
            .map(|&l| plan.duration_of.iter().map(|&d| mean(l, d, pick)).collect())
            .collect()
    };
    let per_duration = |pick: fn((f64, f64)) -> f64| {
        plan.duration_of
            .iter()
            .map(|&d| reduction(d, pick))
            .collect()
    };
    Ok(Some(ActivationResult {
        peak_angular_velocity: grid(|p| p.0),
        peak_angular_acceleration: grid(|p| p.1),
        reduction_velocity: per_duration(|p| p.0),
        reduction_acceleration: per_duration(|p| p.1),
    }))
}
