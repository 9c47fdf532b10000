//! Drawing of figures and panels on any plotters backend.
//!
//! [`svg`] and [`png`] render a whole [`Figure`] on the SVG and bitmap backends; both
//! go through [`draw_figure`] (figure title and grid of panels) and [`draw_panel`]
//! (panel title, then the panel kind's drawing function). The parts:
//!
//! - [`layout`] holds fonts and text fitting, margins, the pixel layout of one chart,
//!   axis ranges and ticks, the mesh and the frame;
//! - [`legend`] draws legend boxes with their glyphs and keeps them off the data;
//! - [`lines`] draws [`LinePanel`](crate::LinePanel)s (series, markers, vertical lines,
//!   log and equal axes) and holds the polyline stroker the other panels share;
//! - [`boxplot`] draws [`BoxPanel`](crate::BoxPanel)s;
//! - [`heatmap`] draws [`HeatmapPanel`](crate::HeatmapPanel)s;
//! - [`stats`] draws [`MeansPanel`](crate::MeansPanel)s,
//!   [`HistogramPanel`](crate::HistogramPanel)s and [`QqPanel`](crate::QqPanel)s.

mod boxplot;
mod heatmap;
mod layout;
mod legend;
mod lines;
mod stats;

use crate::axis::Axis;
use crate::{Figure, Panel, PlotError};
use boxplot::draw_box;
use image::ImageEncoder as _;
use layout::{
    anchored, ensure_font, fit_text, font, FIG_TITLE_PX, FONT, M_BOTTOM, M_LEFT, M_RIGHT, M_TOP,
    PANEL_TITLE_BAND, PANEL_TITLE_PX,
};
use lines::{draw_lines, y_limits};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use stats::{draw_histogram, draw_means, draw_qq};

/// What the renderer needs to know about a backend beyond [`DrawingBackend`].
trait Backend: DrawingBackend {
    /// Whether paths wider than 1 px are filled as polygons by plotters' own stroker
    /// (which needs the help described at [`stroke`](lines::stroke)) rather than stroked natively.
    const POLYGON_STROKES: bool;
}

impl Backend for SVGBackend<'_> {
    const POLYGON_STROKES: bool = false;
}

impl Backend for BitMapBackend<'_> {
    const POLYGON_STROKES: bool = true;
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;
type Area<DB> = DrawingArea<DB, Shift>;

pub(crate) fn svg(fig: &Figure) -> Result<String, PlotError> {
    ensure_font()?;
    let (w, h) = fig.validate()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present()?;
    }
    Ok(out)
}

pub(crate) fn png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    ensure_font()?;
    let (w, h) = fig.validate()?;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present()?;
    }
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&buf, w, h, image::ColorType::Rgb8)
        .map_err(|e| PlotError::Encode(e.to_string()))?;
    Ok(bytes)
}

fn draw_figure<DB: Backend>(root: &Area<DB>, fig: &Figure) -> Result<(), PlotError> {
    root.fill(&WHITE)?;
    let body = if fig.title.is_empty() {
        root.clone()
    } else {
        let (top, body) = root.split_vertically(Figure::TITLE_HEIGHT);
        let (w, h) = top.dim_in_pixel();
        let title = fit_text(&top, &fig.title, FIG_TITLE_PX, w.saturating_sub(20));
        top.draw(&Text::new(
            title,
            ((w / 2) as i32, (h / 2) as i32),
            anchored(font(FIG_TITLE_PX), HPos::Center, VPos::Center),
        ))?;
        body
    };
    let (rows, cols) = fig.grid();
    let cells = body.split_evenly((rows, cols));
    if fig.panels.is_empty() {
        no_data(&cells[0])?;
    }
    let forced = shared_y_limits(fig, &cells);
    for ((panel, cell), forced) in fig.panels.iter().zip(cells.iter()).zip(forced) {
        draw_panel(cell, panel, forced)?;
    }
    Ok(())
}

/// The part of a panel's cell below its title.
fn body_area<DB: Backend>(cell: &Area<DB>, title: &str) -> Area<DB> {
    if title.is_empty() {
        cell.clone()
    } else {
        cell.split_vertically(PANEL_TITLE_BAND).1
    }
}

fn panel_title(p: &Panel) -> &str {
    match p {
        Panel::Lines(p) => &p.title,
        Panel::Box(p) => &p.title,
        Panel::Means(p) => &p.title,
        Panel::Histogram(p) => &p.title,
        Panel::QQ(p) => &p.title,
        Panel::Heatmap(p) => &p.title,
    }
}

