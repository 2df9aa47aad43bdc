//! The CSV tables users upload (measured kinematics, fit trials), read
//! alike: a header row naming the columns, then one row per sample.
//!
//! The separator is taken from the header row: a comma, else a tab, else
//! a semicolon (lab software and spreadsheets in many locales write tabs
//! or semicolons; no column name holds one of them). Cells are trimmed; a
//! UTF-8 byte-order mark is skipped. A cell written with a decimal comma
//! (`0,001`) is refused with a hint rather than misread.

/// A reader over `bytes` with the header row's separator.
pub fn reader(bytes: &[u8]) -> csv::Reader<&[u8]> {
    let header = bytes.split(|b| *b == b'\n').next().unwrap_or_default();
    let delimiter = [b',', b'\t', b';']
        .into_iter()
        .find(|d| header.contains(d))
        .unwrap_or(b',');
    csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .from_reader(bytes)
}

/// A cell as a finite number, or why not (`row` as the user counts it:
/// the header is row 1).
pub fn number(cell: &str, row: usize) -> Result<f64, String> {
    if let Some(v) = cell.parse::<f64>().ok().filter(|v| v.is_finite()) {
        return Ok(v);
    }
    let point = cell.replacen(',', ".", 1);
    if cell.contains(',') && point.parse::<f64>().is_ok_and(f64::is_finite) {
        return Err(format!(
            "CSV row {row}: `{cell}` has a decimal comma; write a decimal point (`{point}`)"
        ));
    }
    Err(format!("CSV row {row}: `{cell}` is not a finite number"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(bytes: &[u8]) -> Vec<Vec<String>> {
        let mut r = reader(bytes);
        let mut out = vec![r.headers().unwrap().iter().map(String::from).collect()];
        for rec in r.records() {
            out.push(rec.unwrap().iter().map(String::from).collect());
        }
        out
    }

    #[test]
    fn the_separator_comes_from_the_header() {
        let want = vec![vec!["t", "w"], vec!["0", "1.5"], vec!["0.001", "2"]];
        for body in [
            &b"t,w\n0,1.5\n0.001,2\n"[..],
            b"t\tw\n0\t1.5\n0.001\t2\n",
            b"t;w\r\n0;1.5\r\n0.001;2\r\n",
            b"\xef\xbb\xbft , w\n 0, 1.5\n0.001 ,2\n",
        ] {
            assert_eq!(table(body), want, "{}", String::from_utf8_lossy(body));
        }
        assert_eq!(table(b"t\n0\n1\n"), vec![vec!["t"], vec!["0"], vec!["1"]]);
    }

    #[test]
    fn cells_are_finite_numbers_with_a_decimal_point() {
        assert_eq!(number("-1.5e-3", 2), Ok(-1.5e-3));
        let e = number("0,001", 3).unwrap_err();
        assert!(
            e.contains("row 3") && e.contains("decimal comma") && e.contains("`0.001`"),
            "{e}"
        );
        for bad in ["", "abc", "NaN", "inf", "1e999", "1,2,3"] {
            let e = number(bad, 2).unwrap_err();
            assert!(e.contains("is not a finite number"), "{bad}: {e}");
        }
    }
}
