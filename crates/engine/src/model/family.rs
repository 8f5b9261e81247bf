//! World families: a TOML file that describes a distribution of worlds, and world `w` of it as
//! a pure function of (family, w).
//!
//! ```toml
//! family = "forest"                                  # marks a family file, and names it
//! arena = { width = 10.0, height = 10.0 }
//! start = { x = 1.0, y = 1.0, heading = 0.0 }        # fixed, or drawn:
//! # start = { region = { x_min = 0.5, y_min = 0.5, x_max = 2.5, y_max = 2.5 }, heading = [0.0, 360.0] }
//! target = { x = 9.0, y = 9.0 }                      # fixed, or { region = { ... } }
//! gap = 0.15              # the least distance between two obstacles (m)
//! clearance = 0.5         # no obstacle nearer the start or the target than this (m)
//! robot_radius = 0.15     # the disc that must have a path (m)
//! density = 1.0           # scales every count range (the knob of a family)
//! circles = { count = [8, 14], radius = [0.15, 0.45] }
//! rects = { count = [0, 2], width = [0.3, 1.2], height = [0.3, 1.2] }
//! polygons = { count = [0, 3], radius = [0.25, 0.6], vertices = [3, 8], irregularity = 0.4, spikiness = 0.3 }
//! rooms = { walls = [1, 2], thickness = 0.2, door = [0.8, 1.2] }
//! ```
//!
//! Every random number is `H(w, stream, counter)` (SPEC's hash, `rng::draw`), on the streams
//! from [`FAMILY_STREAM`] on: attempt `k` of world `w` draws on stream `FAMILY_STREAM + k`, its
//! counter counting the draws in a fixed order (start, target, walls, circles, rects,
//! polygons). No shared counter is involved, so world `w` is the same whatever else runs.
//!
//! The redraw rule: an attempt whose world has no collision-free path for a disc of
//! `robot_radius` from the start to within [`SOLVABLE_TARGET_RADIUS`] (the default
//! `target_radius`) of the target (the exact path of [`super::paths`], which the world keeps) is
//! dropped, and the next attempt is drawn; a family that gives none within [`MAX_ATTEMPTS`] is an error
//! that names it. An obstacle that finds no place within [`PLACEMENT_TRIES`] draws is left out.

use super::world::{
    line_of, ArenaSpec, CircleSpec, PointSpec, PolygonSpec, RectSpec, StartSpec, World, WorldFile,
};
use crate::error::{Error, Result};
use crate::model::motion::{Motion, MotionKind, MAX_SPEED_M_S};
use crate::model::world::Shape;
use amnav_kernel::fixed::MAX_ARENA_M;
use amnav_kernel::layout::{MAX_MOVERS, MAX_OBSTACLES, MAX_ROBOTS};
use amnav_kernel::rng::draw;
use serde::Deserialize;
use std::fmt::Write;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// The first random stream of world generation; attempt `k` draws on `FAMILY_STREAM + k`.
/// Far above the trials' streams (1..=100), so the two never meet.
pub const FAMILY_STREAM: u32 = 0x4000_0000;
/// The first counter of the draws of a world's robots after the first: far past those of its
/// obstacles, so that robot 0's world is the one a family of one robot draws.
const ROBOT_COUNTER: u32 = 1 << 24;
/// Attempts at a solvable world before the family is refused.
pub const MAX_ATTEMPTS: u32 = 64;
/// The target radius (m) of the solvability rule: the default `target_radius`.
pub const SOLVABLE_TARGET_RADIUS: f64 = 0.15;
/// Draws of a place for one obstacle before it is left out.
pub const PLACEMENT_TRIES: u32 = 50;
/// The most worlds one `--worlds` range may name.
pub const MAX_WORLDS: u64 = 1_000_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FamilyFile {
    family: String,
    arena: Spanned<Arena>,
    start: Spanned<PlaceSpec>,
    target: Spanned<PlaceSpec>,
    #[serde(default)]
    gap: Option<Spanned<f64>>,
    #[serde(default)]
    clearance: Option<Spanned<f64>>,
    #[serde(default)]
    robot_radius: Option<Spanned<f64>>,
    #[serde(default)]
    density: Option<Spanned<f64>>,
    circles: Option<Spanned<CircleGen>>,
    rects: Option<Spanned<RectGen>>,
    polygons: Option<Spanned<PolygonGen>>,
    rooms: Option<Spanned<RoomGen>>,
    movers: Option<Spanned<MoverGen>>,
    #[serde(default)]
    robots: Option<Spanned<u32>>,
}

/// The shapes a family's movers are drawn as.
#[derive(Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
enum MoverShape {
    /// Circles of radius `size`.
    #[default]
    Circle,
    /// Squares of half-side `size`.
    Box,
    /// Either, drawn evenly.
    Mixed,
}

/// The paths a family's movers are drawn on.
#[derive(Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
enum MoverPath {
    /// Back and forth on a straight line across the start-target line.
    #[default]
    Patrol,
    /// Round a rectangle about a point of the start-target line.
    Loop,
    /// Either, drawn evenly.
    Mixed,
}

#[derive(Deserialize, Clone, Copy, Debug)]
#[serde(deny_unknown_fields)]
struct MoverGen {
    count: [u32; 2],
    /// m/s.
    speed: [f64; 2],
    /// A circle's radius, or a box's half-side (m).
    size: [f64; 2],
    #[serde(default)]
    shape: MoverShape,
    #[serde(default)]
    path: MoverPath,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct Arena {
    width: f64,
    height: f64,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct Region {
    x_min: f64,
    y_min: f64,
    x_max: f64,
    y_max: f64,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct PlaceSpec {
    x: Option<f64>,
    y: Option<f64>,
    region: Option<Region>,
    /// Degrees: one value, or a range `[lo, hi]` drawn from (starts only).
    heading: Option<Heading>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(untagged)]
enum Heading {
    Fixed(f64),
    Range([f64; 2]),
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct CircleGen {
    count: [u32; 2],
    radius: [f64; 2],
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct RectGen {
    count: [u32; 2],
    width: [f64; 2],
    height: [f64; 2],
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct PolygonGen {
    count: [u32; 2],
    radius: [f64; 2],
    vertices: [u32; 2],
    #[serde(default)]
    irregularity: f64,
    #[serde(default)]
    spikiness: f64,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct RoomGen {
    walls: [u32; 2],
    thickness: f64,
    door: [f64; 2],
}

/// Where a start or a target comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Place {
    Fixed(f64, f64),
    Region(f64, f64, f64, f64),
}

/// A validated family.
#[derive(Clone, Debug)]
pub struct Family {
    /// Its name (`family = "..."`).
    pub name: String,
    /// The file it came from.
    pub source: String,
    arena: (f64, f64),
    start: Place,
    heading: (f64, f64),
    target: Place,
    gap: f64,
    clearance: f64,
    /// The disc that must have a path from the start to the target (m).
    pub robot_radius: f64,
    density: f64,
    circles: Option<CircleGen>,
    rects: Option<RectGen>,
    polygons: Option<PolygonGen>,
    rooms: Option<RoomGen>,
    movers: Option<MoverGen>,
    /// The robots each world holds (`robots = R`; 1 unless the file or `--robots` says).
    pub robots: u32,
    /// Whether the file sets `robots`, which `--robots` then leaves.
    robots_given: bool,
    /// The family file's text.
    pub text: String,
}

impl std::fmt::Debug for CircleGen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "circles {:?} r {:?}", self.count, self.radius)
    }
}
impl std::fmt::Debug for RectGen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "rects {:?}", self.count)
    }
}
impl std::fmt::Debug for PolygonGen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "polygons {:?}", self.count)
    }
}
impl std::fmt::Debug for RoomGen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "rooms {:?}", self.walls)
    }
}

