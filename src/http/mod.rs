//! The HTTP shell: routes, extraction and validation, errors, metrics and
//! the OpenAPI document. Handlers translate requests into domain calls and
//! run anything heavier than microseconds on the blocking pool.

pub mod access;
pub mod csv_upload;
pub mod encoding;
pub mod error;
pub mod extract;
pub mod listen;
mod metrics;
pub mod openapi;
mod routes;
pub mod serve;
mod stream;
pub(crate) mod strict;
pub mod types;

use std::{path::PathBuf, sync::Arc, time::Duration};

use axum::{
    Router,
    extract::{DefaultBodyLimit, Request},
    http::{HeaderName, StatusCode},
    middleware,
    response::{IntoResponse, Response},
};
use tokio::sync::Semaphore;
use tower_http::{
    catch_panic::CatchPanicLayer,
    classify::ServerErrorsFailureClass,
    request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer},
    timeout::TimeoutLayer,
    trace::{DefaultOnResponse, TraceLayer},
};

pub use error::{ApiError, ApiResult};

use crate::config::Limits;

/// State shared by all handlers.
#[derive(Clone)]
pub struct AppState {
    /// Request limits.
    pub limits: Limits,
    /// Data directory.
    pub data_dir: PathBuf,
    /// Bounds the number of heavy computations running at once.
    heavy: Arc<Semaphore>,
    /// Bounds the `/v1/*` requests in flight (`--max-in-flight`).
    in_flight: Arc<Semaphore>,
    /// Renders Prometheus text.
    metrics: metrics_exporter_prometheus::PrometheusHandle,
    /// Background jobs.
    pub pool: Arc<crate::jobs::Pool>,
    /// Bearer tokens.
    access: Arc<access::Access>,
    /// CORS, when origins are configured.
    cors: Option<tower_http::cors::CorsLayer>,
}

impl AppState {
    /// State for the given limits and data directory: opens the job store
    /// (`data_dir/jobs.sqlite3`), recovers jobs a crash left running and
    /// starts the workers.
    pub fn new(limits: Limits, data_dir: PathBuf) -> Result<AppState, String> {
        Self::open(limits, data_dir, None)
    }

    /// State whose jobs live in the PostgreSQL database at `database_url`
    /// when given (shared with every replica using it), else in SQLite in
    /// the data directory.
    pub fn open(
        limits: Limits,
        data_dir: PathBuf,
        database_url: Option<&str>,
    ) -> Result<AppState, String> {
        Self::open_waiting(limits, data_dir, database_url, Duration::ZERO, &|| false)
    }

    /// [`AppState::open`], waiting up to `wait` for a PostgreSQL database
    /// that cannot be reached yet ([`crate::jobs::PgStore::connect_waiting`];
    /// `stop()` true ends the wait).
    pub fn open_waiting(
        limits: Limits,
        data_dir: PathBuf,
        database_url: Option<&str>,
        wait: Duration,
        stop: &dyn Fn() -> bool,
    ) -> Result<AppState, String> {
        let store: Arc<dyn crate::jobs::JobStore> = match database_url {
            Some(url) => Arc::new(
                crate::jobs::PgStore::connect_waiting(url, wait, stop)
                    .map_err(|e| e.to_string())?,
            ),
            None => Arc::new(crate::jobs::SqliteStore::open(&data_dir).map_err(|e| e.to_string())?),
        };
        let pool = crate::jobs::Pool::start(
            store.clone(),
            Arc::new(routes::jobs::JobExecutor { limits, store }),
            crate::jobs::PoolConfig {
                workers: limits.workers,
                max_queued: limits.max_queued,
                retention: Duration::from_secs_f64(
                    (limits.job_retention_hours * 3600.0).clamp(0.0, 1e10),
                ),
                lease: Duration::from_secs_f64(limits.job_lease_seconds.clamp(1.0, 1e6)),
            },
        )
        .map_err(|e| e.to_string())?;
        Ok(AppState {
            heavy: Arc::new(Semaphore::new(limits.max_concurrent.max(1))),
            in_flight: Arc::new(Semaphore::new(limits.max_in_flight.max(1))),
            limits,
            data_dir,
            metrics: metrics::handle(),
            pool,
            access: Arc::new(access::Access::open()),
            cors: None,
        })
    }

    /// Require `access`'s tokens and allow `cors_origins` cross-origin.
    pub fn with_access(
        mut self,
        access: access::Access,
        cors_origins: &[String],
    ) -> Result<AppState, access::AccessError> {
        self.access = Arc::new(access);
        self.cors = access::cors(cors_origins)?;
        Ok(self)
    }

    /// Run `f` on the blocking pool, at most `max_concurrent` at once.
    pub async fn blocking<T, F>(&self, f: F) -> ApiResult<T>
    where
        T: Send + 'static,
        F: FnOnce() -> ApiResult<T> + Send + 'static,
    {
        self.blocking_cancellable(move |_| f()).await
    }

