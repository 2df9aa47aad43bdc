//! `POST /v1/sweeps`: FRA, FLA and ratio over a C7 × OC grid (paper
//! Figs. 3, 6), as JSON, CSV, NPY, SVG or PNG.

use axum::{Router, extract::State, response::Response, routing::post};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::{
    http::{
        ApiError, ApiResult, AppState,
        encoding::{self, Format, FormatQuery, Negotiated, Rows, push_csv_row},
        extract::ApiJson,
        types::{
            Issues, ModelSpec, PointSpec, ProfileSpec, ResolvedProfile, resolve_direction,
            resolve_model, resolve_profile,
        },
    },
    model::Direction,
    render::{self, Heatmap, Marker},
    study::sweep::{AngleRange, Contact, SweepError, SweepGrids, SweepSpec, sweep, sweep_rows},
};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/sweeps", post(sweeps))
}

/// An inclusive grid of angles.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a range object, e.g. {"from": -40, "to": 40, "steps": 81}"#
)]
pub struct RangeSpec {
    /// First angle, degrees in [-180, 180].
    pub from: f64,
    /// Last angle, degrees in [-180, 180]; may be below `from` (the axis
    /// then descends).
    pub to: f64,
    /// Number of grid points, ends included, ≥ 1. One is the single angle
    /// `from = to` (a `to` elsewhere, which one point cannot include, is a
    /// 422); more than 1 needs `to` ≠ `from`, the points at least 1e-9°
    /// apart. At most 1 000 000 on one axis, and the grid within the cell
    /// limits.
    pub steps: i64,
}

/// Plane contact.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a plane object, e.g. {"normal": [-1, 0]}"#
)]
pub struct PlaneSpec {
    /// Unit normal `[nx, ny]` (normalised by the service), world frame,
    /// pointing from the plane toward the head. `[-1, 0]`: a vertical
    /// plane in front of the face. The contact is sought on the profile
    /// only: `human_face` runs vertex → forehead → chin, so a plane behind
    /// the head (`nx > 0`) meets its vertex point, not the occiput, which
    /// no built-in profile holds (give a `profile` that does).
    pub normal: [f64; 2],
}

/// Where the force acts: `{"point": <point>}` (fixed on the head) or
/// `{"plane": {"normal"}, "profile"?}` (in each cell, the profile vertex
/// deepest toward the plane: minimum `p_world · n`, the first on ties).
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    expecting = r#"a contact object: {"point": {"landmark": "com"}} or {"plane": {"normal": [-1, 0]}}"#
)]
pub struct ContactSpec {
    /// A fixed head point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<PointSpec>,
    /// A plane.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane: Option<PlaneSpec>,
    /// Plane mode: candidate contact points (default: the model preset's
    /// built-in profile, `human_face` or `woodpecker_beak`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileSpec>,
}

/// Request of `POST /v1/sweeps`.
#[derive(Debug, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    /// The model (default `{"preset": "human"}`).
    pub model: Option<ModelSpec>,
    /// Rows: C7 angles.
    pub c7_deg: RangeSpec,
    /// Columns: OC angles.
    pub oc_deg: RangeSpec,
    /// Point or plane contact.
    pub contact: ContactSpec,
    /// Force direction `[ux, uy]`, world frame (normalised). Default: the
    /// plane normal in plane mode, `[-1, 0]` in point mode.
    pub direction: Option<[f64; 2]>,
}

/// Grid whose values an NPY, SVG or PNG response carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Field {
    /// FRA, rad/s² per N.
    Fra,
    /// FLA, m/s² per N.
    Fla,
    /// FRA/FLA, rad/m.
    Ratio,
}

/// Query parameters.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct SweepQuery {
    /// Encoding (else by `Accept`; default JSON): `json`, `csv` (long
    /// form, one row per cell), `npy` (one grid, shape `[c7 steps, oc
    /// steps]`), `svg` or `png` (heatmap of one grid).
    pub format: Option<Format>,
    /// Grid for `npy`, `svg`, `png`: `fra` (default), `fla`, `ratio`.
    pub field: Option<Field>,
}

