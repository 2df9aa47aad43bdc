//! Request extractors whose every rejection is problem+json with the JSON
//! pointer of the offending field.

use axum::{
    body::Bytes,
    extract::{FromRequest, FromRequestParts, Request},
    http::{header, request::Parts},
};
use serde::de::DeserializeOwned;

use super::{
    AppState,
    error::{ApiError, WHOLE_BODY},
    strict::Strict,
};

/// JSON body: `Content-Type: application/json` (or any `+json` type),
/// bounded by the configured body limit, parsed with the path of the first
/// failing field (400 for a syntax error, 422 for a wrong type, a missing or
/// an unknown field).
pub struct ApiJson<T>(pub T);

impl<T: DeserializeOwned> FromRequest<AppState> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, ApiError> {
        identity_encoded(req.headers())?;
        if !is_json(req.headers().get(header::CONTENT_TYPE)) {
            return Err(ApiError::unsupported_media_type(
                "expected `Content-Type: application/json`",
            ));
        }
        parse_json(&body_bytes(req, state).await?).map(ApiJson)
    }
}

/// The whole body, bounded by `--max-body-bytes` (413 naming the limit).
/// Callers check [`identity_encoded`] first, before the media type (so a
/// compressed body's 415 says so whatever its Content-Type).
pub async fn body_bytes(req: Request, state: &AppState) -> Result<Bytes, ApiError> {
    let limit = state.limits.max_body_bytes;
    Bytes::from_request(req, state)
        .await
        .map_err(|e| match e.status().as_u16() {
            413 => ApiError::too_large(limit),
            _ => ApiError::malformed(e.body_text()),
        })
}

/// A 415 for a body sent with a `Content-Encoding` other than `identity`,
/// answered with `Accept-Encoding: identity` (RFC 9110 §15.5.16): bodies
/// are read as sent, so a gzip body would otherwise be parsed as its
/// compressed bytes (a found 400 "invalid UTF-8" that named neither the
/// header nor the fix).
pub fn identity_encoded(headers: &header::HeaderMap) -> Result<(), ApiError> {
    for value in headers.get_all(header::CONTENT_ENCODING) {
        let text = String::from_utf8_lossy(value.as_bytes());
        let coded = text
            .split(',')
            .map(str::trim)
            .any(|c| !c.is_empty() && !c.eq_ignore_ascii_case("identity"));
        if coded {
            return Err(ApiError::content_encoded(format!(
                "`Content-Encoding: {}` is not accepted; send the body uncompressed \
                 (responses are gzip-compressed when `Accept-Encoding` allows)",
                text.trim()
            )));
        }
    }
    Ok(())
}

/// Whether a `Content-Type` names JSON.
pub fn is_json(ct: Option<&header::HeaderValue>) -> bool {
    let Some(ct) = ct.and_then(|v| v.to_str().ok()) else {
        return false;
    };
    let essence = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// Whether the JSON text `bytes` is an array (its first byte after
/// whitespace is `[`).
pub fn is_array(bytes: &[u8]) -> bool {
    bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'[')
}

/// Parse JSON into `T`, mapping errors to problems with a JSON pointer.
///
/// Every body is a JSON object: an array is refused at the whole body
/// (pointer `""`; serde would read a request's fields from it by
/// position, a found hole: a
/// kinematics body `[[0, 0.001], [1, 2]]` was read as its `t` and
/// `angular_velocity`), and so is an array anywhere a nested object is
/// expected, at its field ([`Strict`]). The whole body's pointer is
/// [`WHOLE_BODY`], RFC 6901's `""`.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    if is_array(bytes) {
        if let Err(syntax) = serde_json::from_slice::<serde::de::IgnoredAny>(bytes) {
            return Err(json_error(String::new(), &syntax));
        }
        return Err(ApiError::invalid_field(
            WHOLE_BODY,
            "the body must be a JSON object of named fields, not an array",
        ));
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(Strict(&mut de)).map_err(|e| {
        // A type error may come before a syntax error later in the body
        // (truncated JSON): an unparseable body is a 400 whatever it holds.
        if let Err(syntax) = serde_json::from_slice::<serde::de::IgnoredAny>(bytes) {
            return json_error(String::new(), &syntax);
        }
        let pointer = pointer_of(e.path());
        let inner = e.into_inner();
        // serde_json calls an array longer than a fixed length "trailing
        // characters", a syntax error, though the body parses: it is a
        // shape error of that field.
        if inner.classify() == serde_json::error::Category::Syntax
            && inner.to_string().starts_with("trailing characters")
            && !pointer.is_empty()
        {
            return ApiError::invalid_field(pointer, "too many elements for a fixed-length array");
        }
        // A number beyond a double's range (`1e999`) is valid JSON, and
        // JSON's only way to send a non-finite number: serde_json calls it
        // a syntax error, but it is the field's value that is refused.
        if inner.classify() == serde_json::error::Category::Syntax
            && inner.to_string().starts_with("number out of range")
        {
            return ApiError::invalid_field(
                pointer,
                "the number is beyond a double's range (±1.8e308): it would be infinite, \
                 and non-finite numbers are refused",
            );
        }
        json_error(pointer, &inner)
    })?;
    de.end().map_err(|e| json_error(String::new(), &e))?;
    Ok(value)
}

/// The field a serde message names after one of `prefixes`
/// (`missing field `t``, …), if it starts with one.
fn named_field<'m>(msg: &'m str, prefixes: &[&str]) -> Option<&'m str> {
    prefixes
        .iter()
        .find_map(|p| msg.strip_prefix(p))
        .and_then(|rest| rest.split('`').next())
}

