//! The statistical panels: means with error bars ([`MeansPanel`]), histograms with an
//! optional normal fit ([`HistogramPanel`]) and normal Q-Q plots ([`QqPanel`]). The
//! statistics themselves come from [`crate::stats`].

use super::layout::{
    category_axis, draw_frame, extent, layout, make_chart, pad_fraction, padded, pixel_area,
    plot_height, rgb, to_local, x_ticks_for, y_ticks_for, INK, M_LEFT, M_RIGHT,
};
use super::legend::{draw_legend, Entry, Glyph, Occupancy};
use super::lines::{runs, stroke};
use super::{no_data, Area, Backend};
use crate::axis::{format_sig, Axis};
use crate::stats;
use crate::{HistogramPanel, MeansPanel, PlotError, QqPanel, PALETTE};
use plotters::prelude::*;

const FIT_COLOR: RGBColor = RGBColor(214, 39, 40);

pub(super) fn draw_means<DB: Backend>(area: &Area<DB>, p: &MeansPanel) -> Result<(), PlotError> {
    let vals = p
        .groups
        .iter()
        .filter(|g| g.mean.is_finite())
        .flat_map(|g| [g.mean, g.lo, g.hi])
        .filter(|v| v.is_finite());
    let Some((lo, hi)) = extent(vals) else {
        return no_data(area);
    };
    let (_, ah) = area.dim_in_pixel();
    let pad = pad_fraction(0.08, plot_height(area, false));
    let (y_lo, y_hi) = padded(lo, hi, pad, false);
    let y_axis = Axis::linear(y_lo, y_hi).with_max_ticks(y_ticks_for(ah));
    let x_desc = !p.x_label.is_empty();
    let lay = layout(area, &y_axis, x_desc, !p.y_label.is_empty());
    let names: Vec<String> = p.groups.iter().map(|g| g.name.clone()).collect();
    let x_axis = category_axis(area, &names, &lay);
    let chart = make_chart(area, x_axis, y_axis, lay, (&p.x_label, &p.y_label), false)?;
    let color = rgb(PALETTE[0]);
    // The requested lines, each broken at groups without a finite mean.
    let y_any = Axis::linear(0.0, 1.0);
    let px = pixel_area(&chart);
    for line in &p.lines {
        let pts: Vec<(f64, f64)> = line
            .iter()
            .map(|&i| (i as f64, p.groups.get(i).map_or(f64::NAN, |g| g.mean)))
            .collect();
        for r in runs(&pts, &y_any, &y_any) {
            let r: Vec<(i32, i32)> = r.iter().map(|&q| to_local(&chart, q)).collect();
            stroke(&px, &r, color.stroke_width(2), None)?;
        }
    }
    for (i, g) in p.groups.iter().enumerate() {
        if !g.mean.is_finite() {
            continue;
        }
        let x = i as f64;
        if g.lo.is_finite() && g.hi.is_finite() {
            let a = to_local(&chart, (x, g.lo));
            let b = to_local(&chart, (x, g.hi));
            let s = INK.stroke_width(1);
            px.draw(&PathElement::new(vec![a, b], s))?;
            px.draw(&PathElement::new(vec![(a.0 - 6, a.1), (a.0 + 6, a.1)], s))?;
            px.draw(&PathElement::new(vec![(b.0 - 6, b.1), (b.0 + 6, b.1)], s))?;
        }
        px.draw(&Circle::new(
            to_local(&chart, (x, g.mean)),
            5,
            color.filled(),
        ))?;
    }
    draw_frame(&chart)?;
    Ok(())
}

pub(super) fn draw_histogram<DB: Backend>(
    area: &Area<DB>,
    p: &HistogramPanel,
) -> Result<(), PlotError> {
    let Some(hist) = stats::histogram(&p.data, p.bins) else {
        return no_data(area);
    };
    let Some((mean, sd)) = stats::mean_sd(&p.data) else {
        return no_data(area);
    };
    let n: usize = hist.counts.iter().sum();
    let bw = hist.bin_width();
    let (e0, e1) = (hist.edges[0], *hist.edges.last().unwrap_or(&hist.edges[0]));
    let (x_lo, x_hi) = padded(e0, e1, 0.04, false);
    let overlay = p.normal_overlay && sd > 0.0 && sd.is_finite() && n > 1;
    let curve: Vec<(f64, f64)> = if overlay {
        (0..=200)
            .map(|k| {
                let x = x_lo + (x_hi - x_lo) * f64::from(k) / 200.0;
                (x, n as f64 * bw * stats::normal_pdf(x, mean, sd))
            })
            .filter(|q| q.1.is_finite())
            .collect()
    } else {
        Vec::new()
    };
    let top = hist
        .counts
        .iter()
        .map(|&c| c as f64)
        .chain(curve.iter().map(|q| q.1))
        .fold(1.0f64, f64::max);
    let (aw, ah) = area.dim_in_pixel();
    let head = pad_fraction(0.08, plot_height(area, !p.x_label.is_empty()));
    let y_axis = Axis::linear(0.0, top * (1.0 + head)).with_max_ticks(y_ticks_for(ah));
    let x_axis = Axis::linear(x_lo, x_hi).with_max_ticks(x_ticks_for(aw));
    let lay = layout(area, &y_axis, !p.x_label.is_empty(), true);
    let mut chart = make_chart(area, x_axis, y_axis, lay, (&p.x_label, "Frequency"), true)?;
    let fill = rgb(PALETTE[0]);
    let mut occ = Occupancy::default();
    for (i, &c) in hist.counts.iter().enumerate() {
        if c == 0 {
            continue;
        }
        let (a, b) = (hist.edges[i], hist.edges[i + 1]);
        chart.draw_series([
            Rectangle::new([(a, 0.0), (b, c as f64)], fill.mix(0.7).filled()),
            Rectangle::new([(a, 0.0), (b, c as f64)], INK.stroke_width(1)),
        ])?;
        occ.rect(to_local(&chart, (a, 0.0)), to_local(&chart, (b, c as f64)));
    }
    let mut legend = Vec::new();
    if overlay {
        // It spans the plot, ending 2 px inside the frame.
        let (pw, _) = pixel_area(&chart).dim_in_pixel();
        let curve: Vec<(i32, i32)> = curve
            .iter()
            .map(|&q| to_local(&chart, q))
            .filter(|c| c.0 >= 2 && c.0 <= pw as i32 - 3)
            .collect();
        stroke(&pixel_area(&chart), &curve, FIT_COLOR.stroke_width(2), None)?;
        for w in curve.windows(2) {
            occ.segment(w[0], w[1]);
        }
        legend.push(Entry {
            glyph: Glyph::Line {
                dashed: false,
                dots: false,
            },
            color: FIT_COLOR,
            text: "normal fit".into(),
        });
    }
    for t in [
        format!("Mean = {}", format_sig(mean, 4)),
        format!("Std. Dev. = {}", format_sig(sd, 4)),
        format!("N = {n}"),
    ] {
        legend.push(Entry {
            glyph: Glyph::None,
            color: INK,
            text: t,
        });
    }
    if !overlay {
        legend.insert(
            0,
            Entry {
                glyph: Glyph::Bar,
                color: fill,
                text: "count".into(),
            },
        );
    }
    draw_frame(&chart)?;
    draw_legend(&chart, &legend, &occ)?;
    Ok(())
}

