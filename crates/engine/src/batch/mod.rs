//! Batches: a list of instances (world, parameters, seed), compiled to the flat arrays both
//! backends read, and the contract every backend keeps: [`Engine::run`] takes a [`Compiled`]
//! batch and its [`RunOptions`] and gives back an [`Outcome`]. Each instance is a pure function
//! of its own inputs, so the records do not depend on the backend, the thread count, the batch
//! or the order.

pub mod stepping;

pub use amnav_kernel::cpu::heat::{ContactSpec, HeatSpec, SwarmSpec};

use crate::error::{Error, Result};
use crate::model::params::Params;
use crate::model::world::World;
use crate::progress::Progress;
use amnav_kernel::fixed::Tables;
use amnav_kernel::layout::STATE_DONE;
use amnav_kernel::layout::{
    Edge, FixedParams, Instance, Mover, Obstacle, State, TraceEntry, TrialRecord, Waypoint,
    WorldHeader,
};
use std::collections::HashMap;

/// One instance of a batch, by index into the batch's worlds and parameter sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// Index of the instance's world in the batch.
    pub world: usize,
    /// Index of its parameter set.
    pub params: usize,
    /// The seed of its random streams.
    pub seed: u32,
    /// Its robot in its world, from 0: the jobs of a world of several robots come together,
    /// robot 0 first, with the same parameters and seed ([`Batch::robot_jobs`]).
    pub robot: u32,
}

/// What to run.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// The worlds the jobs index.
    pub worlds: Vec<World>,
    /// Index of its parameter set.
    pub params: Vec<Params>,
    /// The instances, in order.
    pub jobs: Vec<Job>,
}

/// A batch in the form the kernels read.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// Each world's header: its arena, ends and obstacles' range.
    pub worlds: Vec<WorldHeader>,
    /// Every world's obstacles, world after world.
    pub obstacles: Vec<Obstacle>,
    /// Every polygon's edges, obstacle after obstacle.
    pub edges: Vec<Edge>,
    /// Every world's movers, world after world.
    pub movers: Vec<Mover>,
    /// Every mover's waypoints, mover after mover.
    pub waypoints: Vec<Waypoint>,
    /// Each parameter set, in fixed point.
    pub params: Vec<FixedParams>,
    /// Each instance: its world, parameter set and seed.
    pub instances: Vec<Instance>,
    /// The sine and atan tables both paths read.
    pub tables: Tables,
    /// Records per instance: the most trials of any parameter set.
    pub stride: usize,
    /// Where each instance starts, when it goes on from an earlier run ([`Compiled::resume`]);
    /// empty for a fresh start.
    pub resume: Vec<State>,
}

impl Compiled {
    /// What the CPU twins read of the batch: the arrays the GPU binds.
    pub fn bindings(&self) -> amnav_kernel::cpu::Bindings<'_> {
        amnav_kernel::cpu::Bindings {
            worlds: &self.worlds,
            obstacles: &self.obstacles,
            edges: &self.edges,
            movers: &self.movers,
            waypoints: &self.waypoints,
            params: &self.params,
            tables: &self.tables,
        }
    }

    /// Makes each instance go on from the state an earlier run ended with ([`RunOptions::keep_states`])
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
}

/// What a run gives back.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `stride` records per instance, in instance order; those past an instance's trials are 0.
    pub records: Vec<TrialRecord>,
    /// Records per instance: the most trials of any parameter set.
    pub stride: usize,
    /// The traced instances' decisions, by instance index.
    pub traces: HashMap<usize, Vec<TraceEntry>>,
    /// Each instance's final state, when the run kept it ([`RunOptions::keep_states`]).
    pub states: Vec<State>,
    /// Decisions made, over all instances and trials.
    pub decisions: u64,
    /// Seconds spent stepping.
    pub seconds: f64,
    /// The heat map's counts, then the contact sheet's, when the run counted them
    /// ([`HeatSpec::index`] and [`ContactSpec::index`] order).
    pub heat: Vec<u32>,
    /// How the GPU split the run, when a GPU ran it.
    pub gpu: Option<GpuStats>,
}

impl Outcome {
    /// Instance `i`'s record of trial `t` (from 0).
    pub fn record(&self, i: usize, t: usize) -> &TrialRecord {
        &self.records[i * self.stride + t]
    }

    /// Instance `i`'s records, one per trial of the stride (an instance of fewer trials leaves
    /// the rest empty).
    pub fn instance(&self, i: usize) -> &[TrialRecord] {
        &self.records[i * self.stride..(i + 1) * self.stride]
    }
}

