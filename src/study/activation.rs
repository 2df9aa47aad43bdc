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
    /// Number of simulations the study runs.
    pub fn simulations(&self) -> usize {
        self.subjects.len() * self.durations.len() * (self.levels.len() + 2)
    }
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
    // Tasks: (subject, level index or relaxed/tensed, duration index).
    let nl = study.levels.len();
    let levels: Vec<f64> = study.levels.iter().copied().chain([0.0, 1.0]).collect();
    let tasks: Vec<(usize, usize, usize)> = (0..study.subjects.len())
        .flat_map(|s| {
            (0..levels.len()).flat_map(move |l| (0..study.durations.len()).map(move |d| (s, l, d)))
        })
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
                    pair.relaxed.lerp(&pair.tensed, levels[l]),
                    study.durations[d],
                )
            })
            .collect();
        out[b * block..b * block + chunk.len()].copy_from_slice(&res?);
    }
    let nd = study.durations.len();
    let ns = study.subjects.len() as f64;
    let at = |s: usize, l: usize, d: usize| out[(s * levels.len() + l) * nd + d];
    let mean = |l: usize, d: usize, pick: fn((f64, f64)) -> f64| {
        (0..study.subjects.len())
            .map(|s| pick(at(s, l, d)))
            .sum::<f64>()
            / ns
    };
    let reduction = |d: usize, pick: fn((f64, f64)) -> f64| {
        (0..study.subjects.len())
            .map(|s| {
                let (r, t) = (pick(at(s, nl, d)), pick(at(s, nl + 1, d)));
                100.0 * (r - t) / r
            })
            .sum::<f64>()
            / ns
    };
    progress(1.0);
    Ok(Some(ActivationResult {
        peak_angular_velocity: (0..nl)
            .map(|l| (0..nd).map(|d| mean(l, d, |p| p.0)).collect())
            .collect(),
        peak_angular_acceleration: (0..nl)
            .map(|l| (0..nd).map(|d| mean(l, d, |p| p.1)).collect())
            .collect(),
        reduction_velocity: (0..nd).map(|d| reduction(d, |p| p.0)).collect(),
        reduction_acceleration: (0..nd).map(|d| reduction(d, |p| p.1)).collect(),
    }))
}
