//! FRA along a head profile in one posture (paper Fig. 4a).

use crate::model::{
    Admittance, Anatomy, Configuration, Direction, HeadPoint, ModelError, Profile, admittance,
};

/// One point of a scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPoint {
    /// Head-frame position, m.
    pub head: HeadPoint,
    /// Arc length from the profile's first vertex, m.
    pub arc_length: f64,
    /// Admittances there.
    pub admittance: Admittance,
}

/// A scan with the location of the minimum |FRA|.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// Points in profile order.
    pub points: Vec<ScanPoint>,
    /// Index of the point with the smallest |FRA| (first on ties).
    pub min_abs_fra: usize,
    /// Index of the point with the largest |FRA|.
    pub max_abs_fra: usize,
}

/// Admittance at the profile's vertices (`samples = None`) or at
/// `samples` points equally spaced along its arc length.
pub fn scan(
    anat: &Anatomy,
    q: &Configuration,
    profile: &Profile,
    u: &Direction,
    samples: Option<usize>,
) -> Result<Scan, ModelError> {
    // Arc lengths along the profile itself: summing chords between the
    // samples would cut its corners (and gave 0 for a single sample).
    let (pts, arcs): (Vec<HeadPoint>, Vec<f64>) = match samples {
        Some(n) => (profile.resample(n), profile.sample_arcs(n)),
        None => (profile.vertices().to_vec(), profile.vertex_arcs()),
    };
    let mut points = Vec::with_capacity(pts.len());
    for (p, s) in pts.iter().zip(arcs) {
        points.push(ScanPoint {
            head: *p,
            arc_length: s,
            admittance: admittance(anat, q, p, u)?,
        });
    }
    let abs = |i: usize| points[i].admittance.fra.abs();
    let mut min_abs_fra = 0;
    let mut max_abs_fra = 0;
    for i in 0..points.len() {
        if abs(i) < abs(min_abs_fra) {
            min_abs_fra = i;
        }
        if abs(i) > abs(max_abs_fra) {
            max_abs_fra = i;
        }
    }
    Ok(Scan {
        points,
        min_abs_fra,
        max_abs_fra,
    })
}
