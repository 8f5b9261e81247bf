//! Every struct that crosses to the GPU, as `#[repr(C)]` `Pod` data with its size and field
//! offsets asserted. The WGSL mirrors in `shaders/layout.wgsl` say "keep in sync with
//! crates/kernel/src/layout.rs". Only 32-bit scalars and arrays of them: no vec3, no padding surprises.

// The fields and flags mirror `shaders/layout.wgsl` one for one, under the same names; each
// struct says what it holds.
#![allow(missing_docs)]

use bytemuck::{Pod, Zeroable};
use std::mem::{offset_of, size_of};

/// Length of the move log, in moves (2 bits each).
pub const LOG_MOVES: u32 = 2048;
/// Words of the move log.
pub const LOG_WORDS: usize = (LOG_MOVES / 16) as usize;
/// The most obstacles a world may hold.
pub const MAX_OBSTACLES: usize = 64;
// The shaders hold sets of a world's obstacles in two words (`SET_WORDS`).
const _: () = assert!(MAX_OBSTACLES <= 64);
/// The most edges one world has: the size of the shaders' edge array.
pub const MAX_WORLD_EDGES: usize = MAX_OBSTACLES * MAX_POLYGON_VERTICES;
/// The most vertices a polygon may keep after dropping repeated and collinear ones.
pub const MAX_POLYGON_VERTICES: usize = 16;
/// The most movers (obstacles with a path) a world may hold.
pub const MAX_MOVERS: usize = 16;
/// The most waypoints a mover's path may give.
pub const MAX_WAYPOINTS: usize = 16;
/// The most waypoints one world's movers hold: a loop repeats its first point at its end.
pub const MAX_WORLD_WAYPOINTS: usize = MAX_MOVERS * (MAX_WAYPOINTS + 1);
/// The longest cycle of a mover's path, in length units (2^-16 m): 128 m, so that the
/// movers' stage reduces `t * step` modulo the cycle in 32-bit words.
pub const MAX_CYCLE: u32 = 1 << 23;
/// The fastest a mover may go, in length units per second: 2 m/s.
pub const MAX_MOVER_SPEED: i32 = 2 << 16;

/// The most robots one world may hold: they step in lockstep, on the GPU as lanes of one
/// workgroup (`shaders/robots.wgsl`).
pub const MAX_ROBOTS: usize = 16;
/// Lanes of a group's workgroup that hold no instance (`shaders/robots.wgsl`'s lane table).
pub const NO_LANE: u32 = u32::MAX;

/// The offset, on each axis, of a mover out of reach of what a stage tests: 2^28 length units
/// (4,096 m) down and to the left, far from any arena, and small enough that a coordinate less
/// it stays within an i32 (the twins `movers.rs`, `movers.wgsl`).
pub const MOVER_AWAY: i32 = -(1 << 28);

/// `Mover::motion` values: round the path and back to its first point, or back and forth.
pub const MOTION_LOOP: u32 = 0;
pub const MOTION_BOUNCE: u32 = 1;

/// `FixedParams::flags` bits.
pub const PARAM_OBSTACLE_PRIORITY: u32 = 1;
pub const PARAM_LEARN: u32 = 2;
pub const PARAM_REVEAL_FIRST_PUNISHMENT: u32 = 4;
/// A robot that has reached its target leaves the world (it stays as an obstacle without it).
pub const PARAM_ARRIVED_LEAVE: u32 = 8;
/// The robots of a world share one memory, taught in robot order.
pub const PARAM_SHARED_MEMORY: u32 = 16;

/// `FixedParams::memory_rule` values.
pub const MEMORY_CORRECTIVE: u32 = 0;
pub const MEMORY_HEBBIAN: u32 = 1;
pub const MEMORY_HEBBIAN_VERIFIED: u32 = 2;

/// `FixedParams::tie_rule` values.
pub const TIE_POSITIVE: u32 = 0;
pub const TIE_NEGATIVE: u32 = 1;
pub const TIE_STORED: u32 = 2;

/// `FixedParams::init_rule` values.
pub const INIT_RANDOM: u32 = 0;
/// A fixed slot table, in `FixedParams::init_code` (table2, table3 and code:N).
pub const INIT_CODE: u32 = 1;

