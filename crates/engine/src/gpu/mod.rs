//! The GPU path: the WGSL stages of `shaders/` as one compute pipeline that advances every
//! instance of a chunk by a bounded number of steps per dispatch, until all are done. Its
//! records are byte-identical to the CPU path's.
//!
//! A run reads top to bottom, one file a stage: `plan` sizes and checks it (chunks, steps
//! per dispatch, trace room), `buffers` creates and binds each chunk's buffers, `dispatch`
//! steps a chunk until every instance is done, and `readback` copies the results home. This
//! file opens the adapter and builds the pipelines once, as wgpu's `repeated_compute` example
//! builds its context.

pub mod budget;
mod buffers;
mod dispatch;
mod plan;
mod readback;
pub mod stepper;

use crate::batch::stepping::Watch;
use crate::batch::{Compiled, Engine, EngineInfo, Outcome, RunOptions};
use crate::error::{Error, Result};
use crate::stdout::noteln;
use amnav_kernel::layout::{BindingKind, BINDINGS};
use std::collections::HashMap;
use std::time::Instant;
use stepper::GpuStepper;

pub use amnav_kernel::shaders::{shader_source, SHADER_FILES};

/// Caps on how the GPU splits a run, below what the adapter's limits allow: tests use them to
/// force several chunks, or short dispatches. The default caps nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuLimits {
    /// The most instances one chunk holds.
    pub max_chunk: Option<usize>,
    /// The most decisions one dispatch advances an instance by.
    pub steps_per_dispatch: Option<u32>,
}

/// Which parts of the model a batch uses: the pipeline constants of `shaders/features.wgsl`.
/// Each set gets a pipeline of its own, built on first use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Features {
    /// Traces are recorded.
    pub tracing: bool,
    /// A heat, contact or swarm grid is counted.
    pub heatmap: bool,
    /// A world has circles.
    pub circles: bool,
    /// A world has polygons.
    pub polygons: bool,
    /// A circle is 1 m or more in radius: its R^2 needs more than 32 bits.
    pub large_circles: bool,
    /// An instance uses the corrective memory rule.
    pub corrective: bool,
    /// An instance uses the Hebbian rule.
    pub hebbian: bool,
    /// An instance uses the verified Hebbian rule.
    pub verified: bool,
    /// The batch has more than one world.
    pub many_worlds: bool,
    /// A world of the batch has movers.
    pub movers: bool,
    /// A world of the batch holds several robots: the chunk steps them in lockstep, with the
    /// entry point `advance_robots`.
    pub robots: bool,
    /// An instance has sensor noise or dropout.
    pub noise: bool,
    /// An agent picks the actions (a session's), not the memory's recall.
    pub external: bool,
    /// Under an agent, a punishment still retreats.
    pub external_retreat: bool,
    /// A session's chunk of many worlds of one robot: `advance` steps its instances in the
    /// order of their worlds, as the lane table gives them.
    pub ordered: bool,
}

impl Features {
    /// The parts a compiled batch uses, in a chunk of one world or of many.
    pub fn of(compiled: &Compiled, tracing: bool, heatmap: bool, many_worlds: bool) -> Features {
        let circle =
            |o: &amnav_kernel::layout::Obstacle| o.kind == amnav_kernel::layout::OBSTACLE_CIRCLE;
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
            corrective: rule(amnav_kernel::layout::MEMORY_CORRECTIVE),
            hebbian: rule(amnav_kernel::layout::MEMORY_HEBBIAN),
            verified: rule(amnav_kernel::layout::MEMORY_HEBBIAN_VERIFIED),
            many_worlds,
            movers: !compiled.movers.is_empty(),
            robots: compiled.instances.iter().any(|i| i.robots > 1),
            noise: compiled
                .params
                .iter()
                .any(|p| p.noise_scale != 0 || p.dropout != 0),
            external: false,
            external_retreat: false,
            ordered: false,
        }
    }

    fn constants(&self) -> [(&'static str, f64); 15] {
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
            ("MANY_WORLDS", f(self.many_worlds)),
            ("MOVERS", f(self.movers)),
            ("ROBOTS", f(self.robots)),
            ("NOISE", f(self.noise)),
            ("EXTERNAL", f(self.external)),
            ("EXTERNAL_RETREAT", f(self.external_retreat)),
            ("ORDERED", f(self.ordered)),
        ]
    }
}

