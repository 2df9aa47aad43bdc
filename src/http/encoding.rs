//! Content negotiation: `?format=` or the `Accept` header chooses among
//! `json` (default), `csv`, `npy`, `svg`, `png`, as each endpoint allows.

use axum::{
    http::{HeaderMap, HeaderValue, header},
    response::{IntoResponse, Response},
};
use serde::{Deserialize, Serialize, Serializer, ser::SerializeSeq};
use utoipa::ToSchema;

use super::error::ApiError;

/// Response encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `application/json`.
    Json,
    /// `text/csv`, a header row then one row per record.
    Csv,
    /// NumPy `.npy`, little-endian f64 (`application/octet-stream`).
    Npy,
    /// `image/svg+xml`.
    Svg,
    /// `image/png`.
    Png,
}

impl Format {
    /// Media type.
    pub fn media_type(self) -> &'static str {
        match self {
            Format::Json => "application/json",
            Format::Csv => "text/csv; charset=utf-8",
            Format::Npy => "application/octet-stream",
            Format::Svg => "image/svg+xml",
            Format::Png => "image/png",
        }
    }

    /// API name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Json => "json",
            Format::Csv => "csv",
            Format::Npy => "npy",
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }

    fn from_media(m: &str) -> Option<Format> {
        match m {
            "application/json" | "application/*" => Some(Format::Json),
            "text/csv" => Some(Format::Csv),
            "application/x-npy" | "application/octet-stream" => Some(Format::Npy),
            "image/svg+xml" => Some(Format::Svg),
            "image/png" => Some(Format::Png),
            _ => None,
        }
    }
}

/// Choose the encoding: `?format=` wins; else the first `Accept` media
/// type this endpoint offers; else JSON. A `?format=` the endpoint does not
/// offer is a 422 on `?format`; an `Accept` naming none of them (and no
/// wildcard) is a 406.
pub fn negotiate(
    query: Option<Format>,
    headers: &HeaderMap,
    allowed: &[Format],
) -> Result<Format, ApiError> {
    let names = || {
        allowed
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(f) = query {
        return if allowed.contains(&f) {
            Ok(f)
        } else {
            Err(ApiError::invalid_field(
                "?format",
                format!(
                    "`{}` is not offered here; choose one of {}",
                    f.name(),
                    names()
                ),
            ))
        };
    }
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return Ok(Format::Json);
    };
    let mut any = false;
    for part in accept.split(',') {
        let media = part
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        if media == "*/*" || media.is_empty() {
            any = true;
            continue;
        }
        if let Some(f) = Format::from_media(&media).filter(|f| allowed.contains(f)) {
            return Ok(f);
        }
    }
    if any {
        Ok(Format::Json)
    } else {
        Err(ApiError::not_acceptable(format!(
            "none of the Accept media types is offered here; this endpoint offers {} (or use ?format=)",
            names()
        )))
    }
}

/// A response body with its media type.
pub fn body(format: Format, bytes: Vec<u8>) -> Response {
    let mut res = bytes.into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(format.media_type()),
    );
    res
}

/// JSON response from a serialisable value (call on the blocking pool for
/// large values).
pub fn json<T: Serialize>(value: &T) -> Result<Response, ApiError> {
    let bytes = serde_json::to_vec(value).map_err(ApiError::internal)?;
    Ok(body(Format::Json, bytes))
}

/// A row-major grid serialised as nested arrays without building them;
/// non-finite values become `null`.
#[derive(Debug, Clone, Copy)]
pub struct Rows<'a> {
    /// Flat data, row-major.
    pub data: &'a [f64],
    /// Number of columns (> 0).
    pub cols: usize,
}

impl Serialize for Rows<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let cols = self.cols.max(1);
        let mut seq = s.serialize_seq(Some(self.data.len() / cols))?;
        for row in self.data.chunks(cols) {
            seq.serialize_element(&Finite(row))?;
        }
        seq.end()
    }
}

/// A slice serialised with non-finite values as `null`.
#[derive(Debug, Clone, Copy)]
pub struct Finite<'a>(pub &'a [f64]);

impl Serialize for Finite<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for v in self.0 {
            if v.is_finite() {
                seq.serialize_element(v)?;
            } else {
                seq.serialize_element(&None::<f64>)?;
            }
        }
        seq.end()
    }
}

/// Format a float for CSV: shortest round-trip form; empty when not finite.
pub fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}
