//! Moving pictures, as animated PNGs that loop and hold their last frame:
//!
//! - `trajectory.png`: the pictured instance, trial by trial, one frame every K decisions of
//!   its trace: its disc and heading, its three sonar cones shaded by their readings, the
//!   target, the path so far (retreats drawn as they happen), the punishments flashing with
//!   their kind, and a caption with the trial, the decision, the situation and the action.
//!   In a world of several robots the world's other robots are drawn too, each disc and path
//!   in the robot's colour (`robots.png`'s), where they were at the frame's decision.
//! - `swarm.png`: every sampled instance as a dot over the arena, a panel per trial side by
//!   side, coloured by its state (searching, punished since the last frame, reached).
//!
//! Both are drawn from the folder's data alone: the trace, `world.toml` and `swarm.bin`, whose
//! samples the engine took on either path (so the frames are the same from CPU and GPU runs).
//! Frames are drawn in RGB with plotters, then mapped onto one small palette, so that a frame
//! takes one byte a pixel and the files stay small.

use super::figures::{mover_path, movers_at, outline, register_font, trial_colour};
use super::{bad, TraceRow};
use amnav::folder::write_atomic;
use amnav::pictures::Animation;
use amnav_engine::batch::SwarmSpec;
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;
use amnav_kernel::fixed::{degrees_to_turn, metres_to_len};
use plotters::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// Frames per trial the trajectory aims at: at 20 frames a second, three seconds a trial.
pub const TRAJECTORY_FRAMES_PER_TRIAL: usize = 60;

/// How long the last frame is held, in seconds.
const HOLD_SECONDS: u16 = 2;

/// The palette every frame is mapped onto: the drawing's colours, then a grey ramp for the
/// text's anti-aliasing.
const COLOURS: [RGBColor; 16] = [
    RGBColor(255, 255, 255), // background
    RGBColor(0, 0, 0),       // outlines, text
    RGBColor(190, 190, 190), // obstacles
    RGBColor(0, 114, 178),   // path, searching
    RGBColor(230, 159, 0),   // retreat, punished
    RGBColor(0, 158, 115),   // target, reached
    RGBColor(213, 94, 0),    // obstacle punishment
    RGBColor(204, 121, 167), // target punishment
    RGBColor(120, 80, 40),   // stall punishment
    RGBColor(255, 225, 205), // a sonar that reads its range
    RGBColor(250, 190, 180), // a sonar reading far
    RGBColor(240, 120, 100), // a sonar reading near
    RGBColor(200, 40, 30),   // a sonar reading very near
    RGBColor(150, 150, 150), // timed out
    RGBColor(90, 90, 90),    // grey
    RGBColor(60, 60, 60),    // the robot
];
const INK: RGBColor = COLOURS[1];
const OBSTACLE: RGBColor = COLOURS[2];
const SEARCHING: RGBColor = COLOURS[3];
const RETREAT: RGBColor = COLOURS[4];
const REACHED: RGBColor = COLOURS[5];
const TIMED_OUT: RGBColor = COLOURS[13];
const ROBOT: RGBColor = COLOURS[15];
const GREY: RGBColor = COLOURS[14];
const GREYS: usize = 16;

/// The palette's bytes, RGB triples: [`COLOURS`], then [`GREYS`] greys.
fn palette() -> Vec<[u8; 3]> {
    let mut p: Vec<[u8; 3]> = COLOURS.iter().map(|c| [c.0, c.1, c.2]).collect();
    p.extend((0..GREYS).map(|k| {
        let v = (k * 255 / (GREYS - 1)) as u8;
        [v, v, v]
    }));
    p
}

/// Maps RGB pixels onto the palette, each colour once (a frame holds few).
struct Quantiser {
    palette: Vec<[u8; 3]>,
    cache: HashMap<[u8; 3], u8>,
}

impl Quantiser {
    /// The palette, with `more` colours after it (the robots' that it lacks).
    fn new(more: &[RGBColor]) -> Quantiser {
        let mut palette = palette();
        for c in more {
            if !palette.contains(&[c.0, c.1, c.2]) {
                palette.push([c.0, c.1, c.2]);
            }
        }
        Quantiser {
            palette,
            cache: HashMap::new(),
        }
    }

