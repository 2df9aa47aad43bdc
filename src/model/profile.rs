//! Head profiles: polylines fixed in the head frame (a face outline, a
//! beak, a helmet shell), their named landmarks, arc-length sampling, and
//! the contact vertex against a plane (paper Figs. 3, 4a, 6).

use nalgebra::Vector2;

use super::{Anatomy, Direction, HeadPoint, ModelError, Pose, Preset, check_coordinate};

/// Head CoM relative to the tragion (ear canal) in Frankfort-plane axes,
/// m: about 1 cm anterior and 3 cm superior. Beier et al. (1980), "Center
/// of gravity and moments of inertia of human heads" (IRCOBI), place the
/// CoM 2.2–4.3 cm above the Frankfort plane, within ±0.3 cm of the
/// mid-sagittal plane; the anterior offset of ≈1 cm from the tragion is the
/// usual figure of the same literature (Clauser et al. 1969; Walker et al.
/// 1973).
const HUMAN_COM_FROM_TRAGION: [f64; 2] = [0.010, 0.030];

/// The built-in human face outline, cm from the tragion in Frankfort-plane
/// axes (x anterior, y superior), vertex → forehead → face → chin → under
/// the chin, with the names of the landmark vertices.
///
/// Built from 50th-percentile adult male head dimensions (ANSUR, Gordon et
/// al. 1989: tragion–top of head ≈ 13.2 cm, menton–top of head ≈ 23.4 cm,
/// menton–sellion ≈ 12.4 cm, head length ≈ 19.7 cm) and standard facial
/// profile proportions for the anterior positions; every vertex is
/// approximate, ±1 cm. Forehead and chin are the soft-tissue outline; the
/// mid-face follows the bony facial plane (nasion → maxilla → incisors),
/// omitting the nose and the lips' protrusion, as the paper's skull
/// outline does: its plane contacts (Fig. 3) jump from chin to forehead,
/// and a facemask or face shield spans the nose and mouth.
///
/// The head frame's `y` axis (OC → CoM) is taken as the Frankfort
/// vertical; the true OC→CoM line tilts by a few degrees, inside the ±1 cm
/// budget over the face.
const HUMAN_FACE_CM: [([f64; 2], Option<&str>); 20] = [
    ([0.5, 13.2], Some("vertex")),
    ([3.5, 12.9], None),
    ([6.0, 11.8], None),
    ([8.0, 10.0], None),
    ([9.3, 7.5], Some("forehead")),
    ([10.0, 5.2], None),
    ([10.2, 3.6], Some("glabella")),
    ([9.8, 2.2], Some("nasion")),
    ([10.0, 0.3], None),
    ([9.9, -1.8], None),
    ([9.8, -3.4], None),
    ([9.9, -4.6], None),
    ([9.8, -5.6], Some("mouth")),
    ([9.8, -6.5], None),
    ([9.5, -7.4], None),
    ([10.3, -8.6], Some("chin")),
    ([9.4, -9.7], None),
    ([7.8, -10.2], Some("menton")),
    ([5.5, -9.8], None),
    ([3.5, -9.0], None),
];

/// The woodpecker beak outline in the head frame, m: forehead, upper
/// mandible, tip, lower mandible. The tip is 0.03 m from the head CoM along
/// the head's anterior axis (paper Table III, `L_beak` = 0.03 m).
const WOODPECKER_BEAK_M: [([f64; 2], Option<&str>); 7] = [
    ([-0.004, 0.013], None),
    ([0.005, 0.010], None),
    ([0.010, 0.006], None),
    ([0.030, 0.0], Some("beak_tip")),
    ([0.012, -0.004], None),
    ([0.005, -0.008], None),
    ([-0.004, -0.010], None),
];

