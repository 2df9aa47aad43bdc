//! `POST /v1/studies/activation` (paper Fig. 5a/b); large studies become
//! `activation_study` jobs.

use crate::http::encoding::{JsonOnly, JsonOnlyQuery};
use std::collections::{HashMap, hash_map::Entry};

use axum::{
    Json, Router,
    extract::State,
    response::{IntoResponse, Response},
    routing::post,
};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::jobs::JobOut;
use crate::{
    http::{
        ApiError, ApiResult, AppState,
        extract::ApiJson,
        types::{
            ConfigurationSpec, Issues, JointsSpec, ModelSpec, PointSpec, resolve_direction,
            resolve_initial, resolve_model, resolve_point,
        },
    },
    jobs::Job,
    model::Subject,
    study::activation::{ActivationStudy, SubjectPair, run},
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/studies/activation", post(activation))
}

/// Studies with more simulations than this run as jobs.
pub const MAX_SYNC_SIMULATIONS: usize = 200;
/// Most simulations of one study.
pub const MAX_SIMULATIONS: usize = 20_000;

/// Request of `POST /v1/studies/activation`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ActivationRequest {
    /// The model (default `{"preset": "human"}`).
    pub model: Option<ModelSpec>,
    /// Subjects: numbers 1–5 of Table II, or `{"relaxed": <joints>,
    /// "tensed": <joints>}` pairs, each side explicit values or
    /// `{"subject", "activation"}` (default: all five), each once (a
    /// repeat would count twice in the means).
    #[schema(value_type = Option<Vec<SubjectEntry>>)]
    pub subjects: Option<Vec<serde_json::Value>>,
    /// Impulse of every impact, N·s (> 0; with each duration, the
    /// half-sine's peak `π·impulse / (2·duration)` at most 1e9 N).
    pub impulse: f64,
    /// Impact durations, s (1–100 of them, each in (0, 1]).
    pub durations: Vec<f64>,
    /// Activation levels in [0, 1] (default `[0, 1]`; at most 21).
    pub levels: Option<Vec<f64>>,
    /// Point of application (default the head CoM).
    pub point: Option<PointSpec>,
    /// Posture before impact (default upright).
    pub initial: Option<ConfigurationSpec>,
    /// Force direction (default `[-1, 0]`).
    pub direction: Option<[f64; 2]>,
}

/// One entry of a study's `subjects`: a subject of paper Table II, or a
/// pair of joints.
// For the API document only: the request reads each entry by hand, so a
// problem inside a pair is named at its own field, not as "no variant
// matched".
#[derive(Serialize, ToSchema)]
#[serde(untagged)]
#[allow(dead_code)]
enum SubjectEntry {
    /// A subject of paper Table II, 1 to 5, relaxed and tensed as fitted.
    Number(i64),
    /// A pair of joints to interpolate between.
    Pair(SubjectPairSpec),
}

/// The two ends of a study's activation levels for one subject.
#[derive(Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct SubjectPairSpec {
    /// The joints at activation level 0.
    relaxed: JointsSpec,
    /// The joints at activation level 1.
    tensed: JointsSpec,
}

/// Response of `POST /v1/studies/activation` (and the job's result).
#[derive(Debug, Serialize, ToSchema)]
pub struct ActivationResponse {
    /// Durations, s.
    pub durations: Vec<f64>,
    /// Activation levels.
    pub levels: Vec<f64>,
    /// `[level][duration]`: mean over subjects of the largest |ω| from the
    /// impact's start to 150 ms after its end, rad/s.
    pub peak_angular_velocity: Vec<Vec<f64>>,
    /// `[level][duration]`: the same for |α|, rad/s².
    pub peak_angular_acceleration: Vec<Vec<f64>>,
    /// Per duration: mean over subjects of each subject's relaxed → tensed
    /// (activation 0 → 1, whatever `levels` holds) reduction of the |ω|
    /// peak, % (positive: activation lowered it);
    /// `null` where a relaxed peak is zero (an impulse too small to move
    /// the head in floating point), so the ratio is undefined.
    pub reduction_velocity: Vec<Option<f64>>,
    /// The same for |α|, %.
    pub reduction_acceleration: Vec<Option<f64>>,
    /// Subjects used.
    pub subjects: usize,
    /// Simulations run.
    pub simulations: usize,
    /// Model choices of every simulation (the preload always holds the
    /// initial posture; 10 kHz samples, to 150 ms after each pulse).
    pub settings: crate::http::types::ModelChoices,
}

/// The subjects of a study, each once, with the index of the list entry
/// each was first given at.
#[derive(Default)]
struct Distinct {
    pairs: Vec<SubjectPair>,
    /// Bits of each pair's eight joint values → its list index: a lookup,
    /// so a list of many explicit pairs costs linear time (a scan of the
    /// pairs so far took 7.6 s for 80 000 of them).
    seen: HashMap<[u64; 8], usize>,
}

