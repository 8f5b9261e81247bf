//! Many robots in one world, stepped in lockstep (twin of `shaders/robots.wgsl`).
//!
//! The robots of a world are consecutive instances (`Instance::robot` and `robots`). Each is a
//! disc of the run's radius in the others' sonar and in their moves. A step of the world runs
//! these phases for every robot, in this order, each phase for all robots before the next (on
//! the GPU the robots are lanes of one workgroup, with a barrier between phases):
//!
//! 1. **Trials.** When no robot of the world is in a trial, each that is not done begins its
//!    next one: all the world's robots start their trials together.
//! 2. **Sense.** A robot in its trial whose readings are stale senses, the others where they
//!    stand.
//! 3. **Judge.** A robot whose move awaits its evaluation is judged.
//! 4. **Turns.** In robot order, each punished robot learns (into the world's one memory, with
//!    `shared_memory`) and retreats: its retreat stops before a pose that would overlap another
//!    robot where it then stands.
//! 5. **Sense again.** A robot that retreated senses at its new pose.
//! 6. **Decide.** A robot in its trial that has reached its target ends it (and, with
//!    `arrived = "leave"`, leaves the world); one out of decisions ends it; any other chooses
//!    an action and proposes its move, tested against the walls, the obstacles and the movers.
//! 7. **Resolve.** In robot order, a proposed move is refused when it would overlap another
//!    robot where it stood before the moves, or where a robot of lower index has moved to. A
//!    refused move is a contact: counted in `contacts`, punished as a collision.
//!
//! One robot alone in its world runs [`super::trial::advance`], the same rules without the
//! others: a world of one robot stepped here gives its records bit for bit.

use super::heat::Heat;
use super::trial::{
    apply_move, begin_trial, end_trial, judge, learn_and_retreat, propose_move, sense_among,
    Policy, Proposal,
};
use super::Scene;
use crate::fixed::mul_wide;
use crate::layout::{
    Instance, Obstacle, State, TraceEntry, TrialRecord, MAX_ROBOTS, NO_ACTION, OBSTACLE_CIRCLE,
    OUTCOME_REACHED, OUTCOME_TIMEOUT, PARAM_ARRIVED_LEAVE, PARAM_SHARED_MEMORY, PENDING,
    STATE_DONE, STATE_GONE, STATE_IN_TRIAL, STATE_SENSED,
};
use bytemuck::Zeroable;

/// The robots of a world where they stand, as one of them meets them: its sonar's bodies and
/// its moves' obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bodies {
    /// Each robot's position, in robot order.
    pub x: [i32; MAX_ROBOTS],
    pub y: [i32; MAX_ROBOTS],
    /// Bit `j`: robot `j` is in the world (it has not left it).
    pub present: u32,
    /// The robots of the world.
    pub count: u32,
    /// The robot that meets them, whose own body is not among them.
    pub me: u32,
}

/// No other robot: a robot alone in its world.
pub const NOBODY: Bodies = Bodies {
    x: [0; MAX_ROBOTS],
    y: [0; MAX_ROBOTS],
    present: 0,
    count: 0,
    me: 0,
};

impl Bodies {
    /// Whether robot `j` is another robot in the world.
    #[inline(always)]
    pub fn meets(&self, j: u32) -> bool {
        j != self.me && self.present & (1 << j) != 0
    }

    /// Robot `j`'s body as a circle obstacle of radius `r`, with its box.
    #[inline(always)]
    pub fn body(&self, j: u32, r: i32) -> Obstacle {
        let (cx, cy) = (self.x[j as usize], self.y[j as usize]);
        Obstacle {
            kind: OBSTACLE_CIRCLE,
            radius: r,
            cx,
            cy,
            min_x: cx - r,
            min_y: cy - r,
            max_x: cx + r,
            max_y: cy + r,
            ..Obstacle::zeroed()
        }
    }

    /// Whether a robot of radius `r` at `(x, y)` would overlap another robot.
    #[inline(always)]
    pub fn overlap(&self, x: i32, y: i32, r: i32) -> bool {
        let mut hit = false;
        for j in 0..self.count {
            if self.meets(j) {
                hit = hit || discs_meet(x, y, self.x[j as usize], self.y[j as usize], r);
            }
        }
        hit
    }
}

