//! Content negotiation: `?format=` or the `Accept` header chooses among
//! `json` (default), `csv`, `npy`, `svg`, `png`, as each endpoint allows.

use axum::{
    extract::FromRequestParts,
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

    /// The media types answered as this encoding (`type/subtype`).
    fn media(self) -> &'static [&'static str] {
        match self {
            Format::Json => &["application/json"],
            Format::Csv => &["text/csv"],
            Format::Npy => &["application/x-npy", "application/octet-stream"],
            Format::Svg => &["image/svg+xml"],
            Format::Png => &["image/png"],
        }
    }
}

/// One element of an `Accept` header: a media range and its weight.
struct Range<'a> {
    /// `type`, or `*`.
    kind: &'a str,
    /// `subtype`, or `*`.
    sub: &'a str,
    /// Weight in thousandths (`q=0.5` is 500).
    q: u16,
}

impl<'a> Range<'a> {
    /// Parse `type/subtype;params` (case-insensitive names are compared
    /// lower-cased by the caller); `None` if it is not a media range or its
    /// `q` is malformed (RFC 9110 §12.4.2: `0`–`1`, at most 3 decimals).
    fn parse(part: &'a str) -> Option<Range<'a>> {
        let mut params = part.split(';');
        let (kind, sub) = params.next()?.trim().split_once('/')?;
        let (kind, sub) = (kind.trim(), sub.trim());
        if kind.is_empty() || sub.is_empty() || (kind == "*" && sub != "*") {
            return None;
        }
        let mut q = 1000;
        for p in params {
            if let Some((name, value)) = p.split_once('=')
                && name.trim() == "q"
            {
                q = qvalue(value.trim())?;
                break; // parameters after q are accept-ext
            }
        }
        Some(Range { kind, sub, q })
    }

    /// How specifically this range names `media` (`type/subtype`): 2 for
    /// itself, 1 for `type/*`, 0 for `*/*`; `None` if it does not.
    fn specificity(&self, media: &str) -> Option<u8> {
        let (kind, sub) = media.split_once('/')?;
        if self.kind == "*" {
            Some(0)
        } else if self.kind != kind {
            None
        } else if self.sub == "*" {
            Some(1)
        } else {
            (self.sub == sub).then_some(2)
        }
    }
}

/// An RFC 9110 qvalue as thousandths.
fn qvalue(v: &str) -> Option<u16> {
    let (int, frac) = v.split_once('.').unwrap_or((v, ""));
    if frac.len() > 3 || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let scale = [1000, 100, 10, 1][frac.len()];
    let frac: u16 = if frac.is_empty() {
        0
    } else {
        frac.parse().ok()?
    };
    match int {
        "0" => Some(frac * scale),
        "1" if frac == 0 => Some(1000),
        _ => None,
    }
}

/// Choose the encoding: `?format=` wins; else by `Accept` (RFC 9110
/// §12.5.1); else JSON. A `?format=` the endpoint does not offer is a 422
/// on `?format`.
///
/// Each offered encoding takes the weight of the most specific media range
/// naming it (`text/csv` over `text/*` over `*/*`; `q=0` refuses it); the
/// heaviest wins, on a tie the one named more specifically, then the one
/// named first, then the endpoint's order (JSON first). An `Accept` that
/// leaves none of them acceptable is a 406; an empty one, or one without a
/// single well-formed media range, is ignored.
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
    let default = allowed.first().copied().unwrap_or(Format::Json);
    // Repeated Accept lines are one list (RFC 9110 §5.3).
    let lines: Vec<&str> = headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .collect();
    if lines.is_empty() {
        return Ok(default);
    }
    let accept = lines.join(",").to_ascii_lowercase();
    let ranges: Vec<Range> = accept.split(',').filter_map(Range::parse).collect();
    if ranges.is_empty() {
        return Ok(default);
    }
    // Per encoding: (weight, specificity, −position of its range, −order).
    let mut best: Option<((u16, u8, isize, isize), Format)> = None;
    for (order, &f) in allowed.iter().enumerate() {
        let mut chosen: Option<(u8, usize, u16)> = None;
        for media in f.media() {
            for (pos, r) in ranges.iter().enumerate() {
                if let Some(spec) = r.specificity(media)
                    && chosen.is_none_or(|(s, p, _)| spec > s || (spec == s && pos < p))
                {
                    chosen = Some((spec, pos, r.q));
                }
            }
        }
        if let Some((spec, pos, q)) = chosen.filter(|c| c.2 > 0) {
            let key = (q, spec, -(pos as isize), -(order as isize));
            if best.is_none_or(|(k, _)| key > k) {
                best = Some((key, f));
            }
        }
    }
    best.map(|(_, f)| f).ok_or_else(|| {
        ApiError::not_acceptable(format!(
            "none of the Accept media types is offered here; this endpoint offers {} (or use ?format=)",
            names()
        ))
    })
}

/// Query of an endpoint that answers JSON only.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct JsonOnlyQuery {
    /// Encoding: `json` only (the default). Another is a 422, and an
    /// `Accept` that refuses JSON a 406, rather than a JSON body the
    /// caller did not ask for.
    pub format: Option<Format>,
}