    fn index(&mut self, rgb: [u8; 3]) -> u8 {
        let palette = &self.palette;
        *self.cache.entry(rgb).or_insert_with(|| {
            let d = |p: &[u8; 3]| {
                (0..3)
                    .map(|i| (p[i] as i32 - rgb[i] as i32).pow(2))
                    .sum::<i32>()
            };
            (0..palette.len())
                .min_by_key(|&i| d(&palette[i]))
                .unwrap_or(0) as u8
        })
    }

    /// A frame's indices. Neighbouring pixels are mostly the same colour: the last one is
    /// remembered, so that most pixels skip the table.
    fn frame(&mut self, rgb: &[u8]) -> Vec<u8> {
        let mut last = ([0u8; 3], self.index([0, 0, 0]));
        rgb.chunks_exact(3)
            .map(|p| {
                let c = [p[0], p[1], p[2]];
                if c != last.0 {
                    last = (c, self.index(c));
                }
                last.1
            })
            .collect()
    }
}

/// An animated PNG being written: indexed frames of one size, each shown `1 / fps` seconds,
/// the last held.
struct Apng {
    size: (u32, u32),
    fps: u32,
    frames: Vec<Vec<u8>>,
    quantiser: Quantiser,
}

impl Apng {
    fn new(size: (u32, u32), fps: u32, more: &[RGBColor]) -> Apng {
        Apng {
            size,
            fps,
            frames: Vec::new(),
            quantiser: Quantiser::new(more),
        }
    }

    fn push(&mut self, rgb: &[u8]) {
        let frame = self.quantiser.frame(rgb);
        self.frames.push(frame);
    }

    fn write(self, path: &Path) -> Result<usize> {
        let err = |e: png::EncodingError| bad(path, e);
        let (w, h) = self.size;
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, w, h);
            encoder.set_color(png::ColorType::Indexed);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_palette(self.quantiser.palette.concat());
            encoder.set_compression(png::Compression::High);
            encoder
                .set_animated(self.frames.len().max(1) as u32, 0)
                .map_err(err)?;
            let mut writer = encoder.write_header().map_err(err)?;
            let last = self.frames.len().saturating_sub(1);
            for (k, frame) in self.frames.iter().enumerate() {
                if k == last {
                    writer.set_frame_delay(HOLD_SECONDS, 1).map_err(err)?;
                } else {
                    writer.set_frame_delay(1, self.fps as u16).map_err(err)?;
                }
                writer.write_image_data(frame).map_err(err)?;
            }
            writer.finish().map_err(err)?;
        }
        write_atomic(path, &bytes)?;
        Ok(self.frames.len())
    }
}

/// Metres to pixels over an arena drawn `scale` pixels a metre, below a caption band.
#[derive(Clone, Copy)]
struct Frame {
    x0: i32,
    top: i32,
    scale: f64,
    height_m: f64,
}

impl Frame {
    fn px(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (
            self.x0 + (x * self.scale).round() as i32,
            self.top + ((self.height_m - y) * self.scale).round() as i32,
        )
    }
}

fn drawn<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> Error + '_ {
    move |e| bad(path, e)
}

/// Draws the arena, its obstacles, the start and the target into `rgb` (of width `w`).
fn draw_world(
    rgb: &mut [u8],
    (w, h): (u32, u32),
    world: &World,
    at: Frame,
    path: &Path,
) -> Result<()> {
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    let e = drawn(path);
    let corner = at.px((0.0, world.height));
    let far = at.px((world.width, 0.0));
    root.draw(&Rectangle::new([corner, far], INK.stroke_width(1)))
        .map_err(&e)?;
    for (i, shape) in world.shapes.iter().enumerate() {
        // A mover is drawn frame by frame (`draw_movers`); here, its path.
        if let Some(points) = mover_path(world, i) {
            let pts: Vec<(i32, i32)> = points.into_iter().map(|p| at.px(p)).collect();
            root.draw(&PathElement::new(pts, GREY.stroke_width(1)))
                .map_err(&e)?;
            continue;
        }
        draw_shape(&root, shape, at, &e)?;
    }
    let r = ((0.15 * at.scale).round() as i32).max(3);
    let target = at.px(world.target);
    root.draw(&Circle::new(target, r, REACHED.stroke_width(2)))
        .map_err(&e)?;
    root.draw(&Cross::new(target, r / 2 + 1, REACHED.stroke_width(2)))
        .map_err(&e)?;
    let start = at.px((world.start.0, world.start.1));
    root.draw(&TriangleMarker::new(start, r, INK.filled()))
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
}

