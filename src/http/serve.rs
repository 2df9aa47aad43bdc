//! Serving: logging, listener, graceful shutdown on SIGINT/SIGTERM.

use std::{
    sync::{
        Arc, OnceLock,
        atomic::{AtomicBool, Ordering},
    },
    time::Duration,
};

use axum::{Router, extract::Request, routing::get};
use tokio::net::TcpListener;
use tower::ServiceExt;

use super::{ApiError, AppState, router, routes::system::alive, traced_with_ids};
use crate::config::ServeConfig;

/// Initialise logging (`RUST_LOG` filters; default `info`).
pub fn init_logging(json: bool) {
    use tracing_subscriber::{EnvFilter, fmt};
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stdout());
    let builder = fmt().with_env_filter(filter).with_ansi(ansi);
    let _ = if json {
        builder.json().try_init()
    } else {
        builder.try_init()
    };
}

/// Descriptors beyond the connections': the listener, the log, the job
/// store (SQLite's files, or up to 24 pooled PostgreSQL connections and the
/// listener's, each with a socket and its own runtime's two), files being
/// read or written.
const FD_RESERVE: u64 = 256;

/// Raise the soft limit on open files to the hard one (as Go's runtime
/// does): a shell's soft limit is often 1024, below `--max-connections`'
/// default and its spares, and a connection beyond it fails to be accepted
/// (`EMFILE`). Warns when even the hard limit is below `needed`.
#[cfg(unix)]
fn open_files(needed: u64) {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit only writes the struct it is given.
    if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) } != 0 {
        return;
    }
    if limit.rlim_cur < limit.rlim_max {
        let raised = libc::rlimit {
            rlim_cur: limit.rlim_max,
            rlim_max: limit.rlim_max,
        };
        // SAFETY: setrlimit only reads the struct it is given. It may be
        // refused (macOS caps the soft limit): the old one then stands.
        if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raised) } == 0 {
            limit.rlim_cur = limit.rlim_max;
        }
    }
    // rlim_t is u64 on Linux, not on every Unix.
    #[allow(clippy::useless_conversion)]
    let have = u64::try_from(limit.rlim_cur).unwrap_or(u64::MAX);
    if have < needed {
        tracing::warn!(
            open_files = have,
            needed,
            "the open-file limit is below --max-connections + --probe-connections + {FD_RESERVE}: \
             accepting beyond it fails and new connections wait in the backlog \
             until one closes (raise `ulimit -n` or lower --max-connections)"
        );
    }
}

#[cfg(not(unix))]
fn open_files(_needed: u64) {}

/// The opening of the job store, stopped as the service stops (a signal
/// while it opens). The opening cannot be abandoned: its workers may
/// claim jobs as it ends. It is waited for and they are stopped as at
/// any shutdown: a wait for the database ends within 50 ms of `stopping`;
/// past it, the pool's connect (5 s) and the migrations' lock and
/// statement timeouts (10 s) bound the rest.
async fn stop_opening(
    opening: tokio::task::JoinHandle<Result<AppState, String>>,
    stopping: &AtomicBool,
) -> Result<(), Box<dyn std::error::Error>> {
    stopping.store(true, Ordering::Relaxed);
    if let Ok(state) = opening.await? {
        let pool = state.pool.clone();
        tokio::task::spawn_blocking(move || pool.shutdown()).await?;
    }
    tracing::info!("headneck stopped");
    Ok(())
}

/// `app` once it is set; until then `starting` ([`starting`]).
fn until_open(app: Arc<OnceLock<Router>>, starting: Router) -> Router {
    Router::new().fallback_service(tower::service_fn(move |req: Request| {
        let to = app.get().unwrap_or(&starting).clone();
        async move { to.oneshot(req).await }
    }))
}

/// The routes while the job store opens: alive (`/healthz` 200, as
/// [`super::routes::system::healthz`]), not ready (every other request
/// 503 + `Retry-After`, problem+json), logged with the app's request ids,
/// counted in the app's request metrics (`route="starting"` but
/// `/healthz`), and with its CORS (a browser client is then told to
/// retry, not shown a CORS error).
fn starting(cors: Option<tower_http::cors::CorsLayer>) -> Router {
    let routes = Router::new()
        .route("/healthz", get(|| async { alive() }))
        .fallback(|| async {
            ApiError::busy(
                5,
                "starting: the job store is not open yet (a PostgreSQL job database is waited for up to \
                 --database-wait-s)",
            )
        })
        .method_not_allowed_fallback(|| async { ApiError::method_not_allowed() })
        .layer(axum::middleware::from_fn(super::metrics::track_starting));
    let routes = traced_with_ids(routes);
    match cors {
        Some(c) => routes.layer(c),
        None => routes,
    }
}

