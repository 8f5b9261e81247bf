//! Memory carried across worlds: every instance (a seed) runs trial `k` of its training in
//! training world `k`, its memory going on from one to the next, and is then evaluated, frozen
//! (`learn = false`) or still learning, in each of a set of held-out worlds.
//!
//! It is a sequence of batches that go on from the states the one before ended with
//! ([`Compiled::resume`]), so it runs on either backend with the same bits: training stage `k`
//! is a batch of the seeds in world `k` with `trials = k + 1`; the evaluation is a batch of every
//! (held-out world, seed), each starting from its seed's trained state, with the trials after
//! the training's.

use amnav_engine::batch::{Batch, Compiled, Engine, Outcome, RunOptions};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;
use amnav_kernel::layout::{State, TrialRecord};

/// What to train on and what to evaluate on.
pub struct Curriculum {
    /// The training worlds, one trial each, in order.
    pub train: Vec<World>,
    /// The held-out worlds.
    pub eval: Vec<World>,
    /// The parameters of training; the evaluation's are the same but for `learn` and
    /// `trials`.
    pub params: Params,
    /// The instances.
    pub seeds: Vec<u32>,
    /// Trials in each held-out world.
    pub eval_trials: u32,
    /// Evaluate with learning off.
    pub frozen: bool,
    /// Evaluate seed `s` in held-out world `s` only (as many worlds as seeds), rather than
    /// every seed in every held-out world.
    pub paired: bool,
}

/// What a curriculum gives back.
pub struct CurriculumOutcome {
    /// Training trial `k` of seed `s` (index in `seeds`): `train[s * train_worlds + k]`.
    pub train: Vec<TrialRecord>,
    /// The evaluation, world-major: job `e * seeds + s` is seed `s` in held-out world `e` (or,
    /// paired, job `s` is seed `s` in held-out world `s`), with its `eval_trials` records from
    /// `eval[job * eval_trials]`.
    pub eval: Vec<TrialRecord>,
    /// The evaluation's trials are these, counted from 0 over the whole sequence.
    pub first_eval_trial: u32,
    /// Decisions over every batch.
    pub decisions: u64,
    /// Seconds spent stepping, over every batch.
    pub seconds: f64,
}

fn run_batch(
    engine: &dyn Engine,
    batch: &Batch,
    from: Option<&[State]>,
    options: &RunOptions,
) -> Result<Outcome> {
    let mut compiled: Compiled = batch.compile()?;
    if let Some(states) = from {
        compiled.resume(states);
    }
    engine.run(&compiled, options)
}

/// Refuses a curriculum whose instances would run more than 100 trials: one per training
/// world, then `eval_trials` in each held-out world.
pub fn check_trials(stages: usize, eval_trials: u32) -> Result<()> {
    let total = stages as u64 + eval_trials as u64;
    if total > 100 {
        return Err(Error::Param {
            key: "trials".into(),
            reason: format!(
                "{} and {} in each held-out world make {total} trials, more than 100",
                amnav_engine::stdout::count(stages as u64, "training world"),
                amnav_engine::stdout::count(eval_trials as u64, "trial")
            ),
        });
    }
    Ok(())
}

/// Refuses a curriculum over worlds of several robots (a family file's `robots = R`): its
/// instances carry one robot's memory from world to world.
fn check_one_robot(c: &Curriculum) -> Result<()> {
    match c.train.iter().chain(&c.eval).find(|w| w.robot_count() > 1) {
        Some(w) => Err(several_robots(&w.name, w.robot_count())),
        None => Ok(()),
    }
}

/// Refuses a run's options that a curriculum does not take, as both front ends ask for a
/// curriculum (a run with training worlds): `given` says whether the caller gave an option (by
/// its name in the options table; `arrived` given as anything but `stay`). A curriculum runs
/// one robot a world, writes `trials.csv` alone, and needs its held-out worlds.
pub fn refuse_run_options(given: &dyn Fn(&str) -> bool) -> Result<()> {
    let refuse = |name: &str, reason: &str| {
        Err(Error::Option {
            name: name.into(),
            reason: reason.into(),
        })
    };
    if let Some(name) = ["robots", "arrived", "shared_memory"]
        .into_iter()
        .find(|n| given(n))
    {
        return refuse(
            name,
            "a curriculum runs one robot a world: for several, run without ⟨train_worlds⟩, with ⟨robots R⟩",
        );
    }
    if let Some(name) = ["render", "animate", "trace"]
        .into_iter()
        .find(|n| given(n))
    {
        return refuse(
            name,
            "a curriculum writes trials.csv alone, with no traces or pictures: run without ⟨train_worlds⟩ for them",
        );
    }
    if !given("worlds") {
        return refuse(
            "worlds",
            "⟨train_worlds⟩ needs the held-out worlds, ⟨worlds C..D⟩",
        );
    }
    Ok(())
}

