//! A session's GPU stepper: one chunk of every environment, its buffers and pipelines built
//! once and kept. A reset writes the environments' instances and zeroed states; each call then
//! runs `init` (which builds only the memories not yet built) when anything was reset, writes
//! the agent's actions, dispatches `advance` (which, under an agent, writes each environment's
//! sight as it stores its state) and reads back the sights alone, 64 bytes an environment,
//! through a staging buffer made with the session: a step makes no buffer. The whole states
//! are read only when asked for.

use super::buffers::{Chunk, Shared};
use super::plan::{ChunkPlan, Plan};
use super::{Features, Gpu, GpuLimits, Pipelines};
use crate::batch::stepping::{Control, See, Seen, Stepper};
use crate::batch::{Compiled, RunOptions};
use crate::error::{Error, Result};
use crate::layout::{Instance, Move, Sight, State, TrialRecord};
use bytemuck::Zeroable;
use rayon::prelude::*;
use std::sync::Arc;

/// The adapter a session runs on: one it shares (the Python package opens one per API), or
/// one opened once for the whole process (the tests' adapters).
pub enum GpuHandle {
    /// Shared with whoever opened it.
    Owned(Arc<Gpu>),
    /// Opened once for the process.
    Shared(&'static Gpu),
}

impl From<Gpu> for GpuHandle {
    fn from(gpu: Gpu) -> Self {
        GpuHandle::Owned(Arc::new(gpu))
    }
}

impl From<Arc<Gpu>> for GpuHandle {
    fn from(gpu: Arc<Gpu>) -> Self {
        GpuHandle::Owned(gpu)
    }
}

impl From<&'static Gpu> for GpuHandle {
    fn from(gpu: &'static Gpu) -> Self {
        GpuHandle::Shared(gpu)
    }
}

impl std::ops::Deref for GpuHandle {
    type Target = Gpu;
    fn deref(&self) -> &Gpu {
        match self {
            GpuHandle::Owned(g) => g,
            GpuHandle::Shared(g) => g,
        }
    }
}

/// A stepping session's environments on the GPU: one chunk, advanced a call at a time.
pub struct GpuStepper {
    gpu: GpuHandle,
    chunk: Chunk,
    pipelines: Arc<Pipelines>,
    /// Steps one dispatch may run (lavapipe's loop cap).
    steps: u32,
    stride: usize,
    /// Some environment was reset since the last `init`.
    reset: bool,
    /// The worlds hold several robots (`advance_robots` steps them).
    robots: bool,
    /// The states as last read back, and whether a call has run since.
    states: Vec<State>,
    stale: bool,
    /// The sights the last call read back.
    sights: Vec<Sight>,
    /// Bytes read back from the device so far.
    read: u64,
    // Kept alive: the chunk's bind group refers to them.
    _shared: Shared,
}

impl GpuStepper {
    /// Uploads a compiled batch as one chunk, under the session's control.
    pub fn new(gpu: GpuHandle, compiled: Compiled, control: Control) -> Result<GpuStepper> {
        let plan = Plan::new(
            &gpu,
            &compiled,
            &RunOptions::default(),
            GpuLimits::default(),
        )?;
        let n = compiled.instances.len();
        if plan.chunks.len() > 1 {
            return Err(Error::Gpu(format!(
                "a session of {n} environments needs more than one chunk of this adapter's buffers: use fewer environments"
            )));
        }
        let one_world = compiled.worlds.len() == 1;
        let chunk_plan = ChunkPlan {
            world: one_world.then_some(0),
            members: (0..n).collect(),
        };
        let shared = Shared::new(&gpu, &compiled, &plan);
        let chunk = Chunk::for_session(&gpu, &compiled, &plan, &chunk_plan, &shared)?;
        let mut features = Features::of(&compiled, false, false, !one_world);
        if let Control::Agent { retreat } = control {
            features.external = true;
            features.external_retreat = retreat;
        }
        let pipelines = gpu.pipelines(features)?;
        Ok(GpuStepper {
            robots: features.robots,
            // Resets move instances between worlds: the budget holds for the worst of them.
            steps: super::plan::steps_over_every_world(&compiled),
            stride: compiled.stride,
            reset: true,
            states: vec![State::zeroed(); n],
            stale: true,
            sights: vec![Sight::zeroed(); n],
            read: 0,
            gpu,
            chunk,
            pipelines,
            _shared: shared,
        })
    }

