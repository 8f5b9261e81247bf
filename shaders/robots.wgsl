// Many robots in one world, stepped in lockstep. Twin of crates/kernel/src/cpu/robots.rs, phase
// for phase: the robots of a world are lanes of one workgroup (the lane table `lanes`), their
// bodies in workgroup memory, and a barrier parts each phase from the next.

// Each lane's robot where it stands: its position and whether it is in the world.
var<workgroup> BODY_X: array<i32, 64>;
var<workgroup> BODY_Y: array<i32, 64>;
var<workgroup> BODY_IN: array<u32, 64>;
// Each lane's state flags at the step's start (phase 1).
var<workgroup> FLAGS: array<u32, 64>;
// Each lane's proposed move (phase 6): where it leads, and whether it meets no obstacle.
var<workgroup> TO_X: array<i32, 64>;
var<workgroup> TO_Y: array<i32, 64>;
var<workgroup> MOVING: array<u32, 64>;
// With shared_memory, each world's one memory, at the lane of its robot 0.
var<workgroup> MEMORY_W: array<array<i32, 21>, 64>;
var<workgroup> MEMORY_SLOTS: array<u32, 64>;

// This lane's robot in its world, the world's robots, and the lane of its robot 0.
var<private> ME: u32;
var<private> MATES: u32;
var<private> BASE: u32;
// This lane's index in the workgroup, and whether it holds an instance.
var<private> LANE: u32;
var<private> ACTIVE: bool;

// Whether robot j of this lane's world is another robot in the world.
fn meets(j: u32) -> bool {
    return j != ME && BODY_IN[BASE + j] != 0u;
}

// Robot j's body as a circle obstacle of the robot's radius, with its box.
fn body(j: u32) -> Obstacle {
    let cx = BODY_X[BASE + j];
    let cy = BODY_Y[BASE + j];
    let r = P.radius;
    return Obstacle(OBSTACLE_CIRCLE, 0u, 0u, r, cx, cy, 0u, 0u, cx - r, cy - r, cx + r, cy + r);
}

// Whether two robots of radius r at (ax, ay) and (bx, by) overlap.
fn discs_meet(ax: i32, ay: i32, bx: i32, by: i32, r: i32) -> bool {
    let dx = ax - bx;
    let dy = ay - by;
    let reach = 2 * r;
    return lt64(add64(mul_wide(dx, dx), mul_wide(dy, dy)), mul_wide(reach, reach));
}

// Whether a robot of radius r at (x, y) would overlap another robot of this lane's world.
fn overlap(x: i32, y: i32, r: i32) -> bool {
    var hit = false;
    for (var j = 0u; j < MATES; j = j + 1u) {
        if (meets(j)) {
            hit = hit || discs_meet(x, y, BODY_X[BASE + j], BODY_Y[BASE + j], r);
        }
    }
    return hit;
}

// The proposed moves of robots 0..=upto of this lane's world that are accepted (bit j), resolved
// in robot order: each is refused when it would overlap another robot where it stood before the
// moves, or where an accepted move of a robot of lower index takes it.
fn resolve(upto: u32) -> u32 {
    let r = P.radius;
    var ok = 0u;
    for (var j = 0u; j <= upto; j = j + 1u) {
        if (MOVING[BASE + j] == 0u) {
            continue;
        }
        let x = TO_X[BASE + j];
        let y = TO_Y[BASE + j];
        var free = true;
        for (var k = 0u; k < MATES; k = k + 1u) {
            if (k == j || BODY_IN[BASE + k] == 0u) {
                continue;
            }
            free = free && !discs_meet(x, y, BODY_X[BASE + k], BODY_Y[BASE + k], r);
            if ((ok & (1u << k)) != 0u) {
                free = free && !discs_meet(x, y, TO_X[BASE + k], TO_Y[BASE + k], r);
            }
        }
        if (free) {
            ok = ok | (1u << j);
        }
    }
    return ok;
}

// Whether this lane's proposed move is accepted: its robot's bit of resolve(ME).
fn accepted() -> bool {
    return (resolve(ME) & (1u << ME)) != 0u;
}

// Writes this lane's body where the others read it.
fn publish() {
    BODY_X[LANE] = S.x;
    BODY_Y[LANE] = S.y;
    BODY_IN[LANE] = select(0u, 1u, ACTIVE && (S.flags & STATE_GONE) == 0u);
}

fn shared_memory() -> bool {
    return ACTIVE && (P.flags & PARAM_SHARED_MEMORY) != 0u;
}

// A lane in its trial whose readings are stale senses (phases 2 and 5).
fn sense_stale() {
    if (ACTIVE && (S.flags & STATE_IN_TRIAL) != 0u && (S.flags & STATE_SENSED) == 0u) {
        sense_here();
    }
}

