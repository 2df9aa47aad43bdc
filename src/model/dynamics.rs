//! Equations of motion `M(q) q̈ + C(q, q̇) = Q` (MODEL.md §3).
//!
//! These are the Lagrangian forms re-derived for MODEL.md, not the paper's
//! printed eqs. (2)–(3), which have typos in `M13` and `C3`. With a fixed
//! torso the system has two coordinates; this module still works with
//! 3-vectors and pads `M` with a decoupled unit `x` row and column (and
//! zero `x` entries elsewhere), so that every solve gives the exact 2-DOF
//! answer with one code path.

use nalgebra::{Matrix3, Vector3};

use super::{Anatomy, Pose, Torso};

/// Mass matrix `M(q)`, kg·m² (angle rows/columns), kg·m (mixed), kg (`x`).
///
/// With a fixed torso the `x` row and column are `[0, 0, 1]`.
pub fn mass_matrix(anat: &Anatomy, pose: &Pose) -> Matrix3<f64> {
    let (m_h, m_n, l, h) = (anat.m_h(), anat.m_n(), anat.l(), anat.h());
    let hl_c = m_h * h * l * pose.c_phi;
    let m11 = anat.h_zz() + anat.n_zz() + m_h * (h * h + l * l) + 2.0 * hl_c + 0.25 * m_n * l * l;
    let m12 = anat.h_zz() + m_h * h * h + hl_c;
    let m22 = anat.h_zz() + m_h * h * h;
    let (m13, m23, m33) = match anat.torso() {
        Torso::Sliding => (
            -m_h * (l * pose.c_theta + h * pose.c_psi) - 0.5 * m_n * l * pose.c_theta,
            -m_h * h * pose.c_psi,
            m_h + anat.m_b() + m_n,
        ),
        Torso::Fixed => (0.0, 0.0, 1.0),
    };
    Matrix3::new(m11, m12, m13, m12, m22, m23, m13, m23, m33)
}

/// Coriolis and centrifugal terms `C(q, q̇)`, N·m (angles) and N (`x`).
/// `qd = [θ̇, φ̇, ẋ]` in rad/s and m/s.
pub fn coriolis(anat: &Anatomy, pose: &Pose, qd: &Vector3<f64>) -> Vector3<f64> {
    let (m_h, m_n, l, h) = (anat.m_h(), anat.m_n(), anat.l(), anat.h());
    let td = qd[0];
    let psid = qd[0] + qd[1];
    let k = m_h * h * l * pose.s_phi;
    let c3 = match anat.torso() {
        Torso::Sliding => {
            (m_h + 0.5 * m_n) * l * pose.s_theta * td * td + m_h * h * pose.s_psi * psid * psid
        }
        Torso::Fixed => 0.0,
    };
    Vector3::new(k * (td * td - psid * psid), k * td * td, c3)
}

/// Generalized gravity force `G(q)`, N·m: positive tips the linkage further
/// from upright, which is an unstable equilibrium. `G3 = 0`.
pub fn gravity_force(anat: &Anatomy, pose: &Pose) -> Vector3<f64> {
    let (m_h, m_n, l, h, g) = (anat.m_h(), anat.m_n(), anat.l(), anat.h(), anat.g());
    let head = m_h * h * pose.s_psi;
    Vector3::new(
        g * ((m_h + 0.5 * m_n) * l * pose.s_theta + head),
        g * head,
        0.0,
    )
}

/// Potential energy of gravity, J, relative to C7's height (for energy
/// checks): `V = g (m_N L/2 cos θ + m_H (L cos θ + h cos ψ))`.
pub fn potential_energy(anat: &Anatomy, pose: &Pose) -> f64 {
    let (m_h, m_n, l, h, g) = (anat.m_h(), anat.m_n(), anat.l(), anat.h(), anat.g());
    g * (0.5 * m_n * l * pose.c_theta + m_h * (l * pose.c_theta + h * pose.c_psi))
}

/// `M = L D Lᵀ` factorisation of a 3×3 symmetric positive definite matrix
/// (`L` unit lower triangular, `D` diagonal), in closed form: no square
/// roots, three divisions, no allocation, and never a general inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ldl3 {
    l21: f64,
    l31: f64,
    l32: f64,
    /// `1 / D`, the inverse pivots.
    inv_d: [f64; 3],
}

impl Ldl3 {
    /// Factor `m`, reading its lower triangle. `None` when `m` is not
    /// positive definite (a pivot is not positive and finite).
    #[inline]
    pub fn new(m: &Matrix3<f64>) -> Option<Ldl3> {
        let d1 = m[(0, 0)];
        let i1 = 1.0 / d1;
        let l21 = m[(1, 0)] * i1;
        let l31 = m[(2, 0)] * i1;
        let d2 = m[(1, 1)] - l21 * l21 * d1;
        let i2 = 1.0 / d2;
        let l32 = (m[(2, 1)] - l31 * l21 * d1) * i2;
        let d3 = m[(2, 2)] - l31 * l31 * d1 - l32 * l32 * d2;
        let i3 = 1.0 / d3;
        let ok =
            d1 > 0.0 && d2 > 0.0 && d3 > 0.0 && i1.is_finite() && i2.is_finite() && i3.is_finite();
        ok.then_some(Ldl3 {
            l21,
            l31,
            l32,
            inv_d: [i1, i2, i3],
        })
    }

