//! World files (TOML): the arena, the start, the target and the convex obstacles, validated as
//! SPEC section 1 says and compiled to the fixed-point arrays both paths read.
//!
//! ```toml
//! name = "sparse6"
//! arena = { width = 10.0, height = 10.0 }
//! start = { x = 1.0, y = 1.0, heading = 0.0 }   # heading in degrees
//! target = { x = 9.0, y = 9.0 }
//! circles = [ { x = 4.804, y = 2.346, r = 0.446 } ]
//! rects = [ { x_min = 3.0, y_min = 3.0, x_max = 4.0, y_max = 5.0 } ]
//! polygons = [ { points = [[6.0, 6.0], [7.0, 6.0], [6.5, 7.0]] } ]
//! ```

use crate::error::{Error, Result};
use crate::model::motion::{Motion, MotionKind, MotionSpec};
use amnav_kernel::fixed::{degrees_to_turn, metres_to_len, MAX_ARENA_M, Q30};
use amnav_kernel::layout::{
    Edge, FixedParams, Mover, Obstacle, Waypoint, WorldHeader, MAX_OBSTACLES, MAX_POLYGON_VERTICES,
    OBSTACLE_CIRCLE, OBSTACLE_POLYGON,
};
use serde::Deserialize;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct WorldFile {
    pub(crate) name: Option<String>,
    pub(crate) arena: Spanned<ArenaSpec>,
    pub(crate) start: Spanned<StartSpec>,
    pub(crate) target: Spanned<PointSpec>,
    #[serde(default)]
    pub(crate) circles: Vec<Spanned<CircleSpec>>,
    #[serde(default)]
    pub(crate) rects: Vec<Spanned<RectSpec>>,
    #[serde(default)]
    pub(crate) polygons: Vec<Spanned<PolygonSpec>>,
    /// The robots after the first ([`crate::model::robots`]).
    #[serde(default)]
    pub(crate) robots: Vec<Spanned<crate::model::robots::RobotSpec>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ArenaSpec {
    pub(crate) width: f64,
    pub(crate) height: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StartSpec {
    pub(crate) x: f64,
    pub(crate) y: f64,
    #[serde(default)]
    pub(crate) heading: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PointSpec {
    pub(crate) x: f64,
    pub(crate) y: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct CircleSpec {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) r: f64,
    #[serde(default)]
    pub(crate) path: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    pub(crate) speed: Option<f64>,
    #[serde(default)]
    pub(crate) motion: Option<MotionKind>,
    #[serde(default)]
    pub(crate) phase: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RectSpec {
    pub(crate) x_min: f64,
    pub(crate) y_min: f64,
    pub(crate) x_max: f64,
    pub(crate) y_max: f64,
    #[serde(default)]
    pub(crate) path: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    pub(crate) speed: Option<f64>,
    #[serde(default)]
    pub(crate) motion: Option<MotionKind>,
    #[serde(default)]
    pub(crate) phase: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct PolygonSpec {
    /// Each point as the file gives it; [`point`] checks it is two numbers.
    pub(crate) points: Vec<Vec<f64>>,
    #[serde(default)]
    pub(crate) path: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    pub(crate) speed: Option<f64>,
    #[serde(default)]
    pub(crate) motion: Option<MotionKind>,
    #[serde(default)]
    pub(crate) phase: Option<f64>,
}

/// An obstacle table's motion keys as `m` (none when `None`), its other keys left to fill.
macro_rules! moving_spec {
    ($($ty:ident),*) => {
        $(
            impl $ty {
                pub(crate) fn moving(m: Option<&Motion>) -> $ty {
                    $ty {
                        path: m.map(Motion::path_spec),
                        speed: m.map(|m| m.speed),
                        motion: m.map(|m| m.kind),
                        phase: m.map(|m| m.phase),
                        ..Default::default()
                    }
                }
            }
        )*
    };
}
moving_spec!(CircleSpec, RectSpec, PolygonSpec);

/// The motion keys of an obstacle's table (the same four in every kind).
macro_rules! motion_of {
    ($spec:expr) => {
        MotionSpec {
            path: $spec.path.take(),
            speed: $spec.speed,
            motion: $spec.motion,
            phase: $spec.phase,
        }
    };
}

/// An obstacle as the file gave it, in metres (for pictures and reports).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A circle.
    Circle {
        /// Centre x (m).
        x: f64,
        /// Centre y (m).
        y: f64,
        /// Radius (m).
        r: f64,
    },
    /// An axis-aligned rectangle.
    Rect {
        /// Left side (m).
        x_min: f64,
        /// Bottom side (m).
        y_min: f64,
        /// Right side (m).
        x_max: f64,
        /// Top side (m).
        y_max: f64,
    },
    /// A convex polygon.
    Polygon {
        /// Vertices (m), counter-clockwise.
        points: Vec<(f64, f64)>,
    },
}

/// A validated world, with its compiled fixed-point geometry.
#[derive(Clone, Debug)]
pub struct World {
    /// Its name.
    pub name: String,
    /// Where it came from: a path, or `embedded:NAME`.
    pub source: String,
    /// The arena's width (m).
    pub width: f64,
    /// The arena's height (m).
    pub height: f64,
    /// The start (m, m, degrees).
    pub start: (f64, f64, f64),
    /// The target (m).
    pub target: (f64, f64),
    /// The obstacles as the file gives them.
    pub shapes: Vec<Shape>,
    /// The fixed-point header; `first_obstacle` is 0 until a batch places it.
    pub header: WorldHeader,
    /// The obstacles in fixed point.
    pub obstacles: Vec<Obstacle>,
    /// The polygon edges; `Obstacle::first_edge` indexes this list.
    pub edges: Vec<Edge>,
    /// Each obstacle's motion, in the order of `shapes`: `None` for one that stands still.
    pub motions: Vec<Option<Motion>>,
    /// The movers in fixed point, in obstacle order (`Obstacle::mover` less 1 indexes them).
    pub movers: Vec<Mover>,
    /// Their waypoints; `Mover::first_point` indexes this list.
    pub waypoints: Vec<Waypoint>,
    /// The file's text, so that a run folder can keep a copy.
    pub text: String,
    /// Its index in its family (0 for a world file: a family of one).
    pub index: u32,
    /// Its robots after the first, whose start and target are the world's
    /// ([`crate::model::robots`]); none for a robot alone.
    pub robots: Vec<crate::model::robots::Robot>,
    start_line: usize,
    /// The first shortest path found for it, kept: see [`World::shortest_path`].
    known_path: std::sync::OnceLock<KnownPath>,
}

/// A world's shortest path for one robot radius and target radius (m).
#[derive(Clone, Debug)]
struct KnownPath {
    radius: f64,
    target_radius: f64,
    length: Option<f64>,
}

/// The most points a polygon may give, repeated and collinear ones included (they are dropped
/// before [`MAX_POLYGON_VERTICES`] is checked).
const MAX_POLYGON_GIVEN: usize = 4 * MAX_POLYGON_VERTICES;

type PolygonSource = (Range<usize>, Vec<(f64, f64)>, Shape, MotionSpec);

/// The line of a span of `text`, from 1.
pub fn line_of(text: &str, span: Range<usize>) -> usize {
    text[..span.start.min(text.len())].matches('\n').count() + 1
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, reason: impl Into<String>) -> Error {
        Error::World {
            file: self.file.to_string(),
            line: line_of(self.text, span),
            reason: reason.into(),
        }
    }

    fn finite(&self, span: &Range<usize>, what: &str, values: &[f64]) -> Result<()> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(self.err(span.clone(), format!("{what}: a number is not finite")))
        }
    }
}

fn cross(o: (i64, i64), a: (i64, i64), b: (i64, i64)) -> i64 {
    (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
}

/// Drops repeated and collinear vertices, orients counter-clockwise and checks convexity.
fn convex_polygon(points: &[(i32, i32)]) -> std::result::Result<Vec<(i32, i32)>, String> {
    let mut v: Vec<(i64, i64)> = Vec::new();
    for &(x, y) in points {
        let p = (x as i64, y as i64);
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    loop {
        let n = v.len();
        if n < 3 {
            break;
        }
        let drop = (0..n).find(|&i| cross(v[(i + n - 1) % n], v[i], v[(i + 1) % n]) == 0);
        match drop {
            Some(i) => {
                v.remove(i);
            }
            None => break,
        }
    }
    if v.len() < 3 {
        return Err("a polygon needs at least 3 distinct vertices once collinear and repeated ones are dropped".into());
    }
    let n = v.len();
    if n > MAX_POLYGON_VERTICES {
        return Err(format!(
            "a polygon may have at most {MAX_POLYGON_VERTICES} vertices, this one has {n}"
        ));
    }
    let area2: i128 = (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.0 as i128 * b.1 as i128 - b.0 as i128 * a.1 as i128
        })
        .sum();
    if area2 < 0 {
        v.reverse();
    }
    let all_left = (0..n).all(|i| cross(v[(i + n - 1) % n], v[i], v[(i + 1) % n]) > 0);
    // With every turn to the left, the polygon is convex when it winds once: the edge
    // directions change the sign of x (and of y) at most twice around it.
    let sign_changes = |f: fn((i64, i64)) -> i64| {
        let signs: Vec<i64> = (0..n)
            .map(|i| f((v[(i + 1) % n].0 - v[i].0, v[(i + 1) % n].1 - v[i].1)).signum())
            .filter(|&s| s != 0)
            .collect();
        (0..signs.len())
            .filter(|&i| signs[i] != signs[(i + 1) % signs.len()])
            .count()
    };
    if !all_left || sign_changes(|e| e.0) > 2 || sign_changes(|e| e.1) > 2 {
        return Err("the polygon is not convex".into());
    }
    Ok(v.into_iter().map(|(x, y)| (x as i32, y as i32)).collect())
}

/// The edges of a counter-clockwise convex polygon, with outward Q30 normals.
fn polygon_edges(v: &[(i32, i32)]) -> Vec<Edge> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (ax, ay) = v[i];
            let (bx, by) = v[(i + 1) % n];
            let (ex, ey) = (bx - ax, by - ay);
            let len = ((ex as f64).powi(2) + (ey as f64).powi(2)).sqrt();
            Edge {
                nx: (ey as f64 / len * Q30 as f64).round() as i32,
                ny: (-ex as f64 / len * Q30 as f64).round() as i32,
                ax,
                ay,
                ex,
                ey,
                _pad0: 0,
                _pad1: 0,
            }
        })
        .collect()
}

