//! Learning: evaluating a move (obstacle, target and stall punishment, reward), the move log
//! and the retreat (twin of `shaders/learning.wgsl`).

use super::kinematics::{undo, Pose};
use super::robots::{Bodies, NOBODY};
use super::Scene;
use crate::fixed::{abs_turn, mul_wide};
use crate::layout::{
    State, KIND_NONE, KIND_OBSTACLE, KIND_REWARD, KIND_STALL, KIND_TARGET, LOG_MOVES,
    PARAM_OBSTACLE_PRIORITY, STATE_STALL_STARTED,
};

/// What the evaluation of one decision saw.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    pub collided: bool,
    /// The shortest post-move reading.
    pub nearest: i32,
    /// Whether any sensor fired before the move.
    pub fired_before: bool,
    pub target_known: bool,
    pub d0: i32,
    pub d1: i32,
    pub rd0: u32,
    pub rd1: u32,
}

/// Judges decision number `decision` (from 1) and updates the stall rule's state: returns a
/// `KIND_*`.
#[inline(always)]
pub fn evaluate(scene: &Scene, state: &mut State, decision: u32, ev: &Evaluation) -> u32 {
    let p = scene.params;
    let mut kind = KIND_NONE;
    if ev.collided || ev.nearest < p.punish_distance {
        kind = KIND_OBSTACLE;
    } else if ev.target_known && !(p.flags & PARAM_OBSTACLE_PRIORITY != 0 && ev.fired_before) {
        // |RD0| - |RD1| in units of 2^-31 turn, so that it fits an i32.
        let turned = (abs_turn(ev.rd0) >> 1) as i32 - (abs_turn(ev.rd1) >> 1) as i32;
        let progress = (ev.d0 - ev.d1) + (mul_wide(p.k_dir, turned) >> 31) as i32;
        if progress < p.progress_threshold {
            kind = KIND_TARGET;
        }
    }
    if p.stall_decisions > 0 && ev.target_known {
        let first = state.flags & STATE_STALL_STARTED == 0;
        if first || ev.d1 <= state.best_distance - p.stall_progress {
            state.flags |= STATE_STALL_STARTED;
            state.best_distance = ev.d1;
            state.last_improvement = decision;
        } else if decision - state.last_improvement > p.stall_decisions {
            state.last_improvement = decision;
            if kind == KIND_NONE {
                kind = KIND_STALL;
            }
        }
    }
    if kind == KIND_NONE && ev.target_known {
        kind = KIND_REWARD;
    }
    kind
}

/// Appends an applied move to the log, dropping the oldest when it is full.
#[inline(always)]
pub fn log_push(state: &mut State, a: u32) {
    let slot = state.log_head;
    let word = (slot / 16) as usize;
    let shift = 2 * (slot % 16);
    state.log[word] = (state.log[word] & !(3 << shift)) | a << shift;
    state.log_head = (slot + 1) % LOG_MOVES;
    if state.log_len < LOG_MOVES {
        state.log_len += 1;
    }
}

/// The newest logged move; the log must not be empty.
#[inline(always)]
pub fn log_top(state: &State) -> u32 {
    let slot = (state.log_head + LOG_MOVES - 1) % LOG_MOVES;
    (state.log[(slot / 16) as usize] >> (2 * (slot % 16))) & 3
}

/// Removes and returns the newest logged move; the log must not be empty.
#[inline(always)]
pub fn log_pop(state: &mut State) -> u32 {
    let a = log_top(state);
    state.log_head = (state.log_head + LOG_MOVES - 1) % LOG_MOVES;
    state.log_len -= 1;
    a
}

/// Walks back from the current pose, undoing logged moves newest first, until the path walked
/// back reaches `retreat_distance` (or `retreat_steps` moves are undone, when set). Returns the
/// number of moves undone.
#[inline(always)]
pub fn retreat(scene: &Scene, state: &mut State) -> u32 {
    retreat_among::<false>(scene, state, &NOBODY)
}

/// [`retreat`] among the world's other robots where `bodies` has them (with `BODIES`): the walk
/// stops before a pose that would overlap one.
#[inline(always)]
pub fn retreat_among<const BODIES: bool>(scene: &Scene, state: &mut State, bodies: &Bodies) -> u32 {
    let p = scene.params;
    let mut pose = Pose {
        x: state.x,
        y: state.y,
        heading: state.heading,
    };
    let mut undone = 0u32;
    let mut walked = 0i32;
    while state.log_len > 0 {
        if p.retreat_steps > 0 {
            if undone >= p.retreat_steps {
                break;
            }
        } else if walked >= p.retreat_distance {
            break;
        }
        let a = log_top(state);
        let back = undo(scene, pose, a);
        if BODIES && bodies.overlap(back.x, back.y, p.radius) {
            break;
        }
        log_pop(state);
        pose = back;
        walked += p.action_path[a as usize];
        undone += 1;
    }
    state.x = pose.x;
    state.y = pose.y;
    state.heading = pose.heading;
    undone
}

/// Distance from `(x, y)` to the target, in length units (floor of the exact value).
#[inline(always)]
pub fn target_distance(scene: &Scene, x: i32, y: i32) -> i32 {
    let dx = scene.world.target_x - x;
    let dy = scene.world.target_y - y;
    crate::fixed::isqrt((mul_wide(dx, dx) + mul_wide(dy, dy)) as u64) as i32
}

/// The rotational difference: the target's bearing minus the heading, wrapped.
#[inline(always)]
pub fn rotational_difference(scene: &Scene, x: i32, y: i32, heading: u32) -> u32 {
    let dx = scene.world.target_x - x;
    let dy = scene.world.target_y - y;
    crate::fixed::atan2_turn(scene.atan, dy, dx).wrapping_sub(heading)
}
