//! Labelled figures drawn with plotters and the embedded DejaVu Sans, so that nothing depends
//! on the fonts of the machine: one instance's paths (the paper's Fig. 8), its distance,
//! rotational difference and wheel speeds against the decision number (Figs. 9-12), and the
//! learning curve over all instances.

use super::{TraceRow, TrialRow};
use amnav::folder::write_atomic;
use amnav_engine::error::{Error, Result};
use amnav_engine::model::world::{Shape, World};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The family every figure's text uses; registered once from the embedded font.
const FONT: &str = "sans-serif";

/// Registers the embedded font for plotters' text (once).
pub fn register_font() -> Result<()> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Render {
            file: "a figure".into(),
            reason: "the embedded font does not load".into(),
        })
    }
}

/// One colour per trial, distinct in print and for the common colour blindnesses (Okabe-Ito).
pub fn trial_colour(trial: usize) -> RGBColor {
    const C: [RGBColor; 7] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
    ];
    C[trial % C.len()]
}

fn draw_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Render {
        file: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Draws into an RGB buffer of `(w, h)` pixels with `draw`, then writes it as a PNG through a
/// temporary file.
pub fn png<F>(path: &Path, (w, h): (u32, u32), draw: F) -> Result<()>
where
    F: FnOnce(&DrawingArea<BitMapBackend, Shift>) -> std::result::Result<(), String>,
{
    register_font()?;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root).map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    write_atomic(path, &encode_rgb(path, &buf, w, h)?)
}

/// PNG bytes of an RGB buffer.
pub fn encode_rgb(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| draw_err(path, e))?;
    Ok(bytes)
}

fn s<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// A polyline as separate segments: a thick polyline that reverses (a retreat, a wheel that
/// switches) would otherwise draw long mitre spikes.
fn segments(
    points: &[(f64, f64)],
    style: ShapeStyle,
) -> impl Iterator<Item = PathElement<(f64, f64)>> + '_ {
    points
        .windows(2)
        .map(move |w| PathElement::new(vec![w[0], w[1]], style))
}

/// The outline of a shape, in metres (circles as 96-gons).
pub fn outline(shape: &Shape) -> Vec<(f64, f64)> {
    match shape {
        Shape::Circle { x, y, r } => (0..96)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 96.0;
                (x + r * a.cos(), y + r * a.sin())
            })
            .collect(),
        _ => shape.vertices(),
    }
}

/// `shape` moved by `(dx, dy)` (m).
pub fn moved(shape: &Shape, (dx, dy): (f64, f64)) -> Shape {
    match shape {
        Shape::Circle { x, y, r } => Shape::Circle {
            x: x + dx,
            y: y + dy,
            r: *r,
        },
        Shape::Rect {
            x_min,
            y_min,
            x_max,
            y_max,
        } => Shape::Rect {
            x_min: x_min + dx,
            y_min: y_min + dy,
            x_max: x_max + dx,
            y_max: y_max + dy,
        },
        Shape::Polygon { points } => Shape::Polygon {
            points: points.iter().map(|&(x, y)| (x + dx, y + dy)).collect(),
        },
    }
}

/// Obstacle `i`'s path (m) when it moves: its waypoints, a loop's closed on its first.
pub fn mover_path(world: &World, i: usize) -> Option<Vec<(f64, f64)>> {
    let m = world.motions.get(i)?.as_ref()?;
    let mut points = m.path.clone();
    if m.kind == amnav_engine::model::motion::MotionKind::Loop {
        points.push(points[0]);
    }
    Some(points)
}

/// What a map of the world outlines: each obstacle that stands still as its closed outline,
/// and each mover as its path (the heat map and the contact sheet, which picture no decision).
pub fn outlines(world: &World) -> Vec<Vec<(f64, f64)>> {
    (0..world.shapes.len())
        .map(|i| {
            mover_path(world, i).unwrap_or_else(|| {
                let mut closed = outline(&world.shapes[i]);
                closed.push(closed[0]);
                closed
            })
        })
        .collect()
}

