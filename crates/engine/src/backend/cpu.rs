//! The CPU path's one driver, [`CpuStepper`]: environments' states and records on the rayon
//! pool, each stepped by the twins of the shader's stages (`cpu/`). A session steps it a call
//! at a time; a batch ([`Cpu`] as an [`Engine`]) is the same stepper under the memory, run to
//! the end of every instance's last trial, a chunk of instances at a time.

use crate::batch::stepping::{whole_worlds_run, Control, Frame, See, Stepper, Watch, SEEN_RUN};
use crate::batch::{Compiled, Engine, EngineInfo, Outcome, RunOptions};
use crate::error::{Error, Result};
use amnav_kernel::cpu::heat::Heat;
use amnav_kernel::cpu::robots::{advance_group, Group};
use amnav_kernel::cpu::sight::sight;
use amnav_kernel::cpu::trial::{advance, init, Policy};
use amnav_kernel::layout::{Instance, Move, Sight, State, TraceEntry, TrialRecord, MAX_ROBOTS};
use bytemuck::Zeroable;
use rayon::iter::Either;
use rayon::prelude::*;
use std::borrow::Cow;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::atomic::AtomicU32;

/// The CPU path, on the rayon pool it is called in ([`super::EngineSpec::install`] gives a
/// command its own).
#[derive(Clone, Copy, Debug, Default)]
pub struct Cpu;

/// The most threads per core `--threads` may ask for: more only contend for the cores.
pub const MAX_THREADS_PER_CORE: usize = 8;

/// The most instances a batch steps at once: their states are held together (728 bytes
/// each), so a batch of millions holds only a chunk's.
pub const CPU_CHUNK: usize = 1 << 16;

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
        let start = std::time::Instant::now();
        let progress = options.progress();
        let counts = counters(options);
        let grid = heat(options, &counts);
        let mut records = Vec::new();
        let mut states = Vec::new();
        let mut traces = HashMap::new();
        for (members, robots) in chunks(compiled) {
            let recording = Recording {
                traces: traced(options, members.clone()),
                heat: grid.as_ref(),
                watch: Some(Watch {
                    progress: &progress,
                    options,
                }),
            };
            let mut stepper = CpuStepper::of_batch(compiled, members.clone(), robots, recording);
            stepper.run_memory(u32::MAX);
            if options.stopped() {
                return Err(Error::Interrupted);
            }
            if records.is_empty() {
                // The first chunk's records begin the outcome's, with room for the rest.
                records = std::mem::take(&mut stepper.records);
                records.reserve_exact(compiled.instances.len() * compiled.stride - records.len());
            } else {
                records.extend_from_slice(&stepper.records);
            }
            if options.keep_states {
                states.extend_from_slice(&stepper.states);
            }
            let traced = stepper.recording.traces.into_iter().enumerate();
            traces.extend(traced.filter_map(|(k, t)| Some((members.start + k, t?))));
        }
        let decisions = records.iter().map(|r| r.decisions as u64).sum();
        Ok(Outcome {
            records,
            stride: compiled.stride,
            traces,
            states,
            decisions,
            seconds: start.elapsed().as_secs_f64(),
            heat: counts.into_iter().map(AtomicU32::into_inner).collect(),
            gpu: None,
        })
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

/// An empty trace for each of `members` that `options` traces; none at all when it traces
/// none of them.
fn traced(options: &RunOptions, members: Range<usize>) -> Vec<Option<Vec<TraceEntry>>> {
    let mut traces = Vec::new();
    for &i in options.trace.iter().filter(|i| members.contains(i)) {
        if traces.is_empty() {
            traces = (0..members.len()).map(|_| None).collect();
        }
        traces[i - members.start] = Some(Vec::new());
    }
    traces
}

/// A batch's chunks for the stepper: runs of consecutive worlds of the same number of robots
/// (a robot alone is a world of one), each of at most [`CPU_CHUNK`] instances or one world.
fn chunks(compiled: &Compiled) -> Vec<(Range<usize>, usize)> {
    let mut out: Vec<(Range<usize>, usize)> = Vec::new();
    let mut i = 0;
    while i < compiled.instances.len() {
        let robots = (compiled.instances[i].robots as usize).max(1);
        match out.last_mut() {
            Some((run, r)) if *r == robots && run.len() + robots <= CPU_CHUNK => run.end += robots,
            _ => out.push((i..i + robots, robots)),
        }
        i += robots;
    }
    out
}

/// What a run records beside its records, and where it reports: nothing, for a session.
#[derive(Default)]
struct Recording<'a> {
    /// Each environment's trace, when traced; empty when none is.
    traces: Vec<Option<Vec<TraceEntry>>>,
    /// The grids counted into.
    heat: Option<&'a Heat<'a>>,
    /// A batch's progress and stop.
    watch: Option<Watch<'a>>,
}

