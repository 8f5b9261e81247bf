// The structs and constants shared with the host. Keep in sync with crates/kernel/src/layout.rs, which
// declares them once: a test checks every struct's layout, every constant's value and every
// binding against it, by name.

const LOG_MOVES: u32 = 2048u;
const SIGHT_MOVE_SHIFT: u32 = 16u;
const AGENT_MOVE: u32 = 4u;
const MAX_OBSTACLES: u32 = 64u;
// MAX_OBSTACLES x MAX_POLYGON_VERTICES: the most edges one world has.
const MAX_WORLD_EDGES: u32 = 1024u;
// The tables' 4,097 + 28 words, rounded up to whole vec4s.
const TABLE_VEC4S: u32 = 1032u;
const NO_TRACE: u32 = 0xffffffffu;
const NO_ACTION: u32 = 0xffffffffu;

const PARAM_OBSTACLE_PRIORITY: u32 = 1u;
const PARAM_LEARN: u32 = 2u;
const PARAM_REVEAL_FIRST_PUNISHMENT: u32 = 4u;
const PARAM_ARRIVED_LEAVE: u32 = 8u;
const PARAM_SHARED_MEMORY: u32 = 16u;

const MEMORY_CORRECTIVE: u32 = 0u;
const MEMORY_HEBBIAN: u32 = 1u;
const MEMORY_HEBBIAN_VERIFIED: u32 = 2u;

const TIE_POSITIVE: u32 = 0u;
const TIE_NEGATIVE: u32 = 1u;
const TIE_STORED: u32 = 2u;

const INIT_RANDOM: u32 = 0u;
const INIT_CODE: u32 = 1u;

const STATE_TARGET_KNOWN: u32 = 1u;
const STATE_SENSED: u32 = 2u;
const STATE_DONE: u32 = 4u;
const STATE_STALL_STARTED: u32 = 8u;
const STATE_IN_TRIAL: u32 = 16u;
const STATE_MEMORY_BUILT: u32 = 32u;
const STATE_GONE: u32 = 64u;

const PENDING: u32 = 1u;
const PENDING_COLLIDED: u32 = 2u;
const PENDING_KNOWN: u32 = 4u;
const PENDING_FIRED: u32 = 8u;
const PENDING_ACTION_SHIFT: u32 = 4u;
const PENDING_ACTION_MASK: u32 = 3u;
const PENDING_SLOT_SHIFT: u32 = 6u;
const PENDING_SLOT_MASK: u32 = 7u;
const PENDING_SITUATION_SHIFT: u32 = 9u;
const PENDING_SITUATION_MASK: u32 = 127u;


const OUTCOME_REACHED: u32 = 1u;
const OUTCOME_TIMEOUT: u32 = 2u;

const KIND_NONE: u32 = 0u;
const KIND_REWARD: u32 = 1u;
const KIND_OBSTACLE: u32 = 2u;
const KIND_TARGET: u32 = 3u;
const KIND_STALL: u32 = 4u;

// The reading noise's streams, and the mean of its integer normal's sum (crates/kernel/src/layout.rs).
const NOISE_STREAM: u32 = 0x20000000u;
const NOISE_Z_MEAN: u32 = 131070u;

const OBSTACLE_CIRCLE: u32 = 0u;
const OBSTACLE_POLYGON: u32 = 1u;

// The most movers of a world, and their waypoints: MAX_MOVERS x (MAX_WAYPOINTS + 1).
const MAX_MOVERS: u32 = 16u;
const MAX_WORLD_WAYPOINTS: u32 = 272u;
const MOTION_LOOP: u32 = 0u;
const MOTION_BOUNCE: u32 = 1u;
// A mover out of reach of what a stage tests is placed this far down and to the left.
const MOVER_AWAY: i32 = -268435456;
// The most robots of a world (shaders/robots.wgsl), and a lane of the lane table with none.
const MAX_ROBOTS: u32 = 16u;
const NO_LANE: u32 = 0xffffffffu;

