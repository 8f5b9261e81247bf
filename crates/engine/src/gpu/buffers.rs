//! The buffers of a run: those all chunks share (parameters, tables, the heat map), and each
//! chunk's own (its world, instances, states, records, traces, status, dispatch settings),
//! bound by the names of [`BINDINGS`].

use super::plan::{ChunkPlan, Plan};
use super::{gpu_err, Gpu};
use crate::batch::Compiled;
use crate::error::Result;
use amnav_kernel::layout::{
    binding_index, BindingKind, Dispatch, Edge, Instance, Mover, Obstacle, State, TraceEntry,
    TrialRecord, Waypoint, WorldHeader, BINDINGS, MAX_MOVERS, MAX_OBSTACLES, MAX_WORLD_EDGES,
    MAX_WORLD_WAYPOINTS, NO_ACTION, NO_LANE, TABLE_VEC4S,
};
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// Usage flags for a buffer bound as `name`: what its kind needs, and `extra`.
fn usage(name: &str, extra: wgpu::BufferUsages) -> wgpu::BufferUsages {
    let kind = BINDINGS.iter().find(|b| b.name == name).map(|b| b.kind);
    let bound = match kind {
        Some(BindingKind::Uniform) => wgpu::BufferUsages::UNIFORM,
        Some(_) => wgpu::BufferUsages::STORAGE,
        None => wgpu::BufferUsages::empty(),
    };
    bound | extra
}

impl Gpu {
    /// A buffer bound as `name`, holding `data` (one zeroed element when empty: a binding may
    /// not be empty).
    fn filled<T: Pod>(&self, name: &str, data: &[T], extra: wgpu::BufferUsages) -> wgpu::Buffer {
        self.count_buffer();
        let one = [T::zeroed()];
        let data = if data.is_empty() { &one[..] } else { data };
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(name),
                contents: bytemuck::cast_slice(data),
                usage: usage(name, extra),
            })
    }

    /// A zeroed buffer of `size` bytes (at least 16).
    pub(super) fn zeroed(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.count_buffer();
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        })
    }
}

/// What every chunk of a run binds alike.
pub(super) struct Shared {
    pub params: wgpu::Buffer,
    pub tables: wgpu::Buffer,
    /// The heat map's counts, then the contact sheet's, over the whole run.
    pub heat: wgpu::Buffer,
    /// Counts the heat buffer holds (0 when the run counts none).
    pub heat_cells: usize,
}

impl Shared {
    pub fn new(gpu: &Gpu, compiled: &Compiled, plan: &Plan) -> Shared {
        let mut table_words: Vec<u32> = compiled.tables.sin.iter().map(|&v| v as u32).collect();
        table_words.extend_from_slice(&compiled.tables.atan);
        table_words.resize(TABLE_VEC4S * 4, 0);
        let heat_cells = plan.heat.map_or(0, |g| g.len());
        let none = wgpu::BufferUsages::empty();
        Shared {
            params: gpu.filled("params", &compiled.params, none),
            tables: gpu.filled("tables", &table_words, none),
            heat: gpu.zeroed(
                "heat",
                heat_cells as u64 * 4,
                usage("heat", wgpu::BufferUsages::COPY_SRC),
            ),
            heat_cells,
        }
    }
}

/// One chunk's buffers and their bind group.
pub(super) struct Chunk {
    pub count: usize,
    /// Workgroups a dispatch runs: one lane an instance, or the lane table's.
    pub workgroups: u32,
    /// The traced instances of the chunk, by batch index, in the order of their trace slots.
    pub slots: Vec<usize>,
    /// The instances, numbered for this chunk's worlds (a session rewrites them on a reset).
    pub instances: wgpu::Buffer,
    /// A session's agent's buffers.
    pub agent: AgentBuffers,
    /// The dispatch settings (a session rewrites their step budget).
    pub dispatch: wgpu::Buffer,
    pub states: wgpu::Buffer,
    pub records: wgpu::Buffer,
    pub traces: wgpu::Buffer,
    pub status: wgpu::Buffer,
    pub status_read: wgpu::Buffer,
    /// The lane table: of worlds of several robots, or a session's order of worlds.
    pub lanes: wgpu::Buffer,
    /// A session's order of its instances by world, when `lanes` holds it (`ORDERED`).
    pub order: Option<WorldOrder>,
    pub bind_group: wgpu::BindGroup,
}

