//! Movers in a world file: an obstacle's `path`, `speed`, `motion` and `phase`, validated and
//! compiled once, at load, into the [`Mover`] and [`Waypoint`] tables both paths read
//! (`crates/kernel/src/cpu/movers.rs` says how they move).
//!
//! ```toml
//! circles = [
//!   # Back and forth across the straight line at 0.3 m/s, starting a quarter of the way.
//!   { x = 5.0, y = 2.0, r = 0.4, path = [[5.0, 2.0], [5.0, 8.0]], speed = 0.3, phase = 0.25 },
//! ]
//! ```
//!
//! The obstacle as the file places it stands at the path's first point; at decision `t` it is
//! moved by the path's point at `t` less the first. `motion` is `"bounce"` (the default: to the
//! last point and back) or `"loop"` (on from the last point to the first); `phase`, in
//! `[0, 1)`, is where in its cycle it is at decision 0.

use amnav_kernel::fixed::{metres_to_len, Q30};
use amnav_kernel::layout::{
    Mover, Obstacle, Waypoint, MAX_CYCLE, MAX_MOVERS, MAX_MOVER_SPEED, MAX_WAYPOINTS,
    MOTION_BOUNCE, MOTION_LOOP,
};
use serde::Deserialize;

/// The fastest a mover may go (m/s).
pub const MAX_SPEED_M_S: f64 = MAX_MOVER_SPEED as f64 / 65536.0;
/// The longest cycle of a path (m).
pub const MAX_CYCLE_M: f64 = MAX_CYCLE as f64 / 65536.0;

/// How a mover goes round its path.
#[derive(Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum MotionKind {
    /// To the last point and back again.
    #[default]
    Bounce,
    /// On from the last point to the first.
    Loop,
}

/// The motion keys of an obstacle's table, as the file gives them (every one optional).
#[derive(Clone, Debug, Default)]
pub(crate) struct MotionSpec {
    pub(crate) path: Option<Vec<Vec<f64>>>,
    pub(crate) speed: Option<f64>,
    pub(crate) motion: Option<MotionKind>,
    pub(crate) phase: Option<f64>,
}

/// A mover's motion as its file gives it, in metres: for pictures, reports and checks.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// Its waypoints (m).
    pub path: Vec<(f64, f64)>,
    /// Its speed (m/s).
    pub speed: f64,
    /// Bounce or loop.
    pub kind: MotionKind,
    /// Where in its cycle it starts, in [0, 1).
    pub phase: f64,
    /// The line of its obstacle's table, for errors.
    pub line: usize,
}

/// A mover compiled: its entry of the mover table and its waypoints (numbered from 0).
pub(crate) struct CompiledMotion {
    pub(crate) mover: Mover,
    pub(crate) waypoints: Vec<Waypoint>,
}

impl MotionSpec {
    /// Whether the table gives any motion key.
    pub(crate) fn any(&self) -> bool {
        self.path.is_some() || self.speed.is_some() || self.motion.is_some() || self.phase.is_some()
    }

    /// Validates the motion of an obstacle in an arena `w` by `h` m. `bounds` is the
    /// obstacle's bounding box (m) where the file puts it: it must stay inside the arena at
    /// every waypoint. Errors are the reason alone; the caller names the file, the line and
    /// the obstacle.
    pub(crate) fn check(
        &self,
        (w, h): (f64, f64),
        bounds: (f64, f64, f64, f64),
        line: usize,
    ) -> Result<Motion, String> {
        let Some(given) = &self.path else {
            let key = if self.speed.is_some() {
                "speed"
            } else if self.motion.is_some() {
                "motion"
            } else {
                "phase"
            };
            return Err(format!("`{key}` needs a `path` to move along"));
        };
        let path = waypoints(given, (w, h))?;
        let (x0, y0) = path[0];
        for (k, &(x, y)) in path.iter().enumerate() {
            let (dx, dy) = (x - x0, y - y0);
            let (a, b, c, d) = bounds;
            if a + dx < 0.0 || b + dy < 0.0 || c + dx > w || d + dy > h {
                return Err(format!(
                    "`path`: at point {} the obstacle is not wholly inside the arena (it stands at the first point as the file places it)",
                    k + 1
                ));
            }
        }
        let Some(speed) = self.speed else {
            return Err("`speed`: a mover needs a speed (m/s)".into());
        };
        if !speed.is_finite() || speed <= 0.0 || speed > MAX_SPEED_M_S {
            return Err(format!(
                "`speed`: {speed} is not a speed above 0 and at most {MAX_SPEED_M_S} m/s"
            ));
        }
        let phase = self.phase.unwrap_or(0.0);
        if !phase.is_finite() || !(0.0..1.0).contains(&phase) {
            return Err(format!(
                "`phase`: {phase} is not a fraction of the cycle in [0, 1)"
            ));
        }
        let motion = Motion {
            path,
            speed,
            kind: self.motion.unwrap_or_default(),
            phase,
            line,
        };
        Ok(motion)
    }
}

