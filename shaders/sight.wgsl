// A session's sight of an environment: the 64 bytes of its state that an agent's step reads
// back (twin of crates/kernel/src/cpu/sight.rs). Under an agent, `advance` and
// `advance_robots` write each invocation's sight as they store its state.

// The newest logged move's action plus 1, 0 when the log is empty.
fn newest_move(index: u32) -> u32 {
    if (S.log_len == 0u) {
        return 0u;
    }
    let slot = (S.log_head + LOG_MOVES - 1u) % LOG_MOVES;
    return ((states[index].log[slot / 16u] >> (2u * (slot % 16u))) & 3u) + 1u;
}

// Writes the sight of this invocation's state S, instance `index`.
fn write_sight(index: u32) {
    let c = S.counts;
    var out: Sight;
    out.readings = S.readings;
    out.distance = S.distance;
    out.rd = S.rd;
    out.flags = (S.flags & 0xffffu) | (newest_move(index) << SIGHT_MOVE_SHIFT);
    out.decision = S.decision;
    out.contacts = S.contacts;
    out.obstacle_punishments = c.obstacle_punishments;
    out.target_punishments = c.target_punishments;
    out.stall_punishments = c.stall_punishments;
    out.rewards = c.rewards;
    out.collisions = c.collisions;
    out.retreats = c.retreats;
    out.path_lo = c.path_lo;
    out.path_hi = c.path_hi;
    sights[index] = out;
}
