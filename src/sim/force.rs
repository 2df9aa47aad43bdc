//! External force profiles (MODEL.md §5): a half-sine pulse (also given as
//! an impulse over a duration) or a sampled trace, applied at a point fixed
//! on the head with a direction fixed in the world.

use std::cell::Cell;

use nalgebra::Vector2;

use super::{integrate::Breakpoint, isa::Kernel, trig};
use crate::model::{Direction, shown};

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
    /// Field name relative to the force object (`peak`, `t`, `fx/3`, …).
    pub field: std::borrow::Cow<'static, str>,
    /// What is wrong.
    pub message: String,
}

fn err(field: impl Into<std::borrow::Cow<'static, str>>, message: impl Into<String>) -> ForceError {
    ForceError {
        field: field.into(),
        message: message.into(),
    }
}

/// A load's breakpoints ([`ForceProfile::breakpoints`]), read as a slice:
/// a pulse's two in place, so a simulation under a half-sine (every
/// objective evaluation of a fit to half-sine trials) allocates none; a
/// trace's in a vector.
#[derive(Debug, Clone, PartialEq)]
pub enum Breakpoints {
    /// A half-sine's start and end.
    Pulse([Breakpoint; 2]),
    /// A trace's.
    Trace(Vec<Breakpoint>),
}

impl std::ops::Deref for Breakpoints {
    type Target = [Breakpoint];

    fn deref(&self) -> &[Breakpoint] {
        match self {
            Breakpoints::Pulse(b) => b,
            Breakpoints::Trace(b) => b,
        }
    }
}

/// Largest force a load may have, N: a half-sine's peak, or each
/// component of a trace sample. Orders of magnitude beyond any blow to a
/// head (a car crash's head load is of order 10⁴ N; the paper's largest,
/// 3000 N), so a larger value is a unit or typing error. Far above it the
/// state can overflow: a 1e300 N half-sine failed the integration at its
/// first steps.
pub const MAX_FORCE: f64 = 1e9;

