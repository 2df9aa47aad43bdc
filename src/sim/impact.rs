//! Impact simulation: the equations of motion of MODEL.md §3 with
//! spring-dampers, gravity and the pre-impact preload, under a force at a
//! point fixed on the head (MODEL.md §5).

use std::{
    cell::Cell,
    time::{Duration, Instant},
};

use nalgebra::Vector2;

use super::{
    dop853::Dop853,
    force::{ForceProfile, Samples},
    integrate::{Breakpoint, IntegrateError, Integrator, Rhs, Sink, State, Stats, Tolerances},
    isa::{Isa, Kernel},
    metrics::{Metrics, Stopped, kinematic_metrics_until, never_stopped},
    trig,
};
use crate::model::{
    Anatomy, Configuration, HeadPoint, JointParams, Pose, Torso, dynamics::gravity_force,
};

/// How the posture is held before the load arrives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Preload {
    /// A constant generalized force `−G(q₀)` holds `q₀` in static
    /// equilibrium (the subject holds the head up): the default.
    Gravity,
    /// No preload: gravity acts from `t = 0` against the springs alone.
    None,
}

/// An impact to simulate: a model set-up and the load it runs under,
/// over a span, sampled at a rate.
#[derive(Debug, Clone)]
pub struct ImpactSpec {
    /// Model, joints, posture, preload, point and tolerances.
    pub setup: Setup,
    /// The load.
    pub force: ForceProfile,
    /// Simulated span, s (> 0).
    pub duration: f64,
    /// Output samples per second, Hz: samples at `i / rate`,
    /// `i = 0 … round(duration · rate)`.
    pub sample_rate: f64,
    /// Wall-time budget; exceeding it stops the simulation.
    pub time_limit: Option<Duration>,
}

impl ImpactSpec {
    /// `setup` under `force` for `duration` s sampled at `sample_rate` Hz,
    /// with no wall-time budget.
    pub fn new(setup: Setup, force: ForceProfile, duration: f64, sample_rate: f64) -> Self {
        Self {
            setup,
            force,
            duration,
            sample_rate,
            time_limit: None,
        }
    }
}

/// An impact's model set-up: everything of an [`ImpactSpec`] but its load,
/// span, sampling and wall-time budget. What [`angular_velocity_under`]
/// runs under a load it borrows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// Model (gravity included: `anatomy.g()`, 0 switches it off).
    pub anatomy: Anatomy,
    /// Joint spring-dampers.
    pub joints: JointParams,
    /// Posture at `t = 0` (at rest).
    pub initial: Configuration,
    /// Spring rest angles `(θ_rest, φ_rest)`, rad (default: the initial
    /// angles).
    pub rest: (f64, f64),
    /// Preload.
    pub preload: Preload,
    /// Point of application, head frame.
    pub point: HeadPoint,
    /// Integrator tolerances and step bound.
    pub tolerances: Tolerances,
}

impl Setup {
    /// The set-up of the paper's protocol (§II.B): the subject at rest in
    /// `initial`, the springs resting there, gravity held by the preload,
    /// default tolerances.
    pub fn at_rest(
        anatomy: Anatomy,
        joints: JointParams,
        initial: Configuration,
        point: HeadPoint,
    ) -> Self {
        Self {
            anatomy,
            joints,
            initial,
            rest: (initial.theta, initial.phi),
            preload: Preload::Gravity,
            point,
            tolerances: Tolerances::default(),
        }
    }
}

/// Sampled response of an impact. Every vector has one entry per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactTrace {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// C7 angle `θ`, rad.
    pub theta: Vec<f64>,
    /// OC angle `φ`, rad.
    pub phi: Vec<f64>,
    /// Torso position `x`, m.
    pub torso_x: Vec<f64>,
    /// Head angular velocity `θ̇ + φ̇`, rad/s.
    pub angular_velocity: Vec<f64>,
    /// Head angular acceleration `θ̈ + φ̈`, rad/s².
    pub angular_acceleration: Vec<f64>,
    /// Head-CoM kinematic acceleration in the world frame (gravity not
    /// included), m/s².
    pub linear_acceleration: Vec<[f64; 2]>,
    /// Applied force, world frame, N.
    pub force: Vec<[f64; 2]>,
    /// Integrator statistics.
    pub stats: Stats,
}

/// Why a simulation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The integrator gave up (steps, step size, non-finite state).
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// The mass matrix is not positive definite somewhere along the path.
    #[error(
        "the mass matrix is not positive definite: the model's masses, lengths or inertias are degenerate or large enough to overflow"
    )]
    Singular,
}

/// The impact's right-hand side, with every constant product of the
/// equations of motion (MODEL.md §3) folded once per simulation, so an
/// evaluation is two `sin_cos` calls and a few dozen flops (the 2-DOF
/// fixed-torso case solves its 2×2 system directly).
struct System<'a> {
    force: &'a ForceProfile,
    /// `H_zz + N_zz + m_H (h² + L²) + m_N L²/4` (`M11 = a + 2 b cos φ`).
    a: f64,
    /// `m_H h L`.
    b: f64,
    /// `H_zz + m_H h²` (`M22`, and `M12 = c + b cos φ`).
    c: f64,
    /// `(m_H + m_N/2) L`.
    e: f64,
    /// `m_H h`.
    fh: f64,
    /// `m_H + m_B + m_N` (sliding torso).
    mt: f64,
    g: f64,
    l: f64,
    h: f64,
    point: HeadPoint,
    joints: JointParams,
    rest: (f64, f64),
    /// Preload generalized force at C7 and OC (`G3 = 0`).
    preload: [f64; 2],
    slide: bool,
}

