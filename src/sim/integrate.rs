//! Time integration behind a small trait, so the engine can be swapped.
//!
//! Two engines implement [`Integrator`]; both restart at every force
//! breakpoint (where the load or its derivative jumps, MODEL.md §5), never
//! let a step cross one, and read the state at the sample times from
//! their dense output. The state is a fixed-size 6-vector: no heap
//! allocation per step.
//!
//! - [`super::dop853::Dop853`], the default: Dormand–Prince 8(5,3) with
//!   its 7th-order dense output, written for this state (see there why).
//! - [`Dopri5`]: the adaptive Dormand–Prince 5(4) method (4th-order
//!   continuous extension) of the maintained `differential-equations`
//!   crate, the engine of the first releases, kept as the swap-in and as
//!   a cross-check (`tests/oracle_impacts.rs` runs every scenario on
//!   both). The crate's own DOP853 was not used: its steps are accurate
//!   but its dense output is not — 7.5e-7 error on a unit oscillator at
//!   rtol 1e-10, against 6.5e-9 for its DOPRI5 and 3.2e-10 for ours.

use differential_equations::{
    interpolate::Interpolation,
    methods::ExplicitRungeKutta,
    ode::{ODE, OrdinaryNumericalMethod},
};
use nalgebra::SVector;

/// State `[θ, φ, x, θ̇, φ̇, ẋ]` (rad, m, rad/s, m/s).
pub type State = SVector<f64, 6>;

/// Right-hand side `ẏ = f(t, y)`.
pub trait Rhs {
    /// Derivative of the state at time `t`, s.
    fn rhs(&self, t: f64, y: &State) -> State;
}

/// Tolerances and bounds of an integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance per step.
    pub rtol: f64,
    /// Absolute tolerance per step (rad, m, rad/s, m/s alike).
    pub atol: f64,
    /// Most accepted-or-rejected steps over the whole integration.
    pub max_steps: usize,
}

impl Default for Tolerances {
    /// `rtol = 1e-9`, `atol = 1e-11`: with the default DOP853 every trace
    /// of the MuJoCo/SciPy oracle is within 8.8e-8 of its peak (the target
    /// is 1e-6; rtol 3e-9 gives 3.9e-7, rtol 1e-8 7.7e-7, too close to
    /// it), in 94 steps for a 300 ms laboratory impact. (The crate's
    /// DOPRI5 at these tolerances: 4.9e-7 in 327 steps.)
    fn default() -> Self {
        Tolerances {
            rtol: 1e-9,
            atol: 1e-11,
            max_steps: 200_000,
        }
    }
}

/// Integration statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Steps attempted (accepted and rejected).
    pub steps: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Restarts at breakpoints.
    pub pieces: usize,
}

impl Stats {
    /// Count one more step (accepted or rejected): an error past
    /// `tol.max_steps`, or when `stop()` says so (polled every 64 steps).
    #[inline]
    pub(crate) fn count_step(
        &mut self,
        tol: &Tolerances,
        stop: &dyn Fn() -> Option<&'static str>,
    ) -> Result<(), IntegrateError> {
        self.steps += 1;
        if self.steps > tol.max_steps {
            return Err(IntegrateError::TooManySteps(tol.max_steps));
        }
        if self.steps.is_multiple_of(64)
            && let Some(reason) = stop()
        {
            return Err(IntegrateError::Stopped(reason));
        }
        Ok(())
    }
}

/// Where an integrator hands the state at each sample time.
pub trait Sink {
    /// The state at `times[i]`.
    fn put(&mut self, i: usize, y: &State);

    /// The states at `times[first..first + m]`, column-wise: `cols[c][j]`
    /// is component `c` at sample `first + j`, `m = cols[0].len()` (the
    /// same for every column). An engine whose dense output runs over the
    /// samples of a step at once (vectorised) hands them over so.
    #[inline]
    fn put_columns(&mut self, first: usize, cols: [&[f64]; 6]) {
        for (j, &y0) in cols[0].iter().enumerate() {
            let y = State::new(
                y0, cols[1][j], cols[2][j], cols[3][j], cols[4][j], cols[5][j],
            );
            self.put(first + j, &y);
        }
    }
}

/// A closure `out(i, y)` is a sink.
impl<F: FnMut(usize, &State)> Sink for F {
    #[inline]
    fn put(&mut self, i: usize, y: &State) {
        self(i, y)
    }
}