/// The message for a force over [`MAX_FORCE`].
fn too_strong(f: f64) -> String {
    format!(
        "{} N is beyond any blow to a head (at most 1e9 N)",
        shown(f)
    )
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
        if peak > MAX_FORCE {
            return Err(err("peak", too_strong(peak)));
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
        let peak = impulse * std::f64::consts::PI / (2.0 * duration);
        if peak > MAX_FORCE {
            return Err(err(
                "impulse",
                format!(
                    "over {} s gives a peak of {} N, beyond any blow to a head (at most 1e9 N)",
                    shown(duration),
                    shown(peak)
                ),
            ));
        }
        Self::half_sine(peak, duration, start, direction)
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
        for (name, v) in [("fx", &fx), ("fy", &fy)] {
            if let Some(i) = v.iter().position(|x| x.abs() > MAX_FORCE) {
                return Err(err(format!("{name}/{i}"), too_strong(v[i])));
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
    #[inline(always)]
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
                    direction.unit()
                        * (peak * trig::sin_cos_any(std::f64::consts::PI * s / duration).0)
                } else {
                    Vector2::zeros()
                }
            }
            ForceProfile::Trace { .. } => self.at_near(t, &Cell::new(0)),
        }
    }

    /// [`Self::at`], the same value to the bit, for a caller whose times
    /// mostly stay in or move to the next segment of a trace (an
    /// integrator, a pass over sample times): `cursor` remembers the
    /// segment last used and is checked, with its successor, before a
    /// binary search. Without it every evaluation under a 1000-sample trace
    /// searched ten levels deep.
    #[inline(always)]
    pub fn at_near(&self, t: f64, cursor: &Cell<usize>) -> Vector2<f64> {
        let ForceProfile::Trace { t: ts, fx, fy } = self else {
            return self.at(t);
        };
        let n = ts.len();
        if t < ts[0] || t > ts[n - 1] {
            return Vector2::zeros();
        }
        // k: the first index with ts[k] > t (n past the last sample).
        let within = |k: usize| k >= 1 && k < n && ts[k - 1] <= t && t < ts[k];
        let c = cursor.get();
        let k = if within(c) {
            c
        } else if within(c + 1) {
            c + 1
        } else {
            ts.partition_point(|&x| x <= t)
        };
        if k >= n {
            return Vector2::new(fx[n - 1], fy[n - 1]);
        }
        cursor.set(k);
        let (t0, t1) = (ts[k - 1], ts[k]);
        let w = (t - t0) / (t1 - t0);
        Vector2::new(
            fx[k - 1] + w * (fx[k] - fx[k - 1]),
            fy[k - 1] + w * (fy[k] - fy[k - 1]),
        )
    }

    /// Times where the force or its derivative is discontinuous, in
    /// order, each marked with whether the force itself jumps there: the
    /// integrator restarts at each (MODEL.md §5).
    pub fn breakpoints(&self) -> Breakpoints {
        match self {
            // A half-sine is zero at both ends: it kinks there.
            ForceProfile::HalfSine {
                duration, start, ..
            } => Breakpoints::Pulse([Breakpoint::kink(*start), Breakpoint::kink(start + duration)]),
            // The first and last samples (the load jumps from and to zero
            // outside, unless the sample is zero) and every kink; a sample
            // inside a run of equal values (a zero lead-in or tail, a
            // plateau) is not one, and integrating across it is exact.
            ForceProfile::Trace { t, fx, fy } => {
                let n = t.len();
                let flat = |k: usize| {
                    fx[k - 1] == fx[k]
                        && fx[k] == fx[k + 1]
                        && fy[k - 1] == fy[k]
                        && fy[k] == fy[k + 1]
                };
                let end = |k: usize| Breakpoint {
                    t: t[k],
                    jump: fx[k] != 0.0 || fy[k] != 0.0,
                };
                Breakpoints::Trace(
                    (0..n)
                        .filter_map(|k| {
                            if k == 0 || k == n - 1 {
                                Some(end(k))
                            } else if flat(k) {
                                None
                            } else {
                                Some(Breakpoint::kink(t[k]))
                            }
                        })
                        .collect(),
                )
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

    /// Whether the force is zero at every time (a trace of zero samples; a
    /// half-sine's peak is positive).
    pub fn is_zero(&self) -> bool {
        match self {
            ForceProfile::Trace { fx, fy, .. } => fx.iter().chain(fy.iter()).all(|&f| f == 0.0),
            ForceProfile::HalfSine { peak, .. } => *peak == 0.0,
        }
    }

    /// Whether the load starts before `end`, the last time of the window
    /// it is applied over (s). A load starting at or after it would
    /// never act on the head: usually a time sent in milliseconds (a
    /// start of 5 for 0.005 s). The error names the start's field
    /// (`start`, or a trace's first time `t/0`).
    pub fn acts_before(&self, end: f64) -> Result<(), ForceError> {
        let (start, _) = self.span();
        if start < end {
            return Ok(());
        }
        let field = match self {
            ForceProfile::Trace { .. } => "t/0",
            ForceProfile::HalfSine { .. } => "start",
        };
        Err(err(
            field,
            format!(
                "the load starts at {} s, at or after the last time of the {} s window: it would never act on the head (times are seconds)",
                shown(start),
                shown(end)
            ),
        ))
    }
}

/// The load at each of `times` (s, non-decreasing), appended to `out` as
/// `[F_x, F_y]`, N: [`ForceProfile::at`]'s values to the bit, for a pass
/// over many samples ([`Isa::run`](super::isa::Isa::run) compiles it for
/// the widest vectors the processor has). One at a time, a half-sine's
/// samples were about 4 % of a 10 kHz laboratory impact's instructions.
pub(crate) struct Samples<'f> {
    pub(crate) force: &'f ForceProfile,
    pub(crate) times: &'f [f64],
    pub(crate) out: &'f mut Vec<[f64; 2]>,
}

impl Kernel for Samples<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        match *self.force {
            ForceProfile::HalfSine {
                peak,
                duration,
                start,
                direction,
            } => {
                let u = direction.unit();
                let ts = self.times;
                let first = self.out.len();
                self.out.resize(first + ts.len(), [0.0; 2]);
                // The samples inside the pulse, `0 ≤ t − start ≤ duration`,
                // are one run of the (non-decreasing, as every caller's)
                // times; the rest stay zero. Inside, a loop with no branch
                // and no call, so it vectorises (written in place: `extend`
                // went through an iterator fold compiled apart).
                let lo = ts.partition_point(|&t| t - start < 0.0);
                let hi = lo + ts[lo..].partition_point(|&t| t - start <= duration);
                let out = &mut self.out[first + lo..first + hi];
                for (o, &t) in out.iter_mut().zip(&ts[lo..hi]) {
                    let s = t - start;
                    // `at`'s argument, within [0, π], where `sin_cos` is
                    // `sin_cos_any` (tested).
                    let v = peak * trig::sin_cos(std::f64::consts::PI * s / duration).0;
                    *o = [u.x * v, u.y * v];
                }
            }
            ForceProfile::Trace { .. } => {
                let cursor = Cell::new(0);
                self.out.extend(self.times.iter().map(|&t| {
                    let v = self.force.at_near(t, &cursor);
                    [v.x, v.y]
                }));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::isa::Isa;

    /// A load acts when it starts strictly before the window's last
    /// time; at or after it, the error names the start's field.
    #[test]
    fn a_load_acts_only_if_it_starts_inside_the_window() {
        let pulse =
            |start| ForceProfile::half_sine(150.0, 0.01, start, Direction::BACKWARD).unwrap();
        assert_eq!(pulse(0.0).acts_before(0.3), Ok(()));
        assert_eq!(pulse(0.2999).acts_before(0.3), Ok(()));
        for start in [0.3, 5.0] {
            let e = pulse(start).acts_before(0.3).unwrap_err();
            assert_eq!(e.field, "start");
            assert!(e.message.contains("(times are seconds)"), "{}", e.message);
            assert!(
                e.message.contains(&format!("starts at {start} s")),
                "{}",
                e.message
            );
        }
        let trace =
            |t0| ForceProfile::trace(vec![t0, t0 + 1.0], vec![1.0, 0.0], vec![0.0, 0.0]).unwrap();
        assert_eq!(trace(0.0).acts_before(0.1), Ok(()));
        assert_eq!(trace(0.1).acts_before(0.1).unwrap_err().field, "t/0");
    }

    /// [`Samples`] gives [`ForceProfile::at`]'s values to the bit on every
    /// instruction set the processor has: before, at the ends of, inside
    /// and after a half-sine (both signs of direction components, so a
    /// `−0` would show), and along a trace.
    #[test]
    fn sampling_many_times_equals_sampling_each() {
        let times: Vec<f64> = (0..=3001).map(|i| i as f64 * 1e-4 - 0.01).collect();
        let pulses = [
            ForceProfile::half_sine(180.0, 0.07, 0.02, Direction::BACKWARD).unwrap(),
            ForceProfile::half_sine(3.0, 1e-4, 0.05, Direction::new(-0.94, -0.34).unwrap())
                .unwrap(),
            ForceProfile::half_sine(1e4, 0.3, 0.0, Direction::new(0.87, -0.5).unwrap()).unwrap(),
            ForceProfile::trace(
                vec![0.0, 0.1, 0.25],
                vec![0.0, -5.0, 1.0],
                vec![2.0, 0.0, 1.0],
            )
            .unwrap(),
        ];
        for force in &pulses {
            let want: Vec<[u64; 2]> = times
                .iter()
                .map(|&t| {
                    let v = force.at(t);
                    [v.x.to_bits(), v.y.to_bits()]
                })
                .collect();
            assert!(want.iter().any(|v| v[0] != 0));
            for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
                let mut out = Vec::new();
                isa.run(Samples {
                    force,
                    times: &times,
                    out: &mut out,
                });
                let got: Vec<[u64; 2]> = out.iter().map(|v| v.map(f64::to_bits)).collect();
                assert_eq!(got, want, "{isa:?} {force:?}");
            }
        }
    }

    #[test]
    fn a_traces_breakpoints_are_its_ends_and_kinks() {
        let t: Vec<f64> = (0..9).map(f64::from).collect();
        let fx = vec![0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 0.0, 0.0];
        let fy = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let f = ForceProfile::trace(t, fx, fy).unwrap();
        // 1 sits in a flat run of both components and goes; 5 only in
        // one of fx (fy kinks at 5) and stays; 3, where the ramp is
        // straight, stays too: only equal values merge.
        // The ends are zero, so the load only kinks there.
        let kinks: Vec<Breakpoint> = [0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
            .map(Breakpoint::kink)
            .to_vec();
        assert_eq!(f.breakpoints()[..], kinks[..]);
        // A trace that starts or ends off zero jumps there; its interior
        // samples only kink.
        let f = ForceProfile::trace(
            vec![1.0, 2.0, 3.0],
            vec![0.0, 1.0, 0.0],
            vec![2.0, 0.0, 0.0],
        )
        .unwrap();
        let jumps = [
            Breakpoint::jump(1.0),
            Breakpoint::kink(2.0),
            Breakpoint::kink(3.0),
        ];
        assert_eq!(f.breakpoints()[..], jumps);
        let f = ForceProfile::trace(vec![1.0, 2.0], vec![0.0, -1.0], vec![0.0, 0.0]).unwrap();
        assert_eq!(
            f.breakpoints()[..],
            [Breakpoint::kink(1.0), Breakpoint::jump(2.0)]
        );
    }

    /// The cursor only saves the search: forward, backward and scattered
    /// times, repeated ones, sample times themselves and times outside,
    /// all give the value of a plain linear search bit for bit.
    #[test]
    fn a_cursor_changes_no_value() {
        let t: Vec<f64> = (0..50)
            .map(|k| 0.01 * k as f64 + 1e-3 * (k % 3) as f64)
            .collect();
        let fx: Vec<f64> = (0..50).map(|k| ((k * 37) % 11) as f64 - 5.0).collect();
        let fy: Vec<f64> = (0..50).map(|k| ((k * 13) % 7) as f64).collect();
        let f = ForceProfile::trace(t.clone(), fx.clone(), fy.clone()).unwrap();
        let reference = |s: f64| {
            if s < t[0] || s > t[49] {
                return Vector2::zeros();
            }
            if s == t[49] {
                return Vector2::new(fx[49], fy[49]);
            }
            let k = (1..50).find(|&k| t[k] > s).unwrap();
            let w = (s - t[k - 1]) / (t[k] - t[k - 1]);
            Vector2::new(
                fx[k - 1] + w * (fx[k] - fx[k - 1]),
                fy[k - 1] + w * (fy[k] - fy[k - 1]),
            )
        };
        let mut times: Vec<f64> = (0..600).map(|i| -0.01 + 0.0009 * i as f64).collect();
        times.extend(times.clone().iter().rev());
        times.extend((0..300).map(|i| ((i * 7919) % 557) as f64 * 1e-3 - 0.02));
        times.extend(t.iter().chain(t.iter().rev()));
        let cursor = Cell::new(0);
        for &s in &times {
            assert_eq!(f.at_near(s, &cursor), reference(s), "t = {s}");
            assert_eq!(f.at(s), reference(s), "t = {s}");
        }
    }

    #[test]
    fn a_half_sine_kinks_at_its_ends() {
        let f = ForceProfile::half_sine(10.0, 0.02, 0.01, Direction::BACKWARD).unwrap();
        assert_eq!(
            f.breakpoints(),
            Breakpoints::Pulse([Breakpoint::kink(0.01), Breakpoint::kink(0.03)])
        );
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

    /// Forces are held to `MAX_FORCE` (1e300 N overflowed the
    /// integration), the bound itself taken: a half-sine's peak, the peak
    /// an impulse gives, each trace sample.
    #[test]
    fn rejects_forces_beyond_any_blow() {
        let u = Direction::BACKWARD;
        assert!(ForceProfile::half_sine(MAX_FORCE, 0.01, 0.0, u).is_ok());
        let e = ForceProfile::half_sine(1e300, 0.01, 0.0, u).unwrap_err();
        assert_eq!(e.field, "peak");
        assert!(
            e.message.contains("1e300 N is beyond any blow"),
            "{}",
            e.message
        );
        // 10 N·s over 1 ns: a peak of 1.57e10 N.
        let e = ForceProfile::impulse(10.0, 1e-9, 0.0, u).unwrap_err();
        assert_eq!(e.field, "impulse");
        assert!(
            e.message.contains("peak of 1.5707963267948965e10 N"),
            "{}",
            e.message
        );
        let big = vec![0.0, -2e9, 0.0];
        let zero = || vec![0.0; 3];
        assert_eq!(
            ForceProfile::trace(vec![0.0, 1.0, 2.0], big.clone(), zero())
                .unwrap_err()
                .field,
            "fx/1"
        );
        let e = ForceProfile::trace(vec![0.0, 1.0, 2.0], zero(), big).unwrap_err();
        assert_eq!(e.field, "fy/1");
        assert!(
            e.message.starts_with("-2e9 N is beyond any blow"),
            "{}",
            e.message
        );
        assert!(
            ForceProfile::trace(vec![0.0, 1.0], vec![MAX_FORCE, 0.0], vec![0.0, -MAX_FORCE])
                .is_ok()
        );
    }
}
