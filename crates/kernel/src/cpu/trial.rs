//! Trials, decision by decision: sense, act, evaluate, and on a punishment reveal, memorise and
//! retreat (twin of `shaders/trial.wgsl`).
//!
//! [`advance`] resumes an instance from its [`State`] and runs at most a given number of steps,
//! as one GPU dispatch does. A decision spans two steps' halves: `start_decision` recalls and
//! moves; the next step senses the new pose once and `finish_decision` evaluates the move with
//! those readings, which then serve the next decision too. So the sonar runs at one place only,
//! which keeps the shader small.
//!
//! The [`Policy`] says where each decision's action comes from (the pipeline constants
//! `EXTERNAL` and `EXTERNAL_RETREAT` on the GPU): the memory's recall, as in the paper, or an
//! agent's action, one per call of [`advance`]. Under an agent the memory is neither recalled
//! nor taught, and the retreat runs only when the policy asks for it.

use super::heat::Heat;
use super::kinematics::{collides, step_by, Pose};
use super::learning::{
    evaluate, log_push, retreat_among, rotational_difference, target_distance, Evaluation,
};
use super::memory::{build_weights, memorise, memory_code, recall, slot_action, with_slot};
use super::movers::{place_movers, STILL};
use super::robots::{Bodies, NOBODY};
use super::situation::{canonical_slot, encode, X_TL, X_TR};
use super::sonar::{sense, sense_bodies, NoiseKey};
use super::Scene;
use crate::layout::{
    Counts, FixedParams, Instance, Move, State, TraceEntry, TrialRecord, AGENT_MOVE, INIT_RANDOM,
    KIND_OBSTACLE, KIND_REWARD, KIND_STALL, KIND_TARGET, NO_ACTION, OUTCOME_REACHED,
    OUTCOME_TIMEOUT, PARAM_LEARN, PARAM_REVEAL_FIRST_PUNISHMENT, PENDING, PENDING_ACTION_MASK,
    PENDING_ACTION_SHIFT, PENDING_COLLIDED, PENDING_FIRED, PENDING_KNOWN, PENDING_SITUATION_MASK,
    PENDING_SITUATION_SHIFT, PENDING_SLOT_MASK, PENDING_SLOT_SHIFT, STATE_DONE, STATE_GONE,
    STATE_IN_TRIAL, STATE_MEMORY_BUILT, STATE_SENSED, STATE_STALL_STARTED, STATE_TARGET_KNOWN,
};
use crate::rng::draw;
use bytemuck::Zeroable;

/// Where a decision's action comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// The memory's recall, taught by every punishment: the model itself.
    Recall,
    /// An agent's: `action` (0..4, SPEC section 4's order, or [`AGENT_MOVE`] for the move
    /// `mv` of the agent's own wheel speeds) for the next decision, or [`NO_ACTION`] to stop
    /// where the next decision would begin. A punishment retreats only when `retreat` is set.
    External {
        action: u32,
        retreat: bool,
        mv: Move,
    },
}

impl Policy {
    fn external(self) -> bool {
        matches!(self, Policy::External { .. })
    }

    /// The move of action `a` (one of the four, or the agent's own).
    #[inline(always)]
    fn move_of(self, p: &FixedParams, a: u32) -> Move {
        match self {
            Policy::External { mv, .. } if a == AGENT_MOVE => mv,
            _ => Move::of(p, a),
        }
    }
}

/// The initial slot table: drawn from stream 0 (slot n from counter n), or fixed.
pub fn initial_slots(scene: &Scene, seed: u32) -> u32 {
    let p = scene.params;
    if p.init_rule != INIT_RANDOM {
        return p.init_code;
    }
    let mut slots = 0u32;
    for n in 0..8 {
        slots = with_slot(slots, n, draw(seed, 0, n) % 4);
    }
    slots
}

/// Builds the initial memory, once, before trial 1 (the shader's `init` entry point).
pub fn build_memory(scene: &Scene, instance: &Instance, state: &mut State) {
    state.slots = initial_slots(scene, instance.seed);
    state.w = build_weights(state.slots);
    state.flags |= STATE_MEMORY_BUILT;
}

/// The shader's `init` entry point: builds the memory of an instance that has none yet (a
/// fresh one, or one a session has just reset), and leaves a built one as it is.
pub fn init(scene: &Scene, instance: &Instance, state: &mut State) {
    if state.flags & STATE_MEMORY_BUILT != 0 {
        return;
    }
    build_memory(scene, instance, state);
}

