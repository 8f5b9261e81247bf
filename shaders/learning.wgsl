// Learning: evaluating a move, the move log and the retreat. Twin of crates/kernel/src/cpu/learning.rs.

struct Evaluation {
    collided: bool,
    nearest: i32,
    fired_before: bool,
    target_known: bool,
    d0: i32,
    d1: i32,
    rd0: u32,
    rd1: u32,
}

fn evaluate(decision: u32, ev: Evaluation) -> u32 {
    var kind = KIND_NONE;
    if (ev.collided || ev.nearest < P.punish_distance) {
        kind = KIND_OBSTACLE;
    } else if (ev.target_known && !((P.flags & PARAM_OBSTACLE_PRIORITY) != 0u && ev.fired_before)) {
        // |RD0| - |RD1| in units of 2^-31 turn, so that it fits an i32.
        let turned = i32(abs_turn(ev.rd0) >> 1u) - i32(abs_turn(ev.rd1) >> 1u);
        let progress = (ev.d0 - ev.d1) + sar64(mul_wide(P.k_dir, turned), 31u);
        if (progress < P.progress_threshold) {
            kind = KIND_TARGET;
        }
    }
    if (P.stall_decisions > 0u && ev.target_known) {
        let first = (S.flags & STATE_STALL_STARTED) == 0u;
        if (first || ev.d1 <= S.best_distance - P.stall_progress) {
            S.flags = S.flags | STATE_STALL_STARTED;
            S.best_distance = ev.d1;
            S.last_improvement = decision;
        } else if (decision - S.last_improvement > P.stall_decisions) {
            S.last_improvement = decision;
            if (kind == KIND_NONE) {
                kind = KIND_STALL;
            }
        }
    }
    if (kind == KIND_NONE && ev.target_known) {
        kind = KIND_REWARD;
    }
    return kind;
}

fn log_push(a: u32) {
    let slot = S.log_head;
    let word = slot / 16u;
    let shift = 2u * (slot % 16u);
    states[SELF].log[word] = (states[SELF].log[word] & ~(3u << shift)) | (a << shift);
    S.log_head = (slot + 1u) % LOG_MOVES;
    if (S.log_len < LOG_MOVES) {
        S.log_len = S.log_len + 1u;
    }
}

fn log_top() -> u32 {
    let slot = (S.log_head + LOG_MOVES - 1u) % LOG_MOVES;
    return (states[SELF].log[slot / 16u] >> (2u * (slot % 16u))) & 3u;
}

fn log_pop() -> u32 {
    let a = log_top();
    S.log_head = (S.log_head + LOG_MOVES - 1u) % LOG_MOVES;
    S.log_len = S.log_len - 1u;
    return a;
}

fn retreat() -> u32 {
    var pose = Pose(S.x, S.y, S.heading);
    var undone = 0u;
    var walked = 0;
    loop {
        if (S.log_len == 0u) {
            break;
        }
        if (P.retreat_steps > 0u) {
            if (undone >= P.retreat_steps) {
                break;
            }
        } else if (walked >= P.retreat_distance) {
            break;
        }
        let a = log_top();
        let back = undo(pose, a);
        // Among other robots (ROBOTS), the walk stops before a pose that would overlap one.
        if (ROBOTS && overlap(back.x, back.y, P.radius)) {
            break;
        }
        log_pop();
        pose = back;
        walked = walked + P.action_path[a];
        undone = undone + 1u;
    }
    S.x = pose.x;
    S.y = pose.y;
    S.heading = pose.heading;
    return undone;
}

fn target_distance(x: i32, y: i32) -> i32 {
    let dx = W.target_x - x;
    let dy = W.target_y - y;
    return i32(isqrt(add64(mul_wide(dx, dx), mul_wide(dy, dy))));
}

fn rotational_difference(x: i32, y: i32, heading: u32) -> u32 {
    return atan2_turn(W.target_y - y, W.target_x - x) - heading;
}
