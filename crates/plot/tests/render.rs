//! Rendering every panel kind to SVG + PNG files and checking the results.

use dualctl_plot::{
    render_svg, save, BoxPanel, Figure, HeatmapPanel, HistogramPanel, LinePanel, Marker,
    MarkerShape, MeanCi, MeansPanel, Panel, PlotError, QqPanel, Series, VLine,
};
use std::path::{Path, PathBuf};

use crate::support;
use support::normal_sample;

/// Decodes a PNG: (width, height, number of non-white pixels).
fn png_stats(path: &Path) -> (u32, u32, usize) {
    let img = image::open(path).expect("PNG decodes").to_rgb8();
    let ink = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    (img.width(), img.height(), ink)
}

fn one_panel(title: &str, panel: impl Into<Panel>) -> Figure {
    Figure::new(title)
        .with_columns(1)
        .with_panel_size(640, 400)
        .with_panel(panel)
}

/// Saves `fig` into a fresh temp dir and checks the generic properties; returns the SVG
/// text and the count of non-background PNG pixels.
fn check_saved(fig: &Figure, texts: &[&str]) -> (String, usize) {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("fig");
    let paths = save(fig, &stem).expect("save");
    let svg_path = dir.path().join("fig.svg");
    let png_path = dir.path().join("fig.png");
    assert_eq!(paths, vec![svg_path.clone(), png_path.clone()]);
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    assert_eq!(
        entries,
        vec![png_path.clone(), svg_path.clone()],
        "nothing else written"
    );
    let (w, h, ink) = png_stats(&png_path);
    assert_eq!((w, h), fig.size_px());
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains(&format!("width=\"{w}\" height=\"{h}\"")));
    for t in texts {
        assert!(svg.contains(t), "SVG lacks {t:?}");
    }
    (svg, ink)
}

/// [`check_saved`] on [`one_panel`]`(title, panel)`: the SVG must also hold
/// the figure's `title`.
fn check_one(title: &str, panel: impl Into<Panel>, texts: &[&str]) -> (String, usize) {
    let (svg, ink) = check_saved(&one_panel(title, panel), texts);
    assert!(svg.contains(title), "SVG lacks the title {title:?}");
    (svg, ink)
}

fn sine(n: usize, f: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.01;
            (t, (f * t).sin())
        })
        .collect()
}

#[test]
fn line_panel() {
    let p = LinePanel::new("Step response", "t [s]", "θ [rad]")
        .with_series(Series::line("dual controller", sine(500, 2.0)))
        .with_series(Series::dashed("certainty equivalence", sine(500, 3.0)))
        .with_series(Series::points("measurements", sine(50, 1.0)).with_color((0, 0, 0)))
        .with_series(Series::line_and_points(
            "reference",
            vec![(0.0, 0.0), (5.0, 0.5)],
        ))
        .with_vline(VLine::new(3.0, "fault: nan"))
        .with_marker(Marker::new(1.0, 0.5, "start", MarkerShape::Triangle));
    let (_, ink) = check_one(
        "Figure 3",
        p,
        &[
            "Step response",
            "t [s]",
            "θ [rad]",
            "dual controller",
            "certainty equivalence",
            "measurements",
            "reference",
            "fault: nan",
            "start",
        ],
    );
    assert!(ink > 10_000, "only {ink} inked pixels");
}

#[test]
fn line_panel_log_y_skips_non_positive_values() {
    let pts: Vec<(f64, f64)> = (0..100)
        .map(|i| {
            (
                i as f64,
                if i % 10 == 0 {
                    -1.0
                } else {
                    10f64.powf(-(i as f64) / 20.0)
                },
            )
        })
        .chain([(100.0, 0.0), (101.0, f64::NAN)])
        .collect();
    let p = LinePanel::new("Error", "k", "|e|")
        .log_y(true)
        .with_series(Series::line("err", pts))
        .with_marker(Marker::new(5.0, 0.0, "not drawn", MarkerShape::Circle));
    let (svg, ink) = check_one("log", p, &["err", "|e|"]);
    assert!(
        !svg.contains("not drawn"),
        "a marker at y = 0 cannot sit on a log axis"
    );
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    assert!(ink > 5_000);
}

