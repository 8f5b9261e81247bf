//! The shortest collision-free path of the robot's disc from the start to the target: the
//! `l` of SPL (Anderson et al. 2018), and the rule that a generated world is solvable.
//!
//! It is exact up to floating point, found on the tangent (reduced visibility) graph of the
//! obstacles grown by the robot's radius `r`:
//!
//! - A circle of radius `R` grows to a circle of radius `R + r`. A rectangle, a wall or a convex
//!   polygon grows to a rounded polygon: its edges pushed out by `r`, joined at each vertex by
//!   an arc of radius `r`. The grown circles and the corners' circles are the *discs* a path
//!   may wrap around; a corner's disc is exposed only in the *sector* between the normals of
//!   its two edges.
//! - The centre keeps `r` from the walls too: it stays in the arena shrunk by `r`, a convex
//!   region, so a shortest path never bends at it.
//! - A shortest path is straight segments tangent to the discs, joined by arcs of them. The
//!   graph's nodes are the start, the tangent points (from the start, between two discs, from
//!   the target), and the goal: the disc of `target_radius` about the target, reached where a
//!   segment aimed at the target meets its rim, or at a point where the rim meets a grown
//!   obstacle (that is where a path stops when the target lies near an obstacle).
//! - A* over that graph, guided by the straight distance to the goal, finds the length. It
//!   checks an edge for collisions only when the edge would shorten the way to a node, so most
//!   edges are never checked, and it measures an arc only when it reaches one.
//! - The graph holds only the tangent points that a path no longer than a bound could pass
//!   (the ellipse of points whose distances from the start and to the goal sum to at most the
//!   bound). A path found no longer than the bound is the shortest; otherwise a wider bound is
//!   tried, the last one without a bound. Most paths are a little longer than the straight
//!   line, so the first, tight, bound leaves out most of the obstacles.
//!
//! *Clear* means at least `r - EPS` from every obstacle and wall: a segment along a grown
//! polygon's edge, or tangent to a disc, touches it and is clear. This is a report, in floating
//! point, not the fixed-point simulation.

use super::world::{Shape, World};
use glam::DVec2;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// How near (m) a path may come to an obstacle past touching it: rounding, not a margin.
const EPS: f64 = 1e-9;

/// The length (m) of the shortest path of a disc of `radius` from the world's start to within
/// `target_radius` of its target, or `None` when there is none (a start closer than `radius` to
/// an obstacle or a wall has none).
pub fn shortest_path(world: &World, radius: f64, target_radius: f64) -> Option<f64> {
    shortest_route(world, radius, target_radius).map(|route| route.length)
}

/// A shortest path: its length (m), and the straight segments it is made of.
#[derive(Clone, Copy, Debug)]
pub struct Route {
    /// The path's length (m).
    pub length: f64,
    /// Read by the tests, which bound the grid's error by the corners a path wraps.
    #[cfg_attr(not(test), allow(dead_code))]
    pub segments: usize,
}

/// [`shortest_path`], with the count of its straight segments (one more than the corners and
/// trees it wraps).
pub fn shortest_route(world: &World, radius: f64, target_radius: f64) -> Option<Route> {
    let scene = Scene::new(world, radius);
    let start = DVec2::new(world.start.0, world.start.1);
    let target = DVec2::new(world.target.0, world.target.1);
    if !scene.point_clear(start) {
        return None;
    }
    let straight = start.distance(target) - target_radius;
    if straight <= 0.0 {
        return Some(Route {
            length: 0.0,
            segments: 0,
        });
    }
    // A path of length at most `bound` passes only points p with |start p| + |p target| - the
    // target's radius at most `bound`: a graph of those tangent points alone finds it.
    for bound in [
        1.015 * straight + 0.03,
        1.08 * straight + 0.2,
        2.0 * straight + 2.0,
        f64::INFINITY,
    ] {
        let ends = Ends {
            start,
            target,
            target_radius,
            bound,
        };
        if let Some(route) = Graph::new(&scene, ends).search(&scene) {
            if route.length <= bound {
                return Some(route);
            }
        }
    }
    None
}