/// Hand `y` to `out` for every sample from `*next` on whose time is at
/// most `until`; `*next` moves past them.
#[inline]
pub(crate) fn emit_through(
    times: &[f64],
    next: &mut usize,
    until: f64,
    y: &State,
    out: &mut impl Sink,
) {
    while *next < times.len() && times[*next] <= until {
        out.put(*next, y);
        *next += 1;
    }
}

/// Why an integration stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// More than `max_steps` steps were needed.
    #[error("the integration needed more than {0} steps")]
    TooManySteps(usize),
    /// The step size collapsed or the state became non-finite.
    #[error("the integration failed at t = {} s: {reason}", crate::model::shown(*t))]
    Failed {
        /// Time, s.
        t: f64,
        /// Engine message.
        reason: String,
    },
    /// Stopped by the caller (cancelled or out of time).
    #[error("stopped: {0}")]
    Stopped(&'static str),
}

/// One piece of an integration: from `a` to `b` with no breakpoint
/// strictly inside, and the times `[lo, hi]` its right-hand side is
/// evaluated at. The breakpoints are approached from inside the piece, so
/// a load that jumps there (a trace's first and last samples) is seen on
/// this piece's side of the jump, at the piece's ends too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    pub a: f64,
    pub b: f64,
    /// The load is continuous at `a` (only its derivative may jump there),
    /// and `a > 0`: the previous piece's last derivative and step size
    /// are valid here, so an engine may continue with them instead of
    /// starting cold.
    pub warm: bool,
    lo: f64,
    hi: f64,
}

/// A time where the integration restarts: the load or its derivative is
/// discontinuous there (MODEL.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Breakpoint {
    /// Time, s.
    pub t: f64,
    /// Whether the load's value jumps here (not only its derivative).
    pub jump: bool,
}

impl Breakpoint {
    /// A breakpoint where the load's value jumps.
    pub fn jump(t: f64) -> Breakpoint {
        Breakpoint { t, jump: true }
    }

    /// A breakpoint where only the load's derivative jumps (a kink).
    pub fn kink(t: f64) -> Breakpoint {
        Breakpoint { t, jump: false }
    }
}

impl Piece {
    /// `t` moved inside `[lo, hi]`.
    #[inline(always)]
    pub fn inside(&self, t: f64) -> f64 {
        t.max(self.lo).min(self.hi)
    }
}

/// The pieces from 0 to `t_end` cut at the sorted `breaks` that lie
/// strictly inside `(0, t_end)` (others, and repeats, are skipped; a
/// repeat that jumps makes its time a jump). No allocation.
pub(crate) fn pieces(breaks: &[Breakpoint], t_end: f64) -> impl Iterator<Item = Piece> + '_ {
    let (mut a, mut warm) = (0.0, false);
    let mut inner = breaks
        .iter()
        .copied()
        .filter(move |b| b.t > 0.0 && b.t < t_end)
        .peekable();
    std::iter::from_fn(move || {
        if a >= t_end {
            return None;
        }
        let b = loop {
            match inner.next() {
                // (Only out-of-order input gets here: repeats of a time
                // were merged when it was reached.)
                Some(p) if p.t <= a => {}
                Some(p) => {
                    let mut jump = p.jump;
                    while let Some(q) = inner.next_if(|q| q.t == p.t) {
                        jump |= q.jump;
                    }
                    break Breakpoint { t: p.t, jump };
                }
                None => break Breakpoint::jump(t_end),
            }
        };
        let piece = Piece {
            a,
            b: b.t,
            warm,
            lo: if a > 0.0 { a.next_up() } else { a },
            hi: if b.t < t_end { b.t.next_down() } else { b.t },
        };
        (a, warm) = (b.t, !b.jump);
        Some(piece)
    })
}

/// An ODE integrator.
pub trait Integrator {
    /// Integrate `y' = f(t, y)` from `(0, y0)` to `times.last()`,
    /// restarting at each of `breaks` (sorted), and hand `out` the state
    /// at every `times[i]` (sorted, starting at or after 0) in order.
    /// `stop()` is polled every few steps; returning `Some(reason)` ends
    /// the integration.
    fn integrate<F: Rhs>(
        &self,
        f: &F,
        y0: State,
        breaks: &[Breakpoint],
        times: &[f64],
        out: &mut impl Sink,
        stop: &dyn Fn() -> Option<&'static str>,
    ) -> Result<Stats, IntegrateError>;
}