/// The world's movers where they are at decision `t` of a trial with decisions of `dt` s:
/// each moving shape, moved.
pub fn movers_at(world: &World, t: u32, dt: f64) -> Vec<Shape> {
    if world.movers.is_empty() {
        return Vec::new();
    }
    let offsets = world.offsets_at(t, dt);
    (0..world.shapes.len())
        .filter(|&i| world.motions[i].is_some())
        .map(|i| moved(&world.shapes[i], offsets[i]))
        .collect()
}

/// Pixel size of a figure of the arena: `long` on its long side, with room for the axes.
pub fn arena_size(world: &World, long: u32) -> (u32, u32) {
    let aspect = world.height / world.width;
    if aspect <= 1.0 {
        (long, ((long as f64 * aspect) as u32 + 120).min(long))
    } else {
        (((long as f64 / aspect) as u32 + 120).min(long), long)
    }
}

/// The colour of a mover and its path.
const MOVER: RGBColor = RGBColor(120, 150, 190);

/// Each obstacle of the world that stands still, filled, and each mover's path, `width`
/// pixels wide.
fn standing_and_paths<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    world: &World,
    width: u32,
) -> std::result::Result<(), String> {
    for (i, shape) in world.shapes.iter().enumerate() {
        if let Some(points) = mover_path(world, i) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    points,
                    MOVER.stroke_width(width),
                )))
                .map_err(s)?;
            continue;
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline(shape),
                RGBColor(150, 150, 150).filled(),
            )))
            .map_err(s)?;
    }
    Ok(())
}

/// The world's obstacles on `chart`: each that stands still, filled; each mover's path, and
/// the mover where it is at decision `end` (decisions of `dt` s), labelled.
fn obstacles<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    world: &World,
    (end, dt): (u32, f64),
    scale: f64,
) -> std::result::Result<(), String> {
    standing_and_paths(chart, world, (2.0 * scale).max(1.0) as u32)?;
    if world.movers.is_empty() {
        return Ok(());
    }
    let mover = MOVER;
    chart
        .draw_series(
            movers_at(world, end, dt)
                .iter()
                .map(|m| Polygon::new(outline(m), mover.mix(0.8).filled())),
        )
        .map_err(s)?
        .label(format!("mover at decision {end}, on its path"))
        .legend(move |(x, y)| Rectangle::new([(x + 8, y - 6), (x + 22, y + 6)], mover.filled()));
    Ok(())
}

/// `paths.png`: every trial's path of one instance over the world, with the punishments; a
/// mover as its path and where it was at the instance's end (decisions of `dt` s).
#[allow(clippy::too_many_arguments)]
/// A chart of an arena, in metres.
type ArenaChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A white picture of the arena in metres under `title`, its axes drawn, `scale` times the
/// fonts of a 1,600-pixel picture.
fn arena_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    world: &World,
    title: &str,
    scale: f64,
) -> std::result::Result<ArenaChart<'a, 'b>, String> {
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    root.fill(&WHITE).map_err(s)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(34.0))
        .margin((20.0 * scale) as u32)
        .x_label_area_size((70.0 * scale) as u32)
        .y_label_area_size((80.0 * scale) as u32)
        .build_cartesian_2d(0.0..world.width, 0.0..world.height)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(font(24.0))
        .axis_desc_style(font(28.0))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(s)?;
    Ok(chart)
}

