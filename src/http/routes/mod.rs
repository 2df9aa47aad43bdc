//! One module per resource, each with its own `router()`.

pub mod admittance;
pub mod fits;
pub mod jobs;
pub mod presets;
pub mod profile_admittance;
pub mod simulations;
pub mod studies;
pub mod sweeps;
pub mod system;

#[cfg(test)]
mod tests {
    //! The shape hints a 422 shows for a name-for-object slip (serde's
    //! `expecting` on each request object) quote example objects; a user
    //! copies them, so each quoted JSON object must be a valid value of
    //! its type, and must resolve where the type resolves on its own.

    use super::{fits::MeasuredSpec, simulations, sweeps};
    use crate::http::types::{ConfigurationSpec, Issues, JointsSpec, ModelSpec, PointSpec};
    use serde::de::DeserializeOwned;

    /// The `expecting` text of `T`, as serde reports it for a boolean.
    fn hint<T: DeserializeOwned + std::fmt::Debug>() -> String {
        let e = serde_json::from_str::<T>("true").expect_err("a boolean is no object");
        let e = e.to_string();
        let (_, hint) = e
            .split_once("expected ")
            .unwrap_or_else(|| panic!("no expectation in {e:?}"));
        hint.split(" at line ").next().unwrap_or(hint).to_string()
    }

    /// Every outermost `{…}` in `text` that is valid JSON (shape sketches
    /// such as `{"x", "y"}` are not, and are skipped), parsed as `T`.
    fn examples<T: DeserializeOwned>(text: &str) -> Vec<T> {
        let mut out = Vec::new();
        let (mut depth, mut start) = (0usize, 0usize);
        for (i, c) in text.char_indices() {
            match c {
                '{' => {
                    if depth == 0 {
                        start = i;
                    }
                    depth += 1;
                }
                '}' if depth > 0 => {
                    depth -= 1;
                    if depth == 0 {
                        let quoted = &text[start..=i];
                        if let Ok(v) = serde_json::from_str::<serde_json::Value>(quoted) {
                            match serde_json::from_value::<T>(v) {
                                Ok(t) => out.push(t),
                                Err(e) => panic!("the hint's example {quoted} is no value: {e}"),
                            }
                        }
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The examples of `T`'s hint, checking there are `n` of them.
    fn quoted<T: DeserializeOwned + std::fmt::Debug>(n: usize) -> Vec<T> {
        let text = hint::<T>();
        let found = examples::<T>(&text);
        assert_eq!(found.len(), n, "JSON examples in {text:?}");
        found
    }

    #[test]
    fn the_hints_examples_are_valid_values() {
        let mut issues = Issues::default();
        for m in quoted::<ModelSpec>(2) {
            assert!(m.resolve("/model", &mut issues).is_some(), "{m:?}");
        }
        for c in quoted::<ConfigurationSpec>(1) {
            assert!(c.resolve("/initial", &mut issues).is_some(), "{c:?}");
        }
        for j in quoted::<JointsSpec>(1) {
            assert!(j.resolve("/joints", &mut issues).is_some(), "{j:?}");
        }
        let human = ModelSpec::default().resolve("/model", &mut issues).unwrap();
        for p in quoted::<PointSpec>(1) {
            assert!(p.resolve("/point", &human, &mut issues).is_some(), "{p:?}");
        }
        let backward = crate::model::Direction::new(-1.0, 0.0).ok();
        for f in quoted::<simulations::ForceSpec>(1) {
            assert!(
                f.resolve("/force", backward, &mut issues).is_some(),
                "{f:?}"
            );
        }
        quoted::<simulations::TolerancesSpec>(1);
        quoted::<sweeps::RangeSpec>(1);
        quoted::<sweeps::PlaneSpec>(1);
        quoted::<sweeps::ContactSpec>(2);
        // A sketch only (`[...]` is no JSON): nothing to parse.
        quoted::<MeasuredSpec>(0);
        assert!(issues.is_empty(), "{issues:?}");
    }
}
