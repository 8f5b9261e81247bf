//! The GPU path's one driver, [`GpuStepper`]: one chunk of instances in the adapter's
//! buffers, its pipelines built once, advanced by dispatches of at most the loop cap's steps.
//! A batch steps each of its chunks under the memory until every instance is done
//! (`Gpu::run_with`); a session keeps its one chunk and steps it a call at a time.
//!
//! A call runs `init` (which builds only the memories not yet built) when anything was reset,
//! writes an agent's actions, dispatches `advance` (which, under an agent, writes each
//! environment's sight as it stores its state) and reads back the sights alone, 64 bytes an
//! environment, through a staging buffer made with the chunk: a step makes no buffer. The
//! whole states are read only when asked for.

use super::buffers::{Chunk, Shared};
use super::dispatch::Readout;
use super::plan::{ChunkPlan, Plan};
use super::{Features, Gpu, GpuLimits, Pipelines};
use crate::batch::stepping::{whole_worlds_run, Control, Frame, See, Stepper, Watch, SEEN_RUN};
use crate::batch::{Compiled, GpuStats, RunOptions};
use crate::error::{Error, Result};
use amnav_kernel::layout::{Instance, Move, Sight, State, TrialRecord};
use bytemuck::Zeroable;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The adapter a stepper runs on: one it shares (the Python package opens one per API), or one
/// it borrows (the tests' adapters, opened once for the process; a batch's).
pub enum GpuHandle<'g> {
    /// Shared with whoever opened it.
    Owned(Arc<Gpu>),
    /// Borrowed: opened once for the process, or by the batch that runs on it.
    Shared(&'g Gpu),
}

impl From<Gpu> for GpuHandle<'_> {
    fn from(gpu: Gpu) -> Self {
        GpuHandle::Owned(Arc::new(gpu))
    }
}

impl From<Arc<Gpu>> for GpuHandle<'_> {
    fn from(gpu: Arc<Gpu>) -> Self {
        GpuHandle::Owned(gpu)
    }
}

impl<'g> From<&'g Gpu> for GpuHandle<'g> {
    fn from(gpu: &'g Gpu) -> Self {
        GpuHandle::Shared(gpu)
    }
}

impl std::ops::Deref for GpuHandle<'_> {
    type Target = Gpu;
    fn deref(&self) -> &Gpu {
        match self {
            GpuHandle::Owned(g) => g,
            GpuHandle::Shared(g) => g,
        }
    }
}

/// One chunk of environments on the GPU: a session's, advanced a call at a time, or one of a
/// batch's, run to its end.
pub struct GpuStepper<'g> {
    gpu: GpuHandle<'g>,
    chunk: Chunk,
    pipelines: Arc<Pipelines>,
    /// Steps one dispatch may run (lavapipe's loop cap).
    steps: u32,
    stride: usize,
    /// Some environment was reset (or none has run) since the last `init`.
    reset: bool,
    /// The worlds hold several robots (`advance_robots` steps them).
    robots: bool,
    /// The states as last read back (none yet), and whether a call has run since.
    states: Vec<State>,
    stale: bool,
    /// The sights the last call read back (none yet).
    sights: Vec<Sight>,
    /// Bytes read back from the device so far.
    read: u64,
    /// A reset has changed a world of the chunk's order (`Chunk::order`) since its lane
    /// table was last written.
    reorder: bool,
    // A session's own, kept alive: the chunk's bind group refers to them.
    _shared: Option<Shared>,
}

impl GpuStepper<'static> {
    /// Uploads a compiled batch as one chunk, under the session's control.
    pub fn new(
        gpu: GpuHandle<'static>,
        compiled: Compiled,
        control: Control,
    ) -> Result<GpuStepper<'static>> {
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
        features.ordered = chunk.order.is_some();
        let pipelines = gpu.pipelines(features)?;
        // Resets move instances between worlds: the budget holds for the worst of them.
        let steps = super::plan::steps_over_every_world(&compiled);
        let mut stepper = GpuStepper::of(gpu, chunk, pipelines, steps, &compiled, features);
        stepper._shared = Some(shared);
        Ok(stepper)
    }
}