/// DOPRI5 from `differential-equations`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dopri5 {
    /// Tolerances.
    pub tol: Tolerances,
}

/// The engine's state type: a plain array (the engine links its own
/// nalgebra version, so our `SVector` is converted at the boundary).
type Raw = [f64; 6];

/// The right-hand side as the engine sees it: counts evaluations and
/// keeps their times inside the current [`Piece`].
struct Adapter<'a, F: Rhs> {
    f: &'a F,
    evaluations: std::cell::Cell<usize>,
    piece: std::cell::Cell<Piece>,
}

impl<F: Rhs> ODE<f64, Raw> for Adapter<'_, F> {
    fn diff(&self, t: f64, y: &Raw, dydt: &mut Raw) {
        self.evaluations.set(self.evaluations.get() + 1);
        *dydt = self
            .f
            .rhs(self.piece.get().inside(t), &State::from(*y))
            .into();
    }
}

impl Integrator for Dopri5 {
    fn integrate<F: Rhs>(
        &self,
        f: &F,
        y0: State,
        breaks: &[Breakpoint],
        times: &[f64],
        out: &mut impl Sink,
        stop: &dyn Fn() -> Option<&'static str>,
    ) -> Result<Stats, IntegrateError> {
        let Some(&t_end) = times.last() else {
            return Ok(Stats::default());
        };
        let mut stats = Stats::default();
        let mut y = y0;
        let mut next = 0; // next sample index
        emit_through(times, &mut next, 0.0, &y, out);
        let mut pieces = pieces(breaks, t_end).peekable();
        let Some(&first) = pieces.peek() else {
            return Ok(stats);
        };
        let ode = Adapter {
            f,
            evaluations: std::cell::Cell::new(0),
            piece: std::cell::Cell::new(first),
        };
        for piece in pieces {
            let (a, b) = (piece.a, piece.b);
            stats.pieces += 1;
            ode.piece.set(piece);
            // The engine's own step bound (10 000 per piece by default)
            // is lifted: `max_steps` above bounds the whole integration.
            let mut m = ExplicitRungeKutta::dopri5()
                .rtol(self.tol.rtol)
                .atol(self.tol.atol)
                .max_steps(usize::MAX);
            let raw: Raw = y.into();
            m.init(&ode, a, b, &raw).map_err(|e| fail(a, e))?;
            loop {
                let t = m.t();
                let left = b - t;
                if left <= 8.0 * f64::EPSILON * b.abs() {
                    break;
                }
                if m.h() > left {
                    m.set_h(left);
                }
                stats.count_step(&self.tol, stop)?;
                m.step(&ode).map_err(|e| fail(m.t(), e))?;
                let t_now = m.t();
                if !m.y().iter().all(|v| v.is_finite()) {
                    return Err(IntegrateError::Failed {
                        t: t_now,
                        reason: "the state became non-finite".into(),
                    });
                }
                // Emit samples reached by this step (strictly before the
                // piece end when the step stopped short of it).
                while next < times.len() && times[next] <= t_now && times[next] < b {
                    let ts = times[next];
                    let ys: Raw = if ts == t_now {
                        *m.y()
                    } else {
                        m.interpolate(ts).map_err(|e| fail(ts, e))?
                    };
                    out.put(next, &State::from(ys));
                    next += 1;
                }
            }
            y = State::from(*m.y());
            emit_through(times, &mut next, b, &y, out);
        }
        stats.evaluations = ode.evaluations.get();
        Ok(stats)
    }
}

fn fail<E: std::fmt::Debug>(t: f64, e: E) -> IntegrateError {
    let reason = format!("{e:?}");
    let reason = reason.split(" {").next().unwrap_or("error").to_string();
    IntegrateError::Failed { t, reason }
}

#[cfg(test)]
pub(crate) mod tests {
    //! The [`Integrator`] contract, checked on both engines.
    use super::*;
    use crate::sim::dop853::Dop853;

    /// Undamped unit oscillator: closed form `x = cos t`.
    pub(crate) struct Osc;
    impl Rhs for Osc {
        fn rhs(&self, _t: f64, y: &State) -> State {
            let mut d = State::zeros();
            d[0] = y[3];
            d[3] = -y[0];
            d
        }
    }

