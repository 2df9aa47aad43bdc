//! `headneck reproduce`: every figure and number of the paper the model can
//! produce, through the library code the service uses, deterministically.
//!
//! [`run`] computes the [`Numbers`] and draws the figures (SVG);
//! [`report`] turns the numbers into the markdown report that sets each of
//! the paper's values beside the model's; [`write()`] puts both in a
//! directory (`reproduction.md`, `numbers.json`, `figures/*.svg`). The
//! committed `docs/` is that directory, and a test checks that it is what
//! the library computes now.

mod report;

use std::path::Path;

use serde::Serialize;

pub use report::report;

use crate::{
    model::{
        Anatomy, BuiltinProfile, Configuration, Direction, HeadPoint, JointParams, ModelError,
        Pose, Preset, SUBJECTS, WOODPECKER_NOMINAL_DEG, admittance, landmarks,
    },
    render::{
        self, Heatmap, Marker, Panel, ProfilePlot, ProfileSample, RenderError, Scatter, Series,
        TimePlot,
    },
    sim::{ForceProfile, ImpactSpec, ImpactTrace, Setup, SimError, simulate},
    study::{
        activation::{self, ActivationStudy, SubjectPair},
        profile_scan,
        sweep::{AngleRange, Contact, SweepGrids, SweepSpec, sweep},
    },
};

/// Why a reproduction failed (none of these is expected with the built-in
/// models; they are reported, not unwrapped).
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A model computation failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A sweep failed.
    #[error(transparent)]
    Sweep(#[from] crate::study::sweep::SweepError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Writing the output failed.
    #[error("writing {path}: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

/// One drawn figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name under `figures/`, e.g. `fig3.svg`.
    pub file: &'static str,
    /// SVG document.
    pub svg: String,
}

/// A marked configuration, a cell of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cell {
    /// C7 angle, deg.
    pub c7_deg: f64,
    /// OC angle, deg.
    pub oc_deg: f64,
    /// FRA there, rad/s² per N.
    pub fra: f64,
}

/// Fig. 2 analogue: subject 2 under the laboratory load.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig2 {
    /// Peak |ω| relaxed, tensed, rad/s.
    pub peak_angular_velocity: [f64; 2],
    /// Peak |α| relaxed, tensed, rad/s².
    pub peak_angular_acceleration: [f64; 2],
    /// Table II VAFs of subject 2 (relaxed, tensed), %, as printed.
    pub paper_vaf: [f64; 2],
}

/// Fig. 3: the human FRA map against a vertical plane.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig3 {
    /// Configurations in the grid.
    pub cells: usize,
    /// `max |FRA| / min |FRA|` over the grid.
    pub span: f64,
    /// Largest relative change `|ΔFRA| / min(|FRA₁|, |FRA₂|)` between two
    /// cells at most 5° apart, %.
    pub max_change_within_5deg: f64,
    /// Share of the grid's cells from which a posture within 5° changes
    /// the FRA by more than 100 %, %.
    pub sensitive_share: f64,
    /// [`Fig3::max_change_within_5deg`] away from the FRA's zeros: over
    /// pairs of the same sign whose |FRA| are both at least
    /// [`AWAY_FROM_ZERO`] of the grid's largest, %. (Near a zero any
    /// small change is a large relative one.)
    pub max_change_away_from_zeros: f64,
    /// Distance of that pair in joint space, deg.
    pub pair_distance_deg: f64,
    /// The six marked configurations: 1–3 on a diagonal of constant skull
    /// angle ψ = 5.2°, 4–5 the pair above, 6 the largest |FRA|.
    pub marked: [Cell; 6],
    /// Contact region of each marked configuration (chin, mid-face,
    /// forehead).
    pub marked_contact: [&'static str; 6],
    /// Spread of |FRA| over configurations 1–3, % of their mean.
    pub iso_spread: f64,
    /// Whether two neighbouring cells touch the plane at chin and
    /// forehead.
    pub chin_forehead_jump: bool,
}

/// Fig. 4a: FRA along the face, upright, horizontal force.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig4a {
    /// FRA at the chin landmark, rad/s² per N.
    pub chin: f64,
    /// FRA at the forehead landmark, rad/s² per N.
    pub forehead: f64,
    /// Height (head frame, above the CoM) of the point of least |FRA|, m.
    pub min_height: f64,
    /// |FRA| there, rad/s² per N.
    pub min_abs_fra: f64,
    /// Whether the minimum lies strictly inside the profile (an optimal
    /// contact height, not an end).
    pub interior_minimum: bool,
}