/// Whether `text` is a family file (it sets `family`), rather than a world file.
pub fn is_family(text: &str) -> bool {
    match toml::from_str::<toml::Table>(text) {
        Ok(t) => t.contains_key("family"),
        // A file that does not parse is a family when a line sets `family`, so that its error
        // is reported as a family file's.
        Err(_) => crate::model::key_line(text, "family").is_some(),
    }
}

/// A generated world with what its generation did.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The world.
    pub world: World,
    /// Attempts dropped before it for having no path.
    pub redraws: u32,
    /// Its shortest path for the family's robot (m).
    pub shortest_path: f64,
}

/// An attempt at a world, drawn: its ends (m), its heading (degrees) and its obstacles.
struct Drawn {
    start: (f64, f64),
    heading: f64,
    target: (f64, f64),
    placed: Vec<Piece>,
    /// The movers: each a circle or a rect where its path starts, and its motion.
    movers: Vec<(Piece, Motion)>,
}

impl Drawn {
    /// Every obstacle in the world file's order within each list: those that stand still,
    /// then the movers, each with its motion.
    fn pieces(&self) -> impl Iterator<Item = (&Piece, Option<&Motion>)> {
        self.placed
            .iter()
            .map(|p| (p, None))
            .chain(self.movers.iter().map(|(p, m)| (p, Some(m))))
    }
}

/// A uniform draw in [0, 1) from the attempt's stream.
struct Draws {
    world: u32,
    stream: u32,
    counter: u32,
}

impl Draws {
    fn unit(&mut self) -> f64 {
        let r = draw(self.world, self.stream, self.counter);
        self.counter += 1;
        r as f64 / 4_294_967_296.0
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn whole(&mut self, lo: u32, hi: u32) -> u32 {
        lo + ((hi - lo + 1) as f64 * self.unit()) as u32
    }
}

/// An obstacle being placed, as the world file will state it.
#[derive(Clone)]
enum Piece {
    Circle(f64, f64, f64),
    Rect(f64, f64, f64, f64),
    /// The points, and their bounding circle (see [`Piece::polygon`]).
    Polygon(Vec<(f64, f64)>, (f64, f64, f64)),
}

impl Piece {
    /// A polygon, with the circle about its points' mean that holds them all.
    fn polygon(p: Vec<(f64, f64)>) -> Piece {
        let n = p.len() as f64;
        let cx = p.iter().map(|q| q.0).sum::<f64>() / n;
        let cy = p.iter().map(|q| q.1).sum::<f64>() / n;
        let r = p
            .iter()
            .map(|q| (q.0 - cx).hypot(q.1 - cy))
            .fold(0.0, f64::max);
        Piece::Polygon(p, (cx, cy, r))
    }

    /// A bounding circle (for polygons) or the exact shape, for separation tests.
    fn bounds(&self) -> Piece {
        match *self {
            Piece::Polygon(_, (x, y, r)) => Piece::Circle(x, y, r),
            Piece::Circle(x, y, r) => Piece::Circle(x, y, r),
            Piece::Rect(a, b, c, d) => Piece::Rect(a, b, c, d),
        }
    }

    /// A lower bound of the distance from `(x, y)` to the piece.
    fn distance_to(&self, x: f64, y: f64) -> f64 {
        match self.bounds() {
            Piece::Circle(cx, cy, r) => ((x - cx).hypot(y - cy) - r).max(0.0),
            Piece::Rect(x0, y0, x1, y1) => {
                let dx = (x0 - x).max(0.0).max(x - x1);
                let dy = (y0 - y).max(0.0).max(y - y1);
                dx.hypot(dy)
            }
            Piece::Polygon(..) => 0.0,
        }
    }

    /// A lower bound of the distance between two pieces.
    fn separation(&self, other: &Piece) -> f64 {
        match (self.bounds(), other.bounds()) {
            (Piece::Circle(x, y, r), b) | (b, Piece::Circle(x, y, r)) => {
                (b.distance_to(x, y) - r).max(0.0)
            }
            (Piece::Rect(a0, b0, a1, b1), Piece::Rect(c0, d0, c1, d1)) => {
                let dx = (c0 - a1).max(a0 - c1).max(0.0);
                let dy = (d0 - b1).max(b0 - d1).max(0.0);
                dx.hypot(dy)
            }
            _ => 0.0,
        }
    }

    fn inside(&self, w: f64, h: f64) -> bool {
        match self {
            Piece::Circle(x, y, r) => *x - r >= 0.0 && *y - r >= 0.0 && x + r <= w && y + r <= h,
            Piece::Rect(x0, y0, x1, y1) => *x0 >= 0.0 && *y0 >= 0.0 && *x1 <= w && *y1 <= h,
            Piece::Polygon(p, _) => p
                .iter()
                .all(|&(x, y)| (0.0..=w).contains(&x) && (0.0..=h).contains(&y)),
        }
    }
}

/// The convex hull of `points`, counter-clockwise (Andrew's monotone chain).
fn convex_hull(mut points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Rounds to the world file's 4 decimals (0.1 mm), as the world is written.
fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// The checks of a family file's values: each error names the file and the line of its key.
struct Check<'a> {
    file: &'a str,
    text: &'a str,
}

impl Check<'_> {
    fn err(&self, span: Range<usize>, reason: String) -> Error {
        Error::World {
            file: self.file.to_string(),
            line: line_of(self.text, span),
            reason,
        }
    }

