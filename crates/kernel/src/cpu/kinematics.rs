//! Kinematics and collisions: the differential-drive move, its exact inverse, and the test of
//! the robot's disc against walls and obstacles (twin of `shaders/kinematics.wgsl`).
//!
//! A move's displacement depends only on the pre-move heading and the action, through the
//! per-action constants of [`crate::layout::FixedParams`], so undoing it returns the same bits.

use super::movers::{offset_of, Places};
use super::sets::{box_near, take_member, with_member, EMPTY};
use super::Scene;
use crate::fixed::{cos_turn, mul_q30, mul_wide, sin_turn};
use crate::layout::{
    Edge, Move, Obstacle, EDGE_INSIDE, EDGE_OUTSIDE, EDGE_TOUCH, OBSTACLE_CIRCLE, SET_WORDS,
};

/// A robot pose in fixed point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pose {
    pub x: i32,
    pub y: i32,
    pub heading: u32,
}

/// The displacement of move `m` from a pre-move heading: `v*dt` along the midpoint heading.
#[inline(always)]
pub fn displacement_by(scene: &Scene, heading: u32, m: &Move) -> (i32, i32) {
    let mid = heading.wrapping_add(m.half_turn);
    (
        mul_q30(m.distance, cos_turn(scene.sin, mid)),
        mul_q30(m.distance, sin_turn(scene.sin, mid)),
    )
}

/// The displacement of action `a` from a pre-move heading.
#[inline(always)]
pub fn displacement(scene: &Scene, heading: u32, a: u32) -> (i32, i32) {
    displacement_by(scene, heading, &Move::of(scene.params, a))
}

/// The pose after move `m`.
#[inline(always)]
pub fn step_by(scene: &Scene, pose: Pose, m: &Move) -> Pose {
    let (dx, dy) = displacement_by(scene, pose.heading, m);
    Pose {
        x: pose.x + dx,
        y: pose.y + dy,
        heading: pose.heading.wrapping_add(m.turn),
    }
}

/// The pose after action `a`.
#[inline(always)]
pub fn step(scene: &Scene, pose: Pose, a: u32) -> Pose {
    step_by(scene, pose, &Move::of(scene.params, a))
}

/// The pose before action `a` was applied: the exact inverse of [`step`].
#[inline(always)]
pub fn undo(scene: &Scene, pose: Pose, a: u32) -> Pose {
    let heading = pose
        .heading
        .wrapping_sub(scene.params.action_turn[a as usize]);
    let (dx, dy) = displacement(scene, heading, a);
    Pose {
        x: pose.x - dx,
        y: pose.y - dy,
        heading,
    }
}

/// How a disc of radius `r` at `(x, y)` meets one edge of a convex polygon: [`EDGE_TOUCH`]
/// when it overlaps the edge's start vertex or the edge within its span, [`EDGE_OUTSIDE`] when
/// its centre lies outside the edge's line, [`EDGE_INSIDE`] otherwise.
#[inline(always)]
pub fn edge_contact(e: &Edge, x: i32, y: i32, r: i32) -> u32 {
    let rx = x - e.ax;
    let ry = y - e.ay;
    if mul_wide(rx, rx) + mul_wide(ry, ry) < mul_wide(r, r) {
        return EDGE_TOUCH;
    }
    let s = ((mul_wide(e.nx, rx) + mul_wide(e.ny, ry)) >> 30) as i32;
    if s <= 0 {
        return EDGE_INSIDE;
    }
    if s < r {
        let along = mul_wide(rx, e.ex) + mul_wide(ry, e.ey);
        if along >= 0 && along <= mul_wide(e.ex, e.ex) + mul_wide(e.ey, e.ey) {
            return EDGE_TOUCH;
        }
    }
    EDGE_OUTSIDE
}

/// Whether a disc of radius `r` at `(x, y)` overlaps a convex polygon: an edge or a vertex
/// lies closer than `r`, or the centre is inside.
#[inline(always)]
pub fn disc_meets_polygon(scene: &Scene, o: &Obstacle, x: i32, y: i32, r: i32) -> bool {
    let mut touch = false;
    let mut outside = false;
    for k in 0..o.edge_count {
        let contact = edge_contact(&scene.edges[(o.first_edge + k) as usize], x, y, r);
        touch |= contact == EDGE_TOUCH;
        outside |= contact == EDGE_OUTSIDE;
    }
    touch || !outside
}

/// Whether a disc of radius `r` at `(x, y)` overlaps a circle.
#[inline(always)]
pub fn disc_meets_circle(o: &Obstacle, x: i32, y: i32, r: i32) -> bool {
    let cx = x - o.cx;
    let cy = y - o.cy;
    let reach = o.radius + r;
    mul_wide(cx, cx) + mul_wide(cy, cy) < mul_wide(reach, reach)
}

/// Whether a disc of radius `r` at `(x, y)` overlaps an obstacle.
#[inline(always)]
pub fn disc_meets_obstacle(scene: &Scene, o: &Obstacle, x: i32, y: i32, r: i32) -> bool {
    if o.kind == OBSTACLE_CIRCLE {
        disc_meets_circle(o, x, y, r)
    } else {
        disc_meets_polygon(scene, o, x, y, r)
    }
}

/// Whether the robot at `(x, y)` would overlap a wall or an obstacle, with the movers where
/// `places` puts them (with `MOVERS`: [`offset_of`]): its centre closer than `radius` to one. The circles are tested in the
/// first loop, and the polygons in reach are collected and tested in a second, as the shader
/// does.
#[inline(always)]
pub fn collides<const MOVERS: bool>(scene: &Scene, places: &Places, x: i32, y: i32) -> bool {
    let r = scene.params.radius;
    let w = scene.world;
    if x < r || y < r || x > w.width - r || y > w.height - r {
        return true;
    }
    let mut polygons = EMPTY;
    for (i, o) in scene.obstacles.iter().enumerate() {
        let (ox, oy) = offset_of::<MOVERS>(places, o);
        if box_near(o, x - ox, y - oy, r) {
            if o.kind != OBSTACLE_CIRCLE {
                polygons = with_member(polygons, i as u32);
            } else if disc_meets_circle(o, x - ox, y - oy, r) {
                return true;
            }
        }
    }
    for word in 0..SET_WORDS {
        let mut bits = polygons[word as usize];
        while bits != 0 {
            let i = take_member(&mut bits, word);
            let o = &scene.obstacles[i as usize];
            let (ox, oy) = offset_of::<MOVERS>(places, o);
            if disc_meets_polygon(scene, o, x - ox, y - oy, r) {
                return true;
            }
        }
    }
    false
}