/// `State::flags` bits.
pub const STATE_TARGET_KNOWN: u32 = 1;
/// `State::readings`, `distance` and `rd` describe the current pose.
pub const STATE_SENSED: u32 = 2;
pub const STATE_DONE: u32 = 4;
/// The stall rule has made its first check in this trial.
pub const STATE_STALL_STARTED: u32 = 8;
/// The current trial has been set up (pose at the start, counters cleared).
pub const STATE_IN_TRIAL: u32 = 16;
/// The memory has been built (before trial 1).
pub const STATE_MEMORY_BUILT: u32 = 32;
/// The robot reached its target and left the world: the others no longer meet it.
pub const STATE_GONE: u32 = 64;

/// `State::pending` bits: a decision has moved and awaits its evaluation.
pub const PENDING: u32 = 1;
/// Its move collided and was not applied.
pub const PENDING_COLLIDED: u32 = 2;
/// The target was known when it began.
pub const PENDING_KNOWN: u32 = 4;
/// A sensor fired before its move.
pub const PENDING_FIRED: u32 = 8;

/// `State::pending` fields beside the bits: the action (2 bits), the canonical slot (3 bits)
/// and the situation with the target known (7 bits), each at its shift under its mask.
pub const PENDING_ACTION_SHIFT: u32 = 4;
pub const PENDING_ACTION_MASK: u32 = 3;
pub const PENDING_SLOT_SHIFT: u32 = 6;
pub const PENDING_SLOT_MASK: u32 = 7;
pub const PENDING_SITUATION_SHIFT: u32 = 9;
pub const PENDING_SITUATION_MASK: u32 = 127;

/// `TrialRecord::outcome` values.
/// The trial reached the target.
pub const OUTCOME_REACHED: u32 = 1;
/// The trial ran out of decisions.
pub const OUTCOME_TIMEOUT: u32 = 2;

/// `TraceEntry::kind` values: how a decision was evaluated.
/// Neither rewarded nor punished.
pub const KIND_NONE: u32 = 0;
/// Rewarded.
pub const KIND_REWARD: u32 = 1;
/// Punished for coming too close to an obstacle.
pub const KIND_OBSTACLE: u32 = 2;
/// Punished for too little progress towards the target.
pub const KIND_TARGET: u32 = 3;
/// Punished by the stall rule.
pub const KIND_STALL: u32 = 4;

