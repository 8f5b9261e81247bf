//! A session's sight of one environment: the 64 bytes of its state that an agent's step
//! reads back (twin of `shaders/sight.wgsl`). The observation, the signals, the reward and the
//! ends are made from it on the host, the same on every backend.

use crate::layout::{Sight, State, LOG_MOVES, SIGHT_MOVE_SHIFT};

/// The newest logged move's action, if the log holds one.
#[inline(always)]
fn newest_move(s: &State) -> Option<u32> {
    if s.log_len == 0 {
        return None;
    }
    let slot = (s.log_head + LOG_MOVES - 1) % LOG_MOVES;
    Some((s.log[(slot / 16) as usize] >> (2 * (slot % 16))) & 3)
}

/// What an agent's step reads of state `s`.
pub fn sight(s: &State) -> Sight {
    let c = &s.counts;
    Sight {
        readings: s.readings,
        distance: s.distance,
        rd: s.rd,
        flags: (s.flags & 0xffff) | newest_move(s).map_or(0, |a| a + 1) << SIGHT_MOVE_SHIFT,
        decision: s.decision,
        contacts: s.contacts,
        obstacle_punishments: c.obstacle_punishments,
        target_punishments: c.target_punishments,
        stall_punishments: c.stall_punishments,
        rewards: c.rewards,
        collisions: c.collisions,
        retreats: c.retreats,
        path_lo: c.path_lo,
        path_hi: c.path_hi,
    }
}