/// Whether two robots of radius `r` at `(ax, ay)` and `(bx, by)` overlap: their centres closer
/// than `2 r`.
#[inline(always)]
pub fn discs_meet(ax: i32, ay: i32, bx: i32, by: i32, r: i32) -> bool {
    let dx = ax - bx;
    let dy = ay - by;
    let reach = 2 * r;
    mul_wide(dx, dx) + mul_wide(dy, dy) < mul_wide(reach, reach)
}

/// The moves the robots of a world propose in one step: where each would go (`moving` bit
/// `j`: robot `j` proposes a move that meets no wall, obstacle or mover).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Moves {
    pub x: [i32; MAX_ROBOTS],
    pub y: [i32; MAX_ROBOTS],
    pub moving: u32,
}

/// The proposed moves of robots `0..=upto` that are accepted (bit `j`: robot `j`'s), resolved
/// in robot order: each is refused when it would overlap another robot where `at` has it
/// before the moves, or where an accepted move of a robot of lower index takes it. A robot's
/// bit does not depend on `upto`: the shader's lanes resolve up to their own robot.
#[inline(always)]
pub fn resolve(at: &Bodies, moves: &Moves, upto: u32, r: i32) -> u32 {
    let mut accepted = 0u32;
    for j in 0..=upto {
        if moves.moving & (1 << j) == 0 {
            continue;
        }
        let (x, y) = (moves.x[j as usize], moves.y[j as usize]);
        let mut free = true;
        for k in 0..at.count {
            if k == j || at.present & (1 << k) == 0 {
                continue;
            }
            free = free && !discs_meet(x, y, at.x[k as usize], at.y[k as usize], r);
            if accepted & (1 << k) != 0 {
                free = free && !discs_meet(x, y, moves.x[k as usize], moves.y[k as usize], r);
            }
        }
        if free {
            accepted |= 1 << j;
        }
    }
    accepted
}

/// Whether robot `me`'s proposed move is accepted ([`resolve`]).
#[inline(always)]
pub fn accepted(at: &Bodies, moves: &Moves, me: u32, r: i32) -> bool {
    resolve(at, moves, me, r) & (1 << me) != 0
}

/// The world's robots where they stand, as robot `me` meets them.
fn bodies(states: &[State], me: usize) -> Bodies {
    let mut b = Bodies {
        count: states.len() as u32,
        me: me as u32,
        ..NOBODY
    };
    for (j, s) in states.iter().enumerate() {
        b.x[j] = s.x;
        b.y[j] = s.y;
        if s.flags & STATE_GONE == 0 {
            b.present |= 1 << j;
        }
    }
    b
}

/// What one call steps: a world's robots, each with its scene, instance, records and trace.
pub struct Group<'a, 'r> {
    pub scenes: &'a [Scene<'a>],
    pub instances: &'a [Instance],
    pub states: &'r mut [State],
    /// `stride` records per robot, robot after robot.
    pub records: &'r mut [TrialRecord],
    pub stride: usize,
    /// Each robot's trace, when traced.
    pub traces: &'r mut [Option<Vec<TraceEntry>>],
    pub heat: Option<&'a Heat<'a>>,
    /// Each robot's policy.
    pub policies: &'a [Policy],
}

/// Phase 1: when no robot of the world is in a trial, each that is not done begins its next.
fn begin_trials(g: &mut Group) {
    let any_in_trial = g.states.iter().any(|s| s.flags & STATE_IN_TRIAL != 0);
    if any_in_trial {
        return;
    }
    for (scene, state) in g.scenes.iter().zip(g.states.iter_mut()) {
        if state.flags & STATE_DONE == 0 {
            begin_trial(scene, state);
        }
    }
}

/// Phases 2 and 5: each robot in its trial whose readings are stale senses.
fn sense_stale(g: &mut Group) {
    let at = bodies(g.states, 0);
    for (i, state) in g.states.iter_mut().enumerate() {
        if state.flags & STATE_IN_TRIAL != 0 && state.flags & STATE_SENSED == 0 {
            let others = Bodies { me: i as u32, ..at };
            sense_among(&g.scenes[i], g.instances[i].seed, state, &others);
        }
    }
}