    /// One dispatch of `advance` with a budget of `budget` steps; with `count`, the number of
    /// instances still unfinished after it.
    fn dispatch(&self, budget: u32, count: bool) -> Result<Option<u32>> {
        let gpu = &self.gpu;
        gpu.queue
            .write_buffer(&self.chunk.dispatch, 4, bytemuck::bytes_of(&budget));
        gpu.advance_once(&self.pipelines, &self.chunk, count)
    }
}

impl GpuStepper {
    /// Reads the sights back through the session's staging buffer.
    fn read_sights(&mut self) -> Result<()> {
        let gpu = &self.gpu;
        let bytes = (self.sights.len() * std::mem::size_of::<Sight>()) as u64;
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let (sights, read) = (&self.chunk.agent.sights, &self.chunk.agent.sights_read);
        encoder.copy_buffer_to_buffer(sights, 0, read, 0, bytes);
        gpu.queue.submit([encoder.finish()]);
        gpu.map_into(read, bytemuck::cast_slice_mut(&mut self.sights))?;
        self.read += bytes;
        Ok(())
    }
}

impl Stepper for GpuStepper {
    fn write(&mut self, env: usize, instance: Instance, state: State) -> Result<()> {
        let queue = &self.gpu.queue;
        let at = |size: usize| (env * size) as u64;
        queue.write_buffer(
            &self.chunk.instances,
            at(std::mem::size_of::<Instance>()),
            bytemuck::bytes_of(&instance),
        );
        queue.write_buffer(
            &self.chunk.states,
            at(std::mem::size_of::<State>()),
            bytemuck::bytes_of(&state),
        );
        self.reset = true;
        self.stale = true;
        Ok(())
    }

    fn advance(
        &mut self,
        control: Control,
        actions: &[u32],
        moves: Option<&[Move]>,
        budget: u32,
        see: &See<'_>,
        seen: &mut [Seen],
    ) -> Result<()> {
        // Under an agent `advance` builds the new episodes' memories itself (in one world of
        // several robots, `init` does).
        if self.reset && (control == Control::Memory || self.robots) {
            let encoder = self.gpu.encode(&self.pipelines.init, &self.chunk);
            self.gpu.queue.submit([encoder.finish()]);
            self.reset = false;
        }
        if let Control::Agent { .. } = control {
            let (queue, agent) = (&self.gpu.queue, &self.chunk.agent);
            queue.write_buffer(&agent.actions, 0, bytemuck::cast_slice(actions));
            if let Some(moves) = moves {
                queue.write_buffer(&agent.moves, 0, bytemuck::cast_slice(moves));
            }
        }
        // The built-in controller may be asked for many steps: dispatches of at most the
        // loop cap's steps, until every instance is done.
        let memory = control == Control::Memory;
        let mut left = budget;
        while left > 0 {
            let now = left.min(self.steps);
            left -= now;
            if self.dispatch(now, memory && left > 0)? == Some(0) {
                break;
            }
        }
        self.stale = true;
        if memory {
            // The built-in controller's records are what it gives: nothing to see.
            seen.fill(Seen::default());
            return Ok(());
        }
        self.read_sights()?;
        self.sights
            .par_iter()
            .zip(seen.par_iter_mut())
            .enumerate()
            .for_each(|(i, (s, seen))| *seen = see(i, s));
        Ok(())
    }

    fn states(&mut self) -> Result<&[State]> {
        if self.stale {
            let size = (self.states.len() * std::mem::size_of::<State>()) as u64;
            let bytes = self.gpu.read_back(&self.chunk.states, size)?;
            self.read += size;
            bytemuck::cast_slice_mut::<State, u8>(&mut self.states).copy_from_slice(&bytes);
            self.stale = false;
        }
        Ok(&self.states)
    }

    fn records(&mut self) -> Result<Vec<TrialRecord>> {
        let n = self.states.len() * self.stride;
        let size = (n * std::mem::size_of::<TrialRecord>()) as u64;
        let bytes = self.gpu.read_back(&self.chunk.records, size)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    fn bytes_read(&self) -> u64 {
        self.read
    }

    fn name(&self) -> &'static str {
        "gpu"
    }
}
