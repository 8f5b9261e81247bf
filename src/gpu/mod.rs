//! The GPU path: the WGSL stages of `shaders/` as one compute pipeline that advances every
//! instance of a chunk by a bounded number of steps per dispatch, until all are done. Its
//! records are byte-identical to the CPU path's.

pub mod budget;

use crate::batch::{Compiled, Outcome};
use crate::error::{Error, Result};
use crate::layout::{
    Dispatch, Edge, Instance, Obstacle, Status, TraceEntry, TrialRecord, WorldHeader,
    MAX_OBSTACLES, MAX_WORLD_EDGES,
};
use crate::progress::Progress;
use bytemuck::{Pod, Zeroable};
use std::collections::HashMap;
use std::time::Instant;
use wgpu::util::DeviceExt;

/// The shader stages, in the order they are joined into one module.
pub const SHADER_FILES: [(&str, &str); 12] = [
    ("features.wgsl", include_str!("../../shaders/features.wgsl")),
    ("layout.wgsl", include_str!("../../shaders/layout.wgsl")),
    ("bindings.wgsl", include_str!("../../shaders/bindings.wgsl")),
    ("fixed.wgsl", include_str!("../../shaders/fixed.wgsl")),
    ("rng.wgsl", include_str!("../../shaders/rng.wgsl")),
    (
        "situation.wgsl",
        include_str!("../../shaders/situation.wgsl"),
    ),
    ("memory.wgsl", include_str!("../../shaders/memory.wgsl")),
    (
        "kinematics.wgsl",
        include_str!("../../shaders/kinematics.wgsl"),
    ),
    ("sonar.wgsl", include_str!("../../shaders/sonar.wgsl")),
    ("learning.wgsl", include_str!("../../shaders/learning.wgsl")),
    ("heat.wgsl", include_str!("../../shaders/heat.wgsl")),
    ("trial.wgsl", include_str!("../../shaders/trial.wgsl")),
];

/// The whole shader module's source.
pub fn shader_source() -> String {
    SHADER_FILES
        .iter()
        .map(|(name, text)| format!("// ---- {name} ----\n{text}\n"))
        .collect()
}

/// Limits on how a run is split, for tests that force several chunks or short dispatches.
#[derive(Clone, Copy, Debug, Default)]
pub struct Split {
    pub max_chunk: Option<usize>,
    pub steps_per_dispatch: Option<u32>,
    /// Read back every instance's final state (for `amnav check`, and to resume from).
    pub keep_states: bool,
    /// Count this heat map, and contact sheet (a batch of one world; one panel per trial).
    pub heat: Option<(
        crate::cpu::heat::HeatSpec,
        Option<crate::cpu::heat::ContactSpec>,
    )>,
}

/// What a GPU run did, beyond its outcome.
#[derive(Clone, Debug, Default)]
pub struct GpuStats {
    pub chunks: usize,
    pub dispatches: usize,
    pub steps_per_dispatch: u32,
    /// Seconds to build (and compile) the batch's pipelines; 0 when they were built already.
    pub pipeline_seconds: f64,
    /// Seconds to create buffers and upload, over all chunks.
    pub upload_seconds: f64,
}

/// Which parts of the model a batch uses: the pipeline constants of `shaders/features.wgsl`.
/// Each set gets a pipeline of its own, built on first use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Features {
    pub tracing: bool,
    pub heatmap: bool,
    pub circles: bool,
    pub polygons: bool,
    pub large_circles: bool,
    pub corrective: bool,
    pub hebbian: bool,
    pub verified: bool,
}

impl Features {
    /// Every part: a pipeline that runs any batch.
    pub const ALL: Features = Features {
        tracing: true,
        heatmap: true,
        circles: true,
        polygons: true,
        large_circles: true,
        corrective: true,
        hebbian: true,
        verified: true,
    };

