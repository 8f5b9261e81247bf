//! Sonar: three cones of rays against the walls and the obstacles in reach
//! (twin of `shaders/sonar.wgsl`).
//!
//! A hit is kept as the fraction `t = num * 2^30 / den` (length units, `den` in (0, 2^30]) and
//! compared by cross-multiplying, so each sensor divides once, at the end. The reading is
//! `floor(t)` in length units (2^-16 m), capped at `sensor_range`.

use super::movers::{offset_of, Places};
use super::robots::{Bodies, NOBODY};
use super::sets::{box_near, take_member, with_member, Set, EMPTY};
use super::Scene;
use crate::fixed::{cos_turn, div_q30, isqrt_ceil, mul_q30, mul_wide, sin_turn, Q30};
use crate::layout::{Edge, Obstacle, NOISE_STREAM, NOISE_Z_MEAN, OBSTACLE_CIRCLE, SET_WORDS};
use crate::rng::draw;

/// A distance along a ray, as `num * 2^30 / den`.
#[derive(Clone, Copy)]
struct Hit {
    num: i32,
    den: i32,
}

/// A ray being clipped to a convex polygon's half-planes (Cyrus-Beck).
#[derive(Clone, Copy)]
struct Clip {
    enter: Hit,
    exit: Hit,
    has_exit: bool,
    miss: bool,
}

#[inline(always)]
fn closer(a: Hit, b: Hit) -> bool {
    mul_wide(a.num, b.den) < mul_wide(b.num, a.den)
}

/// The exit of a ray from the arena, which holds its origin.
#[inline(always)]
fn hit_walls(scene: &Scene, px: i32, py: i32, dx: i32, dy: i32, best: Hit) -> Hit {
    let mut best = best;
    if dx != 0 {
        let h = if dx > 0 {
            Hit {
                num: (scene.world.width - px).max(0),
                den: dx,
            }
        } else {
            Hit {
                num: px.max(0),
                den: -dx,
            }
        };
        if closer(h, best) {
            best = h;
        }
    }
    if dy != 0 {
        let h = if dy > 0 {
            Hit {
                num: (scene.world.height - py).max(0),
                den: dy,
            }
        } else {
            Hit {
                num: py.max(0),
                den: -dy,
            }
        };
        if closer(h, best) {
            best = h;
        }
    }
    best
}

/// A ray against a circle: `t = t_ca - ceil(sqrt(R^2 - h^2))`, or 0 from inside.
#[inline(always)]
fn hit_circle(o: &Obstacle, px: i32, py: i32, dx: i32, dy: i32, best: Hit) -> Hit {
    let cx = o.cx - px;
    let cy = o.cy - py;
    let r2 = mul_wide(o.radius, o.radius);
    if mul_wide(cx, cx) + mul_wide(cy, cy) <= r2 {
        return Hit { num: 0, den: Q30 };
    }
    let along = ((mul_wide(cx, dx) + mul_wide(cy, dy)) >> 30) as i32;
    if along < 0 {
        return best;
    }
    let across = ((mul_wide(cx, dy) - mul_wide(cy, dx)) >> 30) as i32;
    let disc = r2 - mul_wide(across, across);
    if disc < 0 {
        return best;
    }
    // t >= along - R, since sqrt(disc) <= R: a ray that cannot beat `best` needs no root.
    if !closer(
        Hit {
            num: (along - o.radius).max(0),
            den: Q30,
        },
        best,
    ) {
        return best;
    }
    let t = (along - isqrt_ceil(disc as u64) as i32).max(0);

    let h = Hit { num: t, den: Q30 };
    if closer(h, best) {
        h
    } else {
        best
    }
}

