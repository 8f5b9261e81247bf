// Trials, decision by decision: sense, act, evaluate, and on a punishment reveal, memorise and
// retreat. Twin of crates/kernel/src/cpu/trial.rs. The entry point `advance` resumes each instance from its
// state and runs at most `dispatch.budget` steps (decisions or trial ends).

fn initial_slots(seed: u32) -> u32 {
    if (P.init_rule != INIT_RANDOM) {
        return P.init_code;
    }
    var slots = 0u;
    for (var n = 0u; n < 8u; n = n + 1u) {
        slots = with_slot(slots, n, draw(seed, 0u, n) % 4u);
    }
    return slots;
}

fn build_memory() {
    S.slots = initial_slots(INST.seed);
    S.w = build_weights(S.slots);
    S.flags = S.flags | STATE_MEMORY_BUILT;
}

// The fields of S.pending beside its bits: the action, the canonical slot and the situation
// with the target known.
// An agent's own move (AGENT_MOVE) keeps the action field's 2 bits: 0.
fn pending_fields(a: u32, slot: u32, x_known: u32) -> u32 {
    return ((a & PENDING_ACTION_MASK) << PENDING_ACTION_SHIFT) | (slot << PENDING_SLOT_SHIFT) | (x_known << PENDING_SITUATION_SHIFT);
}

fn pending_action(pending: u32) -> u32 {
    return (pending >> PENDING_ACTION_SHIFT) & PENDING_ACTION_MASK;
}

fn pending_slot(pending: u32) -> u32 {
    return (pending >> PENDING_SLOT_SHIFT) & PENDING_SLOT_MASK;
}

fn pending_situation(pending: u32) -> u32 {
    return (pending >> PENDING_SITUATION_SHIFT) & PENDING_SITUATION_MASK;
}

fn begin_trial() {
    S.x = W.start_x;
    S.y = W.start_y;
    S.heading = W.start_heading;
    S.decision = 0u;
    S.rng_counter = 0u;
    S.log_head = 0u;
    S.log_len = 0u;
    S.best_distance = 0;
    S.last_improvement = 0u;
    S.counts = Counts();
    S.contacts = 0u;
    S.pending = 0u;
    S.flags = S.flags & ~(STATE_SENSED | STATE_STALL_STARTED | STATE_GONE);
    if (S.trial > 0u || (P.flags & PARAM_REVEAL_FIRST_PUNISHMENT) == 0u) {
        S.flags = S.flags | STATE_TARGET_KNOWN;
    }
    S.flags = S.flags | STATE_IN_TRIAL;
}

// The world's clock when the robot senses: the decisions made in the trial, the one whose move
// awaits its evaluation included. The movers stand where they are at this decision.
fn clock() -> u32 {
    return S.decision + (S.pending & PENDING);
}

fn sense_here() {
    place_movers(clock(), S.x, S.y, P.radius + P.sensor_range);
    S.readings = sense(S.x, S.y, S.heading, noise_key(INST.seed, S.trial, S.decision, S.rng_counter));
    S.distance = target_distance(S.x, S.y);
    S.rd = rotational_difference(S.x, S.y, S.heading);
    S.flags = S.flags | STATE_SENSED;
}

fn end_trial(index: u32, outcome: u32) {
    var r: TrialRecord;
    r.outcome = outcome;
    r.decisions = S.decision;
    r.counts = S.counts;
    r.final_distance = S.distance;
    r.memory_code = memory_code();
    r.contacts = S.contacts;
    records[index * dispatch.stride + S.trial] = r;
    S.trial = S.trial + 1u;
    S.flags = S.flags & ~STATE_IN_TRIAL;
    if (S.trial >= P.trials) {
        S.flags = S.flags | STATE_DONE;
    }
}

// A decision's move before it is made: the action, where it leads, the pending decision's bits
// and whether it meets a wall, an obstacle or a mover.
struct Proposal {
    a: u32,
    after: Pose,
    pending: u32,
    collided: bool,
    path: i32,
}

// The move of action `a`: one of the four, or under an agent its own (AGENT_MOVE).
fn agent_move_of(a: u32) -> Move {
    if (EXTERNAL && a == AGENT_MOVE) {
        return moves[SELF];
    }
    return move_of(a);
}

