//! One `amnav run`, as a value: a [`RunRequest`] (worlds, parameters, seeds, what to keep) runs
//! on an engine to a [`FinishedRun`], which writes the folder `amnav run` writes. The command
//! line and the Python package both go through here, so their folders are the same bytes.

use crate::curriculum::{Curriculum, CurriculumOutcome};
use crate::folder::{Claim, Folder, Kind};
use crate::options::{Given, SeedChoice};
use crate::pictures::{check_image_size, Animation, CONTACT_TILES};
use crate::report::{summarise, Summary};
use crate::run_folder::{RunOutputs, Seeds};
use crate::schema::TRIALS_CSV;
use amnav_engine::backend::EngineSpec;
use amnav_engine::batch::{Batch, ContactSpec, Engine, EngineInfo, HeatGrids, Outcome, RunOptions};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::family::parse_worlds;
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::robots::RobotChoice;
use amnav_engine::model::world::World;
use amnav_engine::progress::Progress;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Claims `out` for a run (or a curriculum) of `definition`; see [`crate::folder`].
pub(crate) fn claim_run(out: &Path, definition: serde_json::Value, force: bool) -> Result<Folder> {
    Folder::claim(
        out,
        &Claim {
            kind: Kind::Run,
            identity: vec![("definition", definition)],
            force,
            allowed: &[],
        },
    )
}

/// What one run runs and keeps.
#[derive(Clone, Debug)]
pub struct RunRequest {
    /// The worlds: one, or worlds A..B of a family, each with every seed.
    pub worlds: Vec<World>,
    /// The family file the worlds were drawn from, kept as `family.toml`.
    pub family: Option<String>,
    /// The preset the parameters started from.
    pub preset: Preset,
    /// The parameters.
    pub params: Params,
    /// The seeds, in order.
    pub seeds: Vec<u32>,
    /// Trace the first `trace` instances (seeds of the first world).
    pub trace: usize,
    /// Draw the run's pictures, this many pixels on the long side.
    pub pictures: Option<u32>,
    /// Draw its animations too (with the pictures), sampling the swarm as it runs.
    pub animation: Option<Animation>,
    /// The robots it was asked for, already in `worlds` and `params` ([`RobotChoice::apply`](amnav_engine::model::robots::RobotChoice::apply)).
    pub robots: amnav_engine::model::robots::RobotChoice,
}

/// The most bytes of swarm samples a run keeps.
pub const SWARM_BYTES: u64 = 64 << 20;

impl RunRequest {
    /// The run the options `given` ask for in `worlds` (one world, or worlds of the family
    /// whose file is `family`): the one reading of `run`'s options, for the command line and
    /// Python alike. The parameters are the preset's, then the trials, then each setting; the
    /// robots are placed; the seeds listed once their memory is checked; the request checked.
    pub fn from_options(
        worlds: Vec<World>,
        family: Option<String>,
        given: &Given,
    ) -> Result<RunRequest> {
        let (preset, mut params, robots) = model_options(given)?;
        let worlds = robots.apply(worlds, &mut params)?;
        let robot_count: usize = worlds.iter().map(World::robot_count).sum();
        let seeds = match run_seeds(given, 1000)? {
            SeedChoice::List(seeds) => seeds,
            SeedChoice::Count(n) => {
                // Before the seeds are listed.
                amnav_engine::batch::check_memory(
                    (n as usize).saturating_mul(robot_count),
                    params.trials as usize,
                    amnav_engine::batch::RUN_ADVICE,
                )?;
                (0..n).map(|s| s as u32).collect()
            }
        };
        let drawn = given.flag("render") || given.flag("animate");
        let pictures = match drawn {
            true => Some(check_image_size(
                given.count::<u64>("image_size")?.unwrap_or(0),
            )?),
            false => None,
        };
        let animation = match given.flag("animate") {
            true => Some(Animation {
                frame_size: given.count("frame_size")?.unwrap_or(0),
                fps: given.count("fps")?.unwrap_or(0),
                swarm: given.count("swarm")?.unwrap_or(Animation::default().swarm),
            }),
            false => None,
        };
        let request = RunRequest {
            worlds,
            family,
            preset,
            params,
            seeds,
            trace: given.count("trace")?.unwrap_or(0),
            pictures,
            animation,
            robots,
        };
        request.validate()?;
        Ok(request)
    }