    /// [`AppState::blocking`] for long computations: `f` gets a [`Cancel`]
    /// that is set when the request is abandoned (the request timeout
    /// fired or the client went away), so the computation stops instead of
    /// holding a core and a concurrency slot for nobody.
    pub async fn blocking_cancellable<T, F>(&self, f: F) -> ApiResult<T>
    where
        T: Send + 'static,
        F: FnOnce(&Cancel) -> ApiResult<T> + Send + 'static,
    {
        let cancel = Cancel::default();
        let _guard = CancelOnDrop(cancel.clone());
        let permit = self
            .heavy
            .clone()
            .acquire_owned()
            .await
            .map_err(ApiError::internal)?;
        tokio::task::spawn_blocking(move || {
            let _permit = permit;
            // Dropped after the count below: a scrape never sees the
            // computation gone and its stop not yet counted.
            let _running = Running::start();
            let out = if cancel.is_cancelled() {
                Err(ApiError::abandoned())
            } else {
                f(&cancel)
            };
            // Counted when it stopped for nobody: neither an answer nor
            // another error made after the request was dropped.
            if matches!(&out, Err(e) if e.is_abandoned()) {
                ::metrics::counter!("headneck_computations_stopped_total").increment(1);
            }
            out
        })
        .await
        .map_err(ApiError::internal)?
    }
}

/// Set when the request that started a computation is gone (timed out or
/// the client disconnected): long computations poll it and stop.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<std::sync::atomic::AtomicBool>);

impl Cancel {
    /// Whether the computation should stop.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Sets the flag when dropped: the handler's future is dropped when the
/// timeout fires or the connection closes.
struct CancelOnDrop(Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        (self.0).0.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

/// `headneck_computations_running`: up while a computation holds its
/// `--max-concurrent` slot on the blocking pool, down when it ends
/// (however it ends: a panic unwinds through the drop).
struct Running;

impl Running {
    fn start() -> Running {
        ::metrics::gauge!("headneck_computations_running").increment(1.0);
        Running
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        ::metrics::gauge!("headneck_computations_running").decrement(1.0);
    }
}

const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// Middleware: a `/v1/*` request beyond `--max-in-flight` is answered 503
/// with `Retry-After` before its body is read (each in-flight request may
/// hold a body of up to `--max-body-bytes`, so their number bounds that
/// memory); so is one that came on a spare connection
/// ([`listen::SpareLane`]: every one of `--max-connections` is open).
/// Health, readiness, metrics and the API document are never refused
/// here, so that probes answer under load.
async fn admit(
    axum::extract::State(in_flight): axum::extract::State<Arc<Semaphore>>,
    req: Request,
    next: middleware::Next,
) -> axum::response::Response {
    if !req.uri().path().starts_with("/v1/") {
        return next.run(req).await;
    }
    if req.extensions().get::<listen::SpareLane>().is_some() {
        ::metrics::counter!("headneck_http_requests_shed_total").increment(1);
        return ApiError::busy(
            listen::SPARE_RETRY_AFTER_S,
            "every connection is taken (--max-connections); retry after Retry-After seconds",
        )
        .into_response();
    }
    match in_flight.try_acquire_owned() {
        Ok(_permit) => next.run(req).await,
        Err(_) => {
            ::metrics::counter!("headneck_http_requests_shed_total").increment(1);
            ApiError::busy(
                1,
                "too many requests in flight (--max-in-flight); retry after Retry-After seconds",
            )
            .into_response()
        }
    }
}

/// The full application router.
pub fn router(state: AppState) -> Router {
    let timeout = Duration::from_secs(state.limits.request_timeout_s.max(1));
    let access = state.access.clone();
    let cors = state.cors.clone();
    let in_flight = state.in_flight.clone();
    let app = Router::new()
        .merge(routes::system::router())
        .merge(routes::presets::router())
        .merge(routes::admittance::router())
        .merge(routes::sweeps::router())
        .merge(routes::profile_admittance::router())
        .merge(routes::simulations::router())
        .merge(routes::fits::router())
        .merge(routes::studies::router())
        .merge(routes::jobs::router())
        .fallback(|| async { ApiError::not_found("no such route; see /openapi.yaml") })
        .method_not_allowed_fallback(|| async { ApiError::method_not_allowed() })
        .layer(DefaultBodyLimit::max(state.limits.max_body_bytes))
        .layer(middleware::from_fn_with_state(in_flight, admit))
        .layer(middleware::from_fn_with_state(
            access,
            access::require_token,
        ))
        .layer(middleware::from_fn(metrics::track))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            timeout,
        ))
        .layer(middleware::from_fn(problem_for_bare_errors))
        .layer(compression())
        .layer(CatchPanicLayer::custom(|_| {
            ApiError::internal("handler panicked").into_response()
        }));
    let app = traced_with_ids(app).with_state(state);
    match cors {
        Some(c) => app.layer(c),
        None => app,
    }
}

