//! Serving: logging, listener, graceful shutdown on SIGINT/SIGTERM.

use tokio::net::TcpListener;

use super::{AppState, router};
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

/// Serve until SIGINT or SIGTERM, then finish in-flight requests and return.
pub async fn run(cfg: ServeConfig) -> Result<(), Box<dyn std::error::Error>> {
    init_logging(cfg.log_format == "json");
    std::fs::create_dir_all(&cfg.data_dir).map_err(|e| {
        format!(
            "cannot create data directory {}: {e}",
            cfg.data_dir.display()
        )
    })?;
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
    let shared = cfg.database_url.is_some();
    // Opening the store blocks (PostgreSQL: connect, migrate).
    let (limits, dir, url) = (
        cfg.limits,
        cfg.data_dir.clone(),
        cfg.database_url.as_ref().map(|u| u.0.clone()),
    );
    let state = tokio::task::spawn_blocking(move || AppState::open(limits, dir, url.as_deref()))
        .await??
        .with_access(access, &cfg.access.cors_origins)?;
    tracing::info!(
        data_dir = %cfg.data_dir.display(),
        job_store = if shared { "postgresql" } else { "sqlite" },
        "listening on http://{local}"
    );
    let pool = state.pool.clone();
    let app = router(state);
    axum::serve(listener, app)
        .with_graceful_shutdown(shutdown_signal())
        .await?;
    // Stop taking jobs; a job interrupted by the stop goes back to the queue
    // (attempt not counted) for the next start or another replica.
    tokio::task::spawn_blocking(move || pool.shutdown()).await?;
    tracing::info!("headneck stopped");
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received; finishing in-flight requests");
}

/// `GET /healthz` on `addr` (a wildcard address probes loopback); `Ok` on
/// a 200 within 5 s.
pub fn healthcheck(addr: std::net::SocketAddr) -> Result<(), String> {
    use std::io::{Read, Write};
    let mut target = addr;
    if target.ip().is_unspecified() {
        target.set_ip(std::net::Ipv4Addr::LOCALHOST.into());
    }
    let t = std::time::Duration::from_secs(5);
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