pub fn paths(
    path: &Path,
    world: &World,
    dt: f64,
    title: &str,
    rows: &[TraceRow],
    trials: usize,
    long: u32,
) -> Result<()> {
    let size = arena_size(world, long);
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    png(path, size, |root| {
        let mut chart = arena_chart(root, world, title, scale)?;
        let end = rows.last().map_or(0, |r| r.decision);
        obstacles(&mut chart, world, (end, dt), scale)?;
        for t in 0..trials {
            let colour = trial_colour(t);
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.trial == t + 1)
                .map(|r| (r.x, r.y))
                .collect();
            // Earlier trials wider, so that a later path over the same ground leaves them seen.
            let width = ((2.0 + 2.0 * (trials - 1 - t) as f64) * scale).max(1.0) as u32;
            chart
                .draw_series(segments(&points, colour.stroke_width(width)))
                .map_err(s)?
                .label(format!("trial {}", t + 1))
                .legend(line_key(colour));
        }
        let punished: Vec<&TraceRow> = rows.iter().filter(|r| r.punished()).collect();
        let mark = (5.0 * scale).max(2.0) as i32;
        chart
            .draw_series(punished.iter().map(|r| {
                Cross::new(
                    (r.x, r.y),
                    mark,
                    RGBColor(200, 0, 0).stroke_width((2.0 * scale).max(1.0) as u32),
                )
            }))
            .map_err(s)?
            .label("punishment")
            .legend(move |(x, y)| Cross::new((x + 15, y), 6, RGBColor(200, 0, 0).stroke_width(2)));
        if let Some(first) = punished.first() {
            chart
                .draw_series(std::iter::once(Text::new(
                    "P",
                    (first.x + 0.08, first.y + 0.08),
                    font(30.0).into_font().style(FontStyle::Bold),
                )))
                .map_err(s)?;
        }
        let (sx, sy, _) = world.start;
        let (tx, ty) = world.target;
        let r_px = (14.0 * scale).max(5.0) as i32;
        chart
            .draw_series([EmptyElement::at((tx, ty))
                + Circle::new((0, 0), r_px, BLACK.stroke_width(2))
                + PathElement::new(vec![(-r_px, 0), (r_px, 0)], BLACK.stroke_width(2))
                + PathElement::new(vec![(0, -r_px), (0, r_px)], BLACK.stroke_width(2))])
            .map_err(s)?
            .label("target")
            .legend(|(x, y)| Circle::new((x + 15, y), 6, BLACK.stroke_width(2)));
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (sx, sy),
                r_px,
                BLACK.filled(),
            )))
            .map_err(s)?
            .label("start")
            .legend(|(x, y)| TriangleMarker::new((x + 15, y), 6, BLACK.filled()));
        legend(&mut chart, font(24.0), SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// Each robot of a world in its own colour: its path in the trial `trial` (from 1), from its
/// start (a triangle) to where the trial ended (a disc), its punishments crossed.
pub fn robots(
    path: &Path,
    world: &World,
    dt: f64,
    title: &str,
    traces: &[(usize, Vec<TraceRow>)],
    trial: usize,
    long: u32,
) -> Result<()> {
    let size = arena_size(world, long);
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    png(path, size, |root| {
        let mut chart = arena_chart(root, world, title, scale)?;
        let end = traces
            .iter()
            .filter_map(|(_, rows)| rows.last())
            .map(|r| r.decision)
            .max()
            .unwrap_or(0);
        obstacles(&mut chart, world, (end, dt), scale)?;
        let r_px = (12.0 * scale).max(4.0) as i32;
        let width = ((3.0 * scale).max(1.0)) as u32;
        for (robot, rows) in traces {
            let colour = trial_colour(*robot);
            let rows: Vec<&TraceRow> = rows.iter().filter(|r| r.trial == trial).collect();
            let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.x, r.y)).collect();
            chart
                .draw_series(segments(&points, colour.stroke_width(width)))
                .map_err(s)?
                .label(format!("robot {robot}"))
                .legend(line_key(colour));
            let (Some(first), Some(last)) = (points.first(), points.last()) else {
                continue;
            };
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    *first,
                    r_px,
                    colour.filled(),
                )))
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    *last,
                    r_px / 2,
                    colour.filled(),
                )))
                .map_err(s)?;
            let mark = (5.0 * scale).max(2.0) as i32;
            chart
                .draw_series(rows.iter().filter(|r| r.punished()).map(|r| {
                    Cross::new(
                        (r.x, r.y),
                        mark,
                        colour.mix(0.6).stroke_width(width.max(2) / 2),
                    )
                }))
                .map_err(s)?;
        }
        legend(&mut chart, font(24.0), SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// A figure of panels under one title: a white picture `size` pixels wide and high with
/// `title` on top; `draw` fills the area below the title.
fn titled<F>(path: &Path, size: (u32, u32), title: &str, draw: F) -> Result<()>
where
    F: FnOnce(&DrawingArea<BitMapBackend, Shift>) -> std::result::Result<(), String>,
{
    let scale = size.0 as f64 / 1600.0;
    png(path, size, |root| {
        root.fill(&WHITE).map_err(s)?;
        let root = root.margin((10.0 * scale) as u32, 0, 0, 0);
        let root = root
            .titled(title, (FONT, (34.0 * scale).max(8.0)))
            .map_err(s)?;
        draw(&root)
    })
}

/// A value of a trace row to plot against the decision number.
pub type Series = fn(&TraceRow) -> f64;

/// A figure of one or more panels, each one or more quantities of a trace against the decision
/// number, for trial 1 and the last trial (`distance.png`, `direction.png`, `wheels.png`).
pub fn over_decisions(
    path: &Path,
    title: &str,
    y_desc: &str,
    quantities: &[(&str, Series)],
    rows: &[TraceRow],
    trials: &[usize],
    long: u32,
) -> Result<()> {
    let size = (long, long * 9 / 16);
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    titled(path, size, title, |root| {
        let panels = root.split_evenly((quantities.len(), 1));
        for ((name, value), area) in quantities.iter().zip(panels.iter()) {
            let chosen: Vec<&TraceRow> =
                rows.iter().filter(|r| trials.contains(&r.trial)).collect();
            let last = chosen.iter().map(|r| r.decision).max().unwrap_or(1).max(1) as f64;
            let (mut lo, mut hi) = chosen
                .iter()
                .map(|r| value(r))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            if !lo.is_finite() {
                (lo, hi) = (0.0, 1.0);
            }
            let pad = ((hi - lo) * 0.05).max(1e-3);
            let mut chart = ChartBuilder::on(area)
                .margin((15.0 * scale) as u32)
                .x_label_area_size((60.0 * scale) as u32)
                .y_label_area_size((90.0 * scale) as u32)
                .build_cartesian_2d(0.0..last, (lo - pad)..(hi + pad))
                .map_err(s)?;
            let desc = if quantities.len() > 1 {
                format!("{name} ({y_desc})")
            } else {
                y_desc.to_string()
            };
            chart
                .configure_mesh()
                .x_desc("decision")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_desc(desc)
                .label_style(font(22.0))
                .axis_desc_style(font(24.0))
                .draw()
                .map_err(s)?;
            for &t in trials {
                let colour = trial_colour(t - 1);
                let points: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| r.trial == t)
                    .map(|r| (r.decision as f64, value(r)))
                    .collect();
                chart
                    .draw_series(segments(
                        &points,
                        colour.stroke_width((2.0 * scale).max(1.0) as u32),
                    ))
                    .map_err(s)?
                    .label(format!("trial {t}"))
                    .legend(line_key(colour));
            }
            legend(&mut chart, font(22.0), SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

/// A chart's legend, framed on a light background.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font: (&'static str, f64),
    position: SeriesLabelPosition,
) -> std::result::Result<(), String> {
    chart
        .configure_series_labels()
        .label_font(font)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(s)
}

/// A legend's key for a line of `colour`.
fn line_key(colour: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], colour.stroke_width(4))
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A panel of some quantity (0 to `top`) against the trial number.
fn trial_panel<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    trials: usize,
    top: f64,
    y_desc: &str,
    scale: f64,
) -> std::result::Result<Chart<'a, 'b>, String> {
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    let mut chart = ChartBuilder::on(area)
        .margin((20.0 * scale) as u32)
        .x_label_area_size((60.0 * scale) as u32)
        .y_label_area_size((100.0 * scale) as u32)
        .build_cartesian_2d(0.5..trials.max(1) as f64 + 0.5, 0.0..top)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc("trial")
        .y_desc(y_desc)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_labels(trials.max(2))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style(font(22.0))
        .axis_desc_style(font(24.0))
        .draw()
        .map_err(s)?;
    Ok(chart)
}

/// `learning.png`: success rate, and median decisions with the inter-quartile band, against
/// the trial number, over all instances.
pub fn learning(path: &Path, title: &str, trials: &[TrialRow], long: u32) -> Result<()> {
    let size = (long, long * 9 / 16);
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    titled(path, size, title, |root| {
        let (left, right) = root.split_horizontally(long / 2);
        let mut chart = trial_panel(&left, trials.len(), 100.0, "success (%)", scale)?;
        let colour = trial_colour(0);
        let success: Vec<(f64, f64)> = trials
            .iter()
            .map(|t| (t.trial as f64, 100.0 * t.success_rate))
            .collect();
        chart
            .draw_series(LineSeries::new(success.clone(), colour.stroke_width(3)))
            .map_err(s)?;
        chart
            .draw_series(success.iter().map(|&p| Circle::new(p, 6, colour.filled())))
            .map_err(s)?;

        let with_median: Vec<&TrialRow> = trials.iter().filter(|t| t.median.is_some()).collect();
        let top = with_median
            .iter()
            .filter_map(|t| t.p75.or(t.median))
            .fold(1.0f64, f64::max)
            * 1.1;
        let mut chart = trial_panel(
            &right,
            trials.len(),
            top,
            "decisions of the successes",
            scale,
        )?;
        let band: Vec<(f64, f64)> = with_median
            .iter()
            .map(|t| (t.trial as f64, t.p75.unwrap_or(0.0)))
            .chain(
                with_median
                    .iter()
                    .rev()
                    .map(|t| (t.trial as f64, t.p25.unwrap_or(0.0))),
            )
            .collect();
        if band.len() >= 2 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    colour.mix(0.25).filled(),
                )))
                .map_err(s)?
                .label("p25 to p75")
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 30, y + 6)], colour.mix(0.25).filled())
                });
        }
        let median: Vec<(f64, f64)> = with_median
            .iter()
            .filter_map(|t| t.median.map(|m| (t.trial as f64, m)))
            .collect();
        chart
            .draw_series(LineSeries::new(median.clone(), colour.stroke_width(3)))
            .map_err(s)?
            .label("median")
            .legend(line_key(colour));
        chart
            .draw_series(median.iter().map(|&p| Circle::new(p, 6, colour.filled())))
            .map_err(s)?;
        legend(&mut chart, font(22.0), SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

/// One panel of [`histograms`]: its title, the values counted, and labelled vertical marks.
pub struct HistogramPanel {
    pub title: String,
    pub values: Vec<u32>,
    pub marks: Vec<(String, f64)>,
}

/// Histograms of decisions, one panel each, over a shared range `0..top` in `bins` bins, with
/// counts on a log scale (the tails hold a few tables each).
pub fn histograms(
    path: &Path,
    title: &str,
    panels: &[HistogramPanel],
    top: u32,
    bins: u32,
    long: u32,
) -> Result<()> {
    let size = (long, long * 3 / 4);
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    let width = (top as f64 / bins as f64).max(1.0);
    titled(path, size, title, |root| {
        let rows = panels.len().div_ceil(2).max(1);
        let areas = root.split_evenly((rows, 2));
        for (k, (panel, area)) in panels.iter().zip(areas.iter()).enumerate() {
            let mut counts = vec![0u64; bins as usize];
            for &v in &panel.values {
                let b = ((v as f64 / width) as usize).min(bins as usize - 1);
                counts[b] += 1;
            }
            let most = counts.iter().copied().max().unwrap_or(1).max(1) as f64;
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, font(26.0))
                .margin((14.0 * scale) as u32)
                .margin_right((40.0 * scale) as u32)
                .x_label_area_size((55.0 * scale) as u32)
                .y_label_area_size((75.0 * scale) as u32)
                .build_cartesian_2d(0.0..top as f64, (0.8..most * 2.0).log_scale())
                .map_err(s)?;
            chart
                .configure_mesh()
                .x_desc("decisions to reach the target")
                .y_desc("tables")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| format!("{v:.0}"))
                .label_style(font(20.0))
                .axis_desc_style(font(22.0))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(s)?;
            let colour = trial_colour(0);
            chart
                .draw_series(
                    counts
                        .iter()
                        .enumerate()
                        .filter(|(_, &c)| c > 0)
                        .map(|(b, &c)| {
                            let x0 = b as f64 * width;
                            Rectangle::new(
                                [(x0, 0.8), (x0 + width, c as f64)],
                                colour.mix(0.7).filled(),
                            )
                        }),
                )
                .map_err(s)?;
            for (m, (label, x)) in panel.marks.iter().enumerate() {
                let c = trial_colour(m + 1);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(*x, 0.8), (*x, most * 2.0)],
                        c.stroke_width((3.0 * scale).max(1.0) as u32),
                    )))
                    .map_err(s)?
                    .label(label.clone())
                    .legend(line_key(c));
            }
            if !panel.marks.is_empty() {
                legend(&mut chart, font(18.0), SeriesLabelPosition::UpperRight)?;
            }
            let _ = k;
        }
        Ok(())
    })
}