impl FormatQuery for SweepQuery {
    const OFFERED: &'static [Format] = &[
        Format::Json,
        Format::Csv,
        Format::Npy,
        Format::Svg,
        Format::Png,
    ];
    fn format(&self) -> Option<Format> {
        self.format
    }
}

/// A cell of the grid and its value.
#[derive(Debug, Serialize, ToSchema)]
pub struct CellValue {
    /// C7 angle, degrees.
    pub c7_deg: f64,
    /// OC angle, degrees.
    pub oc_deg: f64,
    /// FRA there, rad/s² per N (signed).
    pub fra: f64,
    /// FLA there, m/s² per N.
    pub fla: f64,
    /// Ratio there, rad/m.
    pub ratio: Option<f64>,
    /// Plane mode: the contact point, head frame, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<[f64; 2]>,
}

/// Extremes of the grid.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepSummaryOut {
    /// Cell of minimum |FRA|.
    pub min_abs_fra: CellValue,
    /// Cell of maximum |FRA|.
    pub max_abs_fra: CellValue,
    /// Cell of maximum ratio (`null` if FLA is 0 everywhere).
    pub max_ratio: Option<CellValue>,
    /// `max |FRA| / min |FRA|` over the grid (`null` when min is 0).
    pub fra_span: Option<f64>,
}

/// What the service resolved.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SweepSettings {
    /// `point` or `plane`.
    pub contact: &'static str,
    /// Unit force direction, world frame.
    pub direction: [f64; 2],
    /// Plane mode: unit normal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 2]>,
    /// Plane mode: built-in profile name, or `custom`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// Point mode: the point, head frame, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
    /// Model preset the parameters started from.
    pub preset: &'static str,
}

/// Response of `POST /v1/sweeps` (JSON).
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepResponse<'a> {
    /// Row angles (C7), degrees.
    pub c7_deg: &'a [f64],
    /// Column angles (OC), degrees.
    pub oc_deg: &'a [f64],
    /// FRA, rad/s² per N, `[c7][oc]`.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub fra: Rows<'a>,
    /// FLA, m/s² per N, `[c7][oc]`.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub fla: Rows<'a>,
    /// `|FRA|/FLA`, rad/m, `[c7][oc]`; `null` where FLA = 0.
    #[schema(value_type = Vec<Vec<Option<f64>>>)]
    pub ratio: Rows<'a>,
    /// Plane mode: contact point of each cell, head frame `[x, y]`, m,
    /// `[c7][oc]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<Vec<[f64; 2]>>>)]
    pub contact: Option<ContactRows<'a>>,
    /// Extremes.
    pub summary: SweepSummaryOut,
    /// Resolved settings.
    pub settings: SweepSettings,
}

/// Contact points per cell, serialised as `[[[x, y], ...], ...]`.
#[derive(Debug)]
pub struct ContactRows<'a> {
    index: &'a [u32],
    cols: usize,
    vertices: &'a [crate::model::HeadPoint],
}

impl Serialize for ContactRows<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut outer = s.serialize_seq(Some(self.index.len() / self.cols.max(1)))?;
        for row in self.index.chunks(self.cols.max(1)) {
            let pts: Vec<[f64; 2]> = row
                .iter()
                .map(|&k| {
                    let v = self.vertices[k as usize];
                    [v.x, v.y]
                })
                .collect();
            outer.serialize_element(&pts)?;
        }
        outer.end()
    }
}

/// A validated sweep.
struct Prepared {
    spec: SweepSpec,
    settings: SweepSettings,
}

/// Closest grid points, degrees: far above the rounding of `from + (to −
/// from)·i/(n − 1)` within ±180° (≈ 1e-13°), so the axis is strictly
/// monotonic, as its plots and every reader of a grid assume.
const MIN_SPACING_DEG: f64 = 1e-9;

