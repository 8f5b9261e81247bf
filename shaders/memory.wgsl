// The associative memory: W from slots, recall with the tie rules, and the three memorisation
// rules. Twin of crates/kernel/src/cpu/memory.rs. W is passed as a pointer to a whole local copy.

fn action_components(a: u32) -> vec2<i32> {
    return vec2<i32>(1 - 2 * i32((a >> 1u) & 1u), 1 - 2 * i32(a & 1u));
}

fn action_of(lwv: i32, rwv: i32) -> u32 {
    return select(2u, 0u, lwv > 0) | select(1u, 0u, rwv > 0);
}

fn slot_action(slots: u32, n: u32) -> u32 {
    let lwv_high = (slots >> (2u * n)) & 1u;
    let rwv_high = (slots >> (2u * n + 1u)) & 1u;
    return (1u - lwv_high) * 2u + (1u - rwv_high);
}

fn with_slot(slots: u32, n: u32, a: u32) -> u32 {
    let c = action_components(a);
    let bits = select(0u, 1u, c.x > 0) | (select(0u, 1u, c.y > 0) << 1u);
    return (slots & ~(3u << (2u * n))) | (bits << (2u * n));
}

fn build_weights(slots: u32) -> array<i32, 21> {
    var w: array<i32, 21>;
    for (var n = 0u; n < 8u; n = n + 1u) {
        let x = canonical_situation(n);
        let c = action_components(slot_action(slots, n));
        for (var i = 0u; i < 7u; i = i + 1u) {
            let xi = component(x, i);
            w[i * 3u] = w[i * 3u] + xi;
            w[i * 3u + 1u] = w[i * 3u + 1u] + xi * c.x;
            w[i * 3u + 2u] = w[i * 3u + 2u] + xi * c.y;
        }
    }
    return w;
}

fn output_sum(w: ptr<function, array<i32, 21>>, x: u32, j: u32) -> i32 {
    var sum = 0;
    for (var i = 0u; i < 7u; i = i + 1u) {
        let wij = (*w)[i * 3u + j];
        if (((x >> i) & 1u) == 1u) {
            sum = sum + wij;
        } else {
            sum = sum - wij;
        }
    }
    return sum;
}

fn sign_with_tie(sum: i32, tie: u32, stored: i32) -> i32 {
    if (sum > 0) {
        return 1;
    } else if (sum < 0) {
        return -1;
    } else if (tie == TIE_POSITIVE) {
        return 1;
    } else if (tie == TIE_NEGATIVE) {
        return -1;
    }
    return stored;
}

fn recall(w: ptr<function, array<i32, 21>>, x: u32, tie: u32, stored_action: u32) -> u32 {
    let stored = action_components(stored_action);
    let lwv = sign_with_tie(output_sum(w, x, 1u), tie, stored.x);
    let rwv = sign_with_tie(output_sum(w, x, 2u), tie, stored.y);
    return action_of(lwv, rwv);
}

fn other_action(a: u32, k: u32) -> u32 {
    return select(k + 1u, k, k < a);
}

fn recall_slots(slots: u32, x: u32, slot: u32, tie: u32) -> u32 {
    var w = build_weights(slots);
    return recall(&w, x, tie, slot_action(slots, slot));
}

fn memorise(x: u32, slot: u32, r: u32) {
    let tie = P.tie_rule;
    if (USES_CORRECTIVE && P.memory_rule == MEMORY_CORRECTIVE) {
        var w = S.w;
        let recalled = recall(&w, x, tie, 0u);
        let goal = other_action(recalled, r % 3u);
        let want = action_components(goal);
        for (var round = 0u; round < 8u; round = round + 1u) {
            let now = recall(&w, x, tie, 0u);
            if (now == goal) {
                break;
            }
            let have = action_components(now);
            if (want.x != have.x) {
                let delta = (want.x - have.x) / 2;
                for (var i = 0u; i < 7u; i = i + 1u) {
                    w[i * 3u + 1u] = w[i * 3u + 1u] + component(x, i) * delta;
                }
            }
            if (want.y != have.y) {
                let delta = (want.y - have.y) / 2;
                for (var i = 0u; i < 7u; i = i + 1u) {
                    w[i * 3u + 2u] = w[i * 3u + 2u] + component(x, i) * delta;
                }
            }
        }
        S.w = w;
        return;
    }
    if (!USES_HEBBIAN && !USES_VERIFIED) {
        return;
    }
    let held = slot_action(S.slots, slot);
    let start = r % 3u;
    var chosen = other_action(held, start);
    if (USES_VERIFIED && P.memory_rule == MEMORY_HEBBIAN_VERIFIED) {

        let before = recall_slots(S.slots, x, slot, tie);
        var recalled = 4u;
        var changed = 4u;
        for (var c = 0u; c < 3u; c = c + 1u) {
            let candidate = other_action(held, (start + c) % 3u);
            let after = recall_slots(with_slot(S.slots, slot, candidate), x, slot, tie);
            if (after == candidate && recalled == 4u) {
                recalled = candidate;
            }
            if (after != before && changed == 4u) {
                changed = candidate;
            }
        }
        if (recalled != 4u) {
            chosen = recalled;
        } else if (changed != 4u) {
            chosen = changed;
        }
    }
    S.slots = with_slot(S.slots, slot, chosen);
    S.w = build_weights(S.slots);
}

fn memory_code() -> u32 {
    if (P.memory_rule == MEMORY_CORRECTIVE) {
        var h = 0x811C9DC5u;
        for (var k = 0u; k < 21u; k = k + 1u) {
            h = fnv_word(h, bitcast<u32>(S.w[k]));
        }
        return h;
    }
    return S.slots;
}
