//! Force admittances of a head point (MODEL.md §4; paper eqs. 13–16).
//!
//! With `M = L D Lᵀ` and `W = L⁻¹ [J_wᵀ, J_vᵀ, J_comᵀ]`, every admittance
//! is a `D⁻¹`-weighted Gram product of the columns of `W`, so one forward
//! substitution per column serves all of them and `Λ_v` comes out exactly
//! symmetric.

use nalgebra::{Matrix2, Matrix2x3, Vector2, Vector3};

use super::{
    ANGULAR_JACOBIAN, Anatomy, Configuration, Direction, HeadPoint, ModelError, Pose,
    dynamics::{Ldl3, mass_matrix},
};

/// Admittances of one head point in one configuration, for one force
/// direction `u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Admittance {
    /// Force-rotational admittance `FRA = u · Λ_vw`, rad/s² per N, signed
    /// (positive: the force tips the head backward, CCW).
    pub fra: f64,
    /// Force-linear admittance `FLA = ‖Λ_v u‖`, m/s² per N.
    pub fla: f64,
    /// `|FRA| / FLA`, rad/m; `None` when `FLA = 0` (then `FRA = 0` too:
    /// the force meets a direction in which the chain cannot move).
    pub ratio: Option<f64>,
    /// `Λ_vw = J_v M⁻¹ J_wᵀ`, rad/s² per N for each world force component.
    pub lambda_vw: Vector2<f64>,
    /// `Λ_v = J_v M⁻¹ J_vᵀ`, m/s² per N (symmetric).
    pub lambda_v: Matrix2<f64>,
    /// Head-CoM linear admittance `J_com M⁻¹ J_vᵀ`, m/s² per N: the CoM's
    /// acceleration per unit force at the point (what head sensors see).
    pub com_admittance: Matrix2<f64>,
    /// `‖J_com M⁻¹ J_vᵀ u‖`, m/s² per N.
    pub com_fla: f64,
    /// World position of the point, m (C7 at `(x, 0)`).
    pub point_world: Vector2<f64>,
}

/// The FRA and FLA alone: what the grid kernels need per cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointAdmittance {
    /// `u · Λ_vw`, rad/s² per N.
    pub fra: f64,
    /// `‖Λ_v u‖`, m/s² per N.
    pub fla: f64,
    /// `Λ_vw`, rad/s² per N.
    pub lambda_vw: Vector2<f64>,
    /// `Λ_v`, m/s² per N.
    pub lambda_v: Matrix2<f64>,
}

impl PointAdmittance {
    /// `|FRA| / FLA`, rad/m, `None` when `FLA = 0`.
    #[inline]
    pub fn ratio(&self) -> Option<f64> {
        (self.fla > 0.0).then(|| self.fra.abs() / self.fla)
    }
}

/// Admittances at head point `p` in configuration `q` for direction `u`.
pub fn admittance(
    anat: &Anatomy,
    q: &Configuration,
    p: &HeadPoint,
    u: &Direction,
) -> Result<Admittance, ModelError> {
    admittance_at_pose(anat, &Pose::new(q), p, u)
}

/// [`admittance`] on precomputed trigonometry.
pub fn admittance_at_pose(
    anat: &Anatomy,
    pose: &Pose,
    p: &HeadPoint,
    u: &Direction,
) -> Result<Admittance, ModelError> {
    let ldl = Ldl3::new(&mass_matrix(anat, pose)).ok_or(ModelError::Singular)?;
    let core = point_core(anat, pose, &ldl, p, u);
    let v = rows(&ldl, &pose.point_jacobian(anat, p));
    let c = rows(&ldl, &pose.point_jacobian(anat, &HeadPoint::COM));
    let com_admittance = gram(&ldl, &c, &v);
    Ok(Admittance {
        fra: core.fra,
        fla: core.fla,
        ratio: core.ratio(),
        lambda_vw: core.lambda_vw,
        lambda_v: core.lambda_v,
        com_admittance,
        com_fla: (com_admittance * u.unit()).norm(),
        point_world: pose.point_world(anat, p),
    })
}

/// FRA and FLA at a head point: the grid kernels' entry. `None` when the
/// mass matrix is not positive definite (cannot happen for a validated
/// anatomy short of round-off disasters).
#[inline]
pub fn point_admittance(
    anat: &Anatomy,
    pose: &Pose,
    p: &HeadPoint,
    u: &Direction,
) -> Option<PointAdmittance> {
    let ldl = Ldl3::new(&mass_matrix(anat, pose))?;
    Some(point_core(anat, pose, &ldl, p, u))
}

#[inline]
fn point_core(
    anat: &Anatomy,
    pose: &Pose,
    ldl: &Ldl3,
    p: &HeadPoint,
    u: &Direction,
) -> PointAdmittance {
    let v = rows(ldl, &pose.point_jacobian(anat, p));
    let w = ldl.forward(&ANGULAR_JACOBIAN);
    let lambda_vw = Vector2::new(ldl.inner(&v[0], &w), ldl.inner(&v[1], &w));
    let lambda_v = gram(ldl, &v, &v);
    let uu = u.unit();
    PointAdmittance {
        fra: uu.dot(&lambda_vw),
        fla: (lambda_v * uu).norm(),
        lambda_vw,
        lambda_v,
    }
}