/// Worlds as the shaders read them: headers, obstacles, edges, movers and waypoints, each
/// numbered within these arrays.
#[derive(Default)]
struct WorldArrays {
    headers: Vec<WorldHeader>,
    obstacles: Vec<Obstacle>,
    edges: Vec<Edge>,
    movers: Vec<Mover>,
    waypoints: Vec<Waypoint>,
}

impl WorldArrays {
    /// These arrays padded with zeros to the uniform arrays' fixed sizes.
    fn padded(mut self) -> WorldArrays {
        self.obstacles.resize(MAX_OBSTACLES, Obstacle::zeroed());
        self.edges.resize(MAX_WORLD_EDGES, Edge::zeroed());
        self.movers.resize(MAX_MOVERS, Mover::zeroed());
        self.waypoints
            .resize(MAX_WORLD_WAYPOINTS, Waypoint::zeroed());
        self
    }

    /// Appends world `world` of the batch, renumbered to follow what these arrays hold;
    /// returns its index here.
    fn push(&mut self, compiled: &Compiled, world: u32) -> u32 {
        let mut header = compiled.worlds[world as usize];
        let first = header.first_obstacle as usize;
        header.first_obstacle = self.obstacles.len() as u32;
        for o in &compiled.obstacles[first..first + header.obstacle_count as usize] {
            let from = o.first_edge as usize;
            self.obstacles.push(Obstacle {
                first_edge: self.edges.len() as u32,
                ..*o
            });
            self.edges
                .extend_from_slice(&compiled.edges[from..from + o.edge_count as usize]);
        }
        let first = header.first_mover as usize;
        header.first_mover = self.movers.len() as u32;
        for m in &compiled.movers[first..first + header.mover_count as usize] {
            let from = m.first_point as usize;
            self.movers.push(Mover {
                first_point: self.waypoints.len() as u32,
                ..*m
            });
            self.waypoints
                .extend_from_slice(&compiled.waypoints[from..from + m.point_count as usize]);
        }
        self.headers.push(header);
        self.headers.len() as u32 - 1
    }
}

/// One world as the shaders bind it: its header, and its obstacles, edges, movers and
/// waypoints numbered from 0 and padded to the uniform arrays' fixed sizes.
fn world_uniforms(compiled: &Compiled, world: u32) -> WorldArrays {
    let mut one = WorldArrays::default();
    one.push(compiled, world);
    one.padded()
}

/// The worlds of a chunk as the shaders bind them: the one world's uniforms and empty
/// tables, or empty uniforms and the tables of the chunk's many worlds.
struct WorldBuffers {
    header: wgpu::Buffer,
    obstacles: wgpu::Buffer,
    edges: wgpu::Buffer,
    movers: wgpu::Buffer,
    waypoints: wgpu::Buffer,
    world_table: wgpu::Buffer,
    obstacle_table: wgpu::Buffer,
    edge_table: wgpu::Buffer,
    mover_table: wgpu::Buffer,
    waypoint_table: wgpu::Buffer,
}

