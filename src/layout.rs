//! Every struct that crosses to the GPU, as `#[repr(C)]` `Pod` data with its size and field
//! offsets asserted. The WGSL mirrors in `shaders/layout.wgsl` say "keep in sync with
//! src/layout.rs". Only 32-bit scalars and arrays of them: no vec3, no padding surprises.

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
/// The most rays per sensor.
pub const MAX_RAYS: usize = 15;

/// `FixedParams::flags` bits.
pub const PARAM_OBSTACLE_PRIORITY: u32 = 1;
pub const PARAM_LEARN: u32 = 2;
pub const PARAM_REVEAL_FIRST_PUNISHMENT: u32 = 4;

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

/// `State::pending` bits: a decision has moved and awaits its evaluation.
pub const PENDING: u32 = 1;
/// Its move collided and was not applied.
pub const PENDING_COLLIDED: u32 = 2;
/// The target was known when it began.
pub const PENDING_KNOWN: u32 = 4;
/// A sensor fired before its move.
pub const PENDING_FIRED: u32 = 8;

/// `TrialRecord::outcome` values.
pub const OUTCOME_REACHED: u32 = 1;
pub const OUTCOME_TIMEOUT: u32 = 2;

/// `TraceEntry::kind` values: how a decision was evaluated.
pub const KIND_NONE: u32 = 0;
pub const KIND_REWARD: u32 = 1;
pub const KIND_OBSTACLE: u32 = 2;
pub const KIND_TARGET: u32 = 3;
pub const KIND_STALL: u32 = 4;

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
    pub _pad: [u32; 2],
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
    // Single words, not an array: the shaders read this struct as a uniform, whose arrays
    // need 16-byte strides. The same holds for `Obstacle` and `Edge`.
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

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
    pub _pad0: u32,
    pub _pad1: u32,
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

/// What a batch runs: a seed in a world with a parameter set.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct Instance {
    pub seed: u32,
    pub world: u32,
    pub params: u32,
    /// The GPU trace slot of a traced instance, [`NO_TRACE`] otherwise.
    pub trace_slot: u32,
}

/// `Instance::trace_slot` of an instance that is not traced.
pub const NO_TRACE: u32 = u32::MAX;

/// The whole state of one robot between decisions; a dispatch resumes from it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct State {
    pub x: i32,
    pub y: i32,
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
    pub obstacle_punishments: u32,
    pub target_punishments: u32,
    pub stall_punishments: u32,
    pub rewards: u32,
    pub collisions: u32,
    pub retreats: u32,
    /// Path length in length units, as a 64-bit pair.
    pub path_lo: u32,
    pub path_hi: u32,
    /// The first punished decision of the trial, 0 when none.
    pub first_punishment: u32,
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
    /// The last applied moves, 2 bits each, 16 to a word.
    pub log: [u32; LOG_WORDS],
}

/// What one trial of one instance reports (SPEC section 8), in fixed point.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Pod, Zeroable)]
pub struct TrialRecord {
    /// `OUTCOME_*`, 0 while unwritten.
    pub outcome: u32,
    pub decisions: u32,
    pub obstacle_punishments: u32,
    pub target_punishments: u32,
    pub stall_punishments: u32,
    pub rewards: u32,
    pub collisions: u32,
    pub retreats: u32,
    pub path_lo: u32,
    pub path_hi: u32,
    pub final_distance: i32,
    /// The first punished decision, 0 when none.
    pub first_punishment: u32,
    pub memory_code: u32,
    pub _pad: [u32; 3],
}

/// What the host reads after each dispatch.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Status {
    pub unfinished: u32,
    pub steps: u32,
    pub _pad: [u32; 2],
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
}

/// One traced decision: the pose it started from, what it did and how it was judged.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct TraceEntry {
    pub trial: u32,
    pub decision: u32,
    pub x: i32,
    pub y: i32,
    pub heading: u32,
    /// The action index, 0..4.
    pub action: u32,
    pub distance: i32,
    pub rd: u32,
    /// `KIND_*`.
    pub kind: u32,
    /// 1 when the move collided and was not applied.
    pub collided: u32,
    /// 1 while the target was known.
    pub target_known: u32,
    pub _pad: u32,
}

const _: () = assert!(size_of::<Status>() == 16);
const _: () = assert!(size_of::<Dispatch>() == 64);
const _: () = assert!(size_of::<FixedParams>() == 224);
const _: () = assert!(offset_of!(FixedParams, action_turn) == 80);
const _: () = assert!(offset_of!(FixedParams, action_path) == 128);
const _: () = assert!(offset_of!(FixedParams, sensor_angle) == 144);
const _: () = assert!(offset_of!(FixedParams, ray_angle) == 160);
const _: () = assert!(size_of::<WorldHeader>() == 48);
const _: () = assert!(offset_of!(WorldHeader, obstacle_count) == 32);
const _: () = assert!(size_of::<Obstacle>() == 48);
const _: () = assert!(offset_of!(Obstacle, min_x) == 32);
const _: () = assert!(size_of::<Edge>() == 32);
const _: () = assert!(size_of::<Instance>() == 16);
const _: () = assert!(size_of::<State>() == 724);
const _: () = assert!(offset_of!(State, readings) == 56);
const _: () = assert!(offset_of!(State, obstacle_punishments) == 68);
const _: () = assert!(offset_of!(State, w) == 104);
const _: () = assert!(offset_of!(State, pending) == 188);
const _: () = assert!(offset_of!(State, log) == 212);
const _: () = assert!(size_of::<TrialRecord>() == 64);
const _: () = assert!(offset_of!(TrialRecord, memory_code) == 48);
const _: () = assert!(size_of::<TraceEntry>() == 48);

impl TrialRecord {
    pub fn path_length(&self) -> u64 {
        (self.path_hi as u64) << 32 | self.path_lo as u64
    }

    /// Every field by name, for reports of differences.
    pub fn fields(&self) -> [(&'static str, i64); 13] {
        [
            ("outcome", self.outcome as i64),
            ("decisions", self.decisions as i64),
            ("obstacle_punishments", self.obstacle_punishments as i64),
            ("target_punishments", self.target_punishments as i64),
            ("stall_punishments", self.stall_punishments as i64),
            ("rewards", self.rewards as i64),
            ("collisions", self.collisions as i64),
            ("retreats", self.retreats as i64),
            ("path_lo", self.path_lo as i64),
            ("path_hi", self.path_hi as i64),
            ("final_distance", self.final_distance as i64),
            ("first_punishment", self.first_punishment as i64),
            ("memory_code", self.memory_code as i64),
        ]
    }
}

impl Default for TrialRecord {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}
