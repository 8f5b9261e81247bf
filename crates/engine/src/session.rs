//! A stepping session: N environments whose state lives between calls, for an agent of the
//! caller's to act in, or for the built-in controller to advance a few steps at a time.
//!
//! The caller owns the loop and steps it, as rapier's `PhysicsPipeline::step` advances what the
//! caller holds: [`Session::reset`] starts new episodes, [`Session::step`] applies one action
//! per environment and reports what an agent sees ([`Observations`]), and [`Session::advance`]
//! runs the memory's own recall. A session drives its backend's one stepper, the one a batch
//! runs to its end (`backend/cpu.rs`, `gpu/stepper.rs`). On the GPU the buffers and pipelines
//! stay alive between calls; a step writes the actions, dispatches once and reads back each
//! environment's sight (64 bytes). Both backends run the same twins (`cpu/trial.rs`,
//! `shaders/trial.wgsl`), so every observation, reward and flag is the same bit for bit.
//!
//! **Episodes and seeds.** Under an agent, environment i's episode e is a trial of its own
//! (its parameters' `trials` is 1): its key is `H(seed_i, EPISODE_STREAM, e)`, its world is
//! world `key mod n` of the session's n worlds, and the key seeds its random streams (sensor
//! noise). Nothing depends on the number of environments, the order of resets or the backend.

pub use crate::batch::stepping::{Control, ObservationsMut, Signals, OBSERVATION_SIZE};
use crate::batch::stepping::{Frame, Last, Stepper};
use crate::batch::{Batch, Outcome};
use crate::error::{Error, Result};
use crate::model::params::Params;
use crate::model::world::World;
use amnav_kernel::cpu::situation::encode;
use amnav_kernel::fixed::{len_to_metres, turn_to_degrees_signed, turn_to_radians_signed};
use amnav_kernel::layout::{
    Counts, Instance, Move, Sight, State, AGENT_MOVE, NO_ACTION, NO_TRACE, STATE_DONE, X_NO, X_OF,
    X_OL, X_OR, X_TL, X_TR,
};
use amnav_kernel::rng::draw;
use bytemuck::Zeroable;
use rayon::prelude::*;

/// The random stream of episode keys: `H(seed, EPISODE_STREAM, episode)`.
pub const EPISODE_STREAM: u32 = 0x3000_0000;

/// The actions an agent may take: SPEC section 4's four, in its order.
pub const ACTIONS: u32 = 4;

/// What each of an observation's floats is, in order.
pub const OBSERVATION_FIELDS: [&str; OBSERVATION_SIZE] = [
    "sonar_left_m",
    "sonar_front_m",
    "sonar_right_m",
    "target_distance_m",
    "target_rd_rad",
    "left_wheel_mps",
    "right_wheel_mps",
    "x_ol",
    "x_of",
    "x_or",
    "x_no",
    "x_tl",
    "x_tr",
];

/// The weights of the scalar reward, built from the model's own signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardWeights {
    /// For reaching the target.
    pub reached: f32,
    /// For a rewarded decision (the target known, no punishment).
    pub reward: f32,
    /// For an obstacle punishment (a collision, or too near an obstacle).
    pub obstacle: f32,
    /// For a target punishment (too little progress towards the target).
    pub target: f32,
    /// For a stall punishment.
    pub stall: f32,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            reached: 10.0,
            reward: 0.1,
            obstacle: -1.0,
            target: -0.1,
            stall: -0.5,
        }
    }
}

/// What a reset or a step gives back, one entry per environment, in buffers kept by the
/// session between calls.
#[derive(Clone, Debug, Default)]
pub struct Observations {
    /// `OBSERVATION_SIZE` floats per environment ([`OBSERVATION_FIELDS`]).
    pub values: Vec<f32>,
    /// The scalar reward ([`RewardWeights`]); 0 on a reset.
    pub rewards: Vec<f32>,
    /// The episode reached the target.
    pub terminated: Vec<bool>,
    /// The episode ran out of decisions (`max_decisions`).
    pub truncated: Vec<bool>,
    /// The model's signals.
    pub signals: Vec<Signals>,
    /// The environment's robot has ended its episode (at its target or out of decisions): in a
    /// world of several robots it waits, its actions ignored, until its world's episode ends.
    pub done: Vec<bool>,
    /// The environment's robot has reached its target in this episode.
    pub reached: Vec<bool>,
}

impl Observations {
    /// Its buffers as [`ObservationsMut`] for `n` environments, grown to that size first (a
    /// session's own buffers grow once, on its first call).
    pub fn rows(&mut self, n: usize) -> ObservationsMut<'_> {
        self.values.resize(n * OBSERVATION_SIZE, 0.0);
        self.rewards.resize(n, 0.0);
        self.terminated.resize(n, false);
        self.truncated.resize(n, false);
        self.signals.resize(n, Signals::default());
        self.done.resize(n, false);
        self.reached.resize(n, false);
        ObservationsMut {
            values: &mut self.values,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            signals: &mut self.signals,
            done: &mut self.done,
            reached: &mut self.reached,
        }
    }
}

