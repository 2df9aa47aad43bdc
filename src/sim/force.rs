//! External force profiles (MODEL.md §5): a half-sine pulse (also given as
//! an impulse over a duration) or a sampled trace, applied at a point fixed
//! on the head with a direction fixed in the world.

use nalgebra::Vector2;

use crate::model::Direction;

/// Most samples in a force trace.
pub const MAX_TRACE_SAMPLES: usize = 1_000_000;

/// A force over time, world frame, N.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceProfile {
    /// `F(t) = peak · sin(π (t − start)/duration) · u` on
    /// `[start, start + duration]`, zero elsewhere.
    HalfSine {
        /// Peak force, N (> 0).
        peak: f64,
        /// Pulse duration, s (> 0).
        duration: f64,
        /// Pulse start, s (≥ 0).
        start: f64,
        /// Direction `u`.
        direction: Direction,
    },
    /// Linear between samples `(t_k, fx_k, fy_k)`, zero outside them.
    Trace {
        /// Sample times, s, strictly increasing.
        t: Vec<f64>,
        /// `F_x` at the samples, N.
        fx: Vec<f64>,
        /// `F_y` at the samples, N.
        fy: Vec<f64>,
    },
}

/// An invalid force: `(field, message)` with the API's field names.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ForceError {
    /// Field name relative to the force object (`peak`, `t`, …).
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

fn err(field: &'static str, message: impl Into<String>) -> ForceError {
    ForceError {
        field,
        message: message.into(),
    }
}

impl ForceProfile {
    /// A half-sine pulse, validated: finite positive peak and duration,
    /// finite non-negative start.
    pub fn half_sine(
        peak: f64,
        duration: f64,
        start: f64,
        direction: Direction,
    ) -> Result<Self, ForceError> {
        if !peak.is_finite() || peak <= 0.0 {
            return Err(err("peak", "must be a positive finite force in N"));
        }
        if !duration.is_finite() || duration <= 0.0 {
            return Err(err("duration", "must be a positive finite time in s"));
        }
        if !start.is_finite() || start < 0.0 {
            return Err(err("start", "must be a non-negative finite time in s"));
        }
        Ok(ForceProfile::HalfSine {
            peak,
            duration,
            start,
            direction,
        })
    }

    /// A half-sine of given impulse `∫F dt = 2·peak·duration/π`, N·s.
    pub fn impulse(
        impulse: f64,
        duration: f64,
        start: f64,
        direction: Direction,
    ) -> Result<Self, ForceError> {
        if !impulse.is_finite() || impulse <= 0.0 {
            return Err(err("impulse", "must be a positive finite impulse in N·s"));
        }
        if !duration.is_finite() || duration <= 0.0 {
            return Err(err("duration", "must be a positive finite time in s"));
        }
        Self::half_sine(
            impulse * std::f64::consts::PI / (2.0 * duration),
            duration,
            start,
            direction,
        )
    }