#[test]
fn equal_axes_give_equal_pixels_per_unit() {
    // The corners of a 1 × 1 square (plus a wide extent along x) as dots.
    let pts = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (4.0, 0.5)];
    let p = LinePanel::new("plane", "x [m]", "y [m]")
        .equal_axes(true)
        .with_series(Series::points("corners", pts));
    let svg = render_svg(&one_panel("", p)).unwrap();
    let circles: Vec<(f64, f64)> = svg
        .lines()
        .filter(|l| l.starts_with("<circle") && l.contains("r=\"3\""))
        .take(5) // the sixth is the legend glyph
        .map(|l| {
            let attr = |name: &str| -> f64 {
                let k = l.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
                l[k..].split('"').next().unwrap().parse().unwrap()
            };
            (attr("cx"), attr("cy"))
        })
        .collect();
    assert_eq!(circles.len(), 5, "{circles:?}");
    let dx = circles[1].0 - circles[0].0;
    let dy = circles[0].1 - circles[3].1;
    assert!(dx > 50.0, "{dx}");
    assert!(
        (dx - dy).abs() <= 1.0,
        "1 m is {dx} px along x but {dy} px along y"
    );
}

#[test]
fn box_panel() {
    let mut a = normal_sample(80, 1);
    a.extend([3.5, 9.0, f64::NAN]);
    let st = dualctl_plot::box_stats(&a).unwrap();
    assert_eq!((st.outliers.len(), st.extremes.len()), (1, 1), "{st:?}");
    let p = BoxPanel::new("Cost by controller", "J [-]")
        .with_group("dual", a)
        .with_group("cautious", normal_sample(40, 2))
        .with_group("empty group", vec![]);
    let (svg, ink) = check_one(
        "Boxplots",
        p,
        &[
            "Cost by controller",
            "J [-]",
            "dual",
            "cautious",
            "empty group",
        ],
    );
    assert!(svg.contains("outlier") && svg.contains("extreme"));
    assert!(ink > 5_000);
}

#[test]
fn box_panel_log_y() {
    let p = BoxPanel::new("Times", "t [s]")
        .log_y(true)
        .with_group("a", vec![1e-3, 2e-3, 5e-3, 0.0, -1.0, 1e-2, 1.0])
        .with_group("b", vec![0.0, -2.0]);
    let (_, ink) = check_one("log box", p, &["Times", "a", "b"]);
    assert!(ink > 3_000);
}

#[test]
fn means_panel() {
    let p = MeansPanel::new("Mean cost", "J [-]")
        .with_group(MeanCi::new("dual", 1.0, 0.8, 1.2))
        .with_group(MeanCi::new("cautious", 1.5, 1.1, 1.9))
        .with_group(MeanCi::new("missing", f64::NAN, f64::NAN, f64::NAN))
        .with_group(MeanCi::new("no ci", 2.0, f64::NAN, 2.5));
    let (_, ink) = check_one(
        "Means",
        p,
        &["Mean cost", "dual", "cautious", "missing", "no ci"],
    );
    assert!(ink > 5_000);
}

#[test]
fn histogram_panel() {
    let p = HistogramPanel::new("Cost distribution", "J [-]", normal_sample(300, 7))
        .normal_overlay(true);
    let (_, ink) = check_one(
        "Hist",
        p,
        &[
            "Cost distribution",
            "J [-]",
            "Frequency",
            "normal fit",
            "N = 300",
        ],
    );
    assert!(ink > 20_000);
    let p = HistogramPanel::new("fixed bins", "x", vec![1.0, 2.0, 2.0, 3.0]).with_bins(3);
    check_one("Hist2", p, &["fixed bins", "N = 4"]);
}

#[test]
fn qq_panel() {
    let p = QqPanel::new("Normal Q-Q of J", normal_sample(100, 3));
    let (_, ink) = check_one(
        "QQ",
        p,
        &[
            "Normal Q-Q of J",
            "Theoretical normal quantile",
            "Sample quantile",
            "n = 100",
        ],
    );
    assert!(ink > 5_000);
}

/// A Q-Q panel of 10^5 points draws a dot only where the pixel changes
/// (10^6 trials made a 742 MB SVG), and up to 10^4 points every one.
#[test]
fn qq_panel_of_a_huge_sample_draws_each_pixel_once() {
    let circles = |svg: &str| svg.matches("<circle").count();
    let big = normal_sample(100_000, 7);
    let (svg, ink) = check_one("QQ", QqPanel::new("big", big), &["n = 100000"]);
    // A monotone path through a 640 x 400 panel visits at most w + h
    // pixels (plus the legend's dot).
    assert!(circles(&svg) < 640 + 400, "{} dots", circles(&svg));
    assert!(circles(&svg) > 100, "{} dots", circles(&svg));
    assert!(svg.len() < 1_000_000, "{} bytes", svg.len());
    assert!(ink > 5_000);
    let (svg, _) = check_one(
        "QQ",
        QqPanel::new("at the threshold", normal_sample(10_000, 7)),
        &["n = 10000"],
    );
    assert!(circles(&svg) >= 10_000, "{} dots", circles(&svg));
}