fn json_error(pointer: String, e: &serde_json::Error) -> ApiError {
    use serde_json::error::Category;
    match e.classify() {
        Category::Syntax | Category::Eof | Category::Io => {
            ApiError::malformed(format!("the body is not valid JSON: {e}"))
        }
        Category::Data => {
            let (field, msg) = data_error(pointer, e);
            ApiError::invalid_field(field, msg)
        }
    }
}

/// The field and client-facing message of a serde data error found at
/// `pointer`: serde reports a missing or repeated field at its parent, so
/// the field is named.
fn data_error(pointer: String, e: &serde_json::Error) -> (String, String) {
    let msg = strip_position(&e.to_string());
    let field = named_field(&msg, &["missing field `", "duplicate field `"])
        .map(|name| format!("{pointer}/{}", escape(name)))
        .unwrap_or(pointer);
    (field, msg)
}

/// Read a part `v` of an already parsed body, found at `base`, into `T`,
/// as [`parse_json`] reads a body ([`Strict`]: an array is not fields by
/// position); a problem goes to `issues` at its own field under `base`.
pub fn from_part<T: DeserializeOwned>(
    v: &serde_json::Value,
    base: &str,
    issues: &mut super::types::Issues,
) -> Option<T> {
    match serde_path_to_error::deserialize(Strict(v.clone())) {
        Ok(t) => Some(t),
        Err(e) => {
            let pointer = format!("{base}{}", pointer_of(e.path()));
            let (field, msg) = data_error(pointer, e.inner());
            issues.push(field, msg);
            None
        }
    }
}

/// Drop serde's position suffix and its Rust type names (`struct Foo`,
/// `enum Foo`), which mean nothing to a client: they are JSON objects.
fn strip_position(msg: &str) -> String {
    let msg = match msg.rfind(" at line ") {
        Some(i) => &msg[..i],
        None => msg,
    };
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(i) = rest.find("struct ").or_else(|| rest.find("enum ")) {
        out.push_str(&rest[..i]);
        let after = &rest[i..];
        let skip = after.find(' ').map_or(after.len(), |k| k + 1);
        let name_len = after[skip..]
            .find(|c: char| !c.is_alphanumeric() && c != '_')
            .unwrap_or(after.len() - skip);
        out.push_str("a JSON object");
        rest = &after[skip + name_len..];
    }
    out.push_str(rest);
    rust_numbers_in_words(out)
}

/// serde names the Rust number type it expected (`expected u64`), which
/// means nothing to a client: say it in JSON's words.
fn rust_numbers_in_words(msg: String) -> String {
    const WORDS: [(&str, &str); 10] = [
        ("u8", "a whole number ≥ 0"),
        ("u16", "a whole number ≥ 0"),
        ("u32", "a whole number ≥ 0"),
        ("u64", "a whole number ≥ 0"),
        ("usize", "a whole number ≥ 0"),
        ("i32", "a whole number"),
        ("i64", "a whole number"),
        ("isize", "a whole number"),
        ("f32", "a number"),
        ("f64", "a number"),
    ];
    match msg.rfind(", expected ") {
        Some(i) => {
            let (head, tail) = msg.split_at(i + ", expected ".len());
            match WORDS.iter().find(|(ty, _)| *ty == tail) {
                Some((_, words)) => format!("{head}{words}"),
                None => msg,
            }
        }
        None => msg,
    }
}

/// `s` as one JSON-pointer reference token (RFC 6901: `~` → `~0`, `/` →
/// `~1`).
pub fn escape(s: &str) -> String {
    s.replace('~', "~0").replace('/', "~1")
}

fn pointer_of(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => {
                out.push('/');
                out.push_str(&index.to_string());
            }
            Segment::Map { key } => {
                out.push('/');
                out.push_str(&escape(key));
            }
            Segment::Enum { variant } => {
                out.push('/');
                out.push_str(&escape(variant));
            }
            Segment::Unknown => {}
        }
    }
    out
}

/// `std::num::ParseIntError`'s messages, as serde_urlencoded passes them.
const INTEGER_ERRORS: [&str; 4] = [
    "invalid digit found in string",
    "cannot parse integer from empty string",
    "number too large to fit in target type",
    "number too small to fit in target type",
];

/// Query string, with the parameter named in errors (`?name`).
pub struct ApiQuery<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for ApiQuery<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, ApiError> {
        let q = parts.uri.query().unwrap_or("");
        let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(q.as_bytes()));
        serde_path_to_error::deserialize(de)
            .map(ApiQuery)
            .map_err(|e| {
                let name = e.path().to_string();
                let mut msg = e.into_inner().to_string();
                let field = named_field(
                    &msg,
                    &["missing field `", "unknown field `", "duplicate field `"],
                )
                .map(str::to_string)
                .unwrap_or(name);
                // Rust's integer-parse messages ("invalid digit found in
                // string") do not say what was expected.
                if INTEGER_ERRORS.contains(&msg.as_str()) {
                    let got = form_urlencoded::parse(q.as_bytes())
                        .find(|(k, _)| *k == field)
                        .map(|(_, v)| v.into_owned())
                        .unwrap_or_default();
                    msg = format!("must be a whole number ({msg}: got `{got}`)");
                }
                ApiError::invalid_field(format!("?{field}"), msg)
            })
    }
}