/// Clips the ray to one edge's half-plane `n . (p - a) <= 0`.
#[inline(always)]
fn clip_edge(c: Clip, e: &Edge, px: i32, py: i32, dx: i32, dy: i32) -> Clip {
    let mut c = c;
    if c.miss {
        return c;
    }
    let s = ((mul_wide(e.nx, px - e.ax) + mul_wide(e.ny, py - e.ay)) >> 30) as i32;
    let den = ((mul_wide(e.nx, dx) + mul_wide(e.ny, dy)) >> 30) as i32;
    if den == 0 {
        if s > 0 {
            c.miss = true;
        }
    } else if den < 0 {
        let h = Hit { num: s, den: -den };
        if closer(c.enter, h) {
            c.enter = h;
        }
    } else {
        let h = Hit { num: -s, den };
        if !c.has_exit || closer(h, c.exit) {
            c.exit = h;
            c.has_exit = true;
        }
    }
    c
}

/// A ray against a convex polygon: where it enters the intersection of the edges' half-planes.
#[inline(always)]
fn hit_polygon(scene: &Scene, o: &Obstacle, px: i32, py: i32, dx: i32, dy: i32, best: Hit) -> Hit {
    let mut c = Clip {
        enter: Hit { num: 0, den: Q30 },
        exit: Hit { num: 0, den: 0 },
        has_exit: false,
        miss: false,
    };
    for k in 0..o.edge_count {
        c = clip_edge(c, &scene.edges[(o.first_edge + k) as usize], px, py, dx, dy);
    }
    if c.miss || (c.has_exit && closer(c.exit, c.enter)) {
        return best;
    }
    if closer(c.enter, best) {
        c.enter
    } else {
        best
    }
}

/// Whether a circle can be hit by a ray of this sensor: within range, and not wholly behind it
/// (a cone is narrower than 180 degrees).
#[inline(always)]
fn circle_in_cone(o: &Obstacle, px: i32, py: i32, ax: i32, ay: i32, range: i32) -> bool {
    let cx = o.cx - px;
    let cy = o.cy - py;
    let far = o.radius + range;
    let ahead = ((mul_wide(cx, ax) + mul_wide(cy, ay)) >> 30) as i32;
    mul_wide(cx, cx) + mul_wide(cy, cy) < mul_wide(far, far) && ahead >= -o.radius
}

/// The random key of one sensing, for the reading noise: per trial and decision, and the
/// count of the trial's punishments (a retreat senses again at the same decision).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoiseKey {
    pub key: u32,
    pub counter: u32,
}

impl NoiseKey {
    /// The key of the sensing of `seed` in trial `trial` at decision `decision`, after
    /// `punished` punishments.
    pub fn new(seed: u32, trial: u32, decision: u32, punished: u32) -> NoiseKey {
        NoiseKey {
            key: draw(seed, NOISE_STREAM + trial, decision),
            counter: punished,
        }
    }
}

/// One ray's reading with the noise: a ray that hit something returns nothing with the
/// dropout's probability, and otherwise its reading plus `sigma z`, `z` an integer normal
/// from two draws, kept within [0, range]. A ray that hit nothing reads the range.
#[inline(always)]
fn noisy_reading(scene: &Scene, noise: NoiseKey, sensor: u32, ray: u32, reading: i32) -> i32 {
    let p = scene.params;
    if reading >= p.sensor_range {
        return p.sensor_range;
    }
    let n = (sensor * 16 + ray) * 3;
    if p.dropout != 0 && draw(noise.key, noise.counter, n) < p.dropout {
        return p.sensor_range;
    }
    if p.noise_scale == 0 {
        return reading;
    }
    let a = draw(noise.key, noise.counter, n + 1);
    let b = draw(noise.key, noise.counter, n + 2);
    let z = ((a & 0xffff) + (a >> 16) + (b & 0xffff) + (b >> 16)) as i32 - NOISE_Z_MEAN as i32;
    let e = ((p.noise_scale as i64 * z as i64) >> 32) as i32;
    (reading + e).clamp(0, p.sensor_range)
}