impl<'g> GpuStepper<'g> {
    /// Chunk `chunk` of a batch's run on `gpu`, uploaded, with the pipeline it needs; the
    /// seconds the pipeline and the upload took go to `stats`.
    pub(super) fn of_batch(
        gpu: &'g Gpu,
        compiled: &Compiled,
        plan: &Plan,
        chunk: &ChunkPlan,
        shared: &Shared,
        stats: &mut GpuStats,
    ) -> Result<GpuStepper<'g>> {
        let building = Instant::now();
        let features = plan.features(compiled, chunk);
        let pipelines = gpu.pipelines(features)?;
        stats.pipeline_seconds += building.elapsed().as_secs_f64();
        let upload = Instant::now();
        let buffers = Chunk::new(gpu, compiled, plan, chunk, shared)?;
        stats.upload_seconds += upload.elapsed().as_secs_f64();
        stats.chunks += 1;
        let steps = plan.steps;
        Ok(GpuStepper::of(
            gpu.into(),
            buffers,
            pipelines,
            steps,
            compiled,
            features,
        ))
    }

    fn of(
        gpu: GpuHandle<'g>,
        chunk: Chunk,
        pipelines: Arc<Pipelines>,
        steps: u32,
        compiled: &Compiled,
        features: Features,
    ) -> GpuStepper<'g> {
        GpuStepper {
            robots: features.robots,
            steps,
            stride: compiled.stride,
            reset: true,
            states: Vec::new(),
            stale: true,
            sights: Vec::new(),
            read: 0,
            reorder: false,
            gpu,
            chunk,
            pipelines,
            _shared: None,
        }
    }

    /// The chunk's buffers, to read a batch's results from.
    pub(super) fn chunk(&self) -> &Chunk {
        &self.chunk
    }

    /// One dispatch of `advance` with a budget of `budget` steps, and the copy `readout` asks
    /// for; with [`Readout::Unfinished`], the number of instances still unfinished after it.
    fn dispatch(&self, budget: u32, readout: Readout) -> Result<Option<u32>> {
        let gpu = &self.gpu;
        gpu.queue
            .write_buffer(&self.chunk.dispatch, 4, bytemuck::bytes_of(&budget));
        gpu.advance_once(&self.pipelines, &self.chunk, readout)
    }

    /// Builds the memories not yet built, then runs the built-in controller for at most
    /// `budget` steps, until every instance is done; the dispatches it took. A batch's `watch`
    /// hears of the instances done after each dispatch, and may stop it.
    pub(super) fn run_memory(&mut self, budget: u32, watch: Option<&Watch>) -> Result<usize> {
        if self.reset {
            let encoder = self.gpu.encode(&self.pipelines.init, &self.chunk);
            self.gpu.queue.submit([encoder.finish()]);
            self.reset = false;
        }
        let (count, mut done_before) = (self.chunk.count, 0);
        self.dispatch_for(budget, true, Readout::Nothing, |unfinished| {
            let Some(watch) = watch else {
                return Ok(());
            };
            let done = count - unfinished as usize;
            watch.progress.advance((done - done_before) as u64, 0);
            done_before = done;
            if unfinished > 0 && watch.options.stopped() {
                return Err(Error::Interrupted);
            }
            Ok(())
        })
    }

    /// Dispatches `advance` for `budget` steps, at most the loop cap's a dispatch, the last
    /// with the copy `last` asks for; the dispatches it took. With `until_done`, each dispatch
    /// but a last one counts the instances still unfinished, tells `heard` and ends the loop
    /// at none.
    fn dispatch_for(
        &mut self,
        budget: u32,
        until_done: bool,
        last: Readout,
        mut heard: impl FnMut(u32) -> Result<()>,
    ) -> Result<usize> {
        self.stale = true;
        let (mut left, mut dispatches) = (budget, 0);
        while left > 0 {
            let now = left.min(self.steps);
            left -= now;
            let readout = match (left, until_done) {
                (0, _) => last,
                (_, true) => Readout::Unfinished,
                (_, false) => Readout::Nothing,
            };
            let unfinished = self.dispatch(now, readout)?;
            dispatches += 1;
            if let Some(unfinished) = unfinished {
                heard(unfinished)?;
                if unfinished == 0 {
                    break;
                }
            }
        }
        Ok(dispatches)
    }
}

