//! NumPy `.npy` encoding.

use super::RenderError;

/// NumPy .npy (format version 1.0), little-endian f64 (`'<f8'`), C order, of
/// the given shape. The header dict is space-padded and `\n`-terminated so
/// that magic + version + length + dict is a multiple of 64 bytes.
///
/// Errors if the product of `shape` differs from `data.len()` (or overflows),
/// or if the header would not fit the 1.0 format's u16 length field.
/// An empty `shape` encodes a 0-d array and needs exactly one value.
pub fn npy_f64(shape: &[usize], data: &[f64]) -> Result<Vec<u8>, RenderError> {
    npy_f64_of(shape, data.iter().copied())
}

/// [`npy_f64`] of values made on the fly (no copy of them is kept beside
/// the encoding), in C order.
pub fn npy_f64_of(
    shape: &[usize],
    data: impl IntoIterator<Item = f64>,
) -> Result<Vec<u8>, RenderError> {
    let count = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| RenderError::InvalidInput("shape product overflows".to_string()))?;
    let dims = match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", parts.join(", "))
        }
    };
    let mut dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {dims}, }}");
    // magic (6) + version (2) + header length (2) + dict + padding + '\n'.
    let unpadded = 10 + dict.len() + 1;
    let padding = (64 - unpadded % 64) % 64;
    dict.extend(std::iter::repeat_n(' ', padding));
    dict.push('\n');
    let header_len = u16::try_from(dict.len())
        .map_err(|_| RenderError::InvalidInput("npy header too long for format 1.0".to_string()))?;

    let start = 10 + dict.len();
    let data = data.into_iter();
    // Room for what the values say they are (exact for a slice or a mapped
    // range), never more than the shape holds.
    let hint = data.size_hint().0.min(count);
    let mut out = Vec::with_capacity(start + hint * 8);
    out.extend_from_slice(b"\x93NUMPY");
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&header_len.to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    for v in data.take(count.saturating_add(1)) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let given = (out.len() - start) / 8;
    if given != count {
        let more = if given > count { " or more" } else { "" };
        return Err(RenderError::InvalidInput(format!(
            "shape {shape:?} holds {count} values but {given}{more} were given"
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(bytes: &[u8]) -> (usize, &str) {
        let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        (len, std::str::from_utf8(&bytes[10..10 + len]).unwrap_or(""))
    }

    #[test]
    fn header_2d_matches_spec() {
        let data = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let b = npy_f64(&[2, 3], &data).expect("valid shape");
        assert_eq!(&b[..6], b"\x93NUMPY");
        assert_eq!(&b[6..8], &[1, 0]);
        let (len, dict) = header(&b);
        assert_eq!((10 + len) % 64, 0);
        assert!(dict.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(dict.ends_with('\n'));
        let pad = &dict
            ["{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }".len()..dict.len() - 1];
        assert!(pad.bytes().all(|c| c == b' '));
        let body = &b[10 + len..];
        assert_eq!(body.len(), 48);
        assert_eq!(&body[8..16], &2.0f64.to_le_bytes());
        // The exact 128-byte header numpy itself writes for this array.
        let d = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
        let mut expected = vec![0x93u8];
        expected.extend_from_slice(b"NUMPY\x01\x00\x76\x00");
        expected.extend_from_slice(d.as_bytes());
        expected.extend(std::iter::repeat_n(b' ', 128 - 10 - d.len() - 1));
        expected.push(b'\n');
        assert_eq!(&b[..10 + len], expected.as_slice());
    }

    #[test]
    fn header_1d_and_0d() {
        let b = npy_f64(&[3], &[0.5, f64::NAN, -1.0]).expect("valid");
        let (len, dict) = header(&b);
        assert!(dict.contains("'shape': (3,), }"));
        assert_eq!((10 + len) % 64, 0);
        let b = npy_f64(&[], &[7.0]).expect("valid");
        assert!(header(&b).1.contains("'shape': (), }"));
        let b = npy_f64(&[0, 4], &[]).expect("empty is fine");
        assert!(header(&b).1.contains("'shape': (0, 4), }"));
    }

    #[test]
    fn shape_mismatch_is_an_error() {
        assert!(npy_f64(&[2, 2], &[1.0, 2.0, 3.0]).is_err());
        assert!(npy_f64(&[usize::MAX, 3], &[]).is_err());
        assert!(npy_f64(&[2], &[1.0, 2.0, 3.0]).is_err());
        let made = npy_f64_of(&[2, 2], (0..4).map(f64::from)).expect("valid");
        assert_eq!(
            made,
            npy_f64(&[2, 2], &[0.0, 1.0, 2.0, 3.0]).expect("valid")
        );
    }
}
