//! `GET /v1/jobs`, `GET /v1/jobs/{id}`, `DELETE /v1/jobs/{id}`.

use crate::http::encoding::{JsonOnly, JsonOnlyQuery};
use axum::{
    Json, Router,
    extract::{Path, State},
    routing::get,
};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::{
    config::Limits,
    http::{ApiError, ApiResult, AppState, encoding},
    jobs::{Executor, Job, JobError, Status, rfc3339},
};

/// Runs the service's job kinds: `fit`, `sweep` and `activation_study`.
pub struct JobExecutor {
    /// Limits applied to stored requests.
    pub limits: Limits,
    /// Where result files go.
    pub store: std::sync::Arc<dyn crate::jobs::JobStore>,
}

impl Executor for JobExecutor {
    fn run(
        &self,
        job: &Job,
        progress: &mut dyn FnMut(f64) -> bool,
        stopped: &(dyn Fn() -> bool + Sync),
    ) -> Result<String, String> {
        match job.kind.as_str() {
            "fit" => super::fits::run_job(job, self.limits.max_samples, progress, stopped),
            "sweep" => super::sweeps::run_job(job, &self.limits, &*self.store, progress),
            "activation_study" => super::studies::run_job(job, progress),
            other => Err(format!("unknown job kind {other}")),
        }
    }
}

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/jobs", get(list))
        .route("/v1/jobs/{id}", get(show).delete(cancel))
        .route("/v1/jobs/{id}/result/{file}", get(result_file))
}

/// A background job.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobOut {
    /// Random UUID.
    pub id: String,
    /// Kind: `fit` (`POST /v1/fits`), `sweep` (a `POST /v1/sweeps` grid
    /// above `--max-grid-cells`) or `activation_study` (a
    /// `POST /v1/studies/activation` over its simulation limit).
    pub kind: String,
    /// State.
    pub status: Status,
    /// Progress, 0–1 (per optimiser generation for fits).
    pub progress: f64,
    /// RFC 3339, UTC.
    pub created_at: String,
    /// Start of the last attempt.
    pub started_at: Option<String>,
    /// End.
    pub finished_at: Option<String>,
    /// Attempts started (a job left running by a crash is retried, at most 3 times).
    pub attempts: u32,
    /// The result, when succeeded: for a `fit`, a `FitResultOut`; for a
    /// `sweep`, a `SweepJobResult`; for an `activation_study`, an
    /// `ActivationResponse` (schemas below).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub result: Option<serde_json::Value>,
    /// The error, when failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl From<Job> for JobOut {
    fn from(j: Job) -> Self {
        JobOut {
            id: j.id,
            kind: j.kind,
            status: j.status,
            progress: j.progress,
            created_at: rfc3339(j.created_at),
            started_at: j.started_at.map(rfc3339),
            finished_at: j.finished_at.map(rfc3339),
            attempts: j.attempts,
            result: j.result.and_then(|r| serde_json::from_str(&r).ok()),
            error: j.error,
        }
    }
}

/// Queue a job of `kind` with its request and answer `202 Accepted` with
/// the job and its `Location` (503 + `Retry-After` when the queue is full).
/// Blocking: call on the blocking pool.
pub fn accepted(
    pool: &crate::jobs::Pool,
    kind: &str,
    request: &str,
) -> ApiResult<axum::response::Response> {
    use axum::response::IntoResponse;
    let job = pool.submit(kind, request).map_err(|e| match e {
        crate::jobs::SubmitError::Full(n) => ApiError::busy(
            5,
            format!("the job queue is full ({n} queued; --max-queued)"),
        ),
        crate::jobs::SubmitError::Store(e) => job_error(e),
    })?;
    let location = format!("/v1/jobs/{}", job.id);
    Ok((
        axum::http::StatusCode::ACCEPTED,
        [(axum::http::header::LOCATION, location)],
        Json(JobOut::from(job)),
    )
        .into_response())
}

/// Map job-layer errors.
pub fn job_error(e: JobError) -> ApiError {
    match e {
        JobError::NotFound(id) => ApiError::not_found(format!("no job with id {id}")),
        JobError::Finished(s) => ApiError::conflict(format!(
            "the job has already ended ({s}); nothing to cancel"
        )),
        JobError::Store(m) => {
            tracing::error!(error = %m, "job store failed");
            ApiError::busy(5, "the job store is unavailable; retry later")
        }
    }
}

/// Query of `GET /v1/jobs`.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Only jobs in this state.
    pub status: Option<String>,
    /// Page size, 1–1000 (default 50).
    pub limit: Option<i64>,
    /// Jobs to skip (default 0).
    pub offset: Option<i64>,
    /// Encoding: `json` only (the default).
    pub format: Option<encoding::Format>,
}

impl encoding::FormatQuery for ListQuery {
    const OFFERED: &'static [encoding::Format] = &[encoding::Format::Json];
    fn format(&self) -> Option<encoding::Format> {
        self.format
    }
}

