//! Shared request objects of the v1 API (API.md "Shared objects") and their
//! conversion into domain types. Every field error names its JSON pointer.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::{ApiError, ApiResult, FieldError};
use crate::model::{
    Anatomy, AnatomyParams, Configuration, Direction, HeadPoint, JointParams, Preset, Subject,
    Torso, landmarks,
};

/// Collects field errors while a request is converted, so that one response
/// lists every problem.
/// The first [`MAX_LISTED_ERRORS`](super::error::MAX_LISTED_ERRORS) are
/// kept, the rest counted.
#[derive(Debug, Default)]
pub struct Issues {
    list: Vec<FieldError>,
    unlisted: usize,
}

impl Issues {
    /// Record a problem at `field` (a JSON pointer).
    pub fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        if self.list.len() < super::error::MAX_LISTED_ERRORS {
            self.list.push(FieldError {
                field: field.into(),
                message: message.into(),
            });
        } else {
            self.unlisted += 1;
        }
    }

    /// Record a model error found under `base`.
    pub fn model(&mut self, base: &str, e: crate::model::ModelError) {
        for e in super::error::model_error(base, e).errors() {
            self.push(e.field.clone(), e.message.clone());
        }
    }

    /// Record a force error under `base`, the force object's pointer.
    pub fn force(&mut self, base: &str, e: crate::sim::ForceError) {
        self.push(format!("{base}/{}", e.field), e.message);
    }

    /// Number of problems recorded.
    pub fn len(&self) -> usize {
        self.list.len() + self.unlisted
    }

    /// Whether as many problems are recorded as a 422 lists: a caller
    /// judging a long batch may stop there rather than only count more.
    pub fn is_full(&self) -> bool {
        self.list.len() >= super::error::MAX_LISTED_ERRORS
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// `Ok(value)` when nothing was recorded, else the 422 listing all.
    pub fn finish<T>(self, value: Option<T>) -> ApiResult<T> {
        match (self.list.is_empty(), value) {
            (true, Some(v)) => Ok(v),
            (true, None) => Err(ApiError::internal("conversion failed without an issue")),
            (false, _) => Err(ApiError::invalid_counted(self.list, self.unlisted)),
        }
    }

    /// A finite number, or record an issue.
    pub fn finite(&mut self, field: &str, v: f64) -> Option<f64> {
        if v.is_finite() {
            Some(v)
        } else {
            self.push(field, "must be a finite number");
            None
        }
    }

    /// A head-point coordinate or radius, m: finite and within
    /// ±[`MAX_POINT_COORDINATE`](crate::model::MAX_POINT_COORDINATE).
    pub fn coordinate(&mut self, field: &str, v: f64) -> Option<f64> {
        let v = self.finite(field, v)?;
        match crate::model::check_coordinate(v) {
            Ok(()) => Some(v),
            Err(why) => {
                self.push(field, why);
                None
            }
        }
    }

    /// An angle in degrees within [-180, 180], returned in radians.
    pub fn angle_deg(&mut self, field: &str, deg: f64) -> Option<f64> {
        let v = self.finite(field, deg)?;
        if (-180.0..=180.0).contains(&v) {
            Some(v.to_radians())
        } else {
            self.push(
                field,
                format!(
                    "must be within [-180, 180] degrees (got {})",
                    crate::model::shown(v)
                ),
            );
            None
        }
    }
}

/// Name of a built-in anatomy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PresetName {
    /// 50th-percentile adult male (paper Table I), sliding torso.
    Human,
    /// Woodpecker (paper Table III), fixed torso.
    Woodpecker,
}

impl From<PresetName> for Preset {
    fn from(p: PresetName) -> Preset {
        match p {
            PresetName::Human => Preset::Human,
            PresetName::Woodpecker => Preset::Woodpecker,
        }
    }
}

/// Torso mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum TorsoName {
    /// Horizontal slider: generalized coordinates `[θ, φ, x]`.
    Sliding,
    /// Fixed base: `[θ, φ]`.
    Fixed,
}

impl From<TorsoName> for Torso {
    fn from(t: TorsoName) -> Torso {
        match t {
            TorsoName::Sliding => Torso::Sliding,
            TorsoName::Fixed => Torso::Fixed,
        }
    }
}

