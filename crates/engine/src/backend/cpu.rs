//! The CPU path as an [`Engine`]: every instance of a batch on the rayon pool, each stepped to
//! the end of its last trial by [`advance`] (the twins of the shader's stages are in `cpu/`).

use crate::batch::{Compiled, Engine, EngineInfo, Outcome, RunOptions};
use crate::cpu::heat::Heat;
use crate::cpu::robots::{advance_group, Group};
use crate::cpu::trial::{advance, build_memory, Policy};
use crate::error::{Error, Result};
use crate::layout::{State, TraceEntry, TrialRecord};
use bytemuck::Zeroable;
use rayon::prelude::*;
use std::sync::atomic::AtomicU32;

/// The CPU path, on the rayon pool it is called in ([`super::EngineSpec::install`] gives a
/// command its own).
#[derive(Clone, Copy, Debug, Default)]
pub struct Cpu;

/// The most threads per core `--threads` may ask for: more only contend for the cores.
pub const MAX_THREADS_PER_CORE: usize = 8;

fn bad_threads(reason: String) -> Error {
    Error::Option {
        name: "threads".into(),
        reason,
    }
}

/// Refuses a thread count of 0, or more than `MAX_THREADS_PER_CORE` (8) per core.
pub fn check_threads(threads: usize) -> Result<()> {
    if threads == 0 {
        return Err(bad_threads("must be at least 1".into()));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let most = MAX_THREADS_PER_CORE * cores;
    if threads > most {
        return Err(bad_threads(format!(
            "{threads} is more than {most}, {MAX_THREADS_PER_CORE} for each of this machine's {cores} cores"
        )));
    }
    Ok(())
}

impl Engine for Cpu {
    fn name(&self) -> &'static str {
        "cpu"
    }

    fn describe(&self) -> String {
        format!("CPU, {} threads", rayon::current_num_threads())
    }

    fn info(&self) -> EngineInfo {
        EngineInfo::Cpu {
            threads: rayon::current_num_threads(),
        }
    }

    fn chunk_instances(&self, _stride: usize) -> Option<usize> {
        None
    }

    fn run(&self, compiled: &Compiled, options: &RunOptions) -> Result<Outcome> {
        let outcome = if compiled.instances.iter().any(|i| i.robots > 1) {
            run_groups(compiled, options)
        } else {
            run(compiled, options)
        };
        if options.stopped() {
            return Err(Error::Interrupted);
        }
        Ok(outcome)
    }
}

/// The counters of the grids `options` counts into, zeroed: none without a heat map.
fn counters(options: &RunOptions) -> Vec<AtomicU32> {
    let cells = options.heat.map_or(0, |g| g.len());
    (0..cells).map(|_| AtomicU32::new(0)).collect()
}

/// The grids `options` counts into, over `counts` ([`counters`]).
fn heat<'a>(options: &RunOptions, counts: &'a [AtomicU32]) -> Option<Heat<'a>> {
    options.heat.map(|g| Heat {
        spec: g.heat,
        contact: g.contact,
        swarm: g.swarm,
        counts,
    })
}

/// The state instance `i` starts from: the one it resumes, or a fresh one with its memory.
fn first_state(compiled: &Compiled, scene: &crate::cpu::Scene, i: usize) -> State {
    match compiled.resume.get(i) {
        Some(s) => *s,
        None => {
            let mut s = State::zeroed();
            build_memory(scene, &compiled.instances[i], &mut s);
            s
        }
    }
}

/// What one world's robots ended with: their records, final states and traces.
struct GroupOutcome {
    first: usize,
    records: Vec<TrialRecord>,
    states: Vec<State>,
    traces: Vec<(usize, Vec<TraceEntry>)>,
}