// The first half of a decision, up to its move: recall an action for what was sensed, and test
// where it leads.
fn propose_move(action: u32) -> Proposal {
    if (HEATMAP) {
        swarm_sample(S.trial, S.decision, S.x, S.y);
    }
    let range = P.sensor_range;
    let readings = S.readings;
    let known = (S.flags & STATE_TARGET_KNOWN) != 0u;
    let x = encode(readings, range, S.rd, known);
    let slot = canonical_slot(readings, range, S.rd);
    var a = action;
    if (!EXTERNAL) {
        var w = S.w;
        a = recall(&w, x, P.tie_rule, slot_action(S.slots, slot));
    }
    let before = Pose(S.x, S.y, S.heading);
    let m = agent_move_of(a);
    let after = step_by(before, m);
    var pending = PENDING | pending_fields(a, slot, encode(readings, range, S.rd, true));
    if (known) {
        pending = pending | PENDING_KNOWN;
    }
    if (readings[0] < range || readings[1] < range || readings[2] < range) {
        pending = pending | PENDING_FIRED;
    }
    S.pending_d0 = S.distance;
    S.pending_rd0 = S.rd;
    S.pending_x = before.x;
    S.pending_y = before.y;
    S.pending_heading = before.heading;
    // The move is tested against the movers where they are after it. A mover that comes onto
    // the robot collides with it so: the move is refused, and punished as a collision.
    place_movers(S.decision + 1u, after.x, after.y, P.radius);
    return Proposal(a, after, pending, collides(after.x, after.y), m.path);
}

// The move of a decision: refused when it collided, or when it is a `contact` with another robot
// (counted apart, punished alike); made otherwise.
fn apply_move(proposal: Proposal, contact: bool) {
    let a = proposal.a;
    let after = proposal.after;
    var pending = proposal.pending;
    if (proposal.collided || contact) {
        pending = pending | PENDING_COLLIDED;
        if (proposal.collided) {
            S.counts.collisions = S.counts.collisions + 1u;
        } else {
            S.contacts = S.contacts + 1u;
        }
        // The movers (and the other robots) have moved on: the readings at the move's end are
        // taken anew.
        if ((MOVERS && W.mover_count != 0u) || (ROBOTS && INST.robots > 1u)) {
            S.flags = S.flags & ~STATE_SENSED;
        }
    } else {
        S.x = after.x;
        S.y = after.y;
        S.heading = after.heading;
        // An agent's own move is not logged: no retreat undoes it.
        if (a != AGENT_MOVE) {
            log_push(a);
        }
        if (HEATMAP) {
            heat_splat(S.trial, S.x, S.y);
        }
        let lo = S.counts.path_lo + u32(proposal.path);
        S.counts.path_hi = S.counts.path_hi + select(0u, 1u, lo < S.counts.path_lo);
        S.counts.path_lo = lo;
        S.flags = S.flags & ~STATE_SENSED;
    }
    S.pending = pending;
}

// The first half of a decision: recall an action for what was sensed, and move.
fn start_decision(action: u32) {
    apply_move(propose_move(action), false);
}

// The second half's judgement: evaluate the move with the readings at its end, and count what it
// was. Returns the lesson of a punishment, the decision's pending word, or 0.
fn judge() -> u32 {
    let decision = S.decision + 1u;
    let pending = S.pending;
    let a = pending_action(pending);
    let x_known = pending_situation(pending);
    let known = (pending & PENDING_KNOWN) != 0u;
    let collided = (pending & PENDING_COLLIDED) != 0u;
    let ev = Evaluation(
        collided,
        min(min(S.readings[0], S.readings[1]), S.readings[2]),
        (pending & PENDING_FIRED) != 0u,
        known,
        S.pending_d0,
        S.distance,
        S.pending_rd0,
        S.rd,
    );
    let kind = evaluate(decision, ev);
    if (TRACING && INST.trace_slot != NO_TRACE) {
        let at = INST.trace_slot * dispatch.trace_capacity + S.trial * P.max_decisions + decision - 1u;
        traces[at] = TraceEntry(S.trial, decision, S.pending_x, S.pending_y, S.pending_heading, a,
            S.pending_d0, S.pending_rd0, kind, select(0u, 1u, collided), select(0u, 1u, known),
            select(x_known & ~(X_TL | X_TR), x_known, known));
    }
    S.decision = decision;
    S.pending = 0u;
    switch kind {
        case KIND_REWARD: {
            S.counts.rewards = S.counts.rewards + 1u;
            return 0u;
        }
        case KIND_OBSTACLE: { S.counts.obstacle_punishments = S.counts.obstacle_punishments + 1u; }
        case KIND_TARGET: { S.counts.target_punishments = S.counts.target_punishments + 1u; }
        case KIND_STALL: { S.counts.stall_punishments = S.counts.stall_punishments + 1u; }
        default: { return 0u; }
    }
    if (S.counts.first_punishment == 0u) {
        S.counts.first_punishment = decision;
    }
    S.flags = S.flags | STATE_TARGET_KNOWN;
    return pending;
}