/// The tables of a chunk's worlds, numbered from 0 within the chunk, and each instance's
/// world renumbered to match.
/// With `every_world`, the tables hold every world of the batch in its order, whichever the
/// instances use (a session, whose resets move instances between worlds).
fn world_tables(compiled: &Compiled, instances: &mut [Instance], every_world: bool) -> WorldArrays {
    let mut local: std::collections::BTreeMap<u32, u32> = Default::default();
    let mut tables = WorldArrays::default();
    // A session's tables: every world first, in order, so that world w is entry w.
    let mut every: Vec<Instance> = if every_world {
        (0..compiled.worlds.len() as u32)
            .map(|world| Instance {
                world,
                ..Instance::zeroed()
            })
            .collect()
    } else {
        Vec::new()
    };
    for inst in every.iter_mut().chain(instances.iter_mut()) {
        let id = *local
            .entry(inst.world)
            .or_insert_with(|| tables.push(compiled, inst.world));
        inst.world = id;
    }
    tables
}

impl WorldBuffers {
    fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        world: Option<u32>,
        instances: &mut [Instance],
        every_world: bool,
    ) -> WorldBuffers {
        let none = wgpu::BufferUsages::empty();
        let (uniforms, tables) = match world {
            Some(world) => (world_uniforms(compiled, world), WorldArrays::default()),
            None => {
                let empty = WorldArrays {
                    headers: vec![WorldHeader::zeroed()],
                    ..WorldArrays::default()
                };
                (
                    empty.padded(),
                    world_tables(compiled, instances, every_world),
                )
            }
        };
        WorldBuffers {
            header: gpu.filled("WH", &uniforms.headers, none),
            obstacles: gpu.filled("obstacles", &uniforms.obstacles, none),
            edges: gpu.filled("edges", &uniforms.edges, none),
            movers: gpu.filled("movers", &uniforms.movers, none),
            waypoints: gpu.filled("waypoints", &uniforms.waypoints, none),
            world_table: gpu.filled("world_table", &tables.headers, none),
            obstacle_table: gpu.filled("obstacle_table", &tables.obstacles, none),
            edge_table: gpu.filled("edge_table", &tables.edges, none),
            mover_table: gpu.filled("mover_table", &tables.movers, none),
            waypoint_table: gpu.filled("waypoint_table", &tables.waypoints, none),
        }
    }
}

impl WorldBuffers {
    /// The buffers by the names they are bound as.
    fn bound(&self) -> [(&'static str, &wgpu::Buffer); 10] {
        [
            ("WH", &self.header),
            ("obstacles", &self.obstacles),
            ("edges", &self.edges),
            ("world_table", &self.world_table),
            ("obstacle_table", &self.obstacle_table),
            ("edge_table", &self.edge_table),
            ("movers", &self.movers),
            ("waypoints", &self.waypoints),
            ("mover_table", &self.mover_table),
            ("waypoint_table", &self.waypoint_table),
        ]
    }
}

/// The lane table of a chunk's instances (`shaders/robots.wgsl`): the robots of a world are
/// lanes of one workgroup, its robot 0 first; a world that would straddle two workgroups
/// begins the next, and the lanes between hold [`NO_LANE`]. Returns the table and the most
/// robots of a world.
fn lane_table(instances: &[Instance]) -> (Vec<u32>, u32) {
    let size = super::budget::WORKGROUP_SIZE as usize;
    let mut lanes: Vec<u32> = Vec::new();
    let mut most = 1;
    for (k, inst) in instances.iter().enumerate() {
        let robots = inst.robots as usize;
        if inst.robot == 0 && lanes.len() % size + robots > size {
            lanes.resize(lanes.len().next_multiple_of(size), NO_LANE);
        }
        most = most.max(inst.robots);
        lanes.push(k as u32);
    }
    lanes.resize(lanes.len().next_multiple_of(size).max(size), NO_LANE);
    (lanes, most)
}

/// A chunk's lanes: with worlds of several robots, its lane table ([`lane_table`]), the most
/// robots of a world and the workgroups of the table; otherwise one turn and a lane an
/// instance, with no table, or, in a session's chunk of `worlds` worlds (`Some`), the
/// instances in the order of their worlds and that order.
fn lanes(
    instances: &[Instance],
    worlds: Option<usize>,
) -> (Vec<u32>, u32, u32, Option<WorldOrder>) {
    let size = super::budget::WORKGROUP_SIZE;
    if instances.iter().any(|i| i.robots > 1) {
        let (lanes, turns) = lane_table(instances);
        let workgroups = (lanes.len() / size as usize) as u32;
        return (lanes, turns, workgroups, None);
    }
    let workgroups = (instances.len() as u32).div_ceil(size);
    let Some(worlds) = worlds else {
        return (Vec::new(), 1, workgroups, None);
    };
    let mut order = WorldOrder::new(worlds, instances.iter().map(|i| i.world));
    (order.sort().to_vec(), 1, workgroups, Some(order))
}

/// The lane table of a session's chunk of many worlds of one robot (`ORDERED` in
/// `shaders/features.wgsl`): its instances in the order of their worlds, and in their own
/// order within a world, so that the lanes of a workgroup read the same few worlds. A reset
/// may move an instance to another world; the table is sorted again before the next
/// dispatch, by counting, in arrays made once.
pub(super) struct WorldOrder {
    /// Each instance's world.
    worlds: Vec<u32>,
    /// Where each world's instances begin in `lanes`; one entry a world, and one more.
    starts: Vec<u32>,
    /// The instances in the order of their worlds.
    lanes: Vec<u32>,
}

impl WorldOrder {
    /// The order of instances in `worlds`, each below `count`, not yet sorted.
    pub fn new(count: usize, worlds: impl Iterator<Item = u32>) -> WorldOrder {
        let worlds: Vec<u32> = worlds.collect();
        WorldOrder {
            starts: vec![0; count + 1],
            lanes: vec![0; worlds.len()],
            worlds,
        }
    }

