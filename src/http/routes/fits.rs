//! `POST /v1/fits`: fit neck stiffness and damping to measured trials, as
//! a background job (JSON, or multipart with one CSV per trial).

use crate::http::encoding::{JsonOnly, JsonOnlyQuery};
use std::sync::Arc;

use axum::{
    Router,
    extract::{FromRequest, Multipart, Request, State},
    http::header,
    response::Response,
    routing::post,
};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{jobs::JobOut, simulations::ForceSpec};
use crate::{
    fit::{DEFAULT_BOUNDS, FitOptions, FitProblem, Trial, fit_stoppable},
    http::{
        ApiError, ApiResult, AppState,
        extract::{is_json, parse_json},
        types::{
            ConfigurationSpec, Issues, ModelSpec, PointSpec, resolve_direction, resolve_initial,
            resolve_model, resolve_point,
        },
    },
    jobs::Job,
    sim::{Preload, Tolerances, force::MAX_TRACE_SAMPLES},
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/fits", post(submit))
}

/// Most trials in one fit.
pub const MAX_TRIALS: usize = 20;

/// Latest sample time of a trial, s (to within 1 µs: a sum of sampling
/// steps may end an ulp past it). A fit simulates every trial some
/// 2 000 times, each from 0 to its last sample: a laboratory record is
/// 0.5 s, and the head's response to a blow has died out within a few
/// seconds, so a longer span is most likely a unit slip (ms for s), and
/// would keep a worker for many minutes (one 300 s simulation took
/// 0.25 s over HTTP, 2026-12-18; a fit of three such trials runs some
/// 6 000).
pub const MAX_TRIAL_SPAN_S: f64 = 10.0;

/// Largest `seed` a fit takes: 2⁵³ − 1, the largest integer every JSON
/// parser reads exactly (JavaScript's numbers are doubles), so the seed a
/// client sends is the seed the answer echoes.
pub const MAX_SEED: u64 = (1 << 53) - 1;

/// Measured response of one trial.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a measurement object: {"t": [...], "angular_velocity": [...]}"#
)]
pub struct MeasuredSpec {
    /// Sample times, s, strictly increasing, ≥ 0, the last at most 10 s.
    pub t: Vec<f64>,
    /// Head angular velocity, rad/s (positive = extension).
    pub angular_velocity: Vec<f64>,
}

/// One trial: the load and the measured response.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitTrialSpec {
    /// The load (as in `/v1/simulations`).
    pub force: ForceSpec,
    /// Force direction for half_sine/impulse (default `[-1, 0]`).
    pub direction: Option<[f64; 2]>,
    /// The measurement.
    pub measured: MeasuredSpec,
}

/// Search bounds.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BoundsSpec {
    /// Stiffness bounds `[lo, hi]`, N·m/rad (default `[0, 1000]`; `hi` at
    /// most 1e9, as any joint value).
    pub k: Option<[f64; 2]>,
    /// Damping bounds `[lo, hi]`, N·m·s/rad (default `[0, 30]`; `hi` at
    /// most 1e9).
    pub b: Option<[f64; 2]>,
}

/// Optimiser budget (optional).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitOptionsSpec {
    /// Candidates per generation, 8–256 (default 32).
    pub population: Option<i64>,
    /// Most generations, 1–1000 (default 30).
    pub generations: Option<i64>,
    /// Further starts of the local stage, 0–32: the best candidates of the
    /// initial population, each refined by Levenberg–Marquardt as the
    /// global stage's best is; the lowest cost wins, and the other minima
    /// reached are reported (`other_minima`). Default: one per 120
    /// evaluations the global stage may spend (`population ×
    /// (generations + 1)`), at most 8 — 8 at the default budget, 1 at
    /// population 16 over 12 generations — since a start costs about 130
    /// evaluations and a small budget is chosen to be cheap.
    pub local_starts: Option<i64>,
}

/// Request of `POST /v1/fits`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitRequest {
    /// The model (default `{"preset": "human"}`).
    pub model: Option<ModelSpec>,
    /// Point of application of every load (default the head CoM).
    pub point: Option<PointSpec>,
    /// Posture at the start of every trial (default upright).
    pub initial: Option<ConfigurationSpec>,
    /// Trials of one activation level, 1–20.
    pub trials: Vec<FitTrialSpec>,
    /// Search bounds.
    pub bounds: Option<BoundsSpec>,
    /// Seed of the global stage (default 1): the same request and seed give
    /// the same result. An integer from 0 to 2⁵³ − 1 = 9 007 199 254 740 991,
    /// so that it reads exactly in every JSON parser (JavaScript's numbers
    /// are doubles) and the answer's `seed` is the one sent.
    #[schema(maximum = 9_007_199_254_740_991_u64)]
    pub seed: Option<u64>,
    /// Hold the initial posture against gravity (default true).
    pub gravity_preload: Option<bool>,
    /// Optimiser budget.
    pub options: Option<FitOptionsSpec>,
}