    /// The parts a compiled batch uses.
    pub fn of(compiled: &Compiled, tracing: bool, heatmap: bool) -> Features {
        let circle = |o: &crate::layout::Obstacle| o.kind == crate::layout::OBSTACLE_CIRCLE;
        let rule = |r: u32| compiled.params.iter().any(|p| p.memory_rule == r);
        Features {
            tracing,
            heatmap,
            circles: compiled.obstacles.iter().any(circle),
            polygons: compiled.obstacles.iter().any(|o| !circle(o)),
            // R^2 of a circle of 1 m (65,536 units) or more needs more than 32 bits.
            large_circles: compiled
                .obstacles
                .iter()
                .any(|o| circle(o) && o.radius >= 65_536),
            corrective: rule(crate::layout::MEMORY_CORRECTIVE),
            hebbian: rule(crate::layout::MEMORY_HEBBIAN),
            verified: rule(crate::layout::MEMORY_HEBBIAN_VERIFIED),
        }
    }

    fn constants(&self) -> [(&'static str, f64); 8] {
        let f = |b: bool| if b { 1.0 } else { 0.0 };
        [
            ("TRACING", f(self.tracing)),
            ("HEATMAP", f(self.heatmap)),
            ("HAS_CIRCLES", f(self.circles)),
            ("HAS_POLYGONS", f(self.polygons)),
            ("LARGE_CIRCLES", f(self.large_circles)),
            ("USES_CORRECTIVE", f(self.corrective)),
            ("USES_HEBBIAN", f(self.hebbian)),
            ("USES_VERIFIED", f(self.verified)),
        ]
    }
}

/// The two entry points of one feature set.
struct Pipelines {
    init: wgpu::ComputePipeline,
    advance: wgpu::ComputePipeline,
}

/// An opened adapter: the device, the shader module and its layouts, and the pipelines built
/// so far.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: std::sync::Mutex<HashMap<Features, std::sync::Arc<Pipelines>>>,
    limits: wgpu::Limits,
    pub info: wgpu::AdapterInfo,
    /// Seconds spent finding the adapter and building the shader module.
    pub setup_seconds: f64,
}

fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

fn gpu_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("{what}: {e}"))
}

/// The tables' words as the shaders' uniform array holds them: whole vec4s. Keep in sync with
/// `TABLE_VEC4S` in shaders/layout.wgsl (a test compares them).
pub const TABLE_VEC4S: usize =
    (crate::fixed::SIN_TABLE_LEN + crate::fixed::CORDIC_STEPS).div_ceil(4);