impl ObservationsMut<'_> {
    /// Refuses rows that are not `n` environments' (the field named).
    fn check(&self, n: usize) -> Result<()> {
        let sizes = [
            ("obs", self.values.len(), n * OBSERVATION_SIZE),
            ("rewards", self.rewards.len(), n),
            ("terminated", self.terminated.len(), n),
            ("truncated", self.truncated.len(), n),
            ("signals", self.signals.len(), n),
            ("done", self.done.len(), n),
            ("reached", self.reached.len(), n),
        ];
        match sizes.into_iter().find(|(_, got, want)| got != want) {
            Some((name, got, want)) => Err(bad(
                name,
                format!("has {got} entries where {n} environments take {want}"),
            )),
            None => Ok(()),
        }
    }
}

/// One environment's finished episode (or the episode so far).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Episode {
    /// The episode's index for its environment, from 0.
    pub index: u32,
    /// Its key, `H(seed, EPISODE_STREAM, index)`.
    pub key: u32,
    /// The world it runs in, an index into the session's worlds.
    pub world: u32,
    /// Decisions made.
    pub decisions: u32,
    /// The counts so far.
    pub counts: Counts,
}

/// Where a session runs.
pub enum SessionBackend {
    /// The CPU path, on the rayon pool.
    Cpu,
    /// A GPU adapter: one the session keeps, or one opened for the whole process.
    Gpu(crate::gpu::stepper::GpuHandle<'static>),
}

/// N environments and their state between calls.
pub struct Session {
    stepper: Box<dyn Stepper>,
    control: Control,
    worlds: Vec<World>,
    params: Params,
    /// The fixed-point parameters of the one parameter set.
    fixed: amnav_kernel::layout::FixedParams,
    seeds: Vec<u32>,
    episodes: Vec<u32>,
    keys: Vec<u32>,
    /// The robots of each world: environments `g R .. (g + 1) R` are world copy g's robots.
    robots: usize,
    /// Whether each environment's robot has reached its target in this episode.
    reached: Vec<bool>,
    /// What each environment was after the last call, for the step's signals and flags.
    last: Vec<Last>,
    actions: Vec<u32>,
    /// The agent's own moves (action [`AGENT_MOVE`]), and the wheel speeds it gave each
    /// environment last, which its observation then shows: both from its first step of its
    /// own wheel speeds ([`Session::step_wheels_into`]).
    moves: Vec<Move>,
    commanded: Option<Vec<[f32; 2]>>,
    /// The grid of the agent's last wheel speeds.
    grid: WheelGrid,
    weights: RewardWeights,
    out: Observations,
    /// Decisions made under an agent since the session began.
    decisions: u64,
}

/// The steps one call of `advance` may run under an agent: a decision, the look after a
/// retreat and the trial's end, with room to spare; the loop stops by itself at the next
/// decision.
const AGENT_BUDGET: u32 = 4;

fn bad(field: &str, reason: String) -> Error {
    Error::Argument {
        name: field.into(),
        reason,
    }
}

/// The most levels a wheel's grid may have for every pair's move to be made once, when the
/// grid is first given (64 levels: 4,096 moves).
const TABLED_LEVELS: usize = 64;

/// The grid of an agent's wheel speeds: each level's speed and, for a grid of at most
/// [`TABLED_LEVELS`] levels, every pair's move, both made once for the session's parameters.
#[derive(Default)]
struct WheelGrid {
    /// Each level's speed (m/s): `speeds[k]`, `k` steps of `speeds.len() - 1` from the slower
    /// end of the range.
    speeds: Vec<f64>,
    /// The move of the left level `l` and the right level `r` at `l * levels + r`; empty for a
    /// larger grid.
    moves: Vec<Move>,
}

impl WheelGrid {
    /// The grid of `denominator` steps of `params`' wheel speed range.
    fn new(params: &Params, denominator: u32) -> WheelGrid {
        let (lo, hi) = params.wheel_range();
        let speeds: Vec<f64> = (0..=denominator)
            .map(|k| lo + (hi - lo) * k as f64 / denominator as f64)
            .collect();
        let levels = speeds.len();
        let moves = if levels <= TABLED_LEVELS {
            (0..levels * levels)
                .map(|k| params.move_of(speeds[k / levels], speeds[k % levels]))
                .collect()
        } else {
            Vec::new()
        };
        WheelGrid { speeds, moves }
    }