/// Validate a fit request into a problem and options.
pub fn prepare(req: &FitRequest, max_samples: usize) -> ApiResult<(FitProblem, FitOptions)> {
    let mut issues = Issues::default();
    let model = resolve_model(&req.model, &mut issues);
    let initial = resolve_initial(&req.initial, "/initial", &mut issues);
    if req.trials.is_empty() {
        issues.push("/trials", "needs at least one trial");
    }
    if req.trials.len() > MAX_TRIALS {
        issues.push(
            "/trials",
            format!("{} trials; at most {MAX_TRIALS}", req.trials.len()),
        );
    }
    // A trace force holds at most `MAX_TRACE_SAMPLES`, and a CSV trial's
    // force has the measurement's times: the measurement is held to the
    // smaller limit, so it is the one a too-long CSV trial is told of.
    let (max_samples, limit) = if max_samples > MAX_TRACE_SAMPLES {
        (MAX_TRACE_SAMPLES, "a trace force's")
    } else {
        (max_samples, "--max-samples")
    };
    let mut trials = Vec::new();
    for (i, tr) in req.trials.iter().enumerate().take(MAX_TRIALS) {
        let base = format!("/trials/{i}");
        let dir = resolve_direction(tr.direction, &format!("{base}/direction"), &mut issues);
        super::simulations::check_direction_used(
            tr.direction,
            &tr.force,
            &format!("{base}/direction"),
            &mut issues,
        );
        let force = tr.force.resolve(&format!("{base}/force"), dir, &mut issues);
        let m = &tr.measured;
        let n = m.t.len();
        let mut ok = true;
        if n < 2 {
            issues.push(format!("{base}/measured/t"), "needs at least 2 samples");
            ok = false;
        } else if n > max_samples {
            issues.push(
                format!("{base}/measured/t"),
                format!("{n} samples exceed the limit of {max_samples} ({limit})"),
            );
            ok = false;
        } else if let Some(k) = m.t.iter().position(|x| !x.is_finite() || *x < 0.0) {
            issues.push(
                format!("{base}/measured/t/{k}"),
                "must be a finite, non-negative time",
            );
            ok = false;
        } else if let Some(k) = m.t.windows(2).position(|w| w[1] <= w[0]) {
            issues.push(
                format!("{base}/measured/t/{}", k + 1),
                "times must be strictly increasing",
            );
            ok = false;
        } else if m.t[n - 1] > MAX_TRIAL_SPAN_S + 1e-6 {
            issues.push(
                format!("{base}/measured/t/{}", n - 1),
                format!(
                    "the last sample is at {} s; a fit's trial ends by {MAX_TRIAL_SPAN_S} s (are \
                     the times in ms?)",
                    crate::model::shown(m.t[n - 1])
                ),
            );
            ok = false;
        }
        if m.angular_velocity.len() != n {
            issues.push(
                format!("{base}/measured/angular_velocity"),
                format!("has {} samples but t has {n}", m.angular_velocity.len()),
            );
            ok = false;
        } else if let Some(k) = m.angular_velocity.iter().position(|x| !x.is_finite()) {
            issues.push(
                format!("{base}/measured/angular_velocity/{k}"),
                "must be a finite number",
            );
            ok = false;
        } else if n >= 2 && m.angular_velocity.iter().all(|x| *x == 0.0) {
            issues.push(
                format!("{base}/measured/angular_velocity"),
                "is all zero: VAF is undefined",
            );
            ok = false;
        }
        // A zero load leaves a held head still whatever the joints: every
        // candidate fits equally badly, and the "fit" is a random one.
        let held = req.gravity_preload.unwrap_or(true)
            || model.as_ref().is_some_and(|m| m.anatomy.g() == 0.0);
        if let Some(f) = &force
            && held
            && f.is_zero()
        {
            issues.push(
                format!("{base}/force"),
                "is zero at every sample: the head, held in its posture by the preload, stays still whatever the \
                 joints, so there is nothing to fit",
            );
            ok = false;
        }
        if let (Some(f), true) = (&force, ok) {
            let end = m.t[n - 1];
            super::simulations::check_load_acts(f, &format!("{base}/force"), end, &mut issues);
        }
        if let (Some(force), true) = (force, ok) {
            trials.push(Trial {
                force,
                t: m.t.clone(),
                omega: m.angular_velocity.clone(),
            });
        }
    }
    let (mut lower, mut upper) = DEFAULT_BOUNDS;
    if let Some(b) = &req.bounds {
        for (name, v, idx) in [("k", b.k, [0usize, 1]), ("b", b.b, [2, 3])] {
            if let Some([lo, hi]) = v {
                if !lo.is_finite() || !hi.is_finite() || lo < 0.0 {
                    issues.push(format!("/bounds/{name}"), "must be finite and non-negative");
                } else if let Some(m) = crate::model::too_large(hi) {
                    issues.push(format!("/bounds/{name}"), m);
                } else if lo > hi {
                    issues.push(
                        format!("/bounds/{name}"),
                        format!(
                            "lower bound {} exceeds upper bound {}",
                            crate::model::shown(lo),
                            crate::model::shown(hi)
                        ),
                    );
                } else {
                    for i in idx {
                        lower[i] = lo;
                        upper[i] = hi;
                    }
                }
            }
        }
    }
    if let Some(seed) = req.seed.filter(|&x| x > MAX_SEED) {
        issues.push(
            "/seed",
            format!(
                "{seed} is over 2^53 - 1 = {MAX_SEED}: larger integers do not read exactly in every JSON parser \
                 (JavaScript's numbers are doubles), so the seed echoed back could differ from the one sent"
            ),
        );
    }
    let mut options = FitOptions {
        seed: req.seed.unwrap_or(1),
        ..FitOptions::default()
    };
    if let Some(o) = &req.options {
        if let Some(p) = o.population {
            if (8..=256).contains(&p) {
                options.population = p as usize;
            } else {
                issues.push("/options/population", "must be 8 to 256");
            }
        }
        if let Some(g) = o.generations {
            if (1..=1000).contains(&g) {
                options.generations = g as usize;
            } else {
                issues.push("/options/generations", "must be 1 to 1000");
            }
        }
        match o.local_starts {
            Some(k) if (0..=32).contains(&k) => options.local_starts = k as usize,
            Some(_) => issues.push("/options/local_starts", "must be 0 to 32"),
            None => {
                options.local_starts =
                    FitOptions::default_local_starts(options.population, options.generations)
            }
        }
    }
    let Some(model) = model else {
        return issues.finish(None);
    };
    let point = resolve_point(&req.point, "/point", &model, &mut issues);
    issues.finish(Some(()))?;
    let (Some(initial), Some(point)) = (initial, point) else {
        return Err(ApiError::internal("fit validation incomplete"));
    };
    Ok((
        FitProblem {
            anatomy: model.anatomy,
            initial,
            point,
            preload: if req.gravity_preload.unwrap_or(true) {
                Preload::Gravity
            } else {
                Preload::None
            },
            trials,
            lower,
            upper,
            tolerances: Tolerances::default(),
        },
        options,
    ))
}