/// A run's worlds in its folder's definition: the first one's name, how many, and one
/// fingerprint over all their geometries.
pub fn worlds_json(worlds: &[World]) -> serde_json::Value {
    let mut h = amnav_kernel::rng::Fnv1a::default();
    for w in worlds {
        h.write(&w.fingerprint().to_le_bytes());
    }
    serde_json::json!({
        "first": worlds.first().map(|w| w.name.clone()),
        "count": worlds.len(),
        "fingerprint": format!("{:08x}", h.finish()),
    })
}

/// Whether `(x, y)` lies in an arena `w` by `h` m, its edges included.
fn inside(w: f64, h: f64, x: f64, y: f64) -> bool {
    (0.0..=w).contains(&x) && (0.0..=h).contains(&y)
}

/// A world's obstacles as they are placed, in file order: circles first, then rects and
/// polygons; each with the span of its table in the file.
#[derive(Default)]
struct Placed {
    shapes: Vec<Shape>,
    obstacles: Vec<Obstacle>,
    edges: Vec<Edge>,
    spans: Vec<Range<usize>>,
    motions: Vec<MotionSpec>,
}

impl Placed {
    /// A circle of the file, checked: finite, of positive radius, wholly inside the arena.
    fn circle(&mut self, ctx: &Ctx, c: Spanned<CircleSpec>, (w, h): (f64, f64)) -> Result<()> {
        let span = c.span();
        let mut c = c.into_inner();
        self.motions.push(motion_of!(c));
        ctx.finite(&span, "circle", &[c.x, c.y, c.r])?;
        if c.r <= 0.0 {
            return Err(ctx.err(span, "a circle's radius must be positive"));
        }
        if c.x - c.r < 0.0 || c.x + c.r > w || c.y - c.r < 0.0 || c.y + c.r > h {
            return Err(ctx.err(span, "the circle is not wholly inside the arena"));
        }
        let (cx, cy, r) = (metres_to_len(c.x), metres_to_len(c.y), metres_to_len(c.r));
        self.obstacles.push(Obstacle {
            kind: OBSTACLE_CIRCLE,
            first_edge: 0,
            edge_count: 0,
            radius: r,
            cx,
            cy,
            mover: 0,
            _pad0: 0,
            min_x: cx - r,
            min_y: cy - r,
            max_x: cx + r,
            max_y: cy + r,
        });
        self.shapes.push(Shape::Circle {
            x: c.x,
            y: c.y,
            r: c.r,
        });
        self.spans.push(span);
        Ok(())
    }