    /// The move of the levels `[left, right]` (each within the grid), and their speeds.
    #[inline]
    fn move_of(&self, params: &Params, [l, r]: [u32; 2]) -> (Move, f64, f64) {
        let (left, right) = (self.speeds[l as usize], self.speeds[r as usize]);
        let m = match self.moves.is_empty() {
            true => params.move_of(left, right),
            false => self.moves[l as usize * self.speeds.len() + r as usize],
        };
        (m, left, right)
    }
}

impl Session {
    /// A session for an agent: `envs` environments over `worlds` (one, or a family's range),
    /// environment i first seeded with `seeds[i]`. Every environment starts its episode 0.
    ///
    /// Worlds of R robots (every world of a session holds the same number) make each run of R
    /// environments one world's robots, robot 0 first, stepped together: an episode is theirs
    /// together, keyed by its robot 0's seed, and ends when all of them are done.
    pub fn agent(
        worlds: Vec<World>,
        params: &Params,
        seeds: &[u32],
        retreat: bool,
        backend: SessionBackend,
    ) -> Result<Session> {
        if worlds.is_empty() {
            return Err(bad("world", "names no world".into()));
        }
        if seeds.is_empty() {
            return Err(bad("num_envs", "must be at least 1".into()));
        }
        let robots = session_robots(&worlds, seeds.len())?;
        let mut params = params.clone();
        params.trials = 1;
        let batch = Batch {
            worlds: worlds.clone(),
            params: vec![params.clone()],
            jobs: (0..seeds.len())
                .map(|i| crate::batch::Job {
                    robot: (i % robots) as u32,
                    world: 0,
                    params: 0,
                    seed: seeds[i - i % robots],
                })
                .collect(),
        };
        let mut session = Session::open(batch, Control::Agent { retreat }, backend)?;
        session.reset(None, Some(seeds))?;
        Ok(session)
    }

    /// A session of the built-in controller over `batch` (as `amnav run` builds it): each
    /// instance an environment, stepped by [`Session::advance`]; its records are the run's.
    pub fn memory(batch: Batch, backend: SessionBackend) -> Result<Session> {
        Session::open(batch, Control::Memory, backend)
    }

    fn open(batch: Batch, control: Control, backend: SessionBackend) -> Result<Session> {
        let trials = batch.params.iter().map(|p| p.trials as usize).max();
        crate::batch::check_session_memory(batch.jobs.len(), trials.unwrap_or(1))?;
        let robots = uniform_robots(&batch)?;
        let compiled = batch.compile()?;
        let n = compiled.instances.len();
        let stepper: Box<dyn Stepper> = match backend {
            SessionBackend::Cpu => {
                Box::new(crate::backend::CpuStepper::for_session(compiled, robots))
            }
            SessionBackend::Gpu(gpu) => Box::new(crate::gpu::stepper::GpuStepper::new(
                gpu, compiled, control,
            )?),
        };
        let seeds: Vec<u32> = batch.jobs.iter().map(|j| j.seed).collect();
        Ok(Session {
            robots,
            reached: vec![false; n],
            stepper,
            control,
            fixed: batch.params[0].to_fixed(),
            params: batch.params[0].clone(),
            worlds: batch.worlds,
            episodes: vec![0; n],
            keys: seeds.clone(),
            seeds,
            last: vec![Last::default(); n],
            actions: vec![NO_ACTION; n],
            moves: Vec::new(),
            commanded: None,
            grid: WheelGrid::default(),
            weights: RewardWeights::default(),
            out: Observations::default(),
            decisions: 0,
        })
    }

    /// The robots of each world (1 for a robot alone): environments `g R .. (g + 1) R` are
    /// one world's robots.
    pub fn robots(&self) -> usize {
        self.robots
    }

    /// The number of environments.
    pub fn len(&self) -> usize {
        self.seeds.len()
    }

    /// Whether the session has no environment (never: it is refused).
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty()
    }

