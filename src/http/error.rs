//! The HTTP layer's one error type, rendered as RFC 9457
//! `application/problem+json`.
//!
//! Validation failures carry `errors: [{field, message}]` with the JSON
//! pointer of each offending field. Internal errors are logged and hidden.

use axum::{
    http::{HeaderValue, StatusCode, header},
    response::{IntoResponse, Response},
};
use serde::Serialize;
use utoipa::ToSchema;

use crate::model::ModelError;

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// The JSON pointer of the whole request body (RFC 6901 §5: `""`; `"/"`
/// would name a member whose key is empty).
pub const WHOLE_BODY: &str = "";

/// One invalid field of a request.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct FieldError {
    /// JSON pointer (RFC 6901) of the field in the request body, e.g.
    /// `/cases/3/direction`; `""` (RFC 6901's pointer to the whole
    /// document) for the body as a whole; for query parameters `?name`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

/// RFC 9457 problem details.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Problem {
    /// URI reference naming the kind of problem, `urn:headneck:problem:<kind>`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Short summary of the kind of problem.
    pub title: String,
    /// HTTP status code.
    pub status: u16,
    /// What went wrong with this request.
    pub detail: String,
    /// Offending fields, for validation failures.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

/// An HTTP error response.
#[derive(Debug, Clone)]
pub struct ApiError {
    status: StatusCode,
    kind: &'static str,
    title: &'static str,
    detail: String,
    errors: Vec<FieldError>,
    /// Field errors beyond those listed in `errors`, counted in `detail`.
    unlisted: usize,
    retry_after: Option<u64>,
    /// A 415 for a content-encoded body: answered with `Accept-Encoding:
    /// identity` (RFC 9110 §15.5.16: the codings the server does accept).
    identity_only: bool,
}

/// [`ApiError::abandoned`]'s detail.
const ABANDONED: &str = "the request was abandoned";

/// Result type of handlers.
pub type ApiResult<T> = Result<T, ApiError>;

/// Most field errors one 422 lists; the rest are counted in its detail. A
/// list of millions of bad items (8 million zero durations) answered a
/// 750 MB body, 38 s in the making.
pub const MAX_LISTED_ERRORS: usize = 100;

impl ApiError {
    fn new(
        status: StatusCode,
        kind: &'static str,
        title: &'static str,
        detail: impl Into<String>,
    ) -> Self {
        ApiError {
            status,
            kind,
            title,
            detail: detail.into(),
            errors: Vec::new(),
            unlisted: 0,
            retry_after: None,
            identity_only: false,
        }
    }

    /// The same error with its field errors rewritten by `rename` (fields
    /// named as the client wrote them where the request was built from
    /// another form, say), the detail rebuilt to match; an error without
    /// field errors is returned as it is.
    pub fn rename_fields(self, rename: impl FnOnce(Vec<FieldError>) -> Vec<FieldError>) -> Self {
        if self.errors.is_empty() {
            return self;
        }
        let mut e = Self::invalid_counted(rename(self.errors), self.unlisted);
        e.status = self.status;
        e.kind = self.kind;
        e.title = self.title;
        e.retry_after = self.retry_after;
        e.identity_only = self.identity_only;
        e
    }

    /// The same error for a JSON part `name` of a multipart body rather
    /// than the body: an unparseable part's 400 says which part (it said
    /// "the body is not valid JSON", of a body that is multipart).
    pub fn in_part(mut self, name: &str) -> Self {
        if self.kind == "malformed-body"
            && let Some(rest) = self.detail.strip_prefix("the body ")
        {
            self.detail = format!("the `{name}` part {rest}");
        }
        self
    }

    /// 415: the body is content-encoded; the response's `Accept-Encoding:
    /// identity` says what is accepted.
    pub fn content_encoded(detail: impl Into<String>) -> Self {
        let mut e = Self::unsupported_media_type(detail);
        e.identity_only = true;
        e
    }

