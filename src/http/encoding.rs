//! Content negotiation: `?format=` or the `Accept` header chooses among
//! `json` (default), `csv`, `npy`, `svg`, `png`, as each endpoint allows.

use axum::{
    http::{HeaderMap, HeaderValue, header},
    response::{IntoResponse, Response},
};
use serde::{Deserialize, Serialize, Serializer, ser::SerializeSeq};
use utoipa::ToSchema;

use super::error::ApiError;

/// Response encodings. A CSV number is written as the JSON body writes it:
/// the shortest decimal that reads back to the same `f64`, with an exponent
/// for small and large magnitudes (`2.5e-13`, `1e16`); a cell is empty
/// where its value is undefined.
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

/// Append a float as a CSV cell: Ryū's shortest round-trip form, the one
/// `serde_json` writes (so a CSV cell and the JSON number are the same
/// text); nothing when not finite. Rust's `{}` never uses an exponent
/// (1e-300 was 302 characters, a torso displacement of 2.3e-13 m 29), and
/// both it and `{:?}` were slower: the 10 kHz lab impact's CSV response
/// took a median 2.2× its JSON one's time with `{}` and 1.6× with `{:?}`,
/// 0.96× with Ryū (30 requests each with curl, one run per build).
fn push_csv_num(out: &mut String, v: f64) {
    if v.is_finite() {
        out.push_str(ryu::Buffer::new().format_finite(v));
    }
}

/// Append a CSV row of `cells` ([`push_csv_num`] each, a non-finite one
/// empty) and its newline.
pub fn push_csv_row(out: &mut String, cells: &[f64]) {
    for (k, &v) in cells.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        push_csv_num(out, v);
    }
    out.push('\n');
}
