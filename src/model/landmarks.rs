//! Named points fixed on the head, per preset, usable wherever a request
//! takes a `point`.

use super::{Anatomy, HeadPoint, Preset};

/// A named head point.
#[derive(Debug, Clone, PartialEq)]
pub struct Landmark {
    /// API name, e.g. `com`.
    pub name: &'static str,
    /// Head-frame position, m.
    pub point: HeadPoint,
    /// What the point is.
    pub description: &'static str,
}

/// Landmarks of a preset's head, for the given (possibly overridden)
/// anatomy. `com` and `oc` exist for every model.
pub fn landmarks(_preset: Preset, anat: &Anatomy) -> Vec<Landmark> {
    vec![
        Landmark {
            name: "com",
            point: HeadPoint::COM,
            description: "head centre of mass (head-frame origin)",
        },
        Landmark {
            name: "oc",
            point: HeadPoint {
                x: 0.0,
                y: -anat.h(),
            },
            description: "occipital condyles: the OC joint, h below the CoM along the head's y axis",
        },
    ]
}