/// What a graph joins: the start, the target's disc, and the bound on the length it looks for.
#[derive(Clone, Copy)]
struct Ends {
    start: DVec2,
    target: DVec2,
    target_radius: f64,
    bound: f64,
}

impl Ends {
    /// The least length of a path from the start through `p` to the goal.
    fn through(&self, p: DVec2) -> f64 {
        self.start.distance(p) + p.distance(self.target) - self.target_radius
    }

    /// Whether a path through some point of `disc` might be within the bound.
    fn near(&self, disc: &Disc) -> bool {
        self.through(disc.centre) - 2.0 * disc.radius <= self.bound
    }
}

/// An obstacle grown by the robot's radius: the points within `grow` of its core.
struct Grown {
    core: Core,
    grow: f64,
    /// The grown bounding box.
    lo: DVec2,
    hi: DVec2,
}

/// An obstacle before it grows.
enum Core {
    /// A circle's centre (its radius is in `grow`).
    Point(DVec2),
    /// A convex polygon's vertices, counter-clockwise.
    Polygon(Vec<DVec2>),
}

/// A disc that a path may wrap around: a grown circle, or the circle of a grown polygon's corner.
struct Disc {
    centre: DVec2,
    radius: f64,
    /// The obstacle it belongs to.
    obstacle: usize,
    /// The next corner of its polygon (itself for a grown circle).
    next: usize,
    /// A corner's exposed arc, from the normal of the edge before it to the normal of the edge
    /// after it (less than a half turn). A grown circle is exposed all round (`None`).
    sector: Option<Sector>,
}

#[derive(Clone, Copy)]
struct Sector {
    first: DVec2,
    last: DVec2,
    /// The angle of `first` (rad).
    from: f64,
}

impl Disc {
    fn at(&self, angle: f64) -> DVec2 {
        self.centre + self.radius * DVec2::from_angle(angle)
    }

    /// Whether the point in direction `n` (a unit vector from the centre) lies on the disc's
    /// exposed arc.
    fn exposed(&self, n: DVec2) -> bool {
        const SLACK: f64 = 1e-12;
        self.sector.is_none_or(|s| {
            s.first.perp_dot(n) >= -SLACK
                && n.perp_dot(s.last) >= -SLACK
                && n.dot(s.first + s.last) > 0.0
        })
    }

    /// Where the exposed point in direction `n` lies along the exposed arc: its angle from the
    /// arc's start.
    fn along(&self, n: DVec2) -> f64 {
        match self.sector {
            None => n.to_angle().rem_euclid(TAU),
            Some(s) => s.first.perp_dot(n).atan2(s.first.dot(n)).max(0.0),
        }
    }

    /// A number that orders the exposed points as [`Disc::along`] does, without its
    /// arctangent: the "diamond angle", in [0, 4).
    fn order(&self, n: DVec2) -> f64 {
        let n = match self.sector {
            None => n,
            Some(s) => DVec2::new(s.first.dot(n), s.first.perp_dot(n).max(0.0)),
        };
        let p = n.y / (n.x.abs() + n.y.abs());
        match (n.x >= 0.0, n.y >= 0.0) {
            (true, true) => p,
            (true, false) => 4.0 + p,
            (false, _) => 2.0 - p,
        }
    }

    /// The angle where the exposed arc starts (0 for a whole circle).
    fn from(&self) -> f64 {
        self.sector.map_or(0.0, |s| s.from)
    }
}

/// The free space: inside `lo..hi` (the arena shrunk by the radius), outside every grown
/// obstacle.
struct Scene {
    lo: DVec2,
    hi: DVec2,
    obstacles: Vec<Grown>,
    discs: Vec<Disc>,
}