/// Puts the robot at the start with the trial's counters cleared.
pub fn begin_trial(scene: &Scene, state: &mut State) {
    let w = scene.world;
    let p = scene.params;
    state.x = w.start_x;
    state.y = w.start_y;
    state.heading = w.start_heading;
    state.decision = 0;
    state.rng_counter = 0;
    state.log_head = 0;
    state.log_len = 0;
    state.best_distance = 0;
    state.last_improvement = 0;
    state.counts = Counts::zeroed();
    state.contacts = 0;
    state.pending = 0;
    state.flags &= !(STATE_SENSED | STATE_STALL_STARTED | STATE_GONE);
    if state.trial > 0 || p.flags & PARAM_REVEAL_FIRST_PUNISHMENT == 0 {
        state.flags |= STATE_TARGET_KNOWN;
    }
    state.flags |= STATE_IN_TRIAL;
}

/// The world's clock when the robot senses: the decisions made in the trial, the one whose
/// move awaits its evaluation included. The movers stand where they are at this decision.
#[inline(always)]
fn clock(state: &State) -> u32 {
    state.decision + (state.pending & PENDING)
}

/// Takes the readings, distance and rotational difference at the current pose, the movers
/// where they are at the world's clock and the world's other robots where `bodies` has them.
/// A world without movers senses without them, as the shader's pipeline constant `MOVERS`
/// folds them out of a batch that has none; a robot alone, without the others.
pub fn sense_among(scene: &Scene, seed: u32, state: &mut State, bodies: &Bodies) {
    let noise = NoiseKey::new(seed, state.trial, state.decision, state.rng_counter);
    let (x, y, heading) = (state.x, state.y, state.heading);
    state.readings = match (scene.movers.is_empty(), bodies.count > 1) {
        (true, false) => sense::<false>(scene, &STILL, x, y, heading, noise),
        (true, true) => sense_bodies::<false, true>(scene, &STILL, bodies, x, y, heading, noise),
        (false, others) => {
            let reach = scene.params.radius + scene.params.sensor_range;
            let places = place_movers(scene, clock(state), x, y, reach);
            if others {
                sense_bodies::<true, true>(scene, &places, bodies, x, y, heading, noise)
            } else {
                sense::<true>(scene, &places, x, y, heading, noise)
            }
        }
    };
    state.distance = target_distance(scene, state.x, state.y);
    state.rd = rotational_difference(scene, state.x, state.y, state.heading);
    state.flags |= STATE_SENSED;
}

/// [`sense_among`] a robot alone in its world.
fn sense_here(scene: &Scene, seed: u32, state: &mut State) {
    sense_among(scene, seed, state, &NOBODY);
}

/// Writes the current trial's record and moves on to the next trial, or to done.
pub fn end_trial(scene: &Scene, state: &mut State, outcome: u32, records: &mut [TrialRecord]) {
    records[state.trial as usize] = TrialRecord {
        outcome,
        decisions: state.decision,
        counts: state.counts,
        final_distance: state.distance,
        memory_code: memory_code(state, scene.params),
        contacts: state.contacts,
        _pad: [0; 2],
    };
    state.trial += 1;
    state.flags &= !STATE_IN_TRIAL;
    if state.trial >= scene.params.trials {
        state.flags |= STATE_DONE;
    }
}

/// The fields of `State::pending` beside its bits: the action, the canonical slot and the
/// situation with the target known.
/// An agent's own move ([`AGENT_MOVE`]) keeps the action field's 2 bits: 0.
#[inline(always)]
fn pending_fields(a: u32, slot: u32, x_known: u32) -> u32 {
    (a & PENDING_ACTION_MASK) << PENDING_ACTION_SHIFT
        | slot << PENDING_SLOT_SHIFT
        | x_known << PENDING_SITUATION_SHIFT
}

#[inline(always)]
fn pending_action(pending: u32) -> u32 {
    (pending >> PENDING_ACTION_SHIFT) & PENDING_ACTION_MASK
}

#[inline(always)]
fn pending_slot(pending: u32) -> u32 {
    (pending >> PENDING_SLOT_SHIFT) & PENDING_SLOT_MASK
}

#[inline(always)]
fn pending_situation(pending: u32) -> u32 {
    (pending >> PENDING_SITUATION_SHIFT) & PENDING_SITUATION_MASK
}

/// A decision's move before it is made: the action, where it leads, the pending decision's
/// bits, whether it meets a wall, an obstacle or a mover, and the path it adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Proposal {
    pub a: u32,
    pub after: Pose,
    pub pending: u32,
    pub collided: bool,
    pub path: i32,
}

