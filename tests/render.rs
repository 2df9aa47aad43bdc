//! Integration tests for `headneck::render`: SVG/PNG pictures and NPY arrays.
//!
//! `cargo test --test render -- --ignored preview` additionally writes sample
//! pictures to /tmp/render-preview/ for looking at.

use std::io::Cursor;
use std::time::Instant;

use headneck::render::{
    Heatmap, Marker, Panel, ProfilePlot, ProfileSample, RenderError, Scatter, Series, TimePlot,
    gradient_color, heatmap_png, heatmap_svg, npy_f64, profile_svg, scatter_svg, time_plot_png,
    time_plot_svg,
};

/// Decodes PNG bytes into (width, height, RGB(A) pixels).
fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn assert_not_flat(pixels: &[u8]) {
    let first = &pixels[..3];
    let distinct = pixels.chunks(3).filter(|p| *p != first).count();
    assert!(distinct > 1000, "picture is (nearly) a single colour");
}

fn assert_svg(doc: &str, texts: &[&str]) {
    assert!(doc.starts_with("<svg"), "SVG must start with <svg");
    assert!(
        doc.trim_end().ends_with("</svg>"),
        "SVG must end with </svg>"
    );
    assert_eq!(doc.matches("<svg").count(), 1);
    for t in texts {
        assert!(doc.contains(t), "SVG lacks text {t:?}");
    }
}

struct Field {
    x: Vec<f64>,
    y: Vec<f64>,
    v: Vec<f64>,
}

/// A diverging field with a sharp diagonal sign boundary and a NaN disc.
fn field(nx: usize, ny: usize) -> Field {
    let x: Vec<f64> = (0..nx)
        .map(|j| -60.0 + 120.0 * j as f64 / (nx.max(2) - 1) as f64)
        .collect();
    let y: Vec<f64> = (0..ny)
        .map(|i| -30.0 + 90.0 * i as f64 / (ny.max(2) - 1) as f64)
        .collect();
    let mut v = Vec::with_capacity(nx * ny);
    for &b in &y {
        for &a in &x {
            let s = if a + b > 10.0 { 1.0 } else { -1.0 };
            let mag = 0.5 + 0.5 * ((a * 0.05).sin() * (b * 0.07).cos()).abs();
            let hole = (a - 20.0).powi(2) + (b - 40.0).powi(2) < 60.0;
            v.push(if hole { f64::NAN } else { s * mag * 12.5 });
        }
    }
    Field { x, y, v }
}

fn heatmap<'a>(f: &'a Field, markers: &'a [Marker], diverging: bool) -> Heatmap<'a> {
    Heatmap {
        title: "FRA over head–neck configuration",
        x: &f.x,
        y: &f.y,
        x_label: "OC angle φ (deg)",
        y_label: "C7 angle θ (deg)",
        values: &f.v,
        colorbar_label: "FRA (rad/s² per N)",
        diverging,
        markers,
    }
}

fn markers() -> Vec<Marker> {
    vec![
        Marker {
            x: -40.0,
            y: -10.0,
            label: "min |FRA|".into(),
        },
        Marker {
            x: 55.0,
            y: 55.0,
            label: "max FRA".into(),
        },
        Marker {
            x: f64::NAN,
            y: 0.0,
            label: "skipped".into(),
        },
        Marker {
            x: 1e9,
            y: 0.0,
            label: "outside".into(),
        },
    ]
}

#[test]
fn heatmap_svg_has_title_labels_and_raster() {
    let f = field(400, 300);
    let m = markers();
    let doc = heatmap_svg(&heatmap(&f, &m, true)).expect("svg");
    assert_svg(
        &doc,
        &[
            "FRA over head–neck configuration",
            "OC angle φ (deg)",
            "C7 angle θ (deg)",
            "FRA (rad/s² per N)",
            "min |FRA|",
            "max FRA",
        ],
    );
    assert!(doc.contains("data:image/png;base64,"));
    assert!(!doc.contains("#010203"), "placeholder must be replaced");
    assert!(!doc.contains("skipped") && !doc.contains("outside"));
}