/// Serve until SIGINT or SIGTERM. At the signal the job pool stops at
/// once (running jobs go back to the queue, the attempt not counted) while
/// in-flight requests finish, for at most `--shutdown-timeout-s`; a second
/// signal, or the timeout, closes them. Signals are caught from the first
/// moment: one that comes while the store opens stops the service as soon
/// as it is open.
pub async fn run(cfg: ServeConfig) -> Result<(), Box<dyn std::error::Error>> {
    init_logging(cfg.log_format == "json");
    let mut signals = Signals::install()?;
    // The SQLite store's directory; a PostgreSQL store keeps nothing
    // on disk.
    if cfg.database_url.is_none() {
        std::fs::create_dir_all(&cfg.data_dir).map_err(|e| {
            format!(
                "cannot create data directory {}: {e}",
                cfg.data_dir.display()
            )
        })?;
    }
    open_files(cfg.max_connections as u64 + cfg.probe_connections as u64 + FD_RESERVE);
    let listener = TcpListener::bind(cfg.addr)
        .await
        .map_err(|e| format!("cannot listen on {}: {e}", cfg.addr))?;
    let local = listener.local_addr()?;
    let access = super::access::Access::new(
        cfg.access.api_token.as_deref(),
        cfg.access.api_token_file.as_deref(),
        cfg.access.metrics_require_token,
    )?;
    if access.enabled() {
        tracing::info!("bearer token required on /v1/*");
    }
    // Checked before the store opens (and its workers start claiming).
    let cors = super::access::cors(&cfg.access.cors_origins)?;
    let shared = cfg.database_url.is_some();
    // Opening the store blocks (PostgreSQL: connect, migrate).
    let (limits, dir, url) = (
        cfg.limits,
        cfg.data_dir.clone(),
        cfg.database_url.as_ref().map(|u| u.0.clone()),
    );
    let wait = Duration::from_secs(cfg.database_wait_s);
    let stopping = Arc::new(AtomicBool::new(false));
    let stop = stopping.clone();
    let mut opening = tokio::task::spawn_blocking(move || {
        AppState::open_waiting(limits, dir, url.as_deref(), wait, &|| {
            stop.load(Ordering::Relaxed)
        })
    });
    // The metrics recorder, before the first connection is counted.
    super::metrics::handle();
    // Served from the first moment: until the store is open `/healthz`
    // answers 200 and every other request 503 + `Retry-After`
    // ([`until_open`]), so a probe of a replica waiting minutes for its
    // database sees a live process, not a port that never answers.
    let app = Arc::new(OnceLock::new());
    let (signalled, watch) = tokio::sync::watch::channel(false);
    let connections = super::listen::Connections {
        max: cfg.max_connections,
        probes: cfg.probe_connections,
        header_timeout: Duration::from_secs(cfg.header_timeout_s),
        write_stall: super::listen::WRITE_STALL,
    };
    let mut server = Box::pin(super::listen::serve(
        listener,
        until_open(app.clone(), starting(cors)),
        connections,
        async move {
            let mut watch = watch;
            let _ = watch.wait_for(|s| *s).await;
        },
    ));
    tracing::info!(
        "accepting on http://{local}: /healthz answers, every other request 503 until the job store is open"
    );
    let opened = tokio::select! {
        biased;
        state = &mut opening => state??,
        () = signals.next() => {
            // The accept loop goes on answering (and then drains) while the
            // opening ends.
            tracing::info!("shutdown signal received while starting; stopping once the job store is open");
            let _ = signalled.send(true);
            let drain = Duration::from_secs(cfg.shutdown_timeout_s);
            let (_, stopped) = tokio::join!(
                tokio::time::timeout(drain, &mut server),
                stop_opening(opening, &stopping),
            );
            return stopped;
        }
        // Not expected (the accept loop ends only after the signal).
        () = &mut server => return stop_opening(opening, &stopping).await,
    };
    let pool = opened.pool.clone();
    // (Not expected either: the origins were checked above.)
    let state = match opened.with_access(access, &cfg.access.cors_origins) {
        Ok(state) => state,
        Err(e) => {
            tokio::task::spawn_blocking(move || pool.shutdown()).await?;
            return Err(e.into());
        }
    };
    if app.set(router(state)).is_err() {
        unreachable!("the app is set once");
    }
    tracing::info!(
        data_dir = %cfg.data_dir.display(),
        job_store = if shared { "postgresql" } else { "sqlite" },
        "listening on http://{local}"
    );
    tokio::select! {
        () = &mut server => {
            // Not expected (the accept loop retries its errors and ends
            // only after the signal), but if it does end, the jobs stop
            // as at a signal.
            let stopping = pool.clone();
            tokio::task::spawn_blocking(move || stopping.shutdown()).await?;
            return Ok(());
        }
        () = signals.next() => {}
    }
    let drain = Duration::from_secs(cfg.shutdown_timeout_s);
    tracing::info!(
        "shutdown signal received; handing running jobs back and finishing in-flight requests (at most {} s)",
        drain.as_secs()
    );
    let _ = signalled.send(true);
    let stopping = pool.clone();
    let jobs = tokio::task::spawn_blocking(move || stopping.shutdown());
    tokio::select! {
        () = &mut server => {}
        () = tokio::time::sleep(drain) => {
            tracing::warn!("requests still in flight after {} s; closing them", drain.as_secs());
        }
        () = signals.next() => {
            tracing::warn!("second shutdown signal; closing in-flight requests now");
        }
    }
    // Closes the connections still open (their requests are abandoned).
    drop(server);
    // The jobs are handed back within a poll of their computations; a
    // shared store's outcome may be retried for up to a lease meanwhile
    // (its database away): one more signal stops waiting (the lease then
    // re-queues the job).
    tokio::select! {
        stopped = jobs => stopped?,
        () = signals.next() => {
            tracing::warn!("another shutdown signal; not waiting for the job workers");
        }
    }
    tracing::info!("headneck stopped");
    Ok(())
}

