//! `heatmap.png`: the visitation density of every instance's path, from the counts the engine
//! gathered while it ran (crates/kernel/src/cpu/heat.rs and shaders/heat.wgsl), one panel per shown trial,
//! on a log scale of a perceptual colour map, with the obstacles outlined and the start and
//! target marked. The counts are kept in the run folder as `heatmap_counts.bin` (little-endian
//! u32 in `HeatSpec::index` order), so `amnav render` redraws the picture without running.

use super::cells::viridis;
use super::figures::{encode_rgb, outlines};
use amnav::folder::write_atomic;
use amnav::pictures::{shown_trials, PANEL_CAPTION as CAPTION, PANEL_GAP as GAP};
use amnav_engine::batch::HeatSpec;
use amnav_engine::error::{Error, Result};
use amnav_engine::model::world::World;
use plotters::prelude::*;
use std::path::Path;

/// Paints each shown trial's counts as a panel of `rgb` (a row `total_w` pixels wide), below
/// the caption, on a log scale up to `max`: dark where visited most.
fn paint_counts(
    rgb: &mut [u8],
    total_w: usize,
    counts: &[u32],
    trials: &[u32],
    (w, h): (usize, usize),
    max: u32,
) {
    let panel = w * h;
    let log_max = (1.0 + max as f64).ln();
    for (k, &t) in trials.iter().enumerate() {
        let x0 = k * (w + GAP);
        for row in 0..h {
            for col in 0..w {
                let c = counts[t as usize * panel + row * w + col];
                if c == 0 {
                    continue;
                }
                // Dark where visited most: viridis runs from dark to light.
                let v = (1.0 + c as f64).ln() / log_max;
                let colour = viridis(1.0 - v);
                let at = ((CAPTION + row) * total_w + x0 + col) * 3;
                rgb[at..at + 3].copy_from_slice(&[colour.0, colour.1, colour.2]);
            }
        }
    }
}

/// The start (a filled triangle at `s`) and the target (a ring with a cross at `tg`), `r`
/// pixels in radius.
fn draw_ends(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    s: (i32, i32),
    tg: (i32, i32),
    r: i32,
) -> std::result::Result<(), String> {
    fn e(e: impl std::fmt::Display) -> String {
        e.to_string()
    }
    root.draw(&TriangleMarker::new(s, r, BLACK.filled()))
        .map_err(e)?;
    root.draw(&Circle::new(tg, r, BLACK.stroke_width(2)))
        .map_err(e)?;
    root.draw(&PathElement::new(
        vec![(tg.0 - r, tg.1), (tg.0 + r, tg.1)],
        BLACK.stroke_width(2),
    ))
    .map_err(e)?;
    root.draw(&PathElement::new(
        vec![(tg.0, tg.1 - r), (tg.0, tg.1 + r)],
        BLACK.stroke_width(2),
    ))
    .map_err(e)?;
    Ok(())
}

