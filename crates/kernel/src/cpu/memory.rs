//! The associative memory: building W from slots, recall with the tie rules, and the three
//! memorisation rules (twin of `shaders/memory.wgsl`).
//!
//! Actions are indexed 0..4 in the order (+,+), (+,-), (-,+), (-,-), the first sign being LWV:
//! bit 1 of the index is set when LWV is low, bit 0 when RWV is low.

use super::situation::{canonical_situation, component};
use crate::layout::{
    FixedParams, State, MEMORY_CORRECTIVE, MEMORY_HEBBIAN, TIE_NEGATIVE, TIE_POSITIVE,
};
use crate::rng::Fnv1a;

/// The wheel components (LWV, RWV) of an action, +1 or -1.
#[inline(always)]
pub fn action_components(a: u32) -> (i32, i32) {
    (1 - 2 * ((a >> 1) & 1) as i32, 1 - 2 * (a & 1) as i32)
}

/// The action with wheel components (LWV, RWV).
#[inline(always)]
pub fn action_of(lwv: i32, rwv: i32) -> u32 {
    (if lwv > 0 { 0 } else { 2 }) | (if rwv > 0 { 0 } else { 1 })
}

/// The action held by slot `n` of a 16-bit slot table (bit 2n: LWV high, bit 2n+1: RWV high).
#[inline(always)]
pub fn slot_action(slots: u32, n: u32) -> u32 {
    let lwv_high = (slots >> (2 * n)) & 1;
    let rwv_high = (slots >> (2 * n + 1)) & 1;
    (1 - lwv_high) * 2 + (1 - rwv_high)
}

/// The slot table with slot `n` holding action `a`.
#[inline(always)]
pub fn with_slot(slots: u32, n: u32, a: u32) -> u32 {
    let (lwv, rwv) = action_components(a);
    let bits = (lwv > 0) as u32 | ((rwv > 0) as u32) << 1;
    (slots & !(3 << (2 * n))) | bits << (2 * n)
}

/// `W = sum_n X_n Y_n^T` over the 8 slots.
pub fn build_weights(slots: u32) -> [i32; 21] {
    let mut w = [0i32; 21];
    for n in 0..8 {
        let x = canonical_situation(n);
        let (lwv, rwv) = action_components(slot_action(slots, n));
        for i in 0..7 {
            let xi = component(x, i);
            w[i * 3] += xi;
            w[i * 3 + 1] += xi * lwv;
            w[i * 3 + 2] += xi * rwv;
        }
    }
    w
}

/// `(W^T X)_j`, with wrapping sums as on the GPU.
#[inline(always)]
pub fn output_sum(w: &[i32; 21], x: u32, j: usize) -> i32 {
    let mut sum = 0i32;
    for i in 0..7 {
        let wij = w[i * 3 + j];
        sum = if x >> i & 1 == 1 {
            sum.wrapping_add(wij)
        } else {
            sum.wrapping_sub(wij)
        };
    }
    sum
}

/// The sign of an output sum under the tie rule; `stored` is the component of the action in
/// X's canonical slot, given as `stored`.
#[inline(always)]
fn sign_with_tie(sum: i32, tie: u32, stored: i32) -> i32 {
    if sum > 0 {
        1
    } else if sum < 0 {
        -1
    } else if tie == TIE_POSITIVE {
        1
    } else if tie == TIE_NEGATIVE {
        -1
    } else {
        stored
    }
}

/// Recall: `(sign((W^T X)_1), sign((W^T X)_2))` as an action index. `stored_action` is the
/// action of X's canonical slot (read only by the `stored` tie rule).
#[inline(always)]
pub fn recall(w: &[i32; 21], x: u32, tie: u32, stored_action: u32) -> u32 {
    let (stored_l, stored_r) = action_components(stored_action);
    let lwv = sign_with_tie(output_sum(w, x, 1), tie, stored_l);
    let rwv = sign_with_tie(output_sum(w, x, 2), tie, stored_r);
    action_of(lwv, rwv)
}

/// The `k`-th (0..3) of the three actions other than `a`, in action order.
#[inline(always)]
pub fn other_action(a: u32, k: u32) -> u32 {
    if k < a {
        k
    } else {
        k + 1
    }
}

/// Recall of X from a slot table (slot-based rules).
#[inline(always)]
fn recall_slots(slots: u32, x: u32, slot: u32, tie: u32) -> u32 {
    recall(&build_weights(slots), x, tie, slot_action(slots, slot))
}

/// Memorises for situation `x` (target known) with canonical slot `slot`, using the draw `r`.
pub fn memorise(state: &mut State, params: &FixedParams, x: u32, slot: u32, r: u32) {
    let tie = params.tie_rule;
    if params.memory_rule == MEMORY_CORRECTIVE {
        let recalled = recall(&state.w, x, tie, 0);
        let goal = other_action(recalled, r % 3);
        let (goal_l, goal_r) = action_components(goal);
        for _ in 0..8 {
            let now = recall(&state.w, x, tie, 0);
            if now == goal {
                break;
            }
            let (now_l, now_r) = action_components(now);
            for (j, (want, have)) in [(1usize, (goal_l, now_l)), (2, (goal_r, now_r))] {
                if want != have {
                    let delta = (want - have) / 2;
                    for i in 0..7 {
                        let k = i * 3 + j;
                        state.w[k] = state.w[k].wrapping_add(component(x, i) * delta);
                    }
                }
            }
        }
        return;
    }
    let held = slot_action(state.slots, slot);
    let start = r % 3;
    let chosen = if params.memory_rule == MEMORY_HEBBIAN {
        other_action(held, start)
    } else {
        // hebbian-verified: the first candidate that is recalled, else the first that changes
        // recall(X), else the starting one.
        let before = recall_slots(state.slots, x, slot, tie);
        let mut recalled = 4u32;
        let mut changed = 4u32;
        for c in 0..3 {
            let candidate = other_action(held, (start + c) % 3);
            let after = recall_slots(with_slot(state.slots, slot, candidate), x, slot, tie);
            if after == candidate && recalled == 4 {
                recalled = candidate;
            }
            if after != before && changed == 4 {
                changed = candidate;
            }
        }
        if recalled != 4 {
            recalled
        } else if changed != 4 {
            changed
        } else {
            other_action(held, start)
        }
    };
    state.slots = with_slot(state.slots, slot, chosen);
    state.w = build_weights(state.slots);
}

/// The memory code of SPEC section 8: the slot table, or FNV-1a-32 of W for `corrective`.
pub fn memory_code(state: &State, params: &FixedParams) -> u32 {
    if params.memory_rule == MEMORY_CORRECTIVE {
        let mut h = Fnv1a::new();
        for &v in &state.w {
            h.write_u32(v as u32);
        }
        h.finish()
    } else {
        state.slots
    }
}