impl From<Torso> for TorsoName {
    fn from(t: Torso) -> TorsoName {
        match t {
            Torso::Sliding => TorsoName::Sliding,
            Torso::Fixed => TorsoName::Fixed,
        }
    }
}

/// The linkage model: a preset, with any field overriding its value.
/// Default `{"preset": "human"}`.
#[derive(Debug, Clone, Default, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a model object, e.g. {"preset": "human"} or {"preset": "woodpecker", "torso": "fixed"}"#
)]
pub struct ModelSpec {
    /// Preset to start from (default `human`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<PresetName>,
    /// Head mass `m_H`, kg (> 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub head_mass: Option<f64>,
    /// Torso mass `m_B`, kg (> 0, at most 1e9; unused with a fixed torso).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_mass: Option<f64>,
    /// Neck mass `m_N`, kg (≥ 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub neck_mass: Option<f64>,
    /// Lower link length `L` (C7 → OC), m (> 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lower_link_length: Option<f64>,
    /// Upper link length `h` (OC → head CoM), m (> 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upper_link_length: Option<f64>,
    /// Head moment of inertia about its CoM `H_zz`, kg·m² (> 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub head_inertia: Option<f64>,
    /// Neck moment of inertia about its CoM `N_zz`, kg·m² (≥ 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub neck_inertia: Option<f64>,
    /// Torso mode (preset's default: human sliding, woodpecker fixed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torso: Option<TorsoName>,
    /// Gravitational acceleration, m/s² (≥ 0, at most 1e9; 0 switches gravity off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
}

/// A model resolved from a [`ModelSpec`].
#[derive(Debug, Clone, Copy)]
pub struct ResolvedModel {
    /// The preset the spec started from (decides the named landmarks).
    pub preset: Preset,
    /// The validated anatomy.
    pub anatomy: Anatomy,
}

impl ModelSpec {
    /// Resolve into a validated anatomy; problems go to `issues` under `base`.
    pub fn resolve(&self, base: &str, issues: &mut Issues) -> Option<ResolvedModel> {
        let preset: Preset = self.preset.unwrap_or(PresetName::Human).into();
        let d = preset.params();
        let p = AnatomyParams {
            head_mass: self.head_mass.unwrap_or(d.head_mass),
            body_mass: self.body_mass.unwrap_or(d.body_mass),
            neck_mass: self.neck_mass.unwrap_or(d.neck_mass),
            lower_link_length: self.lower_link_length.unwrap_or(d.lower_link_length),
            upper_link_length: self.upper_link_length.unwrap_or(d.upper_link_length),
            head_inertia: self.head_inertia.unwrap_or(d.head_inertia),
            neck_inertia: self.neck_inertia.unwrap_or(d.neck_inertia),
            torso: self.torso.map(Torso::from).unwrap_or(d.torso),
            gravity: self.gravity.unwrap_or(d.gravity),
        };
        match Anatomy::new(p) {
            Ok(anatomy) => Some(ResolvedModel { preset, anatomy }),
            Err(e) => {
                issues.model(base, e);
                None
            }
        }
    }
}

/// Resolve an optional model spec (absent: the human preset).
pub fn resolve_model(spec: &Option<ModelSpec>, issues: &mut Issues) -> Option<ResolvedModel> {
    spec.clone().unwrap_or_default().resolve("/model", issues)
}

/// A head–neck posture. Torso at `x = 0`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a posture object, e.g. {"c7_deg": 10, "oc_deg": -5}"#
)]
pub struct ConfigurationSpec {
    /// C7 angle `θ`, degrees in [-180, 180]: lower link from vertical,
    /// positive tips its top backward (extension).
    pub c7_deg: f64,
    /// OC angle `φ`, degrees in [-180, 180], relative to the lower link,
    /// positive = extension.
    pub oc_deg: f64,
}

impl ConfigurationSpec {
    /// Convert; problems go to `issues` under `base`.
    pub fn resolve(&self, base: &str, issues: &mut Issues) -> Option<Configuration> {
        let theta = issues.angle_deg(&format!("{base}/c7_deg"), self.c7_deg);
        let phi = issues.angle_deg(&format!("{base}/oc_deg"), self.oc_deg);
        Some(Configuration {
            theta: theta?,
            phi: phi?,
            x: 0.0,
        })
    }
}

