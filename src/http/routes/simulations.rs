//! `POST /v1/simulations` (impact simulation) and
//! `POST /v1/kinematics/metrics` (injury metrics of measured kinematics).

use crate::http::encoding::{JsonOnly, JsonOnlyQuery};
use std::time::Duration;

use axum::{Router, extract::State, http::header, response::Response, routing::post};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::{
    http::{
        ApiError, ApiResult, AppState,
        encoding::{self, Format, FormatQuery, Negotiated, push_csv_row},
        extract::{ApiJson, is_json, parse_json},
        types::{
            ConfigurationSpec, Issues, JointsSpec, ModelSpec, PointSpec, resolve_direction,
            resolve_initial, resolve_model, resolve_point,
        },
    },
    model::Direction,
    render::{self, Panel, Series, TimePlot},
    sim::{
        ForceError, ForceProfile, ImpactSpec, ImpactTrace, Metrics, Preload, Setup, SimError,
        Tolerances,
        impact::sample_count,
        integrate::IntegrateError,
        kinematic_metrics_until,
        metrics::{G0, MAX_HIC_PAIRS, hic_pairs, hic_pairs_of},
    },
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/simulations", post(simulations))
        .route("/v1/kinematics/metrics", post(kinematics_metrics))
}

/// Force type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ForceType {
    /// `peak · sin(π (t − start)/duration)` on `[start, start + duration]`.
    HalfSine,
    /// A half-sine of the given impulse: `peak = impulse · π / (2 · duration)`.
    Impulse,
    /// Samples `t`, `fx`, `fy`, linear between samples, zero outside.
    Trace,
}

/// The load: `{"type": "half_sine", "peak", "duration", "start"?}`,
/// `{"type": "impulse", "impulse", "duration", "start"?}` or
/// `{"type": "trace", "t", "fx", "fy"}`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a force object, e.g. {"type": "half_sine", "peak": 150, "duration": 0.01}"#
)]
pub struct ForceSpec {
    /// Force type.
    #[serde(rename = "type")]
    pub kind: ForceType,
    /// Peak force, N (half_sine; > 0, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak: Option<f64>,
    /// Impulse `∫F dt`, N·s (impulse; > 0, its peak `π·impulse / (2·duration)`
    /// at most 1e9 N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impulse: Option<f64>,
    /// Pulse duration, s (half_sine, impulse).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Pulse start, s (default 0); before the last sample (of the
    /// simulation, or of a fit trial's measurement), else the load would
    /// never act and the request is refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Trace sample times, s, strictly increasing, ≥ 0, the first before
    /// the last sample (as `start`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t: Option<Vec<f64>>,
    /// Trace `F_x`, N, world frame (each at most 1e9 in magnitude).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fx: Option<Vec<f64>>,
    /// Trace `F_y`, N, world frame (each at most 1e9 in magnitude).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fy: Option<Vec<f64>>,
}

impl ForceSpec {
    /// Convert; problems go to `issues` under `base`.
    pub fn resolve(
        &self,
        base: &str,
        direction: Option<Direction>,
        issues: &mut Issues,
    ) -> Option<ForceProfile> {
        let need = |v: Option<f64>, name: &str, issues: &mut Issues| {
            if v.is_none() {
                issues.push(format!("{base}/{name}"), "missing");
            }
            v
        };
        let extra = |names: &[(&str, bool)], issues: &mut Issues| {
            for (n, present) in names {
                if *present {
                    issues.push(
                        format!("{base}/{n}"),
                        format!("not used by type `{:?}`", self.kind).to_lowercase(),
                    );
                }
            }
        };
        let result: Option<Result<ForceProfile, ForceError>> = match self.kind {
            ForceType::HalfSine => {
                extra(
                    &[
                        ("impulse", self.impulse.is_some()),
                        ("t", self.t.is_some()),
                        ("fx", self.fx.is_some()),
                        ("fy", self.fy.is_some()),
                    ],
                    issues,
                );
                let peak = need(self.peak, "peak", issues);
                let dur = need(self.duration, "duration", issues);
                match (peak, dur, direction) {
                    (Some(p), Some(d), Some(u)) => {
                        Some(ForceProfile::half_sine(p, d, self.start.unwrap_or(0.0), u))
                    }
                    _ => None,
                }
            }
            ForceType::Impulse => {
                extra(
                    &[
                        ("peak", self.peak.is_some()),
                        ("t", self.t.is_some()),
                        ("fx", self.fx.is_some()),
                        ("fy", self.fy.is_some()),
                    ],
                    issues,
                );
                let imp = need(self.impulse, "impulse", issues);
                let dur = need(self.duration, "duration", issues);
                match (imp, dur, direction) {
                    (Some(i), Some(d), Some(u)) => {
                        Some(ForceProfile::impulse(i, d, self.start.unwrap_or(0.0), u))
                    }
                    _ => None,
                }
            }
            ForceType::Trace => {
                extra(
                    &[
                        ("peak", self.peak.is_some()),
                        ("impulse", self.impulse.is_some()),
                        ("duration", self.duration.is_some()),
                        ("start", self.start.is_some()),
                    ],
                    issues,
                );
                let mut missing = false;
                for (n, v) in [("t", &self.t), ("fx", &self.fx), ("fy", &self.fy)] {
                    if v.is_none() {
                        issues.push(format!("{base}/{n}"), "missing");
                        missing = true;
                    }
                }
                if missing {
                    None
                } else {
                    Some(ForceProfile::trace(
                        self.t.clone().unwrap_or_default(),
                        self.fx.clone().unwrap_or_default(),
                        self.fy.clone().unwrap_or_default(),
                    ))
                }
            }
        };
        match result? {
            Ok(f) => Some(f),
            Err(e) => {
                issues.force(base, e);
                None
            }
        }
    }
}

