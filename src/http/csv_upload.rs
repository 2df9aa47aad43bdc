//! The CSV tables users upload (measured kinematics, fit trials), read
//! alike: a header row naming the columns, then one row per sample.
//!
//! The separator is taken from the header row: a comma, else a tab, else
//! a semicolon (lab software and spreadsheets in many locales write tabs
//! or semicolons; no column name holds one of them). Cells are trimmed; a
//! UTF-8 byte-order mark is skipped. A cell written with a decimal comma
//! (`0,001`) is refused with a hint rather than misread. Blank lines
//! (empty or of only spaces) are skipped, before the header and after
//! it, and so are lines after it of only empty cells (a spreadsheet's
//! trailing `,,,` rows); an error names the file's line (as an editor
//! counts them, the header's included), not the sample's index.
//! A row must have one cell per column ([`row_cells`]).

/// A reader over `bytes` with the header row's separator (the header
/// being the first line that is not blank), that separator (for
/// [`row_cells`]) and the file lines of its records ([`Lines`]). A UTF-8
/// byte-order mark is dropped first (Excel's "CSV UTF-8" writes one),
/// then the lines before the header of only whitespace, as blank (the
/// csv crate skips empty lines only, and read `   ` as a header naming
/// one empty column: a found 422 "unknown CSV column ``"); lines end at
/// `\n`, `\r\n` or `\r`, as the csv crate ends them.
pub fn reader(bytes: &[u8]) -> (csv::Reader<&[u8]>, u8, Lines<'_>) {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let skip = match bytes.iter().position(|b| !b.is_ascii_whitespace()) {
        Some(p) => bytes[..p]
            .iter()
            .rposition(|b| matches!(b, b'\n' | b'\r'))
            .map_or(0, |k| k + 1),
        None => bytes.len(),
    };
    let line = 1 + line_ends(bytes, 0..skip);
    let table = &bytes[skip..];
    let sep = separator(table);
    let reader = csv::ReaderBuilder::new()
        .delimiter(sep)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(table);
    let lines = Lines {
        bytes: table,
        at: 0,
        line,
    };
    (reader, sep, lines)
}

/// The lines that end within `range` of `bytes`: each `\n`, and each
/// `\r` not followed by one (the csv crate's line ends).
fn line_ends(bytes: &[u8], range: std::ops::Range<usize>) -> u64 {
    range
        .filter(|&k| bytes[k] == b'\n' || (bytes[k] == b'\r' && bytes.get(k + 1) != Some(&b'\n')))
        .count() as u64
}

/// The separator of the table `bytes`: its header row's (the first line
/// that is not blank) comma, else tab, else semicolon; a comma if none.
fn separator(bytes: &[u8]) -> u8 {
    let header = bytes
        .split(|b| matches!(b, b'\n' | b'\r'))
        .find(|l| l.iter().any(|b| !b.is_ascii_whitespace()))
        .unwrap_or_default();
    [b',', b'\t', b';']
        .into_iter()
        .find(|d| header.contains(d))
        .unwrap_or(b',')
}

/// Whether the row `rec` (the `row`-th sample, on file `line`) holds a
/// sample: `Ok(false)` for a line of only spaces or empty cells, skipped
/// as blank lines are; a 422 when its cells are not one per column of
/// `headers`, at `{base}/{column}/{row}`, the column the first missing
/// cell's (or, for a row too long, the last). The reader is flexible so
/// these are told here: the csv crate's own error named no field.
pub fn row_cells(
    separator: u8,
    headers: &csv::StringRecord,
    rec: &csv::StringRecord,
    line: u64,
    base: &str,
    row: usize,
) -> Result<bool, crate::http::ApiError> {
    if rec.iter().all(str::is_empty) {
        return Ok(false);
    }
    let (want, got) = (headers.len(), rec.len());
    if got == want {
        return Ok(true);
    }
    let column = headers.get(got.min(want.saturating_sub(1))).unwrap_or("");
    let cells = |n: usize| {
        if n == 1 {
            "1 cell".to_string()
        } else {
            format!("{n} cells")
        }
    };
    let mut detail = format!(
        "CSV line {line} has {}; the header names {} ({})",
        cells(got),
        if want == 1 {
            "1 column".to_string()
        } else {
            format!("{want} columns")
        },
        headers
            .iter()
            .collect::<Vec<_>>()
            .join(&char::from(separator).to_string())
    );
    if got > want && separator == b',' {
        detail.push_str(
            "; a decimal comma (`0,001`) splits a cell where `,` separates them: \
             write a decimal point, or separate cells with `;`",
        );
    }
    Err(crate::http::ApiError::invalid_field(
        format!("{base}/{}/{row}", crate::http::extract::escape(column)),
        detail,
    ))
}

