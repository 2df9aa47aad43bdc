//! The README's curl examples give the output it shows: every `$ curl`
//! example whose output is not abridged (no `...`) is replayed against the
//! router and compared (JSON by value, text exactly).

mod common;

use axum::{body::Body, http::Request};
use common::{app, send};

struct Example {
    method: &'static str,
    path: String,
    content_type: Option<String>,
    body: String,
    expected: String,
}

/// Parse `$ curl …` commands (possibly continued over lines) and the
/// output lines that follow them, up to the end of the code block.
fn examples(readme: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut lines = readme.lines().peekable();
    while let Some(line) = lines.next() {
        let Some(cmd) = line.strip_prefix("$ curl ") else {
            continue;
        };
        let mut cmd = cmd.to_string();
        // Continuation: a trailing backslash, or an open single quote.
        while cmd.ends_with('\\') || cmd.matches('\'').count() % 2 == 1 {
            if cmd.ends_with('\\') {
                cmd.pop();
            } else {
                cmd.push('\n');
            }
            match lines.next() {
                Some(l) => cmd.push_str(l.trim_start()),
                None => break,
            }
        }
        let mut expected = String::new();
        while let Some(l) = lines.peek() {
            if l.starts_with("```") || l.starts_with("$ ") {
                break;
            }
            expected.push_str(lines.next().unwrap());
            expected.push('\n');
        }
        let path = cmd
            .split_whitespace()
            .find_map(|w| {
                w.trim_matches('\'')
                    .strip_prefix("localhost:8080")
                    .map(str::to_string)
            })
            .expect("example names localhost:8080");
        let quoted = |flag: &str| -> Option<String> {
            let i = cmd.find(flag)?;
            let rest = &cmd[i + flag.len()..];
            let rest = rest.trim_start();
            let (open, rest) = if let Some(r) = rest.strip_prefix("$'") {
                ("$'", r)
            } else {
                ("'", rest.strip_prefix('\'')?)
            };
            let end = rest.find('\'')?;
            let raw = &rest[..end];
            Some(if open == "$'" {
                raw.replace("\\n", "\n")
            } else {
                raw.to_string()
            })
        };
        let body = quoted("--data-binary")
            .or_else(|| quoted("-d "))
            .unwrap_or_default();
        let content_type =
            quoted("-H ").and_then(|h| h.strip_prefix("content-type: ").map(str::to_string));
        out.push(Example {
            method: if body.is_empty() { "GET" } else { "POST" },
            path,
            content_type,
            body,
            expected,
        });
    }
    out
}

#[tokio::test]
async fn readme_examples_give_the_output_shown() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let all = examples(&readme);
    assert!(all.len() >= 8, "found only {} curl examples", all.len());
    let app = app();
    let mut checked = 0;
    for ex in &all {
        let mut req = Request::builder().method(ex.method).uri(&ex.path);
        if let Some(ct) = &ex.content_type {
            req = req.header("content-type", ct);
        }
        let r = send(&app, req.body(Body::from(ex.body.clone())).unwrap()).await;
        assert!(
            r.status.as_u16() < 500,
            "{} {}: {}",
            ex.method,
            ex.path,
            r.text()
        );
        let got = r.text();
        if ex.expected.contains("...") || ex.expected.contains('…') {
            // Abridged in the README: every long number shown must be in
            // the real output.
            for num in ex
                .expected
                .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
            {
                let digits = num.chars().filter(|c| c.is_ascii_digit()).count();
                if digits >= 8 && num.parse::<f64>().is_ok() {
                    assert!(
                        got.contains(num),
                        "{} {}: README shows {num}, not in the output",
                        ex.method,
                        ex.path
                    );
                }
            }
            continue;
        }
        match (
            serde_json::from_str::<serde_json::Value>(&got),
            serde_json::from_str::<serde_json::Value>(&ex.expected),
        ) {
            (Ok(a), Ok(b)) => assert_eq!(
                a, b,
                "{} {}: README shows\n{}\nservice gives\n{got}",
                ex.method, ex.path, ex.expected
            ),
            _ => assert_eq!(
                got.trim_end(),
                ex.expected.trim_end(),
                "{} {}",
                ex.method,
                ex.path
            ),
        }
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} unabridged examples checked");
}