/// The two entry points of one feature set.
pub struct Pipelines {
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
    /// The adapter wgpu opened.
    pub info: wgpu::AdapterInfo,
    /// Seconds spent finding the adapter and building the shader module.
    pub setup_seconds: f64,
    /// Buffers made on the device so far.
    buffers: std::sync::atomic::AtomicU64,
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

/// The bind group layout of [`BINDINGS`]: each binding's kind as the shader declares it.
fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    (0u32..)
        .zip(BINDINGS)
        .map(|(binding, b)| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match b.kind {
                    BindingKind::Uniform => wgpu::BufferBindingType::Uniform,
                    BindingKind::ReadOnly => wgpu::BufferBindingType::Storage { read_only: true },
                    BindingKind::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect()
}

/// Which graphics API wgpu reaches the GPU through: `--gpu-api`. `auto` tries the primary
/// APIs (Vulkan, Metal, DX12) first and OpenGL (through EGL) last; unless it is given, wgpu's
/// `WGPU_BACKEND` variable (`vulkan`, `gl`, `metal`, `dx12`, or a comma list) is honoured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GpuApi {
    /// `WGPU_BACKEND` when set; otherwise the primary APIs, then OpenGL.
    #[default]
    Auto,
    /// Vulkan (lavapipe on a machine without a GPU).
    Vulkan,
    /// OpenGL through EGL (llvmpipe on a machine without a GPU): naga translates the shaders
    /// to GLSL, a second compiler chain.
    Gl,
    /// Metal (macOS).
    Metal,
    /// Direct3D 12 (Windows).
    Dx12,
}

impl GpuApi {
    /// Every API by itself, in the order `auto` tries them.
    pub const EACH: [GpuApi; 4] = [GpuApi::Vulkan, GpuApi::Metal, GpuApi::Dx12, GpuApi::Gl];

    /// Its name, as `--gpu-api` takes it.
    pub fn name(self) -> &'static str {
        match self {
            GpuApi::Auto => "auto",
            GpuApi::Vulkan => "vulkan",
            GpuApi::Gl => "gl",
            GpuApi::Metal => "metal",
            GpuApi::Dx12 => "dx12",
        }
    }

    /// The sets of wgpu backends to try, in order: the first that has an adapter is taken.
    fn tries(self) -> Vec<wgpu::Backends> {
        match self {
            GpuApi::Auto => match wgpu::Backends::from_env() {
                Some(env) => vec![env],
                None => vec![wgpu::Backends::PRIMARY, wgpu::Backends::GL],
            },
            GpuApi::Vulkan => vec![wgpu::Backends::VULKAN],
            GpuApi::Gl => vec![wgpu::Backends::GL],
            GpuApi::Metal => vec![wgpu::Backends::METAL],
            GpuApi::Dx12 => vec![wgpu::Backends::DX12],
        }
    }
}

/// The adapters of the first set of backends in `tries` that has any, best first.
fn find_adapters(api: GpuApi) -> Vec<wgpu::Adapter> {
    quiet_wayland();
    for backends in api.tries() {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        if !adapters.is_empty() {
            adapters.sort_by_key(|a| rank(a.get_info().device_type));
            return adapters;
        }
    }
    Vec::new()
}

/// What a summary records of an adapter.
fn describe_adapter(info: &wgpu::AdapterInfo) -> EngineInfo {
    EngineInfo::Gpu {
        adapter: info.name.clone(),
        driver: info.driver.clone(),
        driver_info: info.driver_info.clone(),
        api: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
    }
}

/// Vulkan drivers probe for a Wayland display even when headless, and print an error when
/// XDG_RUNTIME_DIR is unset; a plain temporary folder keeps them quiet.
fn quiet_wayland() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
}