/// The first half of a decision, up to its move: recall an action for what was sensed, and
/// test where it leads.
pub fn propose_move(
    scene: &Scene,
    seed: u32,
    state: &mut State,
    heat: Option<&Heat>,
    policy: Policy,
    action: u32,
) -> Proposal {
    if let Some(heat) = heat.filter(|h| h.swarm.is_some()) {
        heat.sample(seed, state);
    }
    let p = scene.params;
    let range = p.sensor_range;
    let readings = state.readings;
    let known = state.flags & STATE_TARGET_KNOWN != 0;
    let x = encode(&readings, range, state.rd, known);
    let slot = canonical_slot(&readings, range, state.rd);
    let mut a = action;
    if !policy.external() {
        a = recall(&state.w, x, p.tie_rule, slot_action(state.slots, slot));
    }
    let before = Pose {
        x: state.x,
        y: state.y,
        heading: state.heading,
    };
    let m = policy.move_of(p, a);
    let after = step_by(scene, before, &m);
    let mut pending = PENDING | pending_fields(a, slot, encode(&readings, range, state.rd, true));
    if known {
        pending |= PENDING_KNOWN;
    }
    if readings[0] < range || readings[1] < range || readings[2] < range {
        pending |= PENDING_FIRED;
    }
    state.pending_d0 = state.distance;
    state.pending_rd0 = state.rd;
    state.pending_x = before.x;
    state.pending_y = before.y;
    state.pending_heading = before.heading;
    // The move is tested against the movers where they are after it. A mover that comes onto
    // the robot collides with it so: the move is refused, and punished as a collision.
    let collided = if scene.movers.is_empty() {
        collides::<false>(scene, &STILL, after.x, after.y)
    } else {
        let places = place_movers(scene, state.decision + 1, after.x, after.y, p.radius);
        collides::<true>(scene, &places, after.x, after.y)
    };
    Proposal {
        a,
        after,
        pending,
        collided,
        path: m.path,
    }
}

/// The move of a decision: refused when it collided, or when it is a `contact` with another
/// robot (counted apart, punished alike); made otherwise.
pub fn apply_move(
    scene: &Scene,
    instance: &Instance,
    state: &mut State,
    heat: Option<&Heat>,
    proposal: Proposal,
    contact: bool,
) {
    let p = scene.params;
    let (a, after) = (proposal.a, proposal.after);
    let mut pending = proposal.pending;
    if proposal.collided || contact {
        pending |= PENDING_COLLIDED;
        if proposal.collided {
            state.counts.collisions += 1;
        } else {
            state.contacts += 1;
        }
        // The movers (and the other robots) have moved on: the readings at the move's end are
        // taken anew.
        if scene.world.mover_count != 0 || instance.robots > 1 {
            state.flags &= !STATE_SENSED;
        }
    } else {
        state.x = after.x;
        state.y = after.y;
        state.heading = after.heading;
        // An agent's own move is not logged: no retreat undoes it.
        if a != AGENT_MOVE {
            log_push(state, a);
        }
        if let Some(heat) = heat {
            heat.splat(instance.seed, state.trial, p.trials, state.x, state.y);
        }
        let (lo, carry) = state.counts.path_lo.overflowing_add(proposal.path as u32);
        state.counts.path_lo = lo;
        state.counts.path_hi += carry as u32;
        state.flags &= !STATE_SENSED;
    }
    state.pending = pending;
}

/// The first half of a decision: recall an action for what was sensed, and move.
fn start_decision(
    scene: &Scene,
    instance: &Instance,
    state: &mut State,
    heat: Option<&Heat>,
    policy: Policy,
    action: u32,
) {
    let proposal = propose_move(scene, instance.seed, state, heat, policy, action);
    apply_move(scene, instance, state, heat, proposal, false);
}