/// Integrator tolerances (optional).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a tolerances object, e.g. {"rtol": 1e-9, "atol": 1e-11}"#
)]
pub struct TolerancesSpec {
    /// Relative tolerance per step, in [1e-13, 1e-3] (default 1e-9).
    pub rtol: Option<f64>,
    /// Absolute tolerance per step, in [1e-15, 1e-3] (default 1e-11).
    pub atol: Option<f64>,
}

/// Request of `POST /v1/simulations`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationRequest {
    /// The model (default `{"preset": "human"}`); `gravity: 0` switches
    /// gravity off.
    pub model: Option<ModelSpec>,
    /// Joint spring-dampers (required): explicit or `{subject, activation}`.
    pub joints: JointsSpec,
    /// Posture at t = 0, at rest (default upright).
    pub initial: Option<ConfigurationSpec>,
    /// Spring rest angles (default: the initial posture).
    pub rest: Option<ConfigurationSpec>,
    /// Point of application (default the head CoM).
    pub point: Option<PointSpec>,
    /// The load.
    pub force: ForceSpec,
    /// Force direction `[ux, uy]`, world frame (half_sine, impulse;
    /// normalised; default `[-1, 0]`).
    pub direction: Option<[f64; 2]>,
    /// Simulated time, s (> 0).
    pub duration: f64,
    /// Output samples per second, Hz (default 10 000): samples at
    /// `i / sample_rate`, `i = 0 … round(duration · sample_rate)`. Peaks
    /// and metrics are read from these samples, so a coarse rate misses
    /// a short blow's peaks (at 100 Hz, a 10 ms pulse's HIC15 reads about
    /// 1/100 of its value): keep 10 kHz, NHTSA's rate for head
    /// accelerations, when they matter. With metrics (JSON), HIC judges
    /// every pair of samples within 36 ms of each other, at most
    /// 3 000 000 000 pairs (the worst record found took 1.2 s of one core
    /// in the slowest hour measured; no record costs more than the search
    /// before its block bound plus one test per 32 ends, and that search's
    /// worst took 18.4 s there, inside the 60 s request timeout): beyond,
    /// a 422 on
    /// `/sample_rate` (1 000 000 samples fit at up to 83 kHz; 1 MHz fits
    /// 0.1 s).
    pub sample_rate: Option<f64>,
    /// Hold the initial posture against gravity with a constant preload
    /// `−G(q₀)` (default true; false lets gravity act from t = 0).
    pub gravity_preload: Option<bool>,
    /// Integrator tolerances.
    pub tolerances: Option<TolerancesSpec>,
}

/// Query parameters.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct SimulationQuery {
    /// Encoding (else by `Accept`; default JSON): `json`, `csv` (one row
    /// per sample), `svg` or `png` (angular velocity and acceleration over
    /// time with the force shaded).
    pub format: Option<Format>,
}

impl FormatQuery for SimulationQuery {
    const OFFERED: &'static [Format] = &[Format::Json, Format::Csv, Format::Svg, Format::Png];
    fn format(&self) -> Option<Format> {
        self.format
    }
}

/// A peak: the largest magnitude and when.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct PeakOut {
    /// Signed value at the peak (magnitude for linear acceleration).
    pub value: f64,
    /// Time, s.
    pub time: f64,
}

/// Injury metrics (MODEL.md §7), each present when its inputs are.
#[derive(Debug, Clone, Default, Serialize, ToSchema)]
pub struct MetricsOut {
    /// Largest |angular velocity|, rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_angular_velocity: Option<PeakOut>,
    /// Largest |angular acceleration|, rad/s².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_angular_acceleration: Option<PeakOut>,
    /// Largest resultant linear acceleration, m/s².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_linear_acceleration: Option<PeakOut>,
    /// The same in g (9.80665 m/s²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_linear_acceleration_g: Option<f64>,
    /// HIC15 (windows ≤ 15 ms; FMVSS 208 limit 700), from the resultant
    /// linear acceleration in g, exact over sample pairs. Absent when no
    /// two samples lie within 15 ms of each other (a simulation's
    /// `sample_rate` under 66.7 Hz): it cannot be computed from them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hic15: Option<f64>,
    /// `[t1, t2]` of the HIC15 window, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hic15_window: Option<[f64; 2]>,
    /// HIC36 (windows ≤ 36 ms; limit 1000); absent when no two samples
    /// lie within 36 ms (a `sample_rate` under 27.8 Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hic36: Option<f64>,
    /// `[t1, t2]` of the HIC36 window, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hic36_window: Option<[f64; 2]>,
    /// Sagittal BrIC: `|ω|max / 56.45 rad/s` (Takhounts et al. 2013).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bric: Option<f64>,
    /// Sagittal DAMAGE (Gabler, Crandall & Panzer, Ann. Biomed. Eng.
    /// 47:1971–1981, 2019; online 2018), from the angular acceleration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damage: Option<f64>,
    /// Rowson & Duma (2013) combined concussion probability, 0–1, from the
    /// peak linear (g) and angular (rad/s²) accelerations. Its fitted
    /// cross term is negative (β₃ = −9.2·10⁻⁷ per g·rad/s²), so far beyond
    /// the football head impacts it was fitted to the value falls as a
    /// blow grows (1.5·10⁻⁹ at 2 000 g with 10⁵ rad/s²): read it within
    /// that range only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub concussion_probability: Option<f64>,
}

