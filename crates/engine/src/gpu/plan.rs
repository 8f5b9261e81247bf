//! The plan of a GPU run, made before any buffer exists: how many instances a chunk holds, how
//! many steps a dispatch runs, which instances are traced and how much room each needs, and
//! the chunks themselves. Everything that can make a run fail for its size fails here.

use super::{budget, Features, Gpu, GpuLimits};
use crate::batch::{Compiled, HeatGrids, RunOptions};
use crate::error::{Error, Result};
use amnav_kernel::layout::TraceEntry;
use std::collections::BTreeMap;

/// One chunk: instances of one world, or of many, by their index in the batch.
pub(super) struct ChunkPlan {
    /// The chunk's one world, bound as uniforms; `None` for a chunk of many worlds, bound as
    /// tables.
    pub world: Option<u32>,
    /// The chunk's instances, those of each world together, in batch order within a world.
    pub members: Vec<usize>,
}

/// A world with fewer instances than this in a batch of many worlds shares its chunks with
/// other worlds: a chunk a world is cheaper to read on lavapipe, but a chunk a handful of
/// instances would spend its time on dispatch and read-back.
pub const ONE_WORLD_CHUNK_MIN: usize = 512;

/// How a run is split and what it keeps.
pub(super) struct Plan {
    /// Decisions one dispatch advances an instance by, at most.
    pub steps: u32,
    /// The traced instances, sorted.
    pub traced: Vec<usize>,
    /// Trace entries each traced instance has room for: every decision of every trial.
    pub trace_capacity: u64,
    /// The heat map and contact sheet counted, if any.
    pub heat: Option<HeatGrids>,
    /// The chunks, in the order they run.
    pub chunks: Vec<ChunkPlan>,
}

impl Plan {
    pub fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        options: &RunOptions,
        caps: GpuLimits,
    ) -> Result<Plan> {
        let stride = compiled.stride;
        let n = compiled.instances.len();
        if !compiled.resume.is_empty() && compiled.resume.len() != n {
            return Err(Error::Gpu("one state to resume from per instance".into()));
        }
        let chunk = chunk_size(gpu, stride, caps)?;
        let steps = steps_per_dispatch(compiled, caps);
        let mut traced: Vec<usize> = options.trace.iter().copied().filter(|&i| i < n).collect();
        traced.sort_unstable();
        traced.dedup();
        let trace_capacity = trace_capacity(gpu, compiled, &traced)?;
        if let Some(grids) = options.heat {
            check_heat(gpu, compiled, grids)?;
        }
        Ok(Plan {
            steps,
            traced,
            trace_capacity,
            heat: options.heat,
            chunks: if compiled.instances.iter().any(|i| i.robots > 1) {
                robot_chunks(compiled, chunk)
            } else {
                chunks(compiled, chunk)
            },
        })
    }

    /// The parts of the model a chunk of this run uses: which pipeline it needs.
    pub fn features(&self, compiled: &Compiled, chunk: &ChunkPlan) -> Features {
        Features::of(
            compiled,
            !self.traced.is_empty(),
            self.heat.is_some(),
            chunk.world.is_none(),
        )
    }
}

/// Instances per chunk: the adapter's limit, capped by the caller's.
fn chunk_size(gpu: &Gpu, stride: usize, caps: GpuLimits) -> Result<usize> {
    let mut chunk = gpu.chunk_instances(stride);
    if let Some(c) = caps.max_chunk {
        chunk = chunk.min(c.max(1));
    }
    if chunk == 0 {
        return Err(Error::Gpu(format!(
            "one instance of {stride} trials needs more than this adapter's largest buffer"
        )));
    }
    Ok(chunk)
}

/// Steps per dispatch: the loop budget over the worst step of any (world, parameters) pair
/// the batch holds, capped by the caller's.
fn steps_per_dispatch(compiled: &Compiled, caps: GpuLimits) -> u32 {
    let pairs = compiled
        .instances
        .iter()
        .map(|i| (i.world, i.params))
        .collect::<std::collections::HashSet<_>>();
    let steps = steps_over(compiled, pairs);
    match caps.steps_per_dispatch {
        Some(s) => steps.min(s.max(1)),
        None => steps,
    }
}

/// Steps per dispatch over every world and parameter set of the batch, whichever instances
/// use them: a session's resets may put an instance in any of its worlds.
pub(super) fn steps_over_every_world(compiled: &Compiled) -> u32 {
    let worlds = 0..compiled.worlds.len() as u32;
    let pairs = worlds.flat_map(|w| (0..compiled.params.len() as u32).map(move |p| (w, p)));
    steps_over(compiled, pairs)
}