#[test]
fn heatmap_png_decodes_with_expected_size() {
    let f = field(400, 300);
    let m = markers();
    for diverging in [true, false] {
        let bytes = heatmap_png(&heatmap(&f, &m, diverging)).expect("png");
        let (w, h, px) = decode(&bytes);
        assert_eq!((w, h), (900, 700));
        assert_not_flat(&px);
    }
}

#[test]
fn heatmap_odd_inputs() {
    let one = Heatmap {
        title: "one cell",
        x: &[1.0],
        y: &[2.0],
        x_label: "x",
        y_label: "y",
        values: &[3.0],
        colorbar_label: "v",
        diverging: false,
        markers: &[Marker {
            x: 1.0,
            y: 2.0,
            label: "here".into(),
        }],
    };
    heatmap_png(&one).expect("one cell png");
    heatmap_svg(&one).expect("one cell svg");
    heatmap_png(&Heatmap {
        diverging: true,
        values: &[0.0],
        ..one
    })
    .expect("zero diverging");

    let nan = [f64::NAN, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let all_nan = Heatmap {
        x: &[0.0, 1.0],
        y: &[0.0, 1.0],
        values: &nan,
        ..one
    };
    assert!(
        heatmap_svg(&all_nan)
            .expect("all NaN")
            .contains("no finite values")
    );
    heatmap_png(&Heatmap {
        diverging: true,
        ..all_nan
    })
    .expect("all NaN diverging");

    let equal = [5.0; 6];
    heatmap_png(&Heatmap {
        x: &[0.0, 1.0, 2.0],
        y: &[0.0, 1.0],
        values: &equal,
        ..one
    })
    .expect("all equal");
    // A single row and a single column.
    heatmap_png(&Heatmap {
        x: &[0.0, 1.0, 2.0],
        y: &[7.0],
        values: &[1.0, 2.0, 3.0],
        ..one
    })
    .expect("row");
    heatmap_svg(&Heatmap {
        x: &[7.0],
        y: &[0.0, 1.0, 2.0],
        values: &[1.0, 2.0, 3.0],
        ..one
    })
    .expect("column");
    // Decreasing axes are accepted.
    heatmap_png(&Heatmap {
        x: &[2.0, 1.0, 0.0],
        y: &[7.0],
        values: &[1.0, 2.0, 3.0],
        ..one
    })
    .expect("decreasing");
    // Extreme but finite magnitudes.
    heatmap_png(&Heatmap {
        x: &[0.0, 1e-12],
        y: &[0.0],
        values: &[1e300, -1e-300],
        ..one
    })
    .expect("extreme");

    assert!(matches!(
        heatmap_png(&Heatmap {
            x: &[],
            values: &[],
            ..one
        }),
        Err(RenderError::Empty(_))
    ));
    assert!(matches!(
        heatmap_svg(&Heatmap {
            y: &[],
            values: &[],
            ..one
        }),
        Err(RenderError::Empty(_))
    ));
    assert!(matches!(
        heatmap_png(&Heatmap {
            values: &[1.0, 2.0],
            ..one
        }),
        Err(RenderError::InvalidInput(_))
    ));
    assert!(matches!(
        heatmap_png(&Heatmap {
            x: &[0.0, 2.0, 1.0],
            y: &[0.0],
            values: &[1.0, 2.0, 3.0],
            ..one
        }),
        Err(RenderError::InvalidInput(_))
    ));
    assert!(matches!(
        heatmap_png(&Heatmap {
            x: &[0.0, f64::NAN],
            y: &[0.0],
            values: &[1.0, 2.0],
            ..one
        }),
        Err(RenderError::InvalidInput(_))
    ));
    assert!(
        heatmap_png(&Heatmap {
            x: &[-1e308, 1e308],
            y: &[0.0],
            values: &[1.0, 2.0],
            ..one
        })
        .is_err()
    );
}

#[test]
fn heatmap_1000x1000_renders_small() {
    let n = 1000;
    let x: Vec<f64> = (0..n).map(|j| j as f64 * 0.18 - 90.0).collect();
    let v: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            if k % 9973 == 0 {
                f64::NAN
            } else {
                (j as f64 * 0.01).sin() * (i as f64 * 0.013).cos()
            }
        })
        .collect();
    let h = Heatmap {
        title: "1000 × 1000",
        x: &x,
        y: &x,
        x_label: "x (deg)",
        y_label: "y (deg)",
        values: &v,
        colorbar_label: "v (1)",
        diverging: true,
        markers: &[],
    };
    let t = Instant::now();
    let png = heatmap_png(&h).expect("png");
    let t_png = t.elapsed();
    let t = Instant::now();
    let svg = heatmap_svg(&h).expect("svg");
    let t_svg = t.elapsed();
    println!(
        "1000×1000 heatmap: PNG {t_png:?} ({} B), SVG {t_svg:?} ({} B)",
        png.len(),
        svg.len()
    );
    // Times are printed, not asserted (criterion measures speed).
    assert!(svg.len() < 3_000_000, "SVG is {} bytes", svg.len());
    assert_eq!(decode(&png).0, 900);
}