impl From<&Metrics> for MetricsOut {
    fn from(m: &Metrics) -> Self {
        let p = |p: Option<crate::sim::Peak>| {
            p.map(|p| PeakOut {
                value: p.value,
                time: p.time,
            })
        };
        MetricsOut {
            peak_angular_velocity: p(m.peak_angular_velocity),
            peak_angular_acceleration: p(m.peak_angular_acceleration),
            peak_linear_acceleration: p(m.peak_linear_acceleration),
            peak_linear_acceleration_g: m.peak_linear_acceleration.map(|p| p.value / G0),
            hic15: m.hic15.map(|h| h.value),
            hic15_window: m.hic15.map(|h| [h.t1, h.t2]),
            hic36: m.hic36.map(|h| h.value),
            hic36_window: m.hic36.map(|h| [h.t1, h.t2]),
            bric: m.bric,
            damage: m.damage,
            concussion_probability: m.concussion_probability,
        }
    }
}

/// What the service resolved for a simulation.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SimulationSettings {
    /// Gravity used, m/s² (0 = off).
    pub gravity: f64,
    /// Whether the preload `−G(q₀)` held the initial posture.
    pub gravity_preload: bool,
    /// The preload's generalized torques at C7 and OC, N·m.
    pub preload_torque: [f64; 2],
    /// Spring rest angles `[c7, oc]`, degrees.
    pub rest_deg: [f64; 2],
    /// Torso mode.
    pub torso: &'static str,
    /// Joint values used: `[k_c7, k_oc, b_c7, b_oc]`, N·m/rad and N·m·s/rad.
    pub joints: [f64; 4],
    /// Point of application, head frame, m.
    pub point: [f64; 2],
    /// Integrator.
    pub integrator: &'static str,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Integrator steps taken.
    pub steps: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Output samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub sample_rate: f64,
    /// What `linear_acceleration` is.
    pub linear_acceleration: &'static str,
}

/// Response of `POST /v1/simulations` (JSON).
#[derive(Debug, Serialize, ToSchema)]
pub struct SimulationResponse {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// C7 angle, degrees.
    pub c7_deg: Vec<f64>,
    /// OC angle, degrees.
    pub oc_deg: Vec<f64>,
    /// Torso position, m (0 with a fixed torso).
    pub torso_x: Vec<f64>,
    /// Head angular velocity `θ̇ + φ̇`, rad/s (positive = extension).
    pub angular_velocity: Vec<f64>,
    /// Head angular acceleration, rad/s².
    pub angular_acceleration: Vec<f64>,
    /// Head-CoM kinematic acceleration `[ax, ay]`, world frame, m/s²,
    /// gravity not included. An accelerometer at the CoM, upright, reads
    /// this plus `[0, g]` (expressed in its own axes).
    pub linear_acceleration: Vec<[f64; 2]>,
    /// Applied force `[fx, fy]`, world frame, N.
    pub force: Vec<[f64; 2]>,
    /// Peaks: the kinematic ones (as in `metrics`) and the joints'
    /// largest excursions.
    pub peaks: PeaksOut,
    /// Injury metrics.
    pub metrics: MetricsOut,
    /// Resolved settings.
    pub settings: SimulationSettings,
}

/// Peaks of the response.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PeaksOut {
    /// Largest |angular velocity|, rad/s.
    pub angular_velocity: Option<PeakOut>,
    /// Largest |angular acceleration|, rad/s².
    pub angular_acceleration: Option<PeakOut>,
    /// Largest resultant linear acceleration, m/s².
    pub linear_acceleration: Option<PeakOut>,
    /// The C7 angle farthest from its initial value, degrees (signed:
    /// the angle itself), and its time. The linkage has no joint limits
    /// or end stops (linear springs): a severe load carries
    /// the angles past any physiological range, where the motion is no
    /// longer a neck's, so read this before the metrics.
    pub c7_deg: PeakOut,
    /// The OC angle farthest from its initial value, degrees, and its
    /// time (as `c7_deg`).
    pub oc_deg: PeakOut,
}

/// The sample of `angle` (rad) farthest from its first, in degrees, and
/// its time (the first sample when nothing moves).
fn excursion(t: &[f64], angle: &[f64]) -> PeakOut {
    let start = angle.first().copied().unwrap_or(0.0);
    let (mut best, mut far) = (0, -1.0);
    for (i, a) in angle.iter().enumerate() {
        let d = (a - start).abs();
        if d > far {
            (best, far) = (i, d);
        }
    }
    PeakOut {
        value: angle.get(best).map_or(0.0, |a| a.to_degrees()),
        time: t.get(best).copied().unwrap_or(0.0),
    }
}

struct Prepared {
    spec: ImpactSpec,
    settings: SimulationSettings,
}

/// Refuse a `direction` given with a trace force (at `field`), which
/// would ignore it: a trace's `fx`, `fy` are its world components.
pub(crate) fn check_direction_used(
    direction: Option<[f64; 2]>,
    force: &ForceSpec,
    field: &str,
    issues: &mut Issues,
) {
    if direction.is_some() && force.kind == ForceType::Trace {
        issues.push(
            field,
            "not used by a trace force (its fx, fy are world components)",
        );
    }
}

/// Refuse a load that never acts before `end` (the last time simulated
/// or measured, s; [`ForceProfile::acts_before`]), at its field under
/// `base`.
pub(crate) fn check_load_acts(force: &ForceProfile, base: &str, end: f64, issues: &mut Issues) {
    if let Err(e) = force.acts_before(end) {
        issues.force(base, e);
    }
}