    /// Checks what can be checked before anything runs: at least one seed and one world, the
    /// picture size, and the memory the records need.
    pub fn validate(&self) -> Result<()> {
        if self.seeds.is_empty() {
            return Err(Error::Option {
                name: "seeds".into(),
                reason: "must be at least 1".into(),
            });
        }
        if self.worlds.is_empty() {
            return Err(Error::Option {
                name: "world".into(),
                reason: "names no world".into(),
            });
        }
        if let Some(size) = self.pictures {
            check_image_size(size)?;
        }
        if let Some(animation) = &self.animation {
            animation.check()?;
            // The samples travel in one buffer beside the heat map's: at most 64 MiB of them.
            let spec = animation.swarm_spec(self.seeds[0], self.seeds.len(), &self.params);
            let bytes = spec.len() as u64 * 4;
            if bytes > SWARM_BYTES {
                return Err(Error::Option {
                    name: "swarm".into(),
                    reason: format!(
                        "{} instances x {} trials x {} samples a trial need {} MiB, more than {} MiB: show fewer instances",
                        spec.count,
                        spec.trials,
                        spec.frames,
                        bytes.div_ceil(1 << 20),
                        SWARM_BYTES >> 20
                    ),
                });
            }
            if self.pictures.is_none() {
                return Err(Error::Option {
                    name: "animate".into(),
                    reason: "draws with the pictures: add ⟨render⟩".into(),
                });
            }
        }
        let robots: usize = self.worlds.iter().map(World::robot_count).sum();
        amnav_engine::batch::check_memory(
            self.seeds.len().saturating_mul(robots),
            self.params.trials as usize,
            amnav_engine::batch::RUN_ADVICE,
        )
    }

    /// The batch: every world, each with every seed.
    pub fn batch(&self) -> Batch {
        Batch::worlds_and_seeds(self.worlds.clone(), self.params.clone(), &self.seeds)
    }

    /// What the folder's manifest records as the run's definition: everything that changes
    /// its results or its files, and nothing else (not the backend, not the threads).
    pub fn definition(&self) -> serde_json::Value {
        let mut definition = serde_json::json!({
            "worlds": amnav_engine::model::world::worlds_json(&self.worlds),
            "preset": self.preset.name(),
            "parameters": self.params.to_json(),
            "seeds": Seeds::of(&self.seeds),
            "trace": self.trace,
            "pictures": self.pictures,
        });
        if let Some(animation) = &self.animation {
            definition["animation"] = serde_json::json!(animation);
        }
        if let Some(robots) = self.robots.definition() {
            definition["robots"] = robots;
        }
        definition
    }

    /// Claims `out` for this run (see the folder module): refused in one line when it holds
    /// something else, unless `force` and amnav made it.
    pub fn claim(&self, out: &Path, force: bool) -> Result<Folder> {
        claim_run(out, self.definition(), force)
    }