/// The file lines records start on (1 is the first line, blank lines
/// counted), as a user finds them in an editor; records asked in order.
///
/// Not `csv::Position::line`: after blank lines it gives the first blank
/// line's number (rust-csv issue #208, open), and its byte offset points
/// there too, so the blank lines from that offset are skipped here.
pub struct Lines<'a> {
    bytes: &'a [u8],
    /// Bytes counted so far, and the line they end on.
    at: usize,
    line: u64,
}

impl Lines<'_> {
    /// The line `rec` starts on (0 if the reader gave no position).
    pub fn of(&mut self, rec: &csv::StringRecord) -> u64 {
        let Some(p) = rec.position() else {
            return 0;
        };
        let mut start =
            usize::try_from(p.byte()).map_or(self.bytes.len(), |b| b.min(self.bytes.len()));
        while start < self.bytes.len() && matches!(self.bytes[start], b'\n' | b'\r') {
            start += 1;
        }
        if start > self.at {
            self.line += line_ends(self.bytes, self.at..start);
            self.at = start;
        }
        self.line
    }
}

/// The first column the header names twice, as `(name, first, second)`
/// (1-based column numbers): a table's column must be one thing, and
/// reading either copy would silently drop the other.
pub fn repeated_column(headers: &csv::StringRecord) -> Option<(&str, usize, usize)> {
    headers.iter().enumerate().find_map(|(j, h)| {
        headers
            .iter()
            .take(j)
            .position(|g| g == h)
            .map(|i| (h, i + 1, j + 1))
    })
}

/// The error for [`repeated_column`]'s find, at `{base}/{name}`.
pub fn repeated_column_error(
    base: &str,
    (name, i, j): (&str, usize, usize),
) -> crate::http::ApiError {
    crate::http::ApiError::invalid_field(
        format!("{base}/{}", crate::http::extract::escape(name)),
        format!("the CSV header names `{name}` twice (columns {i} and {j}); give each column once"),
    )
}