    /// The arena's width and height (m): finite, positive, and within the number format.
    fn arena(&self, arena: &Spanned<Arena>) -> Result<(f64, f64)> {
        let a = *arena.get_ref();
        if !(a.width.is_finite() && a.height.is_finite())
            || a.width <= 0.0
            || a.height <= 0.0
            || a.width > MAX_ARENA_M
            || a.height > MAX_ARENA_M
        {
            return Err(self.err(
                arena.span(),
                format!("arena: width and height must be positive and at most {MAX_ARENA_M} m"),
            ));
        }
        Ok((a.width, a.height))
    }

    /// The start or the target: a point, or a region to draw it from, in the arena.
    fn place(&self, s: &Spanned<PlaceSpec>, what: &str, (w, h): (f64, f64)) -> Result<Place> {
        let p = s.get_ref();
        let bad = |reason: &str| self.err(s.span(), format!("{what}: {reason}"));
        match (p.x, p.y, p.region) {
            (Some(x), Some(y), None) => {
                if !(x.is_finite()
                    && y.is_finite()
                    && (0.0..=w).contains(&x)
                    && (0.0..=h).contains(&y))
                {
                    return Err(bad("the point lies outside the arena"));
                }
                Ok(Place::Fixed(x, y))
            }
            (None, None, Some(r)) => {
                let ok = [r.x_min, r.y_min, r.x_max, r.y_max]
                    .iter()
                    .all(|v| v.is_finite())
                    && r.x_min <= r.x_max
                    && r.y_min <= r.y_max
                    && r.x_min >= 0.0
                    && r.y_min >= 0.0
                    && r.x_max <= w
                    && r.y_max <= h;
                if !ok {
                    return Err(bad(
                        "the region must lie in the arena, with x_min <= x_max and y_min <= y_max",
                    ));
                }
                Ok(Place::Region(r.x_min, r.y_min, r.x_max, r.y_max))
            }
            _ => Err(bad("give either x and y, or a region")),
        }
    }

    /// The start's heading range (degrees): one number, a range, or 0 when not given.
    fn heading(&self, start: &Spanned<PlaceSpec>) -> Result<(f64, f64)> {
        let heading = match start.get_ref().heading {
            None => (0.0, 0.0),
            Some(Heading::Fixed(a)) => (a, a),
            Some(Heading::Range([a, b])) => (a, b),
        };
        if !(heading.0.is_finite() && heading.1.is_finite() && heading.0 <= heading.1) {
            return Err(self.err(
                start.span(),
                "start: heading must be a number of degrees, or a range [lo, hi] with lo <= hi"
                    .into(),
            ));
        }
        Ok(heading)
    }

    /// An optional number within `lo` to `hi`, or its default.
    fn number(
        &self,
        v: &Option<Spanned<f64>>,
        key: &str,
        default: f64,
        lo: f64,
        hi: f64,
    ) -> Result<f64> {
        match v {
            None => Ok(default),
            Some(s) => {
                let x = *s.get_ref();
                if !(x.is_finite() && (lo..=hi).contains(&x)) {
                    return Err(self.err(s.span(), format!("`{key}`: {x} is outside {lo} to {hi}")));
                }
                Ok(x)
            }
        }
    }

    /// A range `[a, b]` within `lo` to `hi`.
    fn range(&self, span: Range<usize>, key: &str, r: [f64; 2], lo: f64, hi: f64) -> Result<()> {
        if r.iter().all(|v| v.is_finite()) && lo <= r[0] && r[0] <= r[1] && r[1] <= hi {
            Ok(())
        } else {
            Err(self.err(
                span,
                format!(
                    "`{key}`: [{}, {}] is not a range within {lo} to {hi}",
                    r[0], r[1]
                ),
            ))
        }
    }

    /// A number within `lo` to `hi`.
    fn scalar(&self, span: Range<usize>, key: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.err(span, format!("`{key}`: {v} is outside {lo} to {hi}")))
        }
    }

    /// A count range `[a, b]` within 0 to `hi`.
    fn counts(&self, span: Range<usize>, key: &str, c: [u32; 2], hi: u32) -> Result<()> {
        if c[0] <= c[1] && c[1] <= hi {
            Ok(())
        } else {
            Err(self.err(
                span,
                format!(
                    "`{key}`: [{}, {}] is not a range within 0 to {hi}",
                    c[0], c[1]
                ),
            ))
        }
    }

    /// Checks each obstacle generator's ranges; returns the most obstacles they may draw.
    fn generators(&self, spec: &FamilyFile, (w, h): (f64, f64), density: f64) -> Result<u32> {
        let most = w.min(h) / 2.0;
        let scaled = |c: [u32; 2]| (c[1] as f64 * density).round() as u32;
        let mut total = 0u32;
        if let Some(c) = &spec.circles {
            let (s, g) = (c.span(), *c.get_ref());
            self.counts(s.clone(), "circles.count", g.count, MAX_OBSTACLES as u32)?;
            self.range(s, "circles.radius", g.radius, 0.001, most)?;
            total += scaled(g.count);
        }
        if let Some(c) = &spec.rects {
            let (s, g) = (c.span(), *c.get_ref());
            self.counts(s.clone(), "rects.count", g.count, MAX_OBSTACLES as u32)?;
            self.range(s.clone(), "rects.width", g.width, 0.001, w)?;
            self.range(s, "rects.height", g.height, 0.001, h)?;
            total += scaled(g.count);
        }
        if let Some(c) = &spec.polygons {
            let (s, g) = (c.span(), *c.get_ref());
            self.counts(s.clone(), "polygons.count", g.count, MAX_OBSTACLES as u32)?;
            self.range(s.clone(), "polygons.radius", g.radius, 0.001, most)?;
            if !(3 <= g.vertices[0] && g.vertices[0] <= g.vertices[1] && g.vertices[1] <= 16) {
                return Err(self.err(
                    s,
                    format!(
                        "`polygons.vertices`: [{}, {}] is not a range within 3 to 16",
                        g.vertices[0], g.vertices[1]
                    ),
                ));
            }
            self.scalar(s.clone(), "polygons.irregularity", g.irregularity, 0.0, 1.0)?;
            self.scalar(s, "polygons.spikiness", g.spikiness, 0.0, 0.9)?;
            total += scaled(g.count);
        }
        if let Some(c) = &spec.rooms {
            let (s, g) = (c.span(), *c.get_ref());
            self.counts(s.clone(), "rooms.walls", g.walls, 8)?;
            self.scalar(s.clone(), "rooms.thickness", g.thickness, 0.01, most)?;
            self.range(s, "rooms.door", g.door, 0.01, w.min(h))?;
            total += 2 * g.walls[1];
        }
        if let Some(c) = &spec.movers {
            let (s, g) = (c.span(), *c.get_ref());
            self.counts(s.clone(), "movers.count", g.count, MAX_MOVERS as u32)?;
            self.range(s.clone(), "movers.speed", g.speed, 0.0001, MAX_SPEED_M_S)?;
            self.range(s, "movers.size", g.size, 0.01, most / 2.0)?;
            total += g.count[1];
        }
        Ok(total)
    }
}