/// Validate a simulation request; `metrics`: whether the answer holds the
/// injury metrics (JSON), whose HIC is held to [`MAX_HIC_PAIRS`].
fn prepare(
    req: &SimulationRequest,
    limits: &crate::config::Limits,
    metrics: bool,
) -> ApiResult<Prepared> {
    let mut issues = Issues::default();
    let model = resolve_model(&req.model, &mut issues);
    let joints = req.joints.resolve("/joints", &mut issues);
    let initial = resolve_initial(&req.initial, "/initial", &mut issues);
    let rest = match &req.rest {
        Some(c) => c.resolve("/rest", &mut issues),
        None => initial,
    };
    let direction = resolve_direction(req.direction, "/direction", &mut issues);
    check_direction_used(req.direction, &req.force, "/direction", &mut issues);
    let force = req.force.resolve("/force", direction, &mut issues);
    let rate = req.sample_rate.unwrap_or(10_000.0);
    if !rate.is_finite() || rate <= 0.0 {
        issues.push("/sample_rate", "must be a positive finite rate in Hz");
    }
    if !req.duration.is_finite() || req.duration <= 0.0 {
        issues.push("/duration", "must be a positive finite time in s");
    } else if rate.is_finite() && rate > 0.0 {
        let n = sample_count(req.duration, rate);
        if n < 2.0 {
            // One sample, at 0: no motion to report, and a load would be
            // judged against a window of 0 s.
            issues.push(
                "/sample_rate",
                format!(
                    "{} Hz over the {} s duration gives 1 sample (at 0 s); the trace needs at least 2: raise \
                     sample_rate (10 kHz is usual) or lengthen the duration",
                    crate::model::shown(rate),
                    crate::model::shown(req.duration)
                ),
            );
        } else if let Some(f) = &force {
            check_load_acts(f, "/force", (n - 1.0) / rate, &mut issues);
        }
        if n > limits.max_samples as f64 {
            issues.push(
                "/duration",
                format!(
                    "duration × sample_rate gives {n} samples, over the limit of {} (--max-samples); shorten the \
                     duration or lower sample_rate",
                    limits.max_samples
                ),
            );
        } else if metrics {
            let pairs = hic_pairs_of(n as usize, |i| i as f64 / rate, 0.036);
            if pairs > MAX_HIC_PAIRS {
                issues.push(
                    "/sample_rate",
                    format!(
                        "the metrics' HIC judges every pair of samples within 36 ms of each other: {n} samples at {} Hz \
                         give {pairs} pairs, over the limit of {MAX_HIC_PAIRS}; lower sample_rate (NHTSA asks 10 kHz), \
                         shorten the duration, or ask for CSV (no metrics)",
                        crate::model::shown(rate)
                    ),
                );
            }
        }
    }
    let mut tol = Tolerances {
        max_steps: limits.max_integrator_steps,
        ..Tolerances::default()
    };
    if let Some(t) = &req.tolerances {
        if let Some(r) = t.rtol {
            if (1e-13..=1e-3).contains(&r) {
                tol.rtol = r;
            } else {
                issues.push("/tolerances/rtol", "must be within [1e-13, 1e-3]");
            }
        }
        if let Some(a) = t.atol {
            if (1e-15..=1e-3).contains(&a) {
                tol.atol = a;
            } else {
                issues.push("/tolerances/atol", "must be within [1e-15, 1e-3]");
            }
        }
    }
    let Some(model) = model else {
        return issues.finish(None);
    };
    let point = resolve_point(&req.point, "/point", &model, &mut issues);
    issues.finish(Some(()))?;
    let (Some(joints), Some(initial), Some(rest), Some(force), Some(point)) =
        (joints, initial, rest, force, point)
    else {
        return Err(ApiError::internal("simulation validation incomplete"));
    };
    let preload = if req.gravity_preload.unwrap_or(true) {
        Preload::Gravity
    } else {
        Preload::None
    };
    let anat = model.anatomy;
    let g0 = crate::model::dynamics::gravity_force(&anat, &crate::model::Pose::new(&initial));
    let settings = SimulationSettings {
        gravity: anat.g(),
        gravity_preload: preload == Preload::Gravity,
        preload_torque: if preload == Preload::Gravity {
            [-g0[0], -g0[1]]
        } else {
            [0.0, 0.0]
        },
        rest_deg: [rest.theta.to_degrees(), rest.phi.to_degrees()],
        torso: anat.torso().name(),
        joints: [joints.k_c7, joints.k_oc, joints.b_c7, joints.b_oc],
        point: [point.x, point.y],
        integrator: "adaptive Dormand–Prince 8(5,3) (DOP853) with its 7th-order dense output, restarted at force breakpoints",
        rtol: tol.rtol,
        atol: tol.atol,
        steps: 0,
        evaluations: 0,
        samples: 0,
        sample_rate: rate,
        linear_acceleration: "head-CoM kinematic acceleration, world frame, gravity not included",
    };
    Ok(Prepared {
        spec: ImpactSpec {
            setup: Setup {
                anatomy: anat,
                joints,
                initial,
                rest: (rest.theta, rest.phi),
                preload,
                point,
                tolerances: tol,
            },
            force,
            duration: req.duration,
            sample_rate: rate,
            time_limit: Some(Duration::from_secs_f64(limits.max_sim_seconds.max(0.001))),
        },
        settings,
    })
}