/// The second half's judgement: evaluate the move with the readings at its end, and count
/// what it was. Returns the lesson of a punishment, the decision's pending word (its slot and
/// situation), or 0 when it was not punished.
pub fn judge(scene: &Scene, state: &mut State, trace: Option<&mut Vec<TraceEntry>>) -> u32 {
    let decision = state.decision + 1;
    let pending = state.pending;
    let a = pending_action(pending);
    let x_known = pending_situation(pending);
    let known = pending & PENDING_KNOWN != 0;
    let collided = pending & PENDING_COLLIDED != 0;
    let ev = Evaluation {
        collided,
        nearest: state.readings[0]
            .min(state.readings[1])
            .min(state.readings[2]),
        fired_before: pending & PENDING_FIRED != 0,
        target_known: known,
        d0: state.pending_d0,
        d1: state.distance,
        rd0: state.pending_rd0,
        rd1: state.rd,
    };
    let kind = evaluate(scene, state, decision, &ev);
    if let Some(trace) = trace {
        trace.push(TraceEntry {
            trial: state.trial,
            decision,
            x: state.pending_x,
            y: state.pending_y,
            heading: state.pending_heading,
            action: a,
            distance: state.pending_d0,
            rd: state.pending_rd0,
            kind,
            collided: collided as u32,
            target_known: known as u32,
            situation: if known {
                x_known
            } else {
                x_known & !(X_TL | X_TR)
            },
        });
    }
    state.decision = decision;
    state.pending = 0;
    match kind {
        KIND_REWARD => {
            state.counts.rewards += 1;
            return 0;
        }
        KIND_OBSTACLE => state.counts.obstacle_punishments += 1,
        KIND_TARGET => state.counts.target_punishments += 1,
        KIND_STALL => state.counts.stall_punishments += 1,
        _ => return 0,
    }
    if state.counts.first_punishment == 0 {
        state.counts.first_punishment = decision;
    }
    state.flags |= STATE_TARGET_KNOWN;
    pending
}

/// The lesson of a punishment ([`judge`]'s): memorise (unless an agent acts) and retreat,
/// the retreat stopping short of the other robots `bodies` has.
pub fn learn_and_retreat<const BODIES: bool>(
    scene: &Scene,
    instance: &Instance,
    state: &mut State,
    policy: Policy,
    lesson: u32,
    bodies: &Bodies,
) {
    let p = scene.params;
    let learns = !policy.external() && p.flags & PARAM_LEARN != 0;
    if learns {
        let r = draw(instance.seed, state.trial + 1, state.rng_counter);
        state.rng_counter += 1;
        memorise(state, p, pending_situation(lesson), pending_slot(lesson), r);
    }
    let retreats = learns || matches!(policy, Policy::External { retreat: true, .. });
    if retreats && retreat_among::<BODIES>(scene, state, bodies) > 0 {
        state.counts.retreats += 1;
        state.flags &= !STATE_SENSED;
    }
}

/// The second half: evaluate the move with the readings at its end, and on a punishment
/// reveal the target, memorise and retreat.
fn finish_decision(
    scene: &Scene,
    instance: &Instance,
    state: &mut State,
    trace: Option<&mut Vec<TraceEntry>>,
    policy: Policy,
) {
    let lesson = judge(scene, state, trace);
    if lesson != 0 {
        learn_and_retreat::<false>(scene, instance, state, policy, lesson, &NOBODY);
    }
}

/// Runs instance `instance` from `state` (its memory built) for at most `budget` steps,
/// writing a record into `records[trial]` as each trial ends, the decisions into `trace` and
/// the moves into `heat` when given. Under an agent's [`Policy`] it makes at most the one
/// decision the policy's action asks for, and stops where the next would begin. Returns the
/// steps made.
#[allow(clippy::too_many_arguments)]
pub fn advance(
    scene: &Scene,
    instance: &Instance,
    state: &mut State,
    budget: u32,
    records: &mut [TrialRecord],
    mut trace: Option<&mut Vec<TraceEntry>>,
    heat: Option<&Heat>,
    policy: Policy,
) -> u32 {
    let p = scene.params;
    let mut made = 0u32;
    let mut action = NO_ACTION;
    if let Policy::External { action: a, .. } = policy {
        action = a;
    }
    while state.flags & STATE_DONE == 0 && made != budget {
        if state.flags & STATE_IN_TRIAL == 0 {
            begin_trial(scene, state);
        }
        if state.flags & STATE_SENSED == 0 {
            sense_here(scene, instance.seed, state);
        }
        if state.pending & PENDING != 0 {
            finish_decision(scene, instance, state, trace.as_deref_mut(), policy);
        }
        // After a retreat the pose has changed: the next step senses it first.
        if state.flags & STATE_SENSED != 0 {
            if state.distance < p.target_radius {
                end_trial(scene, state, OUTCOME_REACHED, records);
            } else if state.decision >= p.max_decisions {
                end_trial(scene, state, OUTCOME_TIMEOUT, records);
            } else if policy.external() && action == NO_ACTION {
                // The agent's action is spent: the next decision waits for the next call.
                break;
            } else {
                start_decision(scene, instance, state, heat, policy, action);
                action = NO_ACTION;
            }
        }
        made += 1;
    }
    made
}
