//! Impact simulation: the equations of motion of MODEL.md §3 with
//! spring-dampers, gravity and the pre-impact preload, under a force at a
//! point fixed on the head (MODEL.md §5).

use std::time::{Duration, Instant};

use nalgebra::{Vector2, Vector3};

use super::{
    force::ForceProfile,
    integrate::{Dopri5, IntegrateError, Integrator, Rhs, State, Stats, Tolerances},
    metrics::{Metrics, kinematic_metrics},
};
use crate::model::{
    Anatomy, Configuration, HeadPoint, JointParams, Pose, Torso,
    dynamics::{Ldl3, coriolis, gravity_force, mass_matrix},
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

/// The impact's right-hand side.
struct System<'a> {
    spec: &'a ImpactSpec,
    preload: Vector3<f64>,
    slide: bool,
}

impl System<'_> {
    /// The trigonometry of the state's posture.
    #[inline]
    fn pose(&self, y: &State) -> Pose {
        Pose::new(&Configuration {
            theta: y[0],
            phi: y[1],
            x: if self.slide { y[2] } else { 0.0 },
        })
    }

    /// Generalized accelerations `q̈ = M⁻¹ (Q − C)` at the state `y`
    /// whose trigonometry is `pose`.
    #[inline]
    fn qdd(&self, t: f64, y: &State, pose: &Pose) -> Vector3<f64> {
        let s = self.spec;
        let anat = &s.anatomy;
        let qd = Vector3::new(y[3], y[4], if self.slide { y[5] } else { 0.0 });
        let j = &s.joints;
        let tau = Vector3::new(
            -j.k_c7 * (y[0] - s.rest.0) - j.b_c7 * qd[0],
            -j.k_oc * (y[1] - s.rest.1) - j.b_oc * qd[1],
            0.0,
        );
        let f = s.force.at(t);
        let jv = pose.point_jacobian(anat, &s.point);
        let qf = jv.transpose() * f;
        let rhs = qf + tau + gravity_force(anat, pose) + self.preload - coriolis(anat, pose, &qd);
        match Ldl3::new(&mass_matrix(anat, pose)) {
            Some(l) => l.solve(&rhs),
            None => Vector3::repeat(f64::NAN),
        }
    }
}

impl Rhs for System<'_> {
    #[inline]
    fn rhs(&self, t: f64, y: &State) -> State {
        let a = self.qdd(t, y, &self.pose(y));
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
    let n = sample_count(spec.duration, spec.sample_rate) as usize;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / spec.sample_rate).collect();
    simulate_at(spec, times, cancel)
}

/// Run an impact simulation sampled at given times (s, non-decreasing,
/// ≥ 0; e.g. a measured trace's); `duration` and `sample_rate` are not
/// used.
pub fn simulate_at(
    spec: &ImpactSpec,
    times: Vec<f64>,
    cancel: &dyn Fn() -> bool,
) -> Result<ImpactTrace, SimError> {
    let anat = &spec.anatomy;
    let q0 = spec.initial;
    let slide = anat.torso() == Torso::Sliding;
    let preload = match spec.preload {
        Preload::Gravity => -gravity_force(anat, &Pose::new(&q0)),
        Preload::None => Vector3::zeros(),
    };
    let sys = System {
        spec,
        preload,
        slide,
    };
    let n = times.len();
    let mut tr = ImpactTrace {
        t: times.clone(),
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
    let mut singular = false;
    let stats = Dopri5 {
        tol: spec.tolerances,
    }
    .integrate(
        &sys,
        y0,
        &spec.force.breakpoints(),
        &times,
        &mut |i, y| {
            let t = times[i];
            let pose = sys.pose(y);
            let qdd = sys.qdd(t, y, &pose);
            singular |= !qdd.iter().all(|v| v.is_finite());
            let a = com_acceleration(anat, y, &pose, &qdd);
            let f = spec.force.at(t);
            tr.theta[i] = y[0];
            tr.phi[i] = y[1];
            tr.torso_x[i] = y[2];
            tr.angular_velocity[i] = y[3] + y[4];
            tr.angular_acceleration[i] = qdd[0] + qdd[1];
            tr.linear_acceleration[i] = [a.x, a.y];
            tr.force[i] = [f.x, f.y];
        },
        &stop,
    )?;
    if singular {
        return Err(SimError::Singular);
    }
    tr.stats = stats;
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