/// An optional posture at `field` (absent: upright).
pub fn resolve_initial(
    spec: &Option<ConfigurationSpec>,
    field: &str,
    issues: &mut Issues,
) -> Option<Configuration> {
    match spec {
        Some(c) => c.resolve(field, issues),
        None => Some(Configuration::default()),
    }
}

/// An optional head point at `field` (absent: the head CoM).
pub fn resolve_point(
    spec: &Option<PointSpec>,
    field: &str,
    model: &ResolvedModel,
    issues: &mut Issues,
) -> Option<HeadPoint> {
    match spec {
        Some(p) => p.resolve(field, model, issues),
        None => Some(HeadPoint::COM),
    }
}

/// A point fixed on the head, in exactly one of three forms: head-frame
/// `{x, y}` (m, origin at the head CoM, `y` along OC → CoM, `x`
/// anterior), the paper's polar `{rho, gamma_deg}` (eq. 9:
/// `(x, y) = ρ(−sin γ, cos γ)`), or `{landmark}` (a named point of the
/// model's preset, listed by `GET /v1/presets`).
#[derive(Debug, Clone, Default, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a point object: {"x", "y"}, {"rho", "gamma_deg"} or {"landmark": "com"}"#
)]
pub struct PointSpec {
    /// Head-frame anterior coordinate, m, within ±10.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// Head-frame superior coordinate (along OC → CoM), m, within ±10.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Polar radius from the head CoM, m, in [0, 10].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
    /// Polar angle, degrees in [-180, 180]: `γ = atan2(−x, y)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma_deg: Option<f64>,
    /// Name of a landmark, e.g. `com`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub landmark: Option<String>,
}

impl PointSpec {
    /// The head CoM.
    pub fn com() -> PointSpec {
        PointSpec {
            landmark: Some("com".into()),
            ..Default::default()
        }
    }

    /// Convert; problems go to `issues` under `base`.
    pub fn resolve(
        &self,
        base: &str,
        model: &ResolvedModel,
        issues: &mut Issues,
    ) -> Option<HeadPoint> {
        let cart = self.x.is_some() || self.y.is_some();
        let polar = self.rho.is_some() || self.gamma_deg.is_some();
        let named = self.landmark.is_some();
        match (cart, polar, named) {
            (true, false, false) => {
                let (Some(x), Some(y)) = (self.x, self.y) else {
                    let missing = if self.x.is_none() { "x" } else { "y" };
                    issues.push(format!("{base}/{missing}"), "missing: give both x and y");
                    return None;
                };
                let x = issues.coordinate(&format!("{base}/x"), x);
                let y = issues.coordinate(&format!("{base}/y"), y);
                Some(HeadPoint { x: x?, y: y? })
            }
            (false, true, false) => {
                let (Some(rho), Some(gamma)) = (self.rho, self.gamma_deg) else {
                    let missing = if self.rho.is_none() {
                        "rho"
                    } else {
                        "gamma_deg"
                    };
                    issues.push(
                        format!("{base}/{missing}"),
                        "missing: give both rho and gamma_deg",
                    );
                    return None;
                };
                let r = issues.coordinate(&format!("{base}/rho"), rho);
                if r.is_some_and(|r| r < 0.0) {
                    issues.push(
                        format!("{base}/rho"),
                        format!("must not be negative (got {})", crate::model::shown(rho)),
                    );
                    return None;
                }
                let g = issues.angle_deg(&format!("{base}/gamma_deg"), gamma);
                Some(HeadPoint::from_polar(r?, g?))
            }
            (false, false, true) => {
                let name = self.landmark.as_deref().unwrap_or_default();
                let found = landmarks(model.preset, &model.anatomy)
                    .into_iter()
                    .find(|l| l.name == name);
                match found {
                    Some(l) => Some(l.point),
                    None => {
                        let known: Vec<_> = landmarks(model.preset, &model.anatomy)
                            .into_iter()
                            .map(|l| l.name)
                            .collect();
                        issues.push(
                            format!("{base}/landmark"),
                            format!(
                                "unknown landmark `{name}` for the {} model; known: {}",
                                model.preset.name(),
                                known.join(", ")
                            ),
                        );
                        None
                    }
                }
            }
            (false, false, false) => {
                issues.push(base, "give {x, y}, {rho, gamma_deg} or {landmark}");
                None
            }
            _ => {
                issues.push(
                    base,
                    "give exactly one of {x, y}, {rho, gamma_deg}, {landmark}",
                );
                None
            }
        }
    }
}