/// One obstacle, filled and outlined.
fn draw_shape(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    shape: &amnav_engine::model::world::Shape,
    at: Frame,
    e: &impl Fn(DrawError) -> Error,
) -> Result<()> {
    let pts: Vec<(i32, i32)> = outline(shape).into_iter().map(|p| at.px(p)).collect();
    root.draw(&Polygon::new(pts.clone(), OBSTACLE.filled()))
        .map_err(e)?;
    let mut closed = pts;
    closed.push(closed[0]);
    root.draw(&PathElement::new(closed, INK.stroke_width(1)))
        .map_err(e)?;
    Ok(())
}

/// The world's movers where they are at decision `t` (decisions of `dt` s), into `rgb`.
fn draw_movers(
    rgb: &mut [u8],
    (w, h): (u32, u32),
    world: &World,
    (t, dt): (u32, f64),
    at: Frame,
    path: &Path,
) -> Result<()> {
    if world.movers.is_empty() {
        return Ok(());
    }
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    let e = drawn(path);
    for shape in movers_at(world, t, dt) {
        draw_shape(&root, &shape, at, &e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Where the caption band ends and the arena's scale, for an arena `long` pixels on its long
/// side and `panels` panels across with `gap` pixels between them.
fn layout(world: &World, long: u32, panels: u32, gap: u32) -> (u32, u32, f64, u32) {
    let across = (long.saturating_sub(gap * (panels - 1)) / panels).max(40);
    let caption = (across / 10).max(28);
    let scale = (across as f64 / world.width).min(across as f64 / world.height);
    let panel_w = (world.width * scale).ceil() as u32 + 1;
    let panel_h = (world.height * scale).ceil() as u32 + 1;
    let width = panels * panel_w + (panels - 1) * gap;
    (width, caption + panel_h, scale, panel_w)
}

/// A frame of one panel `long` pixels on its long side: its width, height and caption band,
/// and where the arena lies in it.
fn one_panel(world: &World, long: u32) -> (u32, u32, u32, Frame) {
    let (w, h, scale, _) = layout(world, long, 1, 0);
    let caption = h - ((world.height * scale).ceil() as u32 + 1);
    let at = Frame {
        x0: 0,
        top: caption as i32,
        scale,
        height_m: world.height,
    };
    (w, h, caption, at)
}

/// The names of a situation's +1 components: obstacle left, front, right or none, and the
/// target's side once it is known.
pub fn situation_words(x: u32) -> String {
    use amnav_kernel::layout::{X_NO, X_OF, X_OL, X_OR, X_TL, X_TR};
    let mut words: Vec<&str> = Vec::new();
    for (bit, name) in [(X_OL, "OL"), (X_OF, "OF"), (X_OR, "OR"), (X_NO, "NO")] {
        if x & bit != 0 {
            words.push(name);
        }
    }
    if x & X_TL != 0 {
        words.push("TL");
    } else if x & X_TR != 0 {
        words.push("TR");
    } else {
        words.push("target hidden");
    }
    words.join(" ")
}

/// The frames of a trace: every `every`-th decision of each trial, and its last, so that the
/// longest trial takes about [`TRAJECTORY_FRAMES_PER_TRIAL`] frames.
pub fn trajectory_frames(rows: &[TraceRow]) -> (usize, Vec<usize>) {
    let mut longest = 0;
    let mut start = 0;
    for k in 1..=rows.len() {
        if k == rows.len() || rows[k].trial != rows[start].trial {
            longest = longest.max(k - start);
            start = k;
        }
    }
    let every = longest.div_ceil(TRAJECTORY_FRAMES_PER_TRIAL).max(1);
    let mut frames = Vec::new();
    let mut start = 0;
    for k in 1..=rows.len() {
        if k == rows.len() || rows[k].trial != rows[start].trial {
            frames.extend((start..k).filter(|i| (i - start) % every == every - 1 || *i == k - 1));
            start = k;
        }
    }
    (every, frames)
}

/// The readings of the three sonars at a traced pose, sensed again without noise, as fractions
/// of the range (1: nothing within range).
fn readings(world: &World, params: &Params, row: &TraceRow) -> Result<[f64; 3]> {
    let mut clean = params.clone();
    clean.noise = 0.0;
    clean.dropout = 0.0;
    let batch = amnav_engine::batch::Batch::seeds(world.clone(), clean, [0]);
    let compiled = batch.compile()?;
    let bindings = compiled.bindings();
    let scene = bindings.scene(&compiled.instances[0]);
    // Decision k sensed with k - 1 decisions made: the movers where they were then.
    let places = amnav_kernel::cpu::movers::place_all(&scene, row.decision.saturating_sub(1));
    let r = amnav_kernel::cpu::sonar::sense::<true>(
        &scene,
        &places,
        metres_to_len(row.x),
        metres_to_len(row.y),
        degrees_to_turn(row.heading_deg),
        Default::default(),
    );
    let range = scene.params.sensor_range as f64;
    Ok(r.map(|v| (v as f64 / range).clamp(0.0, 1.0)))
}

/// The shade of a sonar cone reading `fraction` of its range.
fn cone_colour(fraction: f64) -> RGBColor {
    if fraction >= 1.0 {
        COLOURS[9]
    } else if fraction > 0.6 {
        COLOURS[10]
    } else if fraction > 0.3 {
        COLOURS[11]
    } else {
        COLOURS[12]
    }
}

fn punishment_colour(judged: &str) -> Option<RGBColor> {
    match judged {
        "obstacle" => Some(COLOURS[6]),
        "target" => Some(COLOURS[7]),
        "stall" => Some(COLOURS[8]),
        _ => None,
    }
}

/// Draws `trajectory.png` of one traced instance, with `others` (the traces of its world's
/// other robots, each with its robot) beside it; returns its frame count.
#[allow(clippy::too_many_arguments)]
pub fn trajectory(
    path: &Path,
    world: &World,
    params: &Params,
    instance: usize,
    rows: &[TraceRow],
    others: &[(usize, Vec<TraceRow>)],
    animation: &Animation,
) -> Result<usize> {
    register_font()?;
    let (w, h, caption, at) = one_panel(world, animation.frame_size);
    let scale = at.scale;
    let e = drawn(path);
    let mut background = vec![255u8; (w * h * 3) as usize];
    draw_world(&mut background, (w, h), world, at, path)?;
    let (_, frames) = trajectory_frames(rows);
    let font_px = (caption as f64 * 0.4).max(10.0);
    let radius_px = ((params.radius * scale).round() as i32).max(2);
    let range_px = params.sensor_range * scale;
    let colours: Vec<RGBColor> = others
        .iter()
        .map(|(r, _)| mate_colour(*r, instance))
        .collect();
    let mut apng = Apng::new((w, h), animation.fps, &colours);
    let mut trail = background.clone();
    let mut drawn_to = 0usize;
    let mut flash: Option<(usize, &str)> = None;
    for &k in &frames {
        let row = &rows[k];
        // The path so far: each move from its pose to the next, in this trial. A move after
        // a punishment includes the retreat, and is drawn as one.
        let root = BitMapBackend::with_buffer(&mut trail, (w, h)).into_drawing_area();
        while drawn_to < k {
            if let Some(punished) = draw_move(&root, &rows[drawn_to..], at, &e)? {
                flash = Some((drawn_to + 1, punished));
            }
            drawn_to += 1;
        }
        root.present().map_err(&e)?;
        drop(root);
        let mut rgb = trail.clone();
        // The movers where the robot sensed them as this decision began.
        let clock = (row.decision.saturating_sub(1), params.dt);
        draw_movers(&mut rgb, (w, h), world, clock, at, path)?;
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            let centre = at.px((row.x, row.y));
            let heading = row.heading_deg.to_radians();
            let robot = Robot {
                centre,
                heading,
                radius_px,
                range_px,
                half_cone: params.cone.to_radians() / 2.0,
            };
            robot.draw_cones(&root, readings(world, params, row)?, &e)?;
            for ((_, trace), &colour) in others.iter().zip(&colours) {
                draw_other(&root, trace, row, at, radius_px, colour, &e)?;
            }
            if let Some((at_row, kind)) = flash {
                if at_row + 4 >= k && at_row <= k + 1 {
                    draw_flash(&root, kind, centre, radius_px, font_px, &e)?;
                }
            }
            robot.draw_disc(&root, &e)?;
            frame_caption(&root, instance, row, font_px, &e)?;
            root.present().map_err(&e)?;
        }
        apng.push(&rgb);
        // The trial ended on this frame: the next one starts on the bare world.
        if k + 1 < rows.len() && rows[k + 1].trial != row.trial {
            trail.copy_from_slice(&background);
            drawn_to = k + 1;
            flash = None;
        }
    }
    apng.write(path)
}

/// The move from `rows[0]`'s pose to `rows[1]`'s onto the trail, if both are of one trial (a
/// move after a punishment includes the retreat, and is drawn as one, thicker); the kind of
/// punishment judged at `rows[0]`, if any.
fn draw_move<'r>(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    rows: &'r [TraceRow],
    at: Frame,
    e: &impl Fn(DrawError) -> Error,
) -> Result<Option<&'r str>> {
    let (a, b) = (&rows[0], &rows[1]);
    if a.trial == b.trial {
        let colour = if a.punished() { RETREAT } else { SEARCHING };
        root.draw(&PathElement::new(
            vec![at.px((a.x, a.y)), at.px((b.x, b.y))],
            colour.stroke_width(if a.punished() { 2 } else { 1 }),
        ))
        .map_err(e)?;
    }
    Ok(a.punished().then_some(a.judged.as_str()))
}

