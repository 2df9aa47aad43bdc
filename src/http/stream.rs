//! Response bodies read from a stored file a piece at a time, so that a
//! download holds a few pieces in memory, not the file.

use std::{
    pin::Pin,
    task::{Context, Poll},
};

use axum::{body::Body, response::Response};
use bytes::Bytes;
use http_body::{Frame, SizeHint};
use tokio::sync::mpsc;

use crate::jobs::StoredFile;

use super::encoding::{self, Format};

/// Bytes per piece.
const PIECE: usize = 1 << 20;

/// Pieces read ahead of the client.
const AHEAD: usize = 2;

/// A client that takes no piece for this long is cut off (its download
/// would otherwise hold a task and its pieces for ever).
pub(crate) const IDLE: std::time::Duration = std::time::Duration::from_secs(60);

/// A `200` streaming `file` as `format`, with its `Content-Length`.
///
/// A reader task reads each piece on the blocking pool and waits (on the
/// async runtime, holding no thread) for the client to take it; at most
/// [`AHEAD`] + 2 pieces of [`PIECE`] bytes are in memory per download (in
/// the channel, one waiting to enter it, one being written). A client that
/// goes away, or takes nothing for [`IDLE`], stops the reads. A read that fails part way ends
/// the body with an error, which closes the connection short of its
/// `Content-Length`: the client sees a truncated download, never a
/// complete-looking wrong one.
pub fn file(format: Format, file: StoredFile) -> Response {
    let StoredFile { len, reader } = file;
    let (tx, rx) = mpsc::channel(AHEAD);
    tokio::spawn(read_ahead(reader, len, tx));
    encoding::typed(format, Response::new(Body::new(Pieces { rx, left: len })))
}

/// Send `len` bytes of `reader` in pieces until done, failed, the body
/// is dropped, or the client has taken no piece for [`IDLE`]; then drop
/// the reader on the blocking pool (a PostgreSQL reader's pool handle must
/// not be dropped on a runtime thread).
async fn read_ahead(
    reader: Box<dyn std::io::Read + Send>,
    len: u64,
    tx: mpsc::Sender<std::io::Result<Bytes>>,
) {
    if let Some(reader) = pump(reader, len, &tx).await {
        // Not awaited: the download is over.
        drop(tokio::task::spawn_blocking(move || drop(reader)));
    }
}

/// [`read_ahead`]'s loop; the reader back unless a read panicked.
async fn pump(
    mut reader: Box<dyn std::io::Read + Send>,
    len: u64,
    tx: &mpsc::Sender<std::io::Result<Bytes>>,
) -> Option<Box<dyn std::io::Read + Send>> {
    let mut left = len;
    while left > 0 {
        let want = left.min(PIECE as u64) as usize;
        let read = tokio::task::spawn_blocking(move || {
            let mut piece = vec![0; want];
            let got = std::io::Read::read_exact(&mut reader, &mut piece);
            (reader, got.map(|()| Bytes::from(piece)))
        })
        .await;
        let piece = match read {
            Ok((back, piece)) => {
                reader = back;
                piece
            }
            Err(e) => {
                // The read panicked: the reader is gone with it.
                tracing::warn!(error = %e, "a result file download failed part way");
                let _ = tx.send(Err(std::io::Error::other(e))).await;
                return None;
            }
        };
        let failed = piece.is_err();
        if let Err(e) = &piece {
            tracing::warn!(error = %e, "a result file download failed part way");
        }
        match tokio::time::timeout(IDLE, tx.send(piece)).await {
            Ok(Ok(())) if !failed => {}
            Ok(_) => return Some(reader),
            Err(_) => {
                // Dropping the sender ends the body short of its length:
                // the connection closes.
                tracing::info!("a result file download stalled; closed");
                return Some(reader);
            }
        }
        left -= want as u64;
    }
    Some(reader)
}

/// The body: pieces as they arrive, `left` bytes still to come.
struct Pieces {
    rx: mpsc::Receiver<std::io::Result<Bytes>>,
    left: u64,
}

