//! Movers: where each moving obstacle stands at decision `t` of a trial (twin of
//! `shaders/movers.wgsl`).
//!
//! A mover's place is a pure function of `t`, the decisions made in the trial: no state, so a
//! trial restarts the world's clock and an instance's result does not depend on its batch. It
//! walks `step = floor(speed * dt)` length units a decision along its cycle, from its phase:
//!
//! - `s(t) = (phase + t * step) mod cycle`, the product reduced in 32-bit words as
//!   `t * step = hi * 2^32 + lo`, so `(hi * (2^32 mod cycle) + lo mod cycle) mod cycle`
//!   (`t < 2^24`, `step <= 2^16`, `cycle <= 2^23` keep every word below 2^32);
//! - a bounce walks back past the path's end: `s' = cycle - s` when `s > length`;
//! - its place is on the segment that holds `s`: the segment's first waypoint plus
//!   `(s - along) * u`, `u` the segment's Q30 unit direction.
//!
//! A mover whose box over its whole path ([`Mover`]'s `min_x` ..) is not within reach of the
//! point a stage tests is not placed: it is put [`AWAY`], where no test meets it, as none would
//! wherever it is on its path. So a far mover costs one box test.
//!
//! Nothing moves the obstacles themselves. A test of a point against an obstacle moved by
//! `(ox, oy)` is the same test of the point less `(ox, oy)` against the obstacle where the
//! world file put it, bit for bit, since every test reads only differences of coordinates:
//! so the sonar and the collision test shift the point by [`Places::of`] the obstacle.

use super::Scene;
use crate::fixed::{mul_q30, mul_wide};
use crate::layout::{Mover, Obstacle, MAX_MOVERS, MOVER_AWAY};

/// How far mover `m` walks in one decision: `floor(speed * dt)`, in length units.
#[inline(always)]
pub fn mover_step(scene: &Scene, m: &Mover) -> u32 {
    (mul_wide(m.speed, scene.params.dt as i32) >> 30) as u32
}

/// Where on its path mover `m` is at decision `t`: the arc length from its first waypoint,
/// in `0..=length`.
#[inline(always)]
pub fn mover_along(scene: &Scene, m: &Mover, t: u32) -> u32 {
    let wide = t as u64 * mover_step(scene, m) as u64;
    let (lo, hi) = (wide as u32, (wide >> 32) as u32);
    let walked = (hi * m.wrap + lo % m.cycle) % m.cycle;
    let mut s = walked + m.phase;
    if s >= m.cycle {
        s -= m.cycle;
    }
    if s > m.length {
        s = m.cycle - s;
    }
    s
}

/// The offset of mover `m`'s obstacle at decision `t` from where the world file puts it.
#[inline(always)]
pub fn mover_offset(scene: &Scene, m: &Mover, t: u32) -> (i32, i32) {
    let s = mover_along(scene, m, t);
    // The segment that holds s: the last whose first waypoint is at s or before, of the
    // point_count - 1 segments.
    let last = m.first_point + m.point_count - 2;
    let mut k = m.first_point;
    while k < last && scene.waypoints[(k + 1) as usize].along <= s {
        k += 1;
    }
    let w = &scene.waypoints[k as usize];
    let d = (s - w.along) as i32;
    (w.x + mul_q30(d, w.ux), w.y + mul_q30(d, w.uy))
}

/// Every obstacle's offset at one decision: entry 0 is (0, 0), that of the obstacles that
/// stand still; entry `1 + i` is mover `i`'s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Places {
    pub offsets: [(i32, i32); MAX_MOVERS + 1],
}

/// The offset of a mover out of reach ([`MOVER_AWAY`] on each axis).
pub const AWAY: (i32, i32) = (MOVER_AWAY, MOVER_AWAY);

/// Where no obstacle has moved: every offset (0, 0).
pub const STILL: Places = Places {
    offsets: [(0, 0); MAX_MOVERS + 1],
};

impl Places {
    /// The offset of obstacle `o`.
    #[inline(always)]
    pub fn of(&self, o: &Obstacle) -> (i32, i32) {
        self.offsets[o.mover as usize]
    }
}

/// The offset of obstacle `o` where `places` puts it, or (0, 0) without `MOVERS`: the
/// shader's pipeline constant of that name, which folds the lookup out of a batch whose
/// worlds stand still. The CPU path chooses it per world ([`super::trial`]).
#[inline(always)]
pub fn offset_of<const MOVERS: bool>(places: &Places, o: &Obstacle) -> (i32, i32) {
    if !MOVERS {
        return (0, 0);
    }
    places.of(o)
}

/// Whether mover `m`'s box over its whole path meets the square of half-side `reach` about
/// `(x, y)`.
#[inline(always)]
pub fn mover_near(m: &Mover, x: i32, y: i32, reach: i32) -> bool {
    m.min_x <= x + reach && m.max_x >= x - reach && m.min_y <= y + reach && m.max_y >= y - reach
}

/// The places at decision `t` of the world's movers that may come within `reach` of `(x, y)`;
/// the others [`AWAY`].
#[inline(always)]
pub fn place_movers(scene: &Scene, t: u32, x: i32, y: i32, reach: i32) -> Places {
    let mut places = STILL;
    for (i, m) in scene.movers.iter().enumerate() {
        places.offsets[i + 1] = if mover_near(m, x, y, reach) {
            mover_offset(scene, m, t)
        } else {
            AWAY
        };
    }
    places
}

/// The places of every mover of the world at decision `t` (for pictures and reports).
pub fn place_all(scene: &Scene, t: u32) -> Places {
    let mut places = STILL;
    for (i, m) in scene.movers.iter().enumerate() {
        places.offsets[i + 1] = mover_offset(scene, m, t);
    }
    places
}