    /// Runs the batch on `engine`, counting on `progress` and stopping when `stop` is set.
    pub fn run(
        &self,
        engine: &dyn Engine,
        progress: Arc<Progress>,
        stop: Option<Arc<AtomicBool>>,
    ) -> Result<FinishedRun> {
        self.validate()?;
        let batch = self.batch();
        let compiled = batch.compile()?;
        let one_world = batch.worlds.len() == 1;
        // The pictures need the first instance's trace, and with robots each robot's of the
        // first world's first seed.
        let traced = if self.pictures.is_some() {
            self.trace.max(batch.worlds[0].robot_count())
        } else {
            self.trace
        };
        // Traced instances are seeds of the first world, whose file the folder keeps; a run in
        // many worlds also traces the first seed of each of its first worlds, a tile each of
        // its sheet.
        // The first world's instances: a robot alone in it, or its robots, seed after seed.
        let first_world = self.seeds.len() * batch.worlds[0].robot_count();
        let first_of = |w: usize| batch.jobs.iter().position(|j| j.world == w).unwrap_or(0);
        let mut trace: Vec<usize> = (0..traced.min(first_world)).collect();
        let sheet: Vec<(usize, usize)> = if self.pictures.is_some() && !one_world {
            (0..batch.worlds.len().min(CONTACT_TILES / 4))
                .map(|w| (w, first_of(w)))
                .collect()
        } else {
            Vec::new()
        };
        trace.extend(sheet.iter().map(|&(_, i)| i).filter(|i| *i >= first_world));
        // The heat map and the contact sheet picture one world.
        let heat = self.pictures.filter(|_| one_world).map(|size| {
            let world = &batch.worlds[0];
            HeatGrids {
                heat: crate::pictures::spec_for(world, self.params.trials, size),
                contact: Some(ContactSpec::new(
                    &world.header,
                    self.seeds[0],
                    self.seeds.len().min(CONTACT_TILES) as u32,
                    size,
                )),
                swarm: self
                    .animation
                    .map(|a| a.swarm_spec(self.seeds[0], self.seeds.len(), &self.params)),
            }
        });
        let options = RunOptions {
            trace,
            heat,
            progress: Some(progress),
            stop,
            ..RunOptions::default()
        };
        let outcome = engine.run(&compiled, &options)?;
        let all: Vec<usize> = (0..batch.jobs.len()).collect();
        let mut summary = summarise(
            &outcome.records,
            outcome.stride,
            &all,
            self.params.trials,
            &batch.shortest_paths(),
        );
        summary.robots = crate::report::summarise_robots(&batch, &outcome);
        Ok(FinishedRun {
            request: self.clone(),
            batch,
            outcome,
            summary,
            backend: engine.info(),
            heat,
            sheet,
        })
    }
}

/// A run that has finished: its records, its summary, and what its folder needs.
pub struct FinishedRun {
    /// What ran.
    pub request: RunRequest,
    /// The batch it ran.
    pub batch: Batch,
    /// What the engine returned.
    pub outcome: Outcome,
    /// The summary of every instance.
    pub summary: Summary,
    /// The engine that ran it.
    pub backend: EngineInfo,
    heat: Option<HeatGrids>,
    sheet: Vec<(usize, usize)>,
}

impl FinishedRun {
    /// The files of its folder, as [`RunOutputs`].
    pub fn outputs(&self) -> RunOutputs<'_> {
        RunOutputs {
            batch: &self.batch,
            preset: self.request.preset.name(),
            seeds: &self.request.seeds,
            outcome: &self.outcome,
            summary: &self.summary,
            backend: self.backend.clone(),
            heat: self.heat.zip(self.request.pictures),
            family: self.request.family.as_deref(),
            sheet: self.sheet.clone(),
        }
    }

    /// Writes the run's folder into `out`, as `amnav run --out OUT` does: claimed, staged and
    /// committed. Its pictures are a step after it (`amnav_render::draw_run`), drawn from the
    /// committed folder as `amnav render` draws them.
    pub fn save(&self, out: &Path, force: bool) -> Result<()> {
        let mut folder = self.request.claim(out, force)?;
        self.write_into(&mut folder)
    }

    /// Writes into a folder already claimed for this run's request: its files, in one commit.
    pub fn write_into(&self, folder: &mut Folder) -> Result<()> {
        let staging = folder.stage()?;
        self.outputs().write(&staging)?;
        folder.commit(&serde_json::Map::new(), false)?;
        Ok(())
    }
}

/// The seeds `run`'s options ask for: ⟨seed⟩ alone, ⟨seeds⟩ (a count, or from Python the
/// seeds), or `default` seeds.
fn run_seeds(given: &Given, default: u64) -> Result<SeedChoice> {
    match (given.seeds("seeds")?, given.count::<u32>("seed")?) {
        (Some(_), Some(_)) => Err(Error::Option {
            name: "seed".into(),
            reason: "not with ⟨seeds⟩ (⟨seed⟩ runs one seed, ⟨seeds⟩ many)".into(),
        }),
        (None, Some(seed)) => Ok(SeedChoice::List(vec![seed])),
        (Some(seeds), None) => Ok(seeds),
        (None, None) => Ok(SeedChoice::Count(default)),
    }
}

