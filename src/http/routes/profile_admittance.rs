//! `POST /v1/profile-admittance`: FRA along a head profile in one posture
//! (paper Fig. 4a), as JSON, CSV or SVG.

use axum::{Router, extract::State, response::Response, routing::post};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::{
    http::{
        ApiError, ApiResult, AppState,
        encoding::{self, Format, FormatQuery, Negotiated, push_csv_row},
        extract::ApiJson,
        types::{
            ConfigurationSpec, Issues, ModelSpec, ProfileSpec, resolve_direction, resolve_model,
            resolve_profile,
        },
    },
    model::Pose,
    render::{self, ProfilePlot, ProfileSample},
    study::profile_scan::{Scan, scan},
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/profile-admittance", post(profile_admittance))
}

/// Most `samples` in one request.
pub const MAX_SAMPLES: i64 = 100_000;

/// Request of `POST /v1/profile-admittance`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileRequest {
    /// The model (default `{"preset": "human"}`).
    pub model: Option<ModelSpec>,
    /// Posture.
    pub configuration: ConfigurationSpec,
    /// Profile (default: the preset's built-in one).
    pub profile: Option<ProfileSpec>,
    /// Force direction `[ux, uy]`, world frame (normalised); default
    /// `[-1, 0]`.
    pub direction: Option<[f64; 2]>,
    /// Evaluate at this many points equally spaced along the arc length,
    /// ends included (1 to 100 000; 1 is the midpoint); default: at the
    /// profile's vertices.
    pub samples: Option<i64>,
}

/// Query parameters.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ProfileQuery {
    /// Encoding (else by `Accept`; default JSON): `json`, `csv` (one row
    /// per point) or `svg` (the outline with a line per point, length
    /// ∝ |FRA|, colour = sign).
    pub format: Option<Format>,
}

impl FormatQuery for ProfileQuery {
    const OFFERED: &'static [Format] = &[Format::Json, Format::Csv, Format::Svg];
    fn format(&self) -> Option<Format> {
        self.format
    }
}

/// Admittance at one point of the profile.
#[derive(Debug, Serialize, ToSchema)]
pub struct ProfilePointOut {
    /// Head-frame position, m.
    pub head: [f64; 2],
    /// World position, m (C7 at the origin).
    pub world: [f64; 2],
    /// Arc length along the profile from its first vertex, m.
    pub arc_length: f64,
    /// FRA, rad/s² per N (signed; positive tips the head backward).
    pub fra: f64,
    /// FLA, m/s² per N.
    pub fla: f64,
    /// `|fra|/fla`, rad/m (`null` where FLA = 0).
    pub ratio: Option<f64>,
}

/// Response of `POST /v1/profile-admittance`.
#[derive(Debug, Serialize, ToSchema)]
pub struct ProfileResponse {
    /// Points in profile order.
    pub points: Vec<ProfilePointOut>,
    /// Index into `points` of the minimum |FRA| (the optimal contact
    /// point of paper Fig. 4a).
    pub min_abs_fra: usize,
    /// Index into `points` of the maximum |FRA|.
    pub max_abs_fra: usize,
    /// Profile used: built-in name or `custom`.
    pub profile: String,
    /// Unit force direction used, world frame.
    pub direction: [f64; 2],
}

/// FRA, FLA and ratio along a head profile.
#[utoipa::path(post, path = "/v1/profile-admittance", tag = "studies",
    request_body = ProfileRequest,
    params(ProfileQuery),
    responses(
        (status = 200, description = "Admittance along the profile. CSV columns: `arc_length,head_x,head_y,world_x,world_y,fra,fla,ratio`.",
         body = ProfileResponse,
         content(
            (ProfileResponse = "application/json"),
            (String = "text/csv"),
            (String = "image/svg+xml"),
         )),
        (status = 400, description = "Body is not valid JSON", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "No offered encoding is acceptable", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values; `errors` names each field", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn profile_admittance(
    State(state): State<AppState>,
    Negotiated(_, format): Negotiated<ProfileQuery>,
    ApiJson(req): ApiJson<ProfileRequest>,
) -> ApiResult<Response> {
    state.blocking(move || run(&req, format)).await
}

fn run(req: &ProfileRequest, format: Format) -> ApiResult<Response> {
    let mut issues = Issues::default();
    let model = resolve_model(&req.model, &mut issues);
    let q = req.configuration.resolve("/configuration", &mut issues);
    let u = resolve_direction(req.direction, "/direction", &mut issues);
    let samples = match req.samples {
        None => Some(None),
        Some(n) if (1..=MAX_SAMPLES).contains(&n) => Some(Some(n as usize)),
        Some(n) => {
            issues.push("/samples", format!("must be 1 to {MAX_SAMPLES} (got {n})"));
            None
        }
    };
    let Some(model) = model else {
        return issues.finish(None);
    };
    let profile = resolve_profile(req.profile.as_ref(), "/profile", &model, &mut issues);
    issues.finish(Some(()))?;
    let (Some(q), Some(u), Some(samples), Some(profile)) = (q, u, samples, profile) else {
        return Err(ApiError::internal("profile validation incomplete"));
    };
    let result: Scan = scan(&model.anatomy, &q, &profile.profile, &u, samples)
        .map_err(|e| crate::http::error::model_error("/model", e))?;
    let name = profile.name.unwrap_or("custom").to_string();
    let uu = u.unit();
    match format {
        Format::Csv => {
            let mut out = String::from("arc_length,head_x,head_y,world_x,world_y,fra,fla,ratio\n");
            for p in &result.points {
                let a = &p.admittance;
                push_csv_row(
                    &mut out,
                    &[
                        p.arc_length,
                        p.head.x,
                        p.head.y,
                        a.point_world.x,
                        a.point_world.y,
                        a.fra,
                        a.fla,
                        a.ratio.unwrap_or(f64::NAN),
                    ],
                );
            }
            Ok(encoding::body(Format::Csv, out.into_bytes()))
        }
        Format::Svg => {
            let pose = Pose::new(&q);
            let outline = profile.profile.world_outline(&model.anatomy, &pose);
            let samples: Vec<ProfileSample> = result
                .points
                .iter()
                .map(|p| ProfileSample {
                    point: [p.admittance.point_world.x, p.admittance.point_world.y],
                    value: p.admittance.fra,
                })
                .collect();
            let title = format!(
                "FRA along {name} at C7 {}°, OC {}°",
                req.configuration.c7_deg, req.configuration.oc_deg
            );
            let svg = render::profile_svg(&ProfilePlot {
                title: &title,
                outline: &outline,
                samples: &samples,
                direction: [uu.x, uu.y],
                value_label: "FRA (rad/s² per N)",
                highlight: Some(result.min_abs_fra),
                max_line_fraction: 0.6,
            })
            .map_err(ApiError::internal)?;
            Ok(encoding::body(Format::Svg, svg.into_bytes()))
        }
        _ => encoding::json(&ProfileResponse {
            points: result
                .points
                .iter()
                .map(|p| ProfilePointOut {
                    head: [p.head.x, p.head.y],
                    world: [p.admittance.point_world.x, p.admittance.point_world.y],
                    arc_length: p.arc_length,
                    fra: p.admittance.fra,
                    fla: p.admittance.fla,
                    ratio: p.admittance.ratio,
                })
                .collect(),
            min_abs_fra: result.min_abs_fra,
            max_abs_fra: result.max_abs_fra,
            profile: name,
            direction: [uu.x, uu.y],
        }),
    }
}