fn sim_error(e: SimError, limits: &crate::config::Limits) -> ApiError {
    match e {
        SimError::Integrate(IntegrateError::TooManySteps(n)) => ApiError::invalid_field(
            "/duration",
            format!(
                "the integration needed more than {n} steps (--max-integrator-steps); shorten the duration or loosen \
                 /tolerances. Joints far stiffer or more damped than a neck's also cause it: the integrator is explicit, \
                 so its steps shrink to their time scale (damping b_c7 = 1e6 N·m·s/rad needs steps under a microsecond; \
                 paper Table II's reach 78 N·m/rad and 6 N·m·s/rad)"
            ),
        ),
        SimError::Integrate(IntegrateError::Stopped(crate::sim::CANCELLED)) => {
            ApiError::abandoned()
        }
        SimError::Integrate(IntegrateError::Stopped(why)) => ApiError::invalid_field(
            "/duration",
            format!(
                "the simulation was stopped ({why}; --max-sim-seconds = {})",
                limits.max_sim_seconds
            ),
        ),
        SimError::Integrate(IntegrateError::Failed { t, reason }) => ApiError::invalid_field(
            "/force",
            format!(
                "the integration failed at t = {} s ({reason}): the load drives the model out of its valid range, or a /joints or /model value is extreme enough to overflow",
                crate::model::shown(t)
            ),
        ),
        SimError::Singular => ApiError::invalid_field("/model", e.to_string()),
    }
}

/// Simulate an impact.
///
/// The linkage has no joint limits or end stops (linear springs): a
/// severe load carries the angles past any physiological range, where
/// the motion is no longer a neck's (subject 1 relaxed under the paper's
/// 3000 N / 25 ms half-sine passes 180° at C7). `peaks.c7_deg` and
/// `peaks.oc_deg` give the largest excursions.
#[utoipa::path(post, path = "/v1/simulations", tag = "simulation",
    request_body = SimulationRequest,
    params(SimulationQuery),
    responses(
        (status = 200, description = "The sampled response. CSV columns: `t,c7_deg,oc_deg,torso_x,angular_velocity,angular_acceleration,linear_acceleration_x,linear_acceleration_y,force_x,force_y`. `linear_acceleration` is the head CoM's kinematic acceleration in the world frame, without gravity: to compare with an accelerometer, add `[0, g]` and rotate into the sensor's axes.",
         body = SimulationResponse,
         content(
            (SimulationResponse = "application/json"),
            (String = "text/csv"),
            (String = "image/svg+xml"),
            (Vec<u8> = "image/png"),
         )),
        (status = 400, description = "Body is not valid JSON", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "No offered encoding is acceptable", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values, or over the sample, step or time limits; `errors` names each field", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn simulations(
    State(state): State<AppState>,
    Negotiated(_, format): Negotiated<SimulationQuery>,
    ApiJson(req): ApiJson<SimulationRequest>,
) -> ApiResult<Response> {
    let limits = state.limits;
    state
        .blocking_cancellable(move |cancel| {
            let mut p = prepare(&req, &limits, format == Format::Json)?;
            let tr = crate::sim::simulate(&p.spec, &|| cancel.is_cancelled())
                .map_err(|e| sim_error(e, &limits))?;
            metrics::counter!("headneck_integrator_steps_total").increment(tr.stats.steps as u64);
            p.settings.steps = tr.stats.steps;
            p.settings.evaluations = tr.stats.evaluations;
            p.settings.samples = tr.t.len();
            encode(tr, p.settings, format, cancel)
        })
        .await
}

/// The columns of a simulation's CSV, in order.
const SIMULATION_CSV_COLUMNS: [&str; 10] = [
    "t",
    "c7_deg",
    "oc_deg",
    "torso_x",
    "angular_velocity",
    "angular_acceleration",
    "linear_acceleration_x",
    "linear_acceleration_y",
    "force_x",
    "force_y",
];

fn encode(
    tr: ImpactTrace,
    settings: SimulationSettings,
    format: Format,
    cancel: &crate::http::Cancel,
) -> ApiResult<Response> {
    match format {
        Format::Csv => {
            let mut out = String::with_capacity(tr.t.len() * 160);
            out.push_str(&SIMULATION_CSV_COLUMNS.join(","));
            out.push('\n');
            for i in 0..tr.t.len() {
                let v = [
                    tr.t[i],
                    tr.theta[i].to_degrees(),
                    tr.phi[i].to_degrees(),
                    tr.torso_x[i],
                    tr.angular_velocity[i],
                    tr.angular_acceleration[i],
                    tr.linear_acceleration[i][0],
                    tr.linear_acceleration[i][1],
                    tr.force[i][0],
                    tr.force[i][1],
                ];
                push_csv_row(&mut out, &v);
            }
            Ok(encoding::body(Format::Csv, out.into_bytes()))
        }
        Format::Svg | Format::Png => {
            let t_ms: Vec<f64> = tr.t.iter().map(|t| t * 1e3).collect();
            let fmag: Vec<f64> = tr.force.iter().map(|f| f[0].hypot(f[1])).collect();
            let plot = TimePlot {
                title: "Head response",
                x: &t_ms,
                x_label: "time (ms)",
                panels: vec![
                    Panel {
                        y_label: "angular velocity (rad/s)",
                        series: vec![Series {
                            label: "ω",
                            y: &tr.angular_velocity,
                        }],
                    },
                    Panel {
                        y_label: "angular acceleration (rad/s²)",
                        series: vec![Series {
                            label: "α",
                            y: &tr.angular_acceleration,
                        }],
                    },
                ],
                shade: Some(Series {
                    label: "force",
                    y: &fmag,
                }),
                shade_label: "force (N)",
            };
            if format == Format::Svg {
                let s = render::time_plot_svg(&plot).map_err(ApiError::internal)?;
                Ok(encoding::body(Format::Svg, s.into_bytes()))
            } else {
                let b = render::time_plot_png(&plot).map_err(ApiError::internal)?;
                Ok(encoding::body(Format::Png, b))
            }
        }
        _ => {
            let metrics = MetricsOut::from(&tr.metrics_until(&|| cancel.is_cancelled())?);
            let peaks = PeaksOut {
                angular_velocity: metrics.peak_angular_velocity,
                angular_acceleration: metrics.peak_angular_acceleration,
                linear_acceleration: metrics.peak_linear_acceleration,
                c7_deg: excursion(&tr.t, &tr.theta),
                oc_deg: excursion(&tr.t, &tr.phi),
            };
            encoding::json(&SimulationResponse {
                c7_deg: tr.theta.iter().map(|v| v.to_degrees()).collect(),
                oc_deg: tr.phi.iter().map(|v| v.to_degrees()).collect(),
                t: tr.t,
                torso_x: tr.torso_x,
                angular_velocity: tr.angular_velocity,
                angular_acceleration: tr.angular_acceleration,
                linear_acceleration: tr.linear_acceleration,
                force: tr.force,
                peaks,
                metrics,
                settings,
            })
        }
    }
}

/// Measured sagittal kinematics.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct KinematicsRequest {
    /// Sample times, s, strictly increasing. With an angular or linear
    /// acceleration, on average at most 15 ms apart (HIC15's window; head
    /// impacts are sampled at 10 kHz): coarser times, or times in
    /// milliseconds, are refused, as HIC and DAMAGE would read near 0 or
    /// wrong. With a linear acceleration, HIC judges every pair of samples
    /// within 36 ms of each other, at most 3 000 000 000 pairs (the worst
    /// record found took 1.2 s of one core in the slowest hour measured;
    /// no record costs more than the search before its block bound plus
    /// one test per 32 ends, and that search's worst took 18.4 s there,
    /// inside the 60 s request timeout): 1 000 000 samples fit at up to
    /// 83 kHz; more
    /// pairs get a 422 on `/t`.
    pub t: Vec<f64>,
    /// Head angular velocity, rad/s (for BrIC and its peak); each at most
    /// 1e9 in magnitude, as the two below (beyond any head motion: a unit
    /// or file error).
    pub angular_velocity: Option<Vec<f64>>,
    /// Head angular acceleration, rad/s² (for DAMAGE, the probability and
    /// its peak).
    pub angular_acceleration: Option<Vec<f64>>,
    /// Head-CoM linear acceleration, m/s²: `[[ax, ay], ...]` components or
    /// `[a, ...]` resultants (≥ 0), one form throughout (for HIC, the
    /// probability and its peak); a pair's resultant at most 1e9.
    #[schema(value_type = Option<Vec<serde_json::Value>>)]
    pub linear_acceleration: Option<serde_json::Value>,
}