/// One parameter of a fit result.
#[derive(Debug, Serialize, ToSchema)]
pub struct ParameterOut {
    /// `k_c7`, `k_oc`, `b_c7` or `b_oc`.
    pub name: String,
    /// Best value (N·m/rad or N·m·s/rad).
    pub value: f64,
    /// Approximate 95 % interval `[lo, hi]`, clipped to the bounds: the
    /// values at which the cost, minimised over the other three
    /// parameters, has risen by `χ²₁(0.95) σ² N/N_eff` (`σ²` the residual
    /// variance, `N/N_eff` the variance inflation of autocorrelated
    /// residuals, from their lag-1 autocorrelation). A profile follows the
    /// valley along which stiffness and damping trade off, so the interval
    /// may be asymmetric. On synthetic laboratory data at 40 dB, 79 of 80
    /// such intervals held the truth, and their width matched the
    /// estimates' spread to 0.93–1.29× before any was widened (below;
    /// widened ones, the hull of two regions, are wider). No interval is
    /// narrower than the
    /// largest shift of the optimum the integrator's own error could
    /// cause (`integration_error_rms`; see `intervals`). The profile is
    /// searched outwards from the optimum and can miss a second dip: where
    /// a local start found a point whose cost is within that rise of the
    /// optimum's, the interval is widened to hold it, and about another
    /// minimum so found (`other_minima`) its own region's ends are
    /// searched the same way (where `intervals` is `profile`) and held too
    /// (`widened`). A widened interval
    /// is the hull of both regions: values between them may fit worse.
    /// It depends on the local starts (`options.local_starts`; none with
    /// 0).
    pub interval: [f64; 2],
    /// Whether the data determine it: the interval is narrower than the
    /// value's magnitude (±50 % when symmetric). A value at 0 never is;
    /// read its interval.
    pub determined: bool,
    /// Whether `interval` was widened beyond the profile's ends: to hold a
    /// point a local start reached within the cost rise (not necessarily
    /// one listed in `other_minima`) or, where `intervals` is `profile`,
    /// the region about a listed minimum within it (see `interval`).
    pub widened: bool,
}

