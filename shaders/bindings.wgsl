// The buffers of a dispatch, and the per-invocation copies every stage reads (the twin of the
// Rust `Scene` and `&mut State` arguments).

@group(0) @binding(0) var<storage, read> worlds: array<WorldHeader>;
@group(0) @binding(1) var<storage, read> obstacles: array<Obstacle>;
@group(0) @binding(2) var<storage, read> edges: array<Edge>;
@group(0) @binding(3) var<storage, read> params: array<FixedParams>;
// The sine quarter wave (4097 entries, i32 bits) followed by the CORDIC angles.
@group(0) @binding(4) var<storage, read> tables: array<u32>;
@group(0) @binding(5) var<storage, read> instances: array<Instance>;
@group(0) @binding(6) var<storage, read_write> states: array<State>;
@group(0) @binding(7) var<storage, read_write> records: array<TrialRecord>;
@group(0) @binding(8) var<storage, read_write> traces: array<TraceEntry>;
@group(0) @binding(9) var<storage, read_write> status: Status;
@group(0) @binding(10) var<uniform> dispatch: Dispatch;

// This invocation's instance, state, parameters and world.
var<private> INST: Instance;
var<private> S: Core;
// This invocation's index into the state buffer, for the move log.
var<private> SELF: u32;
var<private> P: FixedParams;
var<private> WH: WorldHeader;