/// Forward-substituted rows of a 2×3 Jacobian: `L⁻¹ Jᵀ` as two 3-vectors.
#[inline]
fn rows(ldl: &Ldl3, j: &Matrix2x3<f64>) -> [Vector3<f64>; 2] {
    [
        ldl.forward(&Vector3::new(j[(0, 0)], j[(0, 1)], j[(0, 2)])),
        ldl.forward(&Vector3::new(j[(1, 0)], j[(1, 1)], j[(1, 2)])),
    ]
}

/// `A M⁻¹ Bᵀ` from forward-substituted rows.
#[inline]
fn gram(ldl: &Ldl3, a: &[Vector3<f64>; 2], b: &[Vector3<f64>; 2]) -> Matrix2<f64> {
    Matrix2::new(
        ldl.inner(&a[0], &b[0]),
        ldl.inner(&a[0], &b[1]),
        ldl.inner(&a[1], &b[0]),
        ldl.inner(&a[1], &b[1]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{AnatomyParams, Preset, Torso};
    use nalgebra::Matrix3;

    fn general_inverse_fra(
        anat: &Anatomy,
        q: &Configuration,
        p: &HeadPoint,
        u: Vector2<f64>,
    ) -> f64 {
        let pose = Pose::new(q);
        let m = mass_matrix(anat, &pose);
        let minv: Matrix3<f64> = m.try_inverse().unwrap();
        let jv = pose.point_jacobian(anat, p);
        let lvw = jv * minv * ANGULAR_JACOBIAN;
        u.dot(&lvw)
    }

    #[test]
    fn equals_explicit_inverse() {
        let anat = Anatomy::human();
        let q = Configuration {
            theta: 0.2,
            phi: -0.4,
            x: 0.0,
        };
        let p = HeadPoint { x: 0.1, y: -0.05 };
        let u = Direction::new(-0.7, 0.3).unwrap();
        let a = admittance(&anat, &q, &p, &u).unwrap();
        let e = general_inverse_fra(&anat, &q, &p, u.unit());
        assert!((a.fra - e).abs() < 1e-12 * e.abs());
    }

    #[test]
    fn fra_flips_sign_with_the_force_and_fla_does_not() {
        let anat = Anatomy::human();
        let q = Configuration {
            theta: 0.3,
            phi: 0.2,
            x: 0.0,
        };
        let p = HeadPoint { x: 0.09, y: -0.07 };
        let a = admittance(&anat, &q, &p, &Direction::new(-1.0, 0.2).unwrap()).unwrap();
        let b = admittance(&anat, &q, &p, &Direction::new(1.0, -0.2).unwrap()).unwrap();
        assert_eq!(a.fra, -b.fra);
        assert_eq!(a.fla, b.fla);
        assert_eq!(a.ratio, b.ratio);
    }

    #[test]
    fn lambda_v_is_symmetric_positive_definite() {
        let anat = Anatomy::human();
        let q = Configuration {
            theta: -0.3,
            phi: 0.6,
            x: 0.0,
        };
        let a = admittance(
            &anat,
            &q,
            &HeadPoint { x: 0.05, y: 0.1 },
            &Direction::BACKWARD,
        )
        .unwrap();
        assert_eq!(a.lambda_v[(0, 1)], a.lambda_v[(1, 0)]);
        assert!(a.lambda_v.symmetric_eigenvalues().min() > 0.0);
    }

    /// A sliding torso whose mass grows without bound behaves as a fixed one.
    #[test]
    fn fixed_torso_is_the_infinite_body_mass_limit() {
        let q = Configuration {
            theta: 0.25,
            phi: -0.5,
            x: 0.0,
        };
        let p = HeadPoint { x: 0.08, y: 0.02 };
        let u = Direction::new(-1.0, -0.3).unwrap();
        let mut fixed: AnatomyParams = Preset::Human.params();
        fixed.torso = Torso::Fixed;
        let af = admittance(&Anatomy::new(fixed).unwrap(), &q, &p, &u).unwrap();
        let mut prev_err = f64::INFINITY;
        for mb in [1e2, 1e4, 1e6, 1e8] {
            let mut s = fixed;
            s.torso = Torso::Sliding;
            s.body_mass = mb;
            let a = admittance(&Anatomy::new(s).unwrap(), &q, &p, &u).unwrap();
            let err = (a.fra - af.fra).abs() / af.fra.abs();
            assert!(err < prev_err);
            prev_err = err;
        }
        assert!(prev_err < 1e-6, "relative difference at 1e8 kg: {prev_err}");
    }

    #[test]
    fn vertical_force_on_upright_column_has_no_ratio() {
        let a = admittance(
            &Anatomy::human(),
            &Configuration::default(),
            &HeadPoint::COM,
            &Direction::new(0.0, -1.0).unwrap(),
        )
        .unwrap();
        assert_eq!(a.fra, 0.0);
        assert_eq!(a.fla, 0.0);
        assert_eq!(a.ratio, None);
    }

    /// The CoM admittance at the CoM equals `Λ_v` there.
    #[test]
    fn com_admittance_at_com_is_lambda_v() {
        let q = Configuration {
            theta: 0.1,
            phi: 0.3,
            x: 0.0,
        };
        let a = admittance(&Anatomy::human(), &q, &HeadPoint::COM, &Direction::BACKWARD).unwrap();
        assert!((a.com_admittance - a.lambda_v).abs().max() < 1e-18);
    }
}
