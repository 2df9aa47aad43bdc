//! `GET /v1/presets`: built-in models and their landmarks, the subjects of
//! paper Table II, defaults and limits.

use crate::http::encoding::{JsonOnly, JsonOnlyQuery};
use axum::{Json, Router, extract::State, routing::get};
use serde::Serialize;
use utoipa::ToSchema;

use crate::{
    http::{AppState, types::TorsoName},
    model::{
        Anatomy, BuiltinProfile, JointParams, Preset, SUBJECTS, WOODPECKER_NOMINAL_DEG, landmarks,
    },
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/presets", get(presets))
}

/// A built-in anatomy.
#[derive(Debug, Serialize, ToSchema)]
pub struct ModelPreset {
    /// Preset name, usable as `model.preset`.
    pub preset: &'static str,
    /// Head mass, kg.
    pub head_mass: f64,
    /// Torso mass, kg.
    pub body_mass: f64,
    /// Neck mass, kg.
    pub neck_mass: f64,
    /// C7 → OC, m.
    pub lower_link_length: f64,
    /// OC → head CoM, m.
    pub upper_link_length: f64,
    /// Head inertia about its CoM, kg·m².
    pub head_inertia: f64,
    /// Neck inertia about its CoM, kg·m².
    pub neck_inertia: f64,
    /// Torso mode.
    pub torso: TorsoName,
    /// Gravity, m/s².
    pub gravity: f64,
    /// Source of the values.
    pub source: &'static str,
    /// Named head points usable as `{"landmark": name}`.
    pub landmarks: Vec<LandmarkInfo>,
}

/// A named head point.
#[derive(Debug, Serialize, ToSchema)]
pub struct LandmarkInfo {
    /// Name.
    pub name: &'static str,
    /// Head-frame `[x, y]`, m.
    pub point: [f64; 2],
    /// What it is.
    pub description: &'static str,
}

/// Joint spring-damper values.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct JointsOut {
    /// C7 stiffness, N·m/rad.
    pub k_c7: f64,
    /// OC stiffness, N·m/rad.
    pub k_oc: f64,
    /// C7 damping, N·m·s/rad.
    pub b_c7: f64,
    /// OC damping, N·m·s/rad.
    pub b_oc: f64,
}

impl From<JointParams> for JointsOut {
    fn from(j: JointParams) -> Self {
        JointsOut {
            k_c7: j.k_c7,
            k_oc: j.k_oc,
            b_c7: j.b_c7,
            b_oc: j.b_oc,
        }
    }
}

/// A subject of paper Table II.
#[derive(Debug, Serialize, ToSchema)]
pub struct SubjectInfo {
    /// Subject number, usable as `joints.subject`.
    pub subject: u8,
    /// Relaxed (activation 0) fit.
    pub relaxed: JointsOut,
    /// VAF of the relaxed fit, %.
    pub relaxed_vaf: f64,
    /// Tensed (activation 1) fit.
    pub tensed: JointsOut,
    /// VAF of the tensed fit, %.
    pub tensed_vaf: f64,
}

/// Defaults applied when a request omits a field.
#[derive(Debug, Serialize, ToSchema)]
pub struct Defaults {
    /// Model preset.
    pub model: &'static str,
    /// Force direction, world frame: a blow from the front.
    pub direction: [f64; 2],
    /// Head point.
    pub point: &'static str,
    /// Muscle activation with `subject`.
    pub activation: f64,
}

/// Limits in force on this server.
#[derive(Debug, Serialize, ToSchema)]
pub struct LimitsOut {
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// Most cases in one admittance batch.
    pub max_batch: usize,
    /// Most cells in a synchronous sweep.
    pub max_grid_cells: usize,
}

/// A built-in head profile.
#[derive(Debug, Serialize, ToSchema)]
pub struct ProfileInfo {
    /// Name, usable as `profile`.
    pub name: &'static str,
    /// The preset whose default profile this is.
    pub preset: &'static str,
    /// Vertices `[x, y]`, head frame, m.
    pub vertices: Vec<[f64; 2]>,
    /// Source of the geometry.
    pub source: &'static str,
}