impl Scene {
    fn new(world: &World, radius: f64) -> Scene {
        let mut scene = Scene {
            lo: DVec2::splat(radius),
            hi: DVec2::new(world.width - radius, world.height - radius),
            obstacles: Vec::with_capacity(world.shapes.len()),
            discs: Vec::new(),
        };
        for shape in &world.shapes {
            match shape {
                Shape::Circle { x, y, r } => scene.add_circle(DVec2::new(*x, *y), r + radius),
                Shape::Rect {
                    x_min,
                    y_min,
                    x_max,
                    y_max,
                } => scene.add_polygon(
                    vec![
                        DVec2::new(*x_min, *y_min),
                        DVec2::new(*x_max, *y_min),
                        DVec2::new(*x_max, *y_max),
                        DVec2::new(*x_min, *y_max),
                    ],
                    radius,
                ),
                Shape::Polygon { points } => scene.add_polygon(
                    points.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
                    radius,
                ),
            }
        }
        scene
    }

    fn add_circle(&mut self, centre: DVec2, grow: f64) {
        self.discs.push(Disc {
            centre,
            radius: grow,
            obstacle: self.obstacles.len(),
            next: self.discs.len(),
            sector: None,
        });
        self.obstacles.push(Grown {
            core: Core::Point(centre),
            grow,
            lo: centre - grow,
            hi: centre + grow,
        });
    }

    /// A convex polygon (either orientation, repeated points allowed) grown by `grow`.
    fn add_polygon(&mut self, mut points: Vec<DVec2>, grow: f64) {
        points.dedup();
        while points.len() > 1 && points.first() == points.last() {
            points.pop();
        }
        let n = points.len();
        let area2: f64 = (0..n)
            .map(|i| points[i].perp_dot(points[(i + 1) % n]))
            .sum();
        if area2 < 0.0 {
            points.reverse();
        }
        // The outward normal of edge i, from point i to point i + 1.
        let normal = |i: usize| {
            let e = points[(i + 1) % n] - points[i];
            DVec2::new(e.y, -e.x).normalize_or_zero()
        };
        let corner = self.discs.len();
        for (i, &centre) in points.iter().enumerate() {
            let (first, last) = (normal((i + n - 1) % n), normal(i));
            self.discs.push(Disc {
                centre,
                radius: grow,
                obstacle: self.obstacles.len(),
                next: corner + (i + 1) % n,
                sector: Some(Sector {
                    first,
                    last,
                    from: first.to_angle(),
                }),
            });
        }
        let lo = points.iter().fold(DVec2::INFINITY, |a, &p| a.min(p)) - grow;
        let hi = points.iter().fold(DVec2::NEG_INFINITY, |a, &p| a.max(p)) + grow;
        self.obstacles.push(Grown {
            core: Core::Polygon(points),
            grow,
            lo,
            hi,
        });
    }

    /// Whether discs `i` and `j` may have a common tangent that a path takes: any two of
    /// different obstacles; of one polygon, only neighbouring corners (along their edge).
    fn may_share_tangent(&self, i: usize, j: usize) -> bool {
        let (a, b) = (&self.discs[i], &self.discs[j]);
        a.obstacle != b.obstacle || a.next == j || b.next == i
    }

    fn inside(&self, p: DVec2) -> bool {
        p.cmpge(self.lo - EPS).all() && p.cmple(self.hi + EPS).all()
    }

    /// Whether a disc of the radius centred at `p` clears every wall and obstacle.
    fn point_clear(&self, p: DVec2) -> bool {
        self.inside(p)
            && self
                .obstacles
                .iter()
                .all(|o| o.core.distance(p) >= o.grow - EPS)
    }

    /// Whether the disc clears everything all along the segment from `a` to `b`. The region
    /// inside the walls is convex, so the ends decide it.
    fn segment_clear(&self, a: DVec2, b: DVec2) -> bool {
        let (lo, hi) = (a.min(b), a.max(b));
        self.inside(a)
            && self.inside(b)
            && self.obstacles.iter().all(|o| {
                o.lo.cmpgt(hi).any()
                    || o.hi.cmplt(lo).any()
                    || o.core.segment_distance(a, b) >= o.grow - EPS
            })
    }

