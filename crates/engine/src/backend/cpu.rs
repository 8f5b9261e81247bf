//! The CPU path as an [`Engine`]: every instance of a batch on the rayon pool, each stepped to
//! the end of its last trial by [`advance`] (the twins of the shader's stages are in `cpu/`).

use crate::batch::{Compiled, Engine, EngineInfo, Outcome, RunOptions};
use crate::cpu::heat::Heat;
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
        let outcome = run(compiled, options);
        if options.stopped() {
            return Err(Error::Interrupted);
        }
        Ok(outcome)
    }
}

/// Runs every instance to the end of its last trial, tracing, counting and keeping what
/// `options` asks for.
fn run(compiled: &Compiled, options: &RunOptions) -> Outcome {
    let start = std::time::Instant::now();
    let progress = options.progress();
    let cells = options.heat.map_or(0, |g| g.len());
    let counts: Vec<AtomicU32> = (0..cells).map(|_| AtomicU32::new(0)).collect();
    let grid = options.heat.map(|g| Heat {
        spec: g.heat,
        contact: g.contact,
        swarm: g.swarm,
        counts: &counts,
    });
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
            let mut state = match compiled.resume.get(i) {
                Some(s) => *s,
                None => {
                    let mut s = State::zeroed();
                    build_memory(&scene, instance, &mut s);
                    s
                }
            };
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