    /// A rect's or a polygon's vertices, checked inside the arena and convex, as edges.
    fn polygon(&mut self, ctx: &Ctx, source: PolygonSource, (w, h): (f64, f64)) -> Result<()> {
        let (span, points, shape, motion) = source;
        self.motions.push(motion);
        if !points.iter().all(|&(x, y)| inside(w, h, x, y)) {
            return Err(ctx.err(span, "the obstacle is not wholly inside the arena"));
        }
        let fixed: Vec<(i32, i32)> = points
            .iter()
            .map(|&(x, y)| (metres_to_len(x), metres_to_len(y)))
            .collect();
        let v = convex_polygon(&fixed).map_err(|reason| ctx.err(span.clone(), reason))?;
        let first = self.edges.len() as u32;
        self.edges.extend(polygon_edges(&v));
        self.obstacles.push(Obstacle {
            kind: OBSTACLE_POLYGON,
            first_edge: first,
            edge_count: v.len() as u32,
            radius: 0,
            cx: 0,
            cy: 0,
            mover: 0,
            _pad0: 0,
            min_x: v.iter().map(|p| p.0).min().unwrap_or(0),
            min_y: v.iter().map(|p| p.1).min().unwrap_or(0),
            max_x: v.iter().map(|p| p.0).max().unwrap_or(0),
            max_y: v.iter().map(|p| p.1).max().unwrap_or(0),
        });
        self.shapes.push(shape);
        self.spans.push(span);
        Ok(())
    }
}