fn head_outline() -> Vec<[f64; 2]> {
    (0..=120)
        .map(|k| {
            let t = k as f64 / 120.0 * std::f64::consts::TAU;
            [0.10 * t.cos(), 0.10 + 0.12 * t.sin()]
        })
        .collect()
}

fn head_samples() -> Vec<ProfileSample> {
    (0..25)
        .map(|k| {
            let t = -1.2 + 2.6 * k as f64 / 24.0;
            let value = if k == 5 {
                f64::NAN
            } else {
                8.0 * (t - 0.4).sin() + 1.0
            };
            ProfileSample {
                point: [0.10 * t.cos(), 0.10 + 0.12 * t.sin()],
                value,
            }
        })
        .collect()
}

fn profile<'a>(outline: &'a [[f64; 2]], samples: &'a [ProfileSample]) -> ProfilePlot<'a> {
    ProfilePlot {
        title: "FRA along the head profile",
        outline,
        samples,
        direction: [-1.0, 0.3],
        value_label: "FRA (rad/s² per N)",
        highlight: Some(12),
        max_line_fraction: 0.6,
    }
}

#[test]
fn profile_svg_has_labels_and_caption() {
    let (o, s) = (head_outline(), head_samples());
    let doc = profile_svg(&profile(&o, &s)).expect("svg");
    assert_svg(
        &doc,
        &[
            "FRA along the head profile",
            "x (m)",
            "y (m)",
            "FRA (rad/s² per N)",
            "Longest line",
            "force direction",
        ],
    );
    // Red (positive) and blue (negative) lines are both present.
    assert!(doc.contains("#C81E28") && doc.contains("#1E5AC8"));
}

#[test]
fn profile_odd_inputs() {
    let (o, s) = (head_outline(), head_samples());
    let p = profile(&o, &s);
    profile_svg(&ProfilePlot {
        samples: &[],
        highlight: None,
        ..p
    })
    .expect("outline only");
    profile_svg(&ProfilePlot { outline: &[], ..p }).expect("samples only");
    profile_svg(&ProfilePlot {
        highlight: Some(10_000),
        ..p
    })
    .expect("highlight out of range");
    let one = [ProfileSample {
        point: [0.0, 0.0],
        value: 2.0,
    }];
    profile_svg(&ProfilePlot {
        outline: &[],
        samples: &one,
        highlight: Some(0),
        ..p
    })
    .expect("single sample");
    let nan = [
        ProfileSample {
            point: [0.0, 0.0],
            value: f64::NAN,
        },
        ProfileSample {
            point: [f64::NAN, 1.0],
            value: 1.0,
        },
    ];
    profile_svg(&ProfilePlot { samples: &nan, ..p }).expect("NaN samples");
    let zero = [ProfileSample {
        point: [0.1, 0.1],
        value: 0.0,
    }];
    assert!(
        profile_svg(&ProfilePlot {
            samples: &zero,
            ..p
        })
        .expect("zero")
        .contains("are zero")
    );
    profile_svg(&ProfilePlot {
        outline: &[[f64::NAN, 0.0], [0.0, 0.0], [0.1, 0.0]],
        ..p
    })
    .expect("NaN vertex");

    assert!(matches!(
        profile_svg(&ProfilePlot {
            outline: &[],
            samples: &[],
            ..p
        }),
        Err(RenderError::Empty(_))
    ));
    assert!(matches!(
        profile_svg(&ProfilePlot {
            outline: &[[f64::NAN, f64::NAN]],
            samples: &[],
            ..p
        }),
        Err(RenderError::Empty(_))
    ));
    assert!(matches!(
        profile_svg(&ProfilePlot {
            direction: [0.0, 0.0],
            ..p
        }),
        Err(RenderError::InvalidInput(_))
    ));
    assert!(matches!(
        profile_svg(&ProfilePlot {
            direction: [f64::NAN, 1.0],
            ..p
        }),
        Err(RenderError::InvalidInput(_))
    ));
    assert!(matches!(
        profile_svg(&ProfilePlot {
            max_line_fraction: -1.0,
            ..p
        }),
        Err(RenderError::InvalidInput(_))
    ));
}

