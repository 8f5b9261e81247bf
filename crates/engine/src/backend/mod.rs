//! Choosing where a batch runs: `--backend auto|cpu|gpu`. `auto` takes a hardware GPU when
//! there is one and otherwise the CPU path, saying so. A software adapter (lavapipe, which runs
//! Vulkan on the same CPU cores) is used only when asked for with `--backend gpu`: measured on
//! it, the GPU path runs several times slower than the CPU path, so `auto` does not take it.

mod cpu;

pub use cpu::{check_threads, Cpu, CpuStepper};

use crate::batch::Engine;
use crate::error::{Error, Result};
use crate::gpu::{Gpu, GpuApi};
use crate::stdout::noteln;

/// What `--backend` asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BackendChoice {
    /// A hardware GPU when there is one, otherwise the CPU path.
    #[default]
    Auto,
    /// The CPU path.
    Cpu,
    /// The best GPU adapter, software ones included; an error without one.
    Gpu,
}

/// A backend, whichever it is.
pub type Backend = Box<dyn Engine>;

/// Where a command's batches run, and on what: the backend, the graphics API the GPU is
/// reached through, and the CPU's worker threads. There are no process-wide settings: each
/// command or call opens its engine from its own spec ([`EngineSpec::open`]) and does its work
/// on the spec's own thread pool ([`EngineSpec::install`]), as a physics pipeline owns its
/// pool.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EngineSpec {
    /// The backend: `auto`, `cpu` or `gpu`.
    pub backend: BackendChoice,
    /// The graphics API a GPU is reached through.
    pub api: GpuApi,
    /// The CPU's worker threads; `None` is one per core.
    pub threads: Option<usize>,
}

/// The process that first used rayon's shared pool (or loaded the Python package).
static FIRST_PROCESS: std::sync::OnceLock<u32> = std::sync::OnceLock::new();

/// Notes this process as the one whose shared pool is alive: called before the shared pool
/// is first used, and when the Python package is imported.
pub fn note_process() {
    FIRST_PROCESS.get_or_init(std::process::id);
}

/// Whether this process was forked from one that used rayon's shared pool: that pool's
/// workers did not survive the fork (a child has only the thread that forked), so work sent to
/// it would wait forever. Such a process builds a pool of its own for each command.
pub fn forked() -> bool {
    FIRST_PROCESS
        .get()
        .is_some_and(|&first| first != std::process::id())
}

impl EngineSpec {
    /// The CPU path on every core.
    pub fn cpu() -> EngineSpec {
        EngineSpec {
            backend: BackendChoice::Cpu,
            ..EngineSpec::default()
        }
    }

    /// Refuses a thread count of 0, or more than 8 per core.
    pub fn check(&self) -> Result<()> {
        self.threads.map_or(Ok(()), check_threads)
    }

    /// A thread pool of the spec's own: `threads` workers, or one per core.
    pub fn pool(&self) -> Result<rayon::ThreadPool> {
        self.check()?;
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(threads) = self.threads {
            builder = builder.num_threads(threads);
        }
        builder.build().map_err(|e| Error::Option {
            name: "threads".into(),
            reason: format!("cannot start the thread pool: {e}"),
        })
    }

    /// Runs `work` on the spec's threads: on a pool of its own when `threads` is given (or in
    /// a [`forked`] process), otherwise on the shared pool of one worker per core.
    pub fn install<T: Send>(&self, work: impl FnOnce() -> T + Send) -> Result<T> {
        match self.threads {
            Some(_) => Ok(self.pool()?.install(work)),
            None if forked() => Ok(self.pool()?.install(work)),
            None => {
                note_process();
                Ok(work())
            }
        }
    }

    /// Opens the best GPU adapter of the spec's API, or says how to get one.
    pub fn open_gpu(&self) -> Result<Gpu> {
        match Gpu::open_api(self.api)? {
            Some(gpu) => Ok(gpu),
            None => Err(self.no_gpu()),
        }
    }

    /// Why `backend = gpu` found no adapter through the spec's API, and how to get one: what
    /// to install, or which `gpu_api` to give.
    pub fn no_gpu(&self) -> Error {
        Error::Option {
            name: "backend gpu".into(),
            reason: match self.api {
                GpuApi::Auto | GpuApi::Vulkan => {
                    "no GPU adapter was found (install a Vulkan driver, such as mesa-vulkan-drivers)".into()
                }
                GpuApi::Gl => "no GPU adapter was found through OpenGL (install an EGL driver, such as libegl-mesa0)".into(),
                api @ (GpuApi::Metal | GpuApi::Dx12) => format!(
                    "no GPU adapter was found through ⟨gpu_api {}⟩ ({}): give ⟨gpu_api auto⟩",
                    api.name(),
                    if api == GpuApi::Metal { "Metal is macOS's" } else { "Direct3D 12 is Windows'" }
                ),
            },
        }
    }

    /// Opens the backend the spec names. `auto` without a hardware adapter prints one line and
    /// uses the CPU path; `gpu` without an adapter is an error.
    pub fn open(&self) -> Result<Backend> {
        let software = |gpu: &Gpu| gpu.is_software().then(|| gpu.info.name.clone());
        Ok(match self.choose(Gpu::open_api, software)? {
            Chosen::Gpu(gpu) => Box::new(gpu),
            Chosen::Cpu(why) => {
                if let Some(why) = why {
                    noteln!("amnav: {why}");
                }
                Box::new(Cpu)
            }
        })
    }

    /// The backend the spec names, the GPU found by `open` (which may keep the GPUs it opened,
    /// as the Python package does; `software` names an adapter that is a software one): the
    /// one rule every front end opens a backend by. `auto` takes a hardware adapter and
    /// otherwise the CPU path, saying why; `gpu` takes any adapter, and without one is an
    /// error.
    pub fn choose<G>(
        &self,
        open: impl FnOnce(GpuApi) -> Result<Option<G>>,
        software: impl Fn(&G) -> Option<String>,
    ) -> Result<Chosen<G>> {
        match self.backend {
            BackendChoice::Cpu => Ok(Chosen::Cpu(None)),
            BackendChoice::Gpu => match open(self.api)? {
                Some(gpu) => Ok(Chosen::Gpu(gpu)),
                None => Err(self.no_gpu()),
            },
            BackendChoice::Auto => Ok(match open(self.api) {
                Ok(Some(gpu)) => match software(&gpu) {
                    None => Chosen::Gpu(gpu),
                    Some(name) => Chosen::Cpu(Some(format!(
                        "only a software GPU adapter ({name}) found; using the faster CPU path (⟨backend gpu⟩ takes the adapter)"
                    ))),
                },
                Ok(None) => Chosen::Cpu(Some("no GPU adapter found; using the CPU path".into())),
                Err(e) => Chosen::Cpu(Some(format!(
                    "the GPU could not be used ({e}); using the CPU path"
                ))),
            }),
        }
    }
}

/// The backend [`EngineSpec::choose`] took: a GPU, or the CPU path (with why, when `auto`
/// found no hardware adapter).
pub enum Chosen<G> {
    /// The GPU.
    Gpu(G),
    /// The CPU path.
    Cpu(Option<String>),
}