/// Every constant the shaders declare, by its WGSL name, with the value the Rust side uses:
/// declared once here (or in `fixed.rs` and `rng.rs`, whose twins they are), and a test
/// checks every `const` of `shaders/` against this table, and this table against them.
#[cfg_attr(not(test), allow(dead_code))]
pub const SHADER_CONSTANTS: &[(&str, i64)] = &[
    ("LOG_MOVES", LOG_MOVES as i64),
    ("SIGHT_MOVE_SHIFT", SIGHT_MOVE_SHIFT as i64),
    ("AGENT_MOVE", AGENT_MOVE as i64),
    ("MAX_OBSTACLES", MAX_OBSTACLES as i64),
    ("MAX_WORLD_EDGES", MAX_WORLD_EDGES as i64),
    ("TABLE_VEC4S", TABLE_VEC4S as i64),
    ("NO_TRACE", NO_TRACE as i64),
    ("NO_ACTION", NO_ACTION as i64),
    ("PARAM_OBSTACLE_PRIORITY", PARAM_OBSTACLE_PRIORITY as i64),
    ("PARAM_LEARN", PARAM_LEARN as i64),
    (
        "PARAM_REVEAL_FIRST_PUNISHMENT",
        PARAM_REVEAL_FIRST_PUNISHMENT as i64,
    ),
    ("PARAM_ARRIVED_LEAVE", PARAM_ARRIVED_LEAVE as i64),
    ("PARAM_SHARED_MEMORY", PARAM_SHARED_MEMORY as i64),
    ("MEMORY_CORRECTIVE", MEMORY_CORRECTIVE as i64),
    ("MEMORY_HEBBIAN", MEMORY_HEBBIAN as i64),
    ("MEMORY_HEBBIAN_VERIFIED", MEMORY_HEBBIAN_VERIFIED as i64),
    ("TIE_POSITIVE", TIE_POSITIVE as i64),
    ("TIE_NEGATIVE", TIE_NEGATIVE as i64),
    ("TIE_STORED", TIE_STORED as i64),
    ("INIT_RANDOM", INIT_RANDOM as i64),
    ("INIT_CODE", INIT_CODE as i64),
    ("STATE_TARGET_KNOWN", STATE_TARGET_KNOWN as i64),
    ("STATE_SENSED", STATE_SENSED as i64),
    ("STATE_DONE", STATE_DONE as i64),
    ("STATE_STALL_STARTED", STATE_STALL_STARTED as i64),
    ("STATE_IN_TRIAL", STATE_IN_TRIAL as i64),
    ("STATE_MEMORY_BUILT", STATE_MEMORY_BUILT as i64),
    ("STATE_GONE", STATE_GONE as i64),
    ("PENDING", PENDING as i64),
    ("PENDING_COLLIDED", PENDING_COLLIDED as i64),
    ("PENDING_KNOWN", PENDING_KNOWN as i64),
    ("PENDING_FIRED", PENDING_FIRED as i64),
    ("PENDING_ACTION_SHIFT", PENDING_ACTION_SHIFT as i64),
    ("PENDING_ACTION_MASK", PENDING_ACTION_MASK as i64),
    ("PENDING_SLOT_SHIFT", PENDING_SLOT_SHIFT as i64),
    ("PENDING_SLOT_MASK", PENDING_SLOT_MASK as i64),
    ("PENDING_SITUATION_SHIFT", PENDING_SITUATION_SHIFT as i64),
    ("PENDING_SITUATION_MASK", PENDING_SITUATION_MASK as i64),
    ("OUTCOME_REACHED", OUTCOME_REACHED as i64),
    ("OUTCOME_TIMEOUT", OUTCOME_TIMEOUT as i64),
    ("KIND_NONE", KIND_NONE as i64),
    ("KIND_REWARD", KIND_REWARD as i64),
    ("KIND_OBSTACLE", KIND_OBSTACLE as i64),
    ("KIND_TARGET", KIND_TARGET as i64),
    ("KIND_STALL", KIND_STALL as i64),
    ("OBSTACLE_CIRCLE", OBSTACLE_CIRCLE as i64),
    ("MAX_MOVERS", MAX_MOVERS as i64),
    ("MAX_ROBOTS", MAX_ROBOTS as i64),
    ("NO_LANE", NO_LANE as i64),
    ("MAX_WORLD_WAYPOINTS", MAX_WORLD_WAYPOINTS as i64),
    ("MOTION_LOOP", MOTION_LOOP as i64),
    ("MOTION_BOUNCE", MOTION_BOUNCE as i64),
    ("MOVER_AWAY", MOVER_AWAY as i64),
    ("OBSTACLE_POLYGON", OBSTACLE_POLYGON as i64),
    ("X_BIAS", X_BIAS as i64),
    ("X_OL", X_OL as i64),
    ("X_OF", X_OF as i64),
    ("X_OR", X_OR as i64),
    ("X_NO", X_NO as i64),
    ("X_TL", X_TL as i64),
    ("X_TR", X_TR as i64),
    ("EDGE_INSIDE", EDGE_INSIDE as i64),
    ("EDGE_OUTSIDE", EDGE_OUTSIDE as i64),
    ("EDGE_TOUCH", EDGE_TOUCH as i64),
    ("SET_WORDS", SET_WORDS as i64),
    ("Q30", crate::fixed::Q30 as i64),
    ("HALF_TURN", crate::fixed::HALF_TURN as i64),
    ("QUARTER_TURN", crate::fixed::QUARTER_TURN as i64),
    ("SIN_QUARTER", crate::fixed::SIN_QUARTER as i64),
    ("CORDIC_STEPS", crate::fixed::CORDIC_STEPS as i64),
    ("ATAN_OFFSET", crate::fixed::SIN_TABLE_LEN as i64),
    ("PRIME2", crate::rng::PRIME2 as i64),
    ("PRIME3", crate::rng::PRIME3 as i64),
    ("PRIME4", crate::rng::PRIME4 as i64),
    ("PRIME5", crate::rng::PRIME5 as i64),
    ("NOISE_STREAM", NOISE_STREAM as i64),
    ("NOISE_Z_MEAN", NOISE_Z_MEAN as i64),
];

/// How the shaders bind a buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// `var<uniform>`: read by every invocation, one load when the address is the same in all.
    Uniform,
    /// `var<storage, read>`.
    ReadOnly,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// One binding of group 0, by the name of its WGSL global.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    pub name: &'static str,
    pub kind: BindingKind,
}

const fn binding(name: &'static str, kind: BindingKind) -> Binding {
    Binding { name, kind }
}