/// Resolve a direction `[ux, uy]` (world frame; normalised), default
/// `[-1, 0]` (a blow from the front, pushing the head backward).
pub fn resolve_direction(
    d: Option<[f64; 2]>,
    field: &str,
    issues: &mut Issues,
) -> Option<Direction> {
    match d {
        None => Some(Direction::BACKWARD),
        Some([ux, uy]) => match Direction::new(ux, uy) {
            Ok(d) => Some(d),
            Err(e) => {
                let msg = match e {
                    crate::model::ModelError::InvalidParameters(v) => {
                        v.into_iter().map(|(_, m)| m).collect::<Vec<_>>().join("; ")
                    }
                    other => other.to_string(),
                };
                issues.push(field, msg);
                None
            }
        },
    }
}

/// Joint spring-dampers: explicit values, or a subject of paper Table II at
/// an activation level.
#[derive(Debug, Clone, Default, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a joints object: {"k_c7", "k_oc", "b_c7", "b_oc"} or {"subject": 1, "activation": 0.5}"#
)]
pub struct JointsSpec {
    /// C7 stiffness, N·m/rad (≥ 0, at most 1e9: Table II's stiffest is 78).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_c7: Option<f64>,
    /// OC stiffness, N·m/rad (≥ 0, at most 1e9: Table II's stiffest is 78).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_oc: Option<f64>,
    /// C7 damping, N·m·s/rad (≥ 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_c7: Option<f64>,
    /// OC damping, N·m·s/rad (≥ 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_oc: Option<f64>,
    /// Subject 1–5 of paper Table II.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subject: Option<i64>,
    /// Muscle activation in [0, 1] (0 relaxed, 1 tensed; default 0);
    /// interpolates every parameter linearly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub activation: Option<f64>,
}

impl JointsSpec {
    /// Convert; problems go to `issues` under `base`.
    pub fn resolve(&self, base: &str, issues: &mut Issues) -> Option<JointParams> {
        // Its own problems only: one found elsewhere in the request before
        // must not hide this object's range errors.
        let before = issues.len();
        let explicit = [self.k_c7, self.k_oc, self.b_c7, self.b_oc];
        let any_explicit = explicit.iter().any(Option::is_some);
        match (any_explicit, self.subject) {
            (true, Some(_)) => {
                issues.push(
                    base,
                    "give either {k_c7, k_oc, b_c7, b_oc} or {subject, activation}, not both",
                );
                None
            }
            (true, None) => {
                if self.activation.is_some() {
                    issues.push(format!("{base}/activation"), "only allowed with `subject`");
                }
                let names = ["k_c7", "k_oc", "b_c7", "b_oc"];
                let mut v = [0.0; 4];
                for (i, (name, x)) in names.iter().zip(explicit).enumerate() {
                    match x {
                        Some(x) => v[i] = x,
                        None => issues.push(format!("{base}/{name}"), "missing"),
                    }
                }
                if issues.len() > before {
                    return None;
                }
                let jp = JointParams {
                    k_c7: v[0],
                    k_oc: v[1],
                    b_c7: v[2],
                    b_oc: v[3],
                };
                jp.validated().map_err(|e| issues.model(base, e)).ok()
            }
            (false, Some(id)) => {
                let s = Subject::get(id).map_err(|e| issues.model(base, e)).ok()?;
                let a = issues.finite(
                    &format!("{base}/activation"),
                    self.activation.unwrap_or(0.0),
                )?;
                s.at(a).map_err(|e| issues.model(base, e)).ok()
            }
            (false, None) => {
                issues.push(
                    base,
                    "give {k_c7, k_oc, b_c7, b_oc} or {subject, activation}",
                );
                None
            }
        }
    }
}

/// A head profile: the name of a built-in one (`human_face`,
/// `woodpecker_beak`) or a polyline `[[x, y], ...]` in the head frame, m
/// (at least 2 vertices, at most 10 000, not all coincident, each
/// coordinate within ±10 m). A helmet
/// shell or facemask outline goes here.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(untagged)]
pub enum ProfileSpec {
    /// A built-in profile's name.
    Named(String),
    /// Vertices `[x, y]`, head frame, m, each coordinate within ±10.
    Polyline(Vec<[f64; 2]>),
}

