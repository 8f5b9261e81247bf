//! A sweep's pictures, from its `manifest.json` and `cells.csv`: for each metric of the last
//! trial (success rate, median decisions), `cells_<metric>.png`:
//! - one swept key: the metric against its values, with the 95% Wilson interval (success) or
//!   the inter-quartile range (decisions);
//! - two: a heat grid, each cell's value written in it;
//! - more: one grid of the first two keys per combination of the others, up to
//!   [`MAX_PANELS`], beyond which the title says how many are left out.

use super::figures::{png, trial_colour};
use amnav::schema::{read_csv_records, CellsRow, CELLS_CSV, MANIFEST_JSON};
use amnav_engine::error::{Error, Result};
use plotters::coord::ranged1d::SegmentedCoord;
use plotters::coord::types::RangedCoordi32;
use plotters::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// The most grids one picture holds.
pub const MAX_PANELS: usize = 12;

const FONT: &str = "sans-serif";

/// One cell's last trial.
struct CellRow {
    values: Vec<String>,
    success: f64,
    success_lo: Option<f64>,
    success_hi: Option<f64>,
    median: Option<f64>,
    p25: Option<f64>,
    p75: Option<f64>,
}

struct Metric {
    file: &'static str,
    name: &'static str,
    value: fn(&CellRow) -> Option<f64>,
    band: fn(&CellRow) -> (Option<f64>, Option<f64>),
    text: fn(f64) -> String,
}

const METRICS: [Metric; 2] = [
    Metric {
        file: "cells_success.png",
        name: "success rate of the last trial (%)",
        value: |c| Some(100.0 * c.success),
        band: |c| {
            (
                c.success_lo.map(|v| 100.0 * v),
                c.success_hi.map(|v| 100.0 * v),
            )
        },
        text: |v| format!("{v:.1}%"),
    },
    Metric {
        file: "cells_decisions.png",
        name: "median decisions of the last trial's successes",
        value: |c| c.median,
        band: |c| (c.p25, c.p75),
        text: |v| format!("{v:.0}"),
    },
];