    /// Instance `instance` is now in world `world` (below the count it was made with).
    pub fn set(&mut self, instance: usize, world: u32) {
        self.worlds[instance] = world;
    }

    /// The instances in the order of their worlds, ties in their own order.
    pub fn sort(&mut self) -> &[u32] {
        self.starts.fill(0);
        for &w in &self.worlds {
            self.starts[w as usize + 1] += 1;
        }
        for k in 1..self.starts.len() {
            self.starts[k] += self.starts[k - 1];
        }
        for (instance, &w) in self.worlds.iter().enumerate() {
            let at = &mut self.starts[w as usize];
            self.lanes[*at as usize] = instance as u32;
            *at += 1;
        }
        &self.lanes
    }
}

/// The dispatch settings of a chunk of `count` instances whose lockstep steps take `turns`
/// turns (the most robots of a world in the chunk; 1 for robots alone).
fn dispatch_settings(plan: &Plan, count: usize, stride: usize, turns: u32) -> Dispatch {
    let mut d = Dispatch {
        count: count as u32,
        turns,
        budget: plan.steps,
        stride: stride as u32,
        trace_capacity: plan.trace_capacity as u32,
        // An empty grid of one pixel when the run counts none: the shader never reads it.
        heat_width: 1,
        heat_height: 1,
        swarm_every: 1,
        contact_columns: 1,
        contact_tile_width: 1,
        contact_tile_height: 1,
        ..Dispatch::zeroed()
    };
    if let Some(grids) = plan.heat {
        let h = grids.heat;
        (d.heat_width, d.heat_height, d.heat_sx, d.heat_sy) = (h.width, h.height, h.sx, h.sy);
        d.contact_offset = h.len() as u32;
        d.swarm_offset = grids.counted() as u32;
        if let Some(s) = grids.swarm {
            (
                d.swarm_first_seed,
                d.swarm_count,
                d.swarm_every,
                d.swarm_frames,
            ) = (s.first_seed, s.count, s.every, s.frames);
        }
        if let Some(c) = grids.contact {
            (d.contact_first_seed, d.contact_count, d.contact_columns) =
                (c.first_seed, c.count, c.columns);
            let t = c.tile;
            (
                d.contact_tile_width,
                d.contact_tile_height,
                d.contact_sx,
                d.contact_sy,
            ) = (t.width, t.height, t.sx, t.sy);
        }
    }
    d
}

/// The chunk's instances, each traced one with its trace slot, and the traced instances by
/// batch index in slot order.
fn trace_slots(compiled: &Compiled, plan: &Plan, chunk: &ChunkPlan) -> (Vec<Instance>, Vec<usize>) {
    let mut instances: Vec<Instance> = chunk
        .members
        .iter()
        .map(|&i| compiled.instances[i])
        .collect();
    let mut slots = Vec::new();
    for (k, &i) in chunk.members.iter().enumerate() {
        if plan.traced.binary_search(&i).is_ok() {
            instances[k].trace_slot = slots.len() as u32;
            slots.push(i);
        }
    }
    (instances, slots)
}

impl Chunk {
    /// A chunk of a batch: its worlds' tables hold the worlds its instances use.
    pub fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        plan: &Plan,
        chunk: &ChunkPlan,
        shared: &Shared,
    ) -> Result<Chunk> {
        Chunk::build(gpu, compiled, plan, chunk, shared, false)
    }