/// The bindings of `shaders/bindings.wgsl`: the world, its obstacles, its edges (uniform),
/// the parameters (read-only storage), the tables (uniform), the instances (read-only), the
/// states, records, traces and status (read-write), the dispatch's uniform, and the heat map
/// (read-write).
fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    (0..12u32)
        .map(|binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match binding {
                    0 | 1 | 2 | 4 | 10 => wgpu::BufferBindingType::Uniform,
                    3 | 5 => wgpu::BufferBindingType::Storage { read_only: true },
                    _ => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect()
}

/// One world as the shaders bind it: its header, and its obstacles and edges numbered from 0
/// and padded to the uniform arrays' fixed sizes.
fn world_uniforms(compiled: &Compiled, world: u32) -> (WorldHeader, Vec<Obstacle>, Vec<Edge>) {
    let mut header = compiled.worlds[world as usize];
    let first = header.first_obstacle as usize;
    let mut obstacles = compiled.obstacles[first..first + header.obstacle_count as usize].to_vec();
    let mut edges = Vec::new();
    for o in &mut obstacles {
        let from = o.first_edge as usize;
        o.first_edge = edges.len() as u32;
        edges.extend_from_slice(&compiled.edges[from..from + o.edge_count as usize]);
    }
    header.first_obstacle = 0;
    obstacles.resize(MAX_OBSTACLES, Obstacle::zeroed());
    edges.resize(MAX_WORLD_EDGES, Edge::zeroed());
    (header, obstacles, edges)
}

impl Gpu {
    /// Opens the best adapter, a hardware GPU before a software one; `None` when there is none.
    pub fn open() -> Result<Option<Gpu>> {
        let started = Instant::now();
        // Vulkan drivers probe for a Wayland display even when headless, and print an error
        // when XDG_RUNTIME_DIR is unset; a plain temporary folder keeps them quiet.
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
        }
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let Some(adapter) = adapters.into_iter().next() else {
            return Ok(None);
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("amnav"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| gpu_err(&format!("cannot open {}", info.name), e))?;
        device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| {
            eprintln!("amnav: GPU error: {e}");
        }));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("amnav shaders"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("amnav bindings"),
            entries: &layout_entries(),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("amnav"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_err("the shaders do not build", e));
        }
        Ok(Some(Gpu {
            device,
            queue,
            module,
            layout,
            pipeline_layout,
            pipelines: Default::default(),
            limits,
            info,
            setup_seconds: started.elapsed().as_secs_f64(),
        }))
    }

    /// The pipelines of a feature set, built (and compiled by the driver) on first use.
    fn pipelines(&self, features: Features) -> Result<std::sync::Arc<Pipelines>> {
        let mut cache = self
            .pipelines
            .lock()
            .map_err(|_| Error::Gpu("a pipeline build failed".into()))?;
        if let Some(p) = cache.get(&features) {
            return Ok(p.clone());
        }
        let constants = features.constants();
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let build = |entry: &str| {
            self.device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&self.pipeline_layout),
                    module: &self.module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    cache: None,
                })
        };
        let pipelines = std::sync::Arc::new(Pipelines {
            init: build("init"),
            advance: build("advance"),
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_err("the pipelines do not build", e));
        }
        cache.insert(features, pipelines.clone());
        Ok(pipelines)
    }

    /// The adapter in words: name, backend, driver.
    pub fn adapter_name(&self) -> String {
        let i = &self.info;
        let driver = [i.driver.as_str(), i.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        format!(
            "{} ({:?}, {:?}{})",
            i.name,
            i.backend,
            i.device_type,
            if driver.is_empty() {
                String::new()
            } else {
                format!(", {driver}")
            }
        )
    }

    /// Whether the adapter is a software rasterizer on the CPU (lavapipe).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// The most instances of `stride` records one chunk may hold on this adapter.
    pub fn chunk_instances(&self, stride: usize) -> usize {
        budget::chunk_instances(
            stride,
            self.limits.max_storage_buffer_binding_size,
            self.limits.max_buffer_size,
            self.limits.max_compute_workgroups_per_dimension,
        )
    }

    fn storage<T: Pod>(&self, label: &str, data: &[T], extra: wgpu::BufferUsages) -> wgpu::Buffer {
        // A binding may not be empty: an empty list binds one zeroed element.
        let one = [T::zeroed()];
        let data = if data.is_empty() { &one[..] } else { data };
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),

                usage: wgpu::BufferUsages::STORAGE | extra,
            })
    }

    fn uniform<T: Pod>(&self, label: &str, data: &[T]) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage: wgpu::BufferUsages::UNIFORM,
            })
    }

    fn zeroed(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        })
    }

    fn read_back(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let staging = self.zeroed(
            "read back",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size.max(16));
        self.queue.submit([encoder.finish()]);
        self.map(&staging, size)
    }

    fn map(&self, staging: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| gpu_err("waiting for the device", e))?;
        rx.recv()
            .map_err(|e| gpu_err("reading back", e))?
            .map_err(|e| gpu_err("reading back", e))?;
        let bytes = {
            let view = staging
                .get_mapped_range(..)
                .map_err(|e| gpu_err("reading back", e))?;
            view[..size as usize].to_vec()
        };
        staging.unmap();
        Ok(bytes)
    }

    /// Runs every instance to the end of its last trial, tracing the instances in `trace`.
    pub fn run(
        &self,
        compiled: &Compiled,
        trace: &[usize],
        progress: &Progress,
    ) -> Result<(Outcome, GpuStats)> {
        self.run_split(compiled, trace, progress, Split::default())
    }

    /// [`Gpu::run`] with the chunk size and steps per dispatch capped.
    pub fn run_split(
        &self,
        compiled: &Compiled,
        trace: &[usize],
        progress: &Progress,
        split: Split,
    ) -> Result<(Outcome, GpuStats)> {
        let stride = compiled.stride;
        let n = compiled.instances.len();
        let mut chunk = self.chunk_instances(stride);
        if let Some(c) = split.max_chunk {
            chunk = chunk.min(c.max(1));
        }
        if chunk == 0 {
            return Err(Error::Gpu(format!(
                "one instance of {stride} trials needs more than this adapter's largest buffer"
            )));
        }
        let pairs = compiled
            .instances
            .iter()
            .map(|i| (i.world, i.params))
            .collect::<std::collections::HashSet<_>>()
            .into_iter()
            .map(|(w, p)| {
                let world = compiled.worlds[w as usize];
                let first = world.first_obstacle as usize;
                let obstacles = &compiled.obstacles[first..first + world.obstacle_count as usize];
                (world, obstacles, compiled.params[p as usize])
            });
        let mut steps = budget::steps_per_dispatch(pairs);
        if let Some(s) = split.steps_per_dispatch {
            steps = steps.min(s.max(1));
        }
        // Trace slots: every traced instance gets room for all its decisions.
        let mut traced: Vec<usize> = trace.iter().copied().filter(|&i| i < n).collect();
        traced.sort_unstable();
        traced.dedup();
        let capacity_bytes = traced
            .iter()
            .map(|&i| budget::trace_bytes(&compiled.params[compiled.instances[i].params as usize]))
            .max()
            .unwrap_or(0);
        let entry = std::mem::size_of::<TraceEntry>() as u64;
        let capacity = capacity_bytes / entry;
        let max_binding = self
            .limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size);
        if capacity_bytes * traced.len() as u64 > max_binding {
            return Err(Error::Gpu(format!(
                "tracing {} instances needs {} MiB, more than the adapter's largest buffer ({} MiB): trace fewer instances or lower max_decisions",
                traced.len(),
                (capacity_bytes * traced.len() as u64) >> 20,
                max_binding >> 20
            )));
        }
        if capacity > u32::MAX as u64 {
            return Err(Error::Gpu(
                "a traced instance has too many decisions to trace on the GPU".into(),
            ));
        }

        let building = Instant::now();
        if let Some((h, c)) = split.heat {
            if h.panels as usize != stride || compiled.worlds.len() != 1 {
                return Err(Error::Gpu(
                    "a heat map needs a batch of one world and one panel per trial".into(),
                ));
            }
            if (h.len() + c.map_or(0, |c| c.len())) as u64 * 4 > max_binding {
                return Err(Error::Gpu(format!(
                    "a heat map of {} x {} x {} pixels needs more than the adapter's largest buffer: lower --image-size",
                    h.width, h.height, h.panels
                )));
            }
        }
        let pipes = self.pipelines(Features::of(
            compiled,
            !traced.is_empty(),
            split.heat.is_some(),
        ))?;
        let none = crate::cpu::heat::HeatSpec {
            width: 1,
            height: 1,
            sx: 0,
            sy: 0,
            panels: 0,
        };
        let (heat_spec, contact) = split.heat.unwrap_or((none, None));
        let contact_spec = contact.unwrap_or(crate::cpu::heat::ContactSpec {
            first_seed: 0,
            count: 0,
            columns: 1,
            tile: none,
        });
        let heat_cells = heat_spec.len() + contact.map_or(0, |c| c.len());
        let heat_size = (heat_cells as u64 * 4).max(16);
        let heat_buf = self.zeroed(
            "heat",
            heat_size,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let pipeline_seconds = building.elapsed().as_secs_f64();
        let mut table_words: Vec<u32> = compiled.tables.sin.iter().map(|&v| v as u32).collect();
        table_words.extend_from_slice(&compiled.tables.atan);
        table_words.resize(TABLE_VEC4S * 4, 0);
        let none = wgpu::BufferUsages::empty();
        let params = self.storage("params", &compiled.params, none);
        let tables = self.uniform("tables", &table_words);

        let mut records = vec![TrialRecord::default(); n * stride];
        let mut final_states = if split.keep_states {
            vec![crate::layout::State::zeroed(); n]
        } else {
            Vec::new()
        };
        if !compiled.resume.is_empty() && compiled.resume.len() != n {
            return Err(Error::Gpu("one state to resume from per instance".into()));
        }
        let mut traces: HashMap<usize, Vec<TraceEntry>> = HashMap::new();
        let mut stats = GpuStats {
            steps_per_dispatch: steps,
            pipeline_seconds,
            ..Default::default()
        };
        let mut step_seconds = 0.0;
        // Each chunk holds instances of one world, so that every read of the world's geometry
        // has the same address in all invocations (a fast path on lavapipe).
        let mut by_world: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
        for (i, inst) in compiled.instances.iter().enumerate() {
            by_world.entry(inst.world).or_default().push(i);
        }
        let chunks: Vec<(u32, &[usize])> = by_world
            .iter()
            .flat_map(|(&w, list)| list.chunks(chunk).map(move |c| (w, c)))
            .collect();
        for (world, members) in chunks {
            let upload = Instant::now();
            let (header, world_obstacles, world_edges) = world_uniforms(compiled, world);
            let world_buf = self.uniform("world", &[header]);
            let obstacles = self.uniform("obstacles", &world_obstacles);
            let edges = self.uniform("edges", &world_edges);
            let count = members.len();
            let mut instances: Vec<Instance> =
                members.iter().map(|&i| compiled.instances[i]).collect();
            let mut slots = Vec::new();
            for (k, &i) in members.iter().enumerate() {
                if traced.binary_search(&i).is_ok() {
                    instances[k].trace_slot = slots.len() as u32;
                    slots.push(i);
                }
            }
            let instance_buf = self.storage("instances", &instances, none);
            let state_size = (count * std::mem::size_of::<crate::layout::State>()) as u64;
            let states = if compiled.resume.is_empty() {
                self.zeroed(
                    "states",
                    state_size,
                    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                )
            } else {
                let from: Vec<crate::layout::State> =
                    members.iter().map(|&i| compiled.resume[i]).collect();
                self.storage("states", &from, wgpu::BufferUsages::COPY_SRC)
            };
            let record_size = (count * stride * std::mem::size_of::<TrialRecord>()) as u64;
            let record_buf = self.zeroed(
                "records",
                record_size,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            );
            let trace_size = (slots.len() as u64 * capacity).max(1) * entry;
            let trace_buf = self.zeroed(
                "traces",
                trace_size,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            );
            let status = self.zeroed(
                "status",
                16,
                wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
            );
            let status_read = self.zeroed(
                "status read",
                16,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            let dispatch = Dispatch {
                count: count as u32,
                budget: steps,
                stride: stride as u32,
                trace_capacity: capacity as u32,
                heat_width: heat_spec.width,
                heat_height: heat_spec.height,
                heat_sx: heat_spec.sx,
                heat_sy: heat_spec.sy,
                contact_first_seed: contact_spec.first_seed,
                contact_count: contact_spec.count,
                contact_columns: contact_spec.columns,
                contact_tile_width: contact_spec.tile.width,
                contact_tile_height: contact_spec.tile.height,
                contact_sx: contact_spec.tile.sx,
                contact_sy: contact_spec.tile.sy,
                contact_offset: heat_spec.len() as u32,
            };
            let dispatch_buf = self
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("dispatch"),
                    contents: bytemuck::bytes_of(&dispatch),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
            let buffers = [
                &world_buf,
                &obstacles,
                &edges,
                &params,
                &tables,
                &instance_buf,
                &states,
                &record_buf,
                &trace_buf,
                &status,
                &dispatch_buf,
                &heat_buf,
            ];
            let entries: Vec<wgpu::BindGroupEntry> = buffers
                .iter()
                .enumerate()
                .map(|(i, b)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: b.as_entire_binding(),
                })
                .collect();
            let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
            let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("advance"),
                layout: &self.layout,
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
            stats.upload_seconds += upload.elapsed().as_secs_f64();
            stats.chunks += 1;

            let stepping = Instant::now();
            let groups = (count as u32).div_ceil(budget::WORKGROUP_SIZE);
            let mut done_before = 0usize;
            if compiled.resume.is_empty() {
                let mut encoder = self.device.create_command_encoder(&Default::default());
                {
                    let mut pass = encoder.begin_compute_pass(&Default::default());
                    pass.set_pipeline(&pipes.init);
                    pass.set_bind_group(0, &bind_group, &[]);
                    pass.dispatch_workgroups(groups, 1, 1);
                }
                self.queue.submit([encoder.finish()]);
            }
            loop {
                self.queue
                    .write_buffer(&status, 0, bytemuck::bytes_of(&Status::zeroed()));
                let mut encoder = self.device.create_command_encoder(&Default::default());
                {
                    let mut pass = encoder.begin_compute_pass(&Default::default());
                    pass.set_pipeline(&pipes.advance);
                    pass.set_bind_group(0, &bind_group, &[]);
                    pass.dispatch_workgroups(groups, 1, 1);
                }
                encoder.copy_buffer_to_buffer(&status, 0, &status_read, 0, 16);
                self.queue.submit([encoder.finish()]);
                stats.dispatches += 1;
                let s: Status = *bytemuck::from_bytes(&self.map(&status_read, 16)?);
                let done = count - s.unfinished as usize;
                progress.advance((done - done_before) as u64, 0);
                done_before = done;
                if s.unfinished == 0 {
                    break;
                }
            }
            step_seconds += stepping.elapsed().as_secs_f64();
            let bytes = self.read_back(&record_buf, record_size)?;
            let chunk_records: &[TrialRecord] = bytemuck::cast_slice(&bytes);
            for (k, &i) in members.iter().enumerate() {
                records[i * stride..(i + 1) * stride]
                    .copy_from_slice(&chunk_records[k * stride..(k + 1) * stride]);
            }
            progress.advance(0, chunk_records.iter().map(|r| r.decisions as u64).sum());
            if split.keep_states {
                let bytes = self.read_back(&states, state_size)?;
                let chunk_states: &[crate::layout::State] = bytemuck::cast_slice(&bytes);
                for (k, &i) in members.iter().enumerate() {
                    final_states[i] = chunk_states[k];
                }
            }
            if !slots.is_empty() {
                let bytes = self.read_back(&trace_buf, trace_size)?;
                let all: &[TraceEntry] = bytemuck::cast_slice(&bytes);
                for (slot, &i) in slots.iter().enumerate() {
                    let p = &compiled.params[compiled.instances[i].params as usize];
                    let base = slot * capacity as usize;
                    let mut entries = Vec::new();
                    for t in 0..p.trials as usize {
                        let from = base + t * p.max_decisions as usize;
                        let made = records[i * stride + t].decisions as usize;
                        entries.extend_from_slice(&all[from..from + made]);
                    }
                    traces.insert(i, entries);
                }
            }
        }
        let heat = if split.heat.is_some() {
            let bytes = self.read_back(&heat_buf, heat_cells as u64 * 4)?;
            bytemuck::pod_collect_to_vec::<u8, u32>(&bytes)
        } else {
            Vec::new()
        };
        let decisions = records.iter().map(|r| r.decisions as u64).sum();
        Ok((
            Outcome {
                records,
                stride,
                traces,
                states: final_states,
                decisions,
                seconds: step_seconds,
                heat,
            },
            stats,
        ))
    }
}