fn bad(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Render {
        file: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Swept keys, each with its values in order.
type Axes = Vec<(String, Vec<String>)>;

/// The axes and the last-trial row of each cell.
fn read_sweep(dir: &Path) -> Result<(Axes, Vec<CellRow>)> {
    let manifest_path = dir.join(MANIFEST_JSON);
    let text = std::fs::read_to_string(&manifest_path).map_err(|source| Error::Read {
        path: manifest_path.clone(),
        source,
    })?;
    let manifest: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(&manifest_path, e))?;
    let keys: Vec<String> = manifest["axes"]
        .as_array()
        .ok_or_else(|| bad(&manifest_path, "no `axes`: not a sweep's manifest"))?
        .iter()
        .filter_map(|k| k.as_str().map(String::from))
        .collect();
    let cells = manifest["cells"].as_array().cloned().unwrap_or_default();
    let axes: Axes = keys
        .iter()
        .map(|k| {
            let mut values: Vec<String> = Vec::new();
            for c in &cells {
                let v = c[k].as_str().unwrap_or("").to_string();
                if !values.contains(&v) {
                    values.push(v);
                }
            }
            (k.clone(), values)
        })
        .collect();
    let csv_path = dir.join(CELLS_CSV);
    let bytes = std::fs::read(&csv_path).map_err(|source| Error::Read {
        path: csv_path.clone(),
        source,
    })?;
    let mut last: HashMap<usize, (u32, CellRow)> = HashMap::new();
    for (_, r) in read_csv_records::<CellsRow>(&csv_path, &bytes)? {
        let values = keys
            .iter()
            .map(|k| {
                cells
                    .get(r.cell)
                    .and_then(|c| c[k].as_str())
                    .unwrap_or("")
                    .to_string()
            })
            .collect();
        let row = CellRow {
            values,
            success: r.success_rate.unwrap_or(0.0),
            success_lo: r.success_lo95,
            success_hi: r.success_hi95,
            median: r.decisions_median,
            p25: r.decisions_p25,
            p75: r.decisions_p75,
        };
        if last.get(&r.cell).is_none_or(|(old, _)| r.trial > *old) {
            last.insert(r.cell, (r.trial, row));
        }
    }
    let mut rows: Vec<(usize, CellRow)> = last.into_iter().map(|(i, (_, r))| (i, r)).collect();
    rows.sort_by_key(|(i, _)| *i);
    Ok((axes, rows.into_iter().map(|(_, r)| r).collect()))
}

/// A perceptual colour for t in [0, 1] (viridis, by its anchors).
pub fn viridis(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * (A.len() - 1) as f64;
    let i = (t.floor() as usize).min(A.len() - 2);
    let f = t - i as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(
        mix(A[i].0, A[i + 1].0),
        mix(A[i].1, A[i + 1].1),
        mix(A[i].2, A[i + 1].2),
    )
}

fn s<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Whether a sweep's last run finished every cell and left its pictures to be drawn
/// (`amnav sweep --render`, interrupted before they were in).
pub fn awaiting_pictures(manifest: &amnav::folder::Manifest) -> bool {
    let last = manifest
        .get("runs")
        .and_then(serde_json::Value::as_array)
        .and_then(|runs| runs.last());
    last.is_some_and(|r| r["finished"] == true && r.get("pictures").is_some())
}

/// Draws a sweep folder's pictures; returns the files written.
pub fn render_sweep(
    from: &Path,
    to: &Path,
    long: u32,
    manifest: &amnav::folder::Manifest,
    damaged: &super::Damaged,
) -> Result<super::Rendered> {
    let mut rendered = super::Rendered::default();
    let refuse = |rendered: &mut super::Rendered, why: String| {
        for m in &METRICS {
            rendered.not_drawn.push((m.file.to_string(), why.clone()));
        }
    };
    if !manifest.complete() && !awaiting_pictures(manifest) {
        let cells = manifest
            .get("cells")
            .and_then(serde_json::Value::as_array)
            .map_or(0, Vec::len);
        let done = manifest
            .files
            .keys()
            .filter(|n| n.ends_with(".cells.csv"))
            .count();
        let why = if done == cells && cells > 0 {
            format!("the sweep was stopped after its {cells} cells were done, before cells.csv was written: rerun it to finish (nothing is recomputed)")
        } else {
            format!("the sweep is not finished ({done} of {cells} cells done): rerun it to finish")
        };
        refuse(&mut rendered, why);
        return Ok(rendered);
    }
    if let Some(why) = super::damage(damaged, |n| n == CELLS_CSV) {
        refuse(&mut rendered, why);
        return Ok(rendered);
    }
    let (axes, rows) = read_sweep(from)?;
    if axes.is_empty() {
        refuse(&mut rendered, "the sweep has no swept axis".into());
        return Ok(rendered);
    }
    let scale = long as f64 / 1600.0;
    let font = move |pt: f64| (FONT, (pt * scale).max(8.0));
    for m in &METRICS {
        let path = to.join(m.file);
        let size = (long, long * 3 / 4);
        match axes.len() {
            1 => png(&path, size, |root| {
                line(root, &axes[0], &rows, m, scale).map_err(s)
            })?,
            _ => png(&path, size, |root| {
                grids(root, &axes, &rows, m, scale, font).map_err(s)
            })?,
        }
        rendered.written.push(path);
    }
    Ok(rendered)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn line(
    root: &Area,
    axis: &(String, Vec<String>),
    rows: &[CellRow],
    m: &Metric,
    scale: f64,
) -> std::result::Result<(), String> {
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    root.fill(&WHITE).map_err(s)?;
    let (key, values) = axis;
    let n = values.len() as i32;
    let points: Vec<(usize, f64, Option<f64>, Option<f64>)> = rows
        .iter()
        .filter_map(|r| {
            let i = values.iter().position(|v| *v == r.values[0])?;
            let (lo, hi) = (m.band)(r);
            Some((i, (m.value)(r)?, lo, hi))
        })
        .collect();
    let top = points
        .iter()
        .map(|p| p.3.unwrap_or(p.1).max(p.1))
        .fold(1.0f64, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{} by {key}", m.name), font(34.0))
        .margin((25.0 * scale) as u32)
        .x_label_area_size((70.0 * scale) as u32)
        .y_label_area_size((100.0 * scale) as u32)
        .build_cartesian_2d((0..n - 1).into_segmented(), 0.0..top)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(key.as_str())
        .y_desc(m.name)
        .x_labels(values.len())
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => values.get(*i as usize).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .label_style(font(24.0))
        .axis_desc_style(font(26.0))
        .draw()
        .map_err(s)?;
    let colour = trial_colour(0);
    let at = |i: usize| SegmentValue::CenterOf(i as i32);
    chart
        .draw_series(LineSeries::new(
            points.iter().map(|p| (at(p.0), p.1)),
            colour.stroke_width(3),
        ))
        .map_err(s)?;
    for p in &points {
        if let (Some(lo), Some(hi)) = (p.2, p.3) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(at(p.0), lo), (at(p.0), hi)],
                    colour.stroke_width(2),
                )))
                .map_err(s)?;
        }
        chart
            .draw_series(std::iter::once(Circle::new(
                (at(p.0), p.1),
                7,
                colour.filled(),
            )))
            .map_err(s)?;
    }
    Ok(())
}

/// The combinations of the keys after the first two, in cell order: a panel each.
fn other_combinations(rows: &[CellRow]) -> Vec<Vec<String>> {
    let mut rest: Vec<Vec<String>> = Vec::new();
    for r in rows {
        let other = r.values[2..].to_vec();
        if !rest.contains(&other) {
            rest.push(other);
        }
    }
    rest
}

