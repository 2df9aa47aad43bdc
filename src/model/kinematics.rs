//! Kinematics of the sagittal linkage (MODEL.md §1, §4; paper eqs. 7–12):
//! configurations, head points, world positions and Jacobians.
//!
//! Coordinates `q = [θ, φ, x]`: `θ` the C7 angle of the lower link from
//! vertical, `φ` the OC angle relative to the lower link, both
//! counter-clockwise positive (extension, top toward −x), and `x` the torso
//! slider position. With a fixed torso the `x` entries are unused and the
//! Jacobians' third column is zero.

use nalgebra::{Matrix2x3, Vector2, Vector3};

use super::{Anatomy, ModelError, Torso};

/// Joint configuration: C7 and OC angles and torso position.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Configuration {
    /// C7 angle `θ`, rad (lower link from vertical, CCW positive).
    pub theta: f64,
    /// OC angle `φ`, rad, relative to the lower link (CCW positive).
    pub phi: f64,
    /// Torso position `x`, m (0 with a fixed torso).
    pub x: f64,
}

impl Configuration {
    /// From angles in degrees, torso at `x = 0`.
    pub fn from_degrees(c7_deg: f64, oc_deg: f64) -> Configuration {
        Configuration {
            theta: c7_deg.to_radians(),
            phi: oc_deg.to_radians(),
            x: 0.0,
        }
    }

    /// As a generalized-coordinate vector `[θ, φ, x]`.
    pub fn as_vector(&self) -> Vector3<f64> {
        Vector3::new(self.theta, self.phi, self.x)
    }

    /// Skull orientation `θ + φ`, rad (0 when the head is upright).
    pub fn head_angle(&self) -> f64 {
        self.theta + self.phi
    }
}

/// Largest magnitude of a head point's coordinate (and polar radius)
/// accepted from a user, m. The human head spans ≈ 0.2 m and the neck
/// links 0.18 m (paper Table I), so ±10 m holds any point on a head, a
/// helmet or a face mask with room to spare, while refusing a coordinate
/// sent in millimetres (the chin at 93 for 0.093) and one whose square
/// overflows `f64` in the admittance (|x| beyond ≈ 1e154 answered nulls).
pub const MAX_POINT_COORDINATE: f64 = 10.0;

/// Check one head-point coordinate or polar radius (m) against
/// [`MAX_POINT_COORDINATE`]: the reason it is refused, in the words the
/// API answers with, for a point's field or a profile vertex alike.
pub fn check_coordinate(c: f64) -> Result<(), String> {
    if c.abs() <= MAX_POINT_COORDINATE {
        Ok(())
    } else {
        Err(format!(
            "must be within ±{MAX_POINT_COORDINATE} m of the head CoM (got {}): coordinates are metres",
            super::shown(c)
        ))
    }
}

/// A point fixed on the head, in the head frame: origin at the head CoM,
/// `y` along OC → CoM, `x` anterior (MODEL.md §1). Metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadPoint {
    /// Anterior coordinate `x_h`, m.
    pub x: f64,
    /// Superior coordinate `y_h` (along OC → CoM), m.
    pub y: f64,
}

impl HeadPoint {
    /// The head centre of mass.
    pub const COM: HeadPoint = HeadPoint { x: 0.0, y: 0.0 };

    /// From the paper's polar form (eq. 9): `(x, y) = ρ(−sin γ, cos γ)`,
    /// `rho` in m, `gamma` in rad.
    pub fn from_polar(rho: f64, gamma: f64) -> HeadPoint {
        HeadPoint {
            x: -rho * gamma.sin(),
            y: rho * gamma.cos(),
        }
    }

    /// Polar radius `ρ`, m.
    pub fn rho(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Polar angle `γ = atan2(−x, y)`, rad.
    pub fn gamma(&self) -> f64 {
        (-self.x).atan2(self.y)
    }

    /// As a vector `[x, y]`.
    pub fn as_vector(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }
}

/// A unit direction in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Direction(Vector2<f64>);

impl Direction {
    /// Normalise `(ux, uy)`; fails on a zero-length or non-finite vector.
    pub fn new(ux: f64, uy: f64) -> Result<Direction, ModelError> {
        let n = ux.hypot(uy);
        if !ux.is_finite() || !uy.is_finite() {
            return Err(ModelError::invalid("direction", "must be finite"));
        }
        if n < f64::MIN_POSITIVE || !n.is_finite() {
            return Err(ModelError::invalid(
                "direction",
                "must have non-zero length",
            ));
        }
        Ok(Direction(Vector2::new(ux / n, uy / n)))
    }