/// The trigonometry of a state's posture (its torso position too), by
/// [`trig::sin_cos_any_pair`].
#[inline(always)]
fn pose_of(y: &State) -> Pose {
    let ((st, ct), (sp, cp)) = trig::sin_cos_any_pair(y[0], y[1]);
    Pose {
        x: y[2],
        ..Pose::from_trig(st, ct, sp, cp)
    }
}

impl<'a> System<'a> {
    /// The system of `setup` under `force`.
    fn new(setup: &Setup, force: &'a ForceProfile) -> System<'a> {
        let an = &setup.anatomy;
        let (m_h, m_n, l, h) = (an.m_h(), an.m_n(), an.l(), an.h());
        let preload = match setup.preload {
            Preload::Gravity => {
                let g = gravity_force(an, &Pose::new(&setup.initial));
                [-g[0], -g[1]]
            }
            Preload::None => [0.0, 0.0],
        };
        System {
            force,
            a: an.h_zz() + an.n_zz() + m_h * (h * h + l * l) + 0.25 * m_n * l * l,
            b: m_h * h * l,
            c: an.h_zz() + m_h * h * h,
            e: (m_h + 0.5 * m_n) * l,
            fh: m_h * h,
            mt: m_h + an.m_b() + m_n,
            g: an.g(),
            l,
            h,
            point: setup.point,
            joints: setup.joints,
            rest: setup.rest,
            preload,
            slide: an.torso() == Torso::Sliding,
        }
    }

    /// Generalized accelerations `q̈ = M⁻¹ (Q − C)` at time `t` and state
    /// `y` whose trigonometry is `tr`; NaN where `M` is not positive
    /// definite. `cursor`: see [`ForceProfile::at_near`].
    #[inline(always)]
    fn qdd<const SLIDE: bool>(
        &self,
        t: f64,
        y: &State,
        tr: &Pose,
        cursor: &Cell<usize>,
    ) -> [f64; 3] {
        self.qdd_under::<SLIDE>(y, tr, self.force.at_near(t, cursor))
    }

    /// [`Self::qdd`] under a given load `f`, N (world frame).
    #[inline(always)]
    ///
    /// `SLIDE`: whether the torso slides (`self.slide`, as a constant: a
    /// run-time flag left both cases' arithmetic in the compiled
    /// right-hand side, selected after the fact).
    fn qdd_under<const SLIDE: bool>(&self, y: &State, tr: &Pose, f: Vector2<f64>) -> [f64; 3] {
        let j = &self.joints;
        let (td, pd) = (y[3], y[4]);
        let psid = td + pd;
        // Generalized force of the load, `J_vᵀ F` (offset `d` of the point
        // from OC, `r` from C7).
        // The sums are ordered by when their terms become available, the
        // state-only ones first and the load's (deepest in the posture's
        // trigonometry) last, so a stage waits on as few operations as
        // possible after its `sin_cos`.
        let spring1 = self.preload[0] - j.k_c7 * (y[0] - self.rest.0) - j.b_c7 * td;
        let spring2 = self.preload[1] - j.k_oc * (y[1] - self.rest.1) - j.b_oc * pd;
        let p = &self.point;
        let hy = self.h + p.y;
        let dx = tr.c_psi * p.x - tr.s_psi * hy;
        let dy = tr.s_psi * p.x + tr.c_psi * hy;
        let rx = dx - self.l * tr.s_theta;
        let ry = dy + self.l * tr.c_theta;
        let gh = self.g * self.fh * tr.s_psi;
        let k = self.b * tr.s_phi;
        let r1 = spring1 + (self.g * self.e * tr.s_theta + gh) - k * (td * td - psid * psid)
            + (rx * f.y - ry * f.x);
        let r2 = spring2 + gh - k * td * td + (dx * f.y - dy * f.x);
        let m11 = self.a + 2.0 * self.b * tr.c_phi;
        let m12 = self.c + self.b * tr.c_phi;
        let m22 = self.c;
        if SLIDE {
            let m13 = -(self.e * tr.c_theta + self.fh * tr.c_psi);
            let m23 = -self.fh * tr.c_psi;
            let r3 = f.x - (self.e * tr.s_theta * td * td + self.fh * tr.s_psi * psid * psid);
            // Cramer's rule with the symmetric adjugate: one division, and
            // the cofactors computed side by side (a factorisation chains
            // three divisions, and this is the latency every stage waits on).
            let m33 = self.mt;
            let c11 = m22 * m33 - m23 * m23;
            let c12 = m13 * m23 - m12 * m33;
            let c13 = m12 * m23 - m13 * m22;
            let c22 = m11 * m33 - m13 * m13;
            let c23 = m12 * m13 - m11 * m23;
            let c33 = m11 * m22 - m12 * m12;
            let det = m11 * c11 + m12 * c12 + m13 * c13;
            // Positive definite (Sylvester): leading minors m11, c33, det,
            // and det finite (`1/det > 0`). Non-short-circuit `&` and a
            // select after an unconditional division: `&&` and
            // `is_finite` compiled to integer tests of the bits and a
            // branch around the division, in the integration's chain.
            let inv = 1.0 / det;
            let pd = (m11 > 0.0) & (c33 > 0.0) & (det > 0.0) & (inv > 0.0);
            let inv = if pd { inv } else { f64::NAN };
            [
                (c11 * r1 + c12 * r2 + c13 * r3) * inv,
                (c12 * r1 + c22 * r2 + c23 * r3) * inv,
                (c13 * r1 + c23 * r2 + c33 * r3) * inv,
            ]
        } else {
            let det = m11 * m22 - m12 * m12;
            // (As above.)
            let inv = 1.0 / det;
            let pd = (m11 > 0.0) & (det > 0.0) & (inv > 0.0);
            let inv = if pd { inv } else { f64::NAN };
            [
                (m22 * r1 - m12 * r2) * inv,
                (m11 * r2 - m12 * r1) * inv,
                0.0,
            ]
        }
    }

    /// Kinematic acceleration of the head CoM from `q, q̇, q̈`, m/s²:
    /// `r̈ = J q̈ + J̇ q̇` in closed form; `pose` is the trigonometry of
    /// `y`'s posture.
    #[inline(always)]
    fn com_acceleration<const SLIDE: bool>(
        &self,
        y: &State,
        pose: &Pose,
        qdd: &[f64; 3],
    ) -> [f64; 2] {
        let (l, h) = (self.l, self.h);
        let (st, ct, sp, cp) = (pose.s_theta, pose.c_theta, pose.s_psi, pose.c_psi);
        let (td, pd) = (y[3], y[3] + y[4]);
        let (tdd, pdd) = (qdd[0], qdd[0] + qdd[1]);
        let xdd = if SLIDE { qdd[2] } else { 0.0 };
        [
            xdd - l * ct * tdd + l * st * td * td - h * cp * pdd + h * sp * pd * pd,
            -l * st * tdd - l * ct * td * td - h * sp * pdd - h * cp * pd * pd,
        ]
    }

    /// The output columns at every sample from the recorded states and the
    /// load (see [`Columns`]). `sin_cos` is the trigonometry to use; with
    /// [`trig::sin_cos`] the loop has no call and no branch, so it
    /// vectorises. Returns whether `M` was singular at some sample.
    #[inline(always)]
    fn outputs<const SLIDE: bool>(&self, sin_cos: impl Fn(f64) -> (f64, f64), c: Columns) -> bool {
        let n = c.theta.len();
        let (theta, phi, x, force) = (c.theta, &c.phi[..n], &c.x[..n], &c.force[..n]);
        let (omega, alpha, lin) = (&mut c.omega[..n], &mut c.alpha[..n], &mut c.lin[..n]);
        let mut singular = false;
        for i in 0..n {
            // (`ẋ` is not recorded: no output depends on it.)
            let y = State::new(theta[i], phi[i], x[i], omega[i], alpha[i], 0.0);
            let (st, ct) = sin_cos(y[0]);
            let (sp, cp) = sin_cos(y[1]);
            let pose = Pose {
                x: y[2],
                ..Pose::from_trig(st, ct, sp, cp)
            };
            let qdd = self.qdd_under::<SLIDE>(&y, &pose, Vector2::new(force[i][0], force[i][1]));
            singular |= !(qdd[0] + qdd[1] + qdd[2]).is_finite();
            omega[i] = y[3] + y[4];
            alpha[i] = qdd[0] + qdd[1];
            lin[i] = self.com_acceleration::<SLIDE>(&y, &pose, &qdd);
        }
        singular
    }

    /// [`Self::qdd`] with the torso mode looked up (for tests).
    #[cfg(test)]
    fn qdd_dyn(&self, t: f64, y: &State, tr: &Pose, cursor: &Cell<usize>) -> [f64; 3] {
        if self.slide {
            self.qdd::<true>(t, y, tr, cursor)
        } else {
            self.qdd::<false>(t, y, tr, cursor)
        }
    }
}

/// The trace's columns for [`System::outputs`]: `θ`, `φ`, `x` and the load
/// as recorded; `θ̇` in `omega` and `φ̇` parked in `alpha`, replaced by
/// `θ̇ + φ̇` and `θ̈ + φ̈`; the CoM acceleration is written to `lin`.
struct Columns<'c> {
    theta: &'c [f64],
    phi: &'c [f64],
    x: &'c [f64],
    force: &'c [[f64; 2]],
    omega: &'c mut [f64],
    alpha: &'c mut [f64],
    lin: &'c mut [[f64; 2]],
}