impl Distinct {
    /// Add subject `i` of the list, or refuse it if the same joints are
    /// listed already (as a number or as explicit values): it would count
    /// twice in the means over subjects.
    fn push(&mut self, i: usize, pair: SubjectPair, issues: &mut Issues) {
        let (r, t) = (pair.relaxed, pair.tensed);
        let key = [
            r.k_c7, r.k_oc, r.b_c7, r.b_oc, t.k_c7, t.k_oc, t.b_c7, t.b_oc,
        ]
        .map(f64::to_bits);
        match self.seen.entry(key) {
            Entry::Vacant(e) => {
                e.insert(i);
                self.pairs.push(pair);
            }
            Entry::Occupied(e) => issues.push(
                format!("/subjects/{i}"),
                format!(
                    "repeats /subjects/{} (the same relaxed and tensed joints): it would count twice in the means over subjects",
                    e.get()
                ),
            ),
        }
    }
}

fn prepare(req: &ActivationRequest) -> ApiResult<ActivationStudy> {
    let mut issues = Issues::default();
    let model = resolve_model(&req.model, &mut issues);
    let subjects: Vec<SubjectPair> = match &req.subjects {
        None => crate::model::SUBJECTS
            .iter()
            .map(|s| SubjectPair {
                relaxed: s.relaxed,
                tensed: s.tensed,
            })
            .collect(),
        Some(list) => {
            if list.is_empty() {
                issues.push("/subjects", "needs at least one subject");
            }
            let mut out = Distinct::default();
            for (i, v) in list.iter().enumerate() {
                let base = format!("/subjects/{i}");
                if let Some(n) = v.as_i64() {
                    match Subject::get(n) {
                        Ok(s) => out.push(
                            i,
                            SubjectPair {
                                relaxed: s.relaxed,
                                tensed: s.tensed,
                            },
                            &mut issues,
                        ),
                        Err(_) => issues.push(base, format!("subject must be 1 to 5 (got {n})")),
                    }
                    continue;
                }
                let Some(fields) = v.as_object() else {
                    issues.push(
                        base,
                        "must be a subject number 1–5 or {\"relaxed\", \"tensed\"}",
                    );
                    continue;
                };
                for key in fields
                    .keys()
                    .filter(|k| !["relaxed", "tensed"].contains(&k.as_str()))
                {
                    issues.push(
                        format!("{base}/{}", crate::http::extract::escape(key)),
                        "unknown field: a subject pair has only `relaxed` and `tensed`",
                    );
                }
                // Each side is a `<joints>` object as anywhere else:
                // explicit values or `{"subject", "activation"}`.
                let pair = |key: &str, issues: &mut Issues| {
                    let at = format!("{base}/{key}");
                    let Some(x) = fields.get(key) else {
                        issues.push(
                            at,
                            "missing: give the joints, {k_c7, k_oc, b_c7, b_oc} or {subject, activation}",
                        );
                        return None;
                    };
                    crate::http::extract::from_part::<JointsSpec>(x, &at, issues)
                        .and_then(|j| j.resolve(&at, issues))
                };
                if let (Some(relaxed), Some(tensed)) =
                    (pair("relaxed", &mut issues), pair("tensed", &mut issues))
                {
                    out.push(i, SubjectPair { relaxed, tensed }, &mut issues);
                }
            }
            out.pairs
        }
    };
    if !req.impulse.is_finite() || req.impulse <= 0.0 {
        issues.push("/impulse", "must be a positive finite impulse in N·s");
    }
    let n = req.durations.len();
    if n == 0 || n > 100 {
        issues.push("/durations", format!("needs 1 to 100 durations (got {n})"));
    }
    // Items are judged only in a list of acceptable length.
    for (i, d) in req.durations.iter().enumerate().take_while(|_| n <= 100) {
        if !d.is_finite() || *d <= 0.0 || *d > 1.0 {
            issues.push(
                format!("/durations/{i}"),
                format!(
                    "must be in (0, 1] s (got {}): durations are seconds",
                    crate::model::shown(*d)
                ),
            );
        } else if req.impulse.is_finite() && req.impulse > 0.0 {
            // The study's own load of this duration, checked as it will be
            // built (a peak over the force bound), named at the duration.
            let load = crate::sim::ForceProfile::impulse(
                req.impulse,
                *d,
                0.0,
                crate::model::Direction::BACKWARD,
            );
            if let Err(e) = load {
                issues.push(
                    format!("/durations/{i}"),
                    format!(
                        "the impulse of {} N·s {}",
                        crate::model::shown(req.impulse),
                        e.message
                    ),
                );
            }
        }
    }
    let levels = req.levels.clone().unwrap_or_else(|| vec![0.0, 1.0]);
    let n = levels.len();
    if n == 0 || n > 21 {
        issues.push("/levels", format!("needs 1 to 21 levels (got {n})"));
    }
    for (i, l) in levels.iter().enumerate().take_while(|_| n <= 21) {
        if !(0.0..=1.0).contains(l) {
            issues.push(
                format!("/levels/{i}"),
                format!(
                    "must be within [0, 1] (got {}): levels are fractions, not percent",
                    crate::model::shown(*l)
                ),
            );
        }
    }
    let initial = resolve_initial(&req.initial, "/initial", &mut issues);
    let direction = resolve_direction(req.direction, "/direction", &mut issues);
    let Some(model) = model else {
        return issues.finish(None);
    };
    let point = resolve_point(&req.point, "/point", &model, &mut issues);
    issues.finish(Some(()))?;
    let (Some(initial), Some(direction), Some(point)) = (initial, direction, point) else {
        return Err(ApiError::internal("study validation incomplete"));
    };
    let study = ActivationStudy {
        anatomy: model.anatomy,
        subjects,
        impulse: req.impulse,
        durations: req.durations.clone(),
        levels,
        point,
        initial,
        direction,
    };
    if study.simulations() > MAX_SIMULATIONS {
        return Err(ApiError::invalid_field(
            "/durations",
            format!(
                "{} simulations exceed the study limit of {MAX_SIMULATIONS}",
                study.simulations()
            ),
        ));
    }
    Ok(study)
}