/// Phases 3 and 4: each robot judges its pending move; then, in robot order, each punished
/// robot learns (into the world's memory when it is shared) and retreats among the others.
fn judge_and_learn(g: &mut Group) {
    let mut lessons = [0u32; MAX_ROBOTS];
    for (i, state) in g.states.iter_mut().enumerate() {
        if state.flags & STATE_IN_TRIAL != 0 && state.pending & PENDING != 0 {
            lessons[i] = judge(&g.scenes[i], state, g.traces[i].as_mut());
        }
    }
    let shared = g.scenes[0].params.flags & PARAM_SHARED_MEMORY != 0;
    let (mut w, mut slots) = (g.states[0].w, g.states[0].slots);
    for (i, &lesson) in lessons.iter().enumerate().take(g.states.len()) {
        if lesson == 0 {
            continue;
        }
        let others = bodies(g.states, i);
        let state = &mut g.states[i];
        if shared {
            state.w = w;
            state.slots = slots;
        }
        let (scene, instance) = (&g.scenes[i], &g.instances[i]);
        learn_and_retreat::<true>(scene, instance, state, g.policies[i], lesson, &others);
        if shared {
            w = state.w;
            slots = state.slots;
        }
    }
    if shared {
        for state in g.states.iter_mut() {
            state.w = w;
            state.slots = slots;
        }
    }
}

/// Phases 6 and 7: each robot in its trial with fresh readings ends its trial or proposes its
/// move; the moves are resolved in robot order and applied.
fn decide_and_move(g: &mut Group, actions: &mut [u32]) {
    let n = g.states.len();
    let mut proposals: [Option<Proposal>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut moves = Moves {
        x: [0; MAX_ROBOTS],
        y: [0; MAX_ROBOTS],
        moving: 0,
    };
    for i in 0..n {
        let scene = &g.scenes[i];
        let p = scene.params;
        let state = &mut g.states[i];
        if state.flags & STATE_IN_TRIAL == 0 || state.flags & STATE_SENSED == 0 {
            continue;
        }
        let records = &mut g.records[i * g.stride..(i + 1) * g.stride];
        if state.distance < p.target_radius {
            end_trial(scene, state, OUTCOME_REACHED, records);
            if p.flags & PARAM_ARRIVED_LEAVE != 0 {
                state.flags |= STATE_GONE;
            }
        } else if state.decision >= p.max_decisions {
            end_trial(scene, state, OUTCOME_TIMEOUT, records);
        } else if g.policies[i] != Policy::Recall && actions[i] == NO_ACTION {
            // The agent's action is spent: the next decision waits for the next call.
        } else {
            let seed = g.instances[i].seed;
            let proposal = propose_move(scene, seed, state, g.heat, g.policies[i], actions[i]);
            actions[i] = NO_ACTION;
            if !proposal.collided {
                moves.x[i] = proposal.after.x;
                moves.y[i] = proposal.after.y;
                moves.moving |= 1 << i;
            }
            proposals[i] = Some(proposal);
        }
    }
    // Every robot of a world has the run's radius; the moves are resolved once for all.
    let at = bodies(g.states, 0);
    let free = resolve(&at, &moves, n as u32 - 1, g.scenes[0].params.radius);
    for (i, proposal) in proposals.into_iter().enumerate().take(n) {
        let Some(proposal) = proposal else {
            continue;
        };
        let contact = !proposal.collided && free & (1 << i) == 0;
        let (scene, instance) = (&g.scenes[i], &g.instances[i]);
        apply_move(scene, instance, &mut g.states[i], g.heat, proposal, contact);
    }
}

/// Steps a world's robots together for at most `budget` steps, each step one decision of
/// every robot in its trial (see the module's phases). Under an agent's policies each robot
/// makes at most the one decision its action asks for, and the world stops where the next
/// would begin. Returns the steps made.
pub fn advance_group(g: &mut Group, budget: u32) -> u32 {
    let n = g.states.len();
    // Arrays on the stack, of the most robots a world holds: a step allocates nothing.
    let mut actions = [NO_ACTION; MAX_ROBOTS];
    for (a, p) in actions.iter_mut().zip(g.policies) {
        if let Policy::External { action, .. } = p {
            *a = *action;
        }
    }
    let external = g.policies.iter().any(|p| *p != Policy::Recall);
    let mut before = [State::zeroed(); MAX_ROBOTS];
    let mut made = 0u32;
    while made != budget && g.states.iter().any(|s| s.flags & STATE_DONE == 0) {
        if external {
            before[..n].copy_from_slice(g.states);
        }
        begin_trials(g);
        sense_stale(g);
        judge_and_learn(g);
        sense_stale(g);
        decide_and_move(g, &mut actions[..n]);
        made += 1;
        // Under an agent, a step that changes nothing waits for the next actions (the shader
        // runs such steps to the end of its budget).
        if external && before[..n] == *g.states {
            break;
        }
    }
    made
}