    /// `cpu` or `gpu`.
    pub fn backend(&self) -> &'static str {
        self.stepper.name()
    }

    /// The session's worlds.
    pub fn worlds(&self) -> &[World] {
        &self.worlds
    }

    /// The parameters (under an agent, with `trials` = 1).
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Sets the weights of the scalar reward.
    pub fn set_weights(&mut self, weights: RewardWeights) {
        self.weights = weights;
    }

    /// What the last reset or step gave back.
    pub fn observations(&self) -> &Observations {
        &self.out
    }

    /// Decisions made under the agent so far.
    pub fn decisions(&self) -> u64 {
        self.decisions
    }

    /// Starts a new episode in each environment `mask` selects (all when `None`): with `seeds`
    /// (one per environment, read where the mask selects), environment i's seed becomes
    /// `seeds[i]` and its episodes count from 0 again; otherwise its next episode begins.
    pub fn reset(&mut self, mask: Option<&[bool]>, seeds: Option<&[u32]>) -> Result<&Observations> {
        self.with_own_buffers(|s, rows| s.reset_into(mask, seeds, rows))
    }

    /// Runs `call` writing into the session's own buffers, and gives them back.
    fn with_own_buffers(
        &mut self,
        call: impl FnOnce(&mut Session, &mut ObservationsMut<'_>) -> Result<()>,
    ) -> Result<&Observations> {
        let mut out = std::mem::take(&mut self.out);
        let n = self.len();
        let done = call(self, &mut out.rows(n));
        self.out = out;
        done.map(|()| &self.out)
    }

    /// [`Session::reset`], writing into the caller's `rows`.
    pub fn reset_into(
        &mut self,
        mask: Option<&[bool]>,
        seeds: Option<&[u32]>,
        rows: &mut ObservationsMut<'_>,
    ) -> Result<()> {
        self.agent_only("reset")?;
        rows.check(self.len())?;
        self.begin_episodes(mask, seeds)?;
        self.actions.fill(NO_ACTION);
        if let Some(commanded) = &mut self.commanded {
            for (i, c) in commanded.iter_mut().enumerate() {
                if mask.is_none_or(|m| m[i]) {
                    *c = [0.0; 2];
                }
            }
        }
        self.call(mask, true, rows)
    }

    /// Applies `actions[i]` (0..4, or [`NO_ACTION`] to leave environment i as it is) to every
    /// environment that is in an episode; an environment whose episode has ended waits for a
    /// reset.
    pub fn step(&mut self, actions: &[u32]) -> Result<&Observations> {
        self.with_own_buffers(|s, rows| s.step_into(actions, None, rows))
    }

    /// [`Session::step`] and [`Session::reset`] in one call, as Gymnasium's next-step autoreset
    /// wants them: the environments `reset` selects begin their next episode (their action is
    /// ignored, their step reports nothing), the others take their action.
    pub fn step_resetting(&mut self, actions: &[u32], reset: &[bool]) -> Result<&Observations> {
        self.with_own_buffers(|s, rows| s.step_into(actions, Some(reset), rows))
    }

    /// [`Session::step`] (or, with `reset`, [`Session::step_resetting`]), writing into the
    /// caller's `rows`: a step allocates nothing.
    pub fn step_into(
        &mut self,
        actions: &[u32],
        reset: Option<&[bool]>,
        rows: &mut ObservationsMut<'_>,
    ) -> Result<()> {
        self.agent_only("step")?;
        self.check_actions(actions)?;
        rows.check(self.len())?;
        match reset {
            Some(reset) => {
                self.begin_episodes(Some(reset), None)?;
                for ((slot, &a), &r) in self.actions.iter_mut().zip(actions).zip(reset) {
                    *slot = if r { NO_ACTION } else { a };
                }
            }
            None => self.actions.copy_from_slice(actions),
        }
        if self.commanded.is_some() {
            let wheels = [0, 1, 2, 3].map(|a| {
                let (l, r) = self.params.wheel_speeds(a);
                [l as f32, r as f32]
            });
            for i in 0..self.len() {
                let a = self.actions[i];
                self.command(i, reset, (a != NO_ACTION).then(|| wheels[a as usize]));
            }
        }
        self.call(reset, reset.is_some(), rows)
    }

    /// Applies to each environment the wheel speeds `grid[i] / denominator` of the range the
    /// parameters give ([`Params::wheel_range`]: 0 the slower end, `denominator` the faster),
    /// left and right, each an integer so that every backend moves by the same fixed-point
    /// move; with `reset`, those it selects begin their next episode instead. The
    /// observation's wheel speeds are then those the agent gave last. The retreat, which
    /// undoes the four actions' logged moves, is not offered with them.
    pub fn step_wheels_into(
        &mut self,
        grid: &[[u32; 2]],
        denominator: u32,
        reset: Option<&[bool]>,
        rows: &mut ObservationsMut<'_>,
    ) -> Result<()> {
        self.agent_only("step")?;
        if self.control != (Control::Agent { retreat: false }) {
            return Err(bad(
                "retreat",
                "the retreat undoes the four actions' moves: an agent's own wheel speeds are not retreated (retreat off)".into(),
            ));
        }
        let n = self.len();
        if grid.len() != n {
            return Err(bad(
                "actions",
                format!("has {} entries for {n} environments", grid.len()),
            ));
        }
        if denominator == 0 {
            return Err(bad("levels", "must be at least 2".into()));
        }
        if let Some((i, g)) = grid
            .iter()
            .enumerate()
            .find(|(_, g)| g[0].max(g[1]) > denominator)
        {
            return Err(bad(
                "actions",
                format!("environment {i}'s wheels {g:?} are past the last level, {denominator}"),
            ));
        }
        rows.check(n)?;
        if let Some(reset) = reset {
            self.begin_episodes(Some(reset), None)?;
        }
        let commanded = self.commanded.get_or_insert_with(|| vec![[0.0; 2]; n]);
        self.moves.resize(n, Move::default());
        if self.grid.speeds.len() != denominator as usize + 1 {
            self.grid = WheelGrid::new(&self.params, denominator);
        }
        // Each environment's move, action and wheels shown, in parallel: a few conversions of
        // f64 an environment, or a small grid's move as made once. The wheels are as `command`
        // has them.
        let (params, last, wheels) = (&self.params, &self.last, &self.grid);
        (
            self.moves.par_iter_mut(),
            self.actions.par_iter_mut(),
            commanded.par_iter_mut(),
            grid.par_iter(),
            last.par_iter(),
        )
            .into_par_iter()
            .enumerate()
            .with_min_len(256)
            .for_each(|(i, (m, action, shown, g, last))| {
                let (left, right);
                (*m, left, right) = wheels.move_of(params, *g);
                let resets = reset.is_some_and(|r| r[i]);
                *action = if resets { NO_ACTION } else { AGENT_MOVE };
                if resets {
                    *shown = [0.0; 2];
                } else if !last.done {
                    *shown = [left as f32, right as f32];
                }
            });
        self.call(reset, reset.is_some(), rows)
    }

    /// Records what environment `i`'s observation shows of the wheels after this call: none
    /// when `reset` begins its episode, `wheels` when it acts in its episode, as it was when it
    /// waits at its end.
    fn command(&mut self, i: usize, reset: Option<&[bool]>, wheels: Option<[f32; 2]>) {
        let Some(commanded) = &mut self.commanded else {
            return;
        };
        if reset.is_some_and(|r| r[i]) {
            commanded[i] = [0.0; 2];
        } else if let (Some(w), false) = (wheels, self.last[i].done) {
            commanded[i] = w;
        }
    }

    /// Refuses `what` on a session of the built-in controller.
    fn agent_only(&self, what: &str) -> Result<()> {
        match self.control {
            Control::Agent { .. } => Ok(()),
            Control::Memory => Err(bad(
                what,
                "the built-in controller picks its own actions and runs its batch: use advance"
                    .into(),
            )),
        }
    }

    /// Refuses actions of the wrong count or out of range.
    fn check_actions(&self, actions: &[u32]) -> Result<()> {
        let n = self.len();
        if actions.len() != n {
            return Err(bad(
                "actions",
                format!("has {} entries for {n} environments", actions.len()),
            ));
        }
        if let Some((i, a)) = actions
            .iter()
            .enumerate()
            .find(|(_, &a)| a >= ACTIONS && a != NO_ACTION)
        {
            return Err(bad(
                "actions",
                format!("action {a} of environment {i} is not one of 0, 1, 2, 3"),
            ));
        }
        Ok(())
    }

    /// Writes a new episode's instance and a zeroed state for each environment `mask` selects.
    fn begin_episodes(&mut self, mask: Option<&[bool]>, seeds: Option<&[u32]>) -> Result<()> {
        let n = self.len();
        if let Some(mask) = mask {
            if mask.len() != n {
                return Err(bad(
                    "reset_mask",
                    format!("has {} entries for {n} environments", mask.len()),
                ));
            }
        }
        if let Some(seeds) = seeds {
            if seeds.len() != n {
                return Err(bad(
                    "seed",
                    format!("has {} seeds for {n} environments", seeds.len()),
                ));
            }
        }
        let robots = self.robots;
        if let Some(mask) = mask {
            whole_worlds(mask, robots)?;
            if !mask.contains(&true) {
                // Nothing to begin: most of an agent's steps.
                return Ok(());
            }
        }
        let worlds = self.worlds.len() as u32;
        for env in 0..n {
            if !mask.is_none_or(|m| m[env]) {
                continue;
            }
            // A world's robots begin their episode together, keyed by its robot 0's seed.
            let (robot, first) = (env % robots, env - env % robots);
            match seeds {
                Some(seeds) => {
                    self.seeds[env] = seeds[first];
                    self.episodes[env] = 0;
                }
                None => self.episodes[env] += 1,
            }
            let key = draw(self.seeds[env], EPISODE_STREAM, self.episodes[env]);
            self.keys[env] = key;
            self.reached[env] = false;
            let instance = Instance {
                seed: Batch::robot_seed(key, robot as u32),
                // Every world holds `robots` headers, robot 0's first (`Batch::compile`).
                world: (key % worlds) * robots as u32 + robot as u32,
                params: 0,
                trace_slot: NO_TRACE,
                robot: robot as u32,
                robots: robots as u32,
                _pad0: 0,
                _pad1: 0,
            };
            self.stepper.write(env, instance, State::zeroed())?;
        }
        Ok(())
    }

    /// Runs the built-in controller for at most `steps` steps (a step is a decision, the look
    /// after a retreat, or a trial's end); whether every instance has finished.
    pub fn advance(&mut self, steps: u32) -> Result<bool> {
        if self.control != Control::Memory {
            return Err(bad(
                "advance",
                "an agent's session is stepped with step(actions)".into(),
            ));
        }
        // Nothing to observe: the built-in controller's records are what it gives.
        self.stepper
            .advance(Control::Memory, &self.actions, None, steps, None)?;
        Ok(self
            .stepper
            .states()?
            .iter()
            .all(|s| s.flags & STATE_DONE != 0))
    }

    /// The records so far, `stride` per environment, as a run's [`Outcome`] holds them.
    pub fn outcome(&mut self) -> Result<Outcome> {
        let records = self.stepper.records()?;
        let stride = records.len() / self.len().max(1);
        let decisions = records.iter().map(|r| r.decisions as u64).sum();
        Ok(Outcome {
            records,
            stride,
            traces: Default::default(),
            states: Vec::new(),
            decisions,
            seconds: 0.0,
            heat: Vec::new(),
            gpu: None,
        })
    }

    /// Environment `env`'s episode as the last call saw it: its decisions and counts
    /// (`first_punishment`, which a step does not read back, 0). Nothing is read from the
    /// backend: the ended episodes' statistics of a step cost nothing.
    pub fn counts_seen(&self, env: usize) -> (u32, Counts) {
        let last = &self.last[env];
        (last.decision, last.counts)
    }

    /// The bytes read back from the device so far (0 on the CPU): an agent's step reads 64 an
    /// environment.
    pub fn bytes_read(&self) -> u64 {
        self.stepper.bytes_read()
    }

    /// Every environment's state as it stands, read back from the backend.
    pub fn states(&mut self) -> Result<Vec<State>> {
        Ok(self.stepper.states()?.to_vec())
    }

    /// The world environment `env`'s episode runs in, an index into the session's worlds: its
    /// key mod the worlds.
    pub fn episode_world(&self, env: usize) -> u32 {
        self.keys[env] % self.worlds.len() as u32
    }

    /// Environment `env`'s current episode.
    pub fn episode(&mut self, env: usize) -> Result<Episode> {
        let (key, index, world) = (self.keys[env], self.episodes[env], self.episode_world(env));
        let s = self.stepper.states()?[env];
        Ok(Episode {
            index,
            key,
            world,
            decisions: s.decision,
            counts: s.counts,
        })
    }

    /// Whether environment `env`'s robot has left its world (it arrived, under
    /// `arrived = "leave"`): the others no longer meet it.
    pub fn has_left(&mut self, env: usize) -> Result<bool> {
        Ok(self.stepper.states()?[env].flags & amnav_kernel::layout::STATE_GONE != 0)
    }

    /// Environment `env`'s pose: x and y (m) and heading (degrees in (-180, 180],
    /// counter-clockwise from +x).
    pub fn pose(&mut self, env: usize) -> Result<(f64, f64, f64)> {
        let s = self.stepper.states()?[env];
        let metres = |l: i32| len_to_metres(l as i64);
        Ok((metres(s.x), metres(s.y), turn_to_degrees_signed(s.heading)))
    }

    /// Every environment's current episode, as [`Session::episode`] gives one, into `out`
    /// (cleared first; a buffer kept between calls allocates nothing).
    pub fn episodes(&mut self, out: &mut Vec<Episode>) -> Result<()> {
        let worlds = self.worlds.len() as u32;
        let (keys, index) = (&self.keys, &self.episodes);
        let states = self.stepper.states()?;
        out.clear();
        out.extend(states.iter().enumerate().map(|(i, s)| Episode {
            index: index[i],
            key: keys[i],
            world: keys[i] % worlds,
            decisions: s.decision,
            counts: s.counts,
        }));
        Ok(())
    }

    /// Advances every environment under the agent's actions, then sees each world's robots
    /// into `rows` (on the CPU in the parallel task that stepped them). A `reset` call's
    /// environments that `mask` selects begin an episode: nothing happened in them yet.
    fn call(
        &mut self,
        mask: Option<&[bool]>,
        reset: bool,
        rows: &mut ObservationsMut<'_>,
    ) -> Result<()> {
        let seeing = Seeing {
            mask,
            reset,
            p: &self.fixed,
            wheels: [0, 1, 2, 3].map(|a| {
                let (l, r) = self.params.wheel_speeds(a);
                (l as f32, r as f32)
            }),
            weights: self.weights,
            commanded: self.commanded.as_deref(),
        };
        let see =
            |first: usize, sights: &[Sight], frame: Frame<'_>| seeing.run(first, sights, frame);
        let frame = Frame {
            robots: self.robots,
            rows: rows.reborrow(),
            last: &mut self.last,
            reached: &mut self.reached,
        };
        let moves = (!self.moves.is_empty()).then_some(&self.moves[..]);
        self.decisions += self.stepper.advance(
            self.control,
            &self.actions,
            moves,
            AGENT_BUDGET,
            Some((&see, frame)),
        )?;
        Ok(())
    }
}

