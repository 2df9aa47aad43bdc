//! `POST /v1/admittance`: FRA, FLA and their ratio for a batch of cases.

use crate::http::encoding::{JsonOnly, JsonOnlyQuery};
use axum::{Json, Router, extract::State, routing::post};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::{
    http::{
        ApiError, ApiResult, AppState,
        extract::ApiJson,
        types::{
            ConfigurationSpec, Issues, ModelSpec, PointSpec, resolve_direction, resolve_model,
        },
    },
    model::{self, Configuration, Direction, HeadPoint},
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/admittance", post(admittance))
}

/// Request of `POST /v1/admittance`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AdmittanceRequest {
    /// The model (default `{"preset": "human"}`).
    pub model: Option<ModelSpec>,
    /// Cases, answered in order; at most the server's `max_batch`
    /// (`GET /v1/presets`, default 100 000).
    pub cases: Vec<AdmittanceCase>,
}

/// One admittance evaluation.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AdmittanceCase {
    /// Posture.
    pub configuration: ConfigurationSpec,
    /// Point of application, fixed on the head.
    pub point: PointSpec,
    /// Force direction `[ux, uy]`, world frame, normalised by the service;
    /// default `[-1, 0]` (pushing the head backward).
    pub direction: Option<[f64; 2]>,
}

/// Admittances of one case (MODEL.md §4; paper eqs. 13–16).
#[derive(Debug, Serialize, ToSchema)]
pub struct AdmittanceResult {
    /// Force-rotational admittance `u·Λ_vw`, rad/s² per N, signed:
    /// positive tips the head backward (counter-clockwise, extension).
    pub fra: f64,
    /// Force-linear admittance `‖Λ_v u‖`, m/s² per N.
    pub fla: f64,
    /// `|fra| / fla`, rad/m; `null` when `fla` is 0 (the force meets a
    /// direction in which the chain cannot move, e.g. a vertical force on
    /// the upright column, where `fra` is 0 too).
    pub ratio: Option<f64>,
    /// `Λ_vw = J_v M⁻¹ J_wᵀ`, rad/s² per N of each world force component.
    pub lambda_vw: [f64; 2],
    /// `Λ_v = J_v M⁻¹ J_vᵀ`, m/s² per N, rows and columns in world `x, y`.
    pub lambda_v: [[f64; 2]; 2],
    /// World position of the point, m, C7 at the origin (torso at x = 0).
    pub point_world: [f64; 2],
    /// Head-frame position of the point, m.
    pub point_head: [f64; 2],
    /// The unit force direction used, world frame.
    pub direction: [f64; 2],
    /// Head-CoM linear admittance `J_com M⁻¹ J_vᵀ`, m/s² per N: the CoM
    /// acceleration per unit force at the point (kinematic, world frame).
    pub com_admittance: [[f64; 2]; 2],
    /// `‖J_com M⁻¹ J_vᵀ u‖`, m/s² per N.
    pub com_fla: f64,
}

/// Response of `POST /v1/admittance`.
#[derive(Debug, Serialize, ToSchema)]
pub struct AdmittanceResponse {
    /// One result per case, in case order.
    pub results: Vec<AdmittanceResult>,
}

/// Convert an evaluated admittance into its API form.
pub fn to_result(a: &model::Admittance, p: &HeadPoint, u: &Direction) -> AdmittanceResult {
    let m = |m: &nalgebra::Matrix2<f64>| [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]];
    AdmittanceResult {
        fra: a.fra,
        fla: a.fla,
        ratio: a.ratio,
        lambda_vw: [a.lambda_vw.x, a.lambda_vw.y],
        lambda_v: m(&a.lambda_v),
        point_world: [a.point_world.x, a.point_world.y],
        point_head: [p.x, p.y],
        direction: [u.unit().x, u.unit().y],
        com_admittance: m(&a.com_admittance),
        com_fla: a.com_fla,
    }
}

/// FRA, FLA and ratio at head points in given postures.
#[utoipa::path(post, path = "/v1/admittance", tag = "model",
    request_body = AdmittanceRequest,
    params(JsonOnlyQuery),
    responses(
        (status = 200, description = "One result per case, in order", body = AdmittanceResponse),
        (status = 400, description = "Body is not valid JSON", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values; `errors` names each field", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn admittance(
    State(state): State<AppState>,
    _: JsonOnly,
    ApiJson(req): ApiJson<AdmittanceRequest>,
) -> ApiResult<Json<AdmittanceResponse>> {
    let max = state.limits.max_batch;
    if req.cases.len() > max {
        return Err(ApiError::invalid_field(
            "/cases",
            format!(
                "{} cases exceed the batch limit of {max} (--max-batch)",
                req.cases.len()
            ),
        ));
    }
    if req.cases.is_empty() {
        return Err(ApiError::invalid_field(
            "/cases",
            "must hold at least one case",
        ));
    }
    state.blocking(move || evaluate(&req).map(Json)).await
}

/// Validate every case, then evaluate them all.
fn evaluate(req: &AdmittanceRequest) -> ApiResult<AdmittanceResponse> {
    let mut issues = Issues::default();
    let model = resolve_model(&req.model, &mut issues);
    let Some(model) = model else {
        return issues.finish(None);
    };
    let mut cases: Vec<(Configuration, HeadPoint, Direction)> = Vec::with_capacity(req.cases.len());
    for (i, c) in req.cases.iter().enumerate() {
        let base = format!("/cases/{i}");
        let q = c
            .configuration
            .resolve(&format!("{base}/configuration"), &mut issues);
        let p = c
            .point
            .resolve(&format!("{base}/point"), &model, &mut issues);
        let u = resolve_direction(c.direction, &format!("{base}/direction"), &mut issues);
        if let (Some(q), Some(p), Some(u)) = (q, p, u) {
            cases.push((q, p, u));
        }
        // A 100 000-case batch of bad cases stops being judged once a
        // 422's worth of problems is found.
        if issues.is_full() {
            break;
        }
    }
    issues.finish(Some(()))?;
    let results = cases
        .iter()
        .map(|(q, p, u)| {
            model::admittance(&model.anatomy, q, p, u)
                .map(|a| to_result(&a, p, u))
                .map_err(|e| crate::http::error::model_error("/model", e))
        })
        .collect::<ApiResult<Vec<_>>>()?;
    Ok(AdmittanceResponse { results })
}
