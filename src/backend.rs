//! Choosing where a batch runs: `--backend auto|cpu|gpu`. `auto` takes a GPU adapter when there
//! is one, a hardware GPU before a software one, and otherwise the CPU path, saying so.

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
                Ok(Some(gpu)) => Ok(Backend::Gpu(Box::new(gpu))),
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
            Backend::Cpu => Ok((run_cpu(compiled, trace, progress), None)),
            Backend::Gpu(gpu) => {
                let (outcome, stats) = gpu.run_split(compiled, trace, progress, split)?;
                Ok((outcome, Some(stats)))
            }
        }
    }
}
