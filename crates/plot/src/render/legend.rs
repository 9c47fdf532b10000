//! Legends: a box of entries (glyph + text) placed in the corner of the plotting area
//! that covers the fewest drawn pixels.

use super::layout::{anchored, fit_text, font, pixel_area, text_width, INK, LEGEND_PX};
use super::{Area, Backend, Chart};
use crate::PlotError;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

#[derive(Clone, Copy)]
pub(super) enum Glyph {
    Line { dashed: bool, dots: bool },
    Dot,
    Bar,
    Hollow,
    Star,
    None,
}

pub(super) struct Entry {
    pub(super) glyph: Glyph,
    pub(super) color: RGBColor,
    pub(super) text: String,
}

/// Pixel samples of everything drawn, used to keep legends off the data.
#[derive(Default)]
pub(super) struct Occupancy {
    pts: Vec<(i32, i32)>,
}

impl Occupancy {
    const CAP: usize = 400_000;

    pub(super) fn point(&mut self, p: (i32, i32)) {
        if self.pts.len() < Self::CAP {
            self.pts.push(p);
        }
    }

    pub(super) fn segment(&mut self, a: (i32, i32), b: (i32, i32)) {
        let d = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / 6).clamp(1, 200);
        for k in 0..=d {
            let t = f64::from(k) / f64::from(d);
            self.point((
                a.0 + (f64::from(b.0 - a.0) * t) as i32,
                a.1 + (f64::from(b.1 - a.1) * t) as i32,
            ));
        }
    }

    pub(super) fn rect(&mut self, a: (i32, i32), b: (i32, i32)) {
        let (x0, x1) = (a.0.min(b.0), a.0.max(b.0));
        let (y0, y1) = (a.1.min(b.1), a.1.max(b.1));
        let (sx, sy) = (((x1 - x0) / 8).max(1), ((y1 - y0) / 8).max(1));
        let mut y = y0;
        while y <= y1 {
            let mut x = x0;
            while x <= x1 {
                self.point((x, y));
                x += sx;
            }
            y += sy;
        }
    }

    pub(super) fn count_in(&self, x0: i32, y0: i32, x1: i32, y1: i32) -> usize {
        self.pts
            .iter()
            .filter(|p| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1)
            .count()
    }
}

const ROW_H: i32 = 18;
const GLYPH_W: i32 = 26;

/// The fitted texts, the text's x offset and the box size of a legend in a plotting
/// area `w` pixels wide.
fn measure<DB: Backend>(px: &Area<DB>, entries: &[Entry], w: i32) -> (Vec<String>, i32, i32, i32) {
    let has_glyphs = entries.iter().any(|e| !matches!(e.glyph, Glyph::None));
    let text_x = if has_glyphs { 8 + GLYPH_W + 6 } else { 8 };
    let max_text = (w - text_x - 16).max(20) as u32;
    let texts: Vec<String> = entries
        .iter()
        .map(|e| fit_text(px, &e.text, LEGEND_PX, max_text))
        .collect();
    let tw = texts
        .iter()
        .map(|t| text_width(px, t, LEGEND_PX) as i32)
        .max()
        .unwrap_or(0);
    let bw = text_x + tw + 8;
    let bh = ROW_H * entries.len() as i32 + 8;
    (texts, text_x, bw, bh)
}

/// Size `(width, height)` in pixels of the legend box of `entries` in a plotting area
/// `plot_w` pixels wide (`(0, 0)` for no entries).
pub(super) fn legend_size<DB: Backend>(
    area: &Area<DB>,
    entries: &[Entry],
    plot_w: i32,
) -> (i32, i32) {
    if entries.is_empty() {
        return (0, 0);
    }
    let (_, _, bw, bh) = measure(area, entries, plot_w);
    (bw, bh)
}

/// Free pixels a legend spot needs around its box: a line passing closer
/// (a one-sample spike beside the box, a 2-pixel stroke) counts as covered.
pub(super) const LEGEND_CLEARANCE: i32 = 10;

/// Distance of a legend box from the frame.
pub(super) const LEGEND_INSET: i32 = 8;