/// The model `run`'s options `given` ask for, as a run and a stepping session read them: the
/// preset, the parameters (the preset's, then ⟨trials⟩, then each ⟨set⟩) and the robots.
pub fn model_options(given: &Given) -> Result<(Preset, Params, RobotChoice)> {
    let preset: Preset = given.choice("preset")?;
    let params = Params::build(preset, given.count("trials")?, given.many("set"))?;
    Ok((preset, params, robot_options(given)?))
}

/// The robots the options `given` ask for: ⟨robots⟩, ⟨arrived⟩ and ⟨shared_memory⟩.
pub fn robot_options(given: &Given) -> Result<RobotChoice> {
    Ok(RobotChoice {
        robots: given.count("robots")?,
        arrived: given.choice("arrived")?,
        shared_memory: given.flag("shared_memory"),
    })
}

/// Where the options `given` run: ⟨backend⟩, ⟨gpu_api⟩ and ⟨threads⟩.
pub fn engine_spec(given: &Given) -> Result<EngineSpec> {
    Ok(EngineSpec {
        backend: given.choice("backend")?,
        api: given.choice("gpu_api")?,
        threads: given.count("threads")?,
    })
}

/// A curriculum as `amnav run --world FAMILY --train-worlds A..B --worlds C..D` asks for it,
/// and as Python's `amnav.curriculum` does: checked, then drawn, run and written into a folder
/// the same way by both.
#[derive(Clone, Debug)]
pub struct CurriculumRequest {
    /// The family whose worlds it trains and is evaluated in (its file goes into the folder).
    pub family: amnav_engine::model::family::Family,
    /// Its training worlds, one trial each.
    pub train: std::ops::Range<u32>,
    /// Its held-out worlds.
    pub eval: std::ops::Range<u32>,
    /// The preset the parameters start from.
    pub preset: Preset,
    /// The training's parameters (one trial).
    pub params: Params,
    /// Trials in each held-out world.
    pub eval_trials: u32,
    /// The instances.
    pub seeds: Vec<u32>,
    /// Evaluate with learning off.
    pub frozen: bool,
}

impl CurriculumRequest {
    /// Checks a curriculum before anything is drawn or listed: the ranges do not overlap, the
    /// held-out trials come from `trials` or a `trials=N` of `sets` (default 1), and the batch
    /// fits in memory.
    #[allow(clippy::too_many_arguments)]
    pub fn new<S: AsRef<str>>(
        family: amnav_engine::model::family::Family,
        train: std::ops::Range<u32>,
        eval: std::ops::Range<u32>,
        preset: Preset,
        trials: Option<u32>,
        sets: &[S],
        seeds: SeedChoice,
        frozen: bool,
    ) -> Result<CurriculumRequest> {
        if train.start < eval.end && eval.start < train.end {
            return Err(Error::Option {
                name: "worlds".into(),
                reason: format!(
                    "the held-out worlds {}..{} overlap the training worlds {}..{}",
                    eval.start, eval.end, train.start, train.end
                ),
            });
        }
        if family.robots > 1 {
            return Err(crate::curriculum::several_robots(
                &family.name,
                family.robots as usize,
            ));
        }
        let eval_trials = Params::build(preset, Some(trials.unwrap_or(1)), sets)?.trials;
        crate::curriculum::check_trials(train.len(), eval_trials)?;
        let mut params = Params::build(preset, Some(1), sets)?;
        params.trials = 1;
        let count = match &seeds {
            SeedChoice::Count(0) => {
                return Err(Error::Option {
                    name: "seeds".into(),
                    reason: "must be at least 1".into(),
                })
            }
            SeedChoice::Count(n) => *n as usize,
            SeedChoice::List(list) => list.len(),
        };
        amnav_engine::batch::check_memory(
            count.saturating_mul(train.len() + eval.len()),
            eval_trials.max(1) as usize,
            amnav_engine::batch::RUN_ADVICE,
        )?;
        let seeds = match seeds {
            SeedChoice::Count(n) => (0..n).map(|s| s as u32).collect(),
            SeedChoice::List(list) => list,
        };
        Ok(CurriculumRequest {
            family,
            train,
            eval,
            preset,
            params,
            eval_trials,
            seeds,
            frozen,
        })
    }

