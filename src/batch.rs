//! Batches: a list of instances (world, parameters, seed), compiled to the flat arrays both
//! backends read, and run on the CPU with rayon. Each instance is a pure function of its own
//! inputs, so the records do not depend on the thread count, the batch or the order.

use crate::cpu::trial::{advance, build_memory};
use crate::cpu::Bindings;

use crate::cpu::heat::{ContactSpec, Heat, HeatSpec};
use crate::error::Result;
use crate::fixed::Tables;
use crate::gpu::Split;
use crate::layout::STATE_DONE;
use crate::layout::{
    Edge, FixedParams, Instance, Obstacle, State, TraceEntry, TrialRecord, WorldHeader,
};
use crate::model::params::Params;
use crate::model::world::World;
use crate::progress::Progress;
use bytemuck::Zeroable;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::atomic::AtomicU32;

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
    /// Where each instance starts, when it goes on from an earlier run ([`Compiled::resume`]);
    /// empty for a fresh start.
    pub resume: Vec<State>,
}

impl Compiled {
    /// Makes each instance go on from the state an earlier run ended with (`Split::keep_states`)
    /// rather than from scratch: its memory carries over, and its next trial is the one after
    /// the last it ran, with the random stream of that trial. Raising `trials` in the parameter
    /// sets, or changing them between runs, gives a schedule of settings over the trials.
    pub fn resume(&mut self, states: &[State]) {
        assert_eq!(states.len(), self.instances.len(), "one state per instance");
        self.resume = states
            .iter()
            .map(|s| State {
                flags: s.flags & !STATE_DONE,
                ..*s
            })
            .collect();
    }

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
    /// Each instance's final state, when the run kept it (`Split::keep_states`).
    pub states: Vec<State>,
    /// Decisions made, over all instances and trials.
    pub decisions: u64,
    /// Seconds spent stepping.
    pub seconds: f64,
    /// The heat map's counts, when the run counted one (`HeatSpec::index` order).
    pub heat: Vec<u32>,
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

    /// Every world with every parameter set, for seeds 0..seeds: world-major, then parameters.
    pub fn grid(worlds: Vec<World>, params: Vec<Params>, seeds: u32) -> Batch {
        let mut jobs = Vec::new();
        for world in 0..worlds.len() {
            for p in 0..params.len() {
                jobs.extend((0..seeds).map(|seed| Job {
                    world,
                    params: p,
                    seed,
                }));
            }
        }
        Batch {
            worlds,
            params,
            jobs,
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
            resume: Vec::new(),
        })
    }
}

/// Runs every instance to the end of its last trial on the CPU, tracing the instances in
/// `trace`, counting the heat map and contact sheet `split.heat` when given and keeping the final
/// states when `split.keep_states` (the chunk and dispatch limits are the GPU's).
pub fn run_cpu(compiled: &Compiled, trace: &[usize], progress: &Progress, split: Split) -> Outcome {
    let start = std::time::Instant::now();
    let heat: Option<(HeatSpec, Option<ContactSpec>)> = split.heat;
    let cells = heat.map_or(0, |(h, c)| h.len() + c.map_or(0, |c| c.len()));
    let counts: Vec<AtomicU32> = (0..cells).map(|_| AtomicU32::new(0)).collect();
    let grid = heat.map(|(spec, contact)| Heat {
        spec,
        contact,
        counts: &counts,
    });
    let bindings = compiled.bindings();
    let stride = compiled.stride;
    let mut records = vec![TrialRecord::default(); compiled.instances.len() * stride];
    let kept = if split.keep_states {
        compiled.instances.len()
    } else {
        0
    };
    let mut states = vec![State::zeroed(); kept];
    let traces: Vec<(usize, Vec<TraceEntry>)> = compiled
        .instances
        .par_iter()
        .zip(records.par_chunks_mut(stride))
        .zip(
            states
                .par_iter_mut()
                .map(Some)
                .chain(rayon::iter::repeat_n((), compiled.instances.len() - kept).map(|_| None)),
        )
        .enumerate()
        .filter_map(|(i, ((instance, recs), kept))| {
            let scene = bindings.scene(instance);
            let mut state = match compiled.resume.get(i) {
                Some(s) => *s,
                None => {
                    let mut s = State::zeroed();
                    build_memory(&scene, instance, &mut s);
                    s
                }
            };
            let mut entries = trace.contains(&i).then(Vec::new);
            advance(
                &scene,
                instance,
                &mut state,
                u32::MAX,
                recs,
                entries.as_mut(),
                grid.as_ref(),
            );
            let decisions: u64 = recs.iter().map(|r| r.decisions as u64).sum();
            progress.advance(1, decisions);
            if let Some(kept) = kept {
                *kept = state;
            }
            entries.map(|e| (i, e))
        })
        .collect();
    let decisions = records.iter().map(|r| r.decisions as u64).sum();
    Outcome {
        records,
        stride,
        traces: traces.into_iter().collect(),
        states,
        decisions,
        seconds: start.elapsed().as_secs_f64(),
        heat: counts.into_iter().map(AtomicU32::into_inner).collect(),
    }
}