/// Every binding of `shaders/bindings.wgsl`, group 0, its index its place here. The driver
/// builds its layout and bind groups from this table by name, and a test reads the bindings
/// back from the shader with naga and compares them.
pub const BINDINGS: [Binding; 23] = [
    // The chunk's world, its obstacles and its edges, numbered from 0 within the world.
    binding("WH", BindingKind::Uniform),
    binding("obstacles", BindingKind::Uniform),
    binding("edges", BindingKind::Uniform),
    binding("params", BindingKind::ReadOnly),
    // The sine quarter wave and the CORDIC angles, [`TABLE_VEC4S`] vec4s.
    binding("tables", BindingKind::Uniform),
    binding("instances", BindingKind::ReadOnly),
    binding("states", BindingKind::ReadWrite),
    binding("records", BindingKind::ReadWrite),
    binding("traces", BindingKind::ReadWrite),
    binding("status", BindingKind::ReadWrite),
    binding("dispatch", BindingKind::Uniform),
    binding("heat", BindingKind::ReadWrite),
    // A chunk of many worlds: their headers, obstacles and edges, numbered within the chunk.
    binding("world_table", BindingKind::ReadOnly),
    binding("obstacle_table", BindingKind::ReadOnly),
    binding("edge_table", BindingKind::ReadOnly),
    // A session's agent actions, one per instance (read under the pipeline constant EXTERNAL).
    binding("actions", BindingKind::ReadOnly),
    // The movers of the chunk's world and their waypoints, numbered from 0 within the world;
    // and of a chunk of many worlds, numbered within the chunk.
    binding("movers", BindingKind::Uniform),
    binding("waypoints", BindingKind::Uniform),
    binding("mover_table", BindingKind::ReadOnly),
    binding("waypoint_table", BindingKind::ReadOnly),
    binding("lanes", BindingKind::ReadOnly),
    // A session's sights, one per instance: what an agent's step reads back ([`Sight`]).
    binding("sights", BindingKind::ReadWrite),
    // A session's agent moves, one per instance: the move of the action [`AGENT_MOVE`].
    binding("moves", BindingKind::ReadOnly),
];

/// The index of the binding named `name` in [`BINDINGS`].
pub fn binding_index(name: &str) -> Option<u32> {
    BINDINGS
        .iter()
        .position(|b| b.name == name)
        .map(|i| i as u32)
}

/// One instance's parameters, converted once on the host to fixed point.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct FixedParams {
    pub radius: i32,
    pub sensor_range: i32,
    pub punish_distance: i32,
    pub target_radius: i32,
    /// `eta * v_high * dt`, in length units.
    pub progress_threshold: i32,
    /// `k_dir`, in length units per turn.
    pub k_dir: i32,
    pub stall_decisions: u32,
    pub stall_progress: i32,
    pub retreat_distance: i32,
    pub retreat_steps: u32,
    pub max_decisions: u32,
    pub trials: u32,
    /// `PARAM_*` bits.
    pub flags: u32,
    pub memory_rule: u32,
    pub tie_rule: u32,
    pub init_rule: u32,
    pub init_code: u32,
    pub rays: u32,
    /// The reading noise: `sigma * 2^32 / NOISE_Z_STD` in length units, 0 for none.
    pub noise_scale: i32,
    /// The dropout: a ray returns nothing when its draw is below this, 0 for none.
    pub dropout: u32,
    /// Per action, in the order (+,+), (+,-), (-,+), (-,-): the turn `w*dt`.
    pub action_turn: [u32; 4],
    /// Per action: half the turn, the heading offset of the move's midpoint.
    pub action_half_turn: [u32; 4],
    /// Per action: the signed distance `v*dt`, in length units.
    pub action_distance: [i32; 4],
    /// Per action: the nominal distance `|v|*dt`, in length units.
    pub action_path: [i32; 4],
    /// The sensor axes relative to the heading: left, front, right (and one unused).
    pub sensor_angle: [u32; 4],
    /// The ray offsets about a sensor axis; `rays` of them are used.
    pub ray_angle: [u32; 16],
    /// `dt` in 2^-30 s: a mover at `speed` walks `speed * dt` a decision.
    pub dt: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// One world: the arena, the start, the target and its range of obstacles.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct WorldHeader {
    pub width: i32,
    pub height: i32,
    pub start_x: i32,
    pub start_y: i32,
    pub start_heading: u32,
    pub target_x: i32,
    pub target_y: i32,
    pub first_obstacle: u32,
    pub obstacle_count: u32,
    /// The range of its movers in the mover table (0 of them in a world that stands still).
    pub first_mover: u32,
    pub mover_count: u32,
    // Single words, not an array: the shaders read this struct as a uniform, whose arrays
    // need 16-byte strides. The same holds for `Obstacle` and `Edge`.
    pub _pad0: u32,
}