/// The query of an endpoint and the encodings it offers.
pub trait FormatQuery: serde::de::DeserializeOwned {
    /// The encodings offered, the preferred first.
    const OFFERED: &'static [Format];
    /// The `?format` asked for, if any.
    fn format(&self) -> Option<Format>;
}

impl FormatQuery for JsonOnlyQuery {
    const OFFERED: &'static [Format] = &[Format::Json];
    fn format(&self) -> Option<Format> {
        self.format
    }
}

/// Extractor: the query `Q` and the encoding negotiated from its
/// `?format` and the `Accept` header ([`negotiate`]). Judged on the
/// request's head, before any body is read, so a 406 or a bad query comes
/// first, not after the body's own errors (a body that was not even JSON
/// answered 400 where `Accept` refused every encoding).
pub struct Negotiated<Q>(pub Q, pub Format);

impl<Q: FormatQuery, S: Send + Sync> FromRequestParts<S> for Negotiated<Q> {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        state: &S,
    ) -> Result<Self, ApiError> {
        let super::extract::ApiQuery(query) =
            super::extract::ApiQuery::<Q>::from_request_parts(parts, state).await?;
        let format = negotiate(query.format(), &parts.headers, Q::OFFERED)?;
        Ok(Negotiated(query, format))
    }
}

/// Extractor of an endpoint that answers JSON only: its query is
/// [`JsonOnlyQuery`] and its caller must accept JSON, judged before the
/// body as [`Negotiated`] is.
pub struct JsonOnly;

impl<S: Send + Sync> FromRequestParts<S> for JsonOnly {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        state: &S,
    ) -> Result<Self, ApiError> {
        Negotiated::<JsonOnlyQuery>::from_request_parts(parts, state).await?;
        Ok(JsonOnly)
    }
}

/// A response body with its media type.
pub fn body(format: Format, bytes: Vec<u8>) -> Response {
    typed(format, bytes.into_response())
}

/// `res` labelled with `format`'s media type.
pub fn typed(format: Format, mut res: Response) -> Response {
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

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Format; 5] = [
        Format::Json,
        Format::Csv,
        Format::Npy,
        Format::Svg,
        Format::Png,
    ];

    fn pick(accept: &str, allowed: &[Format]) -> Option<Format> {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_str(accept).unwrap());
        negotiate(None, &h, allowed).ok()
    }

    #[test]
    fn weights_and_ranges_choose_the_encoding() {
        use Format::*;
        let sim = [Json, Csv, Svg, Png];
        for (accept, want) in [
            // q = 0 refuses a type; the heaviest wins.
            ("image/png;q=0, application/json", Some(Json)),
            ("text/csv;q=0", None),
            ("image/svg+xml;q=0.2, image/png;q=0.9", Some(Png)),
            ("text/csv;q=0.1, application/json", Some(Json)),
            ("text/csv;q=0.1, */*;q=0.05", Some(Csv)),
            // Ranges: type/* and */*, the most specific range deciding.
            ("text/*", Some(Csv)),
            ("image/*", Some(Svg)),
            ("image/*, image/png", Some(Png)),
            ("*/*", Some(Json)),
            ("*/*;q=0.5, text/csv;q=0", Some(Json)),
            ("text/*;q=0.9, text/csv;q=0", None),
            // Equal weights: the first named.
            ("text/csv, application/json", Some(Csv)),
            ("image/png, image/svg+xml", Some(Png)),
            // Case, spaces, other parameters, accept-ext after q.
            ("TEXT/CSV ; charset=utf-8", Some(Csv)),
            ("image/png; q=0.5; level=1, text/csv; q=0.4", Some(Png)),
            // Offered nowhere: 406.
            ("image/gif", None),
            ("application/xml", None),
            ("application/*;q=0, text/csv;q=0, image/*;q=0", None),
            // Nothing well-formed: ignored, JSON.
            ("", Some(Json)),
            ("garbage", Some(Json)),
            ("text/csv;q=2", Some(Json)),
            ("*/csv", Some(Json)),
        ] {
            assert_eq!(pick(accept, &sim), want, "Accept: {accept}");
        }
        assert_eq!(pick("application/*", &ALL), Some(Json));
        assert_eq!(pick("application/octet-stream", &ALL), Some(Npy));
        assert_eq!(pick("application/x-npy", &ALL), Some(Npy));
        assert_eq!(pick("application/json;q=0, */*", &[Json]), None);
    }

    #[test]
    fn qvalues_follow_the_rfc() {
        for (v, q) in [
            ("1", Some(1000)),
            ("1.000", Some(1000)),
            ("0", Some(0)),
            ("0.5", Some(500)),
            ("0.05", Some(50)),
            ("0.001", Some(1)),
            ("1.5", None),
            ("0.0001", None),
            ("-0.5", None),
            ("0.a", None),
            ("2", None),
        ] {
            assert_eq!(qvalue(v), q, "q={v}");
        }
    }
}
