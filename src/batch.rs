//! Batches: a list of instances (world, parameters, seed), compiled to the flat arrays both
//! backends read, and run on the CPU with rayon. Each instance is a pure function of its own
//! inputs, so the records do not depend on the thread count, the batch or the order.

use crate::cpu::{trial::advance, Bindings};
use crate::error::Result;
use crate::fixed::Tables;
use crate::layout::{
    Edge, FixedParams, Instance, Obstacle, State, TraceEntry, TrialRecord, WorldHeader,
};
use crate::model::params::Params;
use crate::model::world::World;
use crate::progress::Progress;
use rayon::prelude::*;
use std::collections::HashMap;

/// One instance of a batch, by index into the batch's worlds and parameter sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    pub world: usize,
    pub params: usize,
    pub seed: u32,
}

/// What to run.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    pub worlds: Vec<World>,
    pub params: Vec<Params>,
    pub jobs: Vec<Job>,
}

/// A batch in the form the kernels read.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub worlds: Vec<WorldHeader>,
    pub obstacles: Vec<Obstacle>,
    pub edges: Vec<Edge>,
    pub params: Vec<FixedParams>,
    pub instances: Vec<Instance>,
    pub tables: Tables,
    /// Records per instance: the most trials of any parameter set.
    pub stride: usize,
}

impl Compiled {
    pub fn bindings(&self) -> Bindings<'_> {
        Bindings {
            worlds: &self.worlds,
            obstacles: &self.obstacles,
            edges: &self.edges,
            params: &self.params,
            tables: &self.tables,
        }
    }
}

/// What a run gives back.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `stride` records per instance, in instance order; those past an instance's trials are 0.
    pub records: Vec<TrialRecord>,
    pub stride: usize,
    /// The traced instances' decisions, by instance index.
    pub traces: HashMap<usize, Vec<TraceEntry>>,
    /// Decisions made, over all instances and trials.
    pub decisions: u64,
    /// Seconds spent stepping.
    pub seconds: f64,
}

impl Batch {
    /// The same world and parameters for seeds `seeds`.
    pub fn seeds(world: World, params: Params, seeds: impl IntoIterator<Item = u32>) -> Batch {
        Batch {
            worlds: vec![world],
            params: vec![params],
            jobs: seeds
                .into_iter()
                .map(|seed| Job {
                    world: 0,
                    params: 0,
                    seed,
                })
                .collect(),
        }
    }

    /// Validates every parameter set against the rules and every start against its robot,
    /// then lays the batch out as flat arrays.
    pub fn compile(&self) -> Result<Compiled> {
        for p in &self.params {
            p.validate()?;
        }
        let mut checked = std::collections::HashSet::new();
        for job in &self.jobs {
            if checked.insert((job.world, job.params)) {
                self.worlds[job.world].check_start(self.params[job.params].radius)?;
            }
        }
        let mut worlds = Vec::new();
        let mut obstacles = Vec::new();
        let mut edges = Vec::new();
        for w in &self.worlds {
            let mut header = w.header;
            header.first_obstacle = obstacles.len() as u32;
            let edge_base = edges.len() as u32;
            obstacles.extend(w.obstacles.iter().map(|o| Obstacle {
                first_edge: o.first_edge + edge_base,
                ..*o
            }));
            edges.extend_from_slice(&w.edges);
            worlds.push(header);
        }
        Ok(Compiled {
            worlds,
            obstacles,
            edges,
            params: self.params.iter().map(Params::to_fixed).collect(),
            instances: self
                .jobs
                .iter()
                .map(|j| Instance {
                    seed: j.seed,
                    world: j.world as u32,
                    params: j.params as u32,
                    trace_slot: crate::layout::NO_TRACE,
                })
                .collect(),
            tables: Tables::build(),
            stride: self
                .params
                .iter()
                .map(|p| p.trials as usize)
                .max()
                .unwrap_or(1),
        })
    }
}

/// Runs every instance to the end of its last trial on the CPU, tracing the instances in
/// `trace`.
pub fn run_cpu(compiled: &Compiled, trace: &[usize], progress: &Progress) -> Outcome {
    let start = std::time::Instant::now();
    let bindings = compiled.bindings();
    let stride = compiled.stride;
    let mut records = vec![TrialRecord::default(); compiled.instances.len() * stride];
    let traces: Vec<(usize, Vec<TraceEntry>)> = compiled
        .instances
        .par_iter()
        .zip(records.par_chunks_mut(stride))
        .enumerate()
        .filter_map(|(i, (instance, recs))| {
            let scene = bindings.scene(instance);
            let mut state: State = bytemuck::Zeroable::zeroed();
            let mut entries = trace.contains(&i).then(Vec::new);
            advance(
                &scene,
                instance,
                &mut state,
                u32::MAX,
                recs,
                entries.as_mut(),
            );
            let decisions: u64 = recs.iter().map(|r| r.decisions as u64).sum();
            progress.advance(1, decisions);
            entries.map(|e| (i, e))
        })
        .collect();
    let decisions = records.iter().map(|r| r.decisions as u64).sum();
    Outcome {
        records,
        stride,
        traces: traces.into_iter().collect(),
        decisions,
        seconds: start.elapsed().as_secs_f64(),
    }
}

impl Default for TrialRecord {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}