/// The situation's components as bits of X (SPEC section 4): the bias, an obstacle left,
/// front or right, none, and the target to the left or right.
pub const X_BIAS: u32 = 1;
pub const X_OL: u32 = 2;
pub const X_OF: u32 = 4;
pub const X_OR: u32 = 8;
pub const X_NO: u32 = 16;
pub const X_TL: u32 = 32;
pub const X_TR: u32 = 64;

/// How a polygon edge meets the robot's disc (`edge_contact` of the kinematics twins).
pub const EDGE_INSIDE: u32 = 0;
pub const EDGE_OUTSIDE: u32 = 1;
pub const EDGE_TOUCH: u32 = 2;

/// Words of a set of a world's obstacles, one bit each (the twins `sets.rs`, `sets.wgsl`).
pub const SET_WORDS: u32 = (MAX_OBSTACLES as u32).div_ceil(32);

/// The tables' words as the shaders' uniform array holds them: whole vec4s.
pub const TABLE_VEC4S: usize =
    (crate::fixed::SIN_TABLE_LEN + crate::fixed::CORDIC_STEPS).div_ceil(4);

/// The first random stream of the reading noise: trial `k` draws on `NOISE_STREAM + k`, apart
/// from the memory's stream 0 and the trials' streams 1..=100.
pub const NOISE_STREAM: u32 = 0x2000_0000;
/// The random stream of the seeds of a world's robots after the first: robot `r`'s seed is
/// `H(seed, ROBOT_STREAM, r)`.
pub const ROBOT_STREAM: u32 = 0x4000_0000;
/// The standard deviation of the noise's integer normal `z`, the sum of four 16-bit halves of
/// two draws less their mean (`sqrt(4 (2^32 - 1) / 12)`, rounded).
pub const NOISE_Z_STD: u32 = 37838;
/// The mean of that sum, `4 * 65535 / 2`.
pub const NOISE_Z_MEAN: u32 = 131070;

/// `Obstacle::kind` values.
pub const OBSTACLE_CIRCLE: u32 = 0;
pub const OBSTACLE_POLYGON: u32 = 1;

/// A circle, or a convex polygon given by its edges; with its bounding box for culling.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Obstacle {
    pub kind: u32,
    pub first_edge: u32,
    pub edge_count: u32,
    pub radius: i32,
    pub cx: i32,
    pub cy: i32,
    /// 1 + the index of its mover among its world's movers; 0 when it stands still.
    pub mover: u32,
    pub _pad0: u32,
    pub min_x: i32,
    pub min_y: i32,
    pub max_x: i32,
    pub max_y: i32,
}

/// One edge of a counter-clockwise convex polygon: from vertex `a` along `e` to the next,
/// with the outward unit normal `n` in Q30.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Edge {
    pub nx: i32,
    pub ny: i32,
    pub ax: i32,
    pub ay: i32,
    pub ex: i32,
    pub ey: i32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// A moving obstacle's motion: along its waypoints at a speed, round the loop or back and
/// forth, from a phase. Its obstacle, as the world gives it, stands at the first waypoint; at
/// decision `t` it is moved by the path's point at `t` less the first (the twins `movers.rs`,
/// `movers.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Mover {
    /// `MOTION_LOOP` or `MOTION_BOUNCE`.
    pub motion: u32,
    /// Its waypoints in the waypoint table; a loop's last repeats its first.
    pub first_point: u32,
    pub point_count: u32,
    /// Length units per second, in (0, `MAX_MOVER_SPEED`].
    pub speed: i32,
    /// The arc length along the cycle at decision 0, below `cycle`.
    pub phase: u32,
    /// The arc length of one period: the loop's, or twice the path's for a bounce; at most
    /// `MAX_CYCLE`.
    pub cycle: u32,
    /// The arc length of the path, first waypoint to last.
    pub length: u32,
    /// 2^32 modulo `cycle`.
    pub wrap: u32,
    /// The box that holds its obstacle wherever it goes on its path: the obstacle's box as the
    /// world places it, widened by the path's offsets.
    pub min_x: i32,
    pub min_y: i32,
    pub max_x: i32,
    pub max_y: i32,
}

/// One waypoint of a mover's path: where it is (from the first waypoint), its arc length from
/// the first, and the Q30 unit direction of the segment to the next.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Waypoint {
    pub x: i32,
    pub y: i32,
    pub along: u32,
    pub ux: i32,
    pub uy: i32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// What a batch runs: a seed in a world with a parameter set.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Instance {
    pub seed: u32,
    pub world: u32,
    pub params: u32,
    /// The GPU trace slot of a traced instance, [`NO_TRACE`] otherwise.
    pub trace_slot: u32,
    /// Its robot's index in its world, from 0, and the robots of that world: instances
    /// `index - robot .. index - robot + robots` step in lockstep (one robot alone: 0 and 1).
    pub robot: u32,
    pub robots: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// `Instance::trace_slot` of an instance that is not traced.