/// Most steps of one axis: the result lists every axis angle (a job's
/// result too, read whole on every `GET /v1/jobs/{id}`), so a 1 × 20 000 000
/// job grid would carry 400 MB of JSON; 10⁶ keeps every grid the API
/// promises to answer synchronously (API.md: up to 10⁶ cells).
pub const MAX_AXIS_STEPS: usize = 1_000_000;

fn range(
    r: &RangeSpec,
    base: &str,
    max_steps: usize,
    flag: &str,
    issues: &mut Issues,
) -> Option<AngleRange> {
    let from = issues.angle_deg(&format!("{base}/from"), r.from);
    let to = issues.angle_deg(&format!("{base}/to"), r.to);
    if r.steps < 1 {
        issues.push(
            format!("{base}/steps"),
            format!("must be at least 1 (got {})", r.steps),
        );
        return None;
    }
    if r.steps as u64 > MAX_AXIS_STEPS as u64 && max_steps > MAX_AXIS_STEPS {
        issues.push(
            format!("{base}/steps"),
            format!(
                "{} exceeds the {MAX_AXIS_STEPS} steps an axis may have (every axis angle is listed in \
                 the result, a job's too)",
                r.steps
            ),
        );
        return None;
    }
    if r.steps as u64 > max_steps as u64 {
        issues.push(
            format!("{base}/steps"),
            format!(
                "{} exceeds the grid limit of {max_steps} cells ({flag})",
                r.steps
            ),
        );
        return None;
    }
    from?;
    to?;
    let (from, to) = (r.from, r.to);
    if r.steps == 1 && from != to {
        issues.push(
            format!("{base}/steps"),
            format!(
                "1 step is one angle, so it cannot include both ends {}° and {}°: set to = from, or steps ≥ 2",
                crate::model::shown(from),
                crate::model::shown(to)
            ),
        );
        return None;
    }
    if r.steps > 1 {
        let spacing = (to - from).abs() / (r.steps - 1) as f64;
        if from == to {
            issues.push(
                format!("{base}/steps"),
                format!(
                    "from and to are both {}°: {} steps would repeat one angle; use steps 1",
                    crate::model::shown(from),
                    r.steps
                ),
            );
            return None;
        } else if spacing < MIN_SPACING_DEG {
            issues.push(
                format!("{base}/steps"),
                format!(
                    "{} steps from {}° to {}° are {}° apart, under the {MIN_SPACING_DEG}° the grid resolves; use \
                     fewer steps",
                    r.steps,
                    crate::model::shown(from),
                    crate::model::shown(to),
                    crate::model::shown(spacing)
                ),
            );
            return None;
        }
    }
    Some(AngleRange {
        from: r.from,
        to: r.to,
        steps: r.steps as usize,
    })
}