impl http_body::Body for Pieces {
    type Data = Bytes;
    type Error = std::io::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, std::io::Error>>> {
        if self.left == 0 {
            return Poll::Ready(None);
        }
        match self.rx.poll_recv(cx) {
            Poll::Ready(Some(Ok(piece))) => {
                self.left = self.left.saturating_sub(piece.len() as u64);
                Poll::Ready(Some(Ok(Frame::data(piece))))
            }
            Poll::Ready(Some(Err(e))) => Poll::Ready(Some(Err(e))),
            Poll::Ready(None) => Poll::Ready(Some(Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                "the result file's reader stopped early",
            )))),
            Poll::Pending => Poll::Pending,
        }
    }

    fn is_end_stream(&self) -> bool {
        self.left == 0
    }

    fn size_hint(&self) -> SizeHint {
        SizeHint::with_exact(self.left)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use http_body_util::BodyExt;

    /// A reader that serves `good` bytes of a pattern, then fails.
    struct Failing {
        at: usize,
        good: usize,
    }

    impl std::io::Read for Failing {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.at >= self.good {
                return Err(std::io::Error::other("disk gone"));
            }
            let n = buf.len().min(self.good - self.at).min(7777);
            for (i, b) in buf[..n].iter_mut().enumerate() {
                *b = ((self.at + i) % 251) as u8;
            }
            self.at += n;
            Ok(n)
        }
    }

    fn pattern(n: usize) -> Vec<u8> {
        (0..n).map(|i| (i % 251) as u8).collect()
    }

    #[tokio::test]
    async fn streams_every_byte_in_order_with_its_length() {
        // Several pieces and a partial last one; and an empty file.
        for n in [0, 1, PIECE - 1, PIECE, 3 * PIECE + 12345] {
            let res = file(
                Format::Npy,
                StoredFile {
                    len: n as u64,
                    reader: Box::new(std::io::Cursor::new(pattern(n))),
                },
            );
            assert_eq!(res.headers()["content-type"], "application/octet-stream");
            let body = res.into_body();
            assert_eq!(http_body::Body::size_hint(&body).exact(), Some(n as u64));
            let got = body.collect().await.unwrap().to_bytes();
            assert!(got[..] == pattern(n)[..], "{n} bytes differ");
        }
    }

    #[tokio::test]
    async fn a_read_failing_part_way_ends_the_body_with_an_error() {
        let len = 3 * PIECE;
        let res = file(
            Format::Npy,
            StoredFile {
                len: len as u64,
                reader: Box::new(Failing {
                    at: 0,
                    good: PIECE + 5,
                }),
            },
        );
        let mut body = res.into_body();
        let mut got = 0;
        let err = loop {
            match body.frame().await {
                Some(Ok(f)) => got += f.into_data().unwrap().len(),
                Some(Err(e)) => break e,
                None => panic!("the body ended cleanly after {got} bytes"),
            }
        };
        assert_eq!(got, PIECE, "the complete pieces before the failure");
        assert!(err.to_string().contains("disk gone"), "{err}");
    }

    #[tokio::test]
    async fn a_file_shorter_than_its_length_is_an_error() {
        let res = file(
            Format::Npy,
            StoredFile {
                len: 10,
                reader: Box::new(std::io::Cursor::new(vec![1u8; 4])),
            },
        );
        assert!(res.into_body().collect().await.is_err());
    }

    #[tokio::test]
    async fn a_dropped_body_stops_the_reads() {
        use std::sync::{
            Arc,
            atomic::{AtomicUsize, Ordering},
        };
        /// Counts its reads; its `Arc` shows whether the reader is alive.
        struct Counting(Arc<AtomicUsize>);
        impl std::io::Read for Counting {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                self.0.fetch_add(1, Ordering::SeqCst);
                buf.fill(0);
                Ok(buf.len())
            }
        }
        let reads = Arc::new(AtomicUsize::new(0));
        let res = file(
            Format::Npy,
            StoredFile {
                len: 1 << 40,
                reader: Box::new(Counting(reads.clone())),
            },
        );
        // Let it start, then hang up.
        while reads.load(Ordering::SeqCst) == 0 {
            tokio::time::sleep(std::time::Duration::from_millis(1)).await;
        }
        drop(res);
        // The reader task ends (and drops the reader) once the body is
        // gone: a 1 TiB file is not read to its end.
        let t0 = std::time::Instant::now();
        while Arc::strong_count(&reads) > 1 {
            assert!(
                t0.elapsed() < std::time::Duration::from_secs(20),
                "the reader outlived its body ({} pieces read)",
                reads.load(Ordering::SeqCst)
            );
            tokio::time::sleep(std::time::Duration::from_millis(5)).await;
        }
        let n = reads.load(Ordering::SeqCst);
        assert!(n <= AHEAD + 2, "{n} pieces read for a dropped body");
    }
}