struct Signals {
    t: Vec<f64>,
    force: Vec<f64>,
    w: Vec<Vec<f64>>,
    acc: Vec<Vec<f64>>,
    labels: Vec<String>,
}

fn signals(n: usize) -> Signals {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 60.0 / n as f64).collect();
    let force = t
        .iter()
        .map(|&t| {
            if t < 12.0 {
                900.0 * (std::f64::consts::PI * t / 12.0).sin()
            } else {
                0.0
            }
        })
        .collect();
    let w = (0..2)
        .map(|k| {
            t.iter()
                .map(|&t| (20.0 - 2.0 * k as f64) * (1.0 - (-t / 8.0).exp()) * (-t / 30.0).exp())
                .collect()
        })
        .collect();
    let acc = (0..12)
        .map(|k| {
            t.iter()
                .map(|&t| {
                    (3000.0 - 200.0 * k as f64) * (-(t - 6.0).powi(2) / 20.0).exp()
                        - 400.0 * (-(t - 20.0).powi(2) / 80.0).exp()
                })
                .collect()
        })
        .collect();
    let labels = (0..12)
        .map(|k| format!("activation {:.0}%", k as f64 * 100.0 / 11.0))
        .collect();
    Signals {
        t,
        force,
        w,
        acc,
        labels,
    }
}

fn time_plot(s: &Signals) -> TimePlot<'_> {
    TimePlot {
        title: "Head response to a frontal blow",
        x: &s.t,
        x_label: "time (ms)",
        panels: vec![
            Panel {
                y_label: "ω (rad/s)",
                series: vec![
                    Series {
                        label: "model",
                        y: &s.w[0],
                    },
                    Series {
                        label: "simulation",
                        y: &s.w[1],
                    },
                ],
            },
            Panel {
                y_label: "α (rad/s²)",
                series: s
                    .acc
                    .iter()
                    .zip(&s.labels)
                    .map(|(a, l)| Series { label: l, y: a })
                    .collect(),
            },
        ],
        shade: Some(Series {
            label: "impact force",
            y: &s.force,
        }),
        shade_label: "force (N)",
    }
}

#[test]
fn time_plot_svg_and_png() {
    let s = signals(600);
    let p = time_plot(&s);
    let doc = time_plot_svg(&p).expect("svg");
    assert_svg(
        &doc,
        &[
            "Head response to a frontal blow",
            "time (ms)",
            "ω (rad/s)",
            "α (rad/s²)",
            "force (N)",
            "impact force",
            "activation 100%",
            "simulation",
        ],
    );
    let (w, h, px) = decode(&time_plot_png(&p).expect("png"));
    assert_eq!(w, 900);
    assert!(h >= 600, "height {h}");
    assert_not_flat(&px);
}