/// What a call's seeing reads beside the frame: which environments begin an episode, the
/// parameters, the four actions' wheel speeds, the reward's weights and the wheel speeds the
/// agent gave last, when it gave its own.
struct Seeing<'a> {
    mask: Option<&'a [bool]>,
    reset: bool,
    p: &'a amnav_kernel::layout::FixedParams,
    wheels: [(f32, f32); 4],
    weights: RewardWeights,
    commanded: Option<&'a [[f32; 2]]>,
}

/// What one environment's step was, seen against what it was before.
struct Step {
    signals: Signals,
    reward: f32,
    /// Its robot ended its episode at the target in the step.
    reached: bool,
    decisions: u32,
    /// What it now is.
    last: Last,
}

impl Seeing<'_> {
    /// Sees a run of whole worlds' robots, environments `first ..`, from their sights at the
    /// end of a call: writes their rows, and updates what each was (`frame.last`) and whether
    /// each has reached its target in the episode; the decisions they made. An episode ends
    /// for a world when the last of its robots is done: then each of its robots terminates (it
    /// reached its target) or is truncated (it did not).
    fn run(&self, first: usize, sights: &[Sight], frame: Frame<'_>) -> u64 {
        let Frame {
            robots: r,
            mut rows,
            last,
            reached,
        } = frame;
        let mut decisions = 0u64;
        if r == 1 {
            // A robot alone: its world's episode is its own.
            for (i, s) in sights.iter().enumerate() {
                let was = last[i].done;
                decisions += self.see(first, i, s, &mut rows, last, reached);
                let ended = rows.done[i] && !was;
                rows.terminated[i] = ended && reached[i];
                rows.truncated[i] = ended && !reached[i];
            }
            return decisions;
        }
        for (w, world) in sights.chunks(r).enumerate() {
            let robots = w * r..(w + 1) * r;
            let was = last[robots.clone()].iter().all(|l| l.done);
            for (i, s) in robots.clone().zip(world) {
                decisions += self.see(first, i, s, &mut rows, last, reached);
            }
            let ended = rows.done[robots.clone()].iter().all(|&d| d) && !was;
            for i in robots {
                rows.terminated[i] = ended && reached[i];
                rows.truncated[i] = ended && !reached[i];
            }
        }
        decisions
    }

    /// Sees the run's environment `i` (environment `first + i`) from its sight `s`: writes its
    /// row but for its episode's end, which is its world's, and updates what it was and
    /// whether it has reached its target; the decisions it made.
    #[inline(always)]
    fn see(
        &self,
        first: usize,
        i: usize,
        s: &Sight,
        rows: &mut ObservationsMut<'_>,
        last: &mut [Last],
        reached: &mut [bool],
    ) -> u64 {
        let env = first + i;
        let fresh = self.reset && self.mask.is_none_or(|m| m[env]);
        let values = &mut rows.values[i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE];
        observe_one(s, self.p, &self.wheels, values);
        if let Some(commanded) = self.commanded {
            // The wheel speeds the agent gave last, in place of the logged move's.
            values[5..7].copy_from_slice(&commanded[env]);
        }
        let step = step_one(s, &last[i], fresh, self.p, &self.weights);
        rows.signals[i] = step.signals;
        rows.rewards[i] = step.reward;
        reached[i] = (reached[i] || step.reached) && !fresh;
        rows.reached[i] = reached[i];
        rows.done[i] = step.last.done;
        last[i] = step.last;
        step.decisions as u64
    }
}