/// A shortest path's key: world index, robot, robot radius and target radius (their bits).
type PathKey = (usize, u32, u64, u64);

/// Shortest paths already found, by `PathKey`.
#[derive(Clone, Debug, Default)]
pub struct ShortestPaths(HashMap<PathKey, Option<f64>>);

/// What a GPU run did beyond its outcome: how it was split and where the time went.
#[derive(Clone, Debug, Default)]
pub struct GpuStats {
    /// Chunks the batch was split into (each a set of buffers and a dispatch loop).
    pub chunks: usize,
    /// Dispatches of the stepping entry point, over all chunks.
    pub dispatches: usize,
    /// The most decisions one dispatch advanced an instance by.
    pub steps_per_dispatch: u32,
    /// Seconds to build (and compile) the batch's pipelines; 0 when they were built already.
    pub pipeline_seconds: f64,
    /// Seconds to create buffers and upload, over all chunks.
    pub upload_seconds: f64,
}

/// The heat map and, optionally, the contact sheet a run counts into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeatGrids {
    /// The heat map: one panel per trial.
    pub heat: HeatSpec,
    /// The contact sheet: a tile per seed.
    pub contact: Option<ContactSpec>,
    /// The swarm's samples, for its animation.
    pub swarm: Option<SwarmSpec>,
}

impl HeatGrids {
    /// Words in every grid together, the heat map's first, then the contact sheet's, then the
    /// swarm's samples.
    pub fn len(&self) -> usize {
        self.counted() + self.swarm.map_or(0, |s| s.len())
    }

    /// Counts in the heat map and the contact sheet: where the swarm's samples start.
    pub fn counted(&self) -> usize {
        self.heat.len() + self.contact.map_or(0, |c| c.len())
    }

    /// Whether the grids hold no pixel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Bytes of one trial's output at a run's peak beyond its record: its row of `trials.csv`,
/// which is built in memory before it is written.
const CSV_ROW_BYTES: u64 = 128;

/// The memory a run of `instances` x `trials` holds at its peak: the jobs, the compiled
/// instances, the records and the rows of `trials.csv`.
pub fn peak_bytes(instances: usize, trials: usize) -> u64 {
    let per_instance = (std::mem::size_of::<Job>()
        + std::mem::size_of::<amnav_kernel::layout::Instance>()
        + std::mem::size_of::<u32>()) as u64;
    let per_trial = std::mem::size_of::<TrialRecord>() as u64 + CSV_ROW_BYTES;
    let n = instances as u64;
    n.saturating_mul(per_instance)
        .saturating_add(n.saturating_mul(trials as u64).saturating_mul(per_trial))
}

/// Bytes of an outcome of `instances` x `trials`: its records and, when `states` (a check, a
/// curriculum), every instance's final state.
pub fn outcome_bytes(instances: usize, trials: usize, states: bool) -> u64 {
    let per_instance = trials as u64 * std::mem::size_of::<TrialRecord>() as u64
        + if states {
            std::mem::size_of::<State>() as u64
        } else {
            0
        };
    (instances as u64).saturating_mul(per_instance)
}

/// Bytes a GPU run maps on the host once it starts, beyond its chunks: its compiled pipelines
/// and the adapter's threads with their heaps (measured on lavapipe: about 230 MB).
const GPU_RUN_BYTES: u64 = 256 << 20;

/// Bytes a GPU run holds on the host beyond its outcome, at most, for a chunk of `chunk`
/// instances: its states and records three times (the device's buffers, which a software
/// adapter keeps in this process's memory, the staging buffer mapped to read them home, and
/// the copy taken from it), and what the run maps as it starts.
pub fn gpu_chunk_bytes(chunk: usize, trials: usize) -> u64 {
    GPU_RUN_BYTES.saturating_add(3 * outcome_bytes(chunk, trials, true))
}

/// The memory this process may still allocate, where the system says: the least of Linux's
/// `MemAvailable`, what the process's address-space limit (`ulimit -v`) leaves beyond what it
/// maps already, and what its cgroup's `memory.max` leaves beyond its `memory.current`.
fn available_memory() -> Option<u64> {
    let field = |text: &str, key: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(key))?;
        line[key.len()..].split_whitespace().next()?.parse().ok()
    };
    let read = |path: &str| std::fs::read_to_string(path).ok();
    let system = read("/proc/meminfo")
        .and_then(|t| field(&t, "MemAvailable:"))
        .map(|kb| kb * 1024);
    let address_space = read("/proc/self/limits")
        .and_then(|t| field(&t, "Max address space"))
        .zip(read("/proc/self/status").and_then(|t| field(&t, "VmSize:")))
        .map(|(limit, kb)| limit.saturating_sub(kb * 1024));
    let cgroup = read("/sys/fs/cgroup/memory.max")
        .and_then(|t| t.trim().parse::<u64>().ok())
        .zip(read("/sys/fs/cgroup/memory.current").and_then(|t| t.trim().parse().ok()))
        .map(|(max, current): (u64, u64)| max.saturating_sub(current));
    [system, address_space, cgroup].into_iter().flatten().min()
}