struct FixedParams {
    radius: i32,
    sensor_range: i32,
    punish_distance: i32,
    target_radius: i32,
    progress_threshold: i32,
    k_dir: i32,
    stall_decisions: u32,
    stall_progress: i32,
    retreat_distance: i32,
    retreat_steps: u32,
    max_decisions: u32,
    trials: u32,
    flags: u32,
    memory_rule: u32,
    tie_rule: u32,
    init_rule: u32,
    init_code: u32,
    rays: u32,
    noise_scale: i32,
    dropout: u32,
    action_turn: array<u32, 4>,
    action_half_turn: array<u32, 4>,
    action_distance: array<i32, 4>,
    action_path: array<i32, 4>,
    sensor_angle: array<u32, 4>,
    ray_angle: array<u32, 16>,
    dt: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct WorldHeader {
    width: i32,
    height: i32,
    start_x: i32,
    start_y: i32,
    start_heading: u32,
    target_x: i32,
    target_y: i32,
    first_obstacle: u32,
    obstacle_count: u32,
    first_mover: u32,
    mover_count: u32,
    // Single words: uniform-buffer arrays need 16-byte strides.
    _pad0: u32,
}

struct Obstacle {
    kind: u32,
    first_edge: u32,
    edge_count: u32,
    radius: i32,
    cx: i32,
    cy: i32,
    mover: u32,
    _pad0: u32,
    min_x: i32,
    min_y: i32,
    max_x: i32,
    max_y: i32,
}

struct Edge {
    nx: i32,
    ny: i32,
    ax: i32,
    ay: i32,
    ex: i32,
    ey: i32,
    _pad0: u32,
    _pad1: u32,
}

struct Mover {
    motion: u32,
    first_point: u32,
    point_count: u32,
    speed: i32,
    phase: u32,
    cycle: u32,
    length: u32,
    wrap: u32,
    min_x: i32,
    min_y: i32,
    max_x: i32,
    max_y: i32,
}

struct Waypoint {
    x: i32,
    y: i32,
    along: u32,
    ux: i32,
    uy: i32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Instance {
    seed: u32,
    world: u32,
    params: u32,
    trace_slot: u32,
    // Its robot's index in its world and the robots of that world (shaders/robots.wgsl).
    robot: u32,
    robots: u32,
    _pad0: u32,
    _pad1: u32,
}

// What a trial counts as it runs: the counters the state keeps and its record reports.
struct Counts {
    obstacle_punishments: u32,
    target_punishments: u32,
    stall_punishments: u32,
    rewards: u32,
    collisions: u32,
    retreats: u32,
    path_lo: u32,
    path_hi: u32,
    first_punishment: u32,
}

// The state without its move log, which every stage reads through the private copy S.
struct Core {
    x: i32,
    y: i32,
    heading: u32,
    trial: u32,
    decision: u32,
    flags: u32,
    rng_counter: u32,
    distance: i32,
    rd: u32,
    log_head: u32,
    log_len: u32,
    best_distance: i32,
    last_improvement: u32,
    slots: u32,
    readings: array<i32, 3>,
    counts: Counts,
    w: array<i32, 21>,
    pending: u32,
    pending_d0: i32,
    pending_rd0: u32,
    pending_x: i32,
    pending_y: i32,
    pending_heading: u32,
    // The trial's moves refused for another robot (shaders/robots.wgsl).
    contacts: u32,
}

struct State {
    core: Core,
    log: array<u32, 128>,
}

// A move of the robot: the constants of a pair of wheel speeds (the Rust `Move`).
struct Move {
    turn: u32,
    half_turn: u32,
    distance: i32,
    path: i32,
}

// What a session's agent step reads back of one environment (the Rust `Sight`).
struct Sight {
    readings: array<i32, 3>,
    distance: i32,
    rd: u32,
    // STATE_* bits in bits 0-15; the newest logged move's action plus 1 in bits 16-18.
    flags: u32,
    decision: u32,
    contacts: u32,
    obstacle_punishments: u32,
    target_punishments: u32,
    stall_punishments: u32,
    rewards: u32,
    collisions: u32,
    retreats: u32,
    path_lo: u32,
    path_hi: u32,
}

struct TrialRecord {
    outcome: u32,
    decisions: u32,
    counts: Counts,
    final_distance: i32,
    memory_code: u32,
    contacts: u32,
    _pad: array<u32, 2>,
}

struct TraceEntry {
    trial: u32,
    decision: u32,
    x: i32,
    y: i32,
    heading: u32,
    action: u32,
    distance: i32,
    rd: u32,
    kind: u32,
    collided: u32,
    target_known: u32,
    // The situation the action was recalled for, as sensed (the 7-bit mask of X).
    situation: u32,
}

// What the host reads after each dispatch: the instances not yet done, a count whose order of
// adding never matters.
struct Status {
    unfinished: atomic<u32>,
    _pad: array<u32, 3>,
}

// One dispatch's settings.
struct Dispatch {
    count: u32,
    budget: u32,
    stride: u32,
    trace_capacity: u32,
    // The heat map's grid (crates/kernel/src/cpu/heat.rs, HeatSpec), when HEATMAP is on.
    heat_width: u32,
    heat_height: u32,
    heat_sx: u32,
    heat_sy: u32,
    // The contact sheet (crates/kernel/src/cpu/heat.rs, ContactSpec); its counts start at contact_offset.
    contact_first_seed: u32,
    contact_count: u32,
    contact_columns: u32,
    contact_tile_width: u32,
    contact_tile_height: u32,
    contact_sx: u32,
    contact_sy: u32,
    contact_offset: u32,
    // The swarm's samples (crates/kernel/src/cpu/heat.rs, SwarmSpec), after the contact sheet's counts: every
    // swarm_every decisions, the position of each of the first seeds, four words a sample.
    swarm_offset: u32,
    swarm_first_seed: u32,
    swarm_count: u32,
    swarm_every: u32,
    swarm_frames: u32,
    // The most robots of a world in the chunk: the turns of each lockstep step.
    turns: u32,
    _pad1: u32,
    _pad2: u32,
}