// Phase 1: when no robot of the world is in a trial, each that is not done begins its next.
fn begin_trials() {
    var any_in_trial = false;
    for (var j = 0u; j < MATES; j = j + 1u) {
        any_in_trial = any_in_trial || (FLAGS[BASE + j] & STATE_IN_TRIAL) != 0u;
    }
    if (!any_in_trial && (S.flags & STATE_DONE) == 0u) {
        begin_trial();
    }
}

// Phase 6 for this lane: end its trial, or propose its move (written for phase 7). Returns
// whether it proposed one, and the proposal in `proposal`.
fn decide(index: u32, action: ptr<function, u32>, proposal: ptr<function, Proposal>) -> bool {
    MOVING[LANE] = 0u;
    if (!ACTIVE || (S.flags & STATE_IN_TRIAL) == 0u || (S.flags & STATE_SENSED) == 0u) {
        return false;
    }
    if (S.distance < P.target_radius) {
        end_trial(index, OUTCOME_REACHED);
        if ((P.flags & PARAM_ARRIVED_LEAVE) != 0u) {
            S.flags = S.flags | STATE_GONE;
        }
        return false;
    }
    if (S.decision >= P.max_decisions) {
        end_trial(index, OUTCOME_TIMEOUT);
        return false;
    }
    if (EXTERNAL && *action == NO_ACTION) {
        // The agent's action is spent: the next decision waits for the next dispatch.
        return false;
    }
    *proposal = propose_move(*action);
    *action = NO_ACTION;
    if (!(*proposal).collided) {
        TO_X[LANE] = (*proposal).after.x;
        TO_Y[LANE] = (*proposal).after.y;
        MOVING[LANE] = 1u;
    }
    return true;
}

// Steps the worlds of the workgroup's lanes for `dispatch.budget` steps, every robot of a world
// one decision a step (crates/kernel/src/cpu/robots.rs has the phases).
@compute @workgroup_size(64)
fn advance_robots(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    LANE = lid;
    let index = lanes[id.x];
    ACTIVE = index != NO_LANE;
    var action = NO_ACTION;
    if (ACTIVE) {
        SELF = index;
        S = states[index].core;
        INST = instances[index];
        P = params[INST.params];
        load_world();
        ME = INST.robot;
        MATES = INST.robots;
        BASE = lid - INST.robot;
        if (EXTERNAL) {
            action = actions[index];
        }
        if (ME == 0u) {
            MEMORY_W[lid] = S.w;
            MEMORY_SLOTS[lid] = S.slots;
        }
    }
    for (var k = 0u; k < dispatch.budget; k = k + 1u) {
        // 1. Trials.
        FLAGS[lid] = select(STATE_DONE, S.flags, ACTIVE);
        workgroupBarrier();
        if (ACTIVE) {
            begin_trials();
        }
        publish();
        workgroupBarrier();
        // 2. Sense.
        sense_stale();
        workgroupBarrier();
        // 3. Judge.
        var lesson = 0u;
        if (ACTIVE && (S.flags & STATE_IN_TRIAL) != 0u && (S.pending & PENDING) != 0u) {
            lesson = judge();
        }
        // 4. Turns, in robot order.
        for (var turn = 0u; turn < dispatch.turns; turn = turn + 1u) {
            if (ACTIVE && ME == turn && lesson != 0u) {
                if (shared_memory()) {
                    S.w = MEMORY_W[BASE];
                    S.slots = MEMORY_SLOTS[BASE];
                }
                learn_and_retreat(lesson);
                if (shared_memory()) {
                    MEMORY_W[BASE] = S.w;
                    MEMORY_SLOTS[BASE] = S.slots;
                }
                publish();
            }
            workgroupBarrier();
        }
        if (shared_memory()) {
            S.w = MEMORY_W[BASE];
            S.slots = MEMORY_SLOTS[BASE];
        }
        // 5. Sense again.
        sense_stale();
        // 6. Decide.
        var proposal: Proposal;
        let proposed = decide(index, &action, &proposal);
        workgroupBarrier();
        // 7. Resolve, then move.
        var contact = false;
        if (proposed && !proposal.collided) {
            contact = !accepted();
        }
        workgroupBarrier();
        if (proposed) {
            apply_move(proposal, contact);
        }
        publish();
    }
    if (ACTIVE) {
        states[index].core = S;
        if (EXTERNAL) {
            write_sight(index);
        }
        if ((S.flags & STATE_DONE) == 0u) {
            atomicAdd(&status.unfinished, 1u);
        }
    }
}