    /// 400: the body is not parseable.
    pub fn malformed(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed-body",
            "Malformed request body",
            detail,
        )
    }

    /// 415: wrong or missing `Content-Type`.
    pub fn unsupported_media_type(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-media-type",
            "Unsupported media type",
            detail,
        )
    }

    /// 413: the body exceeds the configured limit.
    pub fn too_large(limit: usize) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "body-too-large",
            "Request body too large",
            format!("the request body exceeds the limit of {limit} bytes (--max-body-bytes)"),
        )
    }

    /// 422: invalid values, one entry per field.
    pub fn invalid(errors: Vec<FieldError>) -> Self {
        Self::invalid_counted(errors, 0)
    }

    /// 422 listing at most [`MAX_LISTED_ERRORS`] of `errors`, the rest and
    /// `unlisted` more counted in the detail.
    pub fn invalid_counted(mut errors: Vec<FieldError>, unlisted: usize) -> Self {
        let total = errors.len() + unlisted;
        errors.truncate(MAX_LISTED_ERRORS);
        let detail = match errors.as_slice() {
            [one] if total == 1 && one.field == WHOLE_BODY => format!("the body: {}", one.message),
            [one] if total == 1 => format!("{}: {}", one.field, one.message),
            many if many.len() == total => format!("{total} fields are invalid"),
            listed => format!(
                "{total} fields are invalid; the first {} are listed",
                listed.len()
            ),
        };
        let mut e = Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "validation-error",
            "Invalid request values",
            detail,
        );
        e.errors = errors;
        e.unlisted = total - e.errors.len();
        e
    }

    /// 422 for a single field.
    pub fn invalid_field(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::invalid(vec![FieldError {
            field: field.into(),
            message: message.into(),
        }])
    }

    /// 404: unknown route or resource.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", "Not found", detail)
    }

    /// A problem for an error response some layer or extractor produced
    /// as bare text (e.g. axum's path or body-limit rejections): same
    /// status, its text as the detail.
    pub fn from_bare(status: StatusCode, text: &str) -> Self {
        let (kind, title) = match status.as_u16() {
            400 => ("bad-request", "Bad request"),
            404 => ("not-found", "Not found"),
            405 => ("method-not-allowed", "Method not allowed"),
            408 => ("timeout", "Request timeout"),
            413 => ("payload-too-large", "Payload too large"),
            415 => ("unsupported-media-type", "Unsupported media type"),
            422 => ("validation-error", "Invalid request values"),
            s if s >= 500 => ("internal", "Internal error"),
            _ => ("client-error", "Client error"),
        };
        let detail = if text.trim().is_empty() {
            status
                .canonical_reason()
                .unwrap_or("request failed")
                .to_string()
        } else {
            text.trim().chars().take(500).collect()
        };
        Self::new(status, kind, title, detail)
    }

    /// 401: no or a wrong bearer token (`Authorization: Bearer …`).
    pub fn unauthorized(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "Unauthorized",
            detail,
        )
    }

    /// 409: the resource's state forbids the request.
    pub fn conflict(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, "conflict", "Conflict", detail)
    }

    /// 405: the route exists, the method does not.
    pub fn method_not_allowed() -> Self {
        Self::new(
            StatusCode::METHOD_NOT_ALLOWED,
            "method-not-allowed",
            "Method not allowed",
            "this path does not accept that method; see /openapi.yaml",
        )
    }

    /// 406: no acceptable encoding.
    pub fn not_acceptable(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::NOT_ACCEPTABLE,
            "not-acceptable",
            "Not acceptable",
            detail,
        )
    }

    /// 503 with `Retry-After`: the service is busy.
    pub fn busy(retry_after_s: u64, detail: impl Into<String>) -> Self {
        let mut e = Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "busy",
            "Service busy",
            detail,
        );
        e.retry_after = Some(retry_after_s);
        e
    }

    /// 503 with `Retry-After`: the request was abandoned (timed out or
    /// its client went away) and its computation stopped; no one reads
    /// this answer but the logs.
    pub fn abandoned() -> Self {
        Self::busy(1, ABANDONED)
    }

    /// Whether this is [`ApiError::abandoned`].
    pub fn is_abandoned(&self) -> bool {
        self.status == StatusCode::SERVICE_UNAVAILABLE && self.detail == ABANDONED
    }

    /// 500: an internal failure. The cause is logged, not returned.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        tracing::error!(%cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal error",
            "the service failed to handle this request; it has been logged",
        )
    }

    /// The status code.
    pub fn status(&self) -> StatusCode {
        self.status
    }

    /// The field errors.
    pub fn errors(&self) -> &[FieldError] {
        &self.errors
    }

    /// The problem body.
    pub fn problem(&self) -> Problem {
        Problem {
            kind: format!("urn:headneck:problem:{}", self.kind),
            title: self.title.to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            errors: self.errors.clone(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        let mut res = (self.status, body).into_response();
        res.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if self.status == StatusCode::UNAUTHORIZED {
            res.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"headneck\""),
            );
        }
        if self.identity_only {
            res.headers_mut().insert(
                header::ACCEPT_ENCODING,
                HeaderValue::from_static("identity"),
            );
        }
        if let Some(s) = self.retry_after {
            res.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        res
    }
}

/// Map a model error found at JSON pointer `base` (e.g. `/model`).
pub fn model_error(base: &str, e: ModelError) -> ApiError {
    match e {
        ModelError::InvalidParameters(v) => ApiError::invalid(
            v.into_iter()
                .map(|(f, m)| FieldError {
                    field: format!("{base}/{f}"),
                    message: m,
                })
                .collect(),
        ),
        ModelError::Singular => ApiError::invalid_field(base, e.to_string()),
    }
}

/// A computation stopped by its [`crate::http::Cancel`]: [`ApiError::abandoned`].
impl From<crate::sim::Stopped> for ApiError {
    fn from(_: crate::sim::Stopped) -> Self {
        Self::abandoned()
    }
}