/// The woodpecker's nominal pecking posture `(c7_deg, oc_deg)`.
///
/// Derivation (MODEL.md §2, §8; paper §II.G): the perched bird's body
/// lies along the vertical trunk and the strike is horizontal. The paper
/// gives the beak's angle at contact as "roughly 79 degrees" (from its
/// ref. \[37\]); read as the angle between the beak and the vertical trunk,
/// the beak points 11° below horizontal, so with the beak along the head's
/// anterior axis the skull angle is `θ + φ = −11°`. (Read instead as 79°
/// below horizontal, `θ + φ = −79°`, the horizontal force at the tip has
/// nearly its largest moment arm about the CoM, and the FRA there sits at
/// the median of the ±20° map, contradicting the paper's finding that the
/// nominal posture is near the FRA minimum; `docs/` and the sweep tests
/// show both.) The paper does not give the split between the joints; the
/// lower link is taken leaning back 30° from vertical (`θ = 30°`), hence
/// `φ = −41°`. This split is an assumption, stated wherever it is used.
pub const WOODPECKER_NOMINAL_DEG: (f64, f64) = (30.0, -41.0);

/// Built-in profiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuiltinProfile {
    /// Mid-sagittal human face, vertex to under the chin.
    HumanFace,
    /// Woodpecker beak.
    WoodpeckerBeak,
}

impl BuiltinProfile {
    /// All built-in profiles.
    pub const ALL: [BuiltinProfile; 2] =
        [BuiltinProfile::HumanFace, BuiltinProfile::WoodpeckerBeak];

    /// API name.
    pub fn name(self) -> &'static str {
        match self {
            BuiltinProfile::HumanFace => "human_face",
            BuiltinProfile::WoodpeckerBeak => "woodpecker_beak",
        }
    }

    /// Parse an API name.
    pub fn from_name(name: &str) -> Option<BuiltinProfile> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The default profile of a preset.
    pub fn of_preset(preset: Preset) -> BuiltinProfile {
        match preset {
            Preset::Human => BuiltinProfile::HumanFace,
            Preset::Woodpecker => BuiltinProfile::WoodpeckerBeak,
        }
    }

    /// Vertices (head frame, m) with their landmark names.
    fn vertices(self) -> Vec<(HeadPoint, Option<&'static str>)> {
        match self {
            BuiltinProfile::HumanFace => HUMAN_FACE_CM
                .iter()
                .map(|(p, n)| {
                    (
                        HeadPoint {
                            x: p[0] / 100.0 - HUMAN_COM_FROM_TRAGION[0],
                            y: p[1] / 100.0 - HUMAN_COM_FROM_TRAGION[1],
                        },
                        *n,
                    )
                })
                .collect(),
            BuiltinProfile::WoodpeckerBeak => WOODPECKER_BEAK_M
                .iter()
                .map(|(p, n)| (HeadPoint { x: p[0], y: p[1] }, *n))
                .collect(),
        }
    }

    /// The profile.
    pub fn profile(self) -> Profile {
        Profile {
            vertices: self.vertices().into_iter().map(|v| v.0).collect(),
        }
    }

    /// Source of the geometry.
    pub fn source(self) -> &'static str {
        match self {
            BuiltinProfile::HumanFace => {
                "50th-percentile male head dimensions (ANSUR, Gordon et al. 1989) with standard facial \
                 proportions, CoM 1 cm anterior and 3 cm superior to the tragion (Beier et al. 1980); ±1 cm; \
                 mid-face on the bony facial plane (nose and lips omitted)"
            }
            BuiltinProfile::WoodpeckerBeak => {
                "beak tip 0.03 m anterior of the head CoM (paper Table III)"
            }
        }
    }
}

/// A polyline fixed in the head frame: at least two vertices, all finite,
/// of positive length.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    vertices: Vec<HeadPoint>,
}

/// Most vertices a user profile may have.
pub const MAX_PROFILE_VERTICES: usize = 10_000;

impl Profile {
    /// Validate a user polyline. Errors name `profile` (with the vertex
    /// index in the message).
    pub fn new(vertices: Vec<HeadPoint>) -> Result<Profile, ModelError> {
        if vertices.len() < 2 {
            return Err(ModelError::invalid("profile", "needs at least 2 vertices"));
        }
        if vertices.len() > MAX_PROFILE_VERTICES {
            return Err(ModelError::invalid(
                "profile",
                format!(
                    "has {} vertices; at most {MAX_PROFILE_VERTICES}",
                    vertices.len()
                ),
            ));
        }
        if let Some(i) = vertices
            .iter()
            .position(|v| !v.x.is_finite() || !v.y.is_finite())
        {
            return Err(ModelError::invalid(
                "profile",
                format!("vertex {i} is not finite"),
            ));
        }
        for (i, v) in vertices.iter().enumerate() {
            for (axis, c) in [("x", v.x), ("y", v.y)] {
                if let Err(why) = check_coordinate(c) {
                    return Err(ModelError::invalid(
                        "profile",
                        format!("vertex {i} {axis} {why}"),
                    ));
                }
            }
        }
        let p = Profile { vertices };
        let len = p.length();
        if len <= 0.0 || !len.is_finite() {
            return Err(ModelError::invalid(
                "profile",
                "is degenerate: all vertices coincide (zero length)",
            ));
        }
        Ok(p)
    }

