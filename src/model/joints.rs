//! Passive joint spring-dampers and the subjects of paper Table II.

use super::ModelError;
use super::shown;

/// Torsional spring-damper parameters of the two joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointParams {
    /// C7 stiffness `k_C7`, N·m/rad.
    pub k_c7: f64,
    /// OC stiffness `k_OC`, N·m/rad.
    pub k_oc: f64,
    /// C7 damping `b_C7`, N·m·s/rad.
    pub b_c7: f64,
    /// OC damping `b_OC`, N·m·s/rad.
    pub b_oc: f64,
}

impl JointParams {
    /// Validate: every value finite, non-negative and at most
    /// [`super::MAX_PARAMETER`]. `field` errors use the
    /// API names (`k_c7`, …).
    pub fn validated(self) -> Result<JointParams, ModelError> {
        let mut errors = Vec::new();
        for (field, v) in [
            ("k_c7", self.k_c7),
            ("k_oc", self.k_oc),
            ("b_c7", self.b_c7),
            ("b_oc", self.b_oc),
        ] {
            if !v.is_finite() {
                errors.push((field, "must be a finite number".to_string()));
            } else if v < 0.0 {
                errors.push((field, format!("must not be negative (got {})", shown(v))));
            } else if let Some(m) = super::too_large(v) {
                errors.push((field, m));
            }
        }
        if errors.is_empty() {
            Ok(self)
        } else {
            Err(ModelError::InvalidParameters(errors))
        }
    }

    /// Linear interpolation `p(a) = p0 + a (p1 − p0)` of every parameter
    /// (MODEL.md §2, partial muscle activation).
    pub fn lerp(&self, other: &JointParams, a: f64) -> JointParams {
        let f = |x: f64, y: f64| x + a * (y - x);
        JointParams {
            k_c7: f(self.k_c7, other.k_c7),
            k_oc: f(self.k_oc, other.k_oc),
            b_c7: f(self.b_c7, other.b_c7),
            b_oc: f(self.b_oc, other.b_oc),
        }
    }
}

/// One subject of paper Table II: relaxed and tensed joint fits with the
/// variance accounted for (VAF, %) of each fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subject {
    /// Subject number, 1–5.
    pub id: u8,
    /// Fit with minimal muscle activation.
    pub relaxed: JointParams,
    /// VAF of the relaxed fit, %.
    pub relaxed_vaf: f64,
    /// Fit with full co-contraction.
    pub tensed: JointParams,
    /// VAF of the tensed fit, %.
    pub tensed_vaf: f64,
}

impl Subject {
    /// Joint parameters at activation `a ∈ [0, 1]` (0 relaxed, 1 tensed).
    pub fn at(&self, activation: f64) -> Result<JointParams, ModelError> {
        if !(0.0..=1.0).contains(&activation) {
            return Err(ModelError::InvalidParameters(vec![(
                "activation",
                format!("must be within [0, 1] (got {})", shown(activation)),
            )]));
        }
        Ok(self.relaxed.lerp(&self.tensed, activation))
    }

    /// Subject `id` (1–5) of Table II.
    pub fn get(id: i64) -> Result<&'static Subject, ModelError> {
        usize::try_from(id)
            .ok()
            .and_then(|i| i.checked_sub(1))
            .and_then(|i| SUBJECTS.get(i))
            .ok_or_else(|| {
                ModelError::InvalidParameters(vec![(
                    "subject",
                    format!("must be 1 to 5 (got {id})"),
                )])
            })
    }
}

const fn jp(k_c7: f64, k_oc: f64, b_c7: f64, b_oc: f64) -> JointParams {
    JointParams {
        k_c7,
        k_oc,
        b_c7,
        b_oc,
    }
}

/// Paper Table II: fitted joint parameters of subjects 1–5 (k in N·m/rad,
/// b in N·m·s/rad) with the VAF of each fit.
pub const SUBJECTS: [Subject; 5] = [
    Subject {
        id: 1,
        relaxed: jp(0.051, 0.001, 1.941, 1.140),
        relaxed_vaf: 90.6,
        tensed: jp(26.11, 45.82, 2.303, 5.504),
        tensed_vaf: 89.3,
    },
    Subject {
        id: 2,
        relaxed: jp(1.197, 0.552, 1.471, 0.555),
        relaxed_vaf: 80.0,
        tensed: jp(20.28, 30.10, 2.854, 3.048),
        tensed_vaf: 89.0,
    },
    Subject {
        id: 3,
        relaxed: jp(1.696, 3.786, 2.234, 1.147),
        relaxed_vaf: 96.8,
        tensed: jp(13.89, 10.85, 2.072, 2.831),
        tensed_vaf: 96.7,
    },
    Subject {
        id: 4,
        relaxed: jp(0.025, 0.000, 2.059, 1.107),
        relaxed_vaf: 81.6,
        tensed: jp(27.15, 77.87, 1.597, 5.730),
        tensed_vaf: 86.9,
    },
    Subject {
        id: 5,
        relaxed: jp(4.703, 16.69, 2.813, 0.097),
        relaxed_vaf: 89.1,
        tensed: jp(20.96, 46.72, 3.52, 1.571),
        tensed_vaf: 93.7,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activation_interpolates_linearly() {
        let s = Subject::get(2).unwrap();
        assert_eq!(s.at(0.0).unwrap(), s.relaxed);
        assert_eq!(s.at(1.0).unwrap(), s.tensed);
        let half = s.at(0.5).unwrap();
        assert!((half.k_oc - (0.552 + 30.10) / 2.0).abs() < 1e-12);
        assert!(s.at(1.5).is_err());
        assert!(s.at(f64::NAN).is_err());
    }

    /// Joint values are held to `MAX_PARAMETER`, the bound itself taken.
    #[test]
    fn rejects_values_beyond_any_neck_naming_each_field() {
        let max = super::super::MAX_PARAMETER;
        let ok = jp(max, 0.0, max, 1.0);
        assert_eq!(ok.validated(), Ok(ok));
        let Err(ModelError::InvalidParameters(errs)) = jp(1e300, 1.0, 1.0, 2e9).validated() else {
            panic!("accepted a stiffness of 1e300");
        };
        let fields: Vec<_> = errs.iter().map(|e| e.0).collect();
        assert_eq!(fields, ["k_c7", "b_oc"]);
    }

    #[test]
    fn subjects_are_numbered_one_to_five() {
        for id in 1..=5 {
            assert_eq!(Subject::get(id).unwrap().id as i64, id);
        }
        assert!(Subject::get(0).is_err());
        assert!(Subject::get(6).is_err());
    }
}