/// The system as the integrator sees it, with the trace segment its load
/// was last read from. The cursor lives here, not in [`System`]: with a
/// `Cell` in `System` the output pass's stores might alias `&System`, its
/// constants were reloaded at every sample and the pass was no longer
/// vectorised (10 kHz lab impact 325 → 495 µs, best of alternating runs).
struct Loaded<'s, 'a, const SLIDE: bool> {
    sys: &'s System<'a>,
    cursor: Cell<usize>,
}

/// Where the integration records the states, in sample order: the
/// trace's own columns, `φ̇` parked in `angular_acceleration` until the
/// output pass (see [`Columns`]). `ẋ` is not kept: no output depends on
/// it (keeping it was ≈ 1 % of a 10 kHz impact's instructions).
struct Record<'c> {
    theta: &'c mut Vec<f64>,
    phi: &'c mut Vec<f64>,
    x: &'c mut Vec<f64>,
    theta_d: &'c mut Vec<f64>,
    phi_d: &'c mut Vec<f64>,
}

impl Sink for Record<'_> {
    #[inline]
    fn put(&mut self, i: usize, y: &State) {
        debug_assert_eq!(i, self.theta.len());
        self.theta.push(y[0]);
        self.phi.push(y[1]);
        self.x.push(y[2]);
        self.theta_d.push(y[3]);
        self.phi_d.push(y[4]);
    }

    #[inline]
    fn put_columns(&mut self, first: usize, cols: [&[f64]; 6]) {
        debug_assert_eq!(first, self.theta.len());
        self.theta.extend_from_slice(cols[0]);
        self.phi.extend_from_slice(cols[1]);
        self.x.extend_from_slice(cols[2]);
        self.theta_d.extend_from_slice(cols[3]);
        self.phi_d.extend_from_slice(cols[4]);
    }
}

