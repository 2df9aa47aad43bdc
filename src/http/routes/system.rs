//! Liveness, readiness, metrics and the OpenAPI document.

use axum::{
    Json, Router,
    extract::State,
    http::header,
    response::{IntoResponse, Response},
    routing::get,
};
use serde::Serialize;
use utoipa::ToSchema;

use crate::http::{ApiError, AppState, openapi};

/// Routes of this module.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics))
        .route("/openapi.yaml", get(openapi_yaml))
}

/// Health or readiness status.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// `ok` when healthy or ready.
    pub status: &'static str,
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "system",
    responses((status = 200, description = "The process is alive (also while the job store opens at start, when every other route answers 503)", body = Health)))]
pub async fn healthz() -> Json<Health> {
    alive()
}

/// `/healthz`'s answer (also while the job store opens, before the routes
/// serve).
pub(crate) fn alive() -> Json<Health> {
    Json(Health { status: "ok" })
}

/// Readiness: the job store answers (and the SQLite store's directory is writable).
///
/// A PostgreSQL store keeps nothing in the data directory, so a read-only
/// file system does not make the service unready.
#[utoipa::path(get, path = "/readyz", tag = "system",
    responses(
        (status = 200, description = "Ready to serve", body = Health),
        (status = 503, description = "The data directory is not usable or the job store (SQLite or PostgreSQL) does not answer", body = crate::http::error::Problem,
         content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    let dir = state.data_dir.clone();
    let pool = state.pool.clone();
    let probe = tokio::task::spawn_blocking(move || {
        if !pool.store().shared() {
            std::fs::create_dir_all(&dir)?;
            let p = dir.join(".readyz");
            std::fs::write(&p, b"ok")?;
            std::fs::remove_file(&p)?;
        }
        if pool.store().ping() {
            Ok(())
        } else {
            Err(std::io::Error::other("the job store does not answer"))
        }
    })
    .await;
    match probe {
        Ok(Ok(())) => Ok(Json(Health { status: "ok" })),
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "not ready");
            Err(ApiError::busy(
                5,
                "not ready: the data directory is not writable or the job store does not answer",
            ))
        }
        Err(e) => Err(ApiError::internal(e)),
    }
}

/// Prometheus text exposition: `headneck_http_requests_total` and
/// `headneck_http_request_duration_seconds` (histogram) by method, route
/// and status; `headneck_http_requests_in_flight`,
/// `headneck_http_requests_shed_total` (refused beyond `--max-in-flight`,
/// or on a spare connection beyond `--max-connections`)
/// and `headneck_http_connections_open`; `headneck_jobs_queued`,
/// `headneck_jobs_running`, `headneck_jobs_submitted_total` and
/// `headneck_job_duration_seconds` by kind and outcome;
/// `headneck_integrator_steps_total`; `headneck_sweep_cells_total`;
/// `headneck_computations_running` (holding a `--max-concurrent` slot) and
/// `headneck_computations_stopped_total` (ended early because their
/// request was abandoned: timed out, or the client went away).
#[utoipa::path(get, path = "/metrics", tag = "system",
    responses((status = 200, description = "Prometheus text format", body = String, content_type = "text/plain")))]
pub async fn metrics(State(state): State<AppState>) -> Response {
    // Queue depth is read from the store at scrape time (any process may
    // have queued jobs there).
    let pool = state.pool.clone();
    if let Ok(Ok(n)) = tokio::task::spawn_blocking(move || pool.store().queued()).await {
        metrics::gauge!("headneck_jobs_queued").set(n as f64);
    }
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        state.metrics.render(),
    )
        .into_response()
}

/// This document.
#[utoipa::path(get, path = "/openapi.yaml", tag = "system",
    responses((status = 200, description = "The OpenAPI 3.1 document", body = String, content_type = "application/yaml")))]
pub async fn openapi_yaml() -> Response {
    (
        [(header::CONTENT_TYPE, "application/yaml")],
        openapi::yaml(),
    )
        .into_response()
}