    /// The oscillator from `x = 1` over 10 s sampled every 10 ms: the
    /// worst sample error, and the statistics. Every sample is emitted
    /// once, in order.
    pub(crate) fn oscillate(engine: &impl Integrator, breaks: &[Breakpoint]) -> (f64, Stats) {
        let mut y0 = State::zeros();
        y0[0] = 1.0;
        let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
        let mut worst: f64 = 0.0;
        let mut seen = 0;
        let stats = engine
            .integrate(
                &Osc,
                y0,
                breaks,
                &times,
                &mut |i: usize, y: &State| {
                    assert_eq!(i, seen);
                    seen += 1;
                    worst = worst.max((y[0] - times[i].cos()).abs());
                },
                &|| None,
            )
            .unwrap();
        assert_eq!(seen, times.len());
        (worst, stats)
    }

    const TIGHT: Tolerances = Tolerances {
        rtol: 1e-10,
        atol: 1e-12,
        max_steps: 200_000,
    };

    /// At rtol 1e-10 with breakpoints: DOPRI5's 4th-order continuous
    /// extension within 2e-8, DOP853's 7th-order one within 1e-9 (the
    /// crate's own DOP853 interpolant gave 7.5e-7 here).
    #[test]
    fn integrates_an_oscillator_to_tolerance_with_dense_output() {
        let breaks = [0.5, 3.3333, 7.0].map(Breakpoint::jump);
        let (worst, stats) = oscillate(&Dopri5 { tol: TIGHT }, &breaks);
        assert!(worst < 2e-8, "DOPRI5 {worst:e}");
        assert_eq!(stats.pieces, 4);
        let (worst, stats) = oscillate(&Dop853 { tol: TIGHT }, &breaks);
        assert!(worst < 1e-9, "DOP853 {worst:e}");
        assert_eq!(stats.pieces, 4);
    }

    /// Restarting warm at a kink (the last derivative and the controller's
    /// step carried over) is as accurate as a cold start and cheaper: two
    /// evaluations fewer per restart, and no steps lost to the initial
    /// step heuristic's guess.
    #[test]
    fn dop853_restarts_warm_at_kinks() {
        let at = (1..100).map(|i| i as f64 * 0.1);
        let jumps: Vec<Breakpoint> = at.clone().map(Breakpoint::jump).collect();
        let kinks: Vec<Breakpoint> = at.map(Breakpoint::kink).collect();
        let (cold_err, cold) = oscillate(&Dop853 { tol: TIGHT }, &jumps);
        let (warm_err, warm) = oscillate(&Dop853 { tol: TIGHT }, &kinks);
        eprintln!("cold {cold:?} {cold_err:e}, warm {warm:?} {warm_err:e}");
        assert_eq!((cold.pieces, warm.pieces), (100, 100));
        assert!(
            warm_err < 1e-9 && cold_err < 1e-9,
            "{warm_err:e} {cold_err:e}"
        );
        assert!(
            warm.evaluations + 2 * 99 <= cold.evaluations,
            "{warm:?} vs {cold:?}"
        );
        // DOPRI5 restarts cold either way.
        let (_, d_cold) = oscillate(&Dopri5 { tol: TIGHT }, &jumps);
        let (_, d_warm) = oscillate(&Dopri5 { tol: TIGHT }, &kinks);
        assert_eq!(d_cold, d_warm);
    }

    fn limits_and_stop(limited: &impl Integrator, free: &impl Integrator) {
        let mut y0 = State::zeros();
        y0[0] = 1.0;
        let times = [0.0, 1000.0];
        let e = limited.integrate(
            &Osc,
            y0,
            &[],
            &times,
            &mut |_: usize, _: &State| {},
            &|| None,
        );
        assert_eq!(e, Err(IntegrateError::TooManySteps(10)));
        let e = free.integrate(
            &Osc,
            y0,
            &[],
            &times,
            &mut |_: usize, _: &State| {},
            &|| Some("cancelled"),
        );
        assert_eq!(e, Err(IntegrateError::Stopped("cancelled")));
    }

    #[test]
    fn step_limit_and_stop_are_honoured() {
        let tol = Tolerances {
            max_steps: 10,
            ..Tolerances::default()
        };
        limits_and_stop(&Dopri5 { tol }, &Dopri5::default());
        limits_and_stop(&Dop853 { tol }, &Dop853::default());
    }

