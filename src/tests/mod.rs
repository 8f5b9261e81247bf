//! The unit tests of the engine's internals, one file per contract: each opens with what
//! it guards. The tests of the binary and the public API are in `tests/`.

mod architecture;
mod determinism;
mod fixed_point;
mod gpu;
mod grid;
mod learning;
mod memory;
mod movers;
mod options;
mod robots;
mod schema;
mod session;
mod shaders;
mod sonar;
mod sweep;
mod worlds;

use amnav_engine::backend::Cpu;
use amnav_engine::batch::{Compiled, Engine, HeatGrids, Outcome, RunOptions};
use amnav_engine::gpu::{Gpu, GpuLimits};
use amnav_engine::progress::Progress;

/// How a test runs a batch: what it keeps and counts, and the GPU's caps.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Setup {
    pub max_chunk: Option<usize>,
    pub steps_per_dispatch: Option<u32>,
    pub keep_states: bool,
    pub heat: Option<HeatGrids>,
}

impl Setup {
    fn options(&self, trace: &[usize]) -> RunOptions {
        RunOptions {
            trace: trace.to_vec(),
            keep_states: self.keep_states,
            heat: self.heat,
            progress: None,
            stop: None,
        }
    }

    fn caps(&self) -> GpuLimits {
        GpuLimits {
            max_chunk: self.max_chunk,
            steps_per_dispatch: self.steps_per_dispatch,
        }
    }
}

/// Runs a batch on the CPU path.
pub(crate) fn run_cpu(compiled: &Compiled, trace: &[usize], _: &Progress, setup: Setup) -> Outcome {
    Cpu.run(compiled, &setup.options(trace))
        .expect("the CPU path does not fail")
}

/// Runs a batch on the GPU, under the setup's caps.
pub(crate) fn run_gpu(
    gpu: &Gpu,
    compiled: &Compiled,
    trace: &[usize],
    setup: Setup,
) -> crate::Result<Outcome> {
    gpu.limited(setup.caps())
        .run(compiled, &setup.options(trace))
}
