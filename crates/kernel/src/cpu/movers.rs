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
//! Nothing moves the obstacles themselves. A test of a point against an obstacle moved by
//! `(ox, oy)` is the same test of the point less `(ox, oy)` against the obstacle where the
//! world file put it, bit for bit, since every test reads only differences of coordinates:
//! so the sonar and the collision test shift the point by [`Places::of`] the obstacle.

use super::Scene;
use crate::fixed::{mul_q30, mul_wide};
use crate::layout::{Mover, Obstacle, MAX_MOVERS};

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

/// The places of the world's movers at decision `t`.
#[inline(always)]
pub fn place_movers(scene: &Scene, t: u32) -> Places {
    let mut places = STILL;
    for (i, m) in scene.movers.iter().enumerate() {
        places.offsets[i + 1] = mover_offset(scene, m, t);
    }
    places
}