    /// The curriculum the options `given` ask for (`run` with ⟨train_worlds⟩), read the same
    /// way for both front ends: the run's options a curriculum does not take are refused, the
    /// ranges read, and only then is the family found (`family`, which may refuse a world file).
    pub fn from_options(
        given: &Given,
        family: impl FnOnce() -> Result<amnav_engine::model::family::Family>,
    ) -> Result<CurriculumRequest> {
        crate::curriculum::refuse_run_options(&|name| given.given(name))?;
        let train = parse_worlds(given.text("train_worlds").unwrap_or(""))?;
        let eval = parse_worlds(given.text("worlds").unwrap_or(""))?;
        let family = family()?;
        let seeds = run_seeds(given, 100)?;
        CurriculumRequest::new(
            family,
            train,
            eval,
            given.choice("preset")?,
            given.count("trials")?,
            given.many("set"),
            seeds,
            given.flag("frozen"),
        )
    }

    /// The family file or shipped family's name `path` a curriculum trains in, refusing a
    /// world file.
    pub fn family_at(path: &Path) -> Result<amnav_engine::model::family::Family> {
        match amnav_engine::model::resolve_as(path, true)? {
            amnav_engine::model::Input::Family(family) => Ok(family),
            amnav_engine::model::Input::World(_) => Err(Error::Option {
                name: "train_worlds".into(),
                reason: format!(
                    "{} is a world file: a curriculum needs a family file",
                    path.display()
                ),
            }),
        }
    }

    /// Draws its worlds, calling `done` after each, and returns the curriculum to run; stops
    /// with [`Error::Interrupted`] once `stop` is set.
    pub fn draw(&self, done: &(dyn Fn() + Sync), stop: &AtomicBool) -> Result<Curriculum> {
        let worlds = |range: &std::ops::Range<u32>| -> Result<Vec<World>> {
            Ok(self
                .family
                .worlds_until(range.clone(), done, stop)?
                .into_iter()
                .map(|g| g.world)
                .collect())
        };
        Ok(Curriculum {
            train: worlds(&self.train)?,
            eval: worlds(&self.eval)?,
            params: self.params.clone(),
            seeds: self.seeds.clone(),
            eval_trials: self.eval_trials,
            frozen: self.frozen,
            paired: false,
        })
    }

    /// What its folder's manifest records as its definition.
    pub fn definition(&self, c: &Curriculum) -> serde_json::Value {
        serde_json::json!({
            "curriculum": {
                "train": amnav_engine::model::world::worlds_json(&c.train),
                "eval": amnav_engine::model::world::worlds_json(&c.eval),
                "eval_trials": self.eval_trials,
                "frozen": self.frozen,
            },
            "preset": self.preset.name(),
            "parameters": self.params.to_json(),
            "seeds": Seeds::of(&self.seeds),
        })
    }

    /// Claims `out` for it, as a run claims its folder.
    pub fn claim(&self, c: &Curriculum, out: &Path, force: bool) -> Result<Folder> {
        claim_run(out, self.definition(c), force)
    }

    /// Writes its folder's files (`trials.csv`, `family.toml`) into `folder`, all at once.
    pub fn write_into(
        &self,
        c: &Curriculum,
        outcome: &CurriculumOutcome,
        folder: &mut Folder,
    ) -> Result<()> {
        let staging = folder.stage()?;
        crate::folder::write_atomic(
            &staging.join(TRIALS_CSV),
            &crate::report::curriculum_csv(c, outcome)?,
        )?;
        crate::folder::write_atomic(&staging.join("family.toml"), self.family.text.as_bytes())?;
        folder.commit(&serde_json::Map::new(), false)?;
        Ok(())
    }

    /// The summary of its evaluation, as the table prints it.
    pub fn summary(&self, c: &Curriculum, outcome: &CurriculumOutcome) -> Summary {
        let batch = Batch::worlds_and_seeds(c.eval.clone(), c.params.clone(), &c.seeds);
        let jobs: Vec<usize> = (0..batch.jobs.len()).collect();
        summarise(
            &outcome.eval,
            self.eval_trials as usize,
            &jobs,
            self.eval_trials,
            &batch.shortest_paths(),
        )
    }
}