    /// A session's one chunk: its worlds' tables hold every world of the batch, numbered as
    /// the batch numbers them, so that a reset may move an instance to any of them.
    pub fn for_session(
        gpu: &Gpu,
        compiled: &Compiled,
        plan: &Plan,
        chunk: &ChunkPlan,
        shared: &Shared,
    ) -> Result<Chunk> {
        Chunk::build(gpu, compiled, plan, chunk, shared, true)
    }

    fn build(
        gpu: &Gpu,
        compiled: &Compiled,
        plan: &Plan,
        chunk: &ChunkPlan,
        shared: &Shared,
        every_world: bool,
    ) -> Result<Chunk> {
        use wgpu::BufferUsages as U;
        let count = chunk.members.len();
        let stride = compiled.stride;
        let (mut instances, slots) = trace_slots(compiled, plan, chunk);
        // A session's chunk of many worlds is stepped in the order of its worlds.
        let ordered = (every_world && chunk.world.is_none()).then_some(compiled.worlds.len());
        let (lanes, turns, workgroups, order) = lanes(&instances, ordered);
        let worlds = WorldBuffers::new(gpu, compiled, chunk.world, &mut instances, every_world);
        let states = states(gpu, compiled, chunk);
        // What a session rewrites between dispatches.
        let settings = dispatch_settings(plan, count, stride, turns);
        let (instances, dispatch) = (
            gpu.filled("instances", &instances, U::COPY_DST),
            gpu.filled("dispatch", &[settings], U::COPY_DST),
        );
        let lanes = gpu.filled("lanes", &lanes, U::COPY_DST);
        let (records, traces, status) = outputs(gpu, plan, count * stride, slots.len());
        let agent = AgentBuffers::new(gpu, if every_world { count } else { 1 });
        let mut bound = worlds.bound().to_vec();
        bound.extend([
            ("params", &shared.params),
            ("tables", &shared.tables),
            ("instances", &instances),
            ("states", &states),
            ("records", &records),
            ("traces", &traces),
            ("status", &status),
            ("dispatch", &dispatch),
            ("heat", &shared.heat),
            ("lanes", &lanes),
        ]);
        bound.extend(agent.bound());
        let bind_group = bind(gpu, &bound, count)?;
        Ok(Chunk {
            count,
            workgroups,
            slots,
            instances,
            agent,
            dispatch,
            states,
            records,
            traces,
            status,
            status_read: gpu.zeroed("status read", 16, U::MAP_READ | U::COPY_DST),
            lanes,
            order,
            bind_group,
        })
    }
}

/// What an agent's session writes and reads between dispatches: the actions and own moves,
/// one an instance, and the sights with their staging buffer (a chunk of a run has one of
/// each: a binding may not be empty).
pub(super) struct AgentBuffers {
    pub actions: wgpu::Buffer,
    pub moves: wgpu::Buffer,
    pub sights: wgpu::Buffer,
    pub sights_read: wgpu::Buffer,
}