    /// Whether the disc clears everything along the arc of disc `d` from `from` (rad)
    /// counter-clockwise through `span`. The arc lies on its own obstacle's rim (within a corner's
    /// sector), so only the walls and the other obstacles can block it; each is checked at the
    /// points of the arc where its distance can be least.
    fn arc_clear(&self, d: usize, from: f64, span: f64) -> bool {
        let disc = &self.discs[d];
        let on = |angle: f64| (angle - from).rem_euclid(TAU) <= span;
        let ends = [from, from + span];
        let quarter = [0.0, FRAC_PI_2, PI, -FRAC_PI_2];
        let walls_clear = ends
            .iter()
            .chain(quarter.iter().filter(|&&a| on(a)))
            .all(|&a| self.inside(disc.at(a)));
        let (lo, hi) = (disc.centre - disc.radius, disc.centre + disc.radius);
        walls_clear
            && self.obstacles.iter().enumerate().all(|(i, o)| {
                i == disc.obstacle
                    || o.lo.cmpgt(hi).any()
                    || o.hi.cmplt(lo).any()
                    || o.core
                        .nearest_angles(disc)
                        .into_iter()
                        .filter(|&a| on(a))
                        .chain(ends)
                        .all(|a| o.core.distance(disc.at(a)) >= o.grow - EPS)
            })
    }

    /// The points where the rim of the circle about `centre` of `radius` meets a grown obstacle's
    /// boundary, clear of every other obstacle and inside the walls.
    fn rim_meets(&self, centre: DVec2, radius: f64) -> Vec<DVec2> {
        let mut points = Vec::new();
        for o in &self.obstacles {
            match &o.core {
                Core::Point(c) => points.extend(circles_meet(centre, radius, *c, o.grow)),
                Core::Polygon(v) => {
                    for i in 0..v.len() {
                        let (a, b) = (v[i], v[(i + 1) % v.len()]);
                        let n = (b - a).perp().normalize_or_zero() * -o.grow;
                        points.extend(circles_meet(centre, radius, a, o.grow));
                        points.extend(segment_meets_circle(a + n, b + n, centre, radius));
                    }
                }
            }
        }
        points.retain(|&p| self.point_clear(p));
        points
    }
}

impl Core {
    /// The distance from `p`, 0 inside.
    fn distance(&self, p: DVec2) -> f64 {
        match self {
            Core::Point(c) => p.distance(*c),
            Core::Polygon(v) => {
                let n = v.len();
                let inside = (0..n).all(|i| (v[(i + 1) % n] - v[i]).perp_dot(p - v[i]) >= 0.0);
                if inside {
                    0.0
                } else {
                    (0..n)
                        .map(|i| point_segment_distance(p, v[i], v[(i + 1) % n]))
                        .fold(f64::INFINITY, f64::min)
                }
            }
        }
    }

    /// The least distance from the segment from `a` to `b`, 0 where it crosses or enters.
    fn segment_distance(&self, a: DVec2, b: DVec2) -> f64 {
        match self {
            Core::Point(c) => point_segment_distance(*c, a, b),
            Core::Polygon(v) => {
                let n = v.len();
                let mut least = self.distance(a).min(self.distance(b));
                for i in 0..n {
                    let (p, q) = (v[i], v[(i + 1) % n]);
                    if segments_cross(a, b, p, q) {
                        return 0.0;
                    }
                    least = least.min(point_segment_distance(p, a, b));
                }
                least
            }
        }
    }

    /// The angles on `disc` at which the distance from this core can be least along an arc,
    /// besides the arc's ends: towards a centre or a vertex, along an edge's normal either way,
    /// and where the circle crosses an edge's line.
    fn nearest_angles(&self, disc: &Disc) -> Vec<f64> {
        let towards = |p: DVec2| (p - disc.centre).to_angle();
        match self {
            Core::Point(c) => vec![towards(*c)],
            Core::Polygon(v) => {
                let mut angles = Vec::with_capacity(6 * v.len());
                for i in 0..v.len() {
                    let (a, b) = (v[i], v[(i + 1) % v.len()]);
                    let normal = (b - a).perp();
                    angles.push(towards(a));
                    angles.push(normal.to_angle());
                    angles.push((-normal).to_angle());
                    for t in line_meets_circle(a, b, disc.centre, disc.radius) {
                        angles.push(towards(a + t * (b - a)));
                    }
                }
                angles
            }
        }
    }
}

fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let e = b - a;
    let len2 = e.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(e) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + t * e)
}

/// Whether two segments cross or touch.
fn segments_cross(a: DVec2, b: DVec2, p: DVec2, q: DVec2) -> bool {
    let side = |o: DVec2, u: DVec2, w: DVec2| (u - o).perp_dot(w - o);
    let (d1, d2) = (side(p, q, a), side(p, q, b));
    let (d3, d4) = (side(a, b, p), side(a, b, q));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0 && (d1 != 0.0 || d2 != 0.0 || d3 != 0.0 || d4 != 0.0)
}

/// Where the line through `a` and `b` meets the circle: the parameters `t` of `a + t (b - a)`.
fn line_meets_circle(a: DVec2, b: DVec2, centre: DVec2, radius: f64) -> Vec<f64> {
    let (e, f) = (b - a, a - centre);
    let (qa, qb, qc) = (
        e.length_squared(),
        2.0 * e.dot(f),
        f.length_squared() - radius * radius,
    );
    let disc = qb * qb - 4.0 * qa * qc;
    if qa == 0.0 || disc < 0.0 {
        return Vec::new();
    }
    let root = disc.sqrt();
    vec![(-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)]
}

fn segment_meets_circle(a: DVec2, b: DVec2, centre: DVec2, radius: f64) -> Vec<DVec2> {
    line_meets_circle(a, b, centre, radius)
        .into_iter()
        .filter(|t| (0.0..=1.0).contains(t))
        .map(|t| a + t * (b - a))
        .collect()
}

/// Where two circles' rims meet.
fn circles_meet(c1: DVec2, r1: f64, c2: DVec2, r2: f64) -> Vec<DVec2> {
    let d = c1.distance(c2);
    if d == 0.0 || d > r1 + r2 || d < (r1 - r2).abs() {
        return Vec::new();
    }
    let along = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
    let across = (r1 * r1 - along * along).max(0.0).sqrt();
    let u = (c2 - c1) / d;
    let m = c1 + along * u;
    vec![m + across * u.perp(), m - across * u.perp()]
}

/// The directions from a disc's centre of the points where lines through `p` touch it: two,
/// or one twice when `p` lies on its rim; none from inside it.
fn tangents_from(p: DVec2, centre: DVec2, radius: f64) -> Option<[DVec2; 2]> {
    let v = p - centre;
    let d = v.length();
    if d < radius - EPS {
        return None;
    }
    let u = v / d;
    let cos = (radius / d).min(1.0);
    let sin = (1.0 - cos * cos).sqrt();
    Some([
        DVec2::new(u.x * cos - u.y * sin, u.y * cos + u.x * sin),
        DVec2::new(u.x * cos + u.y * sin, u.y * cos - u.x * sin),
    ])
}

/// The common tangents of two discs, each as the directions from the centres of its points on
/// the first and on the second: two outer ones, and two inner ones when the discs are apart.
fn bitangents(a: &Disc, b: &Disc) -> [Option<(DVec2, DVec2)>; 4] {
    let mut found = [None; 4];
    let v = b.centre - a.centre;
    let d = v.length();
    if d == 0.0 {
        return found;
    }
    let u = v / d;
    for (s, side) in [1.0, -1.0].into_iter().enumerate() {
        let c = (a.radius - side * b.radius) / d;
        if c.abs() > 1.0 {
            continue;
        }
        let h = (1.0 - c * c).sqrt();
        for (k, turn) in [1.0, -1.0].into_iter().enumerate() {
            let n = DVec2::new(c * u.x - turn * h * u.y, c * u.y + turn * h * u.x);
            found[2 * s + k] = Some((n, side * n));
        }
    }
    found
}