/// The shipped families (`worlds/families/`), embedded in the binary and the wheel, by name.
pub const EMBEDDED_FAMILIES: &[(&str, &str)] = &[
    (
        "forest",
        include_str!("../../../../worlds/families/forest.toml"),
    ),
    (
        "dense-forest",
        include_str!("../../../../worlds/families/dense-forest.toml"),
    ),
    (
        "mixed",
        include_str!("../../../../worlds/families/mixed.toml"),
    ),
    (
        "rooms",
        include_str!("../../../../worlds/families/rooms.toml"),
    ),
    (
        "swarm",
        include_str!("../../../../worlds/families/swarm.toml"),
    ),
    (
        "traffic",
        include_str!("../../../../worlds/families/traffic.toml"),
    ),
];

impl Family {
    /// One of the shipped families by name ([`EMBEDDED_FAMILIES`]), as its file
    /// `worlds/families/NAME.toml` gives it.
    pub fn shipped(name: &str) -> Option<Family> {
        EMBEDDED_FAMILIES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| {
                Family::parse(text, &format!("worlds/families/{n}.toml"))
                    .expect("shipped families are valid")
            })
    }

    /// Reads and validates a family file.
    pub fn load(path: &Path) -> Result<Family> {
        Family::load_until(path, &std::sync::atomic::AtomicBool::new(false))
    }

    /// [`Family::load`], giving up once `stop` is set while a stream keeps it waiting.
    pub fn load_until(path: &Path, stop: &std::sync::atomic::AtomicBool) -> Result<Family> {
        let text = super::read_input_until(path, stop)?;
        Family::parse(&text, &path.display().to_string())
    }

    /// Validates a family given as text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Family> {
        let spec: FamilyFile = toml::from_str(text).map_err(|e| Error::World {
            file: file.to_string(),
            line: e.span().map(|s| line_of(text, s)).unwrap_or(1),
            reason: crate::model::toml_reason(&e),
        })?;
        let check = Check { file, text };
        if let Some(reason) = crate::model::name_problem("family", &spec.family) {
            return Err(Error::World {
                file: file.to_string(),
                line: crate::model::line_of_key(text, "family"),
                reason,
            });
        }
        let (w, h) = check.arena(&spec.arena)?;
        let start = check.place(&spec.start, "start", (w, h))?;
        let target = check.place(&spec.target, "target", (w, h))?;
        if spec.target.get_ref().heading.is_some() {
            return Err(check.err(spec.target.span(), "target: a target has no heading".into()));
        }
        let heading = check.heading(&spec.start)?;
        let gap = check.number(&spec.gap, "gap", 0.1, 0.0, 10.0)?;
        let robot_radius = check.number(&spec.robot_radius, "robot_radius", 0.15, 0.01, 1.0)?;
        let clearance = check.number(&spec.clearance, "clearance", 0.5, 0.0, 10.0)?;
        let density = check.number(&spec.density, "density", 1.0, 0.0, 10.0)?;
        if clearance < robot_radius {
            let span = spec.clearance.as_ref().map_or(0..0, |s| s.span());
            return Err(check.err(
                span,
                format!("`clearance`: {clearance} is less than robot_radius ({robot_radius}): the start would not clear the robot"),
            ));
        }
        let robots = match &spec.robots {
            Some(r) if !(1..=MAX_ROBOTS as u32).contains(r.get_ref()) => {
                return Err(check.err(
                    r.span(),
                    format!("`robots`: {} is outside 1 to {MAX_ROBOTS}", r.get_ref()),
                ))
            }
            Some(r) => *r.get_ref(),
            None => 1,
        };
        let total = check.generators(&spec, (w, h), density)?;
        if total as usize > MAX_OBSTACLES {
            return Err(check.err(
                0..0,
                format!("the family may draw {total} obstacles (at its density {density}), more than the limit of {MAX_OBSTACLES}"),
            ));
        }
        Ok(Family {
            name: spec.family,
            source: file.to_string(),
            arena: (w, h),
            start,
            heading,
            target,
            gap,
            clearance,
            robot_radius,
            density,
            circles: spec.circles.map(|c| c.into_inner()),
            rects: spec.rects.map(|c| c.into_inner()),
            polygons: spec.polygons.map(|c| c.into_inner()),
            rooms: spec.rooms.map(|c| c.into_inner()),
            movers: spec.movers.map(|c| c.into_inner()),
            robots,
            robots_given: spec.robots.is_some(),
            text: text.to_string(),
        })
    }

    /// The knobs a sweep may turn, as `family.KEY` axes.
    pub const KNOBS: [&'static str; 6] = [
        "density",
        "gap",
        "clearance",
        "size",
        "movers",
        "mover_speed",
    ];

    /// Turns a knob: `density` (scales every count range), `gap`, `clearance` (m), `size`
    /// (scales every obstacle's size range, the movers' included), `movers` (how many movers
    /// each world draws) or `mover_speed` (every mover's speed, m/s). The error names the key.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let bad = |reason: String| Error::Param {
            key: format!("family.{key}"),
            reason,
        };
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{value}` is not a number")))?;
        let within = |lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(bad(format!("{value} is outside {lo} to {hi}")))
            }
        };
        match key {
            "density" => self.density = within(0.0, 10.0)?,
            "gap" => self.gap = within(0.0, 10.0)?,
            "clearance" => {
                self.clearance = within(self.robot_radius, 10.0)?;
            }
            "size" => {
                let k = within(0.1, 5.0)?;
                if let Some(g) = &mut self.circles {
                    g.radius = g.radius.map(|r| r * k);
                }
                if let Some(g) = &mut self.rects {
                    g.width = g.width.map(|r| r * k);
                    g.height = g.height.map(|r| r * k);
                }
                if let Some(g) = &mut self.polygons {
                    g.radius = g.radius.map(|r| r * k);
                }
                if let Some(g) = &mut self.movers {
                    g.size = g.size.map(|r| r * k);
                }
            }
            "movers" | "mover_speed" => {
                let Some(g) = &mut self.movers else {
                    return Err(bad(format!(
                        "the family `{}` draws no movers (it has no `movers` table)",
                        self.name
                    )));
                };
                if key == "movers" {
                    let n = within(0.0, MAX_MOVERS as f64)?;
                    if n.fract() != 0.0 {
                        return Err(bad(format!("{value} is not a whole number")));
                    }
                    g.count = [n as u32; 2];
                } else {
                    g.speed = [within(0.0001, MAX_SPEED_M_S)?; 2];
                }
            }
            _ => {
                return Err(bad(format!(
                    "unknown knob (a family's knobs: {})",
                    Family::KNOBS.join(", ")
                )))
            }
        }
        let most: u32 = [
            self.circles.map(|g| g.count[1]),
            self.rects.map(|g| g.count[1]),
            self.polygons.map(|g| g.count[1]),
        ]
        .iter()
        .flatten()
        .map(|&c| (c as f64 * self.density).round() as u32)
        .sum::<u32>()
            + self.rooms.map_or(0, |g| 2 * g.walls[1])
            + self.movers.map_or(0, |g| g.count[1]);
        if most as usize > MAX_OBSTACLES {
            return Err(bad(format!(
                "the family may then draw {most} obstacles, more than the limit of {MAX_OBSTACLES}"
            )));
        }
        Ok(())
    }

    /// A count drawn from `[lo, hi]` scaled by the density.
    fn count(&self, d: &mut Draws, c: [u32; 2]) -> u32 {
        let lo = (c[0] as f64 * self.density).round() as u32;
        let hi = (c[1] as f64 * self.density).round() as u32;
        d.whole(lo, hi.max(lo))
    }

    fn point(d: &mut Draws, p: Place) -> (f64, f64) {
        match p {
            Place::Fixed(x, y) => (x, y),
            Place::Region(x0, y0, x1, y1) => (round4(d.range(x0, x1)), round4(d.range(y0, y1))),
        }
    }

    /// Whether a piece may join `placed`: inside the arena, `gap` from every other piece, and
    /// `clearance` from the start and the target.
    fn fits(&self, piece: &Piece, placed: &[Piece], start: (f64, f64), target: (f64, f64)) -> bool {
        let (w, h) = self.arena;
        piece.inside(w, h)
            && piece.distance_to(start.0, start.1) >= self.clearance
            && piece.distance_to(target.0, target.1) >= self.clearance
            && placed.iter().all(|p| p.separation(piece) >= self.gap)
    }

    /// Places one obstacle, drawing its shape and place up to [`PLACEMENT_TRIES`] times.
    fn place(
        &self,
        d: &mut Draws,
        placed: &mut Vec<Piece>,
        ends: ((f64, f64), (f64, f64)),
        shape: &dyn Fn(&mut Draws) -> Piece,
    ) {
        for _ in 0..PLACEMENT_TRIES {
            let piece = shape(d);
            if self.fits(&piece, placed, ends.0, ends.1) {
                placed.push(piece);
                return;
            }
        }
    }

    /// The walls with doorways: each wall across the arena, vertical or horizontal, as two
    /// rectangles either side of its door.
    fn walls(
        &self,
        d: &mut Draws,
        g: RoomGen,
        placed: &mut Vec<Piece>,
        ends: ((f64, f64), (f64, f64)),
    ) {
        let (w, h) = self.arena;
        let walls = d.whole(g.walls[0], g.walls[1]);
        for _ in 0..walls {
            for _ in 0..PLACEMENT_TRIES {
                let vertical = d.unit() < 0.5;
                let (along, across) = if vertical { (h, w) } else { (w, h) };
                let at = round4(d.range(0.15 * across, 0.85 * across));
                let door = d.range(g.door[0], g.door[1]);
                let centre = d.range(door / 2.0 + g.thickness, along - door / 2.0 - g.thickness);
                let (a0, a1) = (round4(centre - door / 2.0), round4(centre + door / 2.0));
                let (t0, t1) = (
                    round4(at - g.thickness / 2.0),
                    round4(at + g.thickness / 2.0),
                );
                let pieces = if vertical {
                    [Piece::Rect(t0, 0.0, t1, a0), Piece::Rect(t0, a1, t1, h)]
                } else {
                    [Piece::Rect(0.0, t0, a0, t1), Piece::Rect(a1, t0, w, t1)]
                };
                if pieces.iter().all(|p| self.fits(p, placed, ends.0, ends.1)) {
                    placed.extend(pieces);
                    break;
                }
            }
        }
    }

    /// The world file of attempt `attempt` of world `index`, accepted or not.
    pub fn draw_world(&self, index: u32, attempt: u32) -> String {
        self.world_text(index, &self.draw(index, attempt))
    }

    /// Attempt `attempt` of world `index`: its ends and its obstacles.
    fn draw(&self, index: u32, attempt: u32) -> Drawn {
        let mut d = Draws {
            world: index,
            stream: FAMILY_STREAM + attempt,
            counter: 0,
        };
        let start = Family::point(&mut d, self.start);
        let heading = round4(d.range(self.heading.0, self.heading.1));
        let target = Family::point(&mut d, self.target);
        let ends = (start, target);
        let mut placed: Vec<Piece> = Vec::new();
        if let Some(g) = self.rooms {
            self.walls(&mut d, g, &mut placed, ends);
        }
        let (w, h) = self.arena;
        if let Some(g) = self.circles {
            for _ in 0..self.count(&mut d, g.count) {
                self.place(&mut d, &mut placed, ends, &|d| {
                    let r = round4(d.range(g.radius[0], g.radius[1]));
                    Piece::Circle(round4(d.range(r, w - r)), round4(d.range(r, h - r)), r)
                });
            }
        }
        if let Some(g) = self.rects {
            for _ in 0..self.count(&mut d, g.count) {
                self.place(&mut d, &mut placed, ends, &|d| {
                    let rw = d.range(g.width[0], g.width[1]);
                    let rh = d.range(g.height[0], g.height[1]);
                    let x0 = round4(d.range(0.0, (w - rw).max(0.0)));
                    let y0 = round4(d.range(0.0, (h - rh).max(0.0)));
                    Piece::Rect(x0, y0, round4(x0 + rw), round4(y0 + rh))
                });
            }
        }
        if let Some(g) = self.polygons {
            for _ in 0..self.count(&mut d, g.count) {
                self.place(&mut d, &mut placed, ends, &|d| random_polygon(d, g, (w, h)));
            }
        }
        // The movers come last, so that a family's standing obstacles do not depend on them.
        let mut movers = Vec::new();
        if let Some(g) = self.movers {
            for _ in 0..d.whole(g.count[0], g.count[1]) {
                if let Some(m) = (0..PLACEMENT_TRIES).find_map(|_| self.mover(&mut d, g, ends)) {
                    movers.push(m);
                }
            }
        }
        Drawn {
            start,
            heading,
            target,
            placed,
            movers,
        }
    }

    /// Draws one mover: its shape, its size, its speed and phase, and its path across the
    /// straight line from the start to the target, at a point drawn from its middle 40%. A
    /// patrol goes back and forth on a straight line at up to 30 degrees from square to it;
    /// a loop goes round a rectangle about that point. `None` when the draw does not fit: a
    /// path outside the arena, or one that comes within `clearance` of the start or the target.
    fn mover(
        &self,
        d: &mut Draws,
        g: MoverGen,
        (start, target): ((f64, f64), (f64, f64)),
    ) -> Option<(Piece, Motion)> {
        let (w, h) = self.arena;
        let size = round4(d.range(g.size[0], g.size[1]));
        let boxed = match g.shape {
            MoverShape::Circle => false,
            MoverShape::Box => true,
            MoverShape::Mixed => d.unit() < 0.5,
        };
        let looped = match g.path {
            MoverPath::Patrol => false,
            MoverPath::Loop => true,
            MoverPath::Mixed => d.unit() < 0.5,
        };
        let speed = round4(d.range(g.speed[0], g.speed[1]));
        let phase = round4(d.unit()).min(0.9999);
        let u = d.range(0.3, 0.7);
        let (dx, dy) = (target.0 - start.0, target.1 - start.1);
        let c = (start.0 + u * dx, start.1 + u * dy);
        let fits =
            |p: (f64, f64)| (size..=w - size).contains(&p.0) && (size..=h - size).contains(&p.1);
        let path: Vec<(f64, f64)> = if looped {
            let (a, b) = (d.range(0.5, 1.5), d.range(0.5, 1.5));
            [(-a, -b), (a, -b), (a, b), (-a, b)]
                .iter()
                .map(|&(ox, oy)| (round4(c.0 + ox), round4(c.1 + oy)))
                .collect()
        } else {
            self.patrol(d, c, (dx, dy), size)
        };
        if !path.iter().all(|&p| fits(p)) {
            return None;
        }
        let (piece, shape) = mover_piece(boxed, path[0], size);
        let motion = Motion {
            path,
            speed,
            kind: if looped {
                MotionKind::Loop
            } else {
                MotionKind::Bounce
            },
            phase,
            line: 0,
        };
        let clear = |p: (f64, f64)| shape.passes_within(&motion, p) >= self.clearance;
        (motion.compile(&bytemuck::Zeroable::zeroed()).is_ok() && clear(start) && clear(target))
            .then_some((piece, motion))
    }

    /// A patrol's two ends about `c`: on a line at up to 30 degrees from square to the
    /// direction `(dx, dy)`, as far as a drawn reach either way within the arena less the
    /// mover's `size`.
    fn patrol(
        &self,
        d: &mut Draws,
        c: (f64, f64),
        (dx, dy): (f64, f64),
        size: f64,
    ) -> Vec<(f64, f64)> {
        let (w, h) = self.arena;
        let len = dx.hypot(dy).max(1e-9);
        let turn = d.range(-0.5, 0.5);
        let (nx, ny) = (-dy / len, dx / len);
        let (nx, ny) = (
            nx * turn.cos() - ny * turn.sin(),
            nx * turn.sin() + ny * turn.cos(),
        );
        let reach = d.range(1.5, 3.0);
        let (mut lo, mut hi) = (-reach, reach);
        for (cv, nv, most) in [(c.0, nx, w), (c.1, ny, h)] {
            if nv.abs() > 1e-9 {
                let (a, b) = ((size - cv) / nv, (most - size - cv) / nv);
                lo = lo.max(a.min(b));
                hi = hi.min(a.max(b));
            }
        }
        [lo, hi]
            .iter()
            .map(|&l| (round4(c.0 + l * nx), round4(c.1 + l * ny)))
            .collect()
    }

    /// A drawn world's contents as its file would give them (the file being `text`, which
    /// [`Family::world_text`] wrote), so that it is built without parsing that text again.
    fn world_file(&self, index: u32, drawn: &Drawn, text: &str) -> WorldFile {
        // The file prints -0 as 0.
        let z = |v: f64| v + 0.0;
        // Errors name the line of the start, the arena and the target (the first lines, found at
        // once); an obstacle, which the family placed, is named by its list's line.
        let at = |key: &str| {
            text.find(&format!("\n{key} ="))
                .map_or(0..0, |i| i + 1..i + 1 + key.len())
        };
        let list = |key: &str, any: bool| if any { at(key) } else { 0..0 };
        let has = |f: fn(&Piece) -> bool| {
            drawn
                .placed
                .iter()
                .chain(drawn.movers.iter().map(|m| &m.0))
                .any(f)
        };
        let circles = list("circles", has(|p| matches!(p, Piece::Circle(..))));
        let rects = list("rects", has(|p| matches!(p, Piece::Rect(..))));
        let polygons = list("polygons", has(|p| matches!(p, Piece::Polygon(..))));
        let (w, h) = self.arena;
        WorldFile {
            name: Some(format!("{}-{index}", self.name)),
            arena: Spanned::new(
                at("arena"),
                ArenaSpec {
                    width: w,
                    height: h,
                },
            ),
            start: Spanned::new(
                at("start"),
                StartSpec {
                    x: z(drawn.start.0),
                    y: z(drawn.start.1),
                    heading: z(drawn.heading),
                },
            ),
            target: Spanned::new(
                at("target"),
                PointSpec {
                    x: z(drawn.target.0),
                    y: z(drawn.target.1),
                },
            ),
            circles: circle_specs(drawn, circles),
            rects: rect_specs(drawn, rects),
            polygons: polygon_specs(drawn, polygons),
            robots: Vec::new(),
        }
    }

    fn world_text(&self, index: u32, drawn: &Drawn) -> String {
        let Drawn {
            start,
            heading,
            target,
            ..
        } = drawn;
        let (w, h) = self.arena;
        let mut t = String::new();
        // The family's name and file are the user's: escaped, in the comment as in the string.
        let _ = writeln!(
            t,
            "# World {index} of the family `{}` ({}), as amnav draws it.",
            self.name.escape_debug(),
            self.source.escape_debug()
        );
        let name = toml::Value::String(format!("{}-{index}", self.name));
        let _ = writeln!(t, "name = {name}");
        let _ = writeln!(t, "arena = {{ width = {w}, height = {h} }}");
        let _ = writeln!(
            t,
            "start = {{ x = {}, y = {}, heading = {} }}",
            start.0,
            start.1,
            super::number(*heading)
        );
        let _ = writeln!(t, "target = {{ x = {}, y = {} }}", target.0, target.1);
        for (key, items) in obstacle_lines(drawn) {
            if !items.is_empty() {
                let _ = writeln!(t, "{key} = [");
                for i in items {
                    let _ = writeln!(t, "  {i},");
                }
                let _ = writeln!(t, "]");
            }
        }
        t
    }

    /// World `index` of the family: the first attempt that has a path, with the count of the
    /// attempts dropped before it.
    pub fn world(&self, index: u32) -> Result<Generated> {
        let mut robots_failed = false;
        for attempt in 0..MAX_ATTEMPTS {
            let drawn = self.draw(index, attempt);
            let text = self.world_text(index, &drawn);
            let spec = self.world_file(index, &drawn, &text);
            let file = format!("{}#{index}", self.source);
            let mut world =
                World::build(spec, &text, &file, &self.name).map_err(|e| Error::World {
                    file: self.source.clone(),
                    line: 1,
                    reason: format!("world {index} could not be built: {e}"),
                })?;
            world.source = file;
            world.index = index;
            if world.check_start(self.robot_radius).is_err() {
                continue;
            }
            let Some(l) = world.shortest_path(self.robot_radius, SOLVABLE_TARGET_RADIUS) else {
                continue;
            };
            if self.robots > 1 && !self.add_robots(&mut world, &drawn, attempt) {
                robots_failed = true;
                continue;
            }
            return Ok(Generated {
                world,
                redraws: attempt,
                shortest_path: l,
            });
        }
        if robots_failed {
            return Err(Error::World {
                file: self.source.clone(),
                line: 1,
                reason: format!(
                    "family `{}`: world {index} has no room for {} robots, each with a path and {} m from the others, in {MAX_ATTEMPTS} attempts (ask for fewer robots, or give the start and the target regions)",
                    self.name,
                    self.robots,
                    super::number(self.clearance + self.robot_radius)
                ),
            });
        }
        Err(Error::World {
            file: self.source.clone(),
            line: 1,
            reason: format!(
                "family `{}`: world {index} has no collision-free path for a robot of radius {} m from the start to the target in {MAX_ATTEMPTS} attempts (lower the density or the obstacle sizes, or widen the doors)",
                self.name, self.robot_radius
            ),
        })
    }

    /// The family with `robots` robots in each world, unless its file sets `robots`.
    pub fn with_robots(mut self, robots: u32) -> Result<Family> {
        crate::model::robots::check_robots(robots)?;
        if !self.robots_given {
            self.robots = robots;
        }
        Ok(self)
    }

    /// Draws robots 1.. of a world whose robot 0 has a path, on counters of their own (so that
    /// robot 0's world is the one a family of one robot draws, unless the robots find no room
    /// and the attempt is dropped). Robot `r`'s start and target are drawn as
    /// robot 0's, from the family's regions (a fixed end is set aside in lanes, as `--robots`
    /// does, `clearance` plus the radius apart); each must clear the walls and the obstacles, start and end at least `clearance`
    /// plus the radius from every other robot's, and have a path. Up to [`PLACEMENT_TRIES`]
    /// draws a robot; `false` when one finds no place, and the attempt is dropped. The world's
    /// text gains a `[[robots]]` table a robot.
    fn add_robots(&self, world: &mut World, drawn: &Drawn, attempt: u32) -> bool {
        let mut d = Draws {
            world: world.index,
            stream: FAMILY_STREAM + attempt,
            counter: ROBOT_COUNTER,
        };
        let apart = self.clearance + self.robot_radius;
        // Less the rounding of the ends to 10^-4 m.
        let far = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) >= apart - 1e-3;
        let (start, target) = (drawn.start, drawn.target);
        let (dx, dy) = (target.0 - start.0, target.1 - start.1);
        let len = dx.hypot(dy).max(1e-9);
        let side = (-dy / len, dx / len);
        let aside = |p: Place, at: (f64, f64), r: usize, d: &mut Draws| match p {
            Place::Fixed(..) => {
                let k = crate::model::robots::lane(r) * apart;
                (round4(at.0 + k * side.0), round4(at.1 + k * side.1))
            }
            region => Family::point(d, region),
        };
        for r in 1..self.robots as usize {
            let placed = (0..PLACEMENT_TRIES).find_map(|_| {
                let s = aside(self.start, start, r, &mut d);
                let heading = round4(d.range(self.heading.0, self.heading.1));
                let t = aside(self.target, target, r, &mut d);
                let robot = crate::model::robots::Robot {
                    start: (s.0, s.1, heading),
                    target: t,
                    line: 0,
                };
                let clear = (0..world.robot_count()).all(|q| {
                    let (qs, qt) = world.robot_ends(q);
                    far((qs.0, qs.1), s) && far(qt, t)
                });
                let mut with = world.clone();
                with.robots.push(robot.clone());
                let fits = clear
                    && with.check_robot_places().is_ok()
                    && with.check_robot_starts(self.robot_radius).is_ok()
                    && with
                        .as_robot(r)
                        .shortest_path(self.robot_radius, SOLVABLE_TARGET_RADIUS)
                        .is_some();
                fits.then_some(robot)
            });
            let Some(mut robot) = placed else {
                return false;
            };
            let text = &mut world.text;
            robot.line = text.lines().count() + 2;
            let (s, t) = (robot.start, robot.target);
            let _ = write!(
                text,
                "\n[[robots]]\nstart = {{ x = {}, y = {}, heading = {} }}\ntarget = {{ x = {}, y = {} }}\n",
                s.0,
                s.1,
                super::number(s.2),
                t.0,
                t.1
            );
            world.robots.push(robot);
        }
        true
    }

    /// Worlds `range` of the family, drawn in parallel (each a pure function of its index),
    /// calling `done` as each is drawn.
    pub fn worlds(&self, range: Range<u32>, done: &(dyn Fn() + Sync)) -> Result<Vec<Generated>> {
        self.worlds_until(range, done, &std::sync::atomic::AtomicBool::new(false))
    }

    /// [`Family::worlds`], stopping with [`Error::Interrupted`] once `stop` is set (Python's
    /// Ctrl-C). More than `MAX_WORLDS` (1,000,000) are refused before any is drawn.
    pub fn worlds_until(
        &self,
        range: Range<u32>,
        done: &(dyn Fn() + Sync),
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<Vec<Generated>> {
        use rayon::prelude::*;
        if range.len() as u64 > MAX_WORLDS {
            return Err(Error::Option {
                name: "worlds".into(),
                reason: format!(
                    "{}..{} names {} worlds, more than {MAX_WORLDS}",
                    range.start,
                    range.end,
                    range.len()
                ),
            });
        }
        range
            .into_par_iter()
            .map(|w| {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(Error::Interrupted);
                }
                let g = self.world(w);
                done();
                g
            })
            .collect()
    }
}

/// A random convex polygon about a random centre: `n` points at angles spaced `2 pi / n`
/// apart, each step scaled by up to `irregularity`, at radii scaled by up to `spikiness`, then
/// their convex hull (ir-sim's `random_generate_polygon`, made convex).
fn random_polygon(d: &mut Draws, g: PolygonGen, (w, h): (f64, f64)) -> Piece {
    let n = d.whole(g.vertices[0], g.vertices[1]) as usize;
    let radius = d.range(g.radius[0], g.radius[1]);
    let (cx, cy) = (d.range(radius, w - radius), d.range(radius, h - radius));
    let steps: Vec<f64> = (0..n)
        .map(|_| 1.0 + g.irregularity * (2.0 * d.unit() - 1.0))
        .collect();
    let total: f64 = steps.iter().sum();
    let mut angle = d.range(0.0, std::f64::consts::TAU);
    let mut points = Vec::with_capacity(n);
    for s in steps {
        let r = radius * (1.0 + g.spikiness * (2.0 * d.unit() - 1.0));
        points.push((round4(cx + r * angle.cos()), round4(cy + r * angle.sin())));
        angle += std::f64::consts::TAU * s / total;
    }
    let hull = convex_hull(points);
    if hull.len() < 3 {
        // A degenerate draw: a point far outside the arena, which `fits` refuses.
        return Piece::Circle(-1.0, -1.0, 0.0);
    }
    Piece::polygon(hull)
}

/// Parses `A..B` (worlds A to B-1), refusing an empty or too large range.
pub fn parse_worlds(text: &str) -> Result<Range<u32>> {
    let bad = |reason: String| Error::Option {
        name: "worlds".into(),
        reason,
    };
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| bad(format!("`{text}` is not A..B")))?;
    let a: u64 = a
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{a}` is not a whole number")))?;
    let b: u64 = b
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{b}` is not a whole number")))?;
    if a >= b {
        return Err(bad(format!("{a}..{b} is empty")));
    }
    if b > u32::MAX as u64 {
        return Err(bad(format!(
            "{b} is beyond the last world index, {}",
            u32::MAX
        )));
    }
    if b - a > MAX_WORLDS {
        return Err(bad(format!(
            "{a}..{b} names {} worlds, more than {MAX_WORLDS}",
            b - a
        )));
    }
    Ok(a as u32..b as u32)
}

/// A mover's piece and shape at `(x, y)`, the start of its path: a square of half-side
/// `size` when `boxed`, otherwise a circle of radius `size`.
fn mover_piece(boxed: bool, (x, y): (f64, f64), size: f64) -> (Piece, Shape) {
    if boxed {
        let (a, b, c, d) = (
            round4(x - size),
            round4(y - size),
            round4(x + size),
            round4(y + size),
        );
        (
            Piece::Rect(a, b, c, d),
            Shape::Rect {
                x_min: a,
                y_min: b,
                x_max: c,
                y_max: d,
            },
        )
    } else {
        (Piece::Circle(x, y, size), Shape::Circle { x, y, r: size })
    }
}

/// A drawn world's obstacle lists as its file writes them: each list's key and its inline
/// tables, a line each.
fn obstacle_lines(drawn: &Drawn) -> [(&'static str, Vec<String>); 3] {
    let moving = |m: Option<&Motion>| m.map_or(String::new(), Motion::keys);
    let circles = drawn
        .pieces()
        .filter_map(|(p, m)| match p {
            Piece::Circle(x, y, r) => Some(format!("{{ x = {x}, y = {y}, r = {r}{} }}", moving(m))),
            _ => None,
        })
        .collect();
    let rects = drawn
        .pieces()
        .filter_map(|(p, m)| match p {
            Piece::Rect(a, b, c, d) => Some(format!(
                "{{ x_min = {a}, y_min = {b}, x_max = {c}, y_max = {d}{} }}",
                moving(m)
            )),
            _ => None,
        })
        .collect();
    let polygons = drawn
        .placed
        .iter()
        .filter_map(|p| match p {
            Piece::Polygon(v, _) => Some(format!(
                "{{ points = [{}] }}",
                v.iter()
                    .map(|(x, y)| format!("[{x}, {y}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            _ => None,
        })
        .collect();
    [
        ("circles", circles),
        ("rects", rects),
        ("polygons", polygons),
    ]
}

/// A value as a world file prints it: -0 as 0.
fn printed(v: f64) -> f64 {
    v + 0.0
}

/// A drawn world's circles (placed and moving) as its file gives them, each at line span
/// `at` (the list's).
fn circle_specs(drawn: &Drawn, at: std::ops::Range<usize>) -> Vec<Spanned<CircleSpec>> {
    let z = printed;
    drawn
        .pieces()
        .filter_map(|(p, m)| match *p {
            Piece::Circle(x, y, r) => Some(Spanned::new(
                at.clone(),
                CircleSpec {
                    x: z(x),
                    y: z(y),
                    r: z(r),
                    ..CircleSpec::moving(m)
                },
            )),
            _ => None,
        })
        .collect()
}

/// A drawn world's rectangles (placed and moving), as [`circle_specs`].
fn rect_specs(drawn: &Drawn, at: std::ops::Range<usize>) -> Vec<Spanned<RectSpec>> {
    let z = printed;
    drawn
        .pieces()
        .filter_map(|(p, m)| match *p {
            Piece::Rect(a, b, c, d) => Some(Spanned::new(
                at.clone(),
                RectSpec {
                    x_min: z(a),
                    y_min: z(b),
                    x_max: z(c),
                    y_max: z(d),
                    ..RectSpec::moving(m)
                },
            )),
            _ => None,
        })
        .collect()
}

/// A drawn world's polygons (placed only: a polygon does not move), as [`circle_specs`].
fn polygon_specs(drawn: &Drawn, at: std::ops::Range<usize>) -> Vec<Spanned<PolygonSpec>> {
    let z = printed;
    drawn
        .placed
        .iter()
        .filter_map(|p| match p {
            Piece::Polygon(v, _) => Some(Spanned::new(
                at.clone(),
                PolygonSpec {
                    points: v.iter().map(|&(x, y)| vec![z(x), z(y)]).collect(),
                    ..PolygonSpec::moving(None)
                },
            )),
            _ => None,
        })
        .collect()
}