/// Environment sight `s`'s step, against `last` (what it was after the call before): its
/// signals, reward and ends, and the decisions it made. A `fresh` episode (just reset) made
/// none.
fn step_one(
    s: &Sight,
    last: &Last,
    fresh: bool,
    p: &amnav_kernel::layout::FixedParams,
    weights: &RewardWeights,
) -> Step {
    let done = s.flags & STATE_DONE != 0;
    let counts = s.counts();
    let now = Last {
        counts,
        decision: s.decision,
        contacts: s.contacts,
        done: done && !fresh,
    };
    if fresh {
        return Step {
            signals: Signals::default(),
            reward: 0.0,
            reached: false,
            decisions: 0,
            last: now,
        };
    }
    let ended = done && !last.done;
    let reached = ended && s.distance < p.target_radius;
    let mut signals = signals(&last.counts, &counts);
    signals.contact = (s.contacts != last.contacts) as u8;
    let reward = weights.reward * signals.reward as f32
        + weights.obstacle * signals.obstacle as f32
        + weights.target * signals.target as f32
        + weights.stall * signals.stall as f32
        + if reached { weights.reached } else { 0.0 };
    Step {
        signals,
        reward,
        reached,
        decisions: s.decision.wrapping_sub(last.decision),
        last: now,
    }
}

