//! amnav: thousands of simulated mobile robots learning to navigate with an associative
//! memory, after Motlagh et al. (2014), on the CPU and on any GPU, bit for bit alike.
//!
//! A [`World`] and a set of [`Params`] (from a [`Preset`] and `KEY=VALUE` settings) make a
//! [`Batch`] of seeds. A batch compiles to the flat arrays both backends read, and an
//! [`Engine`] (the CPU path [`Cpu`], or a [`Gpu`] adapter, or whichever
//! [`EngineSpec::open`] picks) runs it to an [`Outcome`]: one [`TrialRecord`] per instance and
//! trial, the traces and the heat map asked for in [`RunOptions`].
//!
//! ```
//! use amnav::{Batch, Cpu, Engine, Params, Preset, RunOptions, World, OUTCOME_REACHED};
//!
//! let world = World::shipped("sparse6").expect("sparse6 ships with amnav");
//! let params = Params::build(Preset::Default, Some(2), &["max_decisions=3000"])?;
//! let batch = Batch::seeds(world, params, 0..16);
//! let compiled = batch.compile()?;
//! let outcome = Cpu.run(&compiled, &RunOptions::default())?;
//!
//! // Two records per instance, one per trial, in instance order.
//! assert_eq!(outcome.records.len(), 16 * 2);
//! let reached = outcome.records.iter().filter(|r| r.outcome == OUTCOME_REACHED).count();
//! let all: Vec<usize> = (0..16).collect();
//! let summary = amnav::summarise(&outcome.records, outcome.stride, &all, 2, &batch.shortest_paths());
//! assert_eq!(summary.trials[0].reached + summary.trials[1].reached, reached);
//! println!("{} decisions, {reached} trials reached the target", outcome.decisions);
//! # Ok::<(), amnav::Error>(())
//! ```
//!
//! The layers are crates: `amnav-kernel` holds the fixed-point model both paths share (the
//! structs shared with the shaders, the arithmetic, the CPU twins of the WGSL stages),
//! `amnav-engine` the model as a user states it, batches, the CPU engine and the GPU driver,
//! and this crate the experiments on top (runs, curricula, sweeps, checks, benchmarks, output
//! folders, the stepping session). Above it, `amnav-render` draws the pictures from the
//! folders this crate writes and `amnav-paper` runs the paper's experiments into a report;
//! the `amnav` command is `amnav-cli`.

#![warn(missing_docs)]

mod bench;
mod check;
pub mod curriculum;
pub mod folder;
pub mod interrupt;
pub mod options;
pub mod pictures;
pub mod report;
mod run;
pub mod run_folder;
pub mod schema;
mod sweep;
#[cfg(test)]
mod tests;

/// The guide's Rust blocks, run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../docs/layout.md")]
mod guide_layout {}

pub use amnav_engine::backend::{
    check_threads, forked, note_process, Backend, BackendChoice, Chosen, Cpu, EngineSpec,
};
pub use amnav_engine::batch::{
    check_memory, Batch, Compiled, ContactSpec, Engine, EngineInfo, GpuStats, HeatGrids, HeatSpec,
    Job, Outcome, RunOptions, ShortestPaths, MAX_ENVS, RUN_ADVICE,
};
pub use amnav_engine::choice::Choice;
pub use amnav_engine::error::{word, Error, Result};
pub use amnav_engine::gpu::{adapters, stepper::GpuHandle, Gpu, GpuApi, GpuLimits, Limited};
pub use amnav_engine::model::family::{
    is_family, parse_worlds, Family, Generated, EMBEDDED_FAMILIES,
};
pub use amnav_engine::model::params::{
    keys, markdown_table, param, Init, Kind, MemoryRule, ParamDef, Params, Preset, Reveal, Tie,
    PARAMS,
};
pub use amnav_engine::model::paths::shortest_path;
pub use amnav_engine::model::robots::{
    check_robots, Arrived, Robot, RobotChoice, MAX_ROBOTS_PER_WORLD,
};
pub use amnav_engine::model::world::{embedded, Shape, World, EMBEDDED_WORLDS};
pub use amnav_engine::model::{is_input, number, read_input, resolve, resolve_as, Input};
pub use amnav_engine::progress::Progress;
pub use amnav_engine::session::{
    Control, Episode, Observations, ObservationsMut, RewardWeights, Session, SessionBackend,
    Signals, ACTIONS, EPISODE_STREAM, OBSERVATION_FIELDS, OBSERVATION_SIZE,
};
pub use amnav_engine::stdout;
pub use amnav_kernel::layout::{
    Counts, State, TraceEntry, TrialRecord, KIND_NONE, KIND_OBSTACLE, KIND_REWARD, KIND_STALL,
    KIND_TARGET, NO_ACTION, OUTCOME_REACHED, OUTCOME_TIMEOUT,
};
pub use bench::{bench, BenchRequest, Rows, BENCH};
pub use check::{CheckReport, CheckRequest};
pub use curriculum::{run as run_curriculum, Curriculum, CurriculumOutcome};
pub use folder::Folder;
pub use options::SeedChoice;
pub use pictures::{check_image_size, Animation, RenderRequest, DEFAULT_IMAGE_SIZE, IMAGE_SIZES};
pub use report::{
    metres_as_written, quantile, summarise, table, trace_csv, trials_csv, Improvement, Summary,
    TrialSummary,
};
pub use run::{engine_spec, model_options, CurriculumRequest, FinishedRun, RunRequest};
pub use run_folder::{RunOutputs, RunSummary, Seeds};
pub use sweep::{
    merge as merge_sweeps, run as run_sweep, Definition as SweepDefinition,
    Options as SweepOptions, Overrides as SweepOverrides, Plan as SweepPlan, Report as SweepReport,
    Request as SweepRequest, Shard,
};