    /// The default blow: from the front, pushing the head backward, `[-1, 0]`.
    pub const BACKWARD: Direction = Direction(Vector2::new(-1.0, 0.0));

    /// The unit vector.
    pub fn unit(&self) -> Vector2<f64> {
        self.0
    }
}

/// Trigonometry of a configuration, computed once and shared by every
/// kinematic and dynamic term (`ψ = θ + φ` is the skull angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// `sin θ`.
    pub s_theta: f64,
    /// `cos θ`.
    pub c_theta: f64,
    /// `sin φ`.
    pub s_phi: f64,
    /// `cos φ`.
    pub c_phi: f64,
    /// `sin(θ + φ)`.
    pub s_psi: f64,
    /// `cos(θ + φ)`.
    pub c_psi: f64,
    /// Torso position `x`, m.
    pub x: f64,
}

impl Pose {
    /// Trigonometry of `q` (two `sin_cos` calls; `θ + φ` by angle
    /// addition).
    #[inline]
    pub fn new(q: &Configuration) -> Pose {
        let (s_theta, c_theta) = q.theta.sin_cos();
        let (s_phi, c_phi) = q.phi.sin_cos();
        Pose {
            x: q.x,
            ..Pose::from_trig(s_theta, c_theta, s_phi, c_phi)
        }
    }

    /// From precomputed sines and cosines of `θ` and `φ` (angle addition
    /// gives `θ + φ`): lets a grid hoist the trigonometry out of its loops.
    #[inline]
    pub fn from_trig(s_theta: f64, c_theta: f64, s_phi: f64, c_phi: f64) -> Pose {
        Pose {
            s_theta,
            c_theta,
            s_phi,
            c_phi,
            s_psi: s_theta * c_phi + c_theta * s_phi,
            c_psi: c_theta * c_phi - s_theta * s_phi,
            x: 0.0,
        }
    }

    /// World offset of a head point from the OC joint, m:
    /// `h·(−sin ψ, cos ψ) + R(ψ)·p`. Equals `(−b, a)` of paper eq. 10.
    #[inline]
    pub fn offset_from_oc(&self, anat: &Anatomy, p: &HeadPoint) -> Vector2<f64> {
        let (s, c) = (self.s_psi, self.c_psi);
        Vector2::new(
            -anat.h() * s + c * p.x - s * p.y,
            anat.h() * c + s * p.x + c * p.y,
        )
    }

    /// World position of the OC joint, m (C7 at `(x, 0)`).
    #[inline]
    pub fn oc_world(&self, anat: &Anatomy) -> Vector2<f64> {
        Vector2::new(self.x - anat.l() * self.s_theta, anat.l() * self.c_theta)
    }

    /// World position of a head point, m.
    #[inline]
    pub fn point_world(&self, anat: &Anatomy, p: &HeadPoint) -> Vector2<f64> {
        self.oc_world(anat) + self.offset_from_oc(anat, p)
    }

    /// World position of the neck CoM, m.
    #[inline]
    pub fn neck_com_world(&self, anat: &Anatomy) -> Vector2<f64> {
        Vector2::new(
            self.x - 0.5 * anat.l() * self.s_theta,
            0.5 * anat.l() * self.c_theta,
        )
    }

    /// Linear-velocity Jacobian `J_v` of a head point (paper eq. 11):
    /// columns `∂r/∂θ`, `∂r/∂φ`, `∂r/∂x`. Each hinge column is the offset
    /// from its pivot turned by +90°; the slider column is `[1, 0]`, zero
    /// with a fixed torso.
    #[inline]
    pub fn point_jacobian(&self, anat: &Anatomy, p: &HeadPoint) -> Matrix2x3<f64> {
        let d = self.offset_from_oc(anat, p);
        // offset of the point from C7: oc − c7 + d
        let r = Vector2::new(
            -anat.l() * self.s_theta + d.x,
            anat.l() * self.c_theta + d.y,
        );
        let slide = match anat.torso() {
            Torso::Sliding => 1.0,
            Torso::Fixed => 0.0,
        };
        Matrix2x3::new(-r.y, -d.y, slide, r.x, d.x, 0.0)
    }
}

