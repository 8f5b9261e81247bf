// Pipeline constants: which parts of the model a batch uses (set by crates/engine/src/gpu/mod.rs from the
// batch). Code a batch never takes is folded out of its pipeline, since lavapipe runs every
// branch of divergent code, taken or not.

override TRACING: bool = true;
override HEATMAP: bool = true;
override HAS_CIRCLES: bool = true;
override HAS_POLYGONS: bool = true;
// Some circle has a radius of 1 m or more, so R^2 needs more than 32 bits.
override LARGE_CIRCLES: bool = true;
override USES_CORRECTIVE: bool = true;
override USES_HEBBIAN: bool = true;
override USES_VERIFIED: bool = true;
// The chunk holds instances of many worlds, read from the world tables (storage) rather than
// the one world's uniform buffers.
override MANY_WORLDS: bool = true;
// Some world of the chunk has movers (shaders/movers.wgsl).
override MOVERS: bool = true;
// The chunk holds worlds of several robots, stepped in lockstep by `advance_robots`
// (shaders/robots.wgsl), whose lanes read the others' bodies.
override ROBOTS: bool = true;
// Some parameter set has reading noise or dropout.
override NOISE: bool = true;
// A session's agent picks each action (the `actions` buffer) instead of the memory's recall,
// which is then neither recalled nor taught; EXTERNAL_RETREAT keeps the retreat on a punishment.
override EXTERNAL: bool = true;
override EXTERNAL_RETREAT: bool = true;
// A session's chunk of many worlds, one robot each: lane k of `advance` steps instance
// `lanes[k]`, the instances in the order of their worlds (rewritten after resets), so that a
// workgroup's lanes read the same worlds and take the same loops.
override ORDERED: bool = true;