fn draw_panel<DB: Backend>(
    cell: &Area<DB>,
    panel: &Panel,
    forced_y: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let title = panel_title(panel);
    let area = if title.is_empty() {
        cell.clone()
    } else {
        let (top, rest) = cell.split_vertically(PANEL_TITLE_BAND);
        let (w, h) = top.dim_in_pixel();
        let t = fit_text(&top, title, PANEL_TITLE_PX, w.saturating_sub(12));
        top.draw(&Text::new(
            t,
            ((w / 2) as i32, (h / 2 + 2) as i32),
            anchored(font(PANEL_TITLE_PX), HPos::Center, VPos::Center),
        ))?;
        rest
    };
    match panel {
        Panel::Lines(p) => draw_lines(&area, p, forced_y),
        Panel::Box(p) => draw_box(&area, p),
        Panel::Means(p) => draw_means(&area, p),
        Panel::Histogram(p) => draw_histogram(&area, p),
        Panel::QQ(p) => draw_qq(&area, p),
        Panel::Heatmap(p) => heatmap::draw_heatmap(&area, p),
    }
}

fn no_data<DB: Backend>(area: &Area<DB>) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let (x0, y0) = (M_LEFT as i32 + 10, M_TOP as i32);
    let (x1, y1) = (w as i32 - M_RIGHT as i32, h as i32 - M_BOTTOM as i32 - 10);
    area.draw(&Rectangle::new(
        [(x0, y0), (x1.max(x0 + 1), y1.max(y0 + 1))],
        RGBColor(160, 160, 160).stroke_width(1),
    ))?;
    area.draw(&Text::new(
        "no data",
        ((x0 + x1) / 2, (y0 + y1) / 2),
        anchored(
            (FONT, 16.0).into_font().color(&RGBColor(120, 120, 120)),
            HPos::Center,
            VPos::Center,
        ),
    ))?;
    Ok(())
}

/// The y limits each panel is drawn with when it shares them: line panels
/// given one `y_range` (`share_y`) keep one scale after each has padded it
/// and made room for its legend, so all are drawn on the union of their
/// final limits (`None`: the panel's own).
fn shared_y_limits<DB: Backend>(fig: &Figure, cells: &[Area<DB>]) -> Vec<Option<(f64, f64)>> {
    let own: Vec<Option<(f64, f64)>> = fig
        .panels
        .iter()
        .zip(cells.iter())
        .map(|(panel, cell)| match panel {
            Panel::Lines(p) if p.y_range.is_some() => y_limits(&body_area(cell, &p.title), p),
            _ => None,
        })
        .collect();
    let key = |panel: &Panel| match panel {
        Panel::Lines(p) => p.y_range.map(|r| (r, p.log_y)),
        _ => None,
    };
    fig.panels
        .iter()
        .zip(&own)
        .map(|(panel, mine)| {
            mine.and_then(|_| {
                fig.panels
                    .iter()
                    .zip(&own)
                    .filter(|(q, _)| key(q) == key(panel))
                    .filter_map(|(_, l)| *l)
                    .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LinePanel, Series};

    /// A panel whose five legend entries cover data in every spot (so its
    /// legend needs headroom), and a quiet one, both on `y_range` (0, 1).
    fn pair() -> Figure {
        let wave = |f: f64, a: f64| -> Vec<(f64, f64)> {
            (0..=400)
                .map(|i| {
                    let t = f64::from(i) / 10.0;
                    (t, a * (0.5 + 0.5 * (f * t).sin()))
                })
                .collect()
        };
        let mut busy = LinePanel::new("busy", "t", "y");
        for (k, f) in [0.3, 0.7, 1.1, 1.9, 2.3].into_iter().enumerate() {
            busy = busy.with_series(Series::line(format!("s{k}"), wave(f, 1.0)));
        }
        busy.y_range = Some((0.0, 1.0));
        let mut quiet =
            LinePanel::new("quiet", "t", "y").with_series(Series::line("q", wave(0.2, 0.1)));
        quiet.y_range = Some((0.0, 1.0));
        Figure::new("pair")
            .with_columns(2)
            .with_panel(busy)
            .with_panel(quiet)
    }

    #[test]
    fn panels_sharing_a_y_range_keep_one_scale_after_legend_headroom() {
        let fig = pair();
        let (w, h) = fig.validate().unwrap();
        let mut out = String::new();
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        let body = root.split_vertically(Figure::TITLE_HEIGHT).1;
        let cells = body.split_evenly((1, 2));
        let own: Vec<(f64, f64)> = fig
            .panels
            .iter()
            .zip(&cells)
            .map(|(p, c)| match p {
                Panel::Lines(p) => y_limits(&body_area(c, &p.title), p).unwrap(),
                _ => unreachable!(),
            })
            .collect();
        // The busy panel raised its top for the legend, the quiet one did not...
        assert!(own[0].1 > own[1].1 + 0.05, "{own:?}");
        // ...and both are drawn on the busy one's limits.
        let shared = shared_y_limits(&fig, &cells);
        assert_eq!(shared, vec![Some(own[0]), Some(own[0])]);
    }
}
