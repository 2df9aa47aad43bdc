//! Axis ranges, "nice" tick positions and tick label formatting.

use super::RenderError;

/// Finite min and max of `v`, or `None` if no value is finite.
pub(crate) fn finite_min_max<'a, I: IntoIterator<Item = &'a f64>>(v: I) -> Option<(f64, f64)> {
    let mut it = v.into_iter().copied().filter(|x| x.is_finite());
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), x| (lo.min(x), hi.max(x))))
}

/// Turns a data extent into a drawable axis range: pads degenerate
/// (all-equal) extents, optionally adds a relative margin, and rejects spans
/// too large to represent.
pub(crate) fn axis_range(lo: f64, hi: f64, margin: f64) -> Result<(f64, f64), RenderError> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Ok((0.0, 1.0));
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mag = lo.abs().max(hi.abs());
    let (lo, hi) = if hi - lo <= mag * 1e-12 {
        let c = 0.5 * (lo + hi);
        let d = if c == 0.0 { 1.0 } else { c.abs() * 0.05 };
        (c - d, c + d)
    } else {
        let m = (hi - lo) * margin;
        (lo - m, hi + m)
    };
    if !(hi - lo).is_finite() {
        return Err(RenderError::InvalidInput(
            "value range too large to plot".to_string(),
        ));
    }
    Ok((lo, hi))
}

/// Tick step as `m × 10^e` with m ∈ {1, 2, 5}, giving at most about
/// `target` ticks over `[lo, hi]`.
fn step_parts(lo: f64, hi: f64, target: usize) -> Option<(f64, i32)> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return None;
    }
    let raw = span / target.max(1) as f64;
    let mut e = raw.log10().floor() as i32;
    for _ in 0..2 {
        for m in [1.0, 2.0, 5.0] {
            if scaled(m, e) >= raw {
                return Some((m, e));
            }
        }
        e += 1;
    }
    Some((1.0, e))
}

/// `m × 10^e`, computed so that decimal values like 0.3 come out exact.
fn scaled(m: f64, e: i32) -> f64 {
    if e >= 0 {
        m * 10f64.powi(e)
    } else {
        m / 10f64.powi(-e)
    }
}

/// Tick step (1, 2 or 5 × 10^k) giving at most about `target` ticks over `[lo, hi]`.
pub(crate) fn tick_step(lo: f64, hi: f64, target: usize) -> f64 {
    step_parts(lo, hi, target).map_or(1.0, |(m, e)| scaled(m, e))
}

/// Tick positions inside `[lo, hi]` at multiples of [`tick_step`] (at most 60).
pub(crate) fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let Some((m, e)) = step_parts(lo, hi, target) else {
        return Vec::new();
    };
    let step = scaled(m, e);
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil();
    let mut out = Vec::new();
    for k in 0..60 {
        let t = scaled((first + k as f64) * m, e);
        if t > hi + step * 1e-9 {
            break;
        }
        // Avoid a negative zero.
        out.push(if t == 0.0 { 0.0 } else { t });
    }
    out
}

/// Formats a tick value so that ticks `step` apart are distinguishable.
/// Scientific notation (with trailing mantissa zeros trimmed) is used on the
/// whole axis when its largest magnitude `axis_mag` is ≥ 1e5 or < 1e-3.
pub(crate) fn fmt_tick(v: f64, step: f64, axis_mag: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let step = if step.is_finite() && step > 0.0 {
        step
    } else {
        v.abs()
    };
    let axis_mag = if axis_mag.is_finite() {
        axis_mag.max(v.abs())
    } else {
        v.abs()
    };
    if !(1e-3..1e5).contains(&axis_mag) {
        let digits = (v.abs().log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize;
        return trim_mantissa(&format!("{v:.digits$e}"));
    }
    let decimals = (-step.log10().floor()).clamp(0.0, 10.0) as usize;
    format!("{v:.decimals$}")
}

/// "1.500e-4" → "1.5e-4", "2.0e6" → "2e6".
fn trim_mantissa(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => s.to_string(),
    }
}

/// Formats a single value for captions and labels (4 significant digits).
pub(crate) fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "NaN".to_string();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return trim_mantissa(&format!("{v:.3e}"));
    }
    let decimals = (3.0 - a.log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice() {
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(
            ticks(-0.3, 0.3, 6),
            vec![-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
        );
        assert!(ticks(f64::NAN, 1.0, 5).is_empty());
        assert!(ticks(1.0, 1.0, 5).is_empty());
        assert!(ticks(0.0, 1e300, 5).len() <= 60);
    }

    #[test]
    fn formats() {
        assert_eq!(fmt_tick(0.30000000000000004, 0.1, 1.0), "0.3");
        assert_eq!(fmt_tick(120.0, 20.0, 200.0), "120");
        assert_eq!(fmt_tick(-0.0, 0.1, 1.0), "0");
        assert_eq!(fmt_tick(2.5e-5, 5e-6, 3e-5), "2.5e-5");
        assert_eq!(fmt_tick(8e5, 2e5, 2.4e6), "8e5");
        assert_eq!(fmt_tick(1.2e6, 2e5, 2.4e6), "1.2e6");
        assert_eq!(fmt_tick(5e4, 5e4, 2e5), "5e4");
        assert_eq!(fmt_value(1.23456), "1.235");
        assert_eq!(fmt_value(-2000.0), "-2000");
        assert_eq!(fmt_value(f64::NAN), "NaN");
        assert_eq!(fmt_value(1e-4), "1e-4");
        assert_eq!(fmt_value(-1.25e7), "-1.25e7");
    }

    #[test]
    fn ranges() {
        assert_eq!(axis_range(3.0, 3.0, 0.0).ok(), Some((2.85, 3.15)));
        assert_eq!(axis_range(0.0, 0.0, 0.0).ok(), Some((-1.0, 1.0)));
        assert!(axis_range(-1e308, 1e308, 0.1).is_err());
    }
}