impl AgentBuffers {
    fn new(gpu: &Gpu, count: usize) -> AgentBuffers {
        use wgpu::BufferUsages as U;
        let size = (count * std::mem::size_of::<amnav_kernel::layout::Sight>()) as u64;
        let moves = vec![amnav_kernel::layout::Move::default(); count];
        AgentBuffers {
            actions: gpu.filled("actions", &vec![NO_ACTION; count], U::COPY_DST),
            moves: gpu.filled("moves", &moves, U::COPY_DST),
            sights: gpu.zeroed("sights", size, usage("sights", U::COPY_SRC)),
            sights_read: gpu.zeroed("sights read", size, U::MAP_READ | U::COPY_DST),
        }
    }

    /// The bound ones, by binding name.
    fn bound(&self) -> [(&'static str, &wgpu::Buffer); 3] {
        [
            ("actions", &self.actions),
            ("moves", &self.moves),
            ("sights", &self.sights),
        ]
    }
}

/// A chunk's records (`records` of them), traces (room for `traced` instances) and status.
fn outputs(
    gpu: &Gpu,
    plan: &Plan,
    records: usize,
    traced: usize,
) -> (wgpu::Buffer, wgpu::Buffer, wgpu::Buffer) {
    use wgpu::BufferUsages as U;
    let record_size = (records * std::mem::size_of::<TrialRecord>()) as u64;
    let entry = std::mem::size_of::<TraceEntry>() as u64;
    let trace_size = (traced as u64 * plan.trace_capacity).max(1) * entry;
    (
        gpu.zeroed("records", record_size, usage("records", U::COPY_SRC)),
        gpu.zeroed("traces", trace_size, usage("traces", U::COPY_SRC)),
        gpu.zeroed("status", 16, usage("status", U::COPY_SRC | U::COPY_DST)),
    )
}

/// A chunk's states: zeroed for a fresh start, or those the batch resumes from.
fn states(gpu: &Gpu, compiled: &Compiled, chunk: &ChunkPlan) -> wgpu::Buffer {
    let rw = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
    if compiled.resume.is_empty() {
        let size = (chunk.members.len() * std::mem::size_of::<State>()) as u64;
        gpu.zeroed("states", size, usage("states", rw))
    } else {
        let from: Vec<State> = chunk.members.iter().map(|&i| compiled.resume[i]).collect();
        gpu.filled("states", &from, rw)
    }
}

/// The bind group of `bound`, each buffer at the index [`BINDINGS`] gives its name.
fn bind(gpu: &Gpu, bound: &[(&str, &wgpu::Buffer)], count: usize) -> Result<wgpu::BindGroup> {
    let entries = bound
        .iter()
        .map(|&(name, buffer)| {
            let binding = binding_index(name)
                .ok_or_else(|| crate::error::Error::Gpu(format!("no binding is named `{name}`")))?;
            Ok(wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let oom = gpu.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("advance"),
        layout: &gpu.layout,
        entries: &entries,
    });
    if let Some(e) = pollster::block_on(oom.pop()) {
        return Err(gpu_err(
            &format!("a chunk of {count} instances does not fit in memory"),
            e,
        ));
    }
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(gpu_err("binding the buffers", e));
    }
    Ok(bind_group)
}

#[cfg(test)]
mod tests {
    use super::WorldOrder;

    #[test]
    fn a_world_order_lists_each_worlds_instances_together_in_their_own_order() {
        let mut order = WorldOrder::new(6, [2, 0, 2, 1, 0].into_iter());
        assert_eq!(order.sort(), &[1, 4, 3, 0, 2]);
        // A reset moves instance 0 to world 0 and instance 4 to a world not seen before.
        order.set(0, 0);
        order.set(4, 5);
        assert_eq!(order.sort(), &[0, 1, 3, 2, 4]);
    }
}