/// Steps the robots of one world, instances `members`, to the end of their last trial.
fn run_group(
    compiled: &Compiled,
    options: &RunOptions,
    heat: Option<&Heat>,
    members: std::ops::Range<usize>,
) -> GroupOutcome {
    let bindings = compiled.bindings();
    let (first, robots, stride) = (members.start, members.len(), compiled.stride);
    let instances = &compiled.instances[members.clone()];
    let scenes: Vec<_> = instances.iter().map(|i| bindings.scene(i)).collect();
    let mut states: Vec<State> = members
        .clone()
        .zip(&scenes)
        .map(|(i, scene)| first_state(compiled, scene, i))
        .collect();
    let mut records = vec![TrialRecord::default(); robots * stride];
    let mut traces: Vec<Option<Vec<TraceEntry>>> = members
        .clone()
        .map(|i| options.trace.contains(&i).then(Vec::new))
        .collect();
    let policies = vec![Policy::Recall; robots];
    if robots == 1 {
        let trace = traces[0].as_mut();
        let (scene, instance) = (&scenes[0], &instances[0]);
        advance(
            scene,
            instance,
            &mut states[0],
            u32::MAX,
            &mut records,
            trace,
            heat,
            Policy::Recall,
        );
    } else {
        let mut group = Group {
            scenes: &scenes,
            instances,
            states: &mut states,
            records: &mut records,
            stride,
            traces: &mut traces,
            heat,
            policies: &policies,
        };
        advance_group(&mut group, u32::MAX);
    }
    GroupOutcome {
        first,
        records,
        states,
        traces: members
            .zip(traces)
            .filter_map(|(i, t)| t.map(|t| (i, t)))
            .collect(),
    }
}

/// [`run`] for a batch with worlds of several robots: one task steps a world's robots
/// together ([`advance_group`]); a robot alone runs as in [`run`].
fn run_groups(compiled: &Compiled, options: &RunOptions) -> Outcome {
    let start = std::time::Instant::now();
    let progress = options.progress();
    let counts = counters(options);
    let grid = heat(options, &counts);
    let stride = compiled.stride;
    let n = compiled.instances.len();
    let groups: Vec<(usize, usize)> = compiled
        .instances
        .iter()
        .enumerate()
        .filter(|(_, inst)| inst.robot == 0)
        .map(|(i, inst)| (i, inst.robots as usize))
        .collect();
    let outcomes: Vec<GroupOutcome> = groups
        .par_iter()
        .filter_map(|&(first, robots)| {
            // A stopped run skips the worlds it has not begun; its outcome is discarded.
            if options.stopped() {
                return None;
            }
            let g = run_group(compiled, options, grid.as_ref(), first..first + robots);
            let decisions: u64 = g.records.iter().map(|r| r.decisions as u64).sum();
            progress.advance(robots as u64, decisions);
            Some(g)
        })
        .collect();
    let mut records = vec![TrialRecord::default(); n * stride];
    let mut states = if options.keep_states {
        vec![State::zeroed(); n]
    } else {
        Vec::new()
    };
    let mut traces = std::collections::HashMap::new();
    for g in outcomes {
        let at = g.first * stride;
        records[at..at + g.records.len()].copy_from_slice(&g.records);
        if options.keep_states {
            states[g.first..g.first + g.states.len()].copy_from_slice(&g.states);
        }
        traces.extend(g.traces);
    }
    let decisions = records.iter().map(|r| r.decisions as u64).sum();
    Outcome {
        records,
        stride,
        traces,
        states,
        decisions,
        seconds: start.elapsed().as_secs_f64(),
        heat: counts.into_iter().map(AtomicU32::into_inner).collect(),
        gpu: None,
    }
}

/// Runs every instance to the end of its last trial, tracing, counting and keeping what
/// `options` asks for.
fn run(compiled: &Compiled, options: &RunOptions) -> Outcome {
    let start = std::time::Instant::now();
    let progress = options.progress();
    let counts = counters(options);
    let grid = heat(options, &counts);
    let bindings = compiled.bindings();
    let stride = compiled.stride;
    let n = compiled.instances.len();
    let mut records = vec![TrialRecord::default(); n * stride];
    let kept = if options.keep_states { n } else { 0 };
    let mut states = vec![State::zeroed(); kept];
    let traces: Vec<(usize, Vec<TraceEntry>)> = compiled
        .instances
        .par_iter()
        .zip(records.par_chunks_mut(stride))
        .zip(
            states
                .par_iter_mut()
                .map(Some)
                .chain(rayon::iter::repeat_n((), n - kept).map(|_| None)),
        )
        .enumerate()
        .filter_map(|(i, ((instance, recs), kept))| {
            // A stopped run skips the instances it has not begun; its outcome is discarded.
            if options.stopped() {
                return None;
            }
            let scene = bindings.scene(instance);
            let mut state = first_state(compiled, &scene, i);
            let mut entries = options.trace.contains(&i).then(Vec::new);
            advance(
                &scene,
                instance,
                &mut state,
                u32::MAX,
                recs,
                entries.as_mut(),
                grid.as_ref(),
                Policy::Recall,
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
        gpu: None,
    }
}