/// The CPU path's stepper: the environments' instances (a batch's, or a chunk of them), their
/// states and records, and what a run records beside them.
pub struct CpuStepper<'a> {
    compiled: Cow<'a, Compiled>,
    /// The instances stepped, of the batch's: environment k is instance `members.start + k`.
    members: Range<usize>,
    states: Vec<State>,
    records: Vec<TrialRecord>,
    /// The robots of each world: its environments are consecutive, robot 0 first.
    robots: usize,
    recording: Recording<'a>,
}

impl CpuStepper<'static> {
    /// A session's stepper over all of `compiled`, its worlds of `robots` robots each.
    pub fn for_session(compiled: Compiled, robots: usize) -> CpuStepper<'static> {
        let n = compiled.instances.len();
        CpuStepper {
            states: vec![State::zeroed(); n],
            records: vec![TrialRecord::default(); n * compiled.stride],
            members: 0..n,
            compiled: Cow::Owned(compiled),
            robots,
            recording: Recording::default(),
        }
    }
}

impl<'a> CpuStepper<'a> {
    /// A batch's instances `members`, in worlds of `robots` robots each, from their first
    /// states: those the batch resumes from, or fresh ones.
    fn of_batch(
        compiled: &'a Compiled,
        members: Range<usize>,
        robots: usize,
        recording: Recording<'a>,
    ) -> CpuStepper<'a> {
        let states = match compiled.resume.get(members.clone()) {
            Some(resumed) => resumed.to_vec(),
            None => vec![State::zeroed(); members.len()],
        };
        CpuStepper {
            states,
            records: vec![TrialRecord::default(); members.len() * compiled.stride],
            members,
            compiled: Cow::Borrowed(compiled),
            robots,
            recording,
        }
    }

    /// Runs the built-in controller for at most `budget` steps in every environment.
    fn run_memory(&mut self, budget: u32) {
        self.step_all(Control::Memory, &[], None, budget, None);
    }

    /// Builds the memory of every environment that has none, then steps each for at most
    /// `budget` steps under `control`, a world in one task; with `seen`, a run of worlds in
    /// one task ([`Call::step_run`]), whose robots are seen into the frame as their step
    /// ends. The decisions the seeing counts.
    fn step_all(
        &mut self,
        control: Control,
        actions: &[u32],
        moves: Option<&[Move]>,
        budget: u32,
        seen: Option<(&See<'_>, Frame<'_>)>,
    ) -> u64 {
        let (r, stride) = (self.robots, self.compiled.stride);
        // A world a task without seeing, as a batch runs; runs of worlds with it.
        let size = match seen {
            Some(_) => run_size(self.states.len(), r),
            None => r,
        };
        let runs = self.states.len().div_ceil(size);
        let (see, frames) = match seen {
            Some((see, frame)) => {
                debug_assert_eq!(frame.robots, r, "a frame of the stepper's worlds");
                (Some(see), Either::Left(frame.split(size).map(Some)))
            }
            None => (
                None,
                Either::Right(rayon::iter::repeat_n((), runs).map(|_| None)),
            ),
        };
        let call = Call {
            control,
            actions,
            moves,
            budget,
            see,
            heat: self.recording.heat,
            watch: self.recording.watch,
            bindings: self.compiled.bindings(),
            instances: &self.compiled.instances[self.members.clone()],
            stride,
            robots: r,
        };
        let traces = &mut self.recording.traces;
        (self.states.par_chunks_mut(size))
            .zip(self.records.par_chunks_mut(stride * size))
            .zip(frames)
            .zip(chunks_or_none(traces, size, runs))
            .enumerate()
            .map(|(k, (((states, records), frame), traces))| {
                call.step_run(k * size, states, records, frame, traces)
            })
            .sum()
    }
}

/// The environments of a task's run among `envs` in worlds of `robots`, under an agent: whole
/// worlds, at most [`SEEN_RUN`] environments (or one world), and few enough that every thread
/// has several runs. The session's seeing then runs once for the run.
fn run_size(envs: usize, robots: usize) -> usize {
    whole_worlds_run(envs / (8 * rayon::current_num_threads()), robots)
}

/// `items` in chunks of `size`, each `Some`, then `None`s to make `count` in all: a slice
/// not given (empty) zips as `None` throughout.
fn chunks_or_none<T: Send>(
    items: &mut [T],
    size: usize,
    count: usize,
) -> impl IndexedParallelIterator<Item = Option<&mut [T]>> {
    let given = items.len() / size;
    (items.par_chunks_mut(size).map(Some))
        .chain(rayon::iter::repeat_n((), count - given).map(|_| None))
}

/// One call's stepping of every environment: what each is stepped under, and what the run
/// records and reports.
struct Call<'c> {
    control: Control,
    actions: &'c [u32],
    moves: Option<&'c [Move]>,
    budget: u32,
    see: Option<&'c See<'c>>,
    heat: Option<&'c Heat<'c>>,
    watch: Option<Watch<'c>>,
    bindings: amnav_kernel::cpu::Bindings<'c>,
    /// The environments' instances.
    instances: &'c [Instance],
    stride: usize,
    /// The robots of each world.
    robots: usize,
}