/// A mover's `path` as a file gives it: 2 to [`MAX_WAYPOINTS`] points `[x, y]`, each finite
/// and inside the arena of `(w, h)`. Errors are the reason alone.
fn waypoints(given: &[Vec<f64>], (w, h): (f64, f64)) -> Result<Vec<(f64, f64)>, String> {
    if given.len() < 2 {
        return Err(format!(
            "`path`: a path needs at least two points, this one gives {}",
            given.len()
        ));
    }
    if given.len() > MAX_WAYPOINTS {
        return Err(format!(
            "`path`: a path may give at most {MAX_WAYPOINTS} points, this one gives {}",
            given.len()
        ));
    }
    let mut path = Vec::with_capacity(given.len());
    for (k, q) in given.iter().enumerate() {
        let &[x, y] = q.as_slice() else {
            return Err(format!(
                "`path`: point {} has {} numbers; a point is [x, y]",
                k + 1,
                q.len()
            ));
        };
        if !x.is_finite() || !y.is_finite() {
            return Err(format!("`path`: point {} is not finite", k + 1));
        }
        if !(0.0..=w).contains(&x) || !(0.0..=h).contains(&y) {
            return Err(format!(
                "`path`: point {} ({x}, {y}) lies outside the arena",
                k + 1
            ));
        }
        path.push((x, y));
    }
    Ok(path)
}

impl Motion {
    /// The mover's table entry and waypoints, numbered from 0, for the obstacle `o` it moves
    /// (whose box, widened by the path's offsets, is the mover's).
    pub(crate) fn compile(&self, o: &Obstacle) -> Result<CompiledMotion, String> {
        let mut points: Vec<(i32, i32)> = self
            .path
            .iter()
            .map(|&(x, y)| (metres_to_len(x), metres_to_len(y)))
            .collect();
        // A loop goes on to its first point, unless the file repeats it already.
        if self.kind == MotionKind::Loop && points.first() != points.last() {
            points.push(points[0]);
        }
        let (x0, y0) = points[0];
        let mut waypoints = Vec::with_capacity(points.len());
        let mut along: u64 = 0;
        for k in 0..points.len() {
            let (x, y) = points[k];
            let mut w = Waypoint {
                x: x - x0,
                y: y - y0,
                along: along.min(u32::MAX as u64) as u32,
                ..bytemuck::Zeroable::zeroed()
            };
            if let Some(&(nx, ny)) = points.get(k + 1) {
                let (dx, dy) = ((nx - x) as f64, (ny - y) as f64);
                let length = dx.hypot(dy);
                if length == 0.0 {
                    let next = if k + 1 < self.path.len() { k + 2 } else { 1 };
                    return Err(format!(
                        "`path`: points {} and {next} are the same point",
                        k + 1
                    ));
                }
                w.ux = (dx / length * Q30 as f64).round() as i32;
                w.uy = (dy / length * Q30 as f64).round() as i32;
                along += length.round() as u64;
            }
            waypoints.push(w);
        }
        let length = along;
        let cycle = if self.kind == MotionKind::Bounce {
            2 * length
        } else {
            length
        };
        if cycle > MAX_CYCLE as u64 {
            return Err(format!(
                "`path`: its cycle is {:.2} m long, more than the limit of {MAX_CYCLE_M} m",
                cycle as f64 / 65536.0
            ));
        }
        let cycle = cycle as u32;
        let phase = ((self.phase * cycle as f64).floor() as u32).min(cycle - 1);
        // The offsets between waypoints lie within theirs; 2 length units more for the
        // rounding of the place on a segment.
        let (lo_x, hi_x) = span(waypoints.iter().map(|w| w.x));
        let (lo_y, hi_y) = span(waypoints.iter().map(|w| w.y));
        Ok(CompiledMotion {
            mover: Mover {
                motion: if self.kind == MotionKind::Bounce {
                    MOTION_BOUNCE
                } else {
                    MOTION_LOOP
                },
                first_point: 0,
                point_count: waypoints.len() as u32,
                speed: metres_to_len(self.speed),
                phase,
                cycle,
                length: length as u32,
                wrap: ((1u64 << 32) % cycle as u64) as u32,
                min_x: o.min_x + lo_x - 2,
                min_y: o.min_y + lo_y - 2,
                max_x: o.max_x + hi_x + 2,
                max_y: o.max_y + hi_y + 2,
            },
            waypoints,
        })
    }

