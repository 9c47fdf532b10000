//! Line panels ([`LinePanel`]): series as lines, dots or dashes, labelled markers and
//! vertical lines, log y and equal axes; and the polyline stroker ([`stroke`]) that the
//! other panels use too.

use super::layout::{
    anchored, draw_frame, fit_text, font, layout, make_chart, pad_fraction, padded, pixel_area,
    plot_height, rgb, text_width, to_local, x_ticks_for, y_ticks_for, Layout, FONT, INK, LEGEND_PX,
};
use super::legend::{best_spot, draw_legend, legend_size, Entry, Glyph, Occupancy, LEGEND_INSET};
use super::{no_data, Area, Backend};
use crate::axis::Axis;
use crate::{LinePanel, MarkerShape, PlotError, SeriesStyle, PALETTE};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

const VLINE_COLOR: RGBColor = RGBColor(190, 30, 30);

/// Splits a series into runs of points that can be placed on the axes.
pub(super) fn runs(points: &[(f64, f64)], x: &Axis, y: &Axis) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(px, py) in points {
        if x.accepts(px) && y.accepts(py) {
            cur.push((px, py));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A vertex whose two segments meet at less than this angle's cosine (60°) ends one
/// sub-path and starts the next in [`stroke`].
const SHARP_COS: f64 = 0.5;

/// Whether the polyline `a → b → c` turns so sharply at `b` that the angle between the
/// segments is below 60° (a spike or a reversal).
fn is_sharp(a: (i32, i32), b: (i32, i32), c: (i32, i32)) -> bool {
    let u = (f64::from(a.0 - b.0), f64::from(a.1 - b.1));
    let v = (f64::from(c.0 - b.0), f64::from(c.1 - b.1));
    let dot = u.0 * v.0 + u.1 * v.1;
    dot > SHARP_COS * u.0.hypot(u.1) * v.0.hypot(v.1)
}

/// Strokes a polyline given in pixel coordinates of `px`, optionally dashed
/// (`(dash, gap)` in pixels).
///
/// plotters-backend (0.3.7) rasterises a path wider than 1 px as one polygon whose
/// vertices at the joins are the intersections of the offset edges, and caps only the
/// outer side of a join. At a sharp turn the *inner* intersection lies about as far beyond
/// the vertex as the spike is long, so a single-sample spike grows a 1 px sliver reaching
/// far outside the spike, and since plotters does not clip, outside the plotting area
/// (into the axis labels or the title band). So on such backends the path is split at
/// every vertex sharper than 60°: every join plotters then sees keeps the outline within
/// two stroke half-widths of the vertex. SVG strokes natively (miter limit 4), so there
/// the path stays whole.
pub(super) fn stroke<DB: Backend>(
    px: &Area<DB>,
    pts: &[(i32, i32)],
    style: ShapeStyle,
    dash: Option<(u32, u32)>,
) -> Result<(), PlotError> {
    let mut v: Vec<(i32, i32)> = Vec::with_capacity(pts.len());
    for &q in pts {
        if v.last() != Some(&q) {
            v.push(q);
        }
    }
    let mut start = 0;
    for i in 1..v.len() {
        if i + 1 < v.len() && !(DB::POLYGON_STROKES && is_sharp(v[i - 1], v[i], v[i + 1])) {
            continue;
        }
        let part = &v[start..=i];
        match dash {
            Some((d, g)) => px.draw(&DashedPathElement::new(part.iter().copied(), d, g, style))?,
            None => px.draw(&PathElement::new(part.to_vec(), style))?,
        }
        start = i;
    }
    Ok(())
}

/// Clips a polyline in pixel coordinates to the rectangle `[0, max.0] × [0, max.1]`
/// (Liang–Barsky per segment): the parts inside, each a polyline of at least two points.
pub(super) fn clip_polyline(pts: &[(i32, i32)], max: (i32, i32)) -> Vec<Vec<(i32, i32)>> {
    let (w, h) = (f64::from(max.0), f64::from(max.1));
    let mut out: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut cur: Vec<(i32, i32)> = Vec::new();
    let flush = |cur: &mut Vec<(i32, i32)>, out: &mut Vec<Vec<(i32, i32)>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for seg in pts.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let (x0, y0) = (f64::from(a.0), f64::from(a.1));
        let (dx, dy) = (f64::from(b.0) - x0, f64::from(b.1) - y0);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (pv, qv) in [(-dx, x0), (dx, w - x0), (-dy, y0), (dy, h - y0)] {
            if pv == 0.0 {
                if qv < 0.0 {
                    visible = false;
                }
            } else {
                let r = qv / pv;
                if pv < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            flush(&mut cur, &mut out);
            continue;
        }
        let at = |t: f64| ((x0 + t * dx).round() as i32, (y0 + t * dy).round() as i32);
        let (p, q) = (at(t0), at(t1));
        if t0 > 0.0 || cur.last() != Some(&p) {
            flush(&mut cur, &mut out);
            cur.push(p);
        }
        cur.push(q);
        if t1 < 1.0 {
            flush(&mut cur, &mut out);
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// The y limits `(lo, hi)` a line panel is drawn with in `area` (its data's or
/// `y_range`, padded, raised for the legend when needed); `None` with no data.
pub(super) fn y_limits<DB: Backend>(area: &Area<DB>, p: &LinePanel) -> Option<(f64, f64)> {
    limits(area, p, None).map(|l| (l.y_lo, l.y_hi))
}

/// Where a line panel's axes go: the x and y limits and the layout.
struct Limits {
    x_lo: f64,
    x_hi: f64,
    y_lo: f64,
    y_hi: f64,
    lay: Layout,
}

/// The limits of `p` in `area`; with `forced_y`, those y limits exactly (no
/// padding, no headroom: a group of panels drawn on one scale).
fn limits<DB: Backend>(
    area: &Area<DB>,
    p: &LinePanel,
    forced_y: Option<(f64, f64)>,
) -> Option<Limits> {
    let probe_y = if p.log_y {
        Axis::log(1.0, 10.0)
    } else {
        Axis::linear(0.0, 1.0)
    };
    let probe_x = Axis::linear(0.0, 1.0);
    let ok = |(x, y): (f64, f64)| probe_x.accepts(x) && probe_y.accepts(y);
    let pts = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(p.markers.iter().map(|m| (m.x, m.y)))
        .filter(|&q| ok(q));
    let (xr, yr) = pts.fold(None, |acc: Option<((f64, f64), (f64, f64))>, (x, y)| {
        Some(match acc {
            None => ((x, x), (y, y)),
            Some(((a, b), (c, d))) => ((a.min(x), b.max(x)), (c.min(y), d.max(y))),
        })
    })?;
    let (mut x_lo, mut x_hi) = xr;
    for v in p.vlines.iter().filter(|v| v.x.is_finite()) {
        x_lo = x_lo.min(v.x);
        x_hi = x_hi.max(v.x);
    }
    let yr = match p.y_range {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi && (!p.log_y || lo > 0.0) => {
            (lo, hi)
        }
        _ => yr,
    };
    let (_, ah) = area.dim_in_pixel();
    let yt = y_ticks_for(ah);
    let mk_y = |lo, hi| {
        if p.log_y {
            Axis::log(lo, hi).with_max_ticks(yt)
        } else {
            Axis::linear(lo, hi).with_max_ticks(yt)
        }
    };
    let descs = (!p.x_label.is_empty(), !p.y_label.is_empty());
    // The plot height does not depend on the y range, the plot width does (through the
    // width of the y tick labels), so pad y first, then lay out, then pad x.
    let y_pad = pad_fraction(0.05, plot_height(area, descs.0));
    let (mut y_lo, mut y_hi) = forced_y.unwrap_or_else(|| padded(yr.0, yr.1, y_pad, p.log_y));
    let mut lay = layout(area, &mk_y(y_lo, y_hi), descs.0, descs.1);
    let x_pad = pad_fraction(0.03, lay.plot_w);
    let (mut x_lo, mut x_hi) = padded(x_lo, x_hi, x_pad, false);
    if p.equal_axes && !p.log_y {
        // Same units per pixel on both axes; iterate once because the y tick labels (and so
        // the plot width) depend on the y range.
        let equalise = |lay: &Layout| {
            let sx = (x_hi - x_lo) / f64::from(lay.plot_w);
            let sy = (y_hi - y_lo) / f64::from(lay.plot_h);
            let s = sx.max(sy);
            let (cx, cy) = ((x_lo + x_hi) / 2.0, (y_lo + y_hi) / 2.0);
            let (hw, hh) = (
                s * f64::from(lay.plot_w) / 2.0,
                s * f64::from(lay.plot_h) / 2.0,
            );
            (cx - hw, cx + hw, cy - hh, cy + hh)
        };
        let (_, _, a, b) = equalise(&lay);
        let lay2 = layout(area, &mk_y(a, b), descs.0, descs.1);
        lay.left = lay.left.max(lay2.left);
        lay.plot_w = lay.plot_w.min(lay2.plot_w);
        (x_lo, x_hi, y_lo, y_hi) = equalise(&lay);
    }
    // Keep the legend off the data: when every legend spot would cover some of the
    // series, raise the top of the y axis so the data leave a band for it.
    let entries = legend_entries(p);
    if !entries.is_empty() && !p.equal_axes && forced_y.is_none() {
        let (w, h) = (lay.plot_w as i32, lay.plot_h as i32);
        let (bw, bh) = legend_size(area, &entries, w);
        let x_dry = Axis::linear(x_lo, x_hi);
        let mut occ = Occupancy::default();
        let y_dry = mk_y(y_lo, y_hi);
        for s in &p.series {
            for r in runs(&s.points, &x_dry, &y_dry) {
                let r: Vec<(i32, i32)> = r
                    .iter()
                    .map(|&(x, y)| (x_dry.to_pixel(x, (0, w)), y_dry.to_pixel(y, (h, 0))))
                    .collect();
                if r.len() == 1 {
                    occ.point(r[0]);
                }
                for seg in r.windows(2) {
                    occ.segment(seg[0], seg[1]);
                }
            }
        }
        let room = bh + 2 * LEGEND_INSET;
        if best_spot(&occ, (w, h), (bw, bh)).1 > 0 && room < h / 2 {
            let f = f64::from(h) / f64::from(h - room);
            y_hi = if p.log_y {
                10f64.powf(y_lo.log10() + (y_hi.log10() - y_lo.log10()) * f)
            } else {
                y_lo + (y_hi - y_lo) * f
            };
            lay = layout(area, &mk_y(y_lo, y_hi), descs.0, descs.1);
        }
    }
    Some(Limits {
        x_lo,
        x_hi,
        y_lo,
        y_hi,
        lay,
    })
}

/// Draws a line panel in `area`, on the y limits `forced_y` when given (see
/// [`y_limits`]).
pub(super) fn draw_lines<DB: Backend>(
    area: &Area<DB>,
    p: &LinePanel,
    forced_y: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let Some(Limits {
        x_lo,
        x_hi,
        y_lo,
        y_hi,
        lay,
    }) = limits(area, p, forced_y)
    else {
        return no_data(area);
    };
    let (aw, ah) = area.dim_in_pixel();
    let (xt, yt) = (x_ticks_for(aw), y_ticks_for(ah));
    let mk_y = |lo, hi| {
        if p.log_y {
            Axis::log(lo, hi).with_max_ticks(yt)
        } else {
            Axis::linear(lo, hi).with_max_ticks(yt)
        }
    };
    let entries = legend_entries(p);
    let x_axis = Axis::linear(x_lo, x_hi).with_max_ticks(xt);
    let y_axis = mk_y(y_lo, y_hi);
    let chart = make_chart(
        area,
        x_axis.clone(),
        y_axis.clone(),
        lay,
        (&p.x_label, &p.y_label),
        true,
    )?;
    let px = pixel_area(&chart);
    let (pw, ph) = px.dim_in_pixel();
    let mut occ = Occupancy::default();
    let legend = entries;
    for (s, color) in p.series.iter().zip(series_colors(p)) {
        let rs = runs(&s.points, &x_axis, &y_axis);
        let line = !matches!(s.style, SeriesStyle::Points);
        let dots = matches!(s.style, SeriesStyle::Points | SeriesStyle::LineAndPoints);
        let dash = (s.style == SeriesStyle::Dashed).then_some((7, 5));
        let inside = |q: &(i32, i32)| q.0 >= 0 && q.0 < pw as i32 && q.1 >= 0 && q.1 < ph as i32;
        for r in &rs {
            let r: Vec<(i32, i32)> = r.iter().map(|&q| to_local(&chart, q)).collect();
            if line && r.len() >= 2 {
                for part in clip_polyline(&r, (pw as i32 - 1, ph as i32 - 1)) {
                    stroke(&px, &part, color.stroke_width(2), dash)?;
                    for w in part.windows(2) {
                        occ.segment(w[0], w[1]);
                    }
                }
            }
            if dots || r.len() == 1 {
                for q in r.iter().filter(|q| inside(q)) {
                    px.draw(&Circle::new(*q, 3, color.filled()))?;
                    occ.point(*q);
                }
            }
        }
    }
    let (pw, ph) = (pw as i32, ph as i32);
    // Vertical lines first (ending a pixel inside the frame), then their labels at the top
    // (on a light background, flipped to the left of the line near the right edge,
    // staggered when they would overlap).
    let vlines: Vec<_> = p.vlines.iter().filter(|v| x_axis.accepts(v.x)).collect();
    for v in &vlines {
        let (lx, _) = to_local(&chart, (v.x, y_hi));
        stroke(
            &px,
            &[(lx, 1), (lx, ph - 2)],
            VLINE_COLOR.stroke_width(1),
            Some((6, 4)),
        )?;
        occ.segment((lx, 0), (lx, ph));
    }
    let mut label_boxes: Vec<(i32, i32, i32, i32)> = Vec::new();
    for v in vlines.iter().filter(|v| !v.label.is_empty()) {
        let (lx, _) = to_local(&chart, (v.x, y_hi));
        let label = fit_text(&px, &v.label, LEGEND_PX, (pw - 10).max(1) as u32);
        let tw = text_width(&px, &label, LEGEND_PX) as i32;
        let x0 = if lx + 6 + tw > pw - 2 {
            lx - 4 - tw
        } else {
            lx + 4
        };
        let x0 = x0.min(pw - 4 - tw).max(4);
        let mut ty = 4;
        while label_boxes
            .iter()
            .any(|&(a, b, c, d)| x0 <= c && x0 + tw >= a && ty <= d && ty + 14 >= b)
        {
            ty += 16;
        }
        label_boxes.push((x0, ty, x0 + tw, ty + 14));
        occ.rect((x0, ty), (x0 + tw, ty + 14));
        px.draw(&Rectangle::new(
            [(x0 - 2, ty), (x0 + tw + 2, ty + 14)],
            WHITE.mix(0.85).filled(),
        ))?;
        px.draw(&Text::new(
            label,
            (x0, ty + 7),
            anchored(
                (FONT, LEGEND_PX).into_font().color(&VLINE_COLOR),
                HPos::Left,
                VPos::Center,
            ),
        ))?;
    }
    for m in p
        .markers
        .iter()
        .filter(|m| x_axis.accepts(m.x) && y_axis.accepts(m.y))
    {
        let c = to_local(&chart, (m.x, m.y));
        draw_marker_shape(&px, m.shape, c, INK)?;
        occ.rect((c.0 - 6, c.1 - 6), (c.0 + 6, c.1 + 6));
        if !m.label.is_empty() {
            // Beside the marker, at whichever of eight spots (above right first) inside the
            // plotting area covers the fewest drawn pixels (paths, other labels).
            let label = fit_text(&px, &m.label, LEGEND_PX, (pw - 10).max(1) as u32);
            let tw = text_width(&px, &label, LEGEND_PX) as i32;
            let spots = [
                (c.0 + 9, c.1 - 12),
                (c.0 - 9 - tw, c.1 - 12),
                (c.0 + 9, c.1 + 12),
                (c.0 - 9 - tw, c.1 + 12),
                (c.0 - tw / 2, c.1 - 18),
                (c.0 - tw / 2, c.1 + 18),
                (c.0 + 10, c.1),
                (c.0 - 10 - tw, c.1),
            ];
            let (x0, cy) = spots
                .iter()
                .map(|&(x, y)| (x.min(pw - 4 - tw).max(4), y.min(ph - 10).max(10)))
                .min_by_key(|&(x, y)| occ.count_in(x - 2, y - 8, x + tw + 2, y + 8))
                .unwrap_or((c.0 + 9, c.1 - 12));
            px.draw(&Rectangle::new(
                [(x0 - 2, cy - 7), (x0 + tw + 2, cy + 7)],
                WHITE.mix(0.75).filled(),
            ))?;
            px.draw(&Text::new(
                label,
                (x0, cy),
                anchored(font(LEGEND_PX), HPos::Left, VPos::Center),
            ))?;
            occ.rect((x0 - 2, cy - 7), (x0 + tw + 2, cy + 7));
        }
    }
    draw_frame(&chart)?;
    draw_legend(&chart, &legend, &occ)?;
    Ok(())
}

/// The colour of each series of `p`, in order: its own, or the next of the
/// palette for those without one.
fn series_colors(p: &LinePanel) -> impl Iterator<Item = RGBColor> + '_ {
    let mut palette_i = 0;
    p.series.iter().map(move |s| match s.color {
        Some(c) => rgb(c),
        None => {
            palette_i += 1;
            rgb(PALETTE[(palette_i - 1) % PALETTE.len()])
        }
    })
}

/// The legend entries of a line panel's named series, coloured as they are drawn.
fn legend_entries(p: &LinePanel) -> Vec<Entry> {
    let mut out = Vec::new();
    for (s, color) in p.series.iter().zip(series_colors(p)) {
        if s.name.is_empty() {
            continue;
        }
        out.push(Entry {
            glyph: match s.style {
                SeriesStyle::Points => Glyph::Dot,
                SeriesStyle::Line => Glyph::Line {
                    dashed: false,
                    dots: false,
                },
                SeriesStyle::LineAndPoints => Glyph::Line {
                    dashed: false,
                    dots: true,
                },
                SeriesStyle::Dashed => Glyph::Line {
                    dashed: true,
                    dots: false,
                },
            },
            color,
            text: s.name.clone(),
        });
    }
    out
}

fn draw_marker_shape<DB: Backend>(
    px: &Area<DB>,
    shape: MarkerShape,
    (x, y): (i32, i32),
    c: RGBColor,
) -> Result<(), PlotError> {
    match shape {
        MarkerShape::Circle => px.draw(&Circle::new((x, y), 5, c.filled()))?,
        MarkerShape::Cross => px.draw(&Cross::new((x, y), 5, c.stroke_width(2)))?,
        MarkerShape::Square => px.draw(&Rectangle::new(
            [(x - 5, y - 5), (x + 5, y + 5)],
            c.filled(),
        ))?,
        MarkerShape::Triangle => px.draw(&Polygon::new(
            vec![(x, y - 6), (x - 6, y + 5), (x + 6, y + 5)],
            c.filled(),
        ))?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_break_at_unplaceable_points() {
        let lin = Axis::linear(0.0, 1.0);
        let log = Axis::log(1.0, 10.0);
        let nan = f64::NAN;
        let pts = [
            (0.0, 1.0),
            (1.0, 2.0),
            (2.0, nan),
            (3.0, 3.0),
            (4.0, -1.0),
            (5.0, 4.0),
        ];
        assert_eq!(
            runs(&pts, &lin, &lin),
            vec![
                vec![(0.0, 1.0), (1.0, 2.0)],
                vec![(3.0, 3.0), (4.0, -1.0), (5.0, 4.0)]
            ]
        );
        assert_eq!(
            runs(&pts, &lin, &log),
            vec![
                vec![(0.0, 1.0), (1.0, 2.0)],
                vec![(3.0, 3.0)],
                vec![(5.0, 4.0)]
            ]
        );
        assert!(runs(&[(nan, 1.0)], &lin, &lin).is_empty());
    }
    #[test]
    fn clipping_keeps_the_inside_parts() {
        // Inside, then out through the top and back: two parts, cut at the edge.
        let parts = clip_polyline(
            &[(0, 50), (10, 50), (20, -50), (30, 50), (40, 50)],
            (100, 100),
        );
        assert_eq!(
            parts,
            vec![
                vec![(0, 50), (10, 50), (15, 0)],
                vec![(25, 0), (30, 50), (40, 50)]
            ]
        );
        // Wholly outside: nothing.
        assert!(clip_polyline(&[(0, -5), (50, -9)], (100, 100)).is_empty());
        // Crossing the whole area.
        assert_eq!(
            clip_polyline(&[(-50, 50), (150, 50)], (100, 100)),
            vec![vec![(0, 50), (100, 50)]]
        );
    }

    #[test]
    fn sharp_turns() {
        // A one-sample spike, a reversal and a right angle / gentle bend.
        assert!(is_sharp((0, 100), (1, 0), (2, 100)));
        assert!(is_sharp((0, 0), (0, 10), (0, 0)));
        assert!(!is_sharp((0, 0), (10, 0), (10, 10)));
        assert!(!is_sharp((0, 0), (10, 0), (20, 3)));
    }
}