/// The step's signals: what each count gained.
fn signals(before: &Counts, after: &Counts) -> Signals {
    // A count only grows: it gained when it differs.
    let d = |a: u32, b: u32| (a != b) as u8;
    Signals {
        reward: d(after.rewards, before.rewards),
        obstacle: d(after.obstacle_punishments, before.obstacle_punishments),
        target: d(after.target_punishments, before.target_punishments),
        stall: d(after.stall_punishments, before.stall_punishments),
        collision: d(after.collisions, before.collisions),
        retreat: d(after.retreats, before.retreats),
        contact: 0,
    }
}

/// One environment's observation, from its fixed-point sight alone (so the same on every
/// backend): the readings, the distance and rotational difference to the target, the wheel
/// speeds (`wheels`, by action) of the newest move in the log, and the situation's bits as +1
/// or -1.
fn observe_one(
    s: &Sight,
    p: &amnav_kernel::layout::FixedParams,
    wheels: &[(f32, f32); 4],
    out: &mut [f32],
) {
    let metres = |l: i32| len_to_metres(l as i64) as f32;
    for (o, &r) in out.iter_mut().zip(&s.readings) {
        *o = metres(r);
    }
    out[3] = metres(s.distance);
    out[4] = turn_to_radians_signed(s.rd) as f32;
    let (vl, vr) = s.newest_move().map_or((0.0, 0.0), |a| wheels[a as usize]);
    out[5] = vl;
    out[6] = vr;
    let known = s.flags & amnav_kernel::layout::STATE_TARGET_KNOWN != 0;
    let x = encode(&s.readings, p.sensor_range, s.rd, known);
    for (k, bit) in [X_OL, X_OF, X_OR, X_NO, X_TL, X_TR].into_iter().enumerate() {
        out[7 + k] = if x & bit != 0 { 1.0 } else { -1.0 };
    }
}