impl<'de> Deserialize<'de> for ProfileSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ProfileSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a built-in profile name or an array of [x, y] vertices")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Named(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<ProfileSpec, A::Error> {
                let mut out = Vec::new();
                while let Some(p) = seq.next_element::<[f64; 2]>()? {
                    if out.len() >= crate::model::MAX_PROFILE_VERTICES {
                        return Err(serde::de::Error::custom(format!(
                            "more than {} vertices",
                            crate::model::MAX_PROFILE_VERTICES
                        )));
                    }
                    out.push(p);
                }
                Ok(ProfileSpec::Polyline(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// A resolved profile with its name (built-in) or `None` (user polyline).
#[derive(Debug, Clone)]
pub struct ResolvedProfile {
    /// Built-in name, if any.
    pub name: Option<&'static str>,
    /// The polyline.
    pub profile: crate::model::Profile,
}

/// Resolve an optional profile (absent: the model preset's built-in one).
pub fn resolve_profile(
    spec: Option<&ProfileSpec>,
    field: &str,
    model: &ResolvedModel,
    issues: &mut Issues,
) -> Option<ResolvedProfile> {
    use crate::model::{BuiltinProfile, Profile};
    match spec {
        None => {
            let b = BuiltinProfile::of_preset(model.preset);
            Some(ResolvedProfile {
                name: Some(b.name()),
                profile: b.profile(),
            })
        }
        Some(ProfileSpec::Named(n)) => match BuiltinProfile::from_name(n) {
            Some(b) => Some(ResolvedProfile {
                name: Some(b.name()),
                profile: b.profile(),
            }),
            None => {
                let known: Vec<_> = BuiltinProfile::ALL.iter().map(|b| b.name()).collect();
                issues.push(
                    field,
                    format!("unknown profile `{n}`; built-in: {}", known.join(", ")),
                );
                None
            }
        },
        Some(ProfileSpec::Polyline(v)) => {
            let pts = v.iter().map(|p| HeadPoint { x: p[0], y: p[1] }).collect();
            match Profile::new(pts) {
                Ok(profile) => Some(ResolvedProfile {
                    name: None,
                    profile,
                }),
                Err(crate::model::ModelError::InvalidParameters(errs)) => {
                    for (_, m) in errs {
                        issues.push(field, m);
                    }
                    None
                }
                Err(e) => {
                    issues.push(field, e.to_string());
                    None
                }
            }
        }
    }
}

/// The model choices a fit or study was computed with (MODEL.md §3: the
/// gravity and preload defaults are switchable, and the choice is stated
/// in every response).
#[derive(Debug, Clone, Copy, serde::Serialize, utoipa::ToSchema)]
pub struct ModelChoices {
    /// Gravity, m/s² (0 = off).
    pub gravity: f64,
    /// Whether a constant preload `−G(q₀)` held the initial posture.
    pub gravity_preload: bool,
    /// Torso: `sliding` or `fixed`.
    pub torso: &'static str,
    /// Point of application of every load, head frame `[x, y]`, m.
    pub point: [f64; 2],
    /// Posture at t = 0, `[c7_deg, oc_deg]`.
    pub initial_deg: [f64; 2],
}

impl ModelChoices {
    /// The choices of a run on `anatomy` from `initial`, loaded at `point`.
    pub fn new(
        anatomy: &crate::model::Anatomy,
        preload: crate::sim::Preload,
        point: &crate::model::HeadPoint,
        initial: &crate::model::Configuration,
    ) -> Self {
        ModelChoices {
            gravity: anatomy.g(),
            gravity_preload: preload == crate::sim::Preload::Gravity,
            torso: anatomy.torso().name(),
            point: [point.x, point.y],
            initial_deg: [initial.theta.to_degrees(), initial.phi.to_degrees()],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issues_list_the_first_100_and_count_the_rest() {
        let mut issues = Issues::default();
        for i in 0..300 {
            issues.push(format!("/durations/{i}"), "must be positive");
        }
        assert_eq!(issues.len(), 300);
        let e = issues.finish::<()>(None).unwrap_err();
        assert_eq!(e.errors().len(), 100);
        assert_eq!(e.errors()[99].field, "/durations/99");
        assert_eq!(
            e.problem().detail,
            "300 fields are invalid; the first 100 are listed"
        );
    }
}
