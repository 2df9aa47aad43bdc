//! Impact simulation: the equations of motion of MODEL.md §3 with
//! spring-dampers, gravity and the pre-impact preload, under a force at a
//! point fixed on the head (MODEL.md §5).

use std::time::{Duration, Instant};

use nalgebra::{Vector2, Vector3};

use super::{
    dop853::Dop853,
    force::ForceProfile,
    integrate::{IntegrateError, Integrator, Rhs, State, Stats, Tolerances},
    metrics::{Metrics, kinematic_metrics},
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

/// An impact to simulate.
#[derive(Debug, Clone)]
pub struct ImpactSpec {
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
    /// The load.
    pub force: ForceProfile,
    /// Simulated span, s (> 0).
    pub duration: f64,
    /// Output samples per second, Hz: samples at `i / rate`,
    /// `i = 0 … round(duration · rate)`.
    pub sample_rate: f64,
    /// Integrator tolerances and step bound.
    pub tolerances: Tolerances,
    /// Wall-time budget; exceeding it stops the simulation.
    pub time_limit: Option<Duration>,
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
    #[error("the mass matrix is not positive definite")]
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

/// The trigonometry of a state's posture (its torso position too).
#[inline]
fn pose_of(y: &State) -> Pose {
    Pose::new(&Configuration {
        theta: y[0],
        phi: y[1],
        x: y[2],
    })
}

impl<'a> System<'a> {
    fn new(spec: &'a ImpactSpec) -> System<'a> {
        let an = &spec.anatomy;
        let (m_h, m_n, l, h) = (an.m_h(), an.m_n(), an.l(), an.h());
        let preload = match spec.preload {
            Preload::Gravity => {
                let g = gravity_force(an, &Pose::new(&spec.initial));
                [-g[0], -g[1]]
            }
            Preload::None => [0.0, 0.0],
        };
        System {
            force: &spec.force,
            a: an.h_zz() + an.n_zz() + m_h * (h * h + l * l) + 0.25 * m_n * l * l,
            b: m_h * h * l,
            c: an.h_zz() + m_h * h * h,
            e: (m_h + 0.5 * m_n) * l,
            fh: m_h * h,
            mt: m_h + an.m_b() + m_n,
            g: an.g(),
            l,
            h,
            point: spec.point,
            joints: spec.joints,
            rest: spec.rest,
            preload,
            slide: an.torso() == Torso::Sliding,
        }
    }

    /// Generalized accelerations `q̈ = M⁻¹ (Q − C)` at time `t` and state
    /// `y` whose trigonometry is `tr`; NaN where `M` is not positive
    /// definite.
    #[inline]
    fn qdd(&self, t: f64, y: &State, tr: &Pose) -> [f64; 3] {
        self.qdd_force(t, y, tr).0
    }

    /// [`Self::qdd`] and the load `F(t)`, N.
    #[inline]
    fn qdd_force(&self, t: f64, y: &State, tr: &Pose) -> ([f64; 3], Vector2<f64>) {
        let j = &self.joints;
        let (td, pd) = (y[3], y[4]);
        let psid = td + pd;
        let f = self.force.at(t);
        // Generalized force of the load, `J_vᵀ F` (offset `d` of the point
        // from OC, `r` from C7).
        let p = &self.point;
        let dx = -self.h * tr.s_psi + tr.c_psi * p.x - tr.s_psi * p.y;
        let dy = self.h * tr.c_psi + tr.s_psi * p.x + tr.c_psi * p.y;
        let rx = dx - self.l * tr.s_theta;
        let ry = dy + self.l * tr.c_theta;
        let gh = self.g * self.fh * tr.s_psi;
        let k = self.b * tr.s_phi;
        let r1 = -ry * f.x + rx * f.y - j.k_c7 * (y[0] - self.rest.0) - j.b_c7 * td
            + self.g * self.e * tr.s_theta
            + gh
            + self.preload[0]
            - k * (td * td - psid * psid);
        let r2 = -dy * f.x + dx * f.y - j.k_oc * (y[1] - self.rest.1) - j.b_oc * pd
            + gh
            + self.preload[1]
            - k * td * td;
        let m11 = self.a + 2.0 * self.b * tr.c_phi;
        let m12 = self.c + self.b * tr.c_phi;
        let m22 = self.c;
        if self.slide {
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
            // Positive definite (Sylvester): leading minors m11, c33, det.
            let a = if m11 > 0.0 && c33 > 0.0 && det > 0.0 && det.is_finite() {
                let inv = 1.0 / det;
                [
                    (c11 * r1 + c12 * r2 + c13 * r3) * inv,
                    (c12 * r1 + c22 * r2 + c23 * r3) * inv,
                    (c13 * r1 + c23 * r2 + c33 * r3) * inv,
                ]
            } else {
                [f64::NAN; 3]
            };
            (a, f)
        } else {
            let det = m11 * m22 - m12 * m12;
            if m11 > 0.0 && det > 0.0 && det.is_finite() {
                let inv = 1.0 / det;
                let a = [
                    (m22 * r1 - m12 * r2) * inv,
                    (m11 * r2 - m12 * r1) * inv,
                    0.0,
                ];
                (a, f)
            } else {
                ([f64::NAN; 3], f)
            }
        }
    }
}

impl Rhs for System<'_> {
    #[inline]
    fn rhs(&self, t: f64, y: &State) -> State {
        let a = self.qdd(t, y, &pose_of(y));
        State::new(y[3], y[4], y[5], a[0], a[1], a[2])
    }
}

/// Kinematic acceleration of the head CoM from `q, q̇, q̈`, m/s²:
/// `r̈ = J q̈ + J̇ q̇` in closed form; `pose` is the trigonometry of `y`'s
/// posture.
pub fn com_acceleration(
    anat: &Anatomy,
    y: &State,
    pose: &Pose,
    qdd: &Vector3<f64>,
) -> Vector2<f64> {
    let (l, h) = (anat.l(), anat.h());
    let (st, ct, sp, cp) = (pose.s_theta, pose.c_theta, pose.s_psi, pose.c_psi);
    let (td, pd) = (y[3], y[3] + y[4]);
    let (tdd, pdd) = (qdd[0], qdd[0] + qdd[1]);
    let xdd = if anat.torso() == Torso::Sliding {
        qdd[2]
    } else {
        0.0
    };
    Vector2::new(
        xdd - l * ct * tdd + l * st * td * td - h * cp * pdd + h * sp * pd * pd,
        -l * st * tdd - l * ct * td * td - h * sp * pdd - h * cp * pd * pd,
    )
}

/// Number of samples of a simulation: `round(duration · rate) + 1`.
pub fn sample_count(duration: f64, rate: f64) -> f64 {
    (duration * rate).round() + 1.0
}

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
        tol: spec.tolerances,
    };
    simulate_with(&engine, spec, times, cancel)
}

