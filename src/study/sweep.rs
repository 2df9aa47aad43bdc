//! FRA, FLA and ratio over a grid of C7 × OC angles (paper Figs. 3, 6).
//!
//! The kernel is parallel over rows (C7 angles) with rayon. Sines and
//! cosines of every grid angle are computed once per request; each cell
//! builds its pose by angle addition, so the inner loop has no
//! trigonometric calls and no allocation. Every cell is computed by the
//! same sequential code whatever the pool size, so results are bitwise
//! identical for any thread count.

use rayon::prelude::*;

use crate::model::{Anatomy, Direction, HeadPoint, Pose, Profile, Torso};

/// An inclusive range of angles: `steps` points from `from` to `to`, ends
/// included (`steps = 1`: just `from`). Degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleRange {
    /// First angle, degrees.
    pub from: f64,
    /// Last angle, degrees (may be below `from`: the grid then descends).
    pub to: f64,
    /// Number of points, ≥ 1.
    pub steps: usize,
}

impl AngleRange {
    /// The `i`-th angle, degrees.
    #[inline]
    pub fn at(&self, i: usize) -> f64 {
        if self.steps <= 1 {
            self.from
        } else if i + 1 == self.steps {
            self.to
        } else {
            self.from + (self.to - self.from) * (i as f64 / (self.steps - 1) as f64)
        }
    }

    /// All angles, degrees.
    pub fn values(&self) -> Vec<f64> {
        (0..self.steps).map(|i| self.at(i)).collect()
    }
}

/// Where the force acts in each cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Contact {
    /// A fixed head point.
    Point(HeadPoint),
    /// The profile vertex deepest toward a plane with unit normal `normal`
    /// (from the plane toward the head).
    Plane {
        /// Plane normal.
        normal: Direction,
        /// Candidate contact points.
        profile: Profile,
    },
}

/// A sweep request in domain terms.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// Model.
    pub anatomy: Anatomy,
    /// C7 angles (rows).
    pub c7: AngleRange,
    /// OC angles (columns).
    pub oc: AngleRange,
    /// Point or plane contact.
    pub contact: Contact,
    /// Force direction; with plane contact `None` means the plane normal.
    pub direction: Direction,
}

/// Grids of a sweep, row-major `[c7][oc]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepGrids {
    /// Rows: C7 angles, degrees.
    pub c7_deg: Vec<f64>,
    /// Columns: OC angles, degrees.
    pub oc_deg: Vec<f64>,
    /// FRA, rad/s² per N.
    pub fra: Vec<f64>,
    /// FLA, m/s² per N.
    pub fla: Vec<f64>,
    /// `|FRA|/FLA`, rad/m; NaN where FLA = 0.
    pub ratio: Vec<f64>,
    /// Plane mode: the contact vertex index of each cell.
    pub contact: Option<Vec<u32>>,
}

/// A grid cell's location and value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// C7 angle, degrees.
    pub c7_deg: f64,
    /// OC angle, degrees.
    pub oc_deg: f64,
    /// The value there.
    pub value: f64,
    /// Row index.
    pub row: usize,
    /// Column index.
    pub col: usize,
}

/// Summary of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepSummary {
    /// Minimum |FRA| (the value reported is the signed FRA there).
    pub min_abs_fra: Extremum,
    /// Maximum |FRA| (signed FRA).
    pub max_abs_fra: Extremum,
    /// Maximum ratio, rad/m (`None` if every cell has FLA = 0).
    pub max_ratio: Option<Extremum>,
}

/// Failure of a sweep.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The mass matrix was not positive definite in some cell.
    #[error(
        "the mass matrix is not positive definite at C7 {c7_deg}°, OC {oc_deg}°: the model's masses, lengths or inertias are degenerate or large enough to overflow"
    )]
    Singular {
        /// Where.
        c7_deg: f64,
        /// Where.
        oc_deg: f64,
    },
    /// Cancelled by the caller.
    #[error("cancelled")]
    Cancelled,
}