/// Draws `heatmap.png`, at least `long` pixels wide (the panels' rounding is made up on the
/// right).
pub fn heatmap(
    path: &Path,
    world: &World,
    spec: &HeatSpec,
    counts: &[u32],
    long: u32,
) -> Result<()> {
    let trials = shown_trials(spec.panels);
    let (w, h) = (spec.width as usize, spec.height as usize);
    let panel = w * h;
    let gap = GAP;
    let caption = CAPTION;
    let total_w = (trials.len() * w + (trials.len().saturating_sub(1)) * gap).max(long as usize);
    let total_h = h + caption;
    let max = trials
        .iter()
        .flat_map(|&t| counts[t as usize * panel..(t as usize + 1) * panel].iter())
        .copied()
        .max()
        .unwrap_or(0)
        .max(1);
    let mut rgb = vec![255u8; total_w * total_h * 3];
    paint_counts(&mut rgb, total_w, counts, &trials, (w, h), max);
    let draw_err = |e: String| Error::Render {
        file: path.display().to_string(),
        reason: e,
    };
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (total_w as u32, total_h as u32))
            .into_drawing_area();
        let to_px = |x0: usize, (x, y): (f64, f64)| {
            (
                x0 as i32 + (x / world.width * w as f64) as i32,
                caption as i32 + ((1.0 - y / world.height) * h as f64) as i32,
            )
        };
        let font = ("sans-serif", (caption as f64 * 0.6).max(10.0));
        super::figures::register_font()?;
        for (k, &t) in trials.iter().enumerate() {
            let x0 = k * (w + gap);
            for line in outlines(world) {
                let pts: Vec<(i32, i32)> = line.into_iter().map(|p| to_px(x0, p)).collect();
                root.draw(&PathElement::new(pts, BLACK.stroke_width(2)))
                    .map_err(|e| draw_err(e.to_string()))?;
            }
            let (sx, sy, _) = world.start;
            let r = (w as i32 / 80).max(4);
            draw_ends(&root, to_px(x0, (sx, sy)), to_px(x0, world.target), r).map_err(draw_err)?;
            root.draw(&PathElement::new(
                vec![
                    (x0 as i32, caption as i32),
                    ((x0 + w) as i32, caption as i32),
                    ((x0 + w) as i32, (caption + h) as i32 - 1),
                    (x0 as i32, (caption + h) as i32 - 1),
                    (x0 as i32, caption as i32),
                ],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| draw_err(e.to_string()))?;
            let label = if k == 0 {
                format!("trial {}   (log scale; darkest: {max} visits)", t + 1)
            } else {
                format!("trial {}", t + 1)
            };
            root.draw(&Text::new(label, (x0 as i32 + 4, 6), font))
                .map_err(|e| draw_err(e.to_string()))?;
        }
        root.present().map_err(|e| draw_err(e.to_string()))?;
    }
    write_atomic(
        path,
        &encode_rgb(path, &rgb, total_w as u32, total_h as u32)?,
    )
}

/// Draws `contact.png`: the first seeds' last-trial paths, a tile each, with the obstacles
/// outlined and the start and target marked.
pub fn contact(
    path: &Path,
    world: &World,
    spec: &amnav_engine::batch::ContactSpec,
    counts: &[u32],
) -> Result<()> {
    let (w, h) = spec.size();
    let (w, h) = (w as usize, h as usize);
    let (tw, th) = (spec.tile.width as usize, spec.tile.height as usize);
    let mut rgb = vec![255u8; w * h * 3];
    let ink = super::figures::trial_colour(0);
    for (i, &c) in counts.iter().enumerate().take(w * h) {
        if c > 0 {
            rgb[i * 3..i * 3 + 3].copy_from_slice(&[ink.0, ink.1, ink.2]);
        }
    }
    let draw_err = |e: String| Error::Render {
        file: path.display().to_string(),
        reason: e,
    };
    super::figures::register_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w as u32, h as u32)).into_drawing_area();
        let font = ("sans-serif", (th as f64 / 12.0).max(8.0));
        for tile in 0..spec.count as usize {
            let (x0, y0) = (
                (tile % spec.columns as usize) * tw,
                (tile / spec.columns as usize) * th,
            );
            let to_px = |(x, y): (f64, f64)| {
                (
                    (x0 as f64 + x / world.width * tw as f64) as i32,
                    (y0 as f64 + (1.0 - y / world.height) * th as f64) as i32,
                )
            };
            for line in outlines(world) {
                let pts: Vec<(i32, i32)> = line.into_iter().map(to_px).collect();
                root.draw(&PathElement::new(pts, RGBColor(90, 90, 90).stroke_width(1)))
                    .map_err(|e| draw_err(e.to_string()))?;
            }
            let r = (tw as i32 / 40).max(2);
            let (sx, sy, _) = world.start;
            root.draw(&TriangleMarker::new(to_px((sx, sy)), r + 1, BLACK.filled()))
                .map_err(|e| draw_err(e.to_string()))?;
            let tg = to_px(world.target);
            root.draw(&Circle::new(tg, r + 1, RGBColor(200, 0, 0).stroke_width(1)))
                .map_err(|e| draw_err(e.to_string()))?;
            root.draw(&Rectangle::new(
                [
                    (x0 as i32, y0 as i32),
                    ((x0 + tw) as i32 - 1, (y0 + th) as i32 - 1),
                ],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| draw_err(e.to_string()))?;
            root.draw(&Text::new(
                format!("seed {}", spec.first_seed as usize + tile),
                (x0 as i32 + 3, y0 as i32 + 2),
                font,
            ))
            .map_err(|e| draw_err(e.to_string()))?;
        }
        root.present().map_err(|e| draw_err(e.to_string()))?;
    }
    write_atomic(path, &encode_rgb(path, &rgb, w as u32, h as u32)?)
}