/// Result of a fit job.
#[derive(Debug, Serialize, ToSchema)]
pub struct FitResultOut {
    /// Best joint parameters.
    pub joints: super::presets::JointsOut,
    /// VAF of each trial, %.
    pub vaf: Vec<f64>,
    /// Mean VAF, %.
    pub mean_vaf: f64,
    /// `Σ (ω_sim − ω_exp)²` over all trials, (rad/s)².
    pub cost: f64,
    /// Objective evaluations (each simulates every trial), the intervals'
    /// included.
    pub evaluations: usize,
    /// Of `evaluations`, those spent on the intervals (the Jacobian, the
    /// finer re-simulation, the profiles, the searches about other
    /// minima).
    pub interval_evaluations: usize,
    /// Generations of the global stage.
    pub generations: usize,
    /// Wall time of the fit, s.
    pub elapsed_s: f64,
    /// Parameters with intervals and determinacy.
    pub parameters: Vec<ParameterOut>,
    /// Seed used (at most 2⁵³ − 1).
    #[schema(maximum = 9_007_199_254_740_991_u64)]
    pub seed: u64,
    /// Method.
    pub method: String,
    /// Model choices of every trial's simulation.
    pub settings: crate::http::types::ModelChoices,
    /// How the intervals were found: `profile`, by profiling the cost (see
    /// `parameters[].interval`); `integration_error`, where the
    /// Gauss–Newton half-width is under 10× the largest shift the
    /// integrator's own error could cause (residuals with an RMS under
    /// about 5·√N_eff times `integration_error_rms`, `N_eff` the effective
    /// sample count: noise-free synthetic data), so that a profile's cost
    /// differences would be within the integrator's reach: the
    /// Gauss–Newton intervals, widened to that shift; or `bounds`, where
    /// none could be found (at most 4 samples that the parameters move,
    /// for the 4 parameters; a sample at rest at t = 0 is not one): every
    /// interval is the bounds, none determined.
    pub intervals: IntervalBasis,
    /// RMS over every sample of the integrator's error in the angular
    /// velocity at the optimum, rad/s: the change when the trials are
    /// re-simulated at 1/100 of the tolerances. `null` if that
    /// re-simulation failed or `intervals` is `bounds` (no floor was then
    /// applied; nor is one where `JᵀJ` is singular).
    pub integration_error_rms: Option<f64>,
    /// The rise of `cost` above the optimum's that bounds a profiled
    /// interval, (rad/s)²: `χ²₁(0.95) σ² N/N_eff` (see
    /// `parameters[].interval`; where `intervals` is `integration_error`
    /// the same figure, though the intervals are then the Gauss–Newton
    /// ones at the floor); `null` where `intervals` is `bounds`. An entry
    /// of `other_minima` within it of `cost` fits the data about as well
    /// as the optimum.
    pub interval_cost_rise: Option<f64>,
    /// Starts of the local stage run: the global stage's best and the
    /// further ones (`options.local_starts`, by default one per 120
    /// evaluations of the global stage's budget and at most 8; at most the
    /// population's candidates that simulated).
    #[schema(minimum = 1)]
    pub local_starts: usize,
    /// Other local minima those starts reached, lowest cost first: each
    /// where Levenberg–Marquardt converged, not at a corner of the bounds
    /// (every parameter on one), outside the optimum's intervals in some
    /// parameter (a minimum inside all four is not told apart from the
    /// optimum's), and distinct from the optimum and from each other (by
    /// more than 0.1 % plus 1e-8 of the bounds' span in some parameter).
    /// One whose `cost` is within `interval_cost_rise` of the optimum's
    /// fits the data about as well: the intervals are widened to hold it
    /// and, where `intervals` is `profile`, its region
    /// (`parameters[].widened`). "Outside" is judged against the intervals
    /// before that widening. Always empty where `intervals` is `bounds`.
    pub other_minima: Vec<OtherMinimumOut>,
}

