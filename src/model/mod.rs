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
pub use kinematics::{ANGULAR_JACOBIAN, Configuration, Direction, HeadPoint, Pose};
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
    #[error("the mass matrix is not positive definite for this anatomy")]
    Singular,
}

impl ModelError {
    /// One invalid field.
    pub fn invalid(field: &'static str, message: impl Into<String>) -> ModelError {
        ModelError::InvalidParameters(vec![(field, message.into())])
    }
}
