//! Access control: an optional bearer token on `/v1/*` (and optionally
//! `/metrics`), and CORS origins.
//!
//! Tokens are compared in constant time (every byte of every configured
//! token is looked at whatever the candidate), are never logged, and are
//! redacted from `Debug` output.

use std::path::Path;

use axum::{
    extract::{Request, State},
    http::{HeaderValue, Method, header},
    middleware::Next,
    response::{IntoResponse, Response},
};
use tower_http::cors::{AllowOrigin, CorsLayer};

use super::ApiError;

/// The accepted tokens and what they guard.
#[derive(Clone, Default)]
pub struct Access {
    tokens: Vec<Vec<u8>>,
    /// `/metrics` also needs a token.
    pub metrics_require_token: bool,
}

impl std::fmt::Debug for Access {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Access")
            .field("tokens", &format_args!("[{} redacted]", self.tokens.len()))
            .field("metrics_require_token", &self.metrics_require_token)
            .finish()
    }
}

/// Why the access settings could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum AccessError {
    /// The token file could not be read.
    #[error("--api-token-file {path}: {source}")]
    File {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A token is empty or holds characters a header cannot carry.
    #[error("{0}")]
    Invalid(String),
}

fn check(token: &str, whence: &str) -> Result<Vec<u8>, AccessError> {
    let ok = !token.is_empty() && token.bytes().all(|b| b.is_ascii_graphic());
    if ok {
        Ok(token.as_bytes().to_vec())
    } else {
        Err(AccessError::Invalid(format!(
            "{whence}: a token must be non-empty printable ASCII without spaces"
        )))
    }
}

impl Access {
    /// No token: everything open.
    pub fn open() -> Access {
        Access::default()
    }

    /// From a token (`--api-token`) and/or a file of tokens, one per line
    /// (blank lines and lines starting with `#` skipped).
    pub fn new(
        token: Option<&str>,
        file: Option<&Path>,
        metrics_require_token: bool,
    ) -> Result<Access, AccessError> {
        let mut tokens = Vec::new();
        if let Some(t) = token {
            tokens.push(check(t, "--api-token")?);
        }
        if let Some(path) = file {
            let text = std::fs::read_to_string(path).map_err(|source| AccessError::File {
                path: path.display().to_string(),
                source,
            })?;
            let before = tokens.len();
            for (i, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                tokens.push(check(
                    line,
                    &format!("--api-token-file {} line {}", path.display(), i + 1),
                )?);
            }
            if tokens.len() == before {
                return Err(AccessError::Invalid(format!(
                    "--api-token-file {}: no tokens in the file",
                    path.display()
                )));
            }
        }
        if metrics_require_token && tokens.is_empty() {
            return Err(AccessError::Invalid(
                "--metrics-require-token needs --api-token or --api-token-file".into(),
            ));
        }
        Ok(Access {
            tokens,
            metrics_require_token,
        })
    }

    /// Whether any token is configured.
    pub fn enabled(&self) -> bool {
        !self.tokens.is_empty()
    }

    /// Whether `candidate` is one of the tokens, in time independent of
    /// where (or whether) it differs.
    pub fn accepts(&self, candidate: &[u8]) -> bool {
        let mut any = 0u8;
        for t in &self.tokens {
            any |= ct_eq(t, candidate) as u8;
        }
        any == 1
    }

    fn guards(&self, path: &str) -> bool {
        self.enabled()
            && (path.starts_with("/v1/") || (self.metrics_require_token && path == "/metrics"))
    }
}

/// Constant-time equality: every byte of the longer input is looked at.
fn ct_eq(a: &[u8], b: &[u8]) -> bool {
    let n = a.len().max(b.len());
    let mut diff = (a.len() ^ b.len()) as u64;
    for i in 0..n {
        let x = a.get(i).copied().unwrap_or(0);
        let y = b.get(i).copied().unwrap_or(0);
        diff |= u64::from(x ^ y);
    }
    std::hint::black_box(diff) == 0
}

/// Middleware: 401 problem+json for guarded paths without the right
/// `Authorization: Bearer <token>`. CORS preflights (`OPTIONS`) pass, so
/// browsers can learn that the header is allowed.
pub async fn require_token(
    State(access): State<std::sync::Arc<Access>>,
    req: Request,
    next: Next,
) -> Response {
    if req.method() == Method::OPTIONS || !access.guards(req.uri().path()) {
        return next.run(req).await;
    }
    let presented = req
        .headers()
        .get(header::AUTHORIZATION)
        .map(|v| v.as_bytes())
        .and_then(|v| {
            let (scheme, rest) = v.split_at(v.iter().position(|&b| b == b' ')?);
            scheme
                .eq_ignore_ascii_case(b"bearer")
                .then(|| rest.trim_ascii())
        });
    match presented {
        Some(t) if access.accepts(t) => next.run(req).await,
        Some(_) => ApiError::unauthorized("the bearer token is not valid (Authorization header)")
            .into_response(),
        None => ApiError::unauthorized(
            "this service requires `Authorization: Bearer <token>` (Authorization header)",
        )
        .into_response(),
    }
}

/// The CORS layer for `origins` (`*` for any); `None` when the list is
/// empty (the default: no cross-origin access).
pub fn cors(origins: &[String]) -> Result<Option<CorsLayer>, AccessError> {
    if origins.is_empty() {
        return Ok(None);
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        let mut list = Vec::new();
        for o in origins {
            let v = HeaderValue::from_str(o.trim()).map_err(|_| {
                AccessError::Invalid(format!("--cors-origins: {o:?} is not a valid origin"))
            })?;
            list.push(v);
        }
        AllowOrigin::list(list)
    };
    Ok(Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::CONTENT_TYPE,
                header::AUTHORIZATION,
                header::ACCEPT,
                axum::http::HeaderName::from_static("x-request-id"),
            ])
            .expose_headers([
                header::LOCATION,
                header::RETRY_AFTER,
                header::ACCEPT_ENCODING,
                axum::http::HeaderName::from_static("x-request-id"),
            ])
            .max_age(std::time::Duration::from_secs(600)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_time_equality() {
        assert!(ct_eq(b"abc", b"abc"));
        assert!(!ct_eq(b"abc", b"abd"));
        assert!(!ct_eq(b"abc", b"abcd"));
        assert!(!ct_eq(b"", b"a"));
        let a = Access::new(Some("s3cret"), None, false).unwrap();
        assert!(a.accepts(b"s3cret"));
        assert!(!a.accepts(b"s3cre"));
        assert!(!a.accepts(b""));
        assert!(!format!("{a:?}").contains("s3cret"));
    }

    #[test]
    fn token_file_and_bad_tokens() {
        let dir = std::env::temp_dir().join(format!("headneck-tokens-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("tokens");
        std::fs::write(&f, "# lab A\nalpha\n\n beta \n").unwrap();
        let a = Access::new(None, Some(&f), true).unwrap();
        assert!(a.accepts(b"alpha") && a.accepts(b"beta") && !a.accepts(b"gamma"));
        std::fs::write(&f, "# nothing\n").unwrap();
        assert!(Access::new(None, Some(&f), false).is_err());
        assert!(Access::new(Some("has space"), None, false).is_err());
        assert!(Access::new(None, None, true).is_err());
        assert!(Access::new(None, Some(&dir.join("missing")), false).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