/// Largest magnitude a measured series may have (rad/s, rad/s², m/s²):
/// orders of magnitude beyond any head motion (a woodpecker's peck is
/// ≈ 1 000 g, 10⁴ m/s²), so a value over it is a unit or file error, and
/// HIC's and DAMAGE's arithmetic stays far from overflow below it.
const MAX_KINEMATIC_MAGNITUDE: f64 = 1e9;

fn check_series(name: &str, v: &[f64], n: usize, issues: &mut Issues) {
    if v.len() != n {
        issues.push(
            format!("/{name}"),
            format!("has {} samples but t has {n}", v.len()),
        );
    } else if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        issues.push(format!("/{name}/{i}"), "must be a finite number");
    } else if let Some(i) = v.iter().position(|x| x.abs() > MAX_KINEMATIC_MAGNITUDE) {
        issues.push(
            format!("/{name}/{i}"),
            format!(
                "{} is beyond any head motion (at most 1e9 in magnitude, SI units: rad/s, rad/s², m/s²)",
                crate::model::shown(v[i])
            ),
        );
    }
}

/// Longest mean sample interval HIC and DAMAGE are computed on, s: HIC15's
/// window. Coarser, a 15 ms window holds at most one interval (HIC15 read
/// 0 with times in milliseconds: a 10 kHz series 0.1 apart), and DAMAGE's
/// oscillator (period 2π/√23493 s ≈ 41 ms) gets under three samples a
/// period.
const MAX_IMPACT_SAMPLE_INTERVAL: f64 = 0.015;

/// Refuse sample times too coarse for HIC and DAMAGE (see
/// [`MAX_IMPACT_SAMPLE_INTERVAL`]); `t` is valid (≥ 2 samples, strictly
/// increasing).
fn check_impact_sampling(t: &[f64], issues: &mut Issues) {
    let n = t.len();
    let mean = (t[n - 1] - t[0]) / (n - 1) as f64;
    if mean > MAX_IMPACT_SAMPLE_INTERVAL {
        issues.push(
            "/t",
            format!(
                "samples are {} s apart on average, wider than HIC15's 15 ms window: HIC and DAMAGE need impact-rate \
                 sampling (NHTSA asks 10 kHz for head accelerations). Times are seconds: a series in milliseconds reads \
                 1000 times slow",
                crate::model::shown(mean)
            ),
        );
    }
}