pub const NO_TRACE: u32 = u32::MAX;

/// An agent's action slot that holds no action: the instance waits where its next decision
/// would begin (`shaders/trial.wgsl`, under the pipeline constant `EXTERNAL`).
pub const NO_ACTION: u32 = u32::MAX;

/// What a trial counts as it runs: the counters [`State`] keeps and [`TrialRecord`] reports.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Pod, Zeroable)]
pub struct Counts {
    /// Punishments for coming too close to an obstacle.
    pub obstacle_punishments: u32,
    /// Punishments for too little progress towards the target.
    pub target_punishments: u32,
    /// Punishments of the stall rule.
    pub stall_punishments: u32,
    /// Rewarded decisions.
    pub rewards: u32,
    /// Moves refused because they would overlap an obstacle or a wall.
    pub collisions: u32,
    /// Retreats after a punishment.
    pub retreats: u32,
    /// Path length in length units, as a 64-bit pair.
    pub path_lo: u32,
    /// Path length: the high word.
    pub path_hi: u32,
    /// The first punished decision of the trial, 0 when none.
    pub first_punishment: u32,
}

/// The whole state of one robot between decisions; a dispatch resumes from it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct State {
    /// x of the pose the decision started from, in length units.
    pub x: i32,
    /// y of that pose, in length units.
    pub y: i32,
    /// Heading of that pose, in 2^-32 turns.
    pub heading: u32,
    /// The current trial, from 0.
    pub trial: u32,
    /// Decisions made in the current trial.
    pub decision: u32,
    /// `STATE_*` bits.
    pub flags: u32,
    /// The counter of the current trial's random stream.
    pub rng_counter: u32,
    /// Distance to the target at the current pose, when `STATE_SENSED`.
    pub distance: i32,
    /// Rotational difference at the current pose, when `STATE_SENSED`.
    pub rd: u32,
    /// Index of the slot the next logged move goes to.
    pub log_head: u32,
    /// Moves held in the log.
    pub log_len: u32,
    /// The stall rule's best distance.
    pub best_distance: i32,
    /// The stall rule's last improvement (a decision number).
    pub last_improvement: u32,
    /// The slot table of the slot-based memory rules (16-bit code).
    pub slots: u32,
    /// Sonar readings left, front, right at the current pose, when `STATE_SENSED`.
    pub readings: [i32; 3],
    /// The current trial's counts, copied into its record at its end.
    pub counts: Counts,
    /// W, 7 rows (X components) by 3 columns (Y components), row-major.
    pub w: [i32; 21],
    /// The decision awaiting its evaluation: `PENDING_*` bits, the action in bits 4-5, the
    /// canonical slot in bits 6-8 and the situation (target known) in bits 9-15.
    pub pending: u32,
    /// The pending decision's distance and rotational difference before its move.
    pub pending_d0: i32,
    pub pending_rd0: u32,
    /// The pending decision's pose before its move.
    pub pending_x: i32,
    pub pending_y: i32,
    pub pending_heading: u32,
    /// The trial's moves refused because they would overlap another robot, counted apart from
    /// `counts.collisions` and punished as they are; 0 for a robot alone.
    pub contacts: u32,
    /// The last applied moves, 2 bits each, 16 to a word.
    pub log: [u32; LOG_WORDS],
}

/// What a session's agent step reads back of one environment, 64 bytes in place of its
/// [`State`]'s 728: what its observation, signals, reward and ends are made of
/// (`cpu/sight.rs`, `shaders/sight.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Sight {
    /// The sonar readings left, front, right.
    pub readings: [i32; 3],
    /// The distance and the rotational difference to the target.
    pub distance: i32,
    pub rd: u32,
    /// The state's `STATE_*` bits in bits 0-15; the newest logged move's action plus 1 in
    /// bits 16-18 ([`SIGHT_MOVE_SHIFT`]), 0 when the log is empty.
    pub flags: u32,
    /// Decisions made in the trial.
    pub decision: u32,
    /// Moves refused for another robot.
    pub contacts: u32,
    /// The counts but `first_punishment`, in [`Counts`]' order.
    pub obstacle_punishments: u32,
    pub target_punishments: u32,
    pub stall_punishments: u32,
    pub rewards: u32,
    pub collisions: u32,
    pub retreats: u32,
    pub path_lo: u32,
    pub path_hi: u32,
}