/// A local minimum other than the fit's optimum.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct OtherMinimumOut {
    /// Its joint parameters.
    pub joints: super::presets::JointsOut,
    /// Its `Σ (ω_sim − ω_exp)²` over all trials, (rad/s)².
    pub cost: f64,
}

/// How a fit's intervals were found.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum IntervalBasis {
    /// Profiles of the cost.
    Profile,
    /// Gauss–Newton at the integration error's floor.
    IntegrationError,
    /// The bounds: no interval could be found.
    Bounds,
}

impl From<crate::fit::IntervalBasis> for IntervalBasis {
    fn from(b: crate::fit::IntervalBasis) -> Self {
        match b {
            crate::fit::IntervalBasis::Profile => IntervalBasis::Profile,
            crate::fit::IntervalBasis::IntegrationError => IntervalBasis::IntegrationError,
            crate::fit::IntervalBasis::Bounds => IntervalBasis::Bounds,
        }
    }
}

/// Run a stored `fit` job.
pub fn run_job(
    job: &Job,
    max_samples: usize,
    progress: &mut dyn FnMut(f64) -> bool,
    stopped: &(dyn Fn() -> bool + Sync),
) -> Result<String, String> {
    {
        let req: FitRequest = serde_json::from_str(&job.request)
            .map_err(|e| format!("stored request unreadable: {e}"))?;
        let (problem, options) = prepare(&req, max_samples).map_err(|e| e.problem().detail)?;
        let started = std::time::Instant::now();
        let r = fit_stoppable(&problem, options, progress, stopped).map_err(|e| e.to_string())?;
        let names = ["k_c7", "k_oc", "b_c7", "b_oc"];
        let out = FitResultOut {
            joints: r.joints.into(),
            vaf: r.vaf,
            mean_vaf: r.mean_vaf,
            cost: r.cost,
            evaluations: r.evaluations,
            interval_evaluations: r.interval_evaluations,
            generations: r.generations,
            elapsed_s: started.elapsed().as_secs_f64(),
            parameters: r
                .parameters
                .iter()
                .zip(names)
                .map(|(p, n)| ParameterOut {
                    name: n.into(),
                    value: p.value,
                    interval: p.interval,
                    determined: p.determined,
                    widened: p.widened,
                })
                .collect(),
            seed: options.seed,
            method: format!(
                "differential evolution (DE/rand/1/bin, seeded) then Levenberg–Marquardt from \
                 its best{}; {}",
                match r.local_starts - 1 {
                    0 => String::new(),
                    1 => " and from the initial population's best".to_string(),
                    k => format!(" and from the initial population's {k} best"),
                },
                match r.basis {
                    crate::fit::IntervalBasis::Profile => {
                        "intervals by profiling the cost, none narrower than the integration \
                         error's reach"
                    }
                    crate::fit::IntervalBasis::IntegrationError => {
                        "Gauss–Newton intervals widened to the integration error's reach (the \
                         residuals are within it)"
                    }
                    crate::fit::IntervalBasis::Bounds => {
                        "no intervals (at most 4 samples that the parameters move)"
                    }
                }
            ),
            settings: crate::http::types::ModelChoices::new(
                &problem.anatomy,
                problem.preload,
                &problem.point,
                &problem.initial,
            ),
            intervals: r.basis.into(),
            integration_error_rms: r.integration_error,
            interval_cost_rise: r.interval_rise,
            local_starts: r.local_starts,
            other_minima: r
                .other_minima
                .iter()
                .map(|m| OtherMinimumOut {
                    joints: m.joints.into(),
                    cost: m.cost,
                })
                .collect(),
        };
        serde_json::to_string(&out).map_err(|e| e.to_string())
    }
}