/// A punishment of `kind` flashed around the robot at `centre`: a ring and its name.
fn draw_flash(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    kind: &str,
    centre: (i32, i32),
    radius_px: i32,
    font_px: f64,
    e: &impl Fn(DrawError) -> Error,
) -> Result<()> {
    if let Some(c) = punishment_colour(kind) {
        root.draw(&Circle::new(centre, radius_px * 3, c.stroke_width(3)))
            .map_err(e)?;
        root.draw(&Text::new(
            format!("{kind} punishment"),
            (centre.0 + radius_px * 3 + 2, centre.1 - radius_px * 3),
            ("sans-serif", font_px).into_font().color(&c),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// Another robot of the pictured one's world at `row`'s decision (its last traced row of the
/// trial at or before it): its path in the trial so far and its disc, in `colour`.
fn draw_other(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    trace: &[TraceRow],
    row: &TraceRow,
    at: Frame,
    radius_px: i32,
    colour: RGBColor,
    e: &impl Fn(DrawError) -> Error,
) -> Result<()> {
    let so_far: Vec<(i32, i32)> = trace
        .iter()
        .filter(|r| r.trial == row.trial && r.decision <= row.decision)
        .map(|r| at.px((r.x, r.y)))
        .collect();
    let Some(&centre) = so_far.last() else {
        return Ok(());
    };
    root.draw(&PathElement::new(so_far, colour.stroke_width(1)))
        .map_err(e)?;
    draw_mate(root, centre, radius_px, colour, e)
}

/// The colour a frame draws robot `mate` of the pictured robot's world in: its `robots.png`
/// colour, except that robot 0 takes the pictured robot's, since the pictured robot's path is
/// drawn in robot 0's blue.
fn mate_colour(mate: usize, pictured: usize) -> RGBColor {
    trial_colour(if mate == 0 { pictured } else { mate })
}

/// Another robot's disc at `centre`, in `colour` and outlined.
fn draw_mate(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    centre: (i32, i32),
    radius_px: i32,
    colour: RGBColor,
    e: &impl Fn(DrawError) -> Error,
) -> Result<()> {
    root.draw(&Circle::new(centre, radius_px, colour.filled()))
        .map_err(e)?;
    root.draw(&Circle::new(centre, radius_px, INK.stroke_width(1)))
        .map_err(e)?;
    Ok(())
}

/// A trajectory frame's two caption lines: the instance, trial and decision; the situation,
/// the action and any punishment.
fn frame_caption(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    instance: usize,
    row: &TraceRow,
    font_px: f64,
    e: &impl Fn(DrawError) -> Error,
) -> Result<()> {
    let action = format!(
        "({:+}, {:+})",
        if row.v_left >= 0.0 { 1 } else { -1 },
        if row.v_right >= 0.0 { 1 } else { -1 }
    );
    root.draw(&Text::new(
        format!(
            "Instance {instance}, trial {}, decision {}",
            row.trial, row.decision
        ),
        (6, 4),
        ("sans-serif", font_px),
    ))
    .map_err(e)?;
    root.draw(&Text::new(
        format!(
            "situation {}; action {action}{}",
            row.situation.map_or("not traced".into(), situation_words),
            if row.punished() {
                format!(", punished ({})", row.judged)
            } else {
                String::new()
            }
        ),
        (6, 6 + font_px as i32),
        ("sans-serif", font_px),
    ))
    .map_err(e)?;
    Ok(())
}

/// What drawing into a frame's buffer can fail with.
type DrawError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

/// A robot as a frame draws it: where, which way, and how large its disc and sonars are.
struct Robot {
    centre: (i32, i32),
    /// Radians, counter-clockwise from +x.
    heading: f64,
    radius_px: i32,
    range_px: f64,
    half_cone: f64,
}

impl Robot {
    /// The left, front and right sonars, each a cone of `cone` degrees as far as it reads
    /// (`sensed`: fractions of the range).
    fn draw_cones(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
        sensed: [f64; 3],
        e: &impl Fn(DrawError) -> Error,
    ) -> Result<()> {
        let (centre, half) = (self.centre, self.half_cone);
        for (s, offset) in [(0usize, 1.0f64), (1, 0.0), (2, -1.0)] {
            let axis = self.heading + offset * std::f64::consts::FRAC_PI_2;
            let reach = self.range_px * sensed[s].max(0.05) + self.radius_px as f64;
            let mut pts = vec![centre];
            for j in 0..=8 {
                let a = axis - half + 2.0 * half * j as f64 / 8.0;
                pts.push((
                    centre.0 + (reach * a.cos()).round() as i32,
                    centre.1 - (reach * a.sin()).round() as i32,
                ));
            }
            root.draw(&Polygon::new(pts, cone_colour(sensed[s]).filled()))
                .map_err(e)?;
        }
        Ok(())
    }

    /// The disc and a stroke along the heading.
    fn draw_disc(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
        e: &impl Fn(DrawError) -> Error,
    ) -> Result<()> {
        let (centre, r) = (self.centre, self.radius_px as f64);
        root.draw(&Circle::new(centre, self.radius_px, ROBOT.filled()))
            .map_err(e)?;
        let nose = (
            centre.0 + ((r * 1.8) * self.heading.cos()).round() as i32,
            centre.1 - ((r * 1.8) * self.heading.sin()).round() as i32,
        );
        root.draw(&PathElement::new(vec![centre, nose], INK.stroke_width(2)))
            .map_err(e)?;
        Ok(())
    }
}

/// What an agent's frame shows: a robot's pose (x, y in m, heading in degrees), its readings
/// (m) and its path so far in this episode, and a caption.
pub struct AgentView<'a> {
    /// x, y (m) and heading (degrees).
    pub pose: (f64, f64, f64),
    /// The sonar readings left, front, right (m).
    pub readings: [f64; 3],
    /// The positions of the episode so far (m), oldest first.
    pub path: &'a [(f64, f64)],
    /// The pictured robot's number in its world.
    pub robot: usize,
    /// The world's other robots, each with its robot number and where it stands (m).
    pub mates: &'a [(usize, (f64, f64))],
    /// The caption's line.
    pub caption: String,
}

/// One frame of a robot driven by an agent, as `trajectory.png` draws its frames: the world,
/// the path so far, the sonar cones, the disc and heading, and a caption; `long` pixels on the
/// long side. The RGB bytes, row by row, and the width and height.
pub fn agent_frame(
    world: &World,
    params: &Params,
    view: &AgentView<'_>,
    long: u32,
) -> Result<(Vec<u8>, u32, u32)> {
    register_font()?;
    let path = Path::new("the frame");
    let (w, h, caption, at) = one_panel(world, long);
    let scale = at.scale;
    let e = drawn(path);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    draw_world(&mut rgb, (w, h), world, at, path)?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let trail: Vec<(i32, i32)> = view.path.iter().map(|&p| at.px(p)).collect();
        if trail.len() > 1 {
            root.draw(&PathElement::new(trail, SEARCHING.stroke_width(1)))
                .map_err(&e)?;
        }
        let robot = Robot {
            centre: at.px((view.pose.0, view.pose.1)),
            heading: view.pose.2.to_radians(),
            radius_px: ((params.radius * scale).round() as i32).max(2),
            range_px: params.sensor_range * scale,
            half_cone: params.cone.to_radians() / 2.0,
        };
        let sensed = view
            .readings
            .map(|r| (r / params.sensor_range).clamp(0.0, 1.0));
        robot.draw_cones(&root, sensed, &e)?;
        for &(mate, at_m) in view.mates {
            let colour = mate_colour(mate, view.robot);
            draw_mate(&root, at.px(at_m), robot.radius_px, colour, &e)?;
        }
        robot.draw_disc(&root, &e)?;
        let font_px = (caption as f64 * 0.4).max(10.0);
        root.draw(&Text::new(
            view.caption.clone(),
            (6, 4),
            ("sans-serif", font_px),
        ))
        .map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok((rgb, w, h))
}

/// A swarm instance's state at a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dot {
    Searching,
    Punished,
    Reached,
    TimedOut,
}

/// The swarm's samples and what each trial of each sampled instance ended with.
pub struct Swarm<'a> {
    pub spec: SwarmSpec,
    pub samples: &'a [u32],
    /// Per sampled instance and trial: whether it reached the target.
    pub reached: &'a [bool],
    /// The length of a decision (s), for the movers' places.
    pub dt: f64,
}

impl Swarm<'_> {
    /// The frames until the last sampled instance of any trial has finished, plus one.
    fn frames(&self) -> u32 {
        let s = &self.spec;
        let mut last = 0;
        for k in 0..s.count {
            for t in 0..s.trials {
                for f in (0..s.frames).rev() {
                    if self.samples[s.index(k, t, f) + 3] == 1 {
                        last = last.max(f + 1);
                        break;
                    }
                }
            }
        }
        (last + 1).min(s.frames)
    }

    /// Instance `k`'s position and state in `trial` at `frame`; `None` while unsampled.
    fn dot(&self, k: u32, trial: u32, frame: u32, world: &World) -> Option<((f64, f64), Dot)> {
        let s = &self.spec;
        let at = s.index(k, trial, frame);
        let sample = &self.samples[at..at + 4];
        if sample[3] == 1 {
            let punished = frame > 0 && {
                let before = &self.samples[at - 4..at];
                before[3] == 1 && sample[2] > before[2]
            };
            let pos = (
                amnav_kernel::fixed::len_to_metres(sample[0] as i32 as i64),
                amnav_kernel::fixed::len_to_metres(sample[1] as i32 as i64),
            );
            return Some((
                pos,
                if punished {
                    Dot::Punished
                } else {
                    Dot::Searching
                },
            ));
        }
        // Past the trial's end: at the target, or where it stopped.
        let last = (0..frame)
            .rev()
            .find(|&f| self.samples[s.index(k, trial, f) + 3] == 1)?;
        if self.reached[(k * s.trials + trial) as usize] {
            Some((world.target, Dot::Reached))
        } else {
            let at = s.index(k, trial, last);
            Some((
                (
                    amnav_kernel::fixed::len_to_metres(self.samples[at] as i32 as i64),
                    amnav_kernel::fixed::len_to_metres(self.samples[at + 1] as i32 as i64),
                ),
                Dot::TimedOut,
            ))
        }
    }
}

