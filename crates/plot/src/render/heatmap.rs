//! Heat-map panels ([`HeatmapPanel`]): a table of coloured, labelled cells,
//! drawn in pixel coordinates (no axes).

use super::layout::{anchored, fit_text, font, rgb, text_width, INK, M_BOTTOM, M_RIGHT, M_TOP};
use super::{no_data, Area, Backend};
use crate::{HeatmapPanel, PlotError};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

const LABEL_PX: f64 = 12.0;
const CELL_PX: f64 = 11.0;
const HEADER_H: u32 = 22;
const CAPTION_H: u32 = 20;

pub(super) fn draw_heatmap<DB: Backend>(
    area: &Area<DB>,
    p: &HeatmapPanel,
) -> Result<(), PlotError> {
    if p.rows.is_empty() || p.columns.is_empty() {
        return no_data(area);
    }
    let (w, h) = area.dim_in_pixel();
    let caption_h = if p.caption.is_empty() { 0 } else { CAPTION_H };
    let widest_row = p
        .rows
        .iter()
        .map(|r| text_width(area, r, LABEL_PX))
        .max()
        .unwrap_or(0);
    let left = (widest_row + 12).min(w / 3);
    let x0 = left as i32;
    let y0 = (M_TOP + HEADER_H) as i32;
    let grid_w = w.saturating_sub(left + M_RIGHT).max(1);
    let grid_h = h
        .saturating_sub(M_TOP + HEADER_H + caption_h + M_BOTTOM)
        .max(1);
    let (nr, nc) = (p.rows.len() as u32, p.columns.len() as u32);
    let cw = (grid_w / nc).max(1) as i32;
    let ch = (grid_h / nr).max(1) as i32;
    for (j, name) in p.columns.iter().enumerate() {
        let cx = x0 + cw * j as i32 + cw / 2;
        let t = fit_text(area, name, LABEL_PX, cw.max(2) as u32 - 2);
        area.draw(&Text::new(
            t,
            (cx, y0 - (HEADER_H as i32) / 2),
            anchored(font(LABEL_PX), HPos::Center, VPos::Center),
        ))?;
    }
    for (i, name) in p.rows.iter().enumerate() {
        let top = y0 + ch * i as i32;
        let t = fit_text(area, name, LABEL_PX, left.saturating_sub(8));
        area.draw(&Text::new(
            t,
            (x0 - 6, top + ch / 2),
            anchored(font(LABEL_PX), HPos::Right, VPos::Center),
        ))?;
        for j in 0..p.columns.len() {
            let value = p
                .values
                .get(i)
                .and_then(|r| r.get(j))
                .copied()
                .unwrap_or(f64::NAN);
            let left_px = x0 + cw * j as i32;
            let cell = [(left_px, top), (left_px + cw, top + ch)];
            area.draw(&Rectangle::new(
                cell,
                rgb(HeatmapPanel::color(value)).filled(),
            ))?;
            area.draw(&Rectangle::new(cell, WHITE.stroke_width(1)))?;
            if let Some(label) = p.labels.get(i).and_then(|r| r.get(j)) {
                if !label.is_empty() {
                    let t = fit_text(area, label, CELL_PX, cw.max(4) as u32 - 4);
                    area.draw(&Text::new(
                        t,
                        (left_px + cw / 2, top + ch / 2),
                        anchored(font(CELL_PX), HPos::Center, VPos::Center),
                    ))?;
                }
            }
        }
    }
    let bottom = y0 + ch * nr as i32;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + cw * nc as i32, bottom)],
        INK.stroke_width(1),
    ))?;
    if !p.caption.is_empty() {
        let t = fit_text(area, &p.caption, LABEL_PX, w.saturating_sub(12));
        area.draw(&Text::new(
            t,
            ((w / 2) as i32, bottom + (CAPTION_H as i32) / 2 + 2),
            anchored(font(LABEL_PX), HPos::Center, VPos::Center),
        ))?;
    }
    Ok(())
}
