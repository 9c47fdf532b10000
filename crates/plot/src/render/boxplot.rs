//! Box panels ([`BoxPanel`]): Tukey boxplots with outliers and extremes.

use super::layout::{
    category_axis, draw_frame, extent, layout, make_chart, pad_fraction, padded, pixel_area,
    plot_height, rgb, to_local, y_ticks_for, INK,
};
use super::legend::{draw_legend, draw_star, Entry, Glyph, Occupancy};
use super::{no_data, Area, Backend};
use crate::axis::Axis;
use crate::stats;
use crate::{BoxPanel, PlotError, PALETTE};
use plotters::prelude::*;

pub(super) fn draw_box<DB: Backend>(area: &Area<DB>, p: &BoxPanel) -> Result<(), PlotError> {
    let stats: Vec<Option<stats::BoxStats>> = p.box_stats();
    let all = stats.iter().flatten().flat_map(|s| {
        [s.whisker_lo, s.whisker_hi, s.q1, s.q3]
            .into_iter()
            .chain(s.outliers.iter().copied())
            .chain(s.extremes.iter().copied())
    });
    let Some((lo, hi)) = extent(all.filter(|v| v.is_finite())) else {
        return no_data(area);
    };
    let (_, ah) = area.dim_in_pixel();
    let pad = pad_fraction(0.06, plot_height(area, false));
    let (y_lo, y_hi) = padded(lo, hi, pad, p.log_y);
    let y_axis = if p.log_y {
        Axis::log(y_lo, y_hi)
    } else {
        Axis::linear(y_lo, y_hi)
    }
    .with_max_ticks(y_ticks_for(ah));
    let lay = layout(area, &y_axis, false, !p.y_label.is_empty());
    let names: Vec<String> = p.groups.iter().map(|(n, _)| n.clone()).collect();
    let x_axis = category_axis(area, &names, &lay);
    let mut chart = make_chart(area, x_axis, y_axis, lay, ("", &p.y_label), false)?;
    let mut occ = Occupancy::default();
    let half = 0.25;
    let (mut any_out, mut any_ext) = (false, false);
    for (i, s) in stats.iter().enumerate() {
        let Some(s) = s else { continue };
        let x = i as f64;
        let color = rgb(PALETTE[i % PALETTE.len()]);
        let line = INK.stroke_width(1);
        // Whiskers with caps.
        chart.draw_series([
            PathElement::new(vec![(x, s.whisker_lo), (x, s.q1)], line),
            PathElement::new(vec![(x, s.q3), (x, s.whisker_hi)], line),
            PathElement::new(
                vec![
                    (x - half / 2.0, s.whisker_lo),
                    (x + half / 2.0, s.whisker_lo),
                ],
                line,
            ),
            PathElement::new(
                vec![
                    (x - half / 2.0, s.whisker_hi),
                    (x + half / 2.0, s.whisker_hi),
                ],
                line,
            ),
        ])?;
        chart.draw_series([
            Rectangle::new(
                [(x - half, s.q1), (x + half, s.q3)],
                color.mix(0.45).filled(),
            ),
            Rectangle::new([(x - half, s.q1), (x + half, s.q3)], line),
        ])?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x - half, s.median), (x + half, s.median)],
            INK.stroke_width(2),
        )))?;
        occ.rect(
            to_local(&chart, (x - half, s.whisker_lo)),
            to_local(&chart, (x + half, s.whisker_hi)),
        );
        let px = pixel_area(&chart);
        for &v in &s.outliers {
            let c = to_local(&chart, (x, v));
            px.draw(&Circle::new(c, 4, INK.stroke_width(1)))?;
            occ.rect((c.0 - 5, c.1 - 5), (c.0 + 5, c.1 + 5));
            any_out = true;
        }
        for &v in &s.extremes {
            let c = to_local(&chart, (x, v));
            draw_star(&px, c, INK)?;
            occ.rect((c.0 - 5, c.1 - 5), (c.0 + 5, c.1 + 5));
            any_ext = true;
        }
    }
    draw_frame(&chart)?;
    let mut legend = Vec::new();
    if any_out {
        legend.push(Entry {
            glyph: Glyph::Hollow,
            color: INK,
            text: "outlier (> 1.5 box lengths)".into(),
        });
    }
    if any_ext {
        legend.push(Entry {
            glyph: Glyph::Star,
            color: INK,
            text: "extreme (> 3 box lengths)".into(),
        });
    }
    draw_legend(&chart, &legend, &occ)?;
    Ok(())
}