impl Placed {
    /// The obstacles' motions, checked and compiled: each one's [`Motion`] (or `None`), and
    /// the world's movers and waypoints; each moving obstacle's `mover` set.
    #[allow(clippy::type_complexity)]
    fn movers(
        &mut self,
        ctx: &Ctx,
        arena: (f64, f64),
    ) -> Result<(Vec<Option<Motion>>, Vec<Mover>, Vec<Waypoint>)> {
        let count = self.motions.iter().filter(|m| m.any()).count();
        if let Some(reason) = crate::model::motion::too_many(count) {
            let first = self.motions.iter().position(|m| m.any()).unwrap_or(0);
            return Err(ctx.err(self.spans[first].clone(), reason));
        }
        let (mut motions, mut movers, mut waypoints) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..self.obstacles.len() {
            if !self.motions[i].any() {
                motions.push(None);
                continue;
            }
            let span = self.spans[i].clone();
            let named = |reason: String| {
                ctx.err(
                    span.clone(),
                    format!("{}: {reason}", label(&self.shapes, i)),
                )
            };
            let motion = self.motions[i]
                .check(
                    arena,
                    self.shapes[i].bounds(),
                    line_of(ctx.text, span.clone()),
                )
                .map_err(named)?;
            let mut compiled = motion.compile(&self.obstacles[i]).map_err(named)?;
            compiled.mover.first_point = waypoints.len() as u32;
            waypoints.extend(compiled.waypoints);
            movers.push(compiled.mover);
            self.obstacles[i].mover = movers.len() as u32;
            motions.push(Some(motion));
        }
        Ok((motions, movers, waypoints))
    }
}

/// How errors and listings name obstacle `i` of `shapes`: its kind and its place in its
/// kind's list of the file, from 1 (`circle 2`).
pub fn label(shapes: &[Shape], i: usize) -> String {
    let kind = |s: &Shape| match s {
        Shape::Circle { .. } => "circle",
        Shape::Rect { .. } => "rect",
        Shape::Polygon { .. } => "polygon",
    };
    let k = kind(&shapes[i]);
    let n = shapes[..i].iter().filter(|s| kind(s) == k).count() + 1;
    format!("{k} {n}")
}

impl Shape {
    /// Its bounding box (m): x_min, y_min, x_max, y_max.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        match self {
            Shape::Circle { x, y, r } => (x - r, y - r, x + r, y + r),
            Shape::Rect {
                x_min,
                y_min,
                x_max,
                y_max,
            } => (*x_min, *y_min, *x_max, *y_max),
            Shape::Polygon { points } => points.iter().fold(
                (
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ),
                |(a, b, c, d), &(x, y)| (a.min(x), b.min(y), c.max(x), d.max(y)),
            ),
        }
    }

    /// Its vertices (m), for a rect or a polygon; none for a circle.
    pub fn vertices(&self) -> Vec<(f64, f64)> {
        match self {
            Shape::Circle { .. } => Vec::new(),
            Shape::Rect {
                x_min,
                y_min,
                x_max,
                y_max,
            } => vec![
                (*x_min, *y_min),
                (*x_max, *y_min),
                (*x_max, *y_max),
                (*x_min, *y_max),
            ],
            Shape::Polygon { points } => points.clone(),
        }
    }

    /// The least distance (m) between `p` and the shape as `motion` moves it: 0 when it
    /// passes over `p`.
    pub fn passes_within(&self, motion: &Motion, p: (f64, f64)) -> f64 {
        motion
            .offset_segments()
            .iter()
            .map(|&(a, b)| self.swept_distance(p, a, b))
            .fold(f64::MAX, f64::min)
    }

    /// The distance (m) from `p` to the shape moved by any offset of the segment `a`-`b`: 0
    /// when one of them holds `p`.
    fn swept_distance(&self, p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        use crate::model::motion::{inside_convex, point_segment, segment_segment};
        // The shape moved by o holds p where p - o meets the shape: p - o walks a segment.
        let (q0, q1) = ((p.0 - a.0, p.1 - a.1), (p.0 - b.0, p.1 - b.1));
        if let Shape::Circle { x, y, r } = self {
            return (point_segment((*x, *y), q0, q1) - r).max(0.0);
        }
        let v = self.vertices();
        if inside_convex(q0, &v) {
            return 0.0;
        }
        (0..v.len())
            .map(|k| segment_segment(q0, q1, v[k], v[(k + 1) % v.len()]))
            .fold(f64::MAX, f64::min)
    }
}

