//! Anatomy of the linkage: masses, link lengths, inertias, torso mode and
//! gravity, with the paper's presets (Tables I and III).

use super::ModelError;
use super::shown;

/// How the torso (the base of the lower neck link) may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Torso {
    /// Horizontal prismatic slider: `q = [θ, φ, x]` (paper §II.A, human).
    Sliding,
    /// Fixed base: `q = [θ, φ]` (the perched woodpecker, paper §II.F).
    Fixed,
}

impl Torso {
    /// Number of generalized coordinates with this torso (3 or 2).
    pub fn dof(self) -> usize {
        match self {
            Torso::Sliding => 3,
            Torso::Fixed => 2,
        }
    }

    /// Lower-case name used in the API (`"sliding"`, `"fixed"`).
    pub fn name(self) -> &'static str {
        match self {
            Torso::Sliding => "sliding",
            Torso::Fixed => "fixed",
        }
    }
}

/// Built-in anatomies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// 50th-percentile adult male (paper Table I).
    Human,
    /// Woodpecker (paper Table III), perched: fixed torso.
    Woodpecker,
}

impl Preset {
    /// All presets, in the order the API lists them.
    pub const ALL: [Preset; 2] = [Preset::Human, Preset::Woodpecker];

    /// Lower-case name used in the API.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Human => "human",
            Preset::Woodpecker => "woodpecker",
        }
    }

    /// Parse an API name.
    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset's parameters.
    pub fn params(self) -> AnatomyParams {
        match self {
            // Paper Table I: m_H, m_N, h, H_zz from the 50th-percentile male
            // reference [28] of the paper; m_B, L, N_zz "estimated" there.
            Preset::Human => AnatomyParams {
                head_mass: 4.0,
                body_mass: 100.0,
                neck_mass: 1.2,
                lower_link_length: 0.12,
                upper_link_length: 0.06,
                head_inertia: 0.025,
                neck_inertia: 0.003,
                torso: Torso::Sliding,
                gravity: STANDARD_GRAVITY,
            },
            // Paper Table III (woodpecker). Neck mass and inertia are zero
            // there; the perched bird's torso is fixed.
            Preset::Woodpecker => AnatomyParams {
                head_mass: 0.009,
                body_mass: 0.06,
                neck_mass: 0.0,
                lower_link_length: 0.025,
                upper_link_length: 0.0108,
                head_inertia: 1.25e-4,
                neck_inertia: 0.0,
                torso: Torso::Fixed,
                gravity: STANDARD_GRAVITY,
            },
        }
    }
}

/// Gravitational acceleration used by the presets, m/s²: 9.81, the
/// customary rounding (neither the paper nor MODEL.md gives a value; the
/// oracle fixtures use the same). The metrics' g unit is the standard
/// 9.806 65 m/s² (`sim::metrics`), 0.035 % apart: the two are different
/// quantities (the field pulling the head, and the unit HIC is defined in).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Unchecked anatomy parameters, as a user or preset states them.
///
/// Convert with [`Anatomy::new`] to get a value the dynamics accept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnatomyParams {
    /// Head mass `m_H`, kg (> 0).
    pub head_mass: f64,
    /// Torso (body) mass `m_B`, kg (> 0); unused with a fixed torso.
    pub body_mass: f64,
    /// Neck (lower link) mass `m_N`, kg (≥ 0).
    pub neck_mass: f64,
    /// Lower link length `L`, C7 → OC, m (> 0).
    pub lower_link_length: f64,
    /// Upper link length `h`, OC → head CoM, m (> 0).
    pub upper_link_length: f64,
    /// Head moment of inertia about its CoM `H_zz`, kg·m² (> 0).
    pub head_inertia: f64,
    /// Neck moment of inertia about its CoM `N_zz`, kg·m² (≥ 0).
    pub neck_inertia: f64,
    /// Torso mode.
    pub torso: Torso,
    /// Gravitational acceleration `g`, m/s² (≥ 0; 0 switches gravity off).
    pub gravity: f64,
}

/// Validated anatomy: every mass, length and inertia finite and of the
/// right sign. The dynamics take only this type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anatomy {
    p: AnatomyParams,
}