/// Sample size above which a Q-Q panel draws a dot only where the pixel
/// changes (see [`draw_qq`]).
pub(crate) const QQ_DEDUP_ABOVE: usize = 10_000;

pub(super) fn draw_qq<DB: Backend>(area: &Area<DB>, p: &QqPanel) -> Result<(), PlotError> {
    let pts = stats::qq_points(&p.data);
    let Some((mean, sd)) = stats::mean_sd(&p.data) else {
        return no_data(area);
    };
    let Some((z_lo, z_hi)) = extent(pts.iter().map(|q| q.0)) else {
        return no_data(area);
    };
    let (aw, ah) = area.dim_in_pixel();
    // The plot width depends on the y tick labels, which depend on this range: estimate
    // it with room for typical labels.
    let x_pad = pad_fraction(0.06, aw.saturating_sub(M_LEFT + M_RIGHT + 80));
    let (x_lo, x_hi) = padded(z_lo, z_hi, x_pad, false);
    let line = [(x_lo, mean + sd * x_lo), (x_hi, mean + sd * x_hi)];
    let Some((y0, y1)) = extent(
        pts.iter()
            .map(|q| q.1)
            .chain(line.iter().map(|q| q.1))
            .filter(|v| v.is_finite()),
    ) else {
        return no_data(area);
    };
    let (y_lo, y_hi) = padded(y0, y1, pad_fraction(0.05, plot_height(area, true)), false);
    let y_axis = Axis::linear(y_lo, y_hi).with_max_ticks(y_ticks_for(ah));
    let x_axis = Axis::linear(x_lo, x_hi).with_max_ticks(x_ticks_for(aw));
    let lay = layout(area, &y_axis, true, true);
    let chart = make_chart(
        area,
        x_axis,
        y_axis,
        lay,
        ("Theoretical normal quantile", "Sample quantile"),
        true,
    )?;
    let mut occ = Occupancy::default();
    let px = pixel_area(&chart);
    // The reference line spans the plot, ending 3 px inside the frame.
    let (pw, _) = px.dim_in_pixel();
    let inset = (x_hi - x_lo) * 3.0 / f64::from(pw.max(7));
    let ends = [x_lo + inset, x_hi - inset].map(|x| to_local(&chart, (x, mean + sd * x)));
    stroke(&px, &ends, FIT_COLOR.stroke_width(2), None)?;
    occ.segment(ends[0], ends[1]);
    let color = rgb(PALETTE[0]);
    // Beyond QQ_DEDUP_ABOVE points, a point that falls on the pixel of the
    // one drawn before it is not drawn again: the sorted sample is a
    // monotone path, so at most about (width + height) of its points are
    // distinct pixels, and an opaque dot drawn twice on one pixel is the
    // same picture. 10^6 trials made a 742 MB SVG without it; at or below
    // the threshold every point is drawn (the files stay as they were).
    let dedup = pts.len() > QQ_DEDUP_ABOVE;
    let mut last = None;
    for &q in &pts {
        let c = to_local(&chart, q);
        if dedup && last == Some(c) {
            continue;
        }
        last = Some(c);
        px.draw(&Circle::new(c, 3, color.filled()))?;
        occ.point(c);
    }
    draw_frame(&chart)?;
    let legend = [
        Entry {
            glyph: Glyph::Dot,
            color,
            text: format!("sample (n = {})", pts.len()),
        },
        Entry {
            glyph: Glyph::Line {
                dashed: false,
                dots: false,
            },
            color: FIT_COLOR,
            text: "mean + sd·z".into(),
        },
    ];
    draw_legend(&chart, &legend, &occ)?;
    Ok(())
}
