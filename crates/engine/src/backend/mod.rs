//! Choosing where a batch runs: `--backend auto|cpu|gpu`. `auto` takes a hardware GPU when
//! there is one and otherwise the CPU path, saying so. A software adapter (lavapipe, which runs
//! Vulkan on the same CPU cores) is used only when asked for with `--backend gpu`: measured on
//! it, the GPU path runs several times slower than the CPU path, so `auto` does not take it.

mod cpu;

pub use cpu::{check_threads, set_threads, Cpu};

use crate::batch::Engine;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::stdout::noteln;

/// What `--backend` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// A hardware GPU when there is one, otherwise the CPU path.
    Auto,
    /// The CPU path.
    Cpu,
    /// The best GPU adapter, software ones included; an error without one.
    Gpu,
}

/// A backend, whichever it is.
pub type Backend = Box<dyn Engine>;

/// Opens the best GPU adapter, or says how to get one.
pub fn open_gpu() -> Result<Gpu> {
    use crate::gpu::GpuApi;
    match Gpu::open()? {
        Some(gpu) => Ok(gpu),
        None => Err(Error::Flag {
            flag: "--backend gpu".into(),
            reason: match crate::gpu::api() {
                GpuApi::Auto | GpuApi::Vulkan => {
                    "no GPU adapter was found (install a Vulkan driver, such as mesa-vulkan-drivers)".into()
                }
                GpuApi::Gl => "no GPU adapter was found through OpenGL (install an EGL driver, such as libegl-mesa0)".into(),
                api @ (GpuApi::Metal | GpuApi::Dx12) => format!(
                    "no GPU adapter was found through --gpu-api {} ({}): give --gpu-api auto",
                    api.name(),
                    if api == GpuApi::Metal { "Metal is macOS's" } else { "Direct3D 12 is Windows'" }
                ),
            },
        }),
    }
}

/// Opens the backend a choice names. `auto` without a hardware adapter prints one line and
/// uses the CPU path; `gpu` without an adapter is an error.
pub fn open(choice: BackendChoice) -> Result<Backend> {
    match choice {
        BackendChoice::Cpu => Ok(Box::new(Cpu)),
        BackendChoice::Gpu => Ok(Box::new(open_gpu()?)),
        BackendChoice::Auto => match Gpu::open() {
            Ok(Some(gpu)) if !gpu.is_software() => Ok(Box::new(gpu)),
            Ok(Some(gpu)) => {
                noteln!(
                    "amnav: only a software GPU adapter ({}) found; using the faster CPU path (--backend gpu takes the adapter)",
                    gpu.info.name
                );
                Ok(Box::new(Cpu))
            }
            Ok(None) => {
                noteln!("amnav: no GPU adapter found; using the CPU path");
                Ok(Box::new(Cpu))
            }
            Err(e) => {
                noteln!("amnav: the GPU could not be used ({e}); using the CPU path");
                Ok(Box::new(Cpu))
            }
        },
    }
}