    /// Its path as a world file's `path` holds it.
    pub fn path_spec(&self) -> Vec<Vec<f64>> {
        self.path.iter().map(|&(x, y)| vec![x, y]).collect()
    }

    /// Its keys as a world file's obstacle table writes them, each after a comma.
    pub fn keys(&self) -> String {
        let points: Vec<String> = self
            .path
            .iter()
            .map(|(x, y)| format!("[{x}, {y}]"))
            .collect();
        let kind = match self.kind {
            MotionKind::Bounce => "bounce",
            MotionKind::Loop => "loop",
        };
        format!(
            ", path = [{}], speed = {}, motion = \"{kind}\", phase = {}",
            points.join(", "),
            self.speed,
            self.phase
        )
    }

    /// The segments the obstacle's offset walks along (m): from the first point's offset
    /// (0, 0) to each next, a loop's way back to the first included.
    pub fn offset_segments(&self) -> Vec<((f64, f64), (f64, f64))> {
        let (x0, y0) = self.path[0];
        let mut offsets: Vec<(f64, f64)> =
            self.path.iter().map(|&(x, y)| (x - x0, y - y0)).collect();
        if self.kind == MotionKind::Loop {
            offsets.push((0.0, 0.0));
        }
        offsets.windows(2).map(|p| (p[0], p[1])).collect()
    }
}

/// The least and the greatest of `values`.
fn span(values: impl Iterator<Item = i32>) -> (i32, i32) {
    values.fold((i32::MAX, i32::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// The most movers a world may hold, for its error.
pub(crate) fn too_many(count: usize) -> Option<String> {
    (count > MAX_MOVERS)
        .then(|| format!("the world has {count} movers, more than the limit of {MAX_MOVERS}"))
}

/// The distance (m) from `p` to the segment `a`-`b`.
pub(crate) fn point_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (ex, ey) = (b.0 - a.0, b.1 - a.1);
    let len2 = ex * ex + ey * ey;
    let t = if len2 == 0.0 {
        0.0
    } else {
        (((p.0 - a.0) * ex + (p.1 - a.1) * ey) / len2).clamp(0.0, 1.0)
    };
    (p.0 - a.0 - t * ex).hypot(p.1 - a.1 - t * ey)
}

fn cross(o: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
}

/// The distance (m) between the segments `a`-`b` and `c`-`d`: 0 when they cross.
pub(crate) fn segment_segment(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> f64 {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_segment(a, c, d)
        .min(point_segment(b, c, d))
        .min(point_segment(c, a, b))
        .min(point_segment(d, a, b))
}

/// Whether `p` lies inside the convex polygon `v` (either winding), its edges included.
pub(crate) fn inside_convex(p: (f64, f64), v: &[(f64, f64)]) -> bool {
    let n = v.len();
    let signs: Vec<f64> = (0..n).map(|i| cross(v[i], v[(i + 1) % n], p)).collect();
    signs.iter().all(|&s| s >= 0.0) || signs.iter().all(|&s| s <= 0.0)
}