fn prepare(req: &SweepRequest, max_cells: usize, flag: &str) -> ApiResult<Prepared> {
    let mut issues = Issues::default();
    let model = resolve_model(&req.model, &mut issues);
    let c7 = range(&req.c7_deg, "/c7_deg", max_cells, flag, &mut issues);
    let oc = range(&req.oc_deg, "/oc_deg", max_cells, flag, &mut issues);
    if let (Some(c7), Some(oc)) = (c7, oc) {
        let cells = c7.steps as u128 * oc.steps as u128;
        if cells > max_cells as u128 {
            // Named at the longer axis (the one to shorten first).
            let field = if oc.steps > c7.steps {
                "/oc_deg/steps"
            } else {
                "/c7_deg/steps"
            };
            issues.push(
                field,
                format!(
                    "{} × {} = {cells} cells exceed the grid limit of {max_cells} ({flag})",
                    c7.steps, oc.steps
                ),
            );
        }
    }
    let Some(model) = model else {
        return issues.finish(None);
    };
    let c = &req.contact;
    let contact = match (&c.point, &c.plane) {
        (Some(p), None) => {
            if c.profile.is_some() {
                issues.push("/contact/profile", "only used with `plane` contact");
            }
            p.resolve("/contact/point", &model, &mut issues)
                .map(|p| (Contact::Point(p), None))
        }
        (None, Some(plane)) => {
            let n = resolve_direction(Some(plane.normal), "/contact/plane/normal", &mut issues);
            let prof = resolve_profile(c.profile.as_ref(), "/contact/profile", &model, &mut issues);
            match (n, prof) {
                (Some(normal), Some(ResolvedProfile { name, profile })) => Some((
                    Contact::Plane { normal, profile },
                    Some(name.unwrap_or("custom").to_string()),
                )),
                _ => None,
            }
        }
        (Some(_), Some(_)) => {
            issues.push("/contact", "give either `point` or `plane`, not both");
            None
        }
        (None, None) => {
            issues.push("/contact", "give `point` or `plane`");
            None
        }
    };
    let default_dir = match &contact {
        Some((Contact::Plane { normal, .. }, _)) => *normal,
        _ => Direction::BACKWARD,
    };
    let direction = match req.direction {
        None => Some(default_dir),
        Some(d) => resolve_direction(Some(d), "/direction", &mut issues),
    };
    issues.finish(Some(()))?;
    let (Some((contact, profile)), Some(direction), Some(c7), Some(oc)) =
        (contact, direction, c7, oc)
    else {
        return Err(ApiError::internal("sweep validation incomplete"));
    };
    let u = direction.unit();
    let settings = SweepSettings {
        contact: if profile.is_some() { "plane" } else { "point" },
        direction: [u.x, u.y],
        normal: match &contact {
            Contact::Plane { normal, .. } => Some([normal.unit().x, normal.unit().y]),
            Contact::Point(_) => None,
        },
        profile,
        point: match &contact {
            Contact::Point(p) => Some([p.x, p.y]),
            Contact::Plane { .. } => None,
        },
        preset: model.preset.name(),
    };
    Ok(Prepared {
        spec: SweepSpec {
            anatomy: model.anatomy,
            c7,
            oc,
            contact,
            direction,
        },
        settings,
    })
}

fn cell(g: &SweepGrids, spec: &SweepSpec, row: usize, col: usize) -> CellValue {
    let k = row * g.oc_deg.len() + col;
    let contact = match (&spec.contact, &g.contact) {
        (Contact::Plane { profile, .. }, Some(idx)) => {
            let v = profile.vertices()[idx[k] as usize];
            Some([v.x, v.y])
        }
        _ => None,
    };
    CellValue {
        c7_deg: g.c7_deg[row],
        oc_deg: g.oc_deg[col],
        fra: g.fra[k],
        fla: g.fla[k],
        ratio: g.ratio[k].is_finite().then_some(g.ratio[k]),
        contact,
    }
}

