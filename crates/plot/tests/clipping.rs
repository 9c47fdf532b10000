//! Regression tests: everything a line panel draws for its series stays strictly inside
//! the plotting frame of the PNG, also for single-sample spikes and dips.
//!
//! plotters strokes 2 px paths as one polygon with unlimited inner miter joins, so a
//! spike used to grow a 1 px sliver reaching far beyond the spike: below the frame for an
//! upward spike, up into the title band for a downward dip.

use dualctl_plot::{render_png, Figure, LinePanel, Marker, MarkerShape, Series};
use image::RgbImage;

use crate::support;

/// The frame / axis colour of the renderer.
const INK: [u8; 3] = [20, 20, 20];
const GREEN: (u8, u8, u8) = (0, 170, 0);
const BLUE: (u8, u8, u8) = (0, 0, 220);

fn is_green(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    g > r + 60 && g > b + 60
}

fn is_blue(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    b > r + 60 && b > g + 60
}

fn png(fig: &Figure) -> RgbImage {
    let bytes = render_png(fig).expect("renders");
    let img = image::load_from_memory(&bytes)
        .expect("PNG decodes")
        .to_rgb8();
    assert_eq!((img.width(), img.height()), fig.size_px());
    img
}

/// Longest run of frame-coloured pixels along each line (rows if `rows`, else columns).
fn ink_runs(img: &RgbImage, rows: bool) -> Vec<u32> {
    let (n, len) = if rows {
        (img.height(), img.width())
    } else {
        (img.width(), img.height())
    };
    (0..n)
        .map(|i| {
            let (mut best, mut cur) = (0, 0);
            for j in 0..len {
                let (x, y) = if rows { (j, i) } else { (i, j) };
                if img.get_pixel(x, y).0 == INK {
                    cur += 1;
                    best = best.max(cur);
                } else {
                    cur = 0;
                }
            }
            best
        })
        .collect()
}

/// The plotting frame `(left, top, right, bottom)` of a one-panel figure: the outermost
/// rows and columns holding a frame-coloured run nearly as long as the longest one.
fn frame(img: &RgbImage) -> (u32, u32, u32, u32) {
    let ends = |runs: Vec<u32>| {
        let max = *runs.iter().max().unwrap();
        assert!(max > 50, "no frame found");
        let long: Vec<u32> = (0..runs.len() as u32)
            .filter(|&i| runs[i as usize] * 10 >= max * 9)
            .collect();
        (long[0], *long.last().unwrap())
    };
    let (top, bottom) = ends(ink_runs(img, true));
    let (left, right) = ends(ink_runs(img, false));
    assert!(right > left + 50 && bottom > top + 30, "implausible frame");
    (left, top, right, bottom)
}

/// Pixels matching `pick`: how many lie on or outside the frame, and the extreme rows
/// `(topmost, bottommost)` of those inside.
fn census(img: &RgbImage, pick: fn([u8; 3]) -> bool) -> (usize, Option<(u32, u32)>) {
    let (l, t, r, b) = frame(img);
    let mut outside = 0;
    let mut rows: Option<(u32, u32)> = None;
    for (x, y, p) in img.enumerate_pixels() {
        if !pick(p.0) {
            continue;
        }
        if x <= l || x >= r || y <= t || y >= b {
            outside += 1;
        } else {
            rows = Some(rows.map_or((y, y), |(a, c)| (a.min(y), c.max(y))));
        }
    }
    (outside, rows)
}

/// A smooth curve between 2 and 5 over 40 s.
fn smooth(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = 40.0 * i as f64 / (n - 1) as f64;
            (t, 3.5 + 1.5 * (0.3 * t).sin())
        })
        .collect()
}

fn spike_figure(width: u32, height: u32) -> Figure {
    // Single-sample spikes up to 7 (their slivers used to reach below the frame), the
    // first at t ≈ 12 s; where exactly a sliver ends depends on the pixel geometry, so
    // there are a few of them.
    let mut up = smooth(800);
    for i in [240, 333, 517, 650] {
        up[i].1 = 7.0;
    }
    // Single-sample dips to 0.5 (their slivers used to reach up
    // through the frame into the panel title band), the first at t ≈ 6 s.
    let mut down: Vec<(f64, f64)> = smooth(800).iter().map(|&(t, y)| (t, y - 0.3)).collect();
    for i in [120, 290, 455, 700] {
        down[i].1 = 0.5;
    }
    Figure::new("Spikes")
        .with_columns(1)
        .with_panel_size(width, height)
        .with_panel(
            LinePanel::new("(e.i) Control input", "t [s]", "‖τ‖ [N m]")
                .with_series(Series::line("spike", up).with_color(GREEN))
                .with_series(Series::line("dip", down).with_color(BLUE)),
        )
}

#[test]
fn single_sample_spikes_stay_inside_the_frame() {
    for (w, h) in [(640, 400), (620, 368), (500, 300), (300, 220), (1000, 700)] {
        let img = png(&spike_figure(w, h));
        let (_, t, _, b) = frame(&img);
        let (out, rows) = census(&img, is_green);
        assert_eq!(
            out, 0,
            "{w}x{h}: {out} spike-series pixels on/outside the frame"
        );
        let (top, _) = rows.expect("spike series drawn");
        // The y range holds the spike, with padding between it and the frame.
        assert!(
            top >= t + 3,
            "{w}x{h}: spike touches the top frame ({top} vs {t})"
        );
        assert!(
            top <= t + 40,
            "{w}x{h}: spike not drawn up to 7 ({top} vs {t})"
        );
        let (out, rows) = census(&img, is_blue);
        assert_eq!(
            out, 0,
            "{w}x{h}: {out} dip-series pixels on/outside the frame"
        );
        let (_, bottom) = rows.expect("dip series drawn");
        assert!(bottom + 3 <= b, "{w}x{h}: dip touches the bottom frame");
        assert!(bottom + 40 >= b, "{w}x{h}: dip not drawn down to 0.5");
    }
}

#[test]
fn noisy_series_and_markers_stay_inside_the_frame() {
    // Dense, noisy data with isolated spikes both ways (like a control input under
    // estimation noise), several samples per pixel column.
    let mut u = support::uniform(7);
    let mut pts = smooth(4000);
    for (i, p) in pts.iter_mut().enumerate() {
        p.1 += 0.4 * (u() - 0.5);
        if i % 397 == 0 {
            p.1 += if i % 2 == 0 { 3.0 } else { -3.0 } * u();
        }
    }
    let (lo, hi) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    // A trajectory reversing sharply in x as well.
    let zigzag: Vec<(f64, f64)> = (0..60)
        .map(|i| {
            let x = if i % 2 == 0 { 0.0 } else { 40.0 };
            (x, lo + (hi - lo) * f64::from(i) / 59.0)
        })
        .collect();
    let fig = Figure::new("Noisy")
        .with_columns(1)
        .with_panel_size(620, 368)
        .with_panel(
            LinePanel::new("(e.ii) Control input", "t [s]", "‖τ‖ [N m]")
                .with_series(Series::line("noisy", pts).with_color(GREEN))
                .with_series(Series::dashed("zigzag", zigzag).with_color(BLUE))
                .with_marker(Marker::new(40.0, hi, "corner", MarkerShape::Square))
                .with_marker(Marker::new(0.0, lo, "other", MarkerShape::Triangle)),
        );
    let img = png(&fig);
    for pick in [is_green as fn([u8; 3]) -> bool, is_blue] {
        let (out, rows) = census(&img, pick);
        assert_eq!(out, 0, "{out} series pixels on/outside the frame");
        assert!(rows.is_some());
    }
}