/// The loop budget over the worst step of the (world, parameters) pairs given.
fn steps_over(compiled: &Compiled, pairs: impl IntoIterator<Item = (u32, u32)>) -> u32 {
    // A batch of worlds of several robots steps them all in lockstep (`advance_robots`).
    let robots = compiled
        .instances
        .iter()
        .map(|i| i.robots)
        .max()
        .unwrap_or(1);
    let pairs = pairs.into_iter().map(|(w, p)| {
        let world = compiled.worlds[w as usize];
        let first = world.first_obstacle as usize;
        let obstacles = &compiled.obstacles[first..first + world.obstacle_count as usize];
        (world, obstacles, compiled.params[p as usize])
    });
    budget::steps_per_dispatch(pairs, robots)
}

/// Entries of room per traced instance, checked against the adapter's largest buffer.
fn trace_capacity(gpu: &Gpu, compiled: &Compiled, traced: &[usize]) -> Result<u64> {
    let capacity_bytes = traced
        .iter()
        .map(|&i| budget::trace_bytes(&compiled.params[compiled.instances[i].params as usize]))
        .max()
        .unwrap_or(0);
    let max_binding = gpu.max_binding();
    if capacity_bytes * traced.len() as u64 > max_binding {
        return Err(Error::Gpu(format!(
            "tracing {} instances needs {} MiB, more than the adapter's largest buffer ({} MiB): trace fewer instances or lower max_decisions",
            traced.len(),
            (capacity_bytes * traced.len() as u64) >> 20,
            max_binding >> 20
        )));
    }
    let capacity = capacity_bytes / std::mem::size_of::<TraceEntry>() as u64;
    if capacity > u32::MAX as u64 {
        return Err(Error::Gpu(
            "a traced instance has too many decisions to trace on the GPU".into(),
        ));
    }
    Ok(capacity)
}

fn check_heat(gpu: &Gpu, compiled: &Compiled, grids: HeatGrids) -> Result<()> {
    if grids.heat.panels as usize != compiled.stride || compiled.worlds.len() != 1 {
        return Err(Error::Gpu(
            "a heat map needs a batch of one world and one panel per trial".into(),
        ));
    }
    if grids.len() as u64 * 4 > gpu.max_binding() {
        let h = grids.heat;
        return Err(Error::Gpu(format!(
            "a heat map of {} x {} x {} pixels{} needs more than the adapter's largest buffer: lower ⟨image_size⟩{}",
            h.width, h.height, h.panels,
            if grids.swarm.is_some() { " and the swarm's samples" } else { "" },
            if grids.swarm.is_some() { " or ⟨swarm⟩" } else { "" }
        )));
    }
    Ok(())
}

/// The chunks. A world with many instances (or the one world of a batch) gets chunks of its
/// own, so that every read of its geometry has the same address in all invocations (a fast
/// path on lavapipe); the worlds with few share chunks of many worlds, their instances kept
/// together by world.
fn chunks(compiled: &Compiled, chunk: usize) -> Vec<ChunkPlan> {
    let mut by_world: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (i, inst) in compiled.instances.iter().enumerate() {
        by_world.entry(inst.world).or_default().push(i);
    }
    let one_world = by_world.len() == 1;
    let mut plans = Vec::new();
    let mut pooled: Vec<usize> = Vec::new();
    for (world, list) in by_world {
        if one_world || list.len() >= ONE_WORLD_CHUNK_MIN {
            plans.extend(list.chunks(chunk).map(|members| ChunkPlan {
                world: Some(world),
                members: members.to_vec(),
            }));
        } else {
            pooled.extend(list);
        }
    }
    plans.extend(pooled.chunks(chunk).map(|members| ChunkPlan {
        world: None,
        members: members.to_vec(),
    }));
    plans
}

/// The chunks of a batch with worlds of several robots: a world's robots are never parted, and
/// every chunk reads its worlds from the tables. A chunk holds three quarters of `chunk`
/// instances at most, for the lanes its workgroups leave empty ([`super::buffers`]).
fn robot_chunks(compiled: &Compiled, chunk: usize) -> Vec<ChunkPlan> {
    let most = (chunk * 3 / 4).max(amnav_kernel::layout::MAX_ROBOTS);
    let mut plans = Vec::new();
    let mut members: Vec<usize> = Vec::new();
    for (i, inst) in compiled.instances.iter().enumerate() {
        if inst.robot == 0 && !members.is_empty() && members.len() + inst.robots as usize > most {
            plans.push(ChunkPlan {
                world: None,
                members: std::mem::take(&mut members),
            });
        }
        members.push(i);
    }
    if !members.is_empty() {
        plans.push(ChunkPlan {
            world: None,
            members,
        });
    }
    plans
}