impl Ctx<'_> {
    /// The arena's width and height (m): finite, positive, and within the number format.
    fn arena(&self, arena: Spanned<ArenaSpec>) -> Result<(f64, f64)> {
        let arena_span = arena.span();
        let arena = arena.into_inner();
        self.finite(&arena_span, "arena", &[arena.width, arena.height])?;
        if arena.width <= 0.0 || arena.height <= 0.0 {
            return Err(self.err(arena_span, "the arena's width and height must be positive"));
        }
        if arena.width > MAX_ARENA_M || arena.height > MAX_ARENA_M {
            return Err(self.err(
                arena_span,
                format!("the arena is larger than the number format allows (at most {MAX_ARENA_M} m a side)"),
            ));
        }
        Ok((arena.width, arena.height))
    }

    /// Places a world file's obstacles in an arena of `(w, h)`: its circles, then its
    /// rectangles and polygons, each checked.
    fn place(
        &self,
        circles: Vec<Spanned<CircleSpec>>,
        rects: Vec<Spanned<RectSpec>>,
        polygons: Vec<Spanned<PolygonSpec>>,
        (w, h): (f64, f64),
    ) -> Result<Placed> {
        self.obstacle_count(&circles, &rects, &polygons)?;
        let mut placed = Placed::default();
        for c in circles {
            placed.circle(self, c, (w, h))?;
        }
        let mut sources: Vec<PolygonSource> = Vec::new();
        for r in rects {
            sources.push(self.rect(r)?);
        }
        for p in polygons {
            sources.push(self.polygon(p)?);
        }
        for source in sources {
            placed.polygon(self, source, (w, h))?;
        }
        Ok(placed)
    }

    /// Refuses more obstacles than a world holds, at the first obstacle's table.
    fn obstacle_count(
        &self,
        circles: &[Spanned<CircleSpec>],
        rects: &[Spanned<RectSpec>],
        polygons: &[Spanned<PolygonSpec>],
    ) -> Result<()> {
        let count = circles.len() + rects.len() + polygons.len();
        if count > MAX_OBSTACLES {
            let span = circles
                .first()
                .map(|c| c.span())
                .or_else(|| rects.first().map(|r| r.span()))
                .or_else(|| polygons.first().map(|p| p.span()))
                .unwrap_or(0..0);
            return Err(self.err(
                span,
                format!("the world has {count} obstacles, more than the limit of {MAX_OBSTACLES}"),
            ));
        }
        Ok(())
    }

    /// A rect of the file, checked finite and not empty, as its four vertices.
    fn rect(&self, r: Spanned<RectSpec>) -> Result<PolygonSource> {
        let span = r.span();
        let mut r = r.into_inner();
        self.finite(&span, "rect", &[r.x_min, r.y_min, r.x_max, r.y_max])?;
        if r.x_min >= r.x_max || r.y_min >= r.y_max {
            return Err(self.err(span, "a rect needs x_min < x_max and y_min < y_max"));
        }
        let points = vec![
            (r.x_min, r.y_min),
            (r.x_max, r.y_min),
            (r.x_max, r.y_max),
            (r.x_min, r.y_max),
        ];
        let shape = Shape::Rect {
            x_min: r.x_min,
            y_min: r.y_min,
            x_max: r.x_max,
            y_max: r.y_max,
        };
        Ok((span, points, shape, motion_of!(r)))
    }

    /// A polygon of the file, checked: at most so many vertices, each a finite `[x, y]`.
    fn polygon(&self, p: Spanned<PolygonSpec>) -> Result<PolygonSource> {
        let span = p.span();
        let mut p = p.into_inner();
        let motion = motion_of!(p);
        let given = p.points;
        if given.len() > MAX_POLYGON_GIVEN {
            return Err(self.err(
                span,
                format!(
                    "a polygon may have at most {MAX_POLYGON_VERTICES} vertices, this one gives {}",
                    given.len()
                ),
            ));
        }
        let mut points: Vec<(f64, f64)> = Vec::with_capacity(given.len());
        for (k, q) in given.iter().enumerate() {
            match q.as_slice() {
                [x, y] => points.push((*x, *y)),
                _ => {
                    return Err(self.err(
                        span,
                        format!(
                            "point {} of the polygon has {} numbers; a point is [x, y]",
                            k + 1,
                            q.len()
                        ),
                    ))
                }
            }
        }
        let flat: Vec<f64> = points.iter().flat_map(|&(x, y)| [x, y]).collect();
        self.finite(&span, "polygon", &flat)?;
        let shape = Shape::Polygon {
            points: points.clone(),
        };
        Ok((span, points, shape, motion))
    }
}