    /// More than the crate engine's default 10 000 steps in one piece:
    /// only our own bound applies.
    #[test]
    fn long_pieces_are_not_cut_by_the_engine() {
        let mut y0 = State::zeros();
        y0[0] = 1.0;
        let times = [0.0, 3000.0];
        let mut last = State::zeros();
        let stats = Dopri5::default()
            .integrate(
                &Osc,
                y0,
                &[],
                &times,
                &mut |_: usize, y: &State| last = *y,
                &|| None,
            )
            .unwrap();
        assert!(stats.steps > 10_000, "{}", stats.steps);
        assert!((last[0] - 3000f64.cos()).abs() < 1e-4, "{}", last[0]);
    }

    /// Worst error of `x' = u(t)`, `u = 1` on the closed `[1, 2]` (a
    /// trace's jumps at its first and last samples), against
    /// `x = clamp(t − 1, 0, 1)`, with breakpoints at the jumps.
    fn step_input_error(engine: &impl Integrator) -> f64 {
        struct Step;
        impl Rhs for Step {
            fn rhs(&self, t: f64, _y: &State) -> State {
                let mut d = State::zeros();
                d[0] = if (1.0..=2.0).contains(&t) { 1.0 } else { 0.0 };
                d
            }
        }
        let times: Vec<f64> = (0..=3000).map(|i| i as f64 * 1e-3).collect();
        let mut worst: f64 = 0.0;
        let stats = engine
            .integrate(
                &Step,
                State::zeros(),
                &[Breakpoint::jump(1.0), Breakpoint::jump(2.0)],
                &times,
                &mut |i: usize, y: &State| {
                    worst = worst.max((y[0] - (times[i] - 1.0).clamp(0.0, 1.0)).abs())
                },
                &|| None,
            )
            .unwrap();
        assert_eq!(stats.pieces, 3);
        worst
    }

    /// Each piece sees its own side of a jump, at its ends too (evaluated
    /// at the breakpoint itself, the end of one piece took the next one's
    /// load: 1.8e-7 and 1.7e-8 errors).
    #[test]
    fn jumps_at_breakpoints_are_seen_from_inside_each_piece() {
        for (name, worst) in [
            ("DOPRI5", step_input_error(&Dopri5::default())),
            ("DOP853", step_input_error(&Dop853::default())),
        ] {
            assert!(worst < 1e-12, "{name}: {worst:e}");
        }
    }

    #[test]
    fn pieces_skip_breakpoints_outside_or_repeated_and_look_inward() {
        let breaks = [
            Breakpoint::kink(-1.0),
            Breakpoint::kink(0.0),
            Breakpoint::kink(0.5),
            Breakpoint::jump(0.5),
            Breakpoint::kink(1.0),
            Breakpoint::kink(2.0),
            Breakpoint::kink(3.0),
        ];
        let ends: Vec<(f64, f64, bool)> =
            pieces(&breaks, 2.0).map(|p| (p.a, p.b, p.warm)).collect();
        // The first piece starts cold; a repeated time that jumps once
        // is a jump.
        assert_eq!(
            ends,
            [(0.0, 0.5, false), (0.5, 1.0, false), (1.0, 2.0, true)]
        );
        let p: Vec<Piece> = pieces(&[Breakpoint::kink(0.5)], 2.0).collect();
        assert_eq!(p[0].inside(0.0), 0.0);
        assert_eq!(p[0].inside(0.5), 0.5f64.next_down());
        assert_eq!(p[1].inside(0.5), 0.5f64.next_up());
        assert_eq!(p[1].inside(2.0), 2.0);
        assert_eq!(p[1].inside(1.2), 1.2);
        assert_eq!(pieces(&[Breakpoint::jump(1.0)], 0.0).count(), 0);
    }

    /// Samples at and before 0 are the initial state, also when nothing
    /// is left to integrate.
    #[test]
    fn samples_at_zero_alone_are_the_initial_state() {
        let mut y0 = State::zeros();
        y0[0] = 1.0;
        for engine in ["DOPRI5", "DOP853"] {
            let mut got = Vec::new();
            let mut out = |i: usize, y: &State| got.push((i, y[0]));
            let stats = match engine {
                "DOPRI5" => {
                    Dopri5::default().integrate(&Osc, y0, &[], &[0.0, 0.0], &mut out, &|| None)
                }
                _ => Dop853::default().integrate(&Osc, y0, &[], &[0.0, 0.0], &mut out, &|| None),
            }
            .unwrap();
            assert_eq!(got, [(0, 1.0), (1, 1.0)], "{engine}");
            assert_eq!(stats.steps, 0, "{engine}");
        }
    }
}
