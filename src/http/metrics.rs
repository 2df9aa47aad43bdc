//! Prometheus metrics: request counts and latencies per route and status.

use std::{sync::OnceLock, time::Instant};

use axum::{extract::MatchedPath, extract::Request, middleware::Next, response::Response};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};

/// Latency buckets, seconds: 100 µs to 30 s.
const LATENCY_BUCKETS: &[f64] = &[
    1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0,
    30.0,
];

/// How often histogram samples are drained into their buckets.
const UPKEEP_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

/// Upkeeps run so far (tests).
static UPKEEPS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The process-wide recorder's handle (installed on first use; tests build
/// many routers in one process).
pub fn handle() -> PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let recorder = PrometheusBuilder::new()
                .set_buckets_for_metric(Matcher::Suffix("_seconds".to_string()), LATENCY_BUCKETS)
                .expect("static bucket list is non-empty")
                .build_recorder();
            let handle = recorder.handle();
            // Another recorder may already be installed (e.g. by an
            // embedding application); then this handle just renders empty.
            let _ = metrics::set_global_recorder(recorder);
            // Series a dashboard watches from the start, 0 until touched
            // (an untouched one is missing, "no data" rather than 0).
            metrics::gauge!("headneck_computations_running").increment(0.0);
            metrics::counter!("headneck_computations_stopped_total").increment(0);
            // Histogram samples pile up until drained: a recorder built
            // this way has no upkeep of its own, and a service nobody
            // scrapes grew by every request's latency (8 bytes each, some
            // 90 KB/s at 11k requests/s) without end.
            let upkeep = handle.clone();
            let _ = std::thread::Builder::new()
                .name("headneck-metrics-upkeep".into())
                .spawn(move || {
                    loop {
                        std::thread::sleep(UPKEEP_EVERY);
                        upkeep.run_upkeep();
                        UPKEEPS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    }
                });
            handle
        })
        .clone()
}

/// Middleware: count requests and time them, labelled by matched route
/// (not raw path: bounded label cardinality), method and status.
pub async fn track(req: Request, next: Next) -> Response {
    track_or(req, next, "unmatched").await
}

/// [`track`] for the answers given while the job store opens: those of
/// no route of their own (every one but `/healthz`) are labelled
/// `route="starting"`.
pub async fn track_starting(req: Request, next: Next) -> Response {
    track_or(req, next, "starting").await
}

/// [`track`], labelling a request that matched no route `unmatched`.
async fn track_or(req: Request, next: Next, unmatched: &str) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| unmatched.to_string(), |m| m.as_str().to_string());
    let method = method_label(req.method());
    let start = Instant::now();
    metrics::gauge!("headneck_http_requests_in_flight").increment(1.0);
    let res = next.run(req).await;
    metrics::gauge!("headneck_http_requests_in_flight").decrement(1.0);
    let status = res.status().as_u16().to_string();
    let labels = [("method", method), ("route", route), ("status", status)];
    metrics::counter!("headneck_http_requests_total", &labels).increment(1);
    metrics::histogram!("headneck_http_request_duration_seconds", &labels)
        .record(start.elapsed().as_secs_f64());
    res
}

/// A request method as a label: the standard ones by name, any other as
/// `other` (a scanner's invented methods would each start new series).
fn method_label(m: &axum::http::Method) -> String {
    use axum::http::Method;
    let known = [
        Method::GET,
        Method::POST,
        Method::PUT,
        Method::DELETE,
        Method::HEAD,
        Method::OPTIONS,
        Method::PATCH,
        Method::TRACE,
        Method::CONNECT,
    ];
    if known.contains(m) {
        m.as_str().to_string()
    } else {
        "other".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invented_methods_share_one_label() {
        let m = |s: &str| axum::http::Method::from_bytes(s.as_bytes()).unwrap();
        assert_eq!(method_label(&m("GET")), "GET");
        assert_eq!(method_label(&m("DELETE")), "DELETE");
        assert_eq!(method_label(&m("FOO")), "other");
        assert_eq!(method_label(&m("BAR")), "other");
    }

    /// The recorder's samples are drained without a scrape.
    #[test]
    fn upkeep_runs_unscraped() {
        let h = handle();
        metrics::histogram!("headneck_upkeep_test_seconds").record(0.5);
        let t0 = std::time::Instant::now();
        while UPKEEPS.load(std::sync::atomic::Ordering::Relaxed) == 0 {
            assert!(
                t0.elapsed() < UPKEEP_EVERY * 10,
                "no upkeep in {:?}",
                UPKEEP_EVERY * 10
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        // Drained samples still count.
        assert!(
            h.render().contains("headneck_upkeep_test_seconds_count 1"),
            "{}",
            h.render()
        );
    }
}