impl Anatomy {
    /// Validate parameters. Head and body mass, link lengths and head
    /// inertia must be positive; neck mass and neck inertia may be zero (as
    /// for the woodpecker); gravity must be non-negative. All finite and at
    /// most [`super::MAX_PARAMETER`].
    pub fn new(p: AnatomyParams) -> Result<Anatomy, ModelError> {
        let positive = [
            ("head_mass", p.head_mass),
            ("body_mass", p.body_mass),
            ("lower_link_length", p.lower_link_length),
            ("upper_link_length", p.upper_link_length),
            ("head_inertia", p.head_inertia),
        ];
        let non_negative = [
            ("neck_mass", p.neck_mass),
            ("neck_inertia", p.neck_inertia),
            ("gravity", p.gravity),
        ];
        let mut errors = Vec::new();
        for (field, v) in positive {
            if !v.is_finite() {
                errors.push((field, "must be a finite number".to_string()));
            } else if v <= 0.0 {
                errors.push((field, format!("must be positive (got {})", shown(v))));
            } else if let Some(m) = super::too_large(v) {
                errors.push((field, m));
            }
        }
        for (field, v) in non_negative {
            if !v.is_finite() {
                errors.push((field, "must be a finite number".to_string()));
            } else if v < 0.0 {
                errors.push((field, format!("must not be negative (got {})", shown(v))));
            } else if let Some(m) = super::too_large(v) {
                errors.push((field, m));
            }
        }
        if errors.is_empty() {
            Ok(Anatomy { p })
        } else {
            Err(ModelError::InvalidParameters(errors))
        }
    }

    /// A preset's anatomy (always valid).
    pub fn preset(preset: Preset) -> Anatomy {
        Anatomy { p: preset.params() }
    }

    /// The 50th-percentile human male of paper Table I.
    pub fn human() -> Anatomy {
        Anatomy::preset(Preset::Human)
    }

    /// The woodpecker of paper Table III (fixed torso).
    pub fn woodpecker() -> Anatomy {
        Anatomy::preset(Preset::Woodpecker)
    }

    /// The validated parameters.
    pub fn params(&self) -> &AnatomyParams {
        &self.p
    }

    /// Head mass `m_H`, kg.
    pub fn m_h(&self) -> f64 {
        self.p.head_mass
    }
    /// Body (torso) mass `m_B`, kg.
    pub fn m_b(&self) -> f64 {
        self.p.body_mass
    }
    /// Neck mass `m_N`, kg.
    pub fn m_n(&self) -> f64 {
        self.p.neck_mass
    }
    /// Lower link length `L`, m.
    pub fn l(&self) -> f64 {
        self.p.lower_link_length
    }
    /// Upper link length `h`, m.
    pub fn h(&self) -> f64 {
        self.p.upper_link_length
    }
    /// Head inertia about its CoM `H_zz`, kg·m².
    pub fn h_zz(&self) -> f64 {
        self.p.head_inertia
    }
    /// Neck inertia about its CoM `N_zz`, kg·m².
    pub fn n_zz(&self) -> f64 {
        self.p.neck_inertia
    }
    /// Torso mode.
    pub fn torso(&self) -> Torso {
        self.p.torso
    }
    /// Gravity `g`, m/s².
    pub fn g(&self) -> f64 {
        self.p.gravity
    }
    /// Number of generalized coordinates (3 sliding, 2 fixed).
    pub fn dof(&self) -> usize {
        self.p.torso.dof()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid() {
        for p in Preset::ALL {
            assert!(Anatomy::new(p.params()).is_ok());
            assert_eq!(Preset::from_name(p.name()), Some(p));
        }
    }

    #[test]
    fn rejects_bad_values_naming_each_field() {
        let mut p = Preset::Human.params();
        p.head_mass = 0.0;
        p.upper_link_length = -1.0;
        p.neck_mass = f64::NAN;
        let Err(ModelError::InvalidParameters(errs)) = Anatomy::new(p) else {
            panic!("accepted invalid anatomy");
        };
        let fields: Vec<_> = errs.iter().map(|e| e.0).collect();
        assert_eq!(fields, ["head_mass", "upper_link_length", "neck_mass"]);
    }

    /// Every parameter is held to `MAX_PARAMETER` (1e300 overflowed the
    /// integration at its first step), the bound itself taken.
    #[test]
    fn rejects_values_beyond_any_linkage_naming_each_field() {
        let mut p = Preset::Human.params();
        p.head_mass = 1e300;
        p.neck_inertia = 1.0000001e9;
        p.gravity = super::super::MAX_PARAMETER;
        let Err(ModelError::InvalidParameters(errs)) = Anatomy::new(p) else {
            panic!("accepted a head of 1e300 kg");
        };
        let fields: Vec<_> = errs.iter().map(|e| e.0).collect();
        assert_eq!(fields, ["head_mass", "neck_inertia"]);
        assert!(
            errs[0].1.contains("1e300 is beyond any head–neck linkage"),
            "{errs:?}"
        );
    }

    #[test]
    fn zero_neck_is_allowed() {
        let mut p = Preset::Human.params();
        p.neck_mass = 0.0;
        p.neck_inertia = 0.0;
        assert!(Anatomy::new(p).is_ok());
    }
}