/// Angular-velocity Jacobian of the head, `J_w = [1, 1, 0]` (paper eq. 12):
/// the skull angle is `θ + φ`.
pub const ANGULAR_JACOBIAN: Vector3<f64> = Vector3::new(1.0, 1.0, 0.0);

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_jacobian(anat: &Anatomy, q: Configuration, p: &HeadPoint) -> Matrix2x3<f64> {
        let f = |q: Configuration| Pose::new(&q).point_world(anat, p);
        let e = 1e-6;
        let mut j = Matrix2x3::zeros();
        for k in 0..3 {
            let mut qp = q;
            let mut qm = q;
            match k {
                0 => {
                    qp.theta += e;
                    qm.theta -= e
                }
                1 => {
                    qp.phi += e;
                    qm.phi -= e
                }
                _ => {
                    qp.x += e;
                    qm.x -= e
                }
            }
            j.set_column(k, &((f(qp) - f(qm)) / (2.0 * e)));
        }
        j
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let anat = Anatomy::human();
        let q = Configuration {
            theta: 0.3,
            phi: -0.7,
            x: 0.1,
        };
        let p = HeadPoint { x: 0.08, y: -0.03 };
        let j = Pose::new(&q).point_jacobian(&anat, &p);
        let n = numeric_jacobian(&anat, q, &p);
        assert!((j - n).abs().max() < 1e-8, "{j} vs {n}");
    }

    #[test]
    fn jacobian_matches_paper_eq_11_in_polar_form() {
        let anat = Anatomy::human();
        let q = Configuration {
            theta: -0.4,
            phi: 0.9,
            x: 0.0,
        };
        let (rho, gamma) = (0.11, 1.2);
        let p = HeadPoint::from_polar(rho, gamma);
        let psi = q.theta + q.phi;
        let a = anat.h() * psi.cos() + rho * (psi + gamma).cos();
        let b = anat.h() * psi.sin() + rho * (psi + gamma).sin();
        let expected = Matrix2x3::new(
            -anat.l() * q.theta.cos() - a,
            -a,
            1.0,
            -anat.l() * q.theta.sin() - b,
            -b,
            0.0,
        );
        let j = Pose::new(&q).point_jacobian(&anat, &p);
        assert!((j - expected).abs().max() < 1e-14);
    }

    #[test]
    fn upright_com_is_straight_above_c7() {
        let anat = Anatomy::human();
        let r = Pose::new(&Configuration::default()).point_world(&anat, &HeadPoint::COM);
        assert_eq!(r, Vector2::new(0.0, 0.18));
    }

    #[test]
    fn polar_round_trip() {
        let p = HeadPoint::from_polar(0.1, -2.0);
        assert!((p.rho() - 0.1).abs() < 1e-15);
        assert!((p.gamma() + 2.0).abs() < 1e-14);
    }

    #[test]
    fn from_trig_equals_direct_trig() {
        let q = Configuration {
            theta: 0.37,
            phi: -1.1,
            x: 0.0,
        };
        let a = Pose::new(&q);
        let b = Pose::from_trig(a.s_theta, a.c_theta, a.s_phi, a.c_phi);
        assert!((a.s_psi - b.s_psi).abs() < 1e-15 && (a.c_psi - b.c_psi).abs() < 1e-15);
    }

    #[test]
    fn direction_normalises_and_rejects_zero() {
        let d = Direction::new(3.0, -4.0).unwrap();
        assert!((d.unit() - Vector2::new(0.6, -0.8)).norm() < 1e-15);
        assert!(Direction::new(0.0, 0.0).is_err());
        assert!(Direction::new(f64::NAN, 1.0).is_err());
        assert!(Direction::new(f64::INFINITY, 1.0).is_err());
        assert!(Direction::new(1e-320, 0.0).is_err());
    }
}