    /// A sampled trace, validated: equal lengths, at least 2 samples, all
    /// finite, times strictly increasing and non-negative.
    pub fn trace(t: Vec<f64>, fx: Vec<f64>, fy: Vec<f64>) -> Result<Self, ForceError> {
        if t.len() < 2 {
            return Err(err("t", "needs at least 2 samples"));
        }
        if t.len() > MAX_TRACE_SAMPLES {
            return Err(err(
                "t",
                format!("has {} samples; at most {MAX_TRACE_SAMPLES}", t.len()),
            ));
        }
        if fx.len() != t.len() {
            return Err(err(
                "fx",
                format!("has {} samples but t has {}", fx.len(), t.len()),
            ));
        }
        if fy.len() != t.len() {
            return Err(err(
                "fy",
                format!("has {} samples but t has {}", fy.len(), t.len()),
            ));
        }
        for (name, v) in [("t", &t), ("fx", &fx), ("fy", &fy)] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(err(name, format!("sample {i} is not finite")));
            }
        }
        if t[0] < 0.0 {
            return Err(err("t", "must start at or after 0 s"));
        }
        if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(err(
                "t",
                format!(
                    "must be strictly increasing (sample {} ≤ sample {i})",
                    i + 1
                ),
            ));
        }
        Ok(ForceProfile::Trace { t, fx, fy })
    }

    /// Force at time `t`, N.
    #[inline]
    pub fn at(&self, t: f64) -> Vector2<f64> {
        match self {
            ForceProfile::HalfSine {
                peak,
                duration,
                start,
                direction,
            } => {
                let s = t - start;
                if (0.0..=*duration).contains(&s) {
                    direction.unit() * (peak * (std::f64::consts::PI * s / duration).sin())
                } else {
                    Vector2::zeros()
                }
            }
            ForceProfile::Trace { t: ts, fx, fy } => {
                let n = ts.len();
                if t < ts[0] || t > ts[n - 1] {
                    return Vector2::zeros();
                }
                // first index with ts[k] > t
                let k = ts.partition_point(|&x| x <= t);
                if k >= n {
                    return Vector2::new(fx[n - 1], fy[n - 1]);
                }
                let (t0, t1) = (ts[k - 1], ts[k]);
                let w = (t - t0) / (t1 - t0);
                Vector2::new(
                    fx[k - 1] + w * (fx[k] - fx[k - 1]),
                    fy[k - 1] + w * (fy[k] - fy[k - 1]),
                )
            }
        }
    }

    /// Times where the force or its derivative is discontinuous: the
    /// integrator restarts there (MODEL.md §5).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            ForceProfile::HalfSine {
                duration, start, ..
            } => vec![*start, start + duration],
            // The first and last samples (the load jumps from and to zero
            // outside) and every kink; a sample inside a run of equal
            // values (a zero lead-in or tail, a plateau) is not one, and
            // integrating across it is exact.
            ForceProfile::Trace { t, fx, fy } => {
                let n = t.len();
                let flat = |k: usize| {
                    fx[k - 1] == fx[k]
                        && fx[k] == fx[k + 1]
                        && fy[k - 1] == fy[k]
                        && fy[k] == fy[k + 1]
                };
                (0..n)
                    .filter(|&k| k == 0 || k == n - 1 || !flat(k))
                    .map(|k| t[k])
                    .collect()
            }
        }
    }

    /// Start and end of the load, s.
    pub fn span(&self) -> (f64, f64) {
        match self {
            ForceProfile::HalfSine {
                duration, start, ..
            } => (*start, start + duration),
            ForceProfile::Trace { t, .. } => (t[0], t[t.len() - 1]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_traces_breakpoints_are_its_ends_and_kinks() {
        let t: Vec<f64> = (0..9).map(f64::from).collect();
        let fx = vec![0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 0.0, 0.0];
        let fy = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let f = ForceProfile::trace(t, fx, fy).unwrap();
        // 1 sits in a flat run of both components and goes; 5 only in
        // one of fx (fy kinks at 5) and stays; 3, where the ramp is
        // straight, stays too: only equal values merge.
        assert_eq!(f.breakpoints(), [0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    }

    #[test]
    fn impulse_fixes_the_peak() {
        let f = ForceProfile::impulse(6.0, 0.02, 0.0, Direction::BACKWARD).unwrap();
        let ForceProfile::HalfSine { peak, .. } = f else {
            unreachable!()
        };
        assert!((peak - 6.0 * std::f64::consts::PI / 0.04).abs() < 1e-12);
        // ∫F = 2 peak T / π by the midpoint rule on a fine grid.
        let n = 100_000;
        let i: f64 = (0..n)
            .map(|k| f.at((k as f64 + 0.5) * 0.02 / n as f64).norm())
            .sum::<f64>()
            * 0.02
            / n as f64;
        assert!((i - 6.0).abs() < 1e-6);
    }

    #[test]
    fn trace_is_linear_between_samples_and_zero_outside() {
        let f = ForceProfile::trace(
            vec![0.01, 0.02, 0.04],
            vec![0.0, -100.0, 0.0],
            vec![0.0, 10.0, 20.0],
        )
        .unwrap();
        assert_eq!(f.at(0.0), Vector2::zeros());
        assert_eq!(f.at(0.05), Vector2::zeros());
        assert!((f.at(0.015) - Vector2::new(-50.0, 5.0)).norm() < 1e-12);
        assert!((f.at(0.03) - Vector2::new(-50.0, 15.0)).norm() < 1e-12);
        assert_eq!(f.at(0.04), Vector2::new(0.0, 20.0));
    }

    #[test]
    fn rejects_bad_traces() {
        let ok = || vec![0.0, 1.0, 2.0];
        assert_eq!(
            ForceProfile::trace(vec![0.0, 0.0, 1.0], ok(), ok())
                .unwrap_err()
                .field,
            "t"
        );
        assert_eq!(
            ForceProfile::trace(ok(), vec![1.0], ok())
                .unwrap_err()
                .field,
            "fx"
        );
        assert_eq!(
            ForceProfile::trace(ok(), ok(), vec![1.0, f64::NAN, 0.0])
                .unwrap_err()
                .field,
            "fy"
        );
        assert_eq!(
            ForceProfile::half_sine(-1.0, 1.0, 0.0, Direction::BACKWARD)
                .unwrap_err()
                .field,
            "peak"
        );
        assert_eq!(
            ForceProfile::half_sine(1.0, 0.0, 0.0, Direction::BACKWARD)
                .unwrap_err()
                .field,
            "duration"
        );
    }
}