/// Parse one trial CSV (`t,force_x,force_y,angular_velocity`), with the
/// file line of each sample (for [`csv_fields`]).
fn trial_csv(i: usize, bytes: &[u8]) -> ApiResult<(FitTrialSpec, Vec<u64>)> {
    let base = format!("/trials/{i}");
    let (mut rdr, sep, mut at) = crate::http::csv_upload::reader(bytes);
    let headers = rdr
        .headers()
        .map_err(|e| ApiError::malformed(format!("trial {i} CSV header: {e}")))?
        .clone();
    if let Some(twice) = crate::http::csv_upload::repeated_column(&headers) {
        return Err(crate::http::csv_upload::repeated_column_error(&base, twice));
    }
    let need = ["t", "force_x", "force_y", "angular_velocity"];
    let mut idx = [0usize; 4];
    for (k, name) in need.iter().enumerate() {
        idx[k] = headers.iter().position(|h| h == *name).ok_or_else(|| {
            ApiError::invalid_field(
                format!("{base}/{name}"),
                format!(
                    "the CSV lacks the `{name}` column (needs {})",
                    need.join(",")
                ),
            )
        })?;
    }
    let mut cols: [Vec<f64>; 4] = Default::default();
    let mut lines = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| ApiError::malformed(format!("trial {i}: {e}")))?;
        let line = at.of(&rec);
        let row = lines.len();
        if !crate::http::csv_upload::row_cells(sep, &headers, &rec, line, &base, row)? {
            continue;
        }
        for k in 0..4 {
            let v = crate::http::csv_upload::number(rec.get(idx[k]).unwrap_or(""), line)
                .map_err(|m| ApiError::invalid_field(format!("{base}/{}/{row}", need[k]), m))?;
            cols[k].push(v);
        }
        lines.push(line);
    }
    let [t, fx, fy, w] = cols;
    let trial = FitTrialSpec {
        force: ForceSpec {
            kind: super::simulations::ForceType::Trace,
            peak: None,
            impulse: None,
            duration: None,
            start: None,
            t: Some(t.clone()),
            fx: Some(fx),
            fy: Some(fy),
        },
        direction: None,
        measured: MeasuredSpec {
            t,
            angular_velocity: w,
        },
    };
    Ok((trial, lines))
}

/// A fit request's field errors as a multipart upload names them: a
/// trial's CSV column (`/trials/0/t/5`, the file line of that sample in
/// the message, `lines[0][5]`) rather than the JSON object it became
/// (`/trials/0/measured/t/5`, the trace force's `/trials/0/force/t`,
/// `/trials/0/force` for both force columns). The trace force's times are
/// the measurement's, so the force's error on them is dropped where the
/// measurement's times have one (the same fault: too few or too many
/// samples, out of order, negative). Other fields (`/trials`, those of the
/// `settings` part) are unchanged.
fn csv_fields(
    errors: Vec<crate::http::error::FieldError>,
    lines: &[Vec<u64>],
) -> Vec<crate::http::error::FieldError> {
    use crate::http::error::FieldError;
    /// Where a renamed error came from.
    #[derive(PartialEq)]
    enum Origin {
        /// Not a trial's column: unchanged.
        Other,
        /// The trace force's times.
        ForceTimes,
        /// A column (the measurement's, or a force component).
        Column,
        /// The force as a whole (both force columns), zero at every sample.
        ZeroLoad,
    }
    let renamed: Vec<(FieldError, Origin, String)> = errors
        .into_iter()
        .map(|e| {
            let Some((i, rest)) = e
                .field
                .strip_prefix("/trials/")
                .and_then(|r| r.split_once('/'))
            else {
                return (e, Origin::Other, String::new());
            };
            let mut parts = rest.splitn(3, '/');
            let (column, from) = match (parts.next(), parts.next()) {
                (Some("measured"), Some("t")) => ("t", Origin::Column),
                (Some("force"), Some("t")) => ("t", Origin::ForceTimes),
                (Some("measured"), Some("angular_velocity")) => {
                    ("angular_velocity", Origin::Column)
                }
                (Some("force"), Some("fx")) => ("force_x", Origin::Column),
                (Some("force"), Some("fy")) => ("force_y", Origin::Column),
                (Some("force"), None) => {
                    let field = format!("/trials/{i}/force_x");
                    let message = format!("force_x and force_y: {}", e.message);
                    return (
                        FieldError { field, message },
                        Origin::ZeroLoad,
                        String::new(),
                    );
                }
                _ => return (e, Origin::Other, String::new()),
            };
            let key = format!("/trials/{i}/{column}");
            let line = |k: usize| {
                let at = i.parse::<usize>().ok().and_then(|i| lines.get(i)?.get(k));
                at.map_or_else(|| format!("sample {k}"), |l| format!("CSV line {l}"))
            };
            match parts.next().map(str::parse::<usize>) {
                Some(Ok(k)) => (
                    FieldError {
                        field: format!("{key}/{k}"),
                        message: format!("{}: {}", line(k), e.message),
                    },
                    from,
                    key,
                ),
                Some(Err(_)) => (e, Origin::Other, String::new()),
                None => (
                    FieldError {
                        field: key.clone(),
                        message: e.message,
                    },
                    from,
                    key,
                ),
            }
        })
        .collect();
    let mut out: Vec<FieldError> = Vec::with_capacity(renamed.len());
    for (e, from, key) in &renamed {
        // The measurement's times said it.
        let drop = *from == Origin::ForceTimes
            && renamed
                .iter()
                .any(|(_, f, k)| *f == Origin::Column && k == key);
        if !drop && !out.contains(e) {
            out.push(e.clone());
        }
    }
    out
}

