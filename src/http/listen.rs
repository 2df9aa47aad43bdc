//! The accept loop: HTTP/1.1 connections, at most `--max-connections` at
//! once (then up to `--probe-connections` spare ones, which serve probes
//! only; then the backlog), each closed when it takes longer than `--header-timeout-s` to
//! send a request's headers or stays idle that long between requests, or
//! when a client takes none of a response for [`WRITE_STALL`].
//!
//! `axum::serve` sets neither bound (it gives hyper no timer, so hyper's
//! header-read timeout never runs): a client that opens connections and
//! sends nothing, or a header a byte at a time, held a socket and its
//! buffers each, for as long as it liked and as many as it liked.

use std::{
    io,
    pin::Pin,
    sync::Arc,
    task::{Context, Poll},
    time::Duration,
};

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::{
    rt::{TokioIo, TokioTimer},
    server::graceful::GracefulShutdown,
    service::TowerToHyperService,
};
use tokio::{
    io::{AsyncRead, AsyncWrite, ReadBuf},
    net::{TcpListener, TcpStream},
    sync::{OwnedSemaphorePermit, Semaphore},
    task::JoinSet,
    time::Sleep,
};
use tower::ServiceExt;

/// Longest a response may wait for its client to read (as long as a
/// download's reader waits, [`super::stream::IDLE`]).
pub const WRITE_STALL: Duration = super::stream::IDLE;

/// The gauge of connections open.
const OPEN: &str = "headneck_http_connections_open";

/// Bounds on the connections [`serve`] holds.
#[derive(Debug, Clone, Copy)]
pub struct Connections {
    /// Connections open at once; beyond them spare ones ([`Self::probes`]),
    /// then the listen backlog until one closes.
    pub max: usize,
    /// Longest a connection may take to send a request's headers, or
    /// stay idle between requests (hyper's header-read timeout, which
    /// runs from the moment a request is awaited).
    pub header_timeout: Duration,
    /// Connections beyond `max` that serve health, readiness, metrics
    /// and the API document only (`/v1/*` gets 503 at once), one request
    /// each: probes still answer when `max` are open. Beyond both, new
    /// connections wait in the backlog.
    pub probes: usize,
    /// Longest a response's write may wait for the client to take bytes;
    /// then the connection is closed ([`Stalling`]).
    pub write_stall: Duration,
}

/// Serve `app` on `listener` until `stop` resolves; then accept no more,
/// close idle connections, and resolve once the requests in flight have
/// been answered. Dropping the future before then closes every
/// connection at once (their tasks are aborted).
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Connections,
    stop: impl Future<Output = ()>,
) {
    let permits = Arc::new(Semaphore::new(limits.max));
    let spare = Arc::new(Semaphore::new(limits.probes));
    let graceful = GracefulShutdown::new();
    let mut tasks = JoinSet::new();
    let mut http = http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout)
        .keep_alive(true);
    // A spare connection: one request, soon or never.
    let mut http_spare = http1::Builder::new();
    http_spare
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout.min(SPARE_HEADER_TIMEOUT))
        .keep_alive(false);
    tokio::pin!(stop);
    loop {
        // Ended connections' tasks leave the set (a few at most: one
        // more is reaped per connection accepted).
        while tasks.try_join_next().is_some() {}
        // A full connection when one is free, else a spare one.
        let (permit, mut on_spare) = tokio::select! {
            biased;
            () = &mut stop => break,
            p = permits.clone().acquire_owned() => (p, false),
            p = spare.clone().acquire_owned() => (p, true),
        };
        let Ok(mut permit) = permit else { break }; // never closed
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
        let io = TokioIo::new(Stalling::new(stream, limits.write_stall));
        // One freed meanwhile is taken rather than a spare.
        if on_spare && let Ok(full) = permits.clone().try_acquire_owned() {
            (permit, on_spare) = (full, false);
        }
        let service =
            app.clone()
                .map_request(move |mut req: hyper::Request<hyper::body::Incoming>| {
                    if on_spare {
                        req.extensions_mut().insert(SpareLane);
                    }
                    req
                });
        let builder = if on_spare { &http_spare } else { &http };
        let connection =
            graceful.watch(builder.serve_connection(io, TowerToHyperService::new(service)));
        let open = Open::new(permit);
        tasks.spawn(async move {
            let _open = open;
            // A timeout, a reset or a client gone: the connection ends,
            // nothing else to do.
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "connection ended");
            }
        });
    }
    drop(listener);
    graceful.shutdown().await;
}

/// A spare connection's header timeout (at most): a probe sends its
/// request at once.
const SPARE_HEADER_TIMEOUT: Duration = Duration::from_secs(5);

/// Marks a request that came on a spare connection: the app's `admit`
/// answers it 503 unless it is a probe (inside the app's middleware, so
/// the answer has its CORS headers, request id, log line and metrics).
#[derive(Debug, Clone, Copy)]
pub struct SpareLane;