/// The metrics of a checked request; [`ApiError::abandoned`] once
/// `stop()` holds.
fn metrics_of(
    req: &KinematicsRequest,
    max_samples: usize,
    stop: &dyn Fn() -> bool,
) -> ApiResult<MetricsOut> {
    let mut issues = Issues::default();
    let n = req.t.len();
    if n < 2 {
        issues.push("/t", "needs at least 2 samples");
    } else if n > max_samples {
        issues.push(
            "/t",
            format!("{n} samples exceed the limit of {max_samples} (--max-samples)"),
        );
    } else if let Some(i) = req.t.iter().position(|x| !x.is_finite()) {
        issues.push(format!("/t/{i}"), "must be a finite number");
    } else if let Some(i) = req.t.windows(2).position(|w| w[1] <= w[0]) {
        issues.push(format!("/t/{}", i + 1), "times must be strictly increasing");
    }
    if let Some(w) = &req.angular_velocity {
        check_series("angular_velocity", w, n, &mut issues);
    }
    if let Some(a) = &req.angular_acceleration {
        check_series("angular_acceleration", a, n, &mut issues);
    }
    let lin: Option<Vec<f64>> = match &req.linear_acceleration {
        None | Some(serde_json::Value::Null) => None,
        Some(serde_json::Value::Array(items)) => {
            let mut out = Vec::with_capacity(items.len());
            let pairs = items.first().is_some_and(|x| x.is_array());
            for (i, it) in items.iter().enumerate() {
                if it.is_array() != pairs && (it.is_array() || it.is_number()) {
                    issues.push(
                        format!("/linear_acceleration/{i}"),
                        format!(
                            "mixes {} with the first sample's {}: give [ax, ay] pairs throughout, or resultants \
                             throughout",
                            if pairs { "a resultant" } else { "an [ax, ay] pair" },
                            if pairs { "[ax, ay] pair" } else { "resultant" },
                        ),
                    );
                    break;
                }
                match it {
                    serde_json::Value::Number(x) => {
                        let a = x.as_f64().unwrap_or(f64::NAN);
                        if a < 0.0 {
                            issues.push(
                                format!("/linear_acceleration/{i}"),
                                format!(
                                    "{} is negative, but a resultant is a magnitude; give a signed component as \
                                     [ax, ay] pairs",
                                    crate::model::shown(a)
                                ),
                            );
                            break;
                        }
                        out.push(a)
                    }
                    serde_json::Value::Array(p)
                        if p.len() == 2 && p.iter().all(|x| x.is_number()) =>
                    {
                        let (ax, ay) = (
                            p[0].as_f64().unwrap_or(f64::NAN),
                            p[1].as_f64().unwrap_or(f64::NAN),
                        );
                        out.push(ax.hypot(ay));
                    }
                    _ => {
                        issues.push(
                            format!("/linear_acceleration/{i}"),
                            "must be a number or an [ax, ay] pair",
                        );
                        break;
                    }
                }
            }
            // After a bad item the series is cut short: its length says
            // nothing more.
            if out.len() == items.len() {
                check_series("linear_acceleration", &out, n, &mut issues);
            }
            Some(out)
        }
        Some(_) => {
            issues.push(
                "/linear_acceleration",
                "must be an array of numbers or of [ax, ay] pairs",
            );
            None
        }
    };
    if issues.is_empty() && (req.angular_acceleration.is_some() || lin.is_some()) {
        check_impact_sampling(&req.t, &mut issues);
    }
    if issues.is_empty() && lin.is_some() {
        let pairs = hic_pairs(&req.t, 0.036);
        if pairs > MAX_HIC_PAIRS {
            issues.push(
                "/t",
                format!(
                    "HIC judges every pair of samples within 36 ms of each other: these {n} times give {pairs} pairs, \
                     over the limit of {MAX_HIC_PAIRS}; resample more coarsely (NHTSA asks 10 kHz) or send a shorter \
                     record"
                ),
            );
        }
    }
    if req.angular_velocity.is_none() && req.angular_acceleration.is_none() && lin.is_none() {
        issues.push(
            crate::http::error::WHOLE_BODY,
            "give at least one of angular_velocity, angular_acceleration, linear_acceleration",
        );
    }
    issues.finish(Some(()))?;
    let m = kinematic_metrics_until(
        &req.t,
        req.angular_velocity.as_deref(),
        req.angular_acceleration.as_deref(),
        lin.as_deref(),
        stop,
    )?;
    Ok(MetricsOut::from(&m))
}

/// Parse the CSV form: a header row naming the columns, one row per
/// sample; with the file line of each sample.
fn parse_csv(bytes: &[u8]) -> ApiResult<(KinematicsRequest, Vec<u64>)> {
    let (mut rdr, sep, mut at) = crate::http::csv_upload::reader(bytes);
    let headers = rdr
        .headers()
        .map_err(|e| ApiError::malformed(format!("CSV header: {e}")))?
        .clone();
    let known = [
        "t",
        "angular_velocity",
        "angular_acceleration",
        "linear_acceleration_x",
        "linear_acceleration_y",
        "linear_acceleration",
    ];
    if let Some(twice) = crate::http::csv_upload::repeated_column(&headers) {
        return Err(crate::http::csv_upload::repeated_column_error("", twice));
    }
    // The other columns of this service's own simulation CSV, so its
    // output can be posted back as is; read and ignored. Any other name is
    // refused, so a misspelt column is not silently left out.
    let ignored = || {
        SIMULATION_CSV_COLUMNS
            .iter()
            .filter(|c| !known.contains(c))
            .copied()
            .collect::<Vec<_>>()
            .join(", ")
    };
    for h in headers.iter() {
        if !known.contains(&h) && !SIMULATION_CSV_COLUMNS.contains(&h) {
            return Err(ApiError::invalid_field(
                format!("/{}", crate::http::extract::escape(h)),
                format!(
                    "unknown CSV column `{h}`; known: {} (and, ignored, the other columns of a \
                     simulation's CSV: {})",
                    known.join(", "),
                    ignored()
                ),
            ));
        }
    }
    let idx = |name: &str| headers.iter().position(|h| h == name);
    let Some(it) = idx("t") else {
        return Err(ApiError::invalid_field("/t", "the CSV needs a `t` column"));
    };
    let cols: Vec<(&str, Option<usize>)> = known[1..].iter().map(|n| (*n, idx(n))).collect();
    let mut t = Vec::new();
    let mut lines = Vec::new();
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
    for rec in rdr.records() {
        let rec = rec.map_err(|e| ApiError::malformed(e.to_string()))?;
        let line = at.of(&rec);
        let row = lines.len();
        if !crate::http::csv_upload::row_cells(sep, &headers, &rec, line, "", row)? {
            continue;
        }
        let cell = |k: usize, name: &str| -> ApiResult<f64> {
            crate::http::csv_upload::number(rec.get(k).unwrap_or(""), line)
                .map_err(|m| ApiError::invalid_field(format!("/{name}/{row}"), m))
        };
        t.push(cell(it, "t")?);
        lines.push(line);
        for (c, (name, k)) in cols.iter().enumerate() {
            if let Some(k) = k {
                data[c].push(cell(*k, name)?);
            }
        }
    }
    let take = |name: &str| {
        cols.iter()
            .position(|c| c.0 == name && c.1.is_some())
            .map(|c| data[c].clone())
    };
    let lin = match (
        take("linear_acceleration_x"),
        take("linear_acceleration_y"),
        take("linear_acceleration"),
    ) {
        (Some(x), Some(y), None) => Some(serde_json::Value::Array(
            x.iter()
                .zip(&y)
                .map(|(a, b)| serde_json::json!([a, b]))
                .collect(),
        )),
        (None, None, Some(a)) => Some(serde_json::json!(a)),
        (None, None, None) => None,
        _ => {
            return Err(ApiError::invalid_field(
                "/linear_acceleration",
                "give linear_acceleration_x and linear_acceleration_y together, or linear_acceleration alone",
            ));
        }
    };
    let req = KinematicsRequest {
        t,
        angular_velocity: take("angular_velocity"),
        angular_acceleration: take("angular_acceleration"),
        linear_acceleration: lin,
    };
    Ok((req, lines))
}