#[test]
fn time_plot_odd_inputs() {
    let s = signals(50);
    let p = time_plot(&s);
    assert!(matches!(
        time_plot_svg(&TimePlot {
            x: &[],
            ..p.clone()
        }),
        Err(RenderError::Empty(_))
    ));
    assert!(matches!(
        time_plot_png(&TimePlot {
            panels: vec![],
            ..p.clone()
        }),
        Err(RenderError::Empty(_))
    ));
    let short = [1.0, 2.0];
    let bad = TimePlot {
        shade: Some(Series {
            label: "F",
            y: &short,
        }),
        ..p.clone()
    };
    assert!(matches!(
        time_plot_svg(&bad),
        Err(RenderError::InvalidInput(_))
    ));

    let nan = [f64::NAN; 50];
    let all_nan = TimePlot {
        panels: vec![Panel {
            y_label: "ω (rad/s)",
            series: vec![Series {
                label: "NaN",
                y: &nan,
            }],
        }],
        shade: Some(Series {
            label: "F",
            y: &nan,
        }),
        ..p.clone()
    };
    assert!(
        time_plot_svg(&all_nan)
            .expect("all NaN")
            .contains("no finite values")
    );
    time_plot_png(&TimePlot {
        panels: vec![Panel {
            y_label: "empty",
            series: vec![],
        }],
        shade: None,
        ..p.clone()
    })
    .expect("panel without series");
    let one_x = [3.0];
    let one_y = [1.0];
    time_plot_png(&TimePlot {
        x: &one_x,
        panels: vec![Panel {
            y_label: "y",
            series: vec![Series {
                label: "one",
                y: &one_y,
            }],
        }],
        shade: None,
        ..p.clone()
    })
    .expect("single sample");
    // Twenty series get a gradient and a legend; many panels still render.
    let many: Vec<Series> = (0..20)
        .map(|k| Series {
            label: &s.labels[k % 12],
            y: &s.acc[k % 12],
        })
        .collect();
    let panels = (0..6)
        .map(|_| Panel {
            y_label: "α (rad/s²)",
            series: many.clone(),
        })
        .collect();
    time_plot_png(&TimePlot {
        panels,
        ..p.clone()
    })
    .expect("20 series × 6 panels");
    let lots: Vec<Series> = (0..60)
        .map(|k| Series {
            label: &s.labels[k % 12],
            y: &s.acc[k % 12],
        })
        .collect();
    assert!(
        time_plot_svg(&TimePlot {
            panels: vec![Panel {
                y_label: "α",
                series: lots
            }],
            ..p.clone()
        })
        .expect("60 series")
        .contains("more, last:")
    );
}

#[test]
fn time_plot_decimates_long_series() {
    let s = signals(1_000_000);
    let doc = time_plot_svg(&time_plot(&s)).expect("svg");
    assert!(doc.len() < 3_000_000, "SVG is {} bytes", doc.len());
}

#[test]
fn scatter_svg_and_odd_inputs() {
    let x: Vec<f64> = (0..40).map(|i| 100.0 + 60.0 * i as f64).collect();
    let y: Vec<f64> = x.iter().map(|v| 0.92 * v + 40.0).collect();
    let s = Scatter {
        title: "Predicted vs simulated peak",
        x: &x,
        y: &y,
        x_label: "simulated peak α (rad/s²)",
        y_label: "predicted peak α (rad/s²)",
        line: Some((0.92, 40.0)),
        line_label: "least-squares fit",
    };
    let doc = scatter_svg(&s).expect("svg");
    assert_svg(
        &doc,
        &[
            "Predicted vs simulated peak",
            "simulated peak α (rad/s²)",
            "predicted peak α (rad/s²)",
            "least-squares fit",
            "y = x",
        ],
    );
    scatter_svg(&Scatter {
        x: &[1.0],
        y: &[2.0],
        ..s
    })
    .expect("single point");
    scatter_svg(&Scatter {
        x: &[f64::NAN, 1.0],
        y: &[1.0, f64::INFINITY],
        line: Some((f64::NAN, 0.0)),
        ..s
    })
    .expect("no finite points");
    scatter_svg(&Scatter {
        x: &[1.0, 1.0],
        y: &[1.0, 1.0],
        line: Some((0.0, 5.0)),
        ..s
    })
    .expect("coincident");
    assert!(matches!(
        scatter_svg(&Scatter {
            x: &[],
            y: &[],
            ..s
        }),
        Err(RenderError::Empty(_))
    ));
    assert!(matches!(
        scatter_svg(&Scatter {
            x: &[1.0],
            y: &[],
            ..s
        }),
        Err(RenderError::InvalidInput(_))
    ));
}