/// What a refusal of [`check_memory`] advises for a run: a sweep writes its parts as it goes.
pub const RUN_ADVICE: &str =
    "run fewer ⟨seeds⟩ or ⟨trials⟩, or a sweep, which writes its parts as they finish";

/// Refuses, before anything is allocated, a batch that cannot fit in the memory available;
/// `advice` ends the refusal with what to do instead.
pub fn check_memory(instances: usize, trials: usize, advice: &str) -> Result<()> {
    within_available(peak_bytes(instances, trials), |need, free| {
        format!(
        "a batch of {instances} instances x {trials} trials needs about {need:.1} GB at its peak (its records and trials.csv), more than the {free:.1} GB available: {advice}"
    )
    })
}

/// Refuses `need` bytes where the system says fewer are available; `say` words the refusal
/// from the GB needed and the GB available.
pub fn within_available(need: u64, say: impl FnOnce(f64, f64) -> String) -> Result<()> {
    match available_memory() {
        Some(free) if need > free => Err(Error::Memory(say(need as f64 / 1e9, free as f64 / 1e9))),
        _ => Ok(()),
    }
}

/// The most environments one stepping session holds.
pub const MAX_ENVS: usize = 1 << 24;

/// Refuses, before anything is allocated, a session of `envs` environments of `trials` records
/// each that would not fit in the memory available (its states, records and buffers).
pub fn check_session_memory(envs: usize, trials: usize) -> Result<()> {
    if envs > MAX_ENVS {
        return Err(Error::Option {
            name: "num_envs".into(),
            reason: format!("{envs} is more than {MAX_ENVS} environments"),
        });
    }
    // Its state, what the session keeps of it and gives back of it, and its records.
    let held = std::mem::size_of::<State>()
        + std::mem::size_of::<stepping::Last>()
        + std::mem::size_of::<Instance>()
        + 4 * stepping::OBSERVATION_SIZE
        + 16;
    let per_env = held as u64 + trials as u64 * std::mem::size_of::<TrialRecord>() as u64;
    within_available(envs as u64 * per_env, |need, free| {
        format!(
        "a session of {envs} environments needs about {need:.1} GB, more than the {free:.1} GB available: use fewer environments"
    )
    })
}

/// What a run keeps and counts beyond its records, the same on every backend.
#[derive(Clone, Default)]
pub struct RunOptions {
    /// The instances whose every decision is traced.
    pub trace: Vec<usize>,
    /// Keep every instance's final state (to compare, or to resume from).
    pub keep_states: bool,
    /// Count the heat map (and contact sheet) while stepping; a batch of one world, one panel
    /// per trial.
    pub heat: Option<HeatGrids>,
    /// Where progress goes; silent when `None`.
    pub progress: Option<std::sync::Arc<Progress>>,
    /// Set (by Ctrl-C, or by the caller) to stop the run early: the engine returns
    /// [`crate::Error::Interrupted`] within an instance's time on the CPU, a dispatch's on the
    /// GPU, and keeps nothing.
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl RunOptions {
    /// The progress reporter, or a silent one.
    pub fn progress(&self) -> std::sync::Arc<Progress> {
        self.progress
            .clone()
            .unwrap_or_else(|| std::sync::Arc::new(Progress::silent()))
    }

    /// Whether the run has been asked to stop.
    pub fn stopped(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
    }
}

impl EngineInfo {
    /// As JSON, for the summary and the manifest.
    pub fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}

/// A backend: something that runs a compiled batch. The CPU path and the GPU path are the two,
/// and their outcomes are identical bit for bit.
pub trait Engine: Send + Sync {
    /// `cpu` or `gpu`.
    fn name(&self) -> &'static str;
    /// One line: the backend and its adapter or threads.
    fn describe(&self) -> String;
    /// What summary files record about the backend.
    fn info(&self) -> EngineInfo;
    /// The most instances of `stride` records one pass over the backend holds, when it has a
    /// limit (the GPU's buffers); `None` for no limit.
    fn chunk_instances(&self, stride: usize) -> Option<usize>;
    /// Runs every instance of `compiled` to the end of its last trial.
    fn run(&self, compiled: &Compiled, options: &RunOptions) -> Result<Outcome>;
}

/// A shared engine is an engine (a session and a batch on one adapter).
impl<E: Engine + ?Sized> Engine for std::sync::Arc<E> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn info(&self) -> EngineInfo {
        (**self).info()
    }
    fn chunk_instances(&self, stride: usize) -> Option<usize> {
        (**self).chunk_instances(stride)
    }
    fn run(&self, compiled: &Compiled, options: &RunOptions) -> Result<Outcome> {
        (**self).run(compiled, options)
    }
}

