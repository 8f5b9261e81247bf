//! `amnav check`: the same batch on the CPU path and on a GPU adapter, every record and every
//! final state compared. The command line and the Python package both go through here.

use crate::options::Given;
use amnav_engine::backend::Cpu;
use amnav_engine::batch::{Batch, Engine, GpuStats, Outcome, RunOptions};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::World;
use amnav_engine::progress::Progress;
use std::sync::Arc;

/// What one check compares: every world with every preset, seeds `0..seeds` each.
#[derive(Clone, Debug)]
pub struct CheckRequest {
    /// The worlds.
    pub worlds: Vec<World>,
    /// The presets (all three when empty).
    pub presets: Vec<Preset>,
    /// Trials per instance (the presets' own when `None`).
    pub trials: Option<u32>,
    /// `KEY=VALUE` settings applied after every preset.
    pub sets: Vec<String>,
    /// Seeds `0..seeds` for each world and preset.
    pub seeds: u32,
    /// The robots of each world, and their rules.
    pub robots: amnav_engine::model::robots::RobotChoice,
    /// The graphics API the GPU is reached through.
    pub api: amnav_engine::gpu::GpuApi,
}

impl CheckRequest {
    /// The check the options `given` ask for, of `worlds` (every shipped world when `None`),
    /// read the same way for both front ends.
    pub fn from_options(worlds: Option<Vec<World>>, given: &Given) -> Result<CheckRequest> {
        let worlds = match worlds {
            Some(worlds) => worlds,
            None => amnav_engine::model::world::EMBEDDED_WORLDS
                .iter()
                .filter_map(|(name, _)| amnav_engine::model::world::embedded(name))
                .collect(),
        };
        Ok(CheckRequest {
            worlds,
            presets: given.choices("preset")?,
            trials: given.count("trials")?,
            sets: given.many("set").to_vec(),
            seeds: given.count("seeds")?.unwrap_or(0),
            robots: crate::run::robot_options(given)?,
            api: given.choice("gpu_api")?,
        })
    }
}

/// What a check found.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Instances compared.
    pub instances: usize,
    /// Trials compared.
    pub trials: usize,
    /// The adapter that ran the GPU side, as `describe()` names it.
    pub adapter: String,
    /// How the GPU split the run.
    pub gpu: Option<GpuStats>,
    /// The first difference in words; `None` when everything agrees.
    pub difference: Option<String>,
}

impl CheckRequest {
    /// The presets it checks.
    pub fn presets(&self) -> Vec<Preset> {
        if self.presets.is_empty() {
            Preset::ALL.to_vec()
        } else {
            self.presets.clone()
        }
    }

    /// The batch: every world, then every preset, then every seed; refused when the check
    /// would not fit in the memory available ([`CheckRequest::fits`]).
    pub fn batch(&self) -> Result<Batch> {
        let batch = self.build()?;
        self.fits(&batch, None)?;
        Ok(batch)
    }

    /// The batch, unchecked.
    fn build(&self) -> Result<Batch> {
        if self.seeds == 0 {
            return Err(Error::Option {
                name: "seeds".into(),
                reason: "must be at least 1".into(),
            });
        }
        let mut params: Vec<Params> = self
            .presets()
            .iter()
            .map(|&p| Params::build(p, self.trials, &self.sets))
            .collect::<Result<_>>()?;
        for p in &mut params {
            self.robots.rules(p);
        }
        let worlds =
            amnav_engine::model::robots::with_robots(self.worlds.clone(), self.robots.robots)?;
        Ok(Batch::grid(worlds, params, self.seeds))
    }

    /// Refuses a check that would not fit in the memory available now: the batch, both paths'
    /// records and final states (held at once to be compared) and, given the adapter's chunk,
    /// what the GPU holds of one chunk on the host. [`CheckRequest::run`] calls it once the
    /// adapter is open, before either half runs.
    pub fn fits(&self, batch: &Batch, gpu_chunk: Option<usize>) -> Result<()> {
        let (instances, trials) = (batch.jobs.len(), batch.stride());
        let gpu = gpu_chunk.map_or(0, |c| {
            amnav_engine::batch::gpu_chunk_bytes(c.min(instances), trials)
        });
        let need = amnav_engine::batch::peak_bytes(instances, trials)
            .saturating_add(2 * amnav_engine::batch::outcome_bytes(instances, trials, true))
            .saturating_add(gpu);
        amnav_engine::batch::within_available(need, |need, free| {
            format!(
                "a check of {} x {} (each run on both paths) needs about {need:.1} GB at its peak (both paths' records and final states), more than the {free:.1} GB available: check fewer ⟨seeds⟩ or ⟨trials⟩",
                amnav_engine::stdout::count(instances as u64, "instance"),
                amnav_engine::stdout::count(trials as u64, "trial"),
            )
        })
    }

    /// Runs the batch on the CPU path and on `gpu`, and compares them. `progress` reports on
    /// stderr (the command line); without it nothing is printed.
    pub fn run(&self, gpu: &dyn Engine, progress: bool) -> Result<CheckReport> {
        let batch = self.build()?;
        self.fits(&batch, gpu.chunk_instances(batch.stride()))?;
        let cpu = self.run_on(&Cpu, progress)?;
        self.compare(&cpu, gpu, progress)
    }

    /// The batch's outcome on `engine`, final states kept.
    pub fn run_on(&self, engine: &dyn Engine, progress: bool) -> Result<Outcome> {
        let batch = self.build()?;
        let compiled = batch.compile()?;
        let n = batch.jobs.len() as u64;
        let label = format!("amnav check ({})", engine.name());
        let reporter = Arc::new(if progress {
            Progress::start(&label, n)
        } else {
            Progress::silent()
        });
        let options = RunOptions {
            keep_states: true,
            progress: Some(reporter.clone()),
            ..RunOptions::default()
        };
        let outcome = engine.run(&compiled, &options)?;
        reporter.finish();
        Ok(outcome)
    }

    /// Runs the batch on `gpu` and compares it with the CPU path's outcome `cpu`.
    pub fn compare(&self, cpu: &Outcome, gpu: &dyn Engine, progress: bool) -> Result<CheckReport> {
        let batch = self.build()?;
        let out = self.run_on(gpu, progress)?;
        let labels: Vec<String> = self
            .presets()
            .iter()
            .map(|p| p.name().to_string())
            .collect();
        Ok(CheckReport {
            instances: batch.jobs.len(),
            trials: batch
                .jobs
                .iter()
                .map(|j| batch.params[j.params].trials as usize)
                .sum(),
            adapter: gpu.describe(),
            gpu: out.gpu.clone(),
            difference: crate::report::first_difference(&batch, cpu, &out, &labels),
        })
    }
}