/// Every adapter wgpu finds through each API, best first within an API, as a summary records
/// it.
pub fn adapters() -> Vec<EngineInfo> {
    GpuApi::EACH
        .iter()
        .flat_map(|&api| find_adapters(api))
        .map(|a| describe_adapter(&a.get_info()))
        .collect()
}

impl Gpu {
    /// Opens the best adapter `api` reaches; `None` when there is none.
    pub fn open_api(api: GpuApi) -> Result<Option<Gpu>> {
        let started = Instant::now();
        let Some(adapter) = find_adapters(api).into_iter().next() else {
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
            noteln!("amnav: GPU error: {e}");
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
            buffers: Default::default(),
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
            advance: build(if features.robots {
                "advance_robots"
            } else {
                "advance"
            }),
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

    /// The buffers made on the device so far (a session's step makes none).
    pub fn buffers_made(&self) -> u64 {
        self.buffers.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn count_buffer(&self) {
        self.buffers
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }

    /// Whether the adapter is a software rasterizer on the CPU (lavapipe).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// This adapter as an engine that splits its runs under `caps` as well as under the
    /// adapter's own limits.
    pub fn limited(&self, caps: GpuLimits) -> Limited<'_> {
        Limited { gpu: self, caps }
    }

    /// Plans the run, then for each chunk creates its buffers, steps it to the end and reads
    /// its results back.
    fn run_with(
        &self,
        compiled: &Compiled,
        options: &RunOptions,
        caps: GpuLimits,
    ) -> Result<Outcome> {
        let plan = plan::Plan::new(self, compiled, options, caps)?;
        let shared = buffers::Shared::new(self, compiled, &plan);
        let mut results = readback::Results::new(compiled, &plan, options);
        let progress = options.progress();
        for chunk in &plan.chunks {
            let mut stepper =
                GpuStepper::of_batch(self, compiled, &plan, chunk, &shared, &mut results.stats)?;
            let stepping = Instant::now();
            let watch = Watch {
                progress: &progress,
                options,
            };
            results.stats.dispatches += stepper.run_memory(u32::MAX, Some(&watch))?;
            results.seconds += stepping.elapsed().as_secs_f64();
            results.take_chunk(self, compiled, &plan, chunk, stepper.chunk(), &progress)?;
        }
        results.finish(self, &plan, &shared)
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

    /// The largest buffer one binding may hold on this adapter, in bytes.
    fn max_binding(&self) -> u64 {
        self.limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
    }
}

impl Engine for Gpu {
    fn name(&self) -> &'static str {
        "gpu"
    }

    fn describe(&self) -> String {
        format!("GPU, {}", self.adapter_name())
    }

    fn info(&self) -> EngineInfo {
        describe_adapter(&self.info)
    }

    fn chunk_instances(&self, stride: usize) -> Option<usize> {
        Some(Gpu::chunk_instances(self, stride))
    }

    fn run(&self, compiled: &Compiled, options: &RunOptions) -> Result<Outcome> {
        self.run_with(compiled, options, GpuLimits::default())
    }
}

/// An adapter whose runs are split under caps of the caller's ([`Gpu::limited`]).
pub struct Limited<'a> {
    gpu: &'a Gpu,
    caps: GpuLimits,
}

impl Engine for Limited<'_> {
    fn name(&self) -> &'static str {
        self.gpu.name()
    }

    fn describe(&self) -> String {
        self.gpu.describe()
    }

    fn info(&self) -> EngineInfo {
        self.gpu.info()
    }

    fn chunk_instances(&self, stride: usize) -> Option<usize> {
        let adapter = Gpu::chunk_instances(self.gpu, stride);
        Some(
            self.caps
                .max_chunk
                .map_or(adapter, |c| adapter.min(c.max(1))),
        )
    }

    fn run(&self, compiled: &Compiled, options: &RunOptions) -> Result<Outcome> {
        self.gpu.run_with(compiled, options, self.caps)
    }
}