/// What a summary records about the backend that ran it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "name", rename_all = "lowercase", deny_unknown_fields)]
pub enum EngineInfo {
    /// The CPU path.
    Cpu {
        /// Worker threads.
        threads: usize,
    },
    /// The GPU path, on an adapter.
    Gpu {
        /// The adapter's name (`llvmpipe (LLVM 15.0.6, 256 bits)` for lavapipe).
        adapter: String,
        /// Its driver.
        driver: String,
        /// The driver's version text.
        driver_info: String,
        /// The graphics API wgpu reached it through (`Vulkan`, `Gl`, ...).
        api: String,
        /// `DiscreteGpu`, `Cpu`, ...
        device_type: String,
    },
}

impl Batch {
    /// Each job of `jobs` (all of robot 0) followed by those of the other robots of its world.
    pub fn robot_jobs(worlds: &[World], jobs: impl IntoIterator<Item = Job>) -> Vec<Job> {
        jobs.into_iter()
            .flat_map(|j| {
                (0..worlds[j.world].robot_count() as u32).map(move |robot| Job { robot, ..j })
            })
            .collect()
    }

    /// The robot's seed: robot 0's is the job's, so that a robot alone runs as it did before
    /// worlds held several; robot `r`'s is drawn from it, on a stream of its own.
    pub fn robot_seed(seed: u32, robot: u32) -> u32 {
        match robot {
            0 => seed,
            r => amnav_kernel::rng::draw(seed, amnav_kernel::layout::ROBOT_STREAM, r),
        }
    }

    /// Refuses jobs of a world of several robots that do not come together, robot by robot.
    fn check_groups(&self) -> Result<()> {
        let mut i = 0;
        while i < self.jobs.len() {
            let first = self.jobs[i];
            let robots = self.worlds[first.world].robot_count();
            let whole = (0..robots).all(|r| {
                self.jobs.get(i + r).is_some_and(|j| {
                    j.robot as usize == r && Job { robot: 0, ..*j } == Job { robot: 0, ..first }
                })
            });
            if !whole {
                return Err(Error::Batch(format!(
                    "world `{}` holds {robots} robots: its jobs must come together, robot 0 to {}, with one parameter set and seed",
                    self.worlds[first.world].name,
                    robots - 1
                )));
            }
            i += robots;
        }
        Ok(())
    }

    /// Whether a world of the batch's jobs holds several robots.
    pub fn has_robots(&self) -> bool {
        self.jobs
            .iter()
            .any(|j| self.worlds[j.world].robot_count() > 1)
    }

    /// Records per instance: the most trials of any parameter set.
    pub fn stride(&self) -> usize {
        self.params
            .iter()
            .map(|p| p.trials as usize)
            .max()
            .unwrap_or(1)
    }

    /// The same world and parameters for seeds `seeds`.
    pub fn seeds(world: World, params: Params, seeds: impl IntoIterator<Item = u32>) -> Batch {
        let jobs = seeds.into_iter().map(|seed| Job {
            robot: 0,
            world: 0,
            params: 0,
            seed,
        });
        let worlds = vec![world];
        Batch {
            jobs: Batch::robot_jobs(&worlds, jobs),
            worlds,
            params: vec![params],
        }
    }

    /// Every world with the same parameters, for each of `seeds`: world-major, then seed (a
    /// run over a family's worlds).
    pub fn worlds_and_seeds(worlds: Vec<World>, params: Params, seeds: &[u32]) -> Batch {
        let jobs = (0..worlds.len())
            .flat_map(|world| {
                seeds.iter().map(move |&seed| Job {
                    robot: 0,
                    world,
                    params: 0,
                    seed,
                })
            })
            .collect::<Vec<_>>();
        let jobs = Batch::robot_jobs(&worlds, jobs);
        Batch {
            worlds,
            params: vec![params],
            jobs,
        }
    }