/// The start node and the goal node of every graph.
const START: usize = 0;
const GOAL: usize = 1;

/// What must be clear for an edge to be taken.
#[derive(Clone, Copy)]
enum Check {
    /// Nothing (a join of no length).
    None,
    /// The segment between two points.
    Segment(DVec2, DVec2),
    /// The arc of a disc counter-clockwise from one node to another, and whether it passes the
    /// angle where its order starts again (the last node to the first, round a grown circle).
    Arc {
        disc: u32,
        from: u32,
        to: u32,
        wraps: bool,
    },
}

#[derive(Clone, Copy)]
struct Edge {
    to: u32,
    length: f64,
    check: Check,
}

/// The tangent graph, built edge by edge and then packed: node `n`'s edges are
/// `edges[first[n]..first[n + 1]]`.
struct Graph {
    position: Vec<DVec2>,
    /// Every edge as (from, edge), both ways, until [`Graph::pack`].
    loose: Vec<(u32, Edge)>,
    first: Vec<u32>,
    edges: Vec<Edge>,
    /// The nodes on discs: the disc, the node's [`Disc::order`] on it, and the node.
    on_discs: Vec<(u32, f64, u32)>,
    /// Each node's direction from its disc's centre (zero for the start, the goal and corners).
    direction: Vec<DVec2>,
    ends: Ends,
}

impl Graph {
    fn new(scene: &Scene, ends: Ends) -> Graph {
        let Ends {
            start,
            target,
            target_radius,
            ..
        } = ends;
        let near: Vec<usize> = (0..scene.discs.len())
            .filter(|&d| ends.near(&scene.discs[d]))
            .collect();
        // Room for about as many nodes as a forest's graph makes, so that it seldom grows.
        let nodes = 16 * near.len() + 8;
        let mut position = Vec::with_capacity(nodes);
        position.extend([start, target]);
        let mut direction = Vec::with_capacity(nodes);
        direction.extend([DVec2::ZERO; 2]);
        let mut g = Graph {
            position,
            loose: Vec::with_capacity(4 * nodes),
            first: Vec::new(),
            edges: Vec::new(),
            on_discs: Vec::with_capacity(nodes),
            direction,
            ends,
        };
        let aim = target + (start - target).normalize() * target_radius;
        g.link(START, GOAL, start.distance(aim), Check::Segment(start, aim));
        g.tangents_from_point(scene, START);
        for q in scene.rim_meets(target, target_radius) {
            if ends.through(q) <= ends.bound {
                let corner = g.node(q);
                g.link(corner, GOAL, 0.0, Check::None);
                g.link(START, corner, start.distance(q), Check::Segment(start, q));
                g.tangents_from_point(scene, corner);
            }
        }
        for (k, &i) in near.iter().enumerate() {
            for &j in &near[k + 1..] {
                if !scene.may_share_tangent(i, j) {
                    continue;
                }
                for (on_i, on_j) in bitangents(&scene.discs[i], &scene.discs[j])
                    .into_iter()
                    .flatten()
                {
                    g.bitangent(scene, (i, on_i), (j, on_j));
                }
            }
            g.tangents_to_target(scene, i);
        }
        g.arcs(scene);
        g.pack();
        g
    }

    /// The common tangent of discs `i` and `j` that touches them in the directions given.
    fn bitangent(&mut self, scene: &Scene, (i, on_i): (usize, DVec2), (j, on_j): (usize, DVec2)) {
        if let Some(p) = self.touch(scene, i, on_i) {
            match self.touch(scene, j, on_j) {
                Some(q) => {
                    let (a, b) = (self.position[p], self.position[q]);
                    self.link(p, q, a.distance(b), Check::Segment(a, b));
                }
                None => self.untouch(i),
            }
        }
    }

    fn node(&mut self, p: DVec2) -> usize {
        self.position.push(p);
        self.direction.push(DVec2::ZERO);
        self.position.len() - 1
    }