impl World {
    /// FNV-1a of the fixed-point geometry: what the engine reads of the world.
    pub fn fingerprint(&self) -> u32 {
        let mut h = amnav_kernel::rng::Fnv1a::default();
        h.write(bytemuck::bytes_of(&self.header));
        h.write(bytemuck::cast_slice(&self.obstacles));
        h.write(bytemuck::cast_slice(&self.edges));
        // A world that stands still hashes as it did before worlds could move.
        if !self.movers.is_empty() {
            h.write(bytemuck::cast_slice(&self.movers));
            h.write(bytemuck::cast_slice(&self.waypoints));
        }
        // And a robot alone as it did before worlds could hold several.
        for r in 1..self.robot_count() {
            h.write(bytemuck::bytes_of(&self.robot_header(r)));
        }
        h.finish()
    }

    /// Reads and validates a world file.
    pub fn load(path: &Path) -> Result<World> {
        World::load_until(path, &std::sync::atomic::AtomicBool::new(false))
    }

    /// [`World::load`], giving up once `stop` is set while a stream keeps it waiting.
    pub fn load_until(path: &Path, stop: &std::sync::atomic::AtomicBool) -> Result<World> {
        World::parse_file(&super::read_input_until(path, stop)?, path)
    }

    /// Validates the text read from the world file at `path`: errors name the file, and the
    /// file's stem names a world that sets no `name`.
    pub fn parse_file(text: &str, path: &Path) -> Result<World> {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        World::parse(text, &path.display().to_string(), &stem)
    }