/// The request, and for a multipart upload each trial CSV's file lines
/// (for [`csv_fields`]).
async fn read_request(
    state: &AppState,
    req: Request,
) -> ApiResult<(FitRequest, Option<Vec<Vec<u64>>>)> {
    let ct = req.headers().get(header::CONTENT_TYPE).cloned();
    let is_multipart = ct
        .as_ref()
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.to_ascii_lowercase().starts_with("multipart/form-data"));
    let limit = state.limits.max_body_bytes;
    // Before the media type: a compressed body's 415 says so, whatever
    // its Content-Type.
    crate::http::extract::identity_encoded(req.headers())?;
    if is_multipart {
        let mut mp = Multipart::from_request(req, state)
            .await
            .map_err(|e| ApiError::malformed(e.body_text()))?;
        let mut trials = Vec::new();
        let mut lines = Vec::new();
        let mut settings: Option<axum::body::Bytes> = None;
        while let Some(field) = mp
            .next_field()
            .await
            .map_err(|e| match e.status().as_u16() {
                413 => ApiError::too_large(limit),
                _ => ApiError::malformed(format!("multipart: {}", e.body_text())),
            })?
        {
            let name = field.name().unwrap_or("").to_string();
            let data = field.bytes().await.map_err(|e| match e.status().as_u16() {
                413 => ApiError::too_large(limit),
                _ => ApiError::malformed(format!("multipart: {}", e.body_text())),
            })?;
            match name.as_str() {
                "trial" => {
                    let (trial, at) = trial_csv(trials.len(), &data)?;
                    trials.push(trial);
                    lines.push(at);
                }
                "settings" if settings.is_some() => {
                    return Err(ApiError::invalid_field(
                        "/settings",
                        "given twice; send one `settings` part",
                    ));
                }
                "settings" => settings = Some(data),
                other => {
                    return Err(ApiError::invalid_field(
                        format!("/{other}"),
                        "unknown part; expected `trial` (CSV) or `settings` (JSON)",
                    ));
                }
            }
        }
        Ok((
            with_trials(settings.as_deref().unwrap_or(b"{}"), &trials)?,
            Some(lines),
        ))
    } else if is_json(ct.as_ref()) {
        Ok((
            parse_json(&crate::http::extract::body_bytes(req, state).await?)?,
            None,
        ))
    } else {
        Err(ApiError::unsupported_media_type(
            "expected `application/json` or `multipart/form-data`",
        ))
    }
}

/// The fit request of a multipart upload: the `settings` part's JSON
/// object with the `trial` parts' trials spliced in as its `trials`, read
/// as a JSON body is (the same field names, including inside the object,
/// and a key given twice refused at its field).
fn with_trials(settings: &[u8], trials: &[FitTrialSpec]) -> ApiResult<FitRequest> {
    let v: serde_json::Value = if crate::http::extract::is_array(settings) {
        serde_json::Value::Null
    } else {
        parse_json(settings).map_err(|e| e.in_part("settings"))?
    };
    let Some(obj) = v.as_object() else {
        return Err(ApiError::invalid_field(
            "/settings",
            "the settings part must be a JSON object",
        ));
    };
    if obj.contains_key("trials") {
        return Err(ApiError::invalid_field(
            "/trials",
            "give trials as `trial` parts, not in settings",
        ));
    }
    // `settings` parsed as an object: its first non-blank byte is `{`.
    let open = settings
        .iter()
        .position(|b| *b == b'{')
        .ok_or_else(|| ApiError::internal("settings object without `{`"))?;
    let mut body = b"{\"trials\":".to_vec();
    serde_json::to_writer(&mut body, trials).map_err(ApiError::internal)?;
    if !obj.is_empty() {
        body.push(b',');
    }
    body.extend_from_slice(&settings[open + 1..]);
    parse_json(&body)
}