    /// An edge both ways.
    fn link(&mut self, a: usize, b: usize, length: f64, check: Check) {
        let back = match check {
            Check::Segment(p, q) => Check::Segment(q, p),
            other => other,
        };
        let edge = |to: usize, check| Edge {
            to: to as u32,
            length,
            check,
        };
        self.loose.push((a as u32, edge(b, check)));
        self.loose.push((b as u32, edge(a, back)));
    }

    /// A node where a tangent touches disc `d` in direction `n` from its centre, or `None` where
    /// that point is not on the disc's exposed arc or lies outside the walls.
    fn touch(&mut self, scene: &Scene, d: usize, n: DVec2) -> Option<usize> {
        let disc = &scene.discs[d];
        if !disc.exposed(n) {
            return None;
        }
        let p = disc.centre + disc.radius * n;
        if self.ends.through(p) > self.ends.bound || !scene.inside(p) {
            return None;
        }
        let node = self.node(p);
        self.direction[node] = n;
        self.on_discs.push((d as u32, disc.order(n), node as u32));
        Some(node)
    }

    /// Takes back the node [`Graph::touch`] just made on disc `d`.
    fn untouch(&mut self, d: usize) {
        debug_assert_eq!(self.on_discs.last().map(|t| t.0), Some(d as u32));
        self.on_discs.pop();
        self.position.pop();
        self.direction.pop();
    }

    /// The tangents from a node that is a point (the start, a goal corner) to every disc.
    fn tangents_from_point(&mut self, scene: &Scene, from: usize) {
        let p = self.position[from];
        for (d, disc) in scene.discs.iter().enumerate() {
            for n in tangents_from(p, disc.centre, disc.radius)
                .into_iter()
                .flatten()
            {
                if let Some(node) = self.touch(scene, d, n) {
                    let q = self.position[node];
                    self.link(from, node, p.distance(q), Check::Segment(p, q));
                }
            }
        }
    }

    /// The tangents from the target to disc `d`, each ending where it meets the target's disc.
    fn tangents_to_target(&mut self, scene: &Scene, d: usize) {
        let disc = &scene.discs[d];
        let (target, target_radius) = (self.ends.target, self.ends.target_radius);
        for n in tangents_from(target, disc.centre, disc.radius)
            .into_iter()
            .flatten()
        {
            let p = disc.centre + disc.radius * n;
            let far = p.distance(target);
            if far <= target_radius {
                continue; // within the goal: a crossing of its rim reaches it first
            }
            if let Some(node) = self.touch(scene, d, n) {
                let aim = target + (p - target) * (target_radius / far);
                self.link(node, GOAL, far - target_radius, Check::Segment(p, aim));
            }
        }
    }

    /// The arcs between neighbouring nodes on each disc: along a corner's sector, all round a
    /// grown circle.
    fn arcs(&mut self, scene: &Scene) {
        let mut nodes = std::mem::take(&mut self.on_discs);
        nodes.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
        for run in nodes.chunk_by(|a, b| a.0 == b.0) {
            let disc = run[0].0;
            let arc = |from: u32, to: u32, wraps| Check::Arc {
                disc,
                from,
                to,
                wraps,
            };
            for pair in run.windows(2) {
                let (a, b) = (pair[0].2, pair[1].2);
                self.link(a as usize, b as usize, 0.0, arc(a, b, false));
            }
            if let (None, [first, .., last]) = (scene.discs[disc as usize].sector, run) {
                self.link(
                    last.2 as usize,
                    first.2 as usize,
                    0.0,
                    arc(last.2, first.2, true),
                );
            }
        }
    }

    /// The angle (rad) where an arc starts and its span: measured only for the arcs the search
    /// takes, as most are never reached.
    fn arc(&self, scene: &Scene, disc: u32, from: u32, to: u32, wraps: bool) -> (f64, f64) {
        let disc = &scene.discs[disc as usize];
        let a = disc.along(self.direction[from as usize]);
        let b = disc.along(self.direction[to as usize]);
        let span = if wraps { TAU - a + b } else { (b - a).max(0.0) };
        (disc.from() + a, span)
    }