/// `app` with each request given an id (`x-request-id`, kept when the
/// client sent one, returned in the response) and logged with it: the
/// outermost layers but CORS, shared with the answers given while the job
/// store opens ([`serve`]).
fn traced_with_ids<S: Clone + Send + Sync + 'static>(app: Router<S>) -> Router<S> {
    app.layer(
        TraceLayer::new_for_http()
            .make_span_with(|req: &Request| {
                let id = req
                    .headers()
                    .get(REQUEST_ID)
                    .and_then(|v| v.to_str().ok())
                    .unwrap_or("-");
                tracing::info_span!("request", method = %req.method(), uri = %req.uri().path(), request_id = %id)
            })
            .on_response(DefaultOnResponse::new().level(tracing::Level::INFO))
            .on_failure(log_failure),
    )
    .layer(PropagateRequestIdLayer::new(REQUEST_ID))
    .layer(SetRequestIdLayer::new(REQUEST_ID, MakeRequestUuid))
}

/// A server error at ERROR, but 503: that is the service saying "not now,
/// retry" (busy, shedding, starting, not ready, a request timed out), an
/// answer already logged at INFO with its status like any other; at ERROR
/// a readiness probe during a database wait wrote an error every few
/// seconds.
fn log_failure(class: ServerErrorsFailureClass, latency: Duration, _span: &tracing::Span) {
    if matches!(class, ServerErrorsFailureClass::StatusCode(s) if s == StatusCode::SERVICE_UNAVAILABLE)
    {
        return;
    }
    tracing::error!(
        classification = %class,
        latency = %format_args!("{} ms", latency.as_millis()),
        "response failed"
    );
}

/// gzip for text bodies (JSON, CSV, SVG, YAML, problem+json) of 1 KiB or
/// more when the client accepts it, at the fastest level (a 56 MB sweep JSON
/// is CPU-bound already); NPY and PNG are left alone.
fn compression()
-> tower_http::compression::CompressionLayer<impl tower_http::compression::Predicate> {
    use tower_http::compression::{
        CompressionLayer, CompressionLevel, Predicate,
        predicate::{NotForContentType, SizeAbove},
    };
    CompressionLayer::new()
        .quality(CompressionLevel::Fastest)
        .compress_when(
            SizeAbove::new(1024)
                .and(NotForContentType::new("application/octet-stream"))
                .and(NotForContentType::new("image/png"))
                .and(NotForContentType::GRPC)
                .and(NotForContentType::new("text/event-stream")),
        )
}

/// Error responses produced as bare text by layers or extractors (the
/// timeout's 503, axum's path and body-limit rejections) become
/// problem+json too.
async fn problem_for_bare_errors(req: Request, next: middleware::Next) -> Response {
    let res = next.run(req).await;
    let status = res.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return res;
    }
    let is_problem = res
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if is_problem {
        return res;
    }
    if status == StatusCode::SERVICE_UNAVAILABLE {
        // Not an ERROR ([`log_failure`]), but more than the INFO line
        // every answer gets: a request that outlives its timeout is worth
        // an operator's look.
        tracing::warn!(
            "the request took longer than --request-timeout-s: answered 503, its computation stopped"
        );
        return ApiError::busy(
            1,
            "the request took longer than the configured timeout (--request-timeout-s)",
        )
        .into_response();
    }
    // Bare error bodies are short texts; read at most 4 KiB of one.
    let (parts, body) = res.into_parts();
    let text = match axum::body::to_bytes(body, 4096).await {
        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
        Err(_) => String::new(),
    };
    let mut out = ApiError::from_bare(status, &text).into_response();
    for (name, value) in parts.headers.iter() {
        if name != axum::http::header::CONTENT_TYPE && name != axum::http::header::CONTENT_LENGTH {
            out.headers_mut().insert(name.clone(), value.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `f` logs, as text.
    fn logged(f: impl FnOnce()) -> String {
        #[derive(Clone, Default)]
        struct Buf(Arc<std::sync::Mutex<Vec<u8>>>);
        impl std::io::Write for Buf {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                self.0.lock().unwrap().extend_from_slice(b);
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let buf = Buf::default();
        let out = buf.clone();
        let subscriber = tracing_subscriber::fmt()
            .with_ansi(false)
            .with_writer(move || out.clone())
            .finish();
        tracing::subscriber::with_default(subscriber, f);
        String::from_utf8(buf.0.lock().unwrap().clone()).unwrap()
    }

    /// A 503 is not logged as a failure; any other server error is, at
    /// ERROR.
    #[test]
    fn server_errors_but_503_are_logged_at_error() {
        let status = |s| ServerErrorsFailureClass::StatusCode(s);
        let quiet = logged(|| {
            log_failure(
                status(StatusCode::SERVICE_UNAVAILABLE),
                Duration::from_millis(3),
                &tracing::Span::none(),
            )
        });
        assert_eq!(quiet, "");
        for s in [
            StatusCode::INTERNAL_SERVER_ERROR,
            StatusCode::GATEWAY_TIMEOUT,
        ] {
            let loud =
                logged(|| log_failure(status(s), Duration::from_millis(3), &tracing::Span::none()));
            assert!(
                loud.contains("ERROR") && loud.contains("response failed"),
                "{loud}"
            );
            assert!(loud.contains(s.as_str()) && loud.contains("3 ms"), "{loud}");
        }
    }
}