#[test]
fn nan_and_empty_data_still_save() {
    let nan = f64::NAN;
    let fig = Figure::new("broken data")
        .with_columns(3)
        .with_panel_size(320, 240)
        .with_panel(LinePanel::new("empty", "t", "y"))
        .with_panel(
            LinePanel::new("all nan", "t", "y")
                .with_series(Series::line("s", vec![(nan, nan), (0.0, f64::INFINITY)]))
                .with_vline(VLine::new(nan, "nowhere")),
        )
        .with_panel(
            LinePanel::new("log of negatives", "t", "y")
                .log_y(true)
                .with_series(Series::line("neg", vec![(0.0, -1.0), (1.0, 0.0)])),
        )
        .with_panel(BoxPanel::new("box", "y").with_group("g", vec![nan]))
        .with_panel(MeansPanel::new("means", "y").with_group(MeanCi::new("g", nan, 0.0, 1.0)))
        .with_panel(
            HistogramPanel::new("hist", "x", vec![nan, f64::NEG_INFINITY]).normal_overlay(true),
        )
        .with_panel(QqPanel::new("qq", vec![]))
        .with_panel(
            BoxPanel::new("", "")
                .log_y(true)
                .with_group("neg", vec![-1.0]),
        );
    let (svg, ink) = check_saved(&fig, &["broken data", "all nan"]);
    assert_eq!(svg.matches("no data").count(), 8);
    assert!(ink > 1_000);
    assert_eq!(fig.size_px(), (960, 3 * 240 + Figure::TITLE_HEIGHT));

    // Degenerate but drawable data: a single point, constant samples.
    let fig = Figure::new("")
        .with_panel(
            LinePanel::new("one point", "t", "y").with_series(Series::line("p", vec![(1.0, 1.0)])),
        )
        .with_panel(HistogramPanel::new("constant", "x", vec![2.0; 10]).normal_overlay(true))
        .with_panel(QqPanel::new("single", vec![3.0]))
        .with_panel(BoxPanel::new("constant", "y").with_group("c", vec![1.0; 5]))
        .with_panel(
            LinePanel::new("huge", "t", "y")
                .with_series(Series::line("big", vec![(0.0, -1e308), (1.0, 1e308)])),
        );
    let (svg, _) = check_saved(&fig, &["one point", "constant", "single", "huge"]);
    assert_eq!(svg.matches("no data").count(), 0);

    // Empty strings everywhere and glyphs outside the font.
    let fig = Figure::new("")
        .with_panel(
            LinePanel::new("", "", "")
                .with_series(Series::line("", vec![(0.0, 1.0), (1.0, 2.0)]))
                .with_marker(Marker::new(0.5, 1.5, "", MarkerShape::Square))
                .with_vline(VLine::new(0.5, "")),
        )
        .with_panel(BoxPanel::new("", "").with_group("", vec![1.0, 2.0, 3.0]))
        .with_panel(MeansPanel::new("", "").with_group(MeanCi::new("", 1.0, 0.0, 2.0)))
        .with_panel(HistogramPanel::new("漢字 🙂", "", vec![1.0, 2.0]));
    check_saved(&fig, &["漢字 🙂"]);

    // No panels at all.
    let (svg, _) = check_saved(&Figure::new(""), &[]);
    assert!(svg.contains("no data"));
}

#[test]
fn grid_size_and_columns() {
    let p = || QqPanel::new("q", normal_sample(10, 1));
    let fig = Figure::new("t")
        .with_columns(2)
        .with_panel_size(300, 200)
        .with_panel(p())
        .with_panel(p())
        .with_panel(p());
    assert_eq!(fig.grid(), (2, 2));
    assert_eq!(fig.size_px(), (600, 440));
    // More columns than panels: the grid shrinks to the panels.
    let fig = Figure::new("").with_columns(5).with_panel(p());
    assert_eq!(fig.size_px(), (640, 400));
    check_saved(&fig, &["q"]);
}

#[test]
fn save_paths_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let fig = one_panel("x", QqPanel::new("q", normal_sample(10, 1)));
    let paths = save(&fig, &dir.path().join("run_0.5")).unwrap();
    assert_eq!(
        paths,
        vec![
            dir.path().join("run_0.5.svg"),
            dir.path().join("run_0.5.png")
        ]
    );
    let paths = save(&fig, &dir.path().join("again.png")).unwrap();
    assert_eq!(paths[0], dir.path().join("again.svg"));
    assert!(matches!(
        save(&fig, &dir.path().join("missing/dir/fig")),
        Err(PlotError::Io { .. })
    ));
    assert!(!dir.path().join("missing").exists());
    let tiny = Figure::new("")
        .with_panel_size(10, 10)
        .with_panel(QqPanel::new("q", vec![]));
    assert!(matches!(
        save(&tiny, &dir.path().join("tiny")),
        Err(PlotError::InvalidFigure(_))
    ));
    let huge = Figure::new("")
        .with_panel_size(20_000, 400)
        .with_panel(QqPanel::new("q", vec![]));
    assert!(matches!(
        render_svg(&huge),
        Err(PlotError::InvalidFigure(_))
    ));
}