    /// Packs the loose edges by the node they leave.
    fn pack(&mut self) {
        let n = self.position.len();
        self.first = vec![0; n + 1];
        for (from, _) in &self.loose {
            self.first[*from as usize + 1] += 1;
        }
        for i in 0..n {
            self.first[i + 1] += self.first[i];
        }
        let mut next = self.first.clone();
        let none = Edge {
            to: 0,
            length: 0.0,
            check: Check::None,
        };
        self.edges = vec![none; self.loose.len()];
        for (from, edge) in std::mem::take(&mut self.loose) {
            let slot = &mut next[from as usize];
            self.edges[*slot as usize] = edge;
            *slot += 1;
        }
    }

    /// An edge's length (m).
    fn length(&self, scene: &Scene, edge: &Edge) -> f64 {
        match edge.check {
            Check::Arc {
                disc,
                from,
                to,
                wraps,
            } => scene.discs[disc as usize].radius * self.arc(scene, disc, from, to, wraps).1,
            _ => edge.length,
        }
    }

    /// Whether nothing blocks an edge.
    fn clear(&self, scene: &Scene, edge: &Edge) -> bool {
        match edge.check {
            Check::None => true,
            Check::Segment(a, b) => scene.segment_clear(a, b),
            Check::Arc {
                disc,
                from,
                to,
                wraps,
            } => {
                let (start, span) = self.arc(scene, disc, from, to, wraps);
                scene.arc_clear(disc as usize, start, span)
            }
        }
    }

    /// A* from the start to the goal, checking an edge only when it would improve a node.
    fn search(&self, scene: &Scene) -> Option<Route> {
        let ahead = |n: usize| {
            if n == GOAL {
                0.0
            } else {
                let Ends {
                    target,
                    target_radius,
                    ..
                } = self.ends;
                (self.position[n].distance(target) - target_radius).max(0.0)
            }
        };
        let mut best = vec![f64::INFINITY; self.position.len()];
        let mut done = vec![false; self.position.len()];
        // Each node's way in: the node before it, and whether the edge is a segment.
        let mut via = vec![(0u32, false); self.position.len()];
        let mut frontier = BinaryHeap::new();
        best[START] = 0.0;
        frontier.push(Frontier {
            cost: ahead(START),
            node: START,
        });
        while let Some(Frontier { node, .. }) = frontier.pop() {
            if std::mem::replace(&mut done[node], true) {
                continue;
            }
            if node == GOAL {
                let mut segments = 0;
                let mut at = GOAL;
                while at != START {
                    let (before, segment) = via[at];
                    segments += usize::from(segment);
                    at = before as usize;
                }
                return Some(Route {
                    length: best[GOAL],
                    segments,
                });
            }
            let edges = &self.edges[self.first[node] as usize..self.first[node + 1] as usize];
            for edge in edges {
                let to = edge.to as usize;
                if done[to] {
                    continue;
                }
                let length = best[node] + self.length(scene, edge);
                if length < best[to] && self.clear(scene, edge) {
                    best[to] = length;
                    via[to] = (node as u32, matches!(edge.check, Check::Segment(..)));
                    frontier.push(Frontier {
                        cost: length + ahead(to),
                        node: to,
                    });
                }
            }
        }
        None
    }
}

/// A node on A*'s frontier: its length from the start plus the straight distance it still has
/// to go at least (which never overestimates, so the goal's first length taken is the least).
#[derive(PartialEq)]
pub struct Frontier {
    /// The length from the start plus the straight distance to the goal.
    pub cost: f64,
    /// The node's index.
    pub node: usize,
}

impl Eq for Frontier {}

impl Ord for Frontier {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .cost
            .total_cmp(&self.cost)
            .then(other.node.cmp(&self.node))
    }
}

impl PartialOrd for Frontier {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