/// The spot (top-left corner) of a `bw × bh` legend in a `w × h` plotting area covering
/// the fewest occupied samples, and how many it covers (corners first, then edge
/// midpoints).
pub(super) fn best_spot(
    occ: &Occupancy,
    (w, h): (i32, i32),
    (bw, bh): (i32, i32),
) -> ((i32, i32), usize) {
    let inset = LEGEND_INSET;
    let candidates = [
        (w - bw - inset, inset),
        (inset, inset),
        (w - bw - inset, h - bh - inset),
        (inset, h - bh - inset),
        ((w - bw) / 2, inset),
        ((w - bw) / 2, h - bh - inset),
        (w - bw - inset, (h - bh) / 2),
        (inset, (h - bh) / 2),
    ];
    let mut spot = candidates[0];
    let mut best = usize::MAX;
    for &(x, y) in &candidates {
        let m = LEGEND_CLEARANCE;
        let c = occ.count_in(x - m, y - m, x + bw + m, y + bh + m);
        if c < best {
            best = c;
            spot = (x, y);
        }
    }
    (spot, best)
}

/// Draws a legend box in the corner of the plotting area that covers the fewest data.
pub(super) fn draw_legend<DB: Backend>(
    chart: &Chart<'_, DB>,
    entries: &[Entry],
    occ: &Occupancy,
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let px = pixel_area(chart);
    let (w, h) = px.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let (texts, text_x, bw, bh) = measure(&px, entries, w);
    let ((bx, by), _) = best_spot(occ, (w, h), (bw, bh));
    px.draw(&Rectangle::new(
        [(bx, by), (bx + bw, by + bh)],
        WHITE.mix(0.88).filled(),
    ))?;
    px.draw(&Rectangle::new(
        [(bx, by), (bx + bw, by + bh)],
        RGBColor(0, 0, 0).mix(0.35).stroke_width(1),
    ))?;
    for (i, (e, t)) in entries.iter().zip(&texts).enumerate() {
        let cy = by + 4 + ROW_H * i as i32 + ROW_H / 2;
        let gx = bx + 8;
        draw_glyph(&px, e.glyph, e.color, (gx, cy))?;
        px.draw(&Text::new(
            t.clone(),
            (bx + text_x, cy),
            anchored(font(LEGEND_PX), HPos::Left, VPos::Center),
        ))?;
    }
    Ok(())
}

fn draw_glyph<DB: Backend>(
    px: &Area<DB>,
    g: Glyph,
    c: RGBColor,
    (x, y): (i32, i32),
) -> Result<(), PlotError> {
    let mid = (x + GLYPH_W / 2, y);
    match g {
        Glyph::Line { dashed, dots } => {
            if dashed {
                for k in 0..3 {
                    let x0 = x + k * 10;
                    px.draw(&PathElement::new(
                        vec![(x0, y), (x0 + 6, y)],
                        c.stroke_width(2),
                    ))?;
                }
            } else {
                px.draw(&PathElement::new(
                    vec![(x, y), (x + GLYPH_W, y)],
                    c.stroke_width(2),
                ))?;
            }
            if dots {
                px.draw(&Circle::new(mid, 3, c.filled()))?;
            }
        }
        Glyph::Dot => px.draw(&Circle::new(mid, 3, c.filled()))?,
        Glyph::Bar => {
            px.draw(&Rectangle::new(
                [(x + 4, y - 6), (x + GLYPH_W - 4, y + 6)],
                c.mix(0.7).filled(),
            ))?;
            px.draw(&Rectangle::new(
                [(x + 4, y - 6), (x + GLYPH_W - 4, y + 6)],
                INK.stroke_width(1),
            ))?;
        }
        Glyph::Hollow => px.draw(&Circle::new(mid, 4, c.stroke_width(1)))?,
        Glyph::Star => draw_star(px, mid, c)?,
        Glyph::None => {}
    }
    Ok(())
}

/// An asterisk (SPSS's symbol for extreme outliers).
pub(super) fn draw_star<DB: Backend>(
    px: &Area<DB>,
    (x, y): (i32, i32),
    c: RGBColor,
) -> Result<(), PlotError> {
    let s = c.stroke_width(1);
    px.draw(&PathElement::new(vec![(x - 5, y), (x + 5, y)], s))?;
    px.draw(&PathElement::new(vec![(x, y - 5), (x, y + 5)], s))?;
    px.draw(&PathElement::new(vec![(x - 4, y - 4), (x + 4, y + 4)], s))?;
    px.draw(&PathElement::new(vec![(x - 4, y + 4), (x + 4, y - 4)], s))?;
    Ok(())
}