#[test]
fn heatmap_panel() {
    let rows = vec!["spike, moderate".to_string(), "freeze, extreme".to_string()];
    let cols = vec![
        "EKF-DUA".to_string(),
        "UT-DUA".to_string(),
        "UT-HCE".to_string(),
    ];
    let values = vec![vec![0.0, 0.5, 1.0], vec![f64::NAN, 0.25, 0.75]];
    let labels = vec![
        vec!["ok".to_string(), "late".to_string(), "3/20".to_string()],
        vec![String::new(), "a".to_string(), "b".to_string()],
    ];
    let fig = one_panel(
        "Fault bench",
        HeatmapPanel::new("cells", rows, cols)
            .with_cells(values, labels)
            .with_caption("green: recovered and flagged; red: diverged"),
    );
    let (svg, ink) = check_saved(
        &fig,
        &["spike, moderate", "UT-HCE", "3/20", "green: recovered"],
    );
    assert!(ink > 10_000, "cells are filled: {ink}");
    // The three scale colours appear as fills.
    for v in [0.0, 0.5, 1.0, f64::NAN] {
        let (r, g, b) = HeatmapPanel::color(v);
        let hex = format!("#{r:02X}{g:02X}{b:02X}");
        assert!(svg.to_uppercase().contains(&hex), "{v}: {hex}");
    }
    assert_eq!(HeatmapPanel::color(-1.0), HeatmapPanel::color(0.0));
    assert_eq!(HeatmapPanel::color(7.0), HeatmapPanel::color(1.0));
}

#[test]
fn save_leaves_no_temporary_file_and_replaces_whole_files() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("fig");
    let fig = one_panel("one", QqPanel::new("q", vec![1.0, 2.0, 3.0]));
    save(&fig, &stem).unwrap();
    let first = std::fs::read(dir.path().join("fig.png")).unwrap();
    let fig2 = one_panel("two", QqPanel::new("q", vec![1.0, 5.0, 3.0, 8.0]));
    save(&fig2, &stem).unwrap();
    let second = std::fs::read(dir.path().join("fig.png")).unwrap();
    assert_ne!(first, second);
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    // A folder that cannot be written leaves nothing behind and names the file.
    let missing = dir.path().join("no/such/dir/fig");
    let e = save(&fig, &missing).unwrap_err().to_string();
    assert!(e.contains("fig.svg"), "{e}");
}

/// Issue 27, item 15: a PNG draws `‖` as `||` and subscripts as `_` and
/// the letters (the font's `‖` blurred into one grey bar, its `ᵣ` was
/// 3 px high), every text of every panel kind; the SVG keeps the text.
#[test]
fn png_text_is_readable_at_full_size() {
    assert_eq!(dualctl_plot::bitmap_text("‖pᵣ − p‖"), "||p_r − p||");
    assert_eq!(
        dualctl_plot::bitmap_text("Σₖ ‖pᵣ(k) − p(k)‖² |φᵣ − φ|"),
        "Σ_k ||p_r(k) − p(k)||² |φ_r − φ|"
    );
    let fig = |t: &str| {
        Figure::new(format!("{t} title"))
            .with_columns(2)
            .with_panel_size(400, 300)
            .with_panel(
                LinePanel::new(format!("{t} panel"), format!("{t} x"), format!("{t} y"))
                    .with_series(Series::line(format!("{t} s"), vec![(0.0, 0.0), (1.0, 1.0)]))
                    .with_vline(VLine::new(0.5, format!("{t} v"))),
            )
            .with_panel(
                BoxPanel::new(format!("{t} box"), format!("{t} y"))
                    .with_group(format!("{t} g"), vec![1.0, 2.0, 3.0, 4.0]),
            )
    };
    let unicode = dualctl_plot::render_png(&fig("‖pᵣ‖")).unwrap();
    let ascii = dualctl_plot::render_png(&fig("||p_r||")).unwrap();
    assert!(unicode == ascii, "the PNG does not write ‖pᵣ‖ as ||p_r||");
    assert!(render_svg(&fig("‖pᵣ‖")).unwrap().contains("‖pᵣ‖"));
}