/// [`simulate_at`] on a given integrator (its own tolerances apply, not
/// `spec.tolerances`).
pub fn simulate_with(
    engine: &impl Integrator,
    spec: &ImpactSpec,
    times: Vec<f64>,
    cancel: &dyn Fn() -> bool,
) -> Result<ImpactTrace, SimError> {
    let anat = &spec.anatomy;
    let q0 = spec.initial;
    let sys = System::new(spec);
    let n = times.len();
    let mut tr = ImpactTrace {
        t: Vec::new(),
        theta: vec![0.0; n],
        phi: vec![0.0; n],
        torso_x: vec![0.0; n],
        angular_velocity: vec![0.0; n],
        angular_acceleration: vec![0.0; n],
        linear_acceleration: vec![[0.0; 2]; n],
        force: vec![[0.0; 2]; n],
        stats: Stats::default(),
    };
    let y0 = State::new(q0.theta, q0.phi, 0.0, 0.0, 0.0, 0.0);
    let started = Instant::now();
    let limit = spec.time_limit;
    let stop = || {
        if cancel() {
            Some("cancelled")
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
    // 272 µs, best of 5 × 4000). The velocities wait in the trace's own
    // columns (`φ̇` in `angular_acceleration`, `ẋ` in `force`): a state
    // buffer of its own (144 KB at 10 kHz) made the 10 kHz impact slower
    // still, through page faults.
    let stats = engine.integrate(
        &sys,
        y0,
        &spec.force.breakpoints(),
        &times,
        &mut |i, y| {
            tr.theta[i] = y[0];
            tr.phi[i] = y[1];
            tr.torso_x[i] = y[2];
            tr.angular_velocity[i] = y[3];
            tr.angular_acceleration[i] = y[4];
            tr.force[i][0] = y[5];
        },
        &stop,
    )?;
    let mut singular = false;
    for (i, &t) in times.iter().enumerate() {
        let y = State::new(
            tr.theta[i],
            tr.phi[i],
            tr.torso_x[i],
            tr.angular_velocity[i],
            tr.angular_acceleration[i],
            tr.force[i][0],
        );
        let pose = pose_of(&y);
        let (qdd, f) = sys.qdd_force(t, &y, &pose);
        singular |= !qdd.iter().all(|v| v.is_finite());
        let a = com_acceleration(anat, &y, &pose, &qdd.into());
        tr.angular_velocity[i] = y[3] + y[4];
        tr.angular_acceleration[i] = qdd[0] + qdd[1];
        tr.linear_acceleration[i] = [a.x, a.y];
        tr.force[i] = [f.x, f.y];
    }
    if singular {
        return Err(SimError::Singular);
    }
    tr.stats = stats;
    tr.t = times;
    Ok(tr)
}

impl ImpactTrace {
    /// Injury metrics of the trace (MODEL.md §7). Separate from
    /// [`simulate`] because exact HIC over every sample pair can cost more
    /// than the integration at high sample rates.
    pub fn metrics(&self) -> Metrics {
        let lin: Vec<f64> = self
            .linear_acceleration
            .iter()
            .map(|a| a[0].hypot(a[1]))
            .collect();
        kinematic_metrics(
            &self.t,
            Some(&self.angular_velocity),
            Some(&self.angular_acceleration),
            Some(&lin),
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

    /// The folded right-hand side equals the model's own terms
    /// (`M`, `C`, `G`, `J_vᵀ F`, springs, preload) solved by the LDLᵀ
    /// factorisation, for both torso modes, at scattered states.
    #[test]
    fn folded_rhs_equals_the_model_terms() {
        let mut worst: f64 = 0.0;
        for anatomy in [Anatomy::human(), Anatomy::woodpecker()] {
            let spec = ImpactSpec {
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
                force: ForceProfile::half_sine(
                    300.0,
                    0.02,
                    0.001,
                    Direction::new(-0.8, 0.3).unwrap(),
                )
                .unwrap(),
                duration: 0.1,
                sample_rate: 1000.0,
                tolerances: Tolerances::default(),
                time_limit: None,
            };
            let sys = System::new(&spec);
            let an = &spec.anatomy;
            let slide = an.torso() == Torso::Sliding;
            let g0 = gravity_force(an, &Pose::new(&spec.initial));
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
                let j = &spec.joints;
                let tau = Vector3::new(
                    -j.k_c7 * (y[0] - spec.rest.0) - j.b_c7 * y[3],
                    -j.k_oc * (y[1] - spec.rest.1) - j.b_oc * y[4],
                    0.0,
                );
                let q = pose.point_jacobian(an, &spec.point).transpose() * spec.force.at(t)
                    + tau
                    + gravity_force(an, &pose)
                    - g0
                    - coriolis(an, &pose, &qd);
                let want = Ldl3::new(&mass_matrix(an, &pose)).unwrap().solve(&q);
                let got = sys.qdd(t, &y, &pose);
                for k in 0..3 {
                    let scale = want.abs().max().max(1.0);
                    worst = worst.max((got[k] - want[k]).abs() / scale);
                }
            }
        }
        assert!(worst < 1e-13, "{worst}");
    }
}
