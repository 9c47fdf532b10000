//! Fonts and text, margins, and the layout of one chart: axis ranges and ticks, the
//! mesh, the plotting area and its frame.

use super::{Area, Backend, Chart};
use crate::axis::Axis;
use crate::{PlotError, Rgb};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::OnceLock;

// ---------------------------------------------------------------- fonts and text

/// Font family name under which the embedded font is registered (and which SVG names).
pub(super) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

pub(super) const FIG_TITLE_PX: f64 = 22.0;
pub(super) const PANEL_TITLE_PX: f64 = 16.0;
pub(super) const PANEL_TITLE_BAND: u32 = 28;
const TICK_PX: f64 = 12.0;
const DESC_PX: f64 = 14.0;
pub(super) const LEGEND_PX: f64 = 12.0;

pub(super) const M_TOP: u32 = 8;
pub(super) const M_RIGHT: u32 = 20;
pub(super) const M_LEFT: u32 = 6;
pub(super) const M_BOTTOM: u32 = 4;

pub(super) const INK: RGBColor = RGBColor(20, 20, 20);

pub(super) fn ensure_font() -> Result<(), PlotError> {
    static INIT: OnceLock<Result<(), String>> = OnceLock::new();
    INIT.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "the embedded DejaVuSans.ttf could not be parsed".to_string())
    })
    .clone()
    .map_err(PlotError::Font)
}

pub(super) fn font(px: f64) -> TextStyle<'static> {
    (FONT, px).into_font().color(&INK)
}

pub(super) fn anchored(style: TextStyle<'static>, h: HPos, v: VPos) -> TextStyle<'static> {
    style.pos(Pos::new(h, v))
}

pub(super) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

pub(super) fn text_width<DB: Backend>(area: &Area<DB>, text: &str, px: f64) -> u32 {
    if text.is_empty() {
        return 0;
    }
    area.estimate_text_size(text, &font(px))
        .map(|(w, _)| w)
        .unwrap_or((text.chars().count() as f64 * px * 0.6) as u32)
}

/// Shortens `text` with an ellipsis until it fits into `max_w` pixels.
pub(super) fn fit_text<DB: Backend>(area: &Area<DB>, text: &str, px: f64, max_w: u32) -> String {
    if text_width(area, text, px) <= max_w {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    for keep in (1..chars.len()).rev() {
        let s: String = chars[..keep].iter().collect::<String>() + "…";
        if text_width(area, &s, px) <= max_w {
            return s;
        }
    }
    "…".to_string()
}

// ---------------------------------------------------------------- layout and axes

/// Pixel layout of one chart inside its panel area.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    /// Width of the y tick-label + description area.
    pub(super) left: u32,
    /// Height of the x tick-label + description area.
    pub(super) bottom: u32,
    /// Plotting area size.
    pub(super) plot_w: u32,
    pub(super) plot_h: u32,
}

pub(super) fn layout<DB: Backend>(area: &Area<DB>, y: &Axis, x_desc: bool, y_desc: bool) -> Layout {
    let widest = y
        .major_ticks()
        .iter()
        .map(|&v| text_width(area, &y.label(v), TICK_PX))
        .max()
        .unwrap_or(0);
    let left = widest + 12 + if y_desc { 24 } else { 4 };
    let (aw, _) = area.dim_in_pixel();
    Layout {
        left,
        bottom: bottom_band(x_desc),
        plot_w: aw.saturating_sub(M_LEFT + M_RIGHT + left).max(10),
        plot_h: plot_height(area, x_desc),
    }
}

/// Height of the x tick-label (+ description) area.
fn bottom_band(x_desc: bool) -> u32 {
    if x_desc {
        48
    } else {
        28
    }
}

/// Height of the plotting area (it does not depend on the axis ranges).
pub(super) fn plot_height<DB: Backend>(area: &Area<DB>, x_desc: bool) -> u32 {
    let (_, ah) = area.dim_in_pixel();
    ah.saturating_sub(M_TOP + M_BOTTOM + bottom_band(x_desc))
        .max(10)
}

pub(super) fn x_ticks_for(area_w: u32) -> usize {
    ((area_w.saturating_sub(90)) / 85).clamp(3, 10) as usize
}

pub(super) fn y_ticks_for(area_h: u32) -> usize {
    ((area_h.saturating_sub(80)) / 45).clamp(3, 10) as usize
}

/// Expands a data range `[lo, hi]` by `pad` (a fraction of the span; of the log span on a
/// log axis) and makes degenerate ranges non-empty.
pub(super) fn padded(lo: f64, hi: f64, pad: f64, log: bool) -> (f64, f64) {
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let (a, b) = if b - a <= 1e-12 {
            (a - 0.5, b + 0.5)
        } else {
            let p = (b - a) * pad;
            (a - p, b + p)
        };
        let (a, b) = (a.max(-300.0), b.min(300.0));
        return (10f64.powf(a), 10f64.powf(b));
    }
    let (lo, hi) = (lo.max(-1e300), hi.min(1e300));
    let span = hi - lo;
    if span <= 1e-300 * lo.abs().max(hi.abs()).max(1.0) || !span.is_finite() {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    (lo - span * pad, hi + span * pad)
}

/// Least distance in pixels between the outermost data point and the plotting frame, so
/// that 2 px strokes, dots and markers (radius ≤ 6 px) stay strictly inside the frame.
const EDGE_PX: f64 = 8.0;

/// Padding fraction for [`padded`]: `frac`, raised so that the data keeps at least
/// [`EDGE_PX`] pixels from both ends of an axis `plot_px` pixels long.
pub(super) fn pad_fraction(frac: f64, plot_px: u32) -> f64 {
    // The data span takes `1 / (1 + 2 pad)` of the axis, so the margin is
    // `pad / (1 + 2 pad) * plot_px` pixels.
    let free = f64::from(plot_px) - 2.0 * EDGE_PX;
    let need = if free > 1.0 { EDGE_PX / free } else { 1.0 };
    frac.max(need.min(1.0))
}

/// Min and max of an iterator of finite values.
pub(super) fn extent(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    vals.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((a, b)) => Some((a.min(v), b.max(v))),
    })
}

