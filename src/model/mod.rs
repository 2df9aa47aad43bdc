//! The head–neck linkage model: anatomy, joints, kinematics, dynamics and
//! admittances (MODEL.md §1–4). Plain functions on plain types; nothing here
//! knows about HTTP, async runtimes or storage.

mod admittance;
mod anatomy;
pub mod dynamics;
mod joints;
mod kinematics;
mod profile;

pub use admittance::{
    Admittance, PointAdmittance, admittance, admittance_at_pose, point_admittance,
};
pub use anatomy::{Anatomy, AnatomyParams, Preset, STANDARD_GRAVITY, Torso};
pub use joints::{JointParams, SUBJECTS, Subject};
pub use kinematics::{
    ANGULAR_JACOBIAN, Configuration, Direction, HeadPoint, MAX_POINT_COORDINATE, Pose,
    check_coordinate,
};
pub use profile::{
    BuiltinProfile, Landmark, MAX_PROFILE_VERTICES, Profile, WOODPECKER_NOMINAL_DEG, landmarks,
};

/// Errors of the model layer. Field names are the API's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// One or more parameters are out of their domain: `(field, message)`.
    #[error("invalid parameters: {}", .0.iter().map(|(f, m)| format!("{f} {m}")).collect::<Vec<_>>().join("; "))]
    InvalidParameters(Vec<(&'static str, String)>),
    /// The mass matrix is not positive definite (numerically degenerate
    /// anatomy, e.g. masses spanning more than ~16 orders of magnitude).
    #[error(
        "the mass matrix is not positive definite for this anatomy: the model's masses, lengths or inertias are degenerate or large enough to overflow"
    )]
    Singular,
}

impl ModelError {
    /// One invalid field.
    pub fn invalid(field: &'static str, message: impl Into<String>) -> ModelError {
        ModelError::InvalidParameters(vec![(field, message.into())])
    }
}

/// Largest magnitude of any model or joint parameter, in its SI unit
/// (kg, m, kg·m², m/s², N·m/rad, N·m·s/rad): orders of magnitude beyond any
/// head–neck linkage (the human preset's largest value is its 100 kg torso;
/// paper Table II's stiffest joint is 78 N·m/rad), so a larger value is a
/// unit or typing error. Far above it the arithmetic overflows: a head
/// mass or a C7 stiffness of 1e300 failed the integration at its first
/// step, where 1e9 and 1e10 simulate.
pub const MAX_PARAMETER: f64 = 1e9;

/// The message for a parameter over [`MAX_PARAMETER`], or `None`.
pub(crate) fn too_large(v: f64) -> Option<String> {
    (v.abs() > MAX_PARAMETER).then(|| {
        format!(
            "{} is beyond any head–neck linkage: at most 1e9 in SI units (kg, m, kg·m², m/s², N·m/rad, N·m·s/rad)",
            shown(v)
        )
    })
}

/// A number for a message: plain decimals where they are short, scientific
/// notation otherwise. Rust's `{}` prints an `f64` in full decimals, so a
/// request's `1e300` would come back as 301 digits and a step size that
/// collapsed at `t = 1.5e-94` s with 93 zeros.
pub fn shown(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-6..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::shown;

    #[test]
    fn numbers_in_messages_stay_short() {
        for (v, s) in [
            (0.0, "0"),
            (0.05, "0.05"),
            (-116.0, "-116"),
            (93.0, "93"),
            (1e-6, "0.000001"),
            (123_456_789.0, "123456789"),
            (1e9, "1e9"),
            (-1e300, "-1e300"),
            (1.4949526321425898e-94, "1.4949526321425898e-94"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(shown(v), s);
        }
    }
}
