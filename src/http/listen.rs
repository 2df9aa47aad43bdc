//! The accept loop: HTTP/1.1 connections, at most `--max-connections` at
//! once, each closed when it takes longer than `--header-timeout-s` to
//! send a request's headers or stays idle that long between requests.
//!
//! `axum::serve` sets neither bound (it gives hyper no timer, so hyper's
//! header-read timeout never runs): a client that opens connections and
//! sends nothing, or a header a byte at a time, held a socket and its
//! buffers each, for as long as it liked and as many as it liked.

use std::{io, sync::Arc, time::Duration};

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::{
    rt::{TokioIo, TokioTimer},
    server::graceful::GracefulShutdown,
    service::TowerToHyperService,
};
use tokio::{net::TcpListener, sync::Semaphore};

/// The gauge of connections open.
const OPEN: &str = "headneck_http_connections_open";

/// Bounds on the connections [`serve`] holds.
#[derive(Debug, Clone, Copy)]
pub struct Connections {
    /// Connections open at once; beyond them new ones wait in the
    /// listen backlog until one closes.
    pub max: usize,
    /// Longest a connection may take to send a request's headers, or
    /// stay idle between requests (hyper's header-read timeout, which
    /// runs from the moment a request is awaited).
    pub header_timeout: Duration,
}

/// Serve `app` on `listener` until `stop` resolves; then accept no more,
/// close idle connections, and resolve once the requests in flight have
/// been answered (each connection's task is its own: dropping this future
/// leaves them running until the runtime ends).
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Connections,
    stop: impl Future<Output = ()>,
) {
    let permits = Arc::new(Semaphore::new(limits.max));
    let graceful = GracefulShutdown::new();
    let mut http = http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout)
        .keep_alive(true);
    tokio::pin!(stop);
    loop {
        let permit = tokio::select! {
            biased;
            () = &mut stop => break,
            p = permits.clone().acquire_owned() => match p {
                Ok(p) => p,
                Err(_) => break, // never closed
            },
        };
        let stream = tokio::select! {
            biased;
            () = &mut stop => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                Err(e) => {
                    if !per_connection(&e) {
                        // Out of descriptors or memory: give closing
                        // connections a moment rather than spin.
                        tracing::error!(error = %e, "accept failed; retrying in 1 s");
                        tokio::select! {
                            () = &mut stop => break,
                            () = tokio::time::sleep(Duration::from_secs(1)) => {}
                        }
                    }
                    continue;
                }
            },
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(app.clone());
        let connection = graceful.watch(http.serve_connection(TokioIo::new(stream), service));
        metrics::gauge!(OPEN).increment(1.0);
        tokio::spawn(async move {
            // A header timeout, a reset or a client gone: the connection
            // ends, nothing else to do.
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "connection ended");
            }
            metrics::gauge!(OPEN).decrement(1.0);
            drop(permit);
        });
    }
    drop(listener);
    graceful.shutdown().await;
}

/// Whether an accept error concerns one connection only (the next
/// accept may succeed at once).
fn per_connection(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionRefused
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::Interrupted
    )
}