/// SIGINT and SIGTERM, caught from when this is made (a signal before the
/// first wait is kept, not lost).
struct Signals {
    #[cfg(unix)]
    term: tokio::signal::unix::Signal,
    #[cfg(unix)]
    int: tokio::signal::unix::Signal,
}

impl Signals {
    fn install() -> Result<Signals, String> {
        #[cfg(unix)]
        {
            use tokio::signal::unix::{SignalKind, signal};
            let catch = |k: SignalKind| {
                signal(k).map_err(|e| format!("cannot catch shutdown signals: {e}"))
            };
            Ok(Signals {
                term: catch(SignalKind::terminate())?,
                int: catch(SignalKind::interrupt())?,
            })
        }
        #[cfg(not(unix))]
        Ok(Signals {})
    }

    /// The next signal.
    async fn next(&mut self) {
        #[cfg(unix)]
        tokio::select! {
            _ = self.term.recv() => {}
            _ = self.int.recv() => {}
        }
        #[cfg(not(unix))]
        {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

/// `GET /healthz` on `addr` (a wildcard address probes loopback); `Ok` on
/// a 200 within 5 s.
pub fn healthcheck(addr: std::net::SocketAddr) -> Result<(), String> {
    use std::io::{Read, Write};
    let mut target = addr;
    if target.ip().is_unspecified() {
        target.set_ip(std::net::Ipv4Addr::LOCALHOST.into());
    }
    let t = Duration::from_secs(5);
    let mut s = std::net::TcpStream::connect_timeout(&target, t).map_err(|e| e.to_string())?;
    s.set_read_timeout(Some(t)).map_err(|e| e.to_string())?;
    write!(
        s,
        "GET /healthz HTTP/1.1\r\nHost: {target}\r\nConnection: close\r\n\r\n"
    )
    .map_err(|e| e.to_string())?;
    let mut buf = String::new();
    s.read_to_string(&mut buf).map_err(|e| e.to_string())?;
    if buf.starts_with("HTTP/1.1 200") {
        Ok(())
    } else {
        Err(format!(
            "unhealthy: {}",
            buf.lines().next().unwrap_or("no response")
        ))
    }
}