/// A documented nominal posture.
#[derive(Debug, Serialize, ToSchema)]
pub struct NominalPosture {
    /// Model preset.
    pub preset: &'static str,
    /// C7 angle, degrees.
    pub c7_deg: f64,
    /// OC angle, degrees.
    pub oc_deg: f64,
    /// How it was derived.
    pub derivation: &'static str,
}

/// Response of `GET /v1/presets`.
#[derive(Debug, Serialize, ToSchema)]
pub struct PresetsResponse {
    /// Built-in anatomies.
    pub models: Vec<ModelPreset>,
    /// Built-in head profiles.
    pub profiles: Vec<ProfileInfo>,
    /// Nominal postures.
    pub nominal_postures: Vec<NominalPosture>,
    /// Paper Table II.
    pub subjects: Vec<SubjectInfo>,
    /// Defaults.
    pub defaults: Defaults,
    /// Limits.
    pub limits: LimitsOut,
}

/// Built-in models, subjects, defaults and limits.
#[utoipa::path(get, path = "/v1/presets", tag = "model",
    params(JsonOnlyQuery),
    responses(
        (status = 200, description = "Presets", body = PresetsResponse),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "`?format` other than `json`, or an unknown query parameter", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn presets(
    State(state): State<AppState>,
    _: JsonOnly,
) -> crate::http::ApiResult<Json<PresetsResponse>> {
    let models = Preset::ALL
        .into_iter()
        .map(|preset| {
            let p = preset.params();
            let anat = Anatomy::preset(preset);
            ModelPreset {
                preset: preset.name(),
                head_mass: p.head_mass,
                body_mass: p.body_mass,
                neck_mass: p.neck_mass,
                lower_link_length: p.lower_link_length,
                upper_link_length: p.upper_link_length,
                head_inertia: p.head_inertia,
                neck_inertia: p.neck_inertia,
                torso: p.torso.into(),
                gravity: p.gravity,
                source: match preset {
                    Preset::Human => "paper Table I (50th-percentile male)",
                    Preset::Woodpecker => "paper Table III",
                },
                landmarks: landmarks(preset, &anat)
                    .into_iter()
                    .map(|l| LandmarkInfo {
                        name: l.name,
                        point: [l.point.x, l.point.y],
                        description: l.description,
                    })
                    .collect(),
            }
        })
        .collect();
    let subjects = SUBJECTS
        .iter()
        .map(|s| SubjectInfo {
            subject: s.id,
            relaxed: s.relaxed.into(),
            relaxed_vaf: s.relaxed_vaf,
            tensed: s.tensed.into(),
            tensed_vaf: s.tensed_vaf,
        })
        .collect();
    let profiles = BuiltinProfile::ALL
        .into_iter()
        .map(|b| ProfileInfo {
            name: b.name(),
            preset: match b {
                BuiltinProfile::HumanFace => "human",
                BuiltinProfile::WoodpeckerBeak => "woodpecker",
            },
            vertices: b.profile().vertices().iter().map(|v| [v.x, v.y]).collect(),
            source: b.source(),
        })
        .collect();
    let nominal_postures = vec![NominalPosture {
        preset: "woodpecker",
        c7_deg: WOODPECKER_NOMINAL_DEG.0,
        oc_deg: WOODPECKER_NOMINAL_DEG.1,
        derivation: "beak 79° from the vertical trunk, i.e. 11° below horizontal, along the head's anterior axis: \
                     θ + φ = −11°; lower link assumed leaning back 30° (θ = 30°), so φ = −41° (the paper gives no split)",
    }];
    Ok(Json(PresetsResponse {
        models,
        profiles,
        nominal_postures,
        subjects,
        defaults: Defaults {
            model: "human",
            direction: [-1.0, 0.0],
            point: "com",
            activation: 0.0,
        },
        limits: LimitsOut {
            max_body_bytes: state.limits.max_body_bytes,
            max_batch: state.limits.max_batch,
            max_grid_cells: state.limits.max_grid_cells,
        },
    }))
}