/// Evaluate a sweep on the current rayon pool. `cancel` is polled once
/// per row.
pub fn sweep(
    spec: &SweepSpec,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<SweepGrids, SweepError> {
    sweep_rows(spec, 0..spec.c7.steps, cancel)
}

/// The rows `rows` (C7 indices) of a sweep: the same cells, bit for bit,
/// as the whole sweep has there. Lets a background job run a large grid in
/// blocks, reporting progress between them.
pub fn sweep_rows(
    spec: &SweepSpec,
    rows: std::ops::Range<usize>,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<SweepGrids, SweepError> {
    let rows = rows.start.min(spec.c7.steps)..rows.end.min(spec.c7.steps);
    let (nr, nc) = (rows.len(), spec.oc.steps);
    let c7_deg: Vec<f64> = rows.map(|i| spec.c7.at(i)).collect();
    let oc_deg = spec.oc.values();
    let row_trig: Vec<(f64, f64)> = c7_deg.iter().map(|d| d.to_radians().sin_cos()).collect();
    let col_trig: Vec<(f64, f64)> = oc_deg.iter().map(|d| d.to_radians().sin_cos()).collect();
    let mut fra = vec![0.0; nr * nc];
    let mut fla = vec![0.0; nr * nc];
    let mut ratio = vec![0.0; nr * nc];
    let plane = matches!(spec.contact, Contact::Plane { .. });
    let mut contact = vec![0u32; if plane { nr * nc } else { 0 }];
    let contact_rows: Vec<&mut [u32]> = if plane {
        contact.chunks_mut(nc).collect()
    } else {
        (0..nr).map(|_| &mut [][..]).collect()
    };
    let kernel = Kernel::new(&spec.anatomy, &col_trig);
    let u = spec.direction.unit();
    fra.par_chunks_mut(nc)
        .zip(fla.par_chunks_mut(nc))
        .zip(ratio.par_chunks_mut(nc))
        .zip(contact_rows.into_par_iter())
        .enumerate()
        .try_for_each(|(i, (((fra_r, fla_r), ratio_r), contact_r))| {
            if cancel() {
                return Err(SweepError::Cancelled);
            }
            let (st, ct) = row_trig[i];
            for j in 0..nc {
                let (sp, cp) = col_trig[j];
                let point = match &spec.contact {
                    Contact::Point(p) => *p,
                    Contact::Plane { normal, profile } => {
                        let k = profile.contact_index(&Pose::from_trig(st, ct, sp, cp), normal);
                        contact_r[j] = k as u32;
                        profile.vertices()[k]
                    }
                };
                let (f, l) =
                    kernel
                        .cell(j, st, ct, &point, u.x, u.y)
                        .ok_or(SweepError::Singular {
                            c7_deg: c7_deg[i],
                            oc_deg: oc_deg[j],
                        })?;
                fra_r[j] = f;
                fla_r[j] = l;
                ratio_r[j] = if l > 0.0 { f.abs() / l } else { f64::NAN };
            }
            Ok(())
        })?;
    Ok(SweepGrids {
        c7_deg,
        oc_deg,
        fra,
        fla,
        ratio,
        contact: plane.then_some(contact),
    })
}

/// Per-column terms of the mass matrix and its `LDLᵀ` factor: `M11`,
/// `M12` and hence `d1`, `l21`, `d2` depend on the OC angle only.
#[derive(Debug, Clone, Copy)]
struct Column {
    s_phi: f64,
    c_phi: f64,
    m12: f64,
    inv_d1: f64,
    l21: f64,
    d2: f64,
    inv_d2: f64,
}

/// The sweep's cell kernel: the FRA and FLA of MODEL.md §4 with the
/// `LDLᵀ` solve unrolled, the column terms precomputed, one division and
/// one square root per cell. Agrees with [`crate::model::admittance`] to
/// round-off (tested to 1e-12 relative).
struct Kernel {
    cols: Vec<Column>,
    l: f64,
    h: f64,
    m_h: f64,
    m_n: f64,
    m33: f64,
    slide: f64,
}

impl Kernel {
    fn new(anat: &Anatomy, col_trig: &[(f64, f64)]) -> Kernel {
        let (m_h, m_n, l, h) = (anat.m_h(), anat.m_n(), anat.l(), anat.h());
        let m22 = anat.h_zz() + m_h * h * h;
        let cols = col_trig
            .iter()
            .map(|&(s_phi, c_phi)| {
                let hl_c = m_h * h * l * c_phi;
                let m11 = anat.h_zz()
                    + anat.n_zz()
                    + m_h * (h * h + l * l)
                    + 2.0 * hl_c
                    + 0.25 * m_n * l * l;
                let m12 = m22 + hl_c;
                let inv_d1 = 1.0 / m11;
                let l21 = m12 * inv_d1;
                let d2 = m22 - l21 * m12;
                Column {
                    s_phi,
                    c_phi,
                    m12,
                    inv_d1,
                    l21,
                    d2,
                    inv_d2: 1.0 / d2,
                }
            })
            .collect();
        let sliding = anat.torso() == Torso::Sliding;
        Kernel {
            cols,
            l,
            h,
            m_h,
            m_n,
            m33: if sliding { m_h + anat.m_b() + m_n } else { 1.0 },
            slide: if sliding { 1.0 } else { 0.0 },
        }
    }

    /// `(FRA, FLA)` at column `j`, C7 trig `(st, ct)`, head point `p`,
    /// unit direction `(ux, uy)`. `None` if `M` is not positive definite.
    #[inline(always)]
    fn cell(
        &self,
        j: usize,
        st: f64,
        ct: f64,
        p: &HeadPoint,
        ux: f64,
        uy: f64,
    ) -> Option<(f64, f64)> {
        let c = &self.cols[j];
        let s_psi = st * c.c_phi + ct * c.s_phi;
        let c_psi = ct * c.c_phi - st * c.s_phi;
        // Mass-matrix column 3 (zero with a fixed torso) and its factor.
        let (m13, m23) = (
            self.slide
                * (-self.m_h * (self.l * ct + self.h * c_psi) - 0.5 * self.m_n * self.l * ct),
            self.slide * (-self.m_h * self.h * c_psi),
        );
        let l31 = m13 * c.inv_d1;
        let l32 = (m23 - l31 * c.m12) * c.inv_d2;
        let d3 = self.m33 - l31 * m13 - l32 * l32 * c.d2;
        let inv_d3 = 1.0 / d3;
        if d3.is_nan() || d3 <= 0.0 || !inv_d3.is_finite() || c.d2.is_nan() || c.d2 <= 0.0 {
            return None;
        }
        // Point offset from OC, from C7; Jacobian rows.
        let dx = -self.h * s_psi + c_psi * p.x - s_psi * p.y;
        let dy = self.h * c_psi + s_psi * p.x + c_psi * p.y;
        let rx = -self.l * st + dx;
        let ry = self.l * ct + dy;
        // Forward substitution with the unit factor.
        let w2 = 1.0 - c.l21;
        let w3 = -l31 - l32 * w2;
        let a1 = -ry;
        let a2 = -dy - c.l21 * a1;
        let a3 = self.slide - l31 * a1 - l32 * a2;
        let b1 = rx;
        let b2 = dx - c.l21 * b1;
        let b3 = -l31 * b1 - l32 * b2;
        let (i1, i2, i3) = (c.inv_d1, c.inv_d2, inv_d3);
        let lvw_x = a1 * i1 + a2 * w2 * i2 + a3 * w3 * i3;
        let lvw_y = b1 * i1 + b2 * w2 * i2 + b3 * w3 * i3;
        let fra = ux * lvw_x + uy * lvw_y;
        let (z1, z2, z3) = (ux * a1 + uy * b1, ux * a2 + uy * b2, ux * a3 + uy * b3);
        let ex = a1 * z1 * i1 + a2 * z2 * i2 + a3 * z3 * i3;
        let ey = b1 * z1 * i1 + b2 * z2 * i2 + b3 * z3 * i3;
        Some((fra, (ex * ex + ey * ey).sqrt()))
    }
}

impl SweepGrids {
    /// Min/max |FRA| and max ratio with their configurations (first cell
    /// in row-major order on ties).
    pub fn summary(&self) -> SweepSummary {
        let nc = self.oc_deg.len();
        let at = |k: usize, value: f64| Extremum {
            c7_deg: self.c7_deg[k / nc],
            oc_deg: self.oc_deg[k % nc],
            value,
            row: k / nc,
            col: k % nc,
        };
        let (mut kmin, mut kmax) = (0, 0);
        let mut kr: Option<usize> = None;
        for k in 0..self.fra.len() {
            if self.fra[k].abs() < self.fra[kmin].abs() {
                kmin = k;
            }
            if self.fra[k].abs() > self.fra[kmax].abs() {
                kmax = k;
            }
            let r = self.ratio[k];
            if !r.is_nan() && kr.is_none_or(|b| r > self.ratio[b]) {
                kr = Some(k);
            }
        }
        SweepSummary {
            min_abs_fra: at(kmin, self.fra[kmin]),
            max_abs_fra: at(kmax, self.fra[kmax]),
            max_ratio: kr.map(|k| at(k, self.ratio[k])),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BuiltinProfile, Configuration, admittance};

    fn spec(contact: Contact) -> SweepSpec {
        SweepSpec {
            anatomy: Anatomy::human(),
            c7: AngleRange {
                from: -10.0,
                to: 10.0,
                steps: 21,
            },
            oc: AngleRange {
                from: -10.0,
                to: 10.0,
                steps: 17,
            },
            contact,
            direction: Direction::BACKWARD,
        }
    }

    #[test]
    fn ranges_include_both_ends() {
        let r = AngleRange {
            from: -20.0,
            to: 20.0,
            steps: 5,
        };
        assert_eq!(r.values(), vec![-20.0, -10.0, 0.0, 10.0, 20.0]);
        assert_eq!(
            AngleRange {
                from: 3.0,
                to: 9.0,
                steps: 1
            }
            .values(),
            vec![3.0]
        );
        assert_eq!(
            AngleRange {
                from: 5.0,
                to: -5.0,
                steps: 3
            }
            .values(),
            vec![5.0, 0.0, -5.0]
        );
    }

    #[test]
    fn point_grid_equals_single_evaluations() {
        let p = HeadPoint { x: 0.09, y: -0.1 };
        // Sliding (human) and fixed (woodpecker) torso, two directions.
        for (anatomy, u) in [
            (Anatomy::human(), Direction::BACKWARD),
            (Anatomy::woodpecker(), Direction::new(-0.3, 1.0).unwrap()),
        ] {
            let s = SweepSpec {
                anatomy,
                direction: u,
                ..spec(Contact::Point(p))
            };
            let g = sweep(&s, &|| false).unwrap();
            for (i, c7) in g.c7_deg.iter().enumerate() {
                for (j, oc) in g.oc_deg.iter().enumerate() {
                    let a = admittance(
                        &s.anatomy,
                        &Configuration::from_degrees(*c7, *oc),
                        &p,
                        &s.direction,
                    )
                    .unwrap();
                    let k = i * g.oc_deg.len() + j;
                    // Unrolled kernel and angle addition vs the general
                    // path: round-off only.
                    assert!(
                        (g.fra[k] - a.fra).abs() <= 1e-12 * a.fra.abs().max(1e-3),
                        "{} vs {}",
                        g.fra[k],
                        a.fra
                    );
                    assert!((g.fla[k] - a.fla).abs() <= 1e-12 * a.fla);
                }
            }
        }
    }

    #[test]
    fn row_blocks_equal_the_whole_sweep() {
        let s = spec(Contact::Plane {
            normal: Direction::new(-1.0, 0.0).unwrap(),
            profile: crate::model::BuiltinProfile::HumanFace.profile(),
        });
        let whole = sweep(&s, &|| false).unwrap();
        let nc = s.oc.steps;
        let mut fra = Vec::new();
        for start in (0..s.c7.steps).step_by(4) {
            let part = sweep_rows(&s, start..start + 4, &|| false).unwrap();
            assert_eq!(
                part.c7_deg,
                whole.c7_deg[start..(start + 4).min(s.c7.steps)]
            );
            fra.extend(part.fra);
        }
        assert_eq!(fra.len(), s.c7.steps * nc);
        assert!(
            fra.iter()
                .zip(&whole.fra)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }

    #[test]
    fn cancellation_stops_the_sweep() {
        let s = spec(Contact::Point(HeadPoint::COM));
        assert_eq!(sweep(&s, &|| true), Err(SweepError::Cancelled));
    }

    #[test]
    fn plane_contact_matches_brute_force() {
        let profile = BuiltinProfile::HumanFace.profile();
        let normal = Direction::new(-1.0, 0.0).unwrap();
        let s = spec(Contact::Plane {
            normal,
            profile: profile.clone(),
        });
        let g = sweep(&s, &|| false).unwrap();
        let contact = g.contact.as_ref().unwrap();
        for (i, c7) in g.c7_deg.iter().enumerate() {
            for (j, oc) in g.oc_deg.iter().enumerate() {
                let pose = Pose::new(&Configuration::from_degrees(*c7, *oc));
                let depths: Vec<f64> = profile
                    .vertices()
                    .iter()
                    .map(|v| pose.point_world(&s.anatomy, v).dot(&normal.unit()))
                    .collect();
                let min = depths.iter().cloned().fold(f64::INFINITY, f64::min);
                let k = contact[i * g.oc_deg.len() + j] as usize;
                // The chosen vertex is (to round-off) the deepest one.
                assert!(
                    depths[k] <= min + 1e-12,
                    "cell ({c7}, {oc}): {} vs {min}",
                    depths[k]
                );
            }
        }
    }
}