    /// Each job's shortest collision-free path (m) for its robot, from its world's start to
    /// within `target_radius` of the target: SPL's `l`; `None` where there is none. Computed
    /// once per (world, parameter set), in parallel.
    pub fn shortest_paths(&self) -> Vec<Option<f64>> {
        self.shortest_paths_with(&mut ShortestPaths::default())
    }

    /// [`Batch::shortest_paths`], reusing and filling `known`: batches that index the same
    /// worlds (a sweep's parts) find each path once.
    pub fn shortest_paths_with(&self, known: &mut ShortestPaths) -> Vec<Option<f64>> {
        use rayon::prelude::*;
        let key = |w: usize, robot: u32, p: usize| {
            let params = &self.params[p];
            (
                w,
                robot,
                params.radius.to_bits(),
                params.target_radius.to_bits(),
            )
        };
        let triples: Vec<(usize, u32, usize)> = self
            .jobs
            .iter()
            .map(|j| (j.world, j.robot, j.params))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let missing: Vec<(usize, u32, usize)> = triples
            .into_iter()
            .filter(|&(w, r, p)| !known.0.contains_key(&key(w, r, p)))
            .collect();
        // Each robot's own way, from its start to its target, among the obstacles alone.
        let found: Vec<(PathKey, Option<f64>)> = missing
            .par_iter()
            .map(|&(w, r, p)| {
                let params = &self.params[p];
                let world = &self.worlds[w];
                let l = match r {
                    0 => world.shortest_path(params.radius, params.target_radius),
                    r => world
                        .as_robot(r as usize)
                        .shortest_path(params.radius, params.target_radius),
                };
                (key(w, r, p), l)
            })
            .collect();
        known.0.extend(found);
        self.jobs
            .iter()
            .map(|j| known.0[&key(j.world, j.robot, j.params)])
            .collect()
    }

    /// Every world with every parameter set, for seeds 0..seeds: world-major, then parameters.
    pub fn grid(worlds: Vec<World>, params: Vec<Params>, seeds: u32) -> Batch {
        let mut jobs = Vec::new();
        for world in 0..worlds.len() {
            for p in 0..params.len() {
                jobs.extend((0..seeds).map(|seed| Job {
                    robot: 0,
                    world,
                    params: p,
                    seed,
                }));
            }
        }
        let jobs = Batch::robot_jobs(&worlds, jobs);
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
        self.check_groups()?;
        let mut checked = std::collections::HashSet::new();
        for job in &self.jobs {
            if checked.insert((job.world, job.params)) {
                self.worlds[job.world].check_start(self.params[job.params].radius)?;
            }
        }
        let mut worlds = Vec::new();
        // Each world's first header: robot r of world w reads header `first_header[w] + r`.
        let mut first_header = Vec::new();
        let (mut obstacles, mut edges) = (Vec::new(), Vec::new());
        let (mut movers, mut waypoints) = (Vec::new(), Vec::new());
        for w in &self.worlds {
            first_header.push(worlds.len() as u32);
            let mut header = w.header;
            header.first_obstacle = obstacles.len() as u32;
            header.first_mover = movers.len() as u32;
            let edge_base = edges.len() as u32;
            obstacles.extend(w.obstacles.iter().map(|o| Obstacle {
                first_edge: o.first_edge + edge_base,
                ..*o
            }));
            edges.extend_from_slice(&w.edges);
            let point_base = waypoints.len() as u32;
            movers.extend(w.movers.iter().map(|m| Mover {
                first_point: m.first_point + point_base,
                ..*m
            }));
            waypoints.extend_from_slice(&w.waypoints);
            worlds.push(header);
            for r in 1..w.robot_count() {
                worlds.push(WorldHeader {
                    first_obstacle: header.first_obstacle,
                    first_mover: header.first_mover,
                    ..w.robot_header(r)
                });
            }
        }
        Ok(Compiled {
            worlds,
            obstacles,
            edges,
            movers,
            waypoints,
            params: self.params.iter().map(Params::to_fixed).collect(),
            instances: self
                .jobs
                .iter()
                .map(|j| Instance {
                    seed: Batch::robot_seed(j.seed, j.robot),
                    world: first_header[j.world] + j.robot,
                    params: j.params as u32,
                    trace_slot: amnav_kernel::layout::NO_TRACE,
                    robot: j.robot,
                    robots: self.worlds[j.world].robot_count() as u32,
                    _pad0: 0,
                    _pad1: 0,
                })
                .collect(),
            tables: Tables::build(),
            stride: self.stride(),
            resume: Vec::new(),
        })
    }
}