/// One line of [`curves`]: its label and its points.
pub type Curve = (String, Vec<(f64, f64)>);

/// Panels of lines against a shared x axis, one panel per `(y label, top, curves)`, with
/// markers at the points and a legend (the report's curves over training worlds and density).
pub fn curves(
    path: &Path,
    title: &str,
    x_desc: &str,
    panels: &[(&str, f64, Vec<Curve>)],
    long: u32,
) -> Result<()> {
    let size = (long, long * 9 / 16);
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    let xs = panels
        .iter()
        .flat_map(|p| p.2.iter().flat_map(|c| c.1.iter().map(|q| q.0)))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let (x0, x1) = if xs.0.is_finite() && xs.1 > xs.0 {
        let pad = (xs.1 - xs.0) * 0.05;
        (xs.0 - pad, xs.1 + pad)
    } else {
        (0.0, 1.0)
    };
    titled(path, size, title, |root| {
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (area, (y_desc, top, lines)) in areas.iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .margin((20.0 * scale) as u32)
                .x_label_area_size((60.0 * scale) as u32)
                .y_label_area_size((80.0 * scale) as u32)
                .build_cartesian_2d(x0..x1, 0.0..*top)
                .map_err(s)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(*y_desc)
                .label_style(font(22.0))
                .axis_desc_style(font(24.0))
                .draw()
                .map_err(s)?;
            for (k, (label, points)) in lines.iter().enumerate() {
                let colour = trial_colour(k);
                chart
                    .draw_series(LineSeries::new(points.clone(), colour.stroke_width(3)))
                    .map_err(s)?
                    .label(label.as_str())
                    .legend(line_key(colour));
                chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, 6, colour.filled())))
                    .map_err(s)?;
            }
            legend(&mut chart, font(20.0), SeriesLabelPosition::LowerRight)?;
        }
        Ok(())
    })
}