impl Call<'_> {
    /// What picks environment k's next action: under an agent, its action and its move.
    fn policy(&self, k: usize) -> Policy {
        match self.control {
            Control::Memory => Policy::Recall,
            Control::Agent { retreat } => Policy::External {
                action: self.actions[k],
                retreat,
                mv: self.moves.map_or_else(Move::default, |m| m[k]),
            },
        }
    }

    /// Steps a run of whole worlds, environments `first ..` (`states.len()` of them), a
    /// world at a time ([`Call::step_world`]); then, with a frame, sees them into it (the
    /// decisions the seeing counts).
    fn step_run(
        &self,
        first: usize,
        states: &mut [State],
        records: &mut [TrialRecord],
        frame: Option<Frame<'_>>,
        mut traces: Option<&mut [Option<Vec<TraceEntry>>]>,
    ) -> u64 {
        let r = self.robots;
        for (w, (states, records)) in states
            .chunks_mut(r)
            .zip(records.chunks_mut(self.stride * r))
            .enumerate()
        {
            let traces = traces.as_deref_mut().map(|t| &mut t[w * r..(w + 1) * r]);
            self.step_world(first + w * r, states, records, traces);
        }
        let (Some(see), Some(frame)) = (self.see, frame) else {
            return 0;
        };
        // On the stack (a short run repeats its last): seeing allocates nothing.
        let n = states.len();
        let sights: [Sight; SEEN_RUN] = std::array::from_fn(|k| sight(&states[k.min(n - 1)]));
        see(first, &sights[..n], frame)
    }

    /// Steps the robots of one world, environments `first ..` (`states.len()` of them): a
    /// robot alone by [`advance`], several together by [`advance_group`]. A stopped batch
    /// skips the worlds it has not begun; its outcome is discarded.
    fn step_world(
        &self,
        first: usize,
        states: &mut [State],
        records: &mut [TrialRecord],
        traces: Option<&mut [Option<Vec<TraceEntry>>]>,
    ) {
        if self.watch.is_some_and(|w| w.options.stopped()) {
            return;
        }
        let r = states.len();
        let instances = &self.instances[first..first + r];
        if r == 1 {
            let (instance, state) = (&instances[0], &mut states[0]);
            let scene = self.bindings.scene(instance);
            init(&scene, instance, state);
            let trace = traces.and_then(|t| t[0].as_mut());
            let policy = self.policy(first);
            advance(
                &scene,
                instance,
                state,
                self.budget,
                records,
                trace,
                self.heat,
                policy,
            );
        } else {
            self.step_robots(first, states, records, traces);
        }
        if let Some(watch) = self.watch {
            let decisions = records.iter().map(|r| r.decisions as u64).sum();
            watch.progress.advance(r as u64, decisions);
        }
    }

    /// Steps a world's several robots together ([`advance_group`]), environments `first ..`.
    fn step_robots(
        &self,
        first: usize,
        states: &mut [State],
        records: &mut [TrialRecord],
        traces: Option<&mut [Option<Vec<TraceEntry>>]>,
    ) {
        let r = states.len();
        let instances = &self.instances[first..first + r];
        // Arrays on the stack, of the most robots a world holds: a step allocates nothing.
        let scenes: [_; MAX_ROBOTS] =
            std::array::from_fn(|k| self.bindings.scene(&instances[k.min(r - 1)]));
        for ((scene, instance), state) in scenes.iter().zip(instances).zip(states.iter_mut()) {
            init(scene, instance, state);
        }
        let policies: [Policy; MAX_ROBOTS] =
            std::array::from_fn(|k| self.policy(first + k.min(r - 1)));
        let mut untraced: [Option<Vec<TraceEntry>>; MAX_ROBOTS] = std::array::from_fn(|_| None);
        let mut group = Group {
            scenes: &scenes[..r],
            instances,
            states,
            records,
            stride: self.stride,
            traces: traces.unwrap_or(&mut untraced[..r]),
            heat: self.heat,
            policies: &policies[..r],
        };
        advance_group(&mut group, self.budget);
    }
}

impl Stepper for CpuStepper<'_> {
    fn write(&mut self, env: usize, instance: Instance, state: State) -> Result<()> {
        self.compiled.to_mut().instances[self.members.start + env] = instance;
        self.states[env] = state;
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
        Ok(self.step_all(control, actions, moves, budget, seen))
    }

    fn states(&mut self) -> Result<&[State]> {
        Ok(&self.states)
    }

    fn records(&mut self) -> Result<Vec<TrialRecord>> {
        Ok(self.records.clone())
    }

    fn name(&self) -> &'static str {
        "cpu"
    }
}