/// Each swarm panel's caption at decision `decision`: its trial, and its dots' `counts` (by
/// [`Dot`]), the panels' left edges at `lefts`.
fn swarm_captions(
    rgb: &mut [u8],
    (w, h): (u32, u32),
    lefts: &[i32],
    counts: &[[u32; 4]],
    decision: u32,
    font_px: f64,
    e: &impl Fn(DrawError) -> Error,
) -> Result<()> {
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    for (t, (&x0, c)) in lefts.iter().zip(counts).enumerate() {
        root.draw(&Text::new(
            format!("trial {}, decision {decision}", t + 1),
            (x0 + 4, 4),
            ("sans-serif", font_px),
        ))
        .map_err(e)?;
        root.draw(&Text::new(
            format!(
                "{} searching, {} punished, {} reached",
                c[0] + c[3],
                c[1],
                c[2]
            ),
            (x0 + 4, 6 + font_px as i32),
            ("sans-serif", font_px * 0.85),
        ))
        .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// A square dot of half-side `dot` at `(cx, cy)` in `rgb` (of `(w, h)`), in `colour`,
/// clipped to the right and bottom of the image and to the left and top at `corner`.
fn paint_dot(
    rgb: &mut [u8],
    (w, h): (u32, u32),
    (cx, cy): (i32, i32),
    dot: i32,
    corner: (i32, i32),
    colour: RGBColor,
) {
    for y in (cy - dot).max(corner.1)..=(cy + dot).min(h as i32 - 1) {
        for x in (cx - dot).max(corner.0)..=(cx + dot).min(w as i32 - 1) {
            let i = (y as usize * w as usize + x as usize) * 3;
            rgb[i..i + 3].copy_from_slice(&[colour.0, colour.1, colour.2]);
        }
    }
}

/// Draws `swarm.png`: a panel per trial side by side, every sampled instance a dot; returns
/// its frame count.
pub fn swarm(path: &Path, world: &World, swarm: &Swarm, animation: &Animation) -> Result<usize> {
    register_font()?;
    let s = swarm.spec;
    let gap = 12;
    let long = animation.frame_size * s.trials + gap * (s.trials - 1);
    let (w, h, scale, panel_w) = layout(world, long, s.trials, gap);
    let caption = h - ((world.height * scale).ceil() as u32 + 1);
    let e = drawn(path);
    let panel = |t: u32| Frame {
        x0: (t * (panel_w + gap)) as i32,
        top: caption as i32,
        scale,
        height_m: world.height,
    };
    let mut background = vec![255u8; (w * h * 3) as usize];
    for t in 0..s.trials {
        draw_world(&mut background, (w, h), world, panel(t), path)?;
    }
    let font_px = (caption as f64 * 0.36).max(10.0);
    let frames = swarm.frames();
    let mut apng = Apng::new((w, h), animation.fps, &[]);
    let dot = (scale * 0.05).round().clamp(1.0, 3.0) as i32;
    for f in 0..frames {
        let mut rgb = background.clone();
        // The movers where the swarm sensed them at this frame's decision.
        for t in 0..s.trials {
            draw_movers(
                &mut rgb,
                (w, h),
                world,
                (f * s.every, swarm.dt),
                panel(t),
                path,
            )?;
        }
        let mut counts = vec![[0u32; 4]; s.trials as usize];
        for t in 0..s.trials {
            let at = panel(t);
            for k in 0..s.count {
                let Some((pos, state)) = swarm.dot(k, t, f, world) else {
                    continue;
                };
                counts[t as usize][state as usize] += 1;
                let colour = match state {
                    Dot::Searching => SEARCHING,
                    Dot::Punished => RETREAT,
                    Dot::Reached => REACHED,
                    Dot::TimedOut => TIMED_OUT,
                };
                let corner = (at.x0, caption as i32);
                paint_dot(&mut rgb, (w, h), at.px(pos), dot, corner, colour);
            }
        }
        let lefts: Vec<i32> = (0..s.trials).map(|t| panel(t).x0).collect();
        swarm_captions(&mut rgb, (w, h), &lefts, &counts, f * s.every, font_px, &e)?;
        apng.push(&rgb);
    }
    apng.write(path)
}