/// One tile of [`world_sheet`]: a world, the path driven in it, and whether it reached.
pub struct WorldTile {
    pub world: World,
    pub path: Vec<(f64, f64)>,
    pub reached: bool,
}

/// A contact sheet of worlds, a tile each: its obstacles, start, target, and the path driven
/// (green when it reached the target, red when it timed out).
pub fn world_sheet(path: &Path, title: &str, tiles: &[WorldTile], long: u32) -> Result<()> {
    let columns = (tiles.len() as f64).sqrt().ceil().max(1.0) as usize;
    let rows = tiles.len().div_ceil(columns).max(1);
    let size = (
        long,
        (long as usize * rows / columns) as u32 + (60.0 * long as f64 / 1600.0) as u32,
    );
    let scale = long as f64 / 1600.0;
    let font = |pt: f64| (FONT, (pt * scale).max(8.0));
    titled(path, size, title, |root| {
        let areas = root.split_evenly((rows, columns));
        for (area, tile) in areas.iter().zip(tiles) {
            let w = &tile.world;
            let mut chart = ChartBuilder::on(area)
                .margin((6.0 * scale).max(2.0) as u32)
                .caption(&w.name, font(18.0))
                .build_cartesian_2d(0.0..w.width, 0.0..w.height)
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, 0.0), (w.width, w.height)],
                    BLACK.stroke_width(1),
                )))
                .map_err(s)?;
            // A mover as its path: the tile pictures no one decision.
            standing_and_paths(&mut chart, w, 2)?;
            let colour = if tile.reached {
                RGBColor(0, 140, 60)
            } else {
                RGBColor(200, 30, 30)
            };
            chart
                .draw_series(segments(&tile.path, colour.stroke_width(2)))
                .map_err(s)?;
            let r_px = (6.0 * scale).max(3.0) as i32;
            chart
                .draw_series([
                    EmptyElement::at(w.target) + Circle::new((0, 0), r_px, BLACK.stroke_width(2))
                ])
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (w.start.0, w.start.1),
                    r_px,
                    BLACK.filled(),
                )))
                .map_err(s)?;
        }
        Ok(())
    })
}