/// The robots of each world of a session's `worlds`, refused unless every world holds the
/// same number and `envs` environments are whole worlds of them.
fn session_robots(worlds: &[World], envs: usize) -> Result<usize> {
    let robots = worlds[0].robot_count();
    if let Some((i, w)) = worlds
        .iter()
        .enumerate()
        .find(|(_, w)| w.robot_count() != robots)
    {
        return Err(bad(
            "world",
            format!(
                "world {i} (`{}`) holds {} robots and world 0 {robots}: a session's worlds hold the same number",
                w.name,
                w.robot_count()
            ),
        ));
    }
    if !envs.is_multiple_of(robots) {
        return Err(bad(
            "num_envs",
            format!("{envs} environments are not whole worlds of {robots} robots each (one environment a robot)"),
        ));
    }
    Ok(robots)
}

/// The robots of each world of a session's batch (1 when it holds no world of several),
/// refused unless every job's world holds the same number: the CPU steps its environments in
/// runs of that many.
fn uniform_robots(batch: &Batch) -> Result<usize> {
    let count = |j: &crate::batch::Job| batch.worlds[j.world].robot_count();
    let robots = batch.jobs.first().map_or(1, count);
    match batch.jobs.iter().find(|j| count(j) != robots) {
        Some(j) => Err(bad(
            "world",
            format!(
                "`{}` holds {} robots and the batch's first world {robots}: a session's worlds hold the same number",
                batch.worlds[j.world].name,
                count(j)
            ),
        )),
        None => Ok(robots),
    }
}

/// Refuses a reset mask that parts a world's robots: they begin their episodes together.
fn whole_worlds(mask: &[bool], robots: usize) -> Result<()> {
    if robots == 1 {
        return Ok(());
    }
    for (g, rows) in mask.chunks(robots).enumerate() {
        if rows.iter().any(|&m| m != rows[0]) {
            return Err(bad(
                "reset_mask",
                format!(
                    "environments {} to {} are the robots of one world: reset all of them or none",
                    g * robots,
                    (g + 1) * robots - 1
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{WheelGrid, TABLED_LEVELS};
    use crate::model::params::Params;

    #[test]
    fn a_small_grid_looks_up_the_moves_a_large_one_makes() {
        let params = Params {
            v_low: -0.2,
            v_high: 0.3,
            ..Params::default()
        };
        for denominator in [1, 4, TABLED_LEVELS as u32 - 1] {
            let grid = WheelGrid::new(&params, denominator);
            assert_eq!(grid.moves.len(), (denominator as usize + 1).pow(2));
            for l in 0..=denominator {
                for r in 0..=denominator {
                    let (m, left, right) = grid.move_of(&params, [l, r]);
                    let (lo, hi) = params.wheel_range();
                    let speed = |k: u32| lo + (hi - lo) * k as f64 / denominator as f64;
                    assert_eq!((left, right), (speed(l), speed(r)));
                    assert_eq!(
                        m,
                        params.move_of(left, right),
                        "levels {l}, {r} of {denominator}"
                    );
                }
            }
        }
        assert!(WheelGrid::new(&params, TABLED_LEVELS as u32)
            .moves
            .is_empty());
    }
}