/// Field errors of a CSV body with the file line of a sample they name
/// (`/t/5` → "CSV line 7: …"), as the cell parser's have it.
fn with_csv_lines(
    errors: Vec<crate::http::error::FieldError>,
    lines: &[u64],
) -> Vec<crate::http::error::FieldError> {
    errors
        .into_iter()
        .map(|mut e| {
            let at = e.field.rsplit_once('/').and_then(|(column, k)| {
                let k = k.parse::<usize>().ok()?;
                (column.len() > 1 && !column[1..].contains('/')).then(|| lines.get(k))?
            });
            if let Some(line) = at {
                e.message = format!("CSV line {line}: {}", e.message);
            }
            e
        })
        .collect()
}

/// Injury metrics of measured kinematics.
#[utoipa::path(post, path = "/v1/kinematics/metrics", tag = "simulation",
    request_body(
        description = "JSON, or `text/csv` with a header row naming the columns: `t` and any of `angular_velocity`, `angular_acceleration`, `linear_acceleration_x` + `linear_acceleration_y` or `linear_acceleration`; one row per sample. Separated by commas, tabs or semicolons (taken from the header row); numbers with a decimal point.",
        content(
            (KinematicsRequest = "application/json"),
            (String = "text/csv"),
        )
    ),
    params(JsonOnlyQuery),
    responses(
        (status = 200, description = "The metrics object, each metric present when its inputs are", body = MetricsOut),
        (status = 400, description = "Body is not valid JSON or CSV", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is neither JSON nor CSV, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values; `errors` names each field (for CSV, `/column/k`, k the sample index from 0, the message giving the line in the file)", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn kinematics_metrics(
    State(state): State<AppState>,
    _: JsonOnly,
    req: axum::extract::Request,
) -> ApiResult<Response> {
    let ct = req.headers().get(header::CONTENT_TYPE).cloned();
    let ct = ct.as_ref();
    let is_csv = ct.and_then(|v| v.to_str().ok()).is_some_and(|v| {
        v.split(';')
            .next()
            .unwrap_or("")
            .trim()
            .eq_ignore_ascii_case("text/csv")
    });
    crate::http::extract::identity_encoded(req.headers())?;
    if !is_csv && !is_json(ct) {
        return Err(ApiError::unsupported_media_type(
            "expected `Content-Type: application/json` or `text/csv`",
        ));
    }
    let body = crate::http::extract::body_bytes(req, &state).await?;
    let max = state.limits.max_samples;
    state
        .blocking_cancellable(move |cancel| {
            let stop = || cancel.is_cancelled();
            if is_csv {
                let (req, lines) = parse_csv(&body)?;
                let m = metrics_of(&req, max, &stop)
                    .map_err(|e| e.rename_fields(|errors| with_csv_lines(errors, &lines)))?;
                encoding::json(&m)
            } else {
                encoding::json(&metrics_of(&parse_json(&body)?, max, &stop)?)
            }
        })
        .await
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A metrics request answers with a stop that never holds and ends
    /// 503 (abandoned) with one that holds: `metrics_of` passes its stop
    /// to HIC's search (the route hands it the request's `Cancel`).
    #[test]
    fn metrics_of_ends_when_its_stop_holds() {
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-4).collect();
        let body = serde_json::json!({"t": t, "linear_acceleration": vec![100.0; 2000]});
        let req: KinematicsRequest = serde_json::from_value(body).unwrap();
        let m = metrics_of(&req, 1_000_000, &|| false).unwrap();
        assert!(m.hic15.is_some() && m.hic36.is_some());
        let e = metrics_of(&req, 1_000_000, &|| true).unwrap_err();
        assert_eq!(e.status(), axum::http::StatusCode::SERVICE_UNAVAILABLE);
        assert!(format!("{e:?}").contains("abandoned"), "{e:?}");
    }
}