#[test]
fn gradient_runs_blue_to_red() {
    let (r0, _, b0) = gradient_color(0.0);
    let (r1, _, b1) = gradient_color(1.0);
    assert!(b0 > r0 && r1 > b1);
}

/// The .npy writer writes what NumPy's own `numpy.save` writes, byte for
/// byte (`tools/oracle/gen_npy.py` made the fixtures with NumPy 2.4.6):
/// header, padding, shape notation (0-d, 1-d, empty, 2-d, 3-d) and
/// little-endian values with NaN, infinity and -0.0.
#[test]
fn npy_matches_numpys_own_writer() {
    let fixture = |name: &str| {
        std::fs::read(format!(
            "{}/tests/fixtures/npy/{name}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let grid: Vec<f64> = (0..3000).map(|k| k as f64 / 7.0).collect();
    let contact: Vec<f64> = (0..12).map(|k| (k as f64 - 5.5) * 1e-3).collect();
    let cases: [(&str, Vec<usize>, Vec<f64>); 7] = [
        (
            "a2.npy",
            vec![2, 3],
            vec![1.0, -2.5, 3.25, 1e-300, f64::NAN, f64::INFINITY],
        ),
        ("a1.npy", vec![4], vec![0.0, 1.0, 2.0, 3.0]),
        ("a3.npy", vec![2, 1, 2], vec![9.0, 8.0, 7.0, 6.0]),
        ("a0.npy", vec![], vec![-0.0]),
        ("empty.npy", vec![0], vec![]),
        ("grid.npy", vec![1000, 3], grid),
        ("contact.npy", vec![2, 3, 2], contact),
    ];
    for (name, shape, data) in &cases {
        let ours = npy_f64(shape, data).expect("npy");
        let numpy = fixture(name);
        let header = |b: &[u8]| {
            let n = 10 + u16::from_le_bytes([b[8], b[9]]) as usize;
            String::from_utf8_lossy(&b[..n.min(b.len())]).into_owned()
        };
        assert_eq!(header(&ours), header(&numpy), "{name}: header");
        assert!(ours == numpy, "{name}: the values' bytes differ");
    }
}

/// Writes sample pictures to /tmp/render-preview/ (run with `--ignored`).
#[test]
#[ignore = "writes preview pictures to /tmp/render-preview"]
fn preview() {
    let dir = std::path::Path::new("/tmp/render-preview");
    std::fs::create_dir_all(dir).expect("preview dir");
    let f = field(400, 300);
    let m = markers();
    std::fs::write(
        dir.join("heatmap.png"),
        heatmap_png(&heatmap(&f, &m, true)).expect("png"),
    )
    .expect("write");
    std::fs::write(
        dir.join("heatmap.svg"),
        heatmap_svg(&heatmap(&f, &m, true)).expect("svg"),
    )
    .expect("write");
    std::fs::write(
        dir.join("heatmap_seq.png"),
        heatmap_png(&heatmap(&f, &m, false)).expect("png"),
    )
    .expect("write");
    let (o, s) = (head_outline(), head_samples());
    std::fs::write(
        dir.join("profile.svg"),
        profile_svg(&profile(&o, &s)).expect("svg"),
    )
    .expect("write");
    let sig = signals(600);
    std::fs::write(
        dir.join("timeplot.png"),
        time_plot_png(&time_plot(&sig)).expect("png"),
    )
    .expect("write");
    std::fs::write(
        dir.join("timeplot.svg"),
        time_plot_svg(&time_plot(&sig)).expect("svg"),
    )
    .expect("write");
    let x: Vec<f64> = (0..40).map(|i| 100.0 + 60.0 * i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| 0.92 * v + 40.0 + 8.0 * (i % 7) as f64 - 24.0)
        .collect();
    let sc = Scatter {
        title: "Predicted vs simulated peak",
        x: &x,
        y: &y,
        x_label: "simulated peak α (rad/s²)",
        y_label: "predicted peak α (rad/s²)",
        line: Some((0.92, 40.0)),
        line_label: "least-squares fit",
    };
    std::fs::write(dir.join("scatter.svg"), scatter_svg(&sc).expect("svg")).expect("write");
}
