// The buffers of a dispatch, and the per-invocation copies every stage reads (the twin of the
// Rust `Scene` and `&mut State` arguments).

// The chunk's world (every instance of a chunk runs in one), its obstacles and their edges,
// numbered from 0 within the world as the CPU twin's `Scene` numbers them (`first_obstacle` is
// 0 here); and the tables. These are uniform buffers because lavapipe
// reads a storage buffer lane by lane, but a uniform buffer with one load for all lanes when
// the address is the same in all of them (the world's header, an obstacle loop's obstacle), and
// with a gather otherwise.
@group(0) @binding(0) var<uniform> WH: WorldHeader;
@group(0) @binding(1) var<uniform> obstacles: array<Obstacle, MAX_OBSTACLES>;
@group(0) @binding(2) var<uniform> edges: array<Edge, MAX_WORLD_EDGES>;
@group(0) @binding(3) var<storage, read> params: array<FixedParams>;
// The sine quarter wave (4097 entries, i32 bits) followed by the CORDIC angles, four to a vec4.
@group(0) @binding(4) var<uniform> tables: array<vec4<u32>, TABLE_VEC4S>;
@group(0) @binding(5) var<storage, read> instances: array<Instance>;
@group(0) @binding(6) var<storage, read_write> states: array<State>;
@group(0) @binding(7) var<storage, read_write> records: array<TrialRecord>;
@group(0) @binding(8) var<storage, read_write> traces: array<TraceEntry>;
@group(0) @binding(9) var<storage, read_write> status: Status;
@group(0) @binding(10) var<uniform> dispatch: Dispatch;
// The heat map's counts, one panel per trial (shaders/heat.wgsl).
@group(0) @binding(11) var<storage, read_write> heat: array<atomic<u32>>;

// A chunk of many worlds: their headers, obstacles and edges, numbered from 0 within the
// chunk (`Instance::world` indexes `world_table`, a header's `first_obstacle` the obstacles,
// an obstacle's `first_edge` the edges). Bound but unread in a chunk of one world.
@group(0) @binding(12) var<storage, read> world_table: array<WorldHeader>;
@group(0) @binding(13) var<storage, read> obstacle_table: array<Obstacle>;
@group(0) @binding(14) var<storage, read> edge_table: array<Edge>;

// A session's agent actions, one per instance: the next decision's action, or NO_ACTION to
// wait where it would begin. Bound but unread unless EXTERNAL.
@group(0) @binding(15) var<storage, read> actions: array<u32>;

// The movers of the chunk's world and their waypoints, numbered from 0 within it (uniforms);
// and those of a chunk of many worlds, numbered within the chunk (tables). Bound but unread
// unless MOVERS.
@group(0) @binding(16) var<uniform> movers: array<Mover, MAX_MOVERS>;
@group(0) @binding(17) var<uniform> waypoints: array<Waypoint, MAX_WORLD_WAYPOINTS>;
@group(0) @binding(18) var<storage, read> mover_table: array<Mover>;
@group(0) @binding(19) var<storage, read> waypoint_table: array<Waypoint>;

// A chunk of worlds of several robots: the instance of each lane, or NO_LANE, so that the
// robots of a world are lanes of one workgroup (shaders/robots.wgsl); a session's chunk of
// many worlds of one robot: the instance of each lane, in the order of their worlds
// (ORDERED). Bound but unread unless ROBOTS or ORDERED.
@group(0) @binding(20) var<storage, read> lanes: array<u32>;

// A session's sights, one per instance, written by `observe` (shaders/sight.wgsl): all an
// agent's step reads back. Bound but unwritten outside a session.
@group(0) @binding(21) var<storage, read_write> sights: array<Sight>;

// A session's agent moves, one per instance: the move of the action AGENT_MOVE, computed on the
// host from the agent's wheel speeds. Bound but unread unless EXTERNAL.
@group(0) @binding(22) var<storage, read> moves: array<Move>;

// This invocation's world: a copy of its header, from the uniform buffer or the table.
var<private> W: WorldHeader;

// This invocation's instance, state and parameters.
var<private> INST: Instance;
var<private> S: Core;
// This invocation's index into the state buffer, for the move log.
var<private> SELF: u32;
var<private> P: FixedParams;

// Obstacle i of this invocation's world.
fn obstacle(i: u32) -> Obstacle {
    if (MANY_WORLDS) {
        return obstacle_table[W.first_obstacle + i];
    }
    return obstacles[i];
}

// Edge k of this invocation's world's obstacles (`Obstacle::first_edge` numbering).
fn edge(k: u32) -> Edge {
    if (MANY_WORLDS) {
        return edge_table[k];
    }
    return edges[k];
}

// Mover i of this invocation's world.
fn mover(i: u32) -> Mover {
    if (MANY_WORLDS) {
        return mover_table[W.first_mover + i];
    }
    return movers[i];
}

// Waypoint k of this invocation's world's movers (`Mover::first_point` numbering).
fn waypoint(k: u32) -> Waypoint {
    if (MANY_WORLDS) {
        return waypoint_table[k];
    }
    return waypoints[k];
}

// Loads this invocation's world header.
fn load_world() {
    if (MANY_WORLDS) {
        W = world_table[INST.world];
    } else {
        W = WH;
    }
}

// Word k of the tables.
fn table(k: u32) -> u32 {
    return tables[k >> 2u][k & 3u];
}