    /// Vertices, head frame, m.
    pub fn vertices(&self) -> &[HeadPoint] {
        &self.vertices
    }

    /// Vertices in the world frame in posture `pose`, m, as `[x, y]`
    /// (for drawing the outline).
    pub fn world_outline(&self, anat: &Anatomy, pose: &Pose) -> Vec<[f64; 2]> {
        self.vertices
            .iter()
            .map(|v| {
                let w = pose.point_world(anat, v);
                [w.x, w.y]
            })
            .collect()
    }

    /// Total arc length, m.
    pub fn length(&self) -> f64 {
        self.segments().sum()
    }

    /// Lengths of the segments between consecutive vertices, m, in order:
    /// [`length`](Self::length), [`vertex_arcs`](Self::vertex_arcs) and
    /// [`resample`](Self::resample) all sum these, so they agree to the
    /// bit.
    fn segments(&self) -> impl Iterator<Item = f64> + '_ {
        self.vertices
            .windows(2)
            .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
    }

    /// Arc lengths from the first vertex of [`resample`](Self::resample)'s
    /// `n` points, m: `i · L / (n − 1)` (`n = 1`: `L / 2`).
    pub fn sample_arcs(&self, n: usize) -> Vec<f64> {
        let total = self.length();
        (0..n)
            .map(|i| {
                if n == 1 {
                    0.5 * total
                } else {
                    total * i as f64 / (n - 1) as f64
                }
            })
            .collect()
    }

    /// Arc lengths of the vertices from the first, m.
    pub fn vertex_arcs(&self) -> Vec<f64> {
        let mut s = 0.0;
        std::iter::once(0.0)
            .chain(self.segments().map(|d| {
                s += d;
                s
            }))
            .collect()
    }

    /// `n ≥ 2` points equally spaced along the arc length, both ends
    /// included (`n = 1`: the arc-length midpoint), at
    /// [`sample_arcs`](Self::sample_arcs).
    pub fn resample(&self, n: usize) -> Vec<HeadPoint> {
        let seg: Vec<f64> = self.segments().collect();
        let mut out = Vec::with_capacity(n);
        let mut k = 0;
        let mut start = 0.0;
        for s in self.sample_arcs(n) {
            while k + 1 < seg.len() && start + seg[k] < s {
                start += seg[k];
                k += 1;
            }
            let t = if seg[k] > 0.0 {
                ((s - start) / seg[k]).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a, b) = (self.vertices[k], self.vertices[k + 1]);
            out.push(HeadPoint {
                x: a.x + t * (b.x - a.x),
                y: a.y + t * (b.y - a.y),
            });
        }
        out
    }

    /// Index of the vertex deepest toward a plane with unit normal `n`
    /// (pointing from the plane toward the head): the minimum of
    /// `p_world · n`, the first such vertex on ties (API.md). Only the
    /// skull angle matters: `p_world · n = const + p · R(−ψ) n`.
    #[inline]
    pub fn contact_index(&self, pose: &Pose, n: &Direction) -> usize {
        let n = n.unit();
        let m = Vector2::new(
            pose.c_psi * n.x + pose.s_psi * n.y,
            -pose.s_psi * n.x + pose.c_psi * n.y,
        );
        let mut best = 0;
        let mut best_v = f64::INFINITY;
        for (i, v) in self.vertices.iter().enumerate() {
            let d = v.x * m.x + v.y * m.y;
            if d < best_v {
                best_v = d;
                best = i;
            }
        }
        best
    }
}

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

