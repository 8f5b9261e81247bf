//! How much one dispatch may do, and how many instances one chunk may hold.
//!
//! lavapipe silently ends every loop of an invocation after 65,535 iterations in total
//! (GPU-NOTES), so each dispatch runs a bounded number of steps per instance, chosen from the
//! worst case of one step. The counts below follow the loops of `shaders/` one by one; the
//! square roots and divisions there are unrolled and count nothing.

use amnav_kernel::fixed::CORDIC_STEPS;
use amnav_kernel::layout::{
    FixedParams, Obstacle, State, TraceEntry, TrialRecord, WorldHeader, LOG_MOVES, MAX_WAYPOINTS,
    OBSTACLE_CIRCLE,
};

/// The loop iterations one dispatch may spend per invocation: well below 65,535.
pub const LOOP_ALLOWANCE: u64 = 60_000;
/// The most steps one dispatch runs, whatever the allowance permits.
pub const MAX_STEPS_PER_DISPATCH: u32 = 4096;
/// The most instances one chunk holds, whatever the limits permit.
pub const MAX_CHUNK: usize = 1 << 20;
/// Invocations per workgroup (`@workgroup_size` of `advance`).
pub const WORKGROUP_SIZE: u32 = 64;

/// The most moves one retreat can undo.
fn retreat_moves(p: &FixedParams) -> u64 {
    if p.retreat_steps > 0 {
        return p.retreat_steps.min(LOG_MOVES) as u64;
    }
    let shortest = p.action_path.iter().copied().min().unwrap_or(0);
    if shortest <= 0 {
        return LOG_MOVES as u64;
    }
    (p.retreat_distance as u64)
        .div_ceil(shortest as u64)
        .min(LOG_MOVES as u64)
}

/// The iterations of a loop over a set of obstacles (`SET_WORDS` = 2 words) that holds `k`:
/// the word loop, one per member, and one more per word to find it empty.
fn set_loop(k: u64) -> u64 {
    2 + k + 2
}

/// The loop iterations of one step (a decision, or the end of a trial) in the worst case,
/// every obstacle of the world in reach.
pub fn step_iterations(world: &WorldHeader, obstacles: &[Obstacle], p: &FixedParams) -> u64 {
    let n = world.obstacle_count as u64;
    let circles = obstacles
        .iter()
        .filter(|o| o.kind == OBSTACLE_CIRCLE)
        .count() as u64;
    let polygons = n - circles;
    // A polygon's edge loop, and the check that ends it.
    let edges: u64 = obstacles
        .iter()
        .filter(|o| o.kind != OBSTACLE_CIRCLE)
        .map(|o| o.edge_count as u64 + 1)
        .sum();
    let rays = p.rays as u64;
    // sense(): the reach test of every obstacle; per sensor, the sorting of the obstacles in
    // reach, then per ray the circles and the polygons (with their edges).
    let ray = 1 + set_loop(circles) + set_loop(polygons) + edges;
    let sense = n + 3 * (1 + set_loop(n) + rays * ray);
    // sense_here(): sense() and the CORDIC of the rotational difference.
    let look = sense + CORDIC_STEPS as u64;
    // recall(): two output sums of 7 terms.
    let recall = 14;
    // collides(): the obstacle loop, then the polygons in reach (with their edges).
    let collide = n + set_loop(polygons) + edges;
    // build_weights(): 8 slots of 7 components each (and the slot loop itself).
    let build = 8 * 8;
    // memorise(): the worse of corrective (a recall, then 8 rounds of a recall and two 7-term
    // updates) and hebbian-verified (a recall before, three candidates, each a build and a
    // recall, and the final build).
    let memorise = (recall + 8 * (recall + 14 + 1)).max(4 * (build + recall) + 3 + build);
    // retreat(): the moves it undoes, and the check that stops it.
    let retreat = retreat_moves(p) + 1;
    // end_trial(): the memory code's 21 words.
    let trial_edges = 21;
    // place_movers(): the mover loop, and each mover's search for its segment (at most one
    // iteration a segment, and the check that ends it). A step places them twice: where the
    // robot senses, and where its move is tested.
    let movers = world.mover_count as u64;
    let place = 1 + movers * (1 + MAX_WAYPOINTS as u64 + 1);
    // One step of advance(): the loop itself, one look, the end of the pending decision
    // (memorisation and retreat), a trial's end or start, and the next decision's move.
    1 + look + memorise + retreat + trial_edges + recall + collide + 2 * place
}

/// The loop iterations of one step of `advance_robots` (`shaders/robots.wgsl`) for a world of
/// `robots` robots in a chunk whose largest world holds `turns`: a step of `advance`, a second
/// look (after a retreat), the others' bodies in each look (the culling, each sensor's cone
/// test, each ray's hits), the retreat's overlap test at every move it undoes, the turns, the
/// test of the trials and the moves' resolution.
pub fn group_step_iterations(
    world: &WorldHeader,
    obstacles: &[Obstacle],
    p: &FixedParams,
    robots: u64,
    turns: u64,
) -> u64 {
    // The second look is counted as a whole second step: more than it costs.
    let one = step_iterations(world, obstacles, p);
    let rays = p.rays as u64;
    let bodies = robots + 3 * (robots + 1 + rays * (robots + 1));
    let retreat = (retreat_moves(p) + 1) * (robots + 1);
    2 * one + 2 * bodies + retreat + turns + robots + robots * (robots + 1)
}

/// Steps per dispatch for a batch: the allowance over the worst step of any of its
/// (world, its obstacles, parameters) triples.
pub fn steps_per_dispatch<'a>(
    pairs: impl IntoIterator<Item = (WorldHeader, &'a [Obstacle], FixedParams)>,
    robots: u32,
) -> u32 {
    let worst = pairs
        .into_iter()
        .map(|(w, o, p)| match robots {
            1 => step_iterations(&w, o, &p),
            r => group_step_iterations(&w, o, &p, r as u64, r as u64),
        })
        .max()
        .unwrap_or(1)
        .max(1);
    (LOOP_ALLOWANCE / worst).clamp(1, MAX_STEPS_PER_DISPATCH as u64) as u32
}

/// The most instances one chunk may hold under the adapter's limits.
pub fn chunk_instances(
    stride: usize,
    max_binding: u64,
    max_buffer: u64,
    max_workgroups: u32,
) -> usize {
    let binding = max_binding.min(max_buffer);
    let by_state = binding / std::mem::size_of::<State>() as u64;
    let by_records = binding / (stride * std::mem::size_of::<TrialRecord>()) as u64;
    let by_groups = max_workgroups as u64 * WORKGROUP_SIZE as u64;
    by_state
        .min(by_records)
        .min(by_groups)
        .min(MAX_CHUNK as u64) as usize
}

/// Bytes of trace entries one traced instance needs: every decision of every trial.
pub fn trace_bytes(p: &FixedParams) -> u64 {
    p.trials as u64 * p.max_decisions as u64 * std::mem::size_of::<TraceEntry>() as u64
}