/// A sink that hands on only the head angular velocity `θ̇ + φ̇` of each
/// sample, computed as the output pass computes it (the same bits).
struct Omega<F>(F);

impl<F: FnMut(usize, f64)> Sink for Omega<F> {
    #[inline]
    fn put(&mut self, i: usize, y: &State) {
        (self.0)(i, y[3] + y[4]);
    }

    #[inline]
    fn put_columns(&mut self, first: usize, cols: [&[f64]; 6]) {
        for (j, (td, pd)) in cols[3].iter().zip(cols[4]).enumerate() {
            (self.0)(first + j, td + pd);
        }
    }
}

impl<const SLIDE: bool> Rhs for Loaded<'_, '_, SLIDE> {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &State) -> State {
        let a = self.sys.qdd::<SLIDE>(t, y, &pose_of(y), &self.cursor);
        State::new(y[3], y[4], y[5], a[0], a[1], a[2])
    }
}

/// One integration, its arguments bundled, to compile for an instruction
/// set ([`Isa::run`]).
struct Job<'j, E, F, S> {
    engine: &'j E,
    f: &'j F,
    y0: State,
    breaks: &'j [Breakpoint],
    times: &'j [f64],
    out: &'j mut S,
    stop: &'j dyn Fn() -> Option<&'static str>,
}

impl<E: Integrator, F: Rhs, S: Sink> Kernel for Job<'_, E, F, S> {
    type Output = Result<Stats, IntegrateError>;

    /// `engine.integrate(…)` (the engine and the right-hand side are
    /// inlined into it).
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.engine.integrate(
            self.f,
            self.y0,
            self.breaks,
            self.times,
            self.out,
            self.stop,
        )
    }
}

/// The integration on `isa`, with the right-hand side of `sys`'s torso
/// mode as a compile-time constant (see [`System::qdd_under`]).
#[allow(clippy::too_many_arguments)]
fn integrate_on<E: Integrator, S: Sink>(
    isa: Isa,
    engine: &E,
    sys: &System,
    y0: State,
    breaks: &[Breakpoint],
    times: &[f64],
    out: &mut S,
    stop: &dyn Fn() -> Option<&'static str>,
) -> Result<Stats, IntegrateError> {
    // The same job but for the right-hand side's type.
    macro_rules! run {
        ($slide:literal) => {
            isa.run(Job {
                engine,
                f: &Loaded::<$slide> {
                    sys,
                    cursor: Cell::new(0),
                },
                y0,
                breaks,
                times,
                out,
                stop,
            })
        };
    }
    if sys.slide { run!(true) } else { run!(false) }
}

/// The integration of `setup` under its system `sys` (built from it and
/// a load), at `times` into `out`, on the best instruction set: from rest
/// at `setup.initial`, restarting at the load's breakpoints.
fn integrate_setup<E: Integrator, S: Sink>(
    engine: &E,
    setup: &Setup,
    sys: &System,
    times: &[f64],
    out: &mut S,
    stop: &dyn Fn() -> Option<&'static str>,
) -> Result<Stats, IntegrateError> {
    let q0 = setup.initial;
    let y0 = State::new(q0.theta, q0.phi, 0.0, 0.0, 0.0, 0.0);
    let breaks = sys.force.breakpoints();
    integrate_on(Isa::best(), engine, sys, y0, &breaks, times, out, stop)
}

/// The error for an integration that did not hand over every sample
/// (the integrators do: a guard, not a path).
fn unrecorded(times: &[f64]) -> SimError {
    SimError::Integrate(IntegrateError::Failed {
        t: times.last().copied().unwrap_or(0.0),
        reason: "not every sample was recorded".into(),
    })
}

/// The output pass ([`System::outputs`]) over a trace's columns, with the
/// branch-free trigonometry where every angle is within its range: the
/// polynomials alone within ±45°, with the reduction within ±10⁶ rad,
/// libm's otherwise (the same values either way but libm's). Returns
/// whether `M` was singular at some sample.
struct OutputPass<'s, 'a, 'c> {
    sys: &'s System<'a>,
    c: Columns<'c>,
}

impl Kernel for OutputPass<'_, '_, '_> {
    type Output = bool;

    #[inline(always)]
    fn run(self) -> bool {
        if self.sys.slide {
            self.run_as::<true>()
        } else {
            self.run_as::<false>()
        }
    }
}

impl OutputPass<'_, '_, '_> {
    /// [`Kernel::run`] for a torso that slides or not.
    #[inline(always)]
    fn run_as<const SLIDE: bool>(self) -> bool {
        let c = self.c;
        // (A fold with `&`, not `all`, so it vectorises.)
        let within = |v: &[f64], r: f64| v.iter().fold(true, |ok, x| ok & (x.abs() <= r));
        let all_within = |r: f64| within(c.theta, r) && within(c.phi, r);
        if all_within(std::f64::consts::FRAC_PI_4) {
            // Every angle within ±45° (as in most impacts): no reduction,
            // the same values (10 kHz laboratory impact 97.5–99.4 against
            // 102–105 µs, paired runs).
            self.sys.outputs::<SLIDE>(trig::sin_cos_small, c)
        } else if all_within(trig::LIMIT) {
            self.sys.outputs::<SLIDE>(trig::sin_cos, c)
        } else {
            // (A posture wound round more than 10⁵ turns.)
            self.sys.outputs::<SLIDE>(f64::sin_cos, c)
        }
    }
}

/// Number of samples of a simulation: `round(duration · rate) + 1`.
pub fn sample_count(duration: f64, rate: f64) -> f64 {
    (duration * rate).round() + 1.0
}