/// The robots of a ray's sensor: `bodies` and those of them the sensor may hit (bit `j`).
#[derive(Clone, Copy)]
struct SeenBodies<'a> {
    bodies: &'a Bodies,
    seen: u32,
}

/// One ray against the walls (when near), the sensor's circles and polygons, each where
/// `places` puts it, and (with `BODIES`) the other robots it may hit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn hit_ray<const MOVERS: bool, const BODIES: bool>(
    scene: &Scene,
    places: &Places,
    robots: SeenBodies,
    px: i32,
    py: i32,
    angle: u32,
    near_walls: bool,
    circles: Set,
    polygons: Set,
    best: Hit,
) -> Hit {
    let dx = cos_turn(scene.sin, angle);
    let dy = sin_turn(scene.sin, angle);
    let mut best = best;
    if near_walls {
        best = hit_walls(scene, px, py, dx, dy, best);
    }
    for word in 0..SET_WORDS {
        let mut bits = circles[word as usize];
        while bits != 0 {
            let i = take_member(&mut bits, word);
            let o = &scene.obstacles[i as usize];
            let (ox, oy) = offset_of::<MOVERS>(places, o);
            best = hit_circle(o, px - ox, py - oy, dx, dy, best);
        }
    }
    for word in 0..SET_WORDS {
        let mut bits = polygons[word as usize];
        while bits != 0 {
            let i = take_member(&mut bits, word);
            let o = &scene.obstacles[i as usize];
            let (ox, oy) = offset_of::<MOVERS>(places, o);
            best = hit_polygon(scene, o, px - ox, py - oy, dx, dy, best);
        }
    }
    if BODIES {
        let mut bits = robots.seen;
        while bits != 0 {
            let j = take_member(&mut bits, 0);
            let o = robots.bodies.body(j, scene.params.radius);
            best = hit_circle(&o, px, py, dx, dy, best);
        }
    }
    best
}

/// The other robots whose bodies (of radius `r`) are within `reach` of `(x, y)`: bit `j`.
#[inline(always)]
fn bodies_near(bodies: &Bodies, x: i32, y: i32, r: i32, reach: i32) -> u32 {
    let mut near = 0u32;
    for j in 0..bodies.count {
        if bodies.meets(j) && box_near(&bodies.body(j, r), x, y, reach) {
            near |= 1 << j;
        }
    }
    near
}

/// Those of the robots `near` whose bodies a sensor at `p` with axis `a` may hit.
#[inline(always)]
fn bodies_in_cone(
    bodies: &Bodies,
    near: u32,
    r: i32,
    p: (i32, i32),
    a: (i32, i32),
    range: i32,
) -> u32 {
    let mut seen = 0u32;
    let mut bits = near;
    while bits != 0 {
        let j = take_member(&mut bits, 0);
        if circle_in_cone(&bodies.body(j, r), p.0, p.1, a.0, a.1, range) {
            seen |= 1 << j;
        }
    }
    seen
}

/// The readings (left, front, right) from the pose `(x, y, heading)`, in length units, with
/// the movers where `places` puts them (with `MOVERS`: [`offset_of`]); with the parameters' noise or dropout, each ray's
/// reading is drawn with `noise`'s key and the sensor reads the least of its rays.
pub fn sense<const MOVERS: bool>(
    scene: &Scene,
    places: &Places,
    x: i32,
    y: i32,
    heading: u32,
    noise: NoiseKey,
) -> [i32; 3] {
    sense_bodies::<MOVERS, false>(scene, places, &NOBODY, x, y, heading, noise)
}

/// Culling: the obstacles whose boxes come within `reach` of the centre `(x, y)`; nothing
/// farther can be hit within range.
#[inline(always)]
fn near_obstacles<const MOVERS: bool>(
    scene: &Scene,
    places: &Places,
    x: i32,
    y: i32,
    reach: i32,
) -> Set {
    let mut near = EMPTY;
    for (i, o) in scene.obstacles.iter().enumerate() {
        let (ox, oy) = offset_of::<MOVERS>(places, o);
        if box_near(o, x - ox, y - oy, reach) {
            near = with_member(near, i as u32);
        }
    }
    near
}

