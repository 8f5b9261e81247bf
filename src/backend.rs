//! Choosing where a batch runs: `--backend auto|cpu|gpu`. `auto` takes a hardware GPU when
//! there is one and otherwise the CPU path, saying so. A software adapter (lavapipe, which runs
//! Vulkan on the same CPU cores) is used only when asked for with `--backend gpu`: measured on
//! it, the GPU path runs several times slower than the CPU path, so `auto` does not take it.

use crate::batch::{run_cpu, Compiled, Outcome};
use crate::error::{Error, Result};
use crate::gpu::{Gpu, GpuStats, Split};
use crate::progress::Progress;
use serde_json::json;

/// What `--backend` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    Auto,
    Cpu,
    Gpu,
}

/// Where a batch runs.
pub enum Backend {
    Cpu,
    Gpu(Box<Gpu>),
}

impl Backend {
    /// Opens the backend a choice names. `auto` without an adapter prints one line and uses the
    /// CPU path; `gpu` without one is an error.
    pub fn open(choice: BackendChoice) -> Result<Backend> {
        match choice {
            BackendChoice::Cpu => Ok(Backend::Cpu),
            BackendChoice::Gpu => match Gpu::open()? {
                Some(gpu) => Ok(Backend::Gpu(Box::new(gpu))),
                None => Err(Error::Flag {
                    flag: "--backend gpu".into(),
                    reason: "no GPU adapter was found (install a Vulkan driver, such as mesa-vulkan-drivers)".into(),
                }),
            },
            BackendChoice::Auto => match Gpu::open() {
                Ok(Some(gpu)) if !gpu.is_software() => Ok(Backend::Gpu(Box::new(gpu))),
                Ok(Some(gpu)) => {
                    eprintln!(
                        "amnav: only a software GPU adapter ({}) found; using the faster CPU path (--backend gpu takes the adapter)",
                        gpu.info.name
                    );
                    Ok(Backend::Cpu)
                }
                Ok(None) => {
                    eprintln!("amnav: no GPU adapter found; using the CPU path");
                    Ok(Backend::Cpu)
                }

                Err(e) => {
                    eprintln!("amnav: the GPU could not be used ({e}); using the CPU path");
                    Ok(Backend::Cpu)
                }
            },
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu(_) => "gpu",
        }
    }

    /// One line: the backend and its adapter or threads.
    pub fn describe(&self) -> String {
        match self {
            Backend::Cpu => format!("CPU, {} threads", rayon::current_num_threads()),
            Backend::Gpu(gpu) => format!("GPU, {}", gpu.adapter_name()),
        }
    }

    /// The backend for summary files.
    pub fn json(&self) -> serde_json::Value {
        match self {
            Backend::Cpu => json!({ "name": "cpu", "threads": rayon::current_num_threads() }),
            Backend::Gpu(gpu) => json!({
                "name": "gpu",
                "adapter": gpu.info.name,
                "driver": gpu.info.driver,
                "driver_info": gpu.info.driver_info,
                "api": format!("{:?}", gpu.info.backend),
                "device_type": format!("{:?}", gpu.info.device_type),
            }),
        }
    }

    /// Runs a compiled batch.
    pub fn run(
        &self,
        compiled: &Compiled,
        trace: &[usize],
        progress: &Progress,
        split: Split,
    ) -> Result<(Outcome, Option<GpuStats>)> {
        match self {
            Backend::Cpu => Ok((run_cpu(compiled, trace, progress, split), None)),
            Backend::Gpu(gpu) => {
                let (outcome, stats) = gpu.run_split(compiled, trace, progress, split)?;
                Ok((outcome, Some(stats)))
            }
        }
    }
}