pub(super) fn make_chart<'a, DB: Backend>(
    area: &'a Area<DB>,
    x: Axis,
    y: Axis,
    lay: Layout,
    descs: (&str, &str),
    x_grid: bool,
) -> Result<Chart<'a, DB>, PlotError> {
    let (xt, yt) = (x.max_ticks, y.max_ticks);
    let mut chart = ChartBuilder::on(area)
        .margin_top(M_TOP)
        .margin_right(M_RIGHT)
        .margin_left(M_LEFT)
        .margin_bottom(M_BOTTOM)
        .x_label_area_size(lay.bottom)
        .y_label_area_size(lay.left)
        .build_cartesian_2d(x, y)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(xt)
        .y_labels(yt)
        .max_light_lines(6)
        .bold_line_style(RGBColor(0, 0, 0).mix(0.13))
        .light_line_style(RGBColor(0, 0, 0).mix(0.04))
        .axis_style(INK)
        .label_style(font(TICK_PX))
        .axis_desc_style(font(DESC_PX));
    if !x_grid {
        mesh.disable_x_mesh();
    }
    if !descs.0.is_empty() {
        mesh.x_desc(descs.0);
    }
    if !descs.1.is_empty() {
        mesh.y_desc(descs.1);
    }
    mesh.draw()?;
    Ok(chart)
}

/// The plotting area of a chart in its own pixel coordinates.
pub(super) fn pixel_area<DB: Backend>(chart: &Chart<'_, DB>) -> Area<DB> {
    chart.plotting_area().strip_coord_spec()
}

/// Data → plotting-area-local pixel coordinates.
pub(super) fn to_local<DB: Backend>(chart: &Chart<'_, DB>, p: (f64, f64)) -> (i32, i32) {
    let (bx, by) = chart.plotting_area().get_base_pixel();
    let (x, y) = chart.backend_coord(&p);
    (x - bx, y - by)
}

pub(super) fn draw_frame<DB: Backend>(chart: &Chart<'_, DB>) -> Result<(), PlotError> {
    let px = pixel_area(chart);
    let (w, h) = px.dim_in_pixel();
    px.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        INK.stroke_width(1),
    ))?;
    Ok(())
}

/// Fits category names into the per-group width.
pub(super) fn category_axis<DB: Backend>(area: &Area<DB>, names: &[String], lay: &Layout) -> Axis {
    let n = names.len().max(1) as u32;
    let per = (lay.plot_w / n).saturating_sub(6).max(12);
    Axis::category(
        names
            .iter()
            .map(|s| fit_text(area, s, TICK_PX, per))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_keeps_data_off_the_frame() {
        for px in [10u32, 16, 17, 30, 120, 300, 2000] {
            let pad = pad_fraction(0.05, px);
            assert!((0.05..=1.0).contains(&pad));
            let margin = pad / (1.0 + 2.0 * pad) * f64::from(px);
            assert!(
                margin >= EDGE_PX.min(f64::from(px) / 3.0) - 1e-9,
                "{px}: {margin}"
            );
        }
        assert_eq!(pad_fraction(0.05, 2000), 0.05);
    }
    #[test]
    fn padding_handles_degenerate_ranges() {
        assert_eq!(padded(0.0, 0.0, 0.05, false), (-1.0, 1.0));
        let (a, b) = padded(5.0, 5.0, 0.05, false);
        assert!(a < 5.0 && b > 5.0);
        let (a, b) = padded(-1e308, 1e308, 0.05, false);
        assert!(a.is_finite() && b.is_finite() && (b - a).is_finite());
        let (a, b) = padded(1e-3, 1e-3, 0.05, true);
        assert!(a > 0.0 && a < 1e-3 && b > 1e-3);
    }
}