/// The picture's title: the metric by the two keys, and how many panels of how many are shown.
fn grid_title(m: &Metric, row_key: &str, col_key: &str, shown: usize, panels: usize) -> String {
    let mut title = format!("{} by {row_key} and {col_key}", m.name);
    if panels > shown {
        title += &format!(
            " (the first {shown} of {panels} combinations of the other keys; the rest are in cells.csv)"
        );
    }
    title
}

/// A panel's caption: the other keys' values, `key=value, ...`.
fn caption_of(keys: &[(String, Vec<String>)], values: &[String]) -> String {
    keys.iter()
        .zip(values)
        .map(|((k, _), v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A cell's fill (viridis over the shown range, grey without a value) and its text's ink.
fn cell_colours(value: Option<f64>, lo: f64, span: f64) -> (RGBColor, RGBColor) {
    match value {
        Some(v) => {
            let t = (v - lo) / span;
            (viridis(t), if t > 0.6 { BLACK } else { WHITE })
        }
        None => (RGBColor(220, 220, 220), WHITE),
    }
}

/// A grid panel's chart: the cells of two axes, each a segment of its own.
type Grid<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<SegmentedCoord<RangedCoordi32>, SegmentedCoord<RangedCoordi32>>,
>;

/// A grid panel's axes: the columns' key and values along x, the rows' along y, labelled in
/// `fonts` (the values', the keys').
fn grid_axes(
    chart: &mut Grid<'_, '_>,
    (col_key, col_values): &(String, Vec<String>),
    (row_key, row_values): &(String, Vec<String>),
    fonts: ((&'static str, f64), (&'static str, f64)),
) -> std::result::Result<(), String> {
    let label = |values: &[String], v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) => values.get(*i as usize).cloned().unwrap_or_default(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(col_key.as_str())
        .y_desc(row_key.as_str())
        .x_labels(col_values.len())
        .y_labels(row_values.len())
        .x_label_formatter(&|v| label(col_values, v))
        .y_label_formatter(&|v| label(row_values, v))
        .label_style(fonts.0)
        .axis_desc_style(fonts.1)
        .draw()
        .map_err(s)
}

/// Cell `(x, y)` of a grid panel: its rectangle filled, its value's label in the middle.
fn draw_cell(
    chart: &mut Grid<'_, '_>,
    (x, y): (i32, i32),
    (fill, ink): (RGBColor, RGBColor),
    label: String,
    font: (&'static str, f64),
) -> std::result::Result<(), String> {
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [
                (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
            ],
            fill.filled(),
        )))
        .map_err(s)?;
    let style =
        TextStyle::from(font.into_font())
            .color(&ink)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
    chart
        .draw_series(std::iter::once(Text::new(
            label,
            (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
            style,
        )))
        .map_err(s)?;
    Ok(())
}

fn grids(
    root: &Area,
    axes: &[(String, Vec<String>)],
    rows: &[CellRow],
    m: &Metric,
    scale: f64,
    font: impl Fn(f64) -> (&'static str, f64),
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(s)?;
    let root = root.margin((12.0 * scale) as u32, 0, 0, 0);
    let (row_key, row_values) = &axes[0];
    let (col_key, col_values) = &axes[1];
    let rest = other_combinations(rows);
    let shown = rest.len().min(MAX_PANELS);
    let title = grid_title(m, row_key, col_key, shown, rest.len());
    let root = root.titled(&title, font(30.0)).map_err(s)?;
    let values: Vec<f64> = rows.iter().filter_map(|r| (m.value)(r)).collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let columns = (shown as f64).sqrt().ceil() as usize;
    let panel_rows = shown.div_ceil(columns);
    let panels = root.split_evenly((panel_rows.max(1), columns.max(1)));
    let nx = col_values.len() as i32;
    let ny = row_values.len() as i32;
    let text_pt = (26.0 / columns as f64).max(11.0);
    for (other, area) in rest.iter().take(shown).zip(panels.iter()) {
        let caption = caption_of(&axes[2..], other);
        let mut builder = ChartBuilder::on(area);
        builder
            .margin((15.0 * scale) as u32)
            .x_label_area_size((60.0 * scale) as u32)
            .y_label_area_size((90.0 * scale) as u32);
        if !caption.is_empty() {
            builder.caption(caption, font(24.0));
        }
        let mut chart = builder
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
            .map_err(s)?;
        grid_axes(&mut chart, &axes[1], &axes[0], (font(22.0), font(24.0)))?;
        for r in rows.iter().filter(|r| r.values[2..] == other[..]) {
            let (Some(x), Some(y)) = (
                col_values.iter().position(|v| *v == r.values[1]),
                row_values.iter().position(|v| *v == r.values[0]),
            ) else {
                continue;
            };
            let value = (m.value)(r);
            let label = value.map(m.text).unwrap_or_else(|| "none".into());
            let colours = cell_colours(value, lo, span);
            draw_cell(
                &mut chart,
                (x as i32, y as i32),
                colours,
                label,
                font(text_pt),
            )?;
        }
    }
    Ok(())
}