/// The reason a simulation stopped because its `cancel` held
/// ([`IntegrateError::Stopped`]; the other is the wall-time limit).
pub const CANCELLED: &str = "cancelled";

/// Run an impact simulation, sampled at `i / sample_rate`,
/// `i = 0 … round(duration · sample_rate)`.
pub fn simulate(spec: &ImpactSpec, cancel: &dyn Fn() -> bool) -> Result<ImpactTrace, SimError> {
    simulate_at(spec, sample_times(spec), cancel)
}

/// The sample times of `spec`: `i / sample_rate`, `i = 0 …
/// round(duration · sample_rate)`, s.
pub fn sample_times(spec: &ImpactSpec) -> Vec<f64> {
    let n = sample_count(spec.duration, spec.sample_rate) as usize;
    (0..n).map(|i| i as f64 / spec.sample_rate).collect()
}

/// Run an impact simulation sampled at given times (s, non-decreasing,
/// ≥ 0; e.g. a measured trace's); `duration` and `sample_rate` are not
/// used.
pub fn simulate_at(
    spec: &ImpactSpec,
    times: Vec<f64>,
    cancel: &dyn Fn() -> bool,
) -> Result<ImpactTrace, SimError> {
    let engine = Dop853 {
        tol: spec.setup.tolerances,
    };
    simulate_with(&engine, spec, times, cancel)
}

/// [`simulate_at`] on a given integrator (its own tolerances apply, not
/// `spec.setup.tolerances`).
pub fn simulate_with(
    engine: &impl Integrator,
    spec: &ImpactSpec,
    times: Vec<f64>,
    cancel: &dyn Fn() -> bool,
) -> Result<ImpactTrace, SimError> {
    let setup = &spec.setup;
    let sys = System::new(setup, &spec.force);
    let n = times.len();
    let mut tr = ImpactTrace {
        t: Vec::new(),
        // Filled in sample order by the integration (not zeroed first:
        // that was 240 KB of stores per 10 kHz simulation); the force and
        // the CoM acceleration after it.
        theta: Vec::with_capacity(n),
        phi: Vec::with_capacity(n),
        torso_x: Vec::with_capacity(n),
        angular_velocity: Vec::with_capacity(n),
        angular_acceleration: Vec::with_capacity(n),
        linear_acceleration: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        stats: Stats::default(),
    };
    let started = Instant::now();
    let limit = spec.time_limit;
    let stop = || {
        if cancel() {
            Some(CANCELLED)
        } else if limit.is_some_and(|l| started.elapsed() > l) {
            Some("over the wall-time limit")
        } else {
            None
        }
    };
    // The integration only records the state at each sample; the
    // accelerations are computed afterwards in one pass whose iterations
    // are independent, so the processor overlaps them (computed inside the
    // output callback instead, the 10 kHz lab impact took 293 µs against
    // 272 µs, best of 5 × 4000), and, with the branch-free `sin_cos`, the
    // compiler vectorises it. The velocities wait in the trace's own
    // columns (`φ̇` in `angular_acceleration`): a state buffer of its own
    // (144 KB at 10 kHz) made the 10 kHz impact slower still, through page
    // faults.
    let mut record = Record {
        theta: &mut tr.theta,
        phi: &mut tr.phi,
        x: &mut tr.torso_x,
        theta_d: &mut tr.angular_velocity,
        phi_d: &mut tr.angular_acceleration,
    };
    let stats = integrate_setup(engine, setup, &sys, &times, &mut record, &stop)?;
    if tr.theta.len() != n {
        return Err(unrecorded(&times));
    }
    let isa = Isa::best();
    tr.linear_acceleration.resize(n, [0.0; 2]);
    isa.run(Samples {
        force: &spec.force,
        times: &times,
        out: &mut tr.force,
    });
    let singular = isa.run(OutputPass {
        sys: &sys,
        c: Columns {
            theta: &tr.theta,
            phi: &tr.phi,
            x: &tr.torso_x,
            force: &tr.force,
            omega: &mut tr.angular_velocity,
            alpha: &mut tr.angular_acceleration,
            lin: &mut tr.linear_acceleration,
        },
    });
    if singular {
        return Err(SimError::Singular);
    }
    tr.stats = stats;
    tr.t = times;
    Ok(tr)
}

/// What fitting needs of a simulation: the head angular velocity
/// `θ̇ + φ̇` at `times` (s, non-decreasing, ≥ 0), handed to `each(i, ω)`
/// once per sample in sample order, for the model `setup` under `force`.
/// It is [`simulate_at`]'s integration alone: no output pass, no trace
/// and no copy of the load, so it allocates nothing but a trace load's
/// breakpoints (a half-sine's are held in place); the values are those
/// of `simulate_at`'s `angular_velocity` for the [`ImpactSpec`] of this
/// set-up and load, to the bit (tested). `M` is checked at every point
/// the integration evaluates, not again at the samples between them as
/// `simulate_at` does.
pub fn angular_velocity_under(
    setup: &Setup,
    force: &ForceProfile,
    times: &[f64],
    mut each: impl FnMut(usize, f64),
) -> Result<Stats, SimError> {
    let engine = Dop853 {
        tol: setup.tolerances,
    };
    let sys = System::new(setup, force);
    let mut handed = 0;
    let mut out = Omega(|i, w| {
        handed += 1;
        each(i, w)
    });
    let stats = integrate_setup(&engine, setup, &sys, times, &mut out, &|| None)?;
    if handed != times.len() {
        return Err(unrecorded(times));
    }
    Ok(stats)
}