// The lesson of a punishment (judge's): memorise (unless an agent acts) and retreat, the retreat
// stopping short of the other robots (ROBOTS).
fn learn_and_retreat(lesson: u32) {
    let learns = !EXTERNAL && (P.flags & PARAM_LEARN) != 0u;
    if (learns) {
        let r = draw(INST.seed, S.trial + 1u, S.rng_counter);
        S.rng_counter = S.rng_counter + 1u;
        memorise(pending_situation(lesson), pending_slot(lesson), r);
    }
    let retreats = learns || (EXTERNAL && EXTERNAL_RETREAT);
    if (retreats && retreat() > 0u) {
        S.counts.retreats = S.counts.retreats + 1u;
        S.flags = S.flags & ~STATE_SENSED;
    }
}

// The second half: evaluate the move with the readings at its end, and on a punishment reveal
// the target, memorise and retreat.
fn finish_decision() {
    let lesson = judge();
    if (lesson != 0u) {
        learn_and_retreat(lesson);
    }
}

// Builds the initial memory of every instance that has none yet, once per chunk before the
// first `advance` (and, in a session, of each instance reset since).
@compute @workgroup_size(64)
fn init(@builtin(global_invocation_id) id: vec3<u32>) {
    let index = id.x;
    if (index >= dispatch.count) {
        return;
    }
    INST = instances[index];
    P = params[INST.params];
    load_world();
    S = states[index].core;
    if ((S.flags & STATE_MEMORY_BUILT) != 0u) {
        return;
    }
    build_memory();
    states[index].core = S;
}

@compute @workgroup_size(64)
fn advance(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= dispatch.count) {
        return;
    }
    var index = id.x;
    if (ORDERED) {
        index = lanes[id.x];
    }
    S = states[index].core;
    SELF = index;
    if ((S.flags & STATE_DONE) != 0u) {
        // A finished instance is as it was: under an agent, so is its sight.
        return;
    }
    INST = instances[index];
    P = params[INST.params];
    load_world();
    var made = 0u;
    var action = NO_ACTION;
    if (EXTERNAL) {
        action = actions[index];
        // A session's episode just begun builds its memory here, in place of a dispatch of
        // `init` over every environment.
        if ((S.flags & STATE_MEMORY_BUILT) == 0u) {
            build_memory();
        }
    }
    loop {
        if ((S.flags & STATE_DONE) != 0u || made == dispatch.budget) {
            break;
        }
        if ((S.flags & STATE_IN_TRIAL) == 0u) {
            begin_trial();
        }
        if ((S.flags & STATE_SENSED) == 0u) {
            sense_here();
        }
        if ((S.pending & PENDING) != 0u) {
            finish_decision();
        }
        // After a retreat the pose has changed: the next step senses it first.
        if ((S.flags & STATE_SENSED) != 0u) {
            if (S.distance < P.target_radius) {
                end_trial(index, OUTCOME_REACHED);
            } else if (S.decision >= P.max_decisions) {
                end_trial(index, OUTCOME_TIMEOUT);
            } else if (EXTERNAL && action == NO_ACTION) {
                // The agent's action is spent: the next decision waits for the next dispatch.
                break;
            } else {
                start_decision(action);
                action = NO_ACTION;
            }
        }
        made = made + 1u;
    }
    states[index].core = S;
    if (EXTERNAL) {
        write_sight(index);
    }
    if ((S.flags & STATE_DONE) == 0u) {
        atomicAdd(&status.unfinished, 1u);
    }
}