/// A move of the robot: the constants of a pair of wheel speeds over one decision, as
/// [`FixedParams`] holds them for each of the four actions. An agent's own wheel speeds come
/// to the kernel as one of these, computed on the host.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct Move {
    /// The turn `w*dt`.
    pub turn: u32,
    /// Half the turn, the heading offset of the move's midpoint.
    pub half_turn: u32,
    /// The signed distance `v*dt`, in length units.
    pub distance: i32,
    /// The nominal distance `|v|*dt`, in length units.
    pub path: i32,
}

impl Move {
    /// The move of action `a` (0..4) of `p`.
    #[inline(always)]
    pub fn of(p: &FixedParams, a: u32) -> Move {
        let i = a as usize;
        Move {
            turn: p.action_turn[i],
            half_turn: p.action_half_turn[i],
            distance: p.action_distance[i],
            path: p.action_path[i],
        }
    }
}

/// The action an agent takes to make its own move (the session's `moves` entry), in place of
/// one of the four. Such a move is not logged: the retreat, which undoes logged moves, is not
/// offered with it.
pub const AGENT_MOVE: u32 = 4;

/// Where [`Sight::flags`] holds the newest move's action plus 1.
pub const SIGHT_MOVE_SHIFT: u32 = 16;

impl Sight {
    /// The counts it holds (`first_punishment`, which it does not, 0).
    pub fn counts(&self) -> Counts {
        Counts {
            obstacle_punishments: self.obstacle_punishments,
            target_punishments: self.target_punishments,
            stall_punishments: self.stall_punishments,
            rewards: self.rewards,
            collisions: self.collisions,
            retreats: self.retreats,
            path_lo: self.path_lo,
            path_hi: self.path_hi,
            first_punishment: 0,
        }
    }

    /// The newest logged move's action, if the log holds one.
    pub fn newest_move(&self) -> Option<u32> {
        match (self.flags >> SIGHT_MOVE_SHIFT) & 7 {
            0 => None,
            a => Some(a - 1),
        }
    }
}

/// What one trial of one instance reports (SPEC section 8), in fixed point.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Pod, Zeroable)]
pub struct TrialRecord {
    /// `OUTCOME_*`, 0 while unwritten.
    pub outcome: u32,
    /// Decisions made in the trial.
    pub decisions: u32,
    /// What happened in the trial, as the state counted it.
    pub counts: Counts,
    /// Distance to the target at the trial's end, in length units.
    pub final_distance: i32,
    /// The memory at the trial's end: the 16-bit slot table, or FNV-1a-32 of W for `corrective`.
    pub memory_code: u32,
    /// Moves refused because they would overlap another robot (0 for a robot alone, in what
    /// was padding before worlds held several).
    pub contacts: u32,
    /// Padding to a 16-byte multiple.
    pub _pad: [u32; 2],
}

/// What the host reads after each dispatch: the instances not yet done.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Status {
    pub unfinished: u32,
    pub _pad: [u32; 3],
}

/// One dispatch's settings: the chunk, the step budget, the trace room and the heat map's grids.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Dispatch {
    pub count: u32,
    pub budget: u32,
    pub stride: u32,
    pub trace_capacity: u32,
    pub heat_width: u32,
    pub heat_height: u32,
    pub heat_sx: u32,
    pub heat_sy: u32,
    pub contact_first_seed: u32,
    pub contact_count: u32,
    pub contact_columns: u32,
    pub contact_tile_width: u32,
    pub contact_tile_height: u32,
    pub contact_sx: u32,
    pub contact_sy: u32,
    pub contact_offset: u32,
    pub swarm_offset: u32,
    pub swarm_first_seed: u32,
    pub swarm_count: u32,
    pub swarm_every: u32,
    pub swarm_frames: u32,
    /// The most robots of a world in the chunk: the turns of each lockstep step.
    pub turns: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// One traced decision: the pose it started from, what it did and how it was judged.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct TraceEntry {
    /// The trial, from 0 (in a summary, from 1).
    pub trial: u32,
    /// The decision, from 1.
    pub decision: u32,
    /// x of the pose the decision started from, in length units.
    pub x: i32,
    /// y of that pose, in length units.
    pub y: i32,
    /// Heading of that pose, in 2^-32 turns.
    pub heading: u32,
    /// The action index, 0..4.
    pub action: u32,
    /// Distance to the target before the move, in length units.
    pub distance: i32,
    /// Rotational difference before the move, in 2^-32 turns.
    pub rd: u32,
    /// `KIND_*`.
    pub kind: u32,
    /// 1 when the move collided and was not applied.
    pub collided: u32,
    /// 1 while the target was known.
    pub target_known: u32,
    /// The situation the action was recalled for, as sensed: the 7-bit mask of
    /// `X = (1, OL, OF, OR, NO, TL, TR)` (bit i set: component i is +1).
    pub situation: u32,
}