/// `Retry-After` of a request refused on a spare connection, seconds:
/// the full ones may be held by idle clients for up to
/// `--header-timeout-s`, so asking again within a second mostly meets
/// the same refusal.
pub const SPARE_RETRY_AFTER_S: u64 = 5;

/// A connection counted open: its permit and its share of the gauge,
/// both given back when it is dropped, however its task ends (done,
/// panicked or aborted).
struct Open {
    _permit: OwnedSemaphorePermit,
}

impl Open {
    fn new(permit: OwnedSemaphorePermit) -> Open {
        metrics::gauge!(OPEN).increment(1.0);
        Open { _permit: permit }
    }
}

impl Drop for Open {
    fn drop(&mut self) {
        metrics::gauge!(OPEN).decrement(1.0);
    }
}

/// A socket whose writes fail with `TimedOut` once one has waited
/// `stall` for the client to take bytes: a client that stops reading a
/// response (its receive window shut) would otherwise hold the
/// connection, and the response's buffers, for ever. Reads are left to
/// hyper's header timeout and the request timeout.
struct Stalling {
    inner: TcpStream,
    stall: Duration,
    /// Running while a write waits.
    waiting: Option<Pin<Box<Sleep>>>,
}

impl Stalling {
    fn new(inner: TcpStream, stall: Duration) -> Stalling {
        Stalling {
            inner,
            stall,
            waiting: None,
        }
    }

    /// `polled`'s result; `Pending` turns into `TimedOut` once writes
    /// have waited `stall`, and progress resets the wait.
    fn guard<T>(
        &mut self,
        cx: &mut Context<'_>,
        polled: Poll<io::Result<T>>,
    ) -> Poll<io::Result<T>> {
        match polled {
            Poll::Ready(r) => {
                self.waiting = None;
                Poll::Ready(r)
            }
            Poll::Pending => {
                let stall = self.stall;
                let waiting = self
                    .waiting
                    .get_or_insert_with(|| Box::pin(tokio::time::sleep(stall)));
                match waiting.as_mut().poll(cx) {
                    Poll::Ready(()) => Poll::Ready(Err(io::Error::new(
                        io::ErrorKind::TimedOut,
                        "the client took no bytes of the response for the write-stall time",
                    ))),
                    Poll::Pending => Poll::Pending,
                }
            }
        }
    }
}

impl AsyncRead for Stalling {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_read(cx, buf)
    }
}

impl AsyncWrite for Stalling {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.inner).poll_write(cx, buf);
        self.guard(cx, polled)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        self.guard(cx, polled)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let polled = Pin::new(&mut self.inner).poll_flush(cx);
        self.guard(cx, polled)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let polled = Pin::new(&mut self.inner).poll_shutdown(cx);
        self.guard(cx, polled)
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    /// Two ends of a loopback TCP connection: (accepted, connected).
    async fn pair() -> (TcpStream, TcpStream) {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let client = TcpStream::connect(listener.local_addr().unwrap());
        let (accepted, client) = tokio::join!(listener.accept(), client);
        (accepted.unwrap().0, client.unwrap())
    }

    #[tokio::test]
    async fn a_write_the_client_never_takes_times_out() {
        let (server, _client) = pair().await;
        let mut s = Stalling::new(server, Duration::from_millis(200));
        let chunk = vec![7u8; 1 << 16];
        // The client reads nothing: the socket buffers fill, then the
        // write waits, then fails (a liveness bound, not a timing).
        let written = tokio::time::timeout(Duration::from_secs(60), async {
            let mut n = 0usize;
            loop {
                match s.write(&chunk).await {
                    Ok(k) => n += k,
                    Err(e) => return (n, e),
                }
            }
        })
        .await
        .expect("the stalled write ended");
        assert_eq!(written.1.kind(), io::ErrorKind::TimedOut, "{}", written.1);
        assert!(written.0 > 0, "the buffers took something first");
    }

    #[tokio::test]
    async fn a_slow_reader_that_keeps_reading_is_served_whole() {
        let (server, mut client) = pair().await;
        let mut s = Stalling::new(server, Duration::from_millis(300));
        let total = 8usize << 20;
        let writer = tokio::spawn(async move {
            let chunk = vec![1u8; 1 << 16];
            let mut n = 0;
            while n < total {
                n += s.write(&chunk[..(total - n).min(chunk.len())]).await?;
            }
            s.flush().await?;
            io::Result::Ok(n)
        });
        // Reads in bursts with pauses shorter than the stall: each burst
        // is progress, so the wait starts again.
        let mut got = 0usize;
        let mut buf = vec![0u8; 1 << 20];
        while got < total {
            got += client.read(&mut buf).await.unwrap();
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert_eq!(writer.await.unwrap().unwrap(), total);
        assert_eq!(got, total);
    }
}