fn execute(
    study: &ActivationStudy,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Option<ActivationResponse>, String> {
    let r = run(study, progress).map_err(|e| e.to_string())?;
    Ok(r.map(|r| ActivationResponse {
        durations: study.durations.clone(),
        levels: study.levels.clone(),
        peak_angular_velocity: r.peak_angular_velocity,
        peak_angular_acceleration: r.peak_angular_acceleration,
        reduction_velocity: finite(r.reduction_velocity),
        reduction_acceleration: finite(r.reduction_acceleration),
        subjects: study.subjects.len(),
        simulations: study.simulations(),
        settings: crate::http::types::ModelChoices::new(
            &study.anatomy,
            crate::sim::Preload::Gravity,
            &study.point,
            &study.initial,
        ),
    }))
}

/// Run a stored `activation_study` job.
pub fn run_job(job: &Job, progress: &mut dyn FnMut(f64) -> bool) -> Result<String, String> {
    let req: ActivationRequest = serde_json::from_str(&job.request)
        .map_err(|e| format!("stored request unreadable: {e}"))?;
    let study = prepare(&req).map_err(|e| e.problem().detail)?;
    let r = execute(&study, progress)?.ok_or_else(|| "cancelled".to_string())?;
    serde_json::to_string(&r).map_err(|e| e.to_string())
}

/// Peak head kinematics over impact durations and activation levels,
/// averaged over subjects (paper Fig. 5a/b). Each impact is a half-sine of
/// the given impulse from t = 0, simulated to 150 ms after its end at
/// 10 kHz, preload on.
#[utoipa::path(post, path = "/v1/studies/activation", tag = "studies",
    request_body = ActivationRequest,
    params(JsonOnlyQuery),
    responses(
        (status = 200, description = "The study", body = ActivationResponse),
        (status = 202, description = "More than 200 simulations: queued as an `activation_study` job (result: the same object)", body = JobOut,
         headers(("Location" = String, description = "The job's URL"))),
        (status = 400, description = "Body is not valid JSON", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values; `errors` names each field", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "Job queue full", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn activation(
    State(state): State<AppState>,
    _: JsonOnly,
    ApiJson(req): ApiJson<ActivationRequest>,
) -> ApiResult<Response> {
    let pool = state.pool.clone();
    state
        .blocking_cancellable(move |cancel| {
            let study = prepare(&req)?;
            if study.simulations() > MAX_SYNC_SIMULATIONS {
                let text = serde_json::to_string(&req).map_err(ApiError::internal)?;
                return super::jobs::accepted(&pool, "activation_study", &text);
            }
            let r = execute(&study, &mut |_| !cancel.is_cancelled())
                .map_err(|e| ApiError::invalid_field("/durations", e))?
                .ok_or_else(ApiError::abandoned)?;
            Ok(Json(r).into_response())
        })
        .await
}

/// Undefined ratios (NaN) become `null`.
fn finite(v: Vec<f64>) -> Vec<Option<f64>> {
    v.into_iter().map(|x| x.is_finite().then_some(x)).collect()
}