/// Submit a fit; answers 202 with the job and its `Location`.
#[utoipa::path(post, path = "/v1/fits", tag = "jobs",
    request_body(
        description = "JSON, or `multipart/form-data` with one part named `trial` per CSV file (columns `t,force_x,force_y,angular_velocity`, separated by commas, tabs or semicolons as the header row is, numbers with a decimal point; the force columns become a trace force) and an optional part `settings` holding the JSON fields other than `trials`. Errors in a CSV part name its column (`/trials/0/angular_velocity`; `force_x` for both force columns) and the cell where one is at fault (`/trials/0/t/5`, the message giving the file's line, blank lines and the header counted).",
        content((FitRequest = "application/json"), (String = "multipart/form-data"))
    ),
    params(JsonOnlyQuery),
    responses(
        (status = 202, description = "Queued; poll `Location` (`GET /v1/jobs/{id}`)", body = JobOut,
         headers(("Location" = String, description = "The job's URL"))),
        (status = 400, description = "Body not parseable", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type not JSON or multipart, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values; `errors` names each field", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job queue is full; retry after `Retry-After` seconds", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn submit(
    State(state): State<AppState>,
    _: JsonOnly,
    req: Request,
) -> ApiResult<Response> {
    let (fit_req, csv_lines) = read_request(&state, req).await?;
    let max = state.limits.max_samples;
    let pool: Arc<crate::jobs::Pool> = state.pool.clone();
    state
        .blocking(move || {
            prepare(&fit_req, max).map_err(|e| match &csv_lines {
                Some(lines) => e.rename_fields(|errors| csv_fields(errors, lines)),
                None => e,
            })?;
            let text = serde_json::to_string(&fit_req).map_err(ApiError::internal)?;
            super::jobs::accepted(&pool, "fit", &text)
        })
        .await
}

#[cfg(test)]
mod tests {
    use super::csv_fields;
    use crate::http::error::FieldError;

    fn errors(list: &[(&str, &str)]) -> Vec<FieldError> {
        list.iter()
            .map(|(f, m)| FieldError {
                field: f.to_string(),
                message: m.to_string(),
            })
            .collect()
    }

    /// Each fault `prepare` finds in a CSV trial, named once, as the CSV
    /// has it; the trace force's twin of a time fault dropped, another
    /// trial's and the request's own errors kept.
    #[test]
    fn csv_errors_are_named_by_column_and_row_once() {
        type Fields<'a> = &'a [(&'a str, &'a str)];
        let cases: [(Fields, Fields); 6] = [
            (
                &[
                    ("/trials/0/force/t", "needs at least 2 samples"),
                    ("/trials/0/measured/t", "needs at least 2 samples"),
                ],
                &[("/trials/0/t", "needs at least 2 samples")],
            ),
            (
                &[
                    ("/trials/2/force/t", "has 1000001 samples; at most 1000000"),
                    ("/trials/2/measured/t", "1000001 samples exceed the limit"),
                ],
                &[("/trials/2/t", "1000001 samples exceed the limit")],
            ),
            (
                &[
                    ("/trials", "21 trials; at most 20"),
                    (
                        "/trials/1/force/t",
                        "must be strictly increasing (sample 5 ≤ sample 4)",
                    ),
                    (
                        "/trials/1/measured/t/5",
                        "times must be strictly increasing",
                    ),
                    ("/trials/10/force/t", "must start at or after 0 s"),
                ],
                &[
                    ("/trials", "21 trials; at most 20"),
                    (
                        "/trials/1/t/5",
                        "CSV line 9: times must be strictly increasing",
                    ),
                    ("/trials/10/t", "must start at or after 0 s"),
                ],
            ),
            (
                &[(
                    "/trials/0/measured/angular_velocity",
                    "is all zero: VAF is undefined",
                )],
                &[(
                    "/trials/0/angular_velocity",
                    "is all zero: VAF is undefined",
                )],
            ),
            (
                &[("/trials/3/force", "is zero at every sample")],
                &[(
                    "/trials/3/force_x",
                    "force_x and force_y: is zero at every sample",
                )],
            ),
            (
                &[
                    ("/bounds/k", "lower above upper"),
                    ("/options/population", "must be 8 to 256"),
                ],
                &[
                    ("/bounds/k", "lower above upper"),
                    ("/options/population", "must be 8 to 256"),
                ],
            ),
        ];
        // Trial 1 has two blank lines before its sixth sample.
        let lines = [vec![], vec![2, 3, 4, 5, 6, 9]];
        for (given, named) in cases {
            assert_eq!(
                csv_fields(errors(given), &lines),
                errors(named),
                "{given:?}"
            );
        }
        // A cell of a trial whose lines are unknown is named by its index.
        assert_eq!(
            csv_fields(errors(&[("/trials/4/measured/t/3", "bad")]), &lines),
            errors(&[("/trials/4/t/3", "sample 3: bad")])
        );
    }
}