    /// Forward substitution with the unit factor: `L⁻¹ b`.
    #[inline]
    pub fn forward(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let y1 = b[0];
        let y2 = b[1] - self.l21 * y1;
        let y3 = b[2] - self.l31 * y1 - self.l32 * y2;
        Vector3::new(y1, y2, y3)
    }

    /// `aᵀ M⁻¹ b` from forward-substituted `ya = L⁻¹ a`, `yb = L⁻¹ b`.
    #[inline]
    pub fn inner(&self, ya: &Vector3<f64>, yb: &Vector3<f64>) -> f64 {
        ya[0] * yb[0] * self.inv_d[0]
            + ya[1] * yb[1] * self.inv_d[1]
            + ya[2] * yb[2] * self.inv_d[2]
    }

    /// Solve `M x = b`.
    #[inline]
    pub fn solve(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let y = self.forward(b);
        let z = Vector3::new(
            y[0] * self.inv_d[0],
            y[1] * self.inv_d[1],
            y[2] * self.inv_d[2],
        );
        let x3 = z[2];
        let x2 = z[1] - self.l32 * x3;
        let x1 = z[0] - self.l21 * x2 - self.l31 * x3;
        Vector3::new(x1, x2, x3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{AnatomyParams, Configuration, Preset};

    fn states() -> Vec<(Anatomy, Configuration)> {
        let mut out = Vec::new();
        for preset in Preset::ALL {
            for (i, (t, p)) in [(0.0, 0.0), (0.5, -0.3), (-1.2, 1.5), (3.0, -3.0)]
                .into_iter()
                .enumerate()
            {
                let mut a: AnatomyParams = preset.params();
                a.neck_mass *= 1.0 + i as f64;
                out.push((
                    Anatomy::new(a).unwrap(),
                    Configuration {
                        theta: t,
                        phi: p,
                        x: 0.2 * i as f64,
                    },
                ));
            }
        }
        out
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        for (anat, q) in states() {
            let m = mass_matrix(&anat, &Pose::new(&q));
            assert_eq!(m, m.transpose());
            let eig = m.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{m} has eigenvalues {eig}");
            assert!(Ldl3::new(&m).is_some());
        }
    }

    #[test]
    fn ldl_solves() {
        for (anat, q) in states() {
            let m = mass_matrix(&anat, &Pose::new(&q));
            let b = Vector3::new(1.0, -2.0, 0.5);
            let x = Ldl3::new(&m).unwrap().solve(&b);
            assert!((m * x - b).norm() < 1e-12 * b.norm() * m.norm());
        }
        let not_pd = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(Ldl3::new(&not_pd).is_none());
    }

    #[test]
    fn gravity_is_minus_gradient_of_potential() {
        for (anat, q) in states() {
            let g = gravity_force(&anat, &Pose::new(&q));
            let e = 1e-6;
            let v = |dt: f64, dp: f64| {
                potential_energy(
                    &anat,
                    &Pose::new(&Configuration {
                        theta: q.theta + dt,
                        phi: q.phi + dp,
                        x: q.x,
                    }),
                )
            };
            let dv_dt = (v(e, 0.0) - v(-e, 0.0)) / (2.0 * e);
            let dv_dp = (v(0.0, e) - v(0.0, -e)) / (2.0 * e);
            assert!((g[0] + dv_dt).abs() < 1e-7, "{} vs {}", g[0], -dv_dt);
            assert!((g[1] + dv_dp).abs() < 1e-7);
        }
    }

    /// `C = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q`: the Lagrangian's velocity terms,
    /// checked by finite differences of `M` along the motion.
    #[test]
    fn coriolis_matches_lagrangian_from_mass_matrix() {
        for (anat, q) in states() {
            let qd = Vector3::new(2.0, -3.5, 0.7);
            let mq = |q: Vector3<f64>| {
                mass_matrix(
                    &anat,
                    &Pose::new(&Configuration {
                        theta: q[0],
                        phi: q[1],
                        x: q[2],
                    }),
                )
            };
            let q0 = q.as_vector();
            let e = 1e-6;
            let mdot = (mq(q0 + qd * e) - mq(q0 - qd * e)) / (2.0 * e);
            let mut grad = Vector3::zeros();
            for k in 0..3 {
                let mut dq = Vector3::zeros();
                dq[k] = e;
                let ke = |m: Matrix3<f64>| 0.5 * qd.dot(&(m * qd));
                grad[k] = (ke(mq(q0 + dq)) - ke(mq(q0 - dq))) / (2.0 * e);
            }
            let mut expected = mdot * qd - grad;
            if anat.torso() == Torso::Fixed {
                expected[2] = 0.0;
            }
            let c = coriolis(&anat, &Pose::new(&q), &qd);
            assert!((c - expected).norm() < 1e-6, "{c} vs {expected}");
        }
    }
}