/// A page of jobs.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobList {
    /// Jobs, newest first.
    pub jobs: Vec<JobOut>,
    /// Jobs matching the filter.
    pub total: usize,
    /// Page size used.
    pub limit: usize,
    /// Offset used.
    pub offset: usize,
}

/// List jobs, newest first.
#[utoipa::path(get, path = "/v1/jobs", tag = "jobs", params(ListQuery),
    responses(
        (status = 200, description = "A page of jobs", body = JobList),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad status, limit, offset or format", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn list(
    State(state): State<AppState>,
    encoding::Negotiated(q, _): encoding::Negotiated<ListQuery>,
) -> ApiResult<Json<JobList>> {
    let status = match q.status.as_deref() {
        None => None,
        Some(s) => Some(Status::from_name(s).ok_or_else(|| {
            ApiError::invalid_field(
                "?status",
                "must be queued, running, succeeded, failed or cancelled",
            )
        })?),
    };
    let limit = q.limit.unwrap_or(50);
    if !(1..=1000).contains(&limit) {
        return Err(ApiError::invalid_field("?limit", "must be 1 to 1000"));
    }
    let offset = q.offset.unwrap_or(0);
    if offset < 0 {
        return Err(ApiError::invalid_field("?offset", "must not be negative"));
    }
    let pool = state.pool.clone();
    let (jobs, total) = tokio::task::spawn_blocking(move || {
        pool.store().list(status, limit as usize, offset as usize)
    })
    .await
    .map_err(ApiError::internal)?
    .map_err(job_error)?;
    Ok(Json(JobList {
        jobs: jobs.into_iter().map(JobOut::from).collect(),
        total,
        limit: limit as usize,
        offset: offset as usize,
    }))
}

/// One job, with its progress, and its result when done.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id"), JsonOnlyQuery),
    responses(
        (status = 200, description = "The job", body = JobOut),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "`?format` other than `json`, or an unknown query parameter", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn show(
    State(state): State<AppState>,
    Path(id): Path<String>,
    _: JsonOnly,
) -> ApiResult<Json<JobOut>> {
    let pool = state.pool.clone();
    let job = tokio::task::spawn_blocking(move || pool.store().get(&id))
        .await
        .map_err(ApiError::internal)?
        .map_err(job_error)?;
    Ok(Json(job.into()))
}

/// Cancel a queued job at once or a running one within a second.
#[utoipa::path(delete, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id"), JsonOnlyQuery),
    responses(
        (status = 200, description = "The job, now cancelled", body = JobOut),
        (status = 406, description = "The `Accept` header refuses JSON, the only encoding here", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "`?format` other than `json`, or an unknown query parameter", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has already finished", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn cancel(
    State(state): State<AppState>,
    Path(id): Path<String>,
    _: JsonOnly,
) -> ApiResult<Json<JobOut>> {
    let pool = state.pool.clone();
    let job = tokio::task::spawn_blocking(move || pool.cancel(&id))
        .await
        .map_err(ApiError::internal)?
        .map_err(job_error)?;
    Ok(Json(job.into()))
}

/// A result file of a finished job (sweep jobs: `fra.npy`, `fla.npy`,
/// `ratio.npy`, and `contact.npy` in plane mode).
#[utoipa::path(get, path = "/v1/jobs/{id}/result/{file}", tag = "jobs",
    params(("id" = String, Path, description = "Job id"), ("file" = String, Path, description = "`fra.npy`, `fla.npy`, `ratio.npy` or (plane contact) `contact.npy`")),
    responses(
        (status = 200, description = "NumPy `.npy`, `<f8`: shape `[c7 steps, oc steps]`, or for `contact.npy` `[c7 steps, oc steps, 2]` (each cell's contact point `[x, y]`, head frame, m)", body = Vec<u8>, content_type = "application/octet-stream"),
        (status = 404, description = "No such job or file", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has not succeeded", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds", body = crate::http::error::Problem, content_type = "application/problem+json"),
    ))]
pub async fn result_file(
    State(state): State<AppState>,
    Path((id, file)): Path<(String, String)>,
) -> ApiResult<axum::response::Response> {
    if !["fra.npy", "fla.npy", "ratio.npy", "contact.npy"].contains(&file.as_str()) {
        return Err(ApiError::not_found(format!(
            "no result file {file}; sweep jobs have fra.npy, fla.npy, ratio.npy, and contact.npy in plane mode"
        )));
    }
    let pool = state.pool.clone();
    let stored = tokio::task::spawn_blocking(move || -> ApiResult<crate::jobs::StoredFile> {
        let job = pool.store().get(&id).map_err(job_error)?;
        if job.status != Status::Succeeded {
            return Err(ApiError::conflict(format!(
                "the job is {}; results exist once it has succeeded",
                job.status.name()
            )));
        }
        pool.store()
            .file(&id, &file)
            .map_err(job_error)?
            .ok_or_else(|| ApiError::not_found(format!("job {id} has no {file}")))
    })
    .await
    .map_err(ApiError::internal)??;
    Ok(crate::http::stream::file(encoding::Format::Npy, stored))
}