/// FRA, FLA and ratio over a grid of postures.
#[utoipa::path(post, path = "/v1/sweeps", tag = "studies",
    request_body = SweepRequest,
    params(SweepQuery),
    responses(
        (status = 200, description = "The grids. JSON: `SweepResponse`; CSV: `c7_deg,oc_deg,fra,fla,ratio[,contact_x,contact_y]` one row per cell (ratio empty where FLA = 0); NPY: `<f8` array of shape `[c7 steps, oc steps]` of `?field` (NaN where undefined); SVG/PNG: a heatmap of `?field` with the min/max |FRA| cells marked.",
         body = SweepResponse,
         content(
            (SweepResponse = "application/json"),
            (String = "text/csv"),
            (Vec<u8> = "application/octet-stream"),
            (String = "image/svg+xml"),
            (Vec<u8> = "image/png"),
         )),
        (status = 202, description = "Over `--max-grid-cells` (and within `--max-job-grid-cells`): queued as a `sweep` job, answered as JSON; its result lists the grids as `.npy` files. Asked with another `?format` such a grid is a 422 on `?format`, and with an `Accept` refusing JSON a 406, never JSON in the place of what was asked", body = super::jobs::JobOut,
         headers(("Location" = String, description = "The job's URL"))),
        (status = 400, description = "Body is not valid JSON", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 406, description = "No offered encoding is acceptable (for a grid run as a job: the Accept refuses JSON)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the size limit", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid values (including grids over the job limit); `errors` names each field", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "Job queue full (large grids)", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn sweeps(
    State(state): State<AppState>,
    headers: axum::http::HeaderMap,
    Negotiated(query, format): Negotiated<SweepQuery>,
    ApiJson(req): ApiJson<SweepRequest>,
) -> ApiResult<Response> {
    let field = query.field.unwrap_or(Field::Fra);
    let query_format = query.format;
    let limits = state.limits;
    let pool = state.pool.clone();
    state
        .blocking_cancellable(move |cancel| {
            let p = prepare(
                &req,
                limits.max_job_grid_cells.max(limits.max_grid_cells),
                "--max-job-grid-cells",
            )?;
            let cells = p.spec.c7.steps * p.spec.oc.steps;
            if cells > limits.max_grid_cells {
                // Too large to answer synchronously: a background job,
                // answered as JSON (its grids are the job's `.npy` files).
                // A caller who asked for another encoding gets no JSON in
                // its place: a 422 on an explicit `?format`, a 406 when
                // its Accept refuses JSON.
                if format != Format::Json {
                    if let Some(asked) = query_format {
                        return Err(ApiError::invalid_field(
                            "?format",
                            format!(
                                "a grid of {cells} cells (over --max-grid-cells, {}) runs as a background \
                                 job, answered as JSON, its grids then .npy files of the job: ask without \
                                 `?format={}`, or for at most {} cells",
                                limits.max_grid_cells,
                                asked.name(),
                                limits.max_grid_cells
                            ),
                        ));
                    }
                    if crate::http::encoding::negotiate(None, &headers, &[Format::Json]).is_err() {
                        return Err(ApiError::not_acceptable(format!(
                            "a grid of {cells} cells (over --max-grid-cells, {}) runs as a background job, \
                             answered as JSON, which the Accept refuses: accept application/json, or ask \
                             for at most {} cells",
                            limits.max_grid_cells, limits.max_grid_cells
                        )));
                    }
                }
                let text = serde_json::to_string(&req).map_err(ApiError::internal)?;
                return super::jobs::accepted(&pool, "sweep", &text);
            }
            let grids = sweep(&p.spec, &|| cancel.is_cancelled()).map_err(|e| match e {
                SweepError::Singular { .. } => ApiError::invalid_field("/model", e.to_string()),
                SweepError::Cancelled => ApiError::abandoned(),
            })?;
            metrics::counter!("headneck_sweep_cells_total").increment(grids.fra.len() as u64);
            encode(&p, &grids, format, field)
        })
        .await
}

/// Result of a sweep job: the grids are files (`GET /v1/jobs/{id}/result/fra.npy`, …).
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepJobResult {
    /// `[c7 steps, oc steps]`.
    pub shape: [usize; 2],
    /// Row angles (C7), degrees.
    pub c7_deg: Vec<f64>,
    /// Column angles (OC), degrees.
    pub oc_deg: Vec<f64>,
    /// Extremes.
    pub summary: SweepSummaryOut,
    /// Resolved settings.
    pub settings: SweepSettings,
    /// URLs of the grids as NumPy `.npy` (`<f8`, C order): `fra`, `fla`,
    /// `ratio` of shape `[c7 steps, oc steps]`, and in plane mode `contact`,
    /// each cell's contact point `[x, y]` (head frame, m), shape `[c7
    /// steps, oc steps, 2]`.
    pub files: std::collections::BTreeMap<String, String>,
}

/// Run a stored `sweep` job in blocks of rows, reporting progress between
/// them, and write the grids as `.npy` files under `dir`.
pub fn run_job(
    job: &crate::jobs::Job,
    limits: &crate::config::Limits,
    store: &dyn crate::jobs::JobStore,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<String, String> {
    let req: SweepRequest = serde_json::from_str(&job.request)
        .map_err(|e| format!("stored request unreadable: {e}"))?;
    let p = prepare(
        &req,
        limits.max_job_grid_cells.max(limits.max_grid_cells),
        "--max-job-grid-cells",
    )
    .map_err(|e| e.problem().detail)?;
    let (nr, nc) = (p.spec.c7.steps, p.spec.oc.steps);
    let mut all = SweepGrids {
        c7_deg: Vec::with_capacity(nr),
        oc_deg: Vec::new(),
        fra: Vec::with_capacity(nr * nc),
        fla: Vec::with_capacity(nr * nc),
        ratio: Vec::with_capacity(nr * nc),
        contact: matches!(p.spec.contact, Contact::Plane { .. })
            .then(|| Vec::with_capacity(nr * nc)),
    };
    let block = nr.div_ceil(50).max(1);
    for start in (0..nr).step_by(block) {
        if !progress(start as f64 / nr as f64) {
            return Err("cancelled".into());
        }
        let part =
            sweep_rows(&p.spec, start..start + block, &|| false).map_err(|e| e.to_string())?;
        all.c7_deg.extend(part.c7_deg);
        all.oc_deg = part.oc_deg;
        all.fra.extend(part.fra);
        all.fla.extend(part.fla);
        all.ratio.extend(part.ratio);
        if let (Some(a), Some(b)) = (all.contact.as_mut(), part.contact) {
            a.extend(b);
        }
    }
    let mut files = std::collections::BTreeMap::new();
    for (name, data) in [("fra", &all.fra), ("fla", &all.fla), ("ratio", &all.ratio)] {
        let bytes = render::npy_f64(&[nr, nc], data).map_err(|e| e.to_string())?;
        store
            .put_file(&job.id, &format!("{name}.npy"), &bytes)
            .map_err(|e| format!("cannot keep results: {e}"))?;
        files.insert(
            name.to_string(),
            format!("/v1/jobs/{}/result/{name}.npy", job.id),
        );
    }
    // Plane mode: each cell's contact point, as the synchronous answer
    // gives it (head frame, m), made from the vertex indices as written.
    if let (Some(idx), Contact::Plane { profile, .. }) = (&all.contact, &p.spec.contact) {
        let v = profile.vertices();
        let xy = (0..2 * idx.len()).map(|i| {
            let p = v[idx[i / 2] as usize];
            if i % 2 == 0 { p.x } else { p.y }
        });
        let bytes = render::npy_f64_of(&[nr, nc, 2], xy).map_err(|e| e.to_string())?;
        store
            .put_file(&job.id, "contact.npy", &bytes)
            .map_err(|e| format!("cannot keep results: {e}"))?;
        files.insert(
            "contact".to_string(),
            format!("/v1/jobs/{}/result/contact.npy", job.id),
        );
    }
    metrics::counter!("headneck_sweep_cells_total").increment((nr * nc) as u64);
    let s = all.summary();
    let summary = SweepSummaryOut {
        min_abs_fra: cell(&all, &p.spec, s.min_abs_fra.row, s.min_abs_fra.col),
        max_abs_fra: cell(&all, &p.spec, s.max_abs_fra.row, s.max_abs_fra.col),
        max_ratio: s.max_ratio.map(|e| cell(&all, &p.spec, e.row, e.col)),
        fra_span: (s.min_abs_fra.value != 0.0)
            .then(|| s.max_abs_fra.value.abs() / s.min_abs_fra.value.abs()),
    };
    serde_json::to_string(&SweepJobResult {
        shape: [nr, nc],
        c7_deg: all.c7_deg.clone(),
        oc_deg: all.oc_deg.clone(),
        summary,
        settings: p.settings,
        files,
    })
    .map_err(|e| e.to_string())
}

fn encode(p: &Prepared, g: &SweepGrids, format: Format, field: Field) -> ApiResult<Response> {
    let nc = g.oc_deg.len();
    let s = g.summary();
    let values = match field {
        Field::Fra => &g.fra,
        Field::Fla => &g.fla,
        Field::Ratio => &g.ratio,
    };
    match format {
        Format::Json => {
            let summary = SweepSummaryOut {
                min_abs_fra: cell(g, &p.spec, s.min_abs_fra.row, s.min_abs_fra.col),
                max_abs_fra: cell(g, &p.spec, s.max_abs_fra.row, s.max_abs_fra.col),
                max_ratio: s.max_ratio.map(|e| cell(g, &p.spec, e.row, e.col)),
                fra_span: (s.min_abs_fra.value != 0.0)
                    .then(|| s.max_abs_fra.value.abs() / s.min_abs_fra.value.abs()),
            };
            let contact = match (&p.spec.contact, &g.contact) {
                (Contact::Plane { profile, .. }, Some(index)) => Some(ContactRows {
                    index,
                    cols: nc,
                    vertices: profile.vertices(),
                }),
                _ => None,
            };
            encoding::json(&SweepResponse {
                c7_deg: &g.c7_deg,
                oc_deg: &g.oc_deg,
                fra: Rows {
                    data: &g.fra,
                    cols: nc,
                },
                fla: Rows {
                    data: &g.fla,
                    cols: nc,
                },
                ratio: Rows {
                    data: &g.ratio,
                    cols: nc,
                },
                contact,
                summary,
                settings: p.settings.clone(),
            })
        }
        Format::Csv => {
            let plane = g.contact.is_some();
            let mut out = String::with_capacity(g.fra.len() * 64);
            out.push_str("c7_deg,oc_deg,fra,fla,ratio");
            if plane {
                out.push_str(",contact_x,contact_y");
            }
            out.push('\n');
            for i in 0..g.c7_deg.len() {
                for j in 0..nc {
                    let k = i * nc + j;
                    let mut row = [
                        g.c7_deg[i],
                        g.oc_deg[j],
                        g.fra[k],
                        g.fla[k],
                        g.ratio[k],
                        0.0,
                        0.0,
                    ];
                    let mut n = 5;
                    if let (Some(idx), Contact::Plane { profile, .. }) =
                        (&g.contact, &p.spec.contact)
                    {
                        let v = profile.vertices()[idx[k] as usize];
                        (row[5], row[6], n) = (v.x, v.y, 7);
                    }
                    push_csv_row(&mut out, &row[..n]);
                }
            }
            Ok(encoding::body(Format::Csv, out.into_bytes()))
        }
        Format::Npy => {
            let bytes =
                render::npy_f64(&[g.c7_deg.len(), nc], values).map_err(ApiError::internal)?;
            Ok(encoding::body(Format::Npy, bytes))
        }
        Format::Svg | Format::Png => {
            let (label, diverging) = match field {
                Field::Fra => ("FRA (rad/s² per N)", true),
                Field::Fla => ("FLA (m/s² per N)", false),
                Field::Ratio => ("|FRA|/FLA (rad/m)", false),
            };
            let markers = vec![
                Marker {
                    x: s.min_abs_fra.oc_deg,
                    y: s.min_abs_fra.c7_deg,
                    label: format!("min |FRA| {:.3}", s.min_abs_fra.value.abs()),
                },
                Marker {
                    x: s.max_abs_fra.oc_deg,
                    y: s.max_abs_fra.c7_deg,
                    label: format!("max |FRA| {:.3}", s.max_abs_fra.value.abs()),
                },
            ];
            let title = match &p.settings.profile {
                Some(name) => format!("{label} — plane contact, profile {name}"),
                None => format!("{label} — fixed point"),
            };
            let h = Heatmap {
                title: &title,
                x: &g.oc_deg,
                y: &g.c7_deg,
                x_label: "OC angle φ (deg)",
                y_label: "C7 angle θ (deg)",
                values,
                colorbar_label: label,
                diverging,
                markers: &markers,
            };
            if format == Format::Svg {
                let svg = render::heatmap_svg(&h).map_err(ApiError::internal)?;
                Ok(encoding::body(Format::Svg, svg.into_bytes()))
            } else {
                let png = render::heatmap_png(&h).map_err(ApiError::internal)?;
                Ok(encoding::body(Format::Png, png))
            }
        }
    }
}