/// A sensor's obstacles among the `near` ones, from its position `p` along its axis `a`:
/// the circles in its cone and every polygon, apart, so that each loop of the rays runs the
/// code of one kind only.
#[inline(always)]
fn sensor_obstacles<const MOVERS: bool>(
    scene: &Scene,
    places: &Places,
    near: Set,
    (px, py): (i32, i32),
    (ax, ay): (i32, i32),
    range: i32,
) -> (Set, Set) {
    let mut circles = EMPTY;
    let mut polygons = EMPTY;
    for word in 0..SET_WORDS {
        let mut bits = near[word as usize];
        while bits != 0 {
            let i = take_member(&mut bits, word);
            let o = &scene.obstacles[i as usize];
            let (ox, oy) = offset_of::<MOVERS>(places, o);
            if o.kind != OBSTACLE_CIRCLE {
                polygons = with_member(polygons, i);
            } else if circle_in_cone(o, px - ox, py - oy, ax, ay, range) {
                circles = with_member(circles, i);
            }
        }
    }
    (circles, polygons)
}

/// [`sense`] with (when `BODIES`) the world's other robots where `bodies` has them: each a
/// circle of the robot's radius.
pub fn sense_bodies<const MOVERS: bool, const BODIES: bool>(
    scene: &Scene,
    places: &Places,
    bodies: &Bodies,
    x: i32,
    y: i32,
    heading: u32,
    noise: NoiseKey,
) -> [i32; 3] {
    let p = scene.params;
    let w = scene.world;
    let range = p.sensor_range;
    let reach = p.radius + range;
    let noisy = p.noise_scale != 0 || p.dropout != 0;
    let near_walls = x < reach || y < reach || w.width - x < reach || w.height - y < reach;
    let near = near_obstacles::<MOVERS>(scene, places, x, y, reach);
    let near_bodies = if BODIES {
        bodies_near(bodies, x, y, p.radius, reach)
    } else {
        0
    };
    let mut readings = [range; 3];
    if !near_walls && near == EMPTY && near_bodies == 0 {
        return readings;
    }
    for (s, reading) in readings.iter_mut().enumerate() {
        let axis = heading.wrapping_add(p.sensor_angle[s]);
        let ax = cos_turn(scene.sin, axis);
        let ay = sin_turn(scene.sin, axis);
        let px = x + mul_q30(p.radius, ax);
        let py = y + mul_q30(p.radius, ay);
        let (circles, polygons) =
            sensor_obstacles::<MOVERS>(scene, places, near, (px, py), (ax, ay), range);
        let seen = bodies_in_cone(bodies, near_bodies, p.radius, (px, py), (ax, ay), range);
        // Nothing to hit: the reading is the range (the shader's loops find the same).
        if !near_walls && circles == EMPTY && polygons == EMPTY && seen == 0 {
            continue;
        }
        let robots = SeenBodies { bodies, seen };
        let mut best = Hit {
            num: range,
            den: Q30,
        };
        let mut least = range;
        for r in 0..p.rays as usize {
            let angle = axis.wrapping_add(p.ray_angle[r]);
            if noisy {
                let miss = Hit {
                    num: range,
                    den: Q30,
                };
                let hit = hit_ray::<MOVERS, BODIES>(
                    scene, places, robots, px, py, angle, near_walls, circles, polygons, miss,
                );
                let one =
                    noisy_reading(scene, noise, s as u32, r as u32, div_q30(hit.num, hit.den));
                least = least.min(one);
            } else {
                best = hit_ray::<MOVERS, BODIES>(
                    scene, places, robots, px, py, angle, near_walls, circles, polygons, best,
                );
            }
        }
        *reading = if noisy {
            least
        } else {
            div_q30(best.num, best.den)
        };
    }
    readings
}