/// Fig. 4b: FRA · 150 N against the simulated peak of a 10 ms pulse.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig4b {
    /// Points along the face.
    pub points: usize,
    /// Pearson correlation.
    pub r: f64,
    /// Least-squares slope of simulated on predicted.
    pub slope: f64,
    /// Intercept, rad/s².
    pub intercept: f64,
}

/// Fig. 5a or 5b: one impulse over durations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig5ab {
    /// Impulse, N·s.
    pub impulse: f64,
    /// Mean reduction of peak |ω| from relaxed to tensed, %, per duration.
    pub reduction_velocity: Vec<f64>,
    /// The same for peak |α|.
    pub reduction_acceleration: Vec<f64>,
}

/// One of Fig. 5c–e (subject 1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig5Trace {
    /// Half-sine peak, N.
    pub peak: f64,
    /// Pulse duration, s.
    pub duration: f64,
    /// Reduction of peak |α| from relaxed to tensed, %.
    pub reduction_acceleration: f64,
    /// Reduction of peak |ω|, %.
    pub reduction_velocity: f64,
    /// Reduction of the first peak of α (the largest α while the force
    /// rises, `t ≤ duration/2`), %.
    pub reduction_first_peak: f64,
    /// Largest |C7 angle| of the relaxed subject within the plotted
    /// window, deg: the linkage has no joint limits.
    pub relaxed_max_c7_deg: f64,
}

/// Fig. 6: the woodpecker map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig6 {
    /// Nominal posture (C7, OC), deg.
    pub nominal_deg: (f64, f64),
    /// Share of the ±20° map with a smaller |FRA| than the nominal one, %.
    pub nominal_percentile: f64,
    /// The least |FRA| of the map.
    pub min: Cell,
}

/// Fig. 7: FRA/FLA ratio distributions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig7 {
    /// Largest woodpecker ratio within ±20° of nominal, rad/m.
    pub woodpecker_max: f64,
    /// Median woodpecker ratio, rad/m.
    pub woodpecker_median: f64,
    /// Largest human ratio over the joint limits at any face vertex, rad/m.
    pub human_max: f64,
    /// Median human ratio, rad/m.
    pub human_median: f64,
    /// Share of human configurations with a ratio in 5.8–10 rad/m, %.
    pub human_in_vivo_band: f64,
    /// Share of human configurations above the largest woodpecker ratio, %.
    pub human_above_woodpecker_max: f64,
    /// Configurations counted (woodpecker, human).
    pub counts: (usize, usize),
}

/// Every number of the reproduction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Numbers {
    /// Fig. 2 analogue.
    pub fig2: Fig2,
    /// Fig. 3.
    pub fig3: Fig3,
    /// Fig. 4a.
    pub fig4a: Fig4a,
    /// Fig. 4b.
    pub fig4b: Fig4b,
    /// Impact durations of Fig. 5a/b, ms.
    pub durations_ms: Vec<f64>,
    /// Fig. 5a (6 N·s).
    pub fig5a: Fig5ab,
    /// Fig. 5b (50 N·s).
    pub fig5b: Fig5ab,
    /// Fig. 5c, 5d, 5e.
    pub fig5cde: [Fig5Trace; 3],
    /// Fig. 6.
    pub fig6: Fig6,
    /// Fig. 7.
    pub fig7: Fig7,
}

/// A reproduction: numbers and figures.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// The numbers.
    pub numbers: Numbers,
    /// The figures, in paper order.
    pub figures: Vec<Figure>,
}

/// Impact durations of Fig. 5a/b, ms (the paper's axis runs to 160 ms).
pub const DURATIONS_MS: [f64; 13] = [
    5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0,
];

/// Activation levels drawn in Fig. 5c–e.
const LEVELS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// The laboratory load of Fig. 2: 180 N over 70 ms (paper: 150–200 N,
/// 60–80 ms).
const LAB_PEAK: f64 = 180.0;
const LAB_PULSE: f64 = 0.070;