impl GpuStepper<'_> {
    /// The bytes of the chunk's sights.
    fn sight_bytes(&self) -> u64 {
        (self.chunk.count * std::mem::size_of::<Sight>()) as u64
    }

    /// Reads the sights back from the session's staging buffer, where the step's last
    /// dispatch copied them ([`Readout::Sights`]).
    fn read_sights(&mut self) -> Result<()> {
        self.sights.resize(self.chunk.count, Sight::zeroed());
        let read = &self.chunk.agent.sights_read;
        self.gpu
            .map_into(read, bytemuck::cast_slice_mut(&mut self.sights))?;
        self.read += self.sight_bytes();
        Ok(())
    }
}

impl Stepper for GpuStepper<'_> {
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
        if let Some(order) = &mut self.chunk.order {
            order.set(env, instance.world);
            self.reorder = true;
        }
        Ok(())
    }

    fn advance(
        &mut self,
        control: Control,
        actions: &[u32],
        moves: Option<&[Move]>,
        budget: u32,
        seen: Option<(&See<'_>, Frame<'_>)>,
    ) -> Result<u64> {
        if let (true, Some(order)) = (self.reorder, &mut self.chunk.order) {
            let lanes = order.sort();
            self.gpu
                .queue
                .write_buffer(&self.chunk.lanes, 0, bytemuck::cast_slice(lanes));
            self.reorder = false;
        }
        if control == Control::Memory {
            // The built-in controller's records are what it gives: nothing to see.
            self.run_memory(budget, None)?;
            return Ok(0);
        }
        // Under an agent `advance` builds the new episodes' memories itself (in one world of
        // several robots, `init` does).
        if self.reset && self.robots {
            let encoder = self.gpu.encode(&self.pipelines.init, &self.chunk);
            self.gpu.queue.submit([encoder.finish()]);
        }
        self.reset = false;
        let (queue, agent) = (&self.gpu.queue, &self.chunk.agent);
        queue.write_buffer(&agent.actions, 0, bytemuck::cast_slice(actions));
        if let Some(moves) = moves {
            queue.write_buffer(&agent.moves, 0, bytemuck::cast_slice(moves));
        }
        // The sights are copied out in the last dispatch's submission: one submission a step
        // (a step's budget is never 0, so there is a last dispatch).
        debug_assert!(budget > 0, "an agent's step dispatches");
        let sights = Readout::Sights(self.sight_bytes());
        self.dispatch_for(budget, false, sights, |_| Ok(()))?;
        self.read_sights()?;
        let Some((see, frame)) = seen else {
            return Ok(0);
        };
        // Runs of whole worlds, seen in parallel.
        let size = whole_worlds_run(SEEN_RUN, frame.robots);
        Ok((self.sights.par_chunks(size))
            .zip(frame.split(size))
            .enumerate()
            .map(|(k, (sights, frame))| see(k * size, sights, frame))
            .sum())
    }

    fn states(&mut self) -> Result<&[State]> {
        if self.stale {
            self.states.resize(self.chunk.count, State::zeroed());
            let size = (self.states.len() * std::mem::size_of::<State>()) as u64;
            let bytes = self.gpu.read_back(&self.chunk.states, size)?;
            self.read += size;
            bytemuck::cast_slice_mut::<State, u8>(&mut self.states).copy_from_slice(&bytes);
            self.stale = false;
        }
        Ok(&self.states)
    }

    fn records(&mut self) -> Result<Vec<TrialRecord>> {
        let n = self.chunk.count * self.stride;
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