/// A cell as a finite number, or why not (`line` as [`Lines`] gives it).
pub fn number(cell: &str, line: u64) -> Result<f64, String> {
    if let Some(v) = cell.parse::<f64>().ok().filter(|v| v.is_finite()) {
        return Ok(v);
    }
    let point = cell.replacen(',', ".", 1);
    if cell.contains(',') && point.parse::<f64>().is_ok_and(f64::is_finite) {
        // `1,250` may be 1.25 with a decimal comma or 1250 with a
        // thousands separator: say both (the hint alone had invited a
        // 1000-fold error).
        let plain = cell.replacen(',', "", 1);
        let digits = |x: &str| !x.is_empty() && x.bytes().all(|b| b.is_ascii_digit());
        let thousands = cell.split_once(',').is_some_and(|(before, after)| {
            let before = before.trim_start_matches(['-', '+']);
            digits(before)
                && before.len() <= 3
                && !before.starts_with('0')
                && after.len() == 3
                && digits(after)
        });
        if thousands {
            return Err(format!(
                "CSV line {line}: `{cell}` has a comma: write `{point}` if it is a decimal comma, \
                 `{plain}` if it separates thousands (numbers take a decimal point and no separators)"
            ));
        }
        return Err(format!(
            "CSV line {line}: `{cell}` has a decimal comma; write a decimal point (`{point}`)"
        ));
    }
    Err(format!("CSV line {line}: `{cell}` is not a finite number"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(bytes: &[u8]) -> Vec<Vec<String>> {
        let mut r = reader(bytes).0;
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
        // A blank first line: the header (and its separator) is the next.
        assert_eq!(table(b"\r\nt\tw\n0\t1.5\n0.001\t2\n"), want);
    }

    #[test]
    fn a_column_named_twice_is_found() {
        let headers = |s: &str| csv::StringRecord::from(s.split(',').collect::<Vec<_>>());
        assert_eq!(repeated_column(&headers("t,a,b")), None);
        assert_eq!(repeated_column(&headers("t,a,b,a,t")), Some(("a", 2, 4)));
        let e = repeated_column_error("/trials/1", ("a/b", 1, 3));
        assert_eq!(e.errors()[0].field, "/trials/1/a~1b");
    }

    #[test]
    fn records_know_their_file_line() {
        let table = b"\nt,w\n0,1\n\n\n0.001,2\r\n\r\n3,4\n5,6\n";
        let (mut r, _, mut lines) = reader(table);
        let at: Vec<u64> = r.records().map(|rec| lines.of(&rec.unwrap())).collect();
        assert_eq!(at, vec![3, 6, 8, 9]);
        // Lines of only spaces before the header are blank lines too,
        // after a byte-order mark and with any line ending.
        for table in [
            &b"  \n\t\r\nt,w\n0,1\n\n2,3\n"[..],
            b"\xef\xbb\xbf  \n\r\nt,w\n0,1\n\n2,3\n",
            b"\xef\xbb\xbf\n \rt;w\n0;1\n\n2;3\n",
        ] {
            let (mut r, _, mut lines) = reader(table);
            let name = String::from_utf8_lossy(table);
            assert_eq!(r.headers().unwrap(), vec!["t", "w"], "{name:?}");
            let at: Vec<u64> = r.records().map(|rec| lines.of(&rec.unwrap())).collect();
            assert_eq!(at, vec![4, 6], "{name:?}");
        }
        // Lines that end in a lone CR (old Mac files) count as lines,
        // and their header's separator is found.
        let table = b"t;w\r0;1\r\r2;3\r";
        let (mut r, sep, mut lines) = reader(table);
        assert_eq!((r.headers().unwrap().len(), sep), (2, b';'));
        let at: Vec<u64> = r.records().map(|rec| lines.of(&rec.unwrap())).collect();
        assert_eq!(at, vec![2, 4]);
        // A table of only blank lines has no header at all.
        for table in [&b"   "[..], b"\n  ", b"\xef\xbb\xbf \r\n\t"] {
            assert!(reader(table).0.headers().unwrap().is_empty());
        }
    }

    #[test]
    fn rows_hold_one_cell_per_column() {
        let table = b"t,a,b\n0,1,2\n   \n,,\n1,2\n0,001,2,3\n";
        let (mut r, sep, mut lines) = reader(table);
        let headers = r.headers().unwrap().clone();
        let got: Vec<Result<bool, (String, String)>> = r
            .records()
            .map(|rec| {
                let rec = rec.unwrap();
                let line = lines.of(&rec);
                row_cells(sep, &headers, &rec, line, "/trials/0", 1).map_err(|e| {
                    let e = &e.errors()[0];
                    (e.field.clone(), e.message.clone())
                })
            })
            .collect();
        assert_eq!(got[..3], [Ok(true), Ok(false), Ok(false)]);
        let (field, message) = got[3].clone().unwrap_err();
        assert_eq!(field, "/trials/0/b/1");
        assert!(
            message.starts_with("CSV line 5 has 2 cells; the header names 3 columns (t,a,b)"),
            "{message}"
        );
        let (field, message) = got[4].clone().unwrap_err();
        assert_eq!(field, "/trials/0/b/1");
        assert!(
            message.contains("line 6 has 4 cells") && message.contains("decimal comma"),
            "{message}"
        );
        // With `;` between cells a comma splits none: no such hint, and
        // the header shown as written.
        let table = b"t;a\n0;1;2\n";
        let (mut r, sep, _) = reader(table);
        let headers = r.headers().unwrap().clone();
        let rec = r.records().next().unwrap().unwrap();
        let e = row_cells(sep, &headers, &rec, 2, "", 0).unwrap_err();
        let message = &e.errors()[0].message;
        assert!(
            message.contains("(t;a)") && !message.contains("decimal comma"),
            "{message}"
        );
    }

    #[test]
    fn cells_are_finite_numbers_with_a_decimal_point() {
        assert_eq!(number("-1.5e-3", 2), Ok(-1.5e-3));
        let e = number("0,001", 3).unwrap_err();
        assert!(
            e.contains("CSV line 3:") && e.contains("decimal comma") && e.contains("`0.001`"),
            "{e}"
        );
        // Three digits after the comma, a nonzero integer part: it may be
        // a thousands separator, and the answer says both readings.
        let e = number("-1,250", 4).unwrap_err();
        assert!(
            e.contains("write `-1.250` if it is a decimal comma")
                && e.contains("`-1250` if it separates thousands"),
            "{e}"
        );
        for bad in ["", "abc", "NaN", "inf", "1e999", "1,2,3"] {
            let e = number(bad, 2).unwrap_err();
            assert!(e.contains("is not a finite number"), "{bad}: {e}");
        }
    }
}