fn impact(
    anatomy: Anatomy,
    joints: JointParams,
    point: HeadPoint,
    force: ForceProfile,
    duration: f64,
    sample_rate: f64,
) -> Result<ImpactTrace, SimError> {
    simulate(
        &ImpactSpec::new(
            Setup::at_rest(anatomy, joints, Configuration::default(), point),
            force,
            duration,
            sample_rate,
        ),
        &|| false,
    )
}

fn half_sine(peak: f64, duration: f64) -> ForceProfile {
    ForceProfile::half_sine(peak, duration, 0.0, Direction::BACKWARD)
        .expect("positive peak and duration")
}

fn abs_max(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn reduction(relaxed: f64, tensed: f64) -> f64 {
    100.0 * (relaxed - tensed) / relaxed
}

fn ms(t: &[f64]) -> Vec<f64> {
    t.iter().map(|t| t * 1e3).collect()
}

fn force_magnitude(tr: &ImpactTrace) -> Vec<f64> {
    tr.force.iter().map(|f| f[0].hypot(f[1])).collect()
}

fn landmark(preset: Preset, name: &str) -> HeadPoint {
    let anat = Anatomy::preset(preset);
    landmarks(preset, &anat)
        .into_iter()
        .find(|l| l.name == name)
        .map(|l| l.point)
        .expect("built-in landmark")
}

fn fig2() -> Result<(Fig2, Figure), ReproduceError> {
    let s = &SUBJECTS[1];
    let run = |j| {
        impact(
            Anatomy::human(),
            j,
            HeadPoint::COM,
            half_sine(LAB_PEAK, LAB_PULSE),
            0.5,
            2_000.0,
        )
    };
    let (r, t) = (run(s.relaxed)?, run(s.tensed)?);
    let x = ms(&r.t);
    let shade = force_magnitude(&r);
    let svg = render::time_plot_svg(&TimePlot {
        title: "Fig. 2 (synthetic analogue): subject 2, 180 N / 70 ms half-sine at the head CoM",
        x: &x,
        x_label: "t (ms)",
        panels: vec![
            Panel {
                y_label: "head angular velocity ω (rad/s)",
                series: vec![
                    Series {
                        label: "relaxed",
                        y: &r.angular_velocity,
                    },
                    Series {
                        label: "tensed",
                        y: &t.angular_velocity,
                    },
                ],
            },
            Panel {
                y_label: "head angular acceleration α (rad/s²)",
                series: vec![
                    Series {
                        label: "relaxed",
                        y: &r.angular_acceleration,
                    },
                    Series {
                        label: "tensed",
                        y: &t.angular_acceleration,
                    },
                ],
            },
        ],
        shade: Some(Series {
            label: "force",
            y: &shade,
        }),
        shade_label: "force (N)",
    })?;
    Ok((
        Fig2 {
            peak_angular_velocity: [abs_max(&r.angular_velocity), abs_max(&t.angular_velocity)],
            peak_angular_acceleration: [
                abs_max(&r.angular_acceleration),
                abs_max(&t.angular_acceleration),
            ],
            paper_vaf: [s.relaxed_vaf, s.tensed_vaf],
        },
        Figure {
            file: "fig2.svg",
            svg,
        },
    ))
}

/// A sweep's FRA as a heatmap (rows C7, columns OC, diverging about 0).
fn fra_map(title: &str, g: &SweepGrids, markers: &[Marker]) -> Result<String, RenderError> {
    render::heatmap_svg(&Heatmap {
        title,
        x: &g.oc_deg,
        y: &g.c7_deg,
        x_label: "OC angle φ (deg)",
        y_label: "C7 angle θ (deg)",
        values: &g.fra,
        colorbar_label: "FRA (rad/s² per N)",
        diverging: true,
        markers,
    })
}

/// Fig. 3's grid: a vertical plane in front of the face, horizontal force
/// along its normal, C7 and OC over ±10° (20° ranges), 32 × 32 ≈ 1000
/// configurations, as in the paper.
pub fn fig3_spec() -> SweepSpec {
    let normal = Direction::BACKWARD;
    SweepSpec {
        anatomy: Anatomy::human(),
        c7: AngleRange {
            from: -10.0,
            to: 10.0,
            steps: 32,
        },
        oc: AngleRange {
            from: -10.0,
            to: 10.0,
            steps: 32,
        },
        contact: Contact::Plane {
            normal,
            profile: BuiltinProfile::HumanFace.profile(),
        },
        direction: normal,
    }
}

/// Fig. 3's "away from the zeros": |FRA| at least this share of the
/// grid's largest.
pub const AWAY_FROM_ZERO: f64 = 0.1;

fn fig3() -> Result<(Fig3, Figure), ReproduceError> {
    let spec = fig3_spec();
    let g = sweep(&spec, &|| false)?;
    let n = spec.c7.steps;
    let step = (spec.c7.to - spec.c7.from) / (n - 1) as f64;
    let cell = |i: usize, j: usize| Cell {
        c7_deg: g.c7_deg[i],
        oc_deg: g.oc_deg[j],
        fra: g.fra[i * n + j],
    };
    // Largest relative change within 5°, and the cells from which some
    // posture within 5° changes the FRA by more than 100 %.
    let (mut worst, mut pair) = (0.0f64, ((0, 0), (0, 0)));
    let floor = AWAY_FROM_ZERO * g.fra.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    let mut worst_away = 0.0f64;
    let mut sensitive = vec![false; n * n];
    for i in 0..n {
        for j in 0..n {
            // Cells (i2, j2) after (i, j) in row-major order.
            for i2 in i..n {
                for j2 in 0..n {
                    if (i2 == i && j2 <= j)
                        || ((i2 - i) as f64 * step).hypot((j2 as f64 - j as f64) * step) > 5.0
                    {
                        continue;
                    }
                    let (a, b) = (g.fra[i * n + j], g.fra[i2 * n + j2]);
                    let change = (a - b).abs() / a.abs().min(b.abs());
                    if change > 1.0 {
                        sensitive[i * n + j] = true;
                        sensitive[i2 * n + j2] = true;
                    }
                    if change > worst {
                        worst = change;
                        pair = ((i, j), (i2, j2));
                    }
                    if a * b > 0.0 && a.abs().min(b.abs()) >= floor {
                        worst_away = worst_away.max(change);
                    }
                }
            }
        }
    }
    let ((i4, j4), (i5, j5)) = pair;
    // 4 is the smaller |FRA| of the pair.
    let (p4, p5) = if g.fra[i4 * n + j4].abs() <= g.fra[i5 * n + j5].abs() {
        ((i4, j4), (i5, j5))
    } else {
        ((i5, j5), (i4, j4))
    };
    let s = g.summary();
    // 1–3 on one diagonal of constant skull angle ψ = θ + φ = 8 grid
    // steps (5.2°), inside the chin-contact region: the grid is symmetric
    // (oc[j] = −c7[n−1−j]), so cells (i, n−1+8−i) share ψ.
    let diag = [12, 20, 28].map(|i| (i, n + 7 - i));
    let marked_ij = [
        diag[0],
        diag[1],
        diag[2],
        p4,
        p5,
        (s.max_abs_fra.row, s.max_abs_fra.col),
    ];
    let marked = marked_ij.map(|(i, j)| cell(i, j));
    let iso: Vec<f64> = marked[..3].iter().map(|c| c.fra.abs()).collect();
    let iso_mean = iso.iter().sum::<f64>() / 3.0;
    let iso_spread = 100.0
        * (iso.iter().cloned().fold(f64::MIN, f64::max)
            - iso.iter().cloned().fold(f64::MAX, f64::min))
        / iso_mean;
    let Contact::Plane { profile, .. } = &spec.contact else {
        unreachable!("Fig. 3 is a plane contact")
    };
    let chin = landmark(Preset::Human, "chin");
    let contact = g.contact.as_ref().expect("plane contact");
    let region = |k: usize| {
        let v = profile.vertices()[contact[k] as usize];
        if v.y < chin.y + 0.02 {
            "chin"
        } else if v.y > 0.0 {
            "forehead"
        } else {
            "mid-face"
        }
    };
    let marked_contact = marked_ij.map(|(i, j)| region(i * n + j));
    let chin_forehead_jump = (0..n).any(|i| {
        (0..n - 1).any(|j| {
            let (a, b) = (region(i * n + j), region(i * n + j + 1));
            (a == "chin" && b == "forehead") || (a == "forehead" && b == "chin")
        })
    });
    let markers: Vec<Marker> = marked
        .iter()
        .enumerate()
        .map(|(k, c)| Marker {
            x: c.oc_deg,
            y: c.c7_deg,
            label: format!("{} ({:.2})", k + 1, c.fra),
        })
        .collect();
    let svg = fra_map(
        "Fig. 3: FRA at the face point nearest a vertical plane, horizontal force",
        &g,
        &markers,
    )?;
    Ok((
        Fig3 {
            cells: g.fra.len(),
            span: s.max_abs_fra.value.abs() / s.min_abs_fra.value.abs(),
            max_change_within_5deg: 100.0 * worst,
            max_change_away_from_zeros: 100.0 * worst_away,
            sensitive_share: 100.0 * sensitive.iter().filter(|&&x| x).count() as f64
                / sensitive.len() as f64,
            pair_distance_deg: ((i5 as f64 - i4 as f64) * step)
                .hypot((j5 as f64 - j4 as f64) * step),
            marked,
            marked_contact,
            iso_spread,
            chin_forehead_jump,
        },
        Figure {
            file: "fig3.svg",
            svg,
        },
    ))
}

fn fig4a() -> Result<(Fig4a, Figure), ReproduceError> {
    let anat = Anatomy::human();
    let q = Configuration::default();
    let profile = BuiltinProfile::HumanFace.profile();
    let u = Direction::BACKWARD;
    let scan = profile_scan::scan(&anat, &q, &profile, &u, Some(40))?;
    let fra = |name: &str| -> Result<f64, ModelError> {
        Ok(admittance(&anat, &q, &landmark(Preset::Human, name), &u)?.fra)
    };
    let pose = Pose::new(&q);
    let outline = profile.world_outline(&anat, &pose);
    let samples: Vec<ProfileSample> = scan
        .points
        .iter()
        .map(|p| ProfileSample {
            point: [p.admittance.point_world.x, p.admittance.point_world.y],
            value: p.admittance.fra,
        })
        .collect();
    let svg = render::profile_svg(&ProfilePlot {
        title: "Fig. 4a: FRA along the face, upright, horizontal force",
        outline: &outline,
        samples: &samples,
        direction: [u.unit().x, u.unit().y],
        value_label: "FRA (rad/s² per N)",
        highlight: Some(scan.min_abs_fra),
        max_line_fraction: 0.6,
    })?;
    let min = &scan.points[scan.min_abs_fra];
    Ok((
        Fig4a {
            chin: fra("chin")?,
            forehead: fra("forehead")?,
            min_height: min.head.y,
            min_abs_fra: min.admittance.fra.abs(),
            interior_minimum: scan.min_abs_fra > 0 && scan.min_abs_fra + 1 < scan.points.len(),
        },
        Figure {
            file: "fig4a.svg",
            svg,
        },
    ))
}

/// Fig. 4b: 150 N, 10 ms half-sines at 12 points along the face, upright,
/// subject 2 relaxed; `(predicted |FRA|·150 N, simulated peak |α|)`.
pub fn fig4b_points() -> Result<Vec<(f64, f64)>, ReproduceError> {
    let anat = Anatomy::human();
    let q = Configuration::default();
    let mut out = Vec::new();
    for p in BuiltinProfile::HumanFace.profile().resample(12) {
        let fra = admittance(&anat, &q, &p, &Direction::BACKWARD)?.fra;
        let tr = impact(
            anat,
            SUBJECTS[1].relaxed,
            p,
            half_sine(150.0, 0.010),
            0.02,
            20_000.0,
        )?;
        out.push(((fra * 150.0).abs(), abs_max(&tr.angular_acceleration)));
    }
    Ok(out)
}

fn fig4b() -> Result<(Fig4b, Figure), ReproduceError> {
    let pts = fig4b_points()?;
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
    let label = format!("least squares, slope {slope:.2} (paper 1.15)");
    let svg = render::scatter_svg(&Scatter {
        title: "Fig. 4b: FRA prediction vs simulated peak, 150 N / 10 ms along the face",
        x: &x,
        y: &y,
        x_label: "FRA · 150 N (rad/s²)",
        y_label: "simulated peak |α| (rad/s²)",
        line: Some((slope, intercept)),
        line_label: &label,
    })?;
    Ok((
        Fig4b {
            points: pts.len(),
            r: sxy / (sxx * syy).sqrt(),
            slope,
            intercept,
        },
        Figure {
            file: "fig4b.svg",
            svg,
        },
    ))
}

/// The Fig. 5a/b study at one impulse: subjects 1–5, horizontal impulse at
/// the head CoM, upright, relaxed and tensed.
pub fn fig5ab_study(impulse: f64) -> ActivationStudy {
    ActivationStudy {
        anatomy: Anatomy::human(),
        subjects: SUBJECTS
            .iter()
            .map(|s| SubjectPair {
                relaxed: s.relaxed,
                tensed: s.tensed,
            })
            .collect(),
        impulse,
        durations: DURATIONS_MS.iter().map(|d| d / 1e3).collect(),
        levels: vec![0.0, 1.0],
        point: HeadPoint::COM,
        initial: Configuration::default(),
        direction: Direction::BACKWARD,
    }
}

fn fig5ab(
    impulse: f64,
    file: &'static str,
    title: &str,
) -> Result<(Fig5ab, Figure), ReproduceError> {
    let r = activation::run(&fig5ab_study(impulse), &mut |_| true)?.expect("not cancelled");
    let svg = render::time_plot_svg(&TimePlot {
        title,
        x: &DURATIONS_MS,
        x_label: "impact duration (ms)",
        panels: vec![Panel {
            y_label: "mean reduction, relaxed → tensed (%)",
            series: vec![
                Series {
                    label: "peak angular velocity",
                    y: &r.reduction_velocity,
                },
                Series {
                    label: "peak angular acceleration",
                    y: &r.reduction_acceleration,
                },
            ],
        }],
        shade: None,
        shade_label: "",
    })?;
    Ok((
        Fig5ab {
            impulse,
            reduction_velocity: r.reduction_velocity,
            reduction_acceleration: r.reduction_acceleration,
        },
        Figure { file, svg },
    ))
}

/// How long Figs. 5c–e follow the response after the pulse, s.
pub(crate) const FIG5_TAIL: f64 = 0.150;

fn fig5_trace(
    peak: f64,
    duration: f64,
    file: &'static str,
    title: &str,
) -> Result<(Fig5Trace, Figure), ReproduceError> {
    let s = &SUBJECTS[0];
    let traces: Vec<ImpactTrace> = LEVELS
        .iter()
        .map(|&a| {
            impact(
                Anatomy::human(),
                s.relaxed.lerp(&s.tensed, a),
                HeadPoint::COM,
                half_sine(peak, duration),
                duration + FIG5_TAIL,
                10_000.0,
            )
        })
        .collect::<Result<_, _>>()?;
    let (relaxed, tensed) = (&traces[0], &traces[LEVELS.len() - 1]);
    let first = |tr: &ImpactTrace| {
        tr.t.iter()
            .zip(&tr.angular_acceleration)
            .filter(|(t, _)| **t <= duration / 2.0)
            .fold(0.0f64, |m, (_, a)| m.max(a.abs()))
    };
    let names: Vec<String> = LEVELS
        .iter()
        .map(|a| match *a {
            0.0 => "relaxed".to_string(),
            1.0 => "tensed".to_string(),
            a => format!("activation {a}"),
        })
        .collect();
    let x = ms(&relaxed.t);
    let shade = force_magnitude(relaxed);
    let svg = render::time_plot_svg(&TimePlot {
        title,
        x: &x,
        x_label: "t (ms)",
        panels: vec![
            Panel {
                y_label: "head angular acceleration α (rad/s²)",
                series: traces
                    .iter()
                    .zip(&names)
                    .map(|(tr, n)| Series {
                        label: n,
                        y: &tr.angular_acceleration,
                    })
                    .collect(),
            },
            Panel {
                y_label: "head angular velocity ω (rad/s)",
                series: traces
                    .iter()
                    .zip(&names)
                    .map(|(tr, n)| Series {
                        label: n,
                        y: &tr.angular_velocity,
                    })
                    .collect(),
            },
        ],
        shade: Some(Series {
            label: "force",
            y: &shade,
        }),
        shade_label: "force (N)",
    })?;
    Ok((
        Fig5Trace {
            peak,
            duration,
            reduction_acceleration: reduction(
                abs_max(&relaxed.angular_acceleration),
                abs_max(&tensed.angular_acceleration),
            ),
            reduction_velocity: reduction(
                abs_max(&relaxed.angular_velocity),
                abs_max(&tensed.angular_velocity),
            ),
            reduction_first_peak: reduction(first(relaxed), first(tensed)),
            relaxed_max_c7_deg: abs_max(&relaxed.theta).to_degrees(),
        },
        Figure { file, svg },
    ))
}

/// Fig. 6's grid: the woodpecker, horizontal force at the beak tip, ±20°
/// about the nominal posture in 1° steps.
pub fn fig6_spec() -> SweepSpec {
    let (c7, oc) = WOODPECKER_NOMINAL_DEG;
    SweepSpec {
        anatomy: Anatomy::woodpecker(),
        c7: AngleRange {
            from: c7 - 20.0,
            to: c7 + 20.0,
            steps: 41,
        },
        oc: AngleRange {
            from: oc - 20.0,
            to: oc + 20.0,
            steps: 41,
        },
        contact: Contact::Point(landmark(Preset::Woodpecker, "beak_tip")),
        direction: Direction::BACKWARD,
    }
}

fn fig6(g: &SweepGrids) -> Result<(Fig6, Figure), ReproduceError> {
    let nominal = g.fra[20 * 41 + 20].abs();
    let below = g.fra.iter().filter(|f| f.abs() < nominal).count() as f64 / g.fra.len() as f64;
    let s = g.summary();
    let (c7, oc) = WOODPECKER_NOMINAL_DEG;
    let markers = [
        Marker {
            x: oc,
            y: c7,
            label: format!("nominal ({:.3})", g.fra[20 * 41 + 20]),
        },
        Marker {
            x: s.min_abs_fra.oc_deg,
            y: s.min_abs_fra.c7_deg,
            label: format!("min |FRA| ({:.3})", s.min_abs_fra.value),
        },
    ];
    let svg = fra_map(
        "Fig. 6: woodpecker FRA, horizontal force at the beak tip, ±20° about nominal",
        g,
        &markers,
    )?;
    Ok((
        Fig6 {
            nominal_deg: WOODPECKER_NOMINAL_DEG,
            nominal_percentile: 100.0 * below,
            min: Cell {
                c7_deg: s.min_abs_fra.c7_deg,
                oc_deg: s.min_abs_fra.oc_deg,
                fra: s.min_abs_fra.value,
            },
        },
        Figure {
            file: "fig6.svg",
            svg,
        },
    ))
}

/// Human ratios for Fig. 7: C7 ±50° (the T1–C2 range of over 100°, paper
/// §II.E, ref. \[31\]) and OC ±10° (a 20° range, ref. \[30\]), horizontal force
/// at every vertex of the face.
pub fn fig7_human_ratios() -> Result<Vec<f64>, ReproduceError> {
    let mut out = Vec::new();
    for v in BuiltinProfile::HumanFace.profile().vertices() {
        let g = sweep(
            &SweepSpec {
                anatomy: Anatomy::human(),
                c7: AngleRange {
                    from: -50.0,
                    to: 50.0,
                    steps: 51,
                },
                oc: AngleRange {
                    from: -10.0,
                    to: 10.0,
                    steps: 11,
                },
                contact: Contact::Point(*v),
                direction: Direction::BACKWARD,
            },
            &|| false,
        )?;
        out.extend(g.ratio.iter().copied().filter(|r| r.is_finite()));
    }
    Ok(out)
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn fig7(wood: &SweepGrids) -> Result<(Fig7, Figure), ReproduceError> {
    let w: Vec<f64> = wood
        .ratio
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .collect();
    let h = fig7_human_ratios()?;
    let wmax = w.iter().cloned().fold(0.0, f64::max);
    let hmax = h.iter().cloned().fold(0.0, f64::max);
    let share = |v: &[f64], p: &dyn Fn(f64) -> bool| {
        100.0 * v.iter().filter(|&&r| p(r)).count() as f64 / v.len() as f64
    };
    // Frequency polygons over 0.25 rad/m bins.
    let width = 0.25;
    let bins = ((hmax.max(wmax) / width).ceil() as usize + 2).max(4);
    let hist = |v: &[f64]| {
        let mut c = vec![0.0; bins];
        for r in v {
            c[((r / width) as usize).min(bins - 1)] += 100.0 / v.len() as f64;
        }
        c
    };
    let centres: Vec<f64> = (0..bins).map(|k| (k as f64 + 0.5) * width).collect();
    let (hw, hh) = (hist(&w), hist(&h));
    let svg = render::time_plot_svg(&TimePlot {
        title: "Fig. 7: FRA/FLA ratio, horizontal force (paper: in vivo football impacts mostly 5.8–10 rad/m)",
        x: &centres,
        x_label: "|FRA| / FLA (rad/m), 0.25 rad/m bins",
        panels: vec![Panel {
            y_label: "configurations (% per bin)",
            series: vec![
                Series {
                    label: "woodpecker (beak tip)",
                    y: &hw,
                },
                Series {
                    label: "human (face, joint limits)",
                    y: &hh,
                },
            ],
        }],
        shade: None,
        shade_label: "",
    })?;
    Ok((
        Fig7 {
            woodpecker_max: wmax,
            woodpecker_median: median(&w),
            human_max: hmax,
            human_median: median(&h),
            human_in_vivo_band: share(&h, &|r| (5.8..=10.0).contains(&r)),
            human_above_woodpecker_max: share(&h, &|r| r > wmax),
            counts: (w.len(), h.len()),
        },
        Figure {
            file: "fig7.svg",
            svg,
        },
    ))
}

/// Compute every number and draw every figure.
pub fn run() -> Result<Reproduction, ReproduceError> {
    let mut figures = Vec::new();
    let (fig2, f) = fig2()?;
    figures.push(f);
    let (fig3, f) = fig3()?;
    figures.push(f);
    let (fig4a, f) = fig4a()?;
    figures.push(f);
    let (fig4b, f) = fig4b()?;
    figures.push(f);
    let (fig5a, f) = fig5ab(
        6.0,
        "fig5a.svg",
        "Fig. 5a: 6 N·s impulse at the head CoM, mean over subjects 1–5",
    )?;
    figures.push(f);
    let (fig5b, f) = fig5ab(
        50.0,
        "fig5b.svg",
        "Fig. 5b: 50 N·s impulse at the head CoM, mean over subjects 1–5",
    )?;
    figures.push(f);
    let mut cde = Vec::new();
    for (peak, duration, file, title) in [
        (
            150.0,
            0.065,
            "fig5c.svg",
            "Fig. 5c: subject 1, 150 N / 65 ms (laboratory), relaxed → tensed",
        ),
        (
            3000.0,
            0.025,
            "fig5d.svg",
            "Fig. 5d: subject 1, 3000 N / 25 ms (football), relaxed → tensed",
        ),
        (
            500.0,
            0.150,
            "fig5e.svg",
            "Fig. 5e: subject 1, 500 N / 150 ms (long), relaxed → tensed",
        ),
    ] {
        let (n, f) = fig5_trace(peak, duration, file, title)?;
        cde.push(n);
        figures.push(f);
    }
    let wood = sweep(&fig6_spec(), &|| false)?;
    let (fig6, f) = fig6(&wood)?;
    figures.push(f);
    let (fig7, f) = fig7(&wood)?;
    figures.push(f);
    let [c, d, e]: [Fig5Trace; 3] = cde.try_into().expect("three traces");
    Ok(Reproduction {
        numbers: Numbers {
            fig2,
            fig3,
            fig4a,
            fig4b,
            durations_ms: DURATIONS_MS.to_vec(),
            fig5a,
            fig5b,
            fig5cde: [c, d, e],
            fig6,
            fig7,
        },
        figures,
    })
}

/// Write `reproduction.md`, `numbers.json` and `figures/*.svg` under `dir`
/// (created if missing).
pub fn write(r: &Reproduction, dir: &Path) -> Result<(), ReproduceError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ReproduceError::Io { path, source }
    };
    let figs = dir.join("figures");
    std::fs::create_dir_all(&figs).map_err(io(&figs))?;
    for f in &r.figures {
        let p = figs.join(f.file);
        std::fs::write(&p, &f.svg).map_err(io(&p))?;
    }
    let p = dir.join("reproduction.md");
    std::fs::write(&p, report(&r.numbers)).map_err(io(&p))?;
    let p = dir.join("numbers.json");
    let json = serde_json::to_string_pretty(&r.numbers).expect("numbers serialize") + "\n";
    std::fs::write(&p, json).map_err(io(&p))?;
    Ok(())
}