/// The refusal of a curriculum over `name`, which holds `robots` robots a world.
pub fn several_robots(name: &str, robots: usize) -> Error {
    Error::Option {
        name: "world".into(),
        reason: format!(
            "`{name}` holds {robots} robots: a curriculum carries one robot's memory from world to world, so its worlds hold one robot each (run worlds of several robots without training worlds)"
        ),
    }
}

/// Refuses a curriculum with nothing to run or hold out, a paired one without a held-out
/// world per seed, too many trials, or worlds of several robots.
fn check_curriculum(c: &Curriculum) -> Result<()> {
    let n = c.seeds.len();
    let stages = c.train.len();
    if c.seeds.is_empty() || c.eval.is_empty() || c.eval_trials == 0 {
        return Err(Error::Option {
            name: "train_worlds".into(),
            reason: "a curriculum needs seeds, held-out worlds and at least one trial in them"
                .into(),
        });
    }
    if c.paired && c.eval.len() != n {
        return Err(Error::Option {
            name: "worlds".into(),
            reason: format!(
                "a paired curriculum needs a held-out world per seed: {} worlds, {n} seeds",
                c.eval.len()
            ),
        });
    }
    check_trials(stages, c.eval_trials)?;
    check_one_robot(c)
}

/// The held-out batch: each seed in its own world when paired, otherwise every seed in every
/// held-out world.
fn eval_batch(c: &Curriculum, params: Params) -> Batch {
    if c.paired {
        Batch {
            worlds: c.eval.clone(),
            params: vec![params],
            jobs: c
                .seeds
                .iter()
                .enumerate()
                .map(|(s, &seed)| amnav_engine::batch::Job {
                    robot: 0,
                    world: s,
                    params: 0,
                    seed,
                })
                .collect(),
        }
    } else {
        Batch::worlds_and_seeds(c.eval.clone(), params, &c.seeds)
    }
}

/// Runs a curriculum on `engine`.
pub fn run(engine: &dyn Engine, c: &Curriculum, options: &RunOptions) -> Result<CurriculumOutcome> {
    let n = c.seeds.len();
    let stages = c.train.len();
    let total = stages as u32 + c.eval_trials;
    check_curriculum(c)?;
    let keep = RunOptions {
        keep_states: true,
        ..options.clone()
    };
    let mut train = vec![TrialRecord::default(); n * stages];
    let mut states: Option<Vec<State>> = None;
    let (mut decisions, mut seconds) = (0, 0.0);
    for (k, world) in c.train.iter().enumerate() {
        let params = Params {
            trials: k as u32 + 1,
            ..c.params.clone()
        };
        let batch = Batch::seeds(world.clone(), params, c.seeds.iter().copied());
        let out = run_batch(engine, &batch, states.as_deref(), &keep)?;
        for s in 0..n {
            train[s * stages + k] = *out.record(s, k);
        }
        decisions += out.decisions;
        seconds += out.seconds;
        states = Some(out.states);
    }
    let params = Params {
        trials: total,
        learn: c.params.learn && !c.frozen,
        ..c.params.clone()
    };
    params.validate()?;
    let batch = eval_batch(c, params);
    let copies = if c.paired { 1 } else { c.eval.len() };
    let from: Option<Vec<State>> =
        states.map(|s| (0..copies).flat_map(|_| s.iter().copied()).collect());
    let out = run_batch(engine, &batch, from.as_deref(), options)?;
    let t = c.eval_trials as usize;
    let mut eval = Vec::with_capacity(batch.jobs.len() * t);
    for job in 0..batch.jobs.len() {
        eval.extend_from_slice(&out.instance(job)[stages..stages + t]);
    }
    Ok(CurriculumOutcome {
        train,
        eval,
        first_eval_trial: stages as u32,
        decisions: decisions + out.decisions,
        seconds: seconds + out.seconds,
    })
}