    /// Validates a world given as text; `file` names it in errors, `default_name` is used when
    /// the file sets no `name`.
    pub fn parse(text: &str, file: &str, default_name: &str) -> Result<World> {
        let spec: WorldFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s)).unwrap_or(1);
            Error::World {
                file: file.to_string(),
                line,
                reason: crate::model::toml_reason(&e),
            }
        })?;
        World::build(spec, text, file, default_name)
    }

    /// Validates a world file's contents, read from `text` (which the world keeps, and whose
    /// lines errors name) or drawn by a family, which gives `text` as well.
    pub(crate) fn build(
        spec: WorldFile,
        text: &str,
        file: &str,
        default_name: &str,
    ) -> Result<World> {
        let ctx = Ctx { file, text };
        if let Some(reason) = spec
            .name
            .as_deref()
            .and_then(|n| crate::model::name_problem("name", n))
        {
            return Err(Error::World {
                file: file.to_string(),
                line: crate::model::line_of_key(text, "name"),
                reason,
            });
        }
        let (w, h) = ctx.arena(spec.arena)?;
        let start_span = spec.start.span();
        let start = spec.start.into_inner();
        ctx.finite(&start_span, "start", &[start.x, start.y, start.heading])?;
        if !inside(w, h, start.x, start.y) {
            return Err(ctx.err(start_span, "the start lies outside the arena"));
        }
        let target_span = spec.target.span();
        let target = spec.target.into_inner();
        ctx.finite(&target_span, "target", &[target.x, target.y])?;
        if !inside(w, h, target.x, target.y) {
            return Err(ctx.err(target_span, "the target lies outside the arena"));
        }
        let mut placed = ctx.place(spec.circles, spec.rects, spec.polygons, (w, h))?;
        let (motions, movers, waypoints) = placed.movers(&ctx, (w, h))?;
        let robots =
            crate::model::robots::robots_of(spec.robots, (target.x, target.y), text, file)?;
        let header = WorldHeader {
            width: metres_to_len(w),
            height: metres_to_len(h),
            start_x: metres_to_len(start.x),
            start_y: metres_to_len(start.y),
            start_heading: degrees_to_turn(start.heading),
            target_x: metres_to_len(target.x),
            target_y: metres_to_len(target.y),
            first_obstacle: 0,
            obstacle_count: placed.obstacles.len() as u32,
            first_mover: 0,
            mover_count: movers.len() as u32,
            _pad0: 0,
        };
        let world = World {
            name: spec.name.unwrap_or_else(|| default_name.to_string()),
            source: file.to_string(),
            width: w,
            height: h,
            start: (start.x, start.y, start.heading),
            target: (target.x, target.y),
            shapes: placed.shapes,
            header,
            obstacles: placed.obstacles,
            edges: placed.edges,
            motions,
            movers,
            waypoints,
            text: text.to_string(),
            index: 0,
            robots,
            start_line: line_of(text, start_span),
            known_path: std::sync::OnceLock::new(),
        };
        // A mover over the target is refused with its name by `check_movers`.
        for (o, span) in world.obstacles.iter().zip(placed.spans) {
            if o.mover == 0 && world.blocks(o, header.target_x, header.target_y, 0) {
                return Err(ctx.err(span, "the target lies inside this obstacle"));
            }
        }
        world.check_robot_places()?;
        Ok(world)
    }

    /// The line of the world's `start`.
    pub(crate) fn start_line(&self) -> usize {
        self.start_line
    }

    /// Forgets the shortest path found for it (its start or target has changed).
    pub(crate) fn forget_path(&mut self) {
        self.known_path = std::sync::OnceLock::new();
    }

    /// The first obstacle that stands still and holds `(x, y)`, if any.
    pub(crate) fn standing_at(&self, x: i32, y: i32) -> Option<usize> {
        self.obstacles
            .iter()
            .position(|o| o.mover == 0 && self.blocks(o, x, y, 0))
    }

    /// Whether a robot of `radius` (m) at the start `h` gives would overlap a wall or an
    /// obstacle that stands still.
    pub(crate) fn start_collides(&self, h: &WorldHeader, radius: f64) -> bool {
        let params = FixedParams {
            radius: metres_to_len(radius),
            ..bytemuck::Zeroable::zeroed()
        };
        let scene = self.scene_for_checks(&params);
        let mut standing = amnav_kernel::cpu::movers::STILL;
        standing.offsets[1..].fill(amnav_kernel::cpu::movers::AWAY);
        amnav_kernel::cpu::kinematics::collides::<true>(&scene, &standing, h.start_x, h.start_y)
    }

    /// Whether a disc of radius `r` (length units) at `(x, y)` overlaps obstacle `o`, by the
    /// same test the simulation uses.
    fn blocks(&self, o: &Obstacle, x: i32, y: i32, r: i32) -> bool {
        let params = FixedParams {
            radius: r,
            ..bytemuck::Zeroable::zeroed()
        };
        let scene = self.scene_for_checks(&params);
        amnav_kernel::cpu::kinematics::disc_meets_obstacle(&scene, o, x, y, r)
    }

    fn scene_for_checks<'a>(&'a self, params: &'a FixedParams) -> amnav_kernel::cpu::Scene<'a> {
        amnav_kernel::cpu::Scene {
            world: &self.header,
            obstacles: &self.obstacles,
            edges: &self.edges,
            movers: &self.movers,
            waypoints: &self.waypoints,
            params,
            sin: &[],
            atan: &[],
        }
    }

    /// Refuses a start closer than `radius` (metres) to an obstacle or a wall, for each robot,
    /// or robots that overlap at the start.
    pub fn check_start(&self, radius: f64) -> Result<()> {
        // The obstacles that stand still and the walls here; the movers, wherever their paths
        // take them, in `check_movers`, which names them.
        if self.start_collides(&self.header, radius) {
            return Err(Error::World {
                file: self.source.clone(),
                line: self.start_line,
                reason: format!(
                    "the start lies closer than the robot's radius ({radius} m) to an obstacle or a wall"
                ),
            });
        }
        self.check_robot_starts(radius)?;
        self.check_movers(radius)
    }

    /// Refuses a mover that passes within `radius` (m) of the start or the target, naming its
    /// obstacle and the end it reaches. The distance is the exact one of the path as the file
    /// gives it, less a margin of 2^-13 m for the engine's integer path.
    pub fn check_movers(&self, radius: f64) -> Result<()> {
        const MARGIN: f64 = 1.0 / 8192.0;
        for (i, motion) in self.motions.iter().enumerate() {
            let Some(m) = motion else { continue };
            for (end, p) in [
                ("start", (self.start.0, self.start.1)),
                ("target", self.target),
            ] {
                let near = self.shapes[i].passes_within(m, p);
                if near < radius + MARGIN {
                    return Err(Error::World {
                        file: self.source.clone(),
                        line: m.line,
                        reason: format!(
                            "{} (mover {}): `path`: it passes within the robot's radius ({radius} m) of the {end}, {} m from it",
                            label(&self.shapes, i),
                            self.obstacles[i].mover,
                            super::number((near * 1e4).round() / 1e4)
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// Each obstacle's offset (m) at decision `t` of a trial with a decision of `dt` seconds,
    /// as both paths place it: (0, 0) for one that stands still.
    pub fn offsets_at(&self, t: u32, dt: f64) -> Vec<(f64, f64)> {
        let params = FixedParams {
            dt: crate::model::params::dt_to_fixed(dt),
            ..bytemuck::Zeroable::zeroed()
        };
        let scene = self.scene_for_checks(&params);
        let places = amnav_kernel::cpu::movers::place_all(&scene, t);
        self.obstacles
            .iter()
            .map(|o| {
                let (x, y) = places.of(o);
                (
                    amnav_kernel::fixed::len_to_metres(x as i64),
                    amnav_kernel::fixed::len_to_metres(y as i64),
                )
            })
            .collect()
    }

    /// [`shortest_path`](crate::model::paths::shortest_path) of this world, found once: the
    /// first length asked for is kept with the world (and with its copies), and asked again for
    /// the same radius and target radius it is not computed again. A family finds it when it
    /// draws the world, for its solvability rule, so SPL over its worlds costs nothing more
    /// when the run's radii are the family's.
    pub fn shortest_path(&self, radius: f64, target_radius: f64) -> Option<f64> {
        if let Some(k) = self.known_path.get() {
            if k.radius.to_bits() == radius.to_bits()
                && k.target_radius.to_bits() == target_radius.to_bits()
            {
                return k.length;
            }
        }
        let length = crate::model::paths::shortest_path(self, radius, target_radius);
        let _ = self.known_path.set(KnownPath {
            radius,
            target_radius,
            length,
        });
        length
    }

    /// A line for each mover: its obstacle, its motion, its path's length and its speed.
    pub fn mover_lines(&self) -> Vec<String> {
        self.motions
            .iter()
            .enumerate()
            .filter_map(|(i, m)| Some((i, m.as_ref()?)))
            .map(|(i, m)| {
                let mover = &self.movers[self.obstacles[i].mover as usize - 1];
                let (kind, way) = match m.kind {
                    MotionKind::Bounce => ("back and forth", "one way"),
                    MotionKind::Loop => ("round a loop", "round"),
                };
                format!(
                    "mover {}: {}, {kind} through {} points ({:.2} m {way}) at {} m/s, phase {}",
                    self.obstacles[i].mover,
                    label(&self.shapes, i),
                    m.path.len(),
                    amnav_kernel::fixed::len_to_metres(mover.length as i64),
                    super::number(m.speed),
                    super::number(m.phase)
                )
            })
            .collect()
    }

    /// A one-line description.
    pub fn summary(&self) -> String {
        let circles = self
            .shapes
            .iter()
            .filter(|s| matches!(s, Shape::Circle { .. }))
            .count();
        let rects = self
            .shapes
            .iter()
            .filter(|s| matches!(s, Shape::Rect { .. }))
            .count();
        let polygons = self.shapes.len() - circles - rects;
        let movers = match self.movers.len() {
            0 => String::new(),
            n => format!(", {}", crate::stdout::count(n as u64, "mover")),
        };
        format!(
            "{}: {} x {} m, {} obstacles ({} circles, {} rects, {} polygons{movers}), start ({}, {}, {} deg), target ({}, {})",
            self.name,
            self.width,
            self.height,
            self.shapes.len(),
            circles,
            rects,
            polygons,
            self.start.0,
            self.start.1,
            super::number(self.start.2),
            self.target.0,
            self.target.1
        )
    }
}

/// The worlds shipped in `worlds/`, embedded in the binary.
pub const EMBEDDED_WORLDS: &[(&str, &str)] = &[
    ("empty", include_str!("../../../../worlds/empty.toml")),
    ("sparse6", include_str!("../../../../worlds/sparse6.toml")),
    ("dense12", include_str!("../../../../worlds/dense12.toml")),
    ("rooms", include_str!("../../../../worlds/rooms.toml")),
    ("trap", include_str!("../../../../worlds/trap.toml")),
    ("crossing", include_str!("../../../../worlds/crossing.toml")),
];

impl World {
    /// One of the shipped worlds (`empty`, `sparse6`, `dense12`, `rooms`, `trap`, `crossing`)
    /// by name.
    pub fn shipped(name: &str) -> Option<World> {
        embedded(name)
    }
}

/// One of the shipped worlds by name.
pub fn embedded(name: &str) -> Option<World> {
    EMBEDDED_WORLDS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| {
            World::parse(text, &format!("worlds/{n}.toml"), n).expect("shipped worlds are valid")
        })
}