const _: () = assert!(size_of::<Status>() == 16);
const _: () = assert!(size_of::<Dispatch>() == 96);
const _: () = assert!(offset_of!(Dispatch, swarm_offset) == 64);
const _: () = assert!(size_of::<FixedParams>() == 240);
const _: () = assert!(offset_of!(FixedParams, dt) == 224);
const _: () = assert!(offset_of!(FixedParams, action_turn) == 80);
const _: () = assert!(offset_of!(FixedParams, action_path) == 128);
const _: () = assert!(offset_of!(FixedParams, sensor_angle) == 144);
const _: () = assert!(offset_of!(FixedParams, ray_angle) == 160);
const _: () = assert!(size_of::<WorldHeader>() == 48);
const _: () = assert!(offset_of!(WorldHeader, obstacle_count) == 32);
const _: () = assert!(offset_of!(WorldHeader, mover_count) == 40);
const _: () = assert!(size_of::<Obstacle>() == 48);
const _: () = assert!(offset_of!(Obstacle, min_x) == 32);
const _: () = assert!(offset_of!(Obstacle, mover) == 24);
const _: () = assert!(size_of::<Mover>() == 48);
const _: () = assert!(offset_of!(Mover, min_x) == 32);
const _: () = assert!(offset_of!(Mover, wrap) == 28);
const _: () = assert!(size_of::<Waypoint>() == 32);
const _: () = assert!(offset_of!(Waypoint, uy) == 16);
const _: () = assert!(size_of::<Edge>() == 32);
const _: () = assert!(size_of::<Instance>() == 32);
const _: () = assert!(offset_of!(Instance, robots) == 20);
const _: () = assert!(size_of::<State>() == 728);
const _: () = assert!(offset_of!(State, readings) == 56);
const _: () = assert!(size_of::<Counts>() == 36);
const _: () = assert!(offset_of!(State, counts) == 68);
const _: () = assert!(offset_of!(State, w) == 104);
const _: () = assert!(offset_of!(State, pending) == 188);
const _: () = assert!(offset_of!(State, contacts) == 212);
const _: () = assert!(offset_of!(State, log) == 216);
const _: () = assert!(size_of::<TrialRecord>() == 64);
const _: () = assert!(offset_of!(TrialRecord, counts) == 8);
const _: () = assert!(offset_of!(TrialRecord, final_distance) == 44);
const _: () = assert!(offset_of!(TrialRecord, memory_code) == 48);
const _: () = assert!(offset_of!(TrialRecord, contacts) == 52);
const _: () = assert!(size_of::<TraceEntry>() == 48);
const _: () = assert!(size_of::<Sight>() == 64);
const _: () = assert!(size_of::<Move>() == 16);
const _: () = assert!(offset_of!(Sight, flags) == 20);
const _: () = assert!(offset_of!(Sight, obstacle_punishments) == 32);

impl Counts {
    /// The path length in length units.
    pub fn path_length(&self) -> u64 {
        (self.path_hi as u64) << 32 | self.path_lo as u64
    }
}

impl TrialRecord {
    /// The path length in length units (2^-16 m).
    pub fn path_length(&self) -> u64 {
        self.counts.path_length()
    }

    /// Every field by name, for reports of differences.
    pub fn fields(&self) -> [(&'static str, i64); 14] {
        [
            ("outcome", self.outcome as i64),
            ("decisions", self.decisions as i64),
            (
                "obstacle_punishments",
                self.counts.obstacle_punishments as i64,
            ),
            ("target_punishments", self.counts.target_punishments as i64),
            ("stall_punishments", self.counts.stall_punishments as i64),
            ("rewards", self.counts.rewards as i64),
            ("collisions", self.counts.collisions as i64),
            ("retreats", self.counts.retreats as i64),
            ("path_lo", self.counts.path_lo as i64),
            ("path_hi", self.counts.path_hi as i64),
            ("final_distance", self.final_distance as i64),
            ("first_punishment", self.counts.first_punishment as i64),
            ("memory_code", self.memory_code as i64),
            ("contacts", self.contacts as i64),
        ]
    }
}

impl Default for TrialRecord {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}