impl ImpactTrace {
    /// Injury metrics of the trace (MODEL.md §7). Separate from
    /// [`simulate`] because exact HIC over every sample pair can cost more
    /// than the integration at high sample rates.
    pub fn metrics(&self) -> Metrics {
        never_stopped(self.metrics_until(&|| false))
    }

    /// [`ImpactTrace::metrics`], ending early with [`Stopped`] once
    /// `stop()` holds (HIC's search polls it,
    /// [`hics_until`](super::metrics::hics_until)).
    pub fn metrics_until(&self, stop: &dyn Fn() -> bool) -> Result<Metrics, Stopped> {
        let lin: Vec<f64> = self
            .linear_acceleration
            .iter()
            .map(|a| a[0].hypot(a[1]))
            .collect();
        kinematic_metrics_until(
            &self.t,
            Some(&self.angular_velocity),
            Some(&self.angular_acceleration),
            Some(&lin),
            stop,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{
        Direction, Subject,
        dynamics::{Ldl3, coriolis, mass_matrix},
    };
    use nalgebra::Vector3;

    /// The folded right-hand side equals the model's own terms
    /// (`M`, `C`, `G`, `J_vᵀ F`, springs, preload) solved by the LDLᵀ
    /// factorisation, for both torso modes, at scattered states.
    #[test]
    fn folded_rhs_equals_the_model_terms() {
        let mut worst: f64 = 0.0;
        for anatomy in [Anatomy::human(), Anatomy::woodpecker()] {
            let setup = Setup {
                anatomy,
                joints: Subject::get(3).unwrap().tensed,
                initial: Configuration {
                    theta: 0.2,
                    phi: -0.3,
                    x: 0.0,
                },
                rest: (0.05, -0.1),
                preload: Preload::Gravity,
                point: HeadPoint { x: 0.07, y: -0.04 },
                tolerances: Tolerances::default(),
            };
            let force =
                ForceProfile::half_sine(300.0, 0.02, 0.001, Direction::new(-0.8, 0.3).unwrap())
                    .unwrap();
            let sys = System::new(&setup, &force);
            let an = &setup.anatomy;
            let slide = an.torso() == Torso::Sliding;
            let g0 = gravity_force(an, &Pose::new(&setup.initial));
            for i in 0..200 {
                let u = |k: u32| ((i * 7 + k as usize * 13) as f64 * 0.618_034).fract() - 0.5;
                let y = State::new(
                    2.0 * u(1),
                    2.0 * u(2),
                    if slide { 0.1 * u(3) } else { 0.0 },
                    40.0 * u(4),
                    40.0 * u(5),
                    if slide { 3.0 * u(6) } else { 0.0 },
                );
                let t = 0.001 + 0.02 * (u(7) + 0.5);
                let pose = pose_of(&y);
                let qd = Vector3::new(y[3], y[4], y[5]);
                let j = &setup.joints;
                let tau = Vector3::new(
                    -j.k_c7 * (y[0] - setup.rest.0) - j.b_c7 * y[3],
                    -j.k_oc * (y[1] - setup.rest.1) - j.b_oc * y[4],
                    0.0,
                );
                let q = pose.point_jacobian(an, &setup.point).transpose() * force.at(t)
                    + tau
                    + gravity_force(an, &pose)
                    - g0
                    - coriolis(an, &pose, &qd);
                let want = Ldl3::new(&mass_matrix(an, &pose)).unwrap().solve(&q);
                let got = sys.qdd_dyn(t, &y, &pose, &Cell::new(0));
                for k in 0..3 {
                    let scale = want.abs().max().max(1.0);
                    worst = worst.max((got[k] - want[k]).abs() / scale);
                }
            }
        }
        assert!(worst < 1e-13, "{worst}");
    }

    /// The integration compiled for each instruction set the processor
    /// has ([`Isa::run`] of a [`Job`]) records the states of the plain build to the
    /// bit, for both torso modes and a trace load (a level the processor
    /// lacks is skipped and said so).
    #[test]
    fn every_instruction_set_integrates_to_the_plain_builds_bits() {
        let t: Vec<f64> = (0..=200).map(|i| i as f64 * 5e-4).collect();
        let fx: Vec<f64> = t
            .iter()
            .map(|s| -150.0 * (30.0 * s).sin().max(0.0))
            .collect();
        let fy: Vec<f64> = fx.iter().map(|v| 0.2 * v).collect();
        let trace = ForceProfile::trace(t, fx, fy).unwrap();
        let half = ForceProfile::half_sine(180.0, 0.07, 0.01, Direction::BACKWARD).unwrap();
        for (anatomy, force) in [
            (Anatomy::human(), half.clone()),
            (Anatomy::human(), trace),
            (Anatomy::woodpecker(), half),
        ] {
            let setup = Setup::at_rest(
                anatomy,
                Subject::get(2).unwrap().tensed,
                Configuration::default(),
                HeadPoint { x: 0.05, y: -0.02 },
            );
            let spec = ImpactSpec::new(setup, force, 0.2, 10_000.0);
            let sys = System::new(&spec.setup, &spec.force);
            let times = sample_times(&spec);
            let breaks = spec.force.breakpoints();
            let engine = Dop853::default();
            let run = |isa: Isa| {
                let mut c: [Vec<f64>; 5] = Default::default();
                let [theta, phi, x, theta_d, phi_d] = &mut c;
                let mut record = Record {
                    theta,
                    phi,
                    x,
                    theta_d,
                    phi_d,
                };
                let stats = integrate_on(
                    isa,
                    &engine,
                    &sys,
                    State::zeros(),
                    &breaks,
                    &times,
                    &mut record,
                    &|| None,
                )
                .unwrap();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
                let all: Vec<Vec<u64>> = c.iter().map(|v| bits(v)).collect();
                (stats, all)
            };
            let plain = run(Isa::Plain);
            assert_eq!(plain.1[0].len(), times.len());
            assert!(plain.0.steps > 10);
            for isa in Isa::ALL {
                if isa.available() {
                    assert_eq!(run(isa), plain, "{isa:?}");
                } else {
                    eprintln!("{isa:?}: not on this processor, not tested");
                }
            }
        }
    }

    /// Columns of scattered states for the output pass; `wound` puts one
    /// angle beyond the branch-free `sin_cos`'s range.
    fn columns(n: usize, wound: bool) -> [Vec<f64>; 8] {
        let u = |i: usize, k: usize| ((i * 7 + k * 13) as f64 * 0.618_034).fract() - 0.5;
        let mut c: [Vec<f64>; 8] = Default::default();
        for i in 0..n {
            for (k, (col, scale)) in c
                .iter_mut()
                .zip([2.0, 2.0, 0.1, 40.0, 40.0, 3.0, 300.0, 300.0])
                .enumerate()
            {
                col.push(scale * u(i, k));
            }
        }
        if wound {
            c[1][n / 2] = 2.0 * trig::LIMIT;
        }
        c
    }

    /// An output pass to run.
    #[derive(Clone, Copy)]
    enum Pass {
        /// [`OutputPass`] on a level.
        On(Isa),
        /// The scalar code with the branch-free `sin_cos`.
        BranchFree,
        /// The scalar code with libm's `sin_cos`.
        Libm,
    }

    /// Runs one output pass over `columns`: `(ω, α, a_CoM, singular)`.
    fn run(
        sys: &System,
        c: &[Vec<f64>; 8],
        pass: Pass,
    ) -> (Vec<f64>, Vec<f64>, Vec<[f64; 2]>, bool) {
        let force: Vec<[f64; 2]> = c[6].iter().zip(&c[7]).map(|(a, b)| [*a, *b]).collect();
        let mut omega = c[3].clone();
        let mut alpha = c[4].clone();
        let mut lin: Vec<[f64; 2]> = c[5].iter().map(|v| [*v, 0.0]).collect();
        let cols = Columns {
            theta: &c[0],
            phi: &c[1],
            x: &c[2],
            force: &force,
            omega: &mut omega,
            alpha: &mut alpha,
            lin: &mut lin,
        };
        let singular = match pass {
            Pass::On(isa) => isa.run(OutputPass { sys, c: cols }),
            Pass::BranchFree if sys.slide => sys.outputs::<true>(trig::sin_cos, cols),
            Pass::BranchFree => sys.outputs::<false>(trig::sin_cos, cols),
            Pass::Libm if sys.slide => sys.outputs::<true>(f64::sin_cos, cols),
            Pass::Libm => sys.outputs::<false>(f64::sin_cos, cols),
        };
        (omega, alpha, lin, singular)
    }

    /// The vectorised output pass gives the scalar code's results bit for
    /// bit (for each instruction set the processor has), and libm's to
    /// rounding; beyond the branch-free range it is libm's exactly.
    #[test]
    fn the_vector_output_pass_equals_the_scalar_one() {
        for anatomy in [Anatomy::human(), Anatomy::woodpecker()] {
            let spec = ImpactSpec {
                setup: Setup {
                    anatomy,
                    joints: Subject::get(3).unwrap().tensed,
                    initial: Configuration::default(),
                    rest: (0.05, -0.1),
                    preload: Preload::Gravity,
                    point: HeadPoint { x: 0.07, y: -0.04 },
                    tolerances: Tolerances::default(),
                },
                force: ForceProfile::half_sine(300.0, 0.02, 0.0, Direction::BACKWARD).unwrap(),
                duration: 0.1,
                sample_rate: 1000.0,
                time_limit: None,
            };
            let sys = System::new(&spec.setup, &spec.force);
            // An odd length: the vector loop's remainder runs too.
            let c = columns(1001, false);
            let fast = run(&sys, &c, Pass::On(Isa::best()));
            assert!(!fast.3);
            let scalar = run(&sys, &c, Pass::BranchFree);
            for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
                assert_eq!(run(&sys, &c, Pass::On(isa)), scalar, "{isa:?}");
            }
            let libm = run(&sys, &c, Pass::Libm);
            // Within 1e-12 of each column's largest magnitude (a sum like
            // `θ̈ + φ̈` can cancel, so not of each value).
            let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |m, x| m.max(x.abs()));
            let alpha_max = max(&mut libm.1.iter().copied());
            let lin_max = max(&mut libm.2.iter().flatten().copied());
            for i in 0..c[0].len() {
                assert_eq!(fast.0[i], libm.0[i]);
                assert!((fast.1[i] - libm.1[i]).abs() <= 1e-12 * alpha_max, "α {i}");
                for k in 0..2 {
                    assert!(
                        (fast.2[i][k] - libm.2[i][k]).abs() <= 1e-12 * lin_max,
                        "a {i}"
                    );
                }
            }
            // Every angle within ±45°: the pass without the reduction.
            let mut c = columns(1001, false);
            for col in &mut c[..2] {
                for v in col.iter_mut() {
                    *v *= 0.78;
                }
            }
            assert!(
                c[0].iter()
                    .chain(&c[1])
                    .all(|v| v.abs() <= std::f64::consts::FRAC_PI_4)
            );
            assert!(c[0].iter().any(|v| v.abs() > 0.7));
            let scalar = run(&sys, &c, Pass::BranchFree);
            for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
                assert_eq!(run(&sys, &c, Pass::On(isa)), scalar, "{isa:?}, small");
            }
            let c = columns(101, true);
            assert_eq!(
                run(&sys, &c, Pass::On(Isa::best())),
                run(&sys, &c, Pass::Libm)
            );
        }
    }

    /// A trace's samples inside a run of equal values are not breakpoints
    /// (`ForceProfile::breakpoints`): integrating across them gives the
    /// trace of restarting at every sample to the integrator's accuracy.
    /// The reference makes every sample a kink by nudging the values
    /// alternately by ±(1e-300 N + 1e-15 of the value), which no state
    /// can feel.
    #[test]
    fn integrating_across_a_traces_flat_runs_loses_nothing() {
        let rate = 2000.0;
        let t: Vec<f64> = (0..=600).map(|i| i as f64 / rate).collect();
        // Zero lead-in, a 60 ms pulse with a 20 ms plateau, zero tail.
        let shape = |s: f64| {
            let u = ((s - 0.01) / 0.06).clamp(0.0, 1.0);
            200.0 * (3.0 * (std::f64::consts::PI * u).sin()).min(1.0)
        };
        let fx: Vec<f64> = t.iter().map(|&s| -shape(s)).collect();
        let fy: Vec<f64> = t.iter().map(|&s| 0.3 * shape(s)).collect();
        let nudge = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .enumerate()
                .map(|(k, x)| {
                    let d = 1e-300 + 1e-15 * x.abs();
                    x + if k % 2 == 0 { d } else { -d }
                })
                .collect()
        };
        let setup = Setup::at_rest(
            Anatomy::human(),
            Subject::get(2).unwrap().tensed,
            Configuration::default(),
            HeadPoint { x: 0.05, y: 0.02 },
        );
        let spec = |force: ForceProfile| ImpactSpec::new(setup, force, 0.3, 10_000.0);
        let flat = ForceProfile::trace(t.clone(), fx.clone(), fy.clone()).unwrap();
        let kinked = ForceProfile::trace(t.clone(), nudge(&fx), nudge(&fy)).unwrap();
        let nb = flat.breakpoints().len();
        assert!(nb < 200, "{nb} breakpoints");
        assert_eq!(kinked.breakpoints().len(), t.len());
        let a = simulate(&spec(flat), &|| false).unwrap();
        let b = simulate(&spec(kinked), &|| false).unwrap();
        assert!(
            a.stats.pieces < b.stats.pieces / 3,
            "{:?} {:?}",
            a.stats,
            b.stats
        );
        // α, which kinks with the load, is held to 5e-8 (8.4e-9 here).
        for (name, x, y, bound) in [
            ("ω", &a.angular_velocity, &b.angular_velocity, 1e-8),
            ("α", &a.angular_acceleration, &b.angular_acceleration, 5e-8),
            ("θ", &a.theta, &b.theta, 1e-8),
        ] {
            let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = x
                .iter()
                .zip(y.iter())
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            eprintln!("{name}: {:.2e} of peak", worst / peak);
            // The oracle's bound is 1e-6 of peak; two runs of the same
            // integrator at rtol 1e-9 agree far closer (ω 7e-10, θ 3e-11).
            // Dropping the kinks too puts ω off by 1.9e-8: this fails.
            assert!(worst <= bound * peak, "{name}: {worst:e} of {peak:e}");
        }
    }

    /// What fitting reads, [`angular_velocity_under`], is
    /// [`simulate_at`]'s angular velocity to the bit, at sample times that
    /// fall one by one and by the block in a step (2 and 20 kHz), for a
    /// half-sine and a noisy trace (a kink at every sample), on both torso
    /// modes; it hands every sample once, in order.
    #[test]
    fn the_angular_velocity_alone_is_the_traces_to_the_bit() {
        let mut rng = crate::testkit::Xorshift::new(5);
        let dir = Direction::new(-0.9, 0.2).unwrap();
        let noisy = {
            let t: Vec<f64> = (0..=120).map(|i| i as f64 * 5e-4).collect();
            let fx = t
                .iter()
                .map(|&t| 150.0 * (t / 0.06 * std::f64::consts::PI).sin().max(0.0) + rng.uniform())
                .collect();
            let fy = t.iter().map(|_| rng.uniform() - 0.5).collect();
            ForceProfile::trace(t, fx, fy).unwrap()
        };
        let pulse = ForceProfile::half_sine(180.0, 0.03, 0.004, dir).unwrap();
        for anatomy in [Anatomy::human(), Anatomy::woodpecker()] {
            for force in [&pulse, &noisy] {
                for rate in [2_000.0, 20_000.0] {
                    let initial = Configuration {
                        theta: 0.1,
                        phi: -0.05,
                        x: 0.0,
                    };
                    let setup = Setup::at_rest(
                        anatomy,
                        Subject::get(2).unwrap().relaxed,
                        initial,
                        HeadPoint { x: 0.03, y: -0.02 },
                    );
                    let spec = ImpactSpec::new(setup, force.clone(), 0.12, rate);
                    let times = sample_times(&spec);
                    let want = simulate_at(&spec, times.clone(), &|| false).unwrap();
                    let mut got = Vec::new();
                    let stats = angular_velocity_under(&spec.setup, force, &times, |i, w| {
                        assert_eq!(i, got.len());
                        got.push(w);
                    })
                    .unwrap();
                    assert_eq!(stats, want.stats);
                    assert_eq!(got.len(), times.len());
                    for (i, (a, b)) in got.iter().zip(&want.angular_velocity).enumerate() {
                        assert_eq!(a.to_bits(), b.to_bits(), "sample {i} at {rate} Hz");
                    }
                }
            }
        }
    }
}