fn describe(name: &str) -> &'static str {
    match name {
        "vertex" => "top of the head (human_face vertex)",
        "forehead" => "mid-forehead, near metopion (human_face vertex)",
        "glabella" => "most prominent point between the brows (human_face vertex)",
        "nasion" => "root of the nose (human_face vertex)",
        "mouth" => "lips, near stomion (human_face vertex)",
        "chin" => "most anterior point of the chin, pogonion (human_face vertex)",
        "menton" => "lowest point of the chin (human_face vertex)",
        "beak_tip" => "tip of the beak, 0.03 m anterior of the head CoM (woodpecker_beak vertex)",
        _ => "profile vertex",
    }
}

/// Landmarks of a preset's head for the given (possibly overridden)
/// anatomy: `com` and `oc` for every model, and the named vertices of the
/// preset's built-in profile.
pub fn landmarks(preset: Preset, anat: &Anatomy) -> Vec<Landmark> {
    let mut out = vec![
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
    ];
    for (p, name) in BuiltinProfile::of_preset(preset).vertices() {
        if let Some(name) = name {
            out.push(Landmark {
                name,
                point: p,
                description: describe(name),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Configuration;

    #[test]
    fn builtins_are_valid_and_the_beak_tip_is_3_cm_out() {
        for b in BuiltinProfile::ALL {
            assert!(Profile::new(b.profile().vertices().to_vec()).is_ok());
        }
        let tip = landmarks(Preset::Woodpecker, &Anatomy::woodpecker())
            .into_iter()
            .find(|l| l.name == "beak_tip")
            .unwrap();
        assert!((tip.point.rho() - 0.03).abs() < 1e-15);
    }

    #[test]
    fn human_face_spans_a_plausible_head() {
        let p = BuiltinProfile::HumanFace.profile();
        let ys: Vec<f64> = p.vertices().iter().map(|v| v.y).collect();
        let top = ys.iter().cloned().fold(f64::MIN, f64::max);
        let bottom = ys.iter().cloned().fold(f64::MAX, f64::min);
        // menton to vertex ≈ 23.4 cm (ANSUR 50th-percentile male).
        assert!(((top - bottom) - 0.234).abs() < 0.01, "{}", top - bottom);
    }

    #[test]
    fn rejects_degenerate_profiles() {
        assert!(Profile::new(vec![]).is_err());
        assert!(Profile::new(vec![HeadPoint::COM]).is_err());
        assert!(Profile::new(vec![HeadPoint::COM, HeadPoint::COM]).is_err());
        assert!(
            Profile::new(vec![
                HeadPoint::COM,
                HeadPoint {
                    x: f64::NAN,
                    y: 0.0
                }
            ])
            .is_err()
        );
    }

    #[test]
    fn resampling_is_equally_spaced_and_keeps_the_ends() {
        let p = Profile::new(vec![
            HeadPoint { x: 0.0, y: 0.0 },
            HeadPoint { x: 1.0, y: 0.0 },
            HeadPoint { x: 1.0, y: 2.0 },
        ])
        .unwrap();
        let s = p.resample(4);
        assert_eq!(s[0], HeadPoint { x: 0.0, y: 0.0 });
        assert_eq!(s[1], HeadPoint { x: 1.0, y: 0.0 });
        assert_eq!(s[3], HeadPoint { x: 1.0, y: 2.0 });
        assert!((s[2].y - 1.0).abs() < 1e-15);
        assert_eq!(p.resample(1)[0], HeadPoint { x: 1.0, y: 0.5 });
        assert_eq!(p.sample_arcs(4), vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(p.sample_arcs(1), vec![1.5]);
        assert_eq!(p.vertex_arcs(), vec![0.0, 1.0, 3.0]);
    }

    #[test]
    fn contact_is_the_vertex_deepest_toward_the_plane() {
        let anat = Anatomy::human();
        let face = BuiltinProfile::HumanFace.profile();
        let n = Direction::new(-1.0, 0.0).unwrap();
        for (c7, oc) in [(0.0, 0.0), (10.0, -10.0), (-10.0, 10.0), (20.0, 15.0)] {
            let pose = Pose::new(&Configuration::from_degrees(c7, oc));
            let i = face.contact_index(&pose, &n);
            let brute = face
                .vertices()
                .iter()
                .map(|v| pose.point_world(&anat, v).dot(&n.unit()))
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (k, d)| if d < b.1 { (k, d) } else { b },
                );
            assert_eq!(i, brute.0);
        }
    }
}
