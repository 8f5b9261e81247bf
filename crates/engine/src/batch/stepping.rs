//! The contract of a backend's one driver, its [`Stepper`]: it holds every environment's
//! instance and state between calls and advances them all at once, under the memory's recall or
//! an agent's actions. A stepping session (`amnav::Session`) drives it a call at a time; a batch
//! is the same stepper under the memory, run to the end of every instance's last trial.

use crate::error::Result;
use amnav_kernel::layout::{Counts, Instance, Move, Sight, State, TrialRecord};
use bytemuck::Zeroable;
use rayon::prelude::*;

/// Floats per environment in an observation (`amnav::Observations::values`).
pub const OBSERVATION_SIZE: usize = 13;

/// The model's signals of one step, per environment: each a count of 0 or 1 this step. Seven
/// bytes in [`Signals::NAMES`]' order, so that a caller's array of rows of seven `u8` is a
/// slice of them (`bytemuck::cast_slice_mut`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Signals {
    /// The decision was rewarded.
    pub reward: u8,
    /// Obstacle punishment.
    pub obstacle: u8,
    /// Target punishment.
    pub target: u8,
    /// Stall punishment.
    pub stall: u8,
    /// The move collided and was not applied.
    pub collision: u8,
    /// The punishment undid at least one move.
    pub retreat: u8,
    /// The move met another robot of the world and was not applied (punished as a collision,
    /// counted apart from `collision`).
    pub contact: u8,
}

impl Signals {
    /// The names of the signals, in the order of [`Signals::as_array`].
    pub const NAMES: [&'static str; 7] = [
        "reward",
        "obstacle",
        "target",
        "stall",
        "collision",
        "retreat",
        "contact",
    ];

    /// The signals in the order of [`Signals::NAMES`].
    pub fn as_array(&self) -> [u8; 7] {
        [
            self.reward,
            self.obstacle,
            self.target,
            self.stall,
            self.collision,
            self.retreat,
            self.contact,
        ]
    }
}

/// What an environment was after a call: its counts, decisions and whether its episode had
/// ended.
#[derive(Clone, Copy, Debug)]
pub struct Last {
    /// Its counts of rewards, punishments and the rest.
    pub counts: Counts,
    /// The decisions its episode had made.
    pub decision: u32,
    /// Its robot's contacts with the world's other robots.
    pub contacts: u32,
    /// Its episode had ended.
    pub done: bool,
}

impl Default for Last {
    fn default() -> Self {
        Last {
            counts: Counts::zeroed(),
            decision: 0,
            contacts: 0,
            done: false,
        }
    }
}

/// Arrays of the caller's that a call writes what it gives back into, a row per environment
/// (`amnav::Observations` holds them): the parallel pass that steps each world writes its rows
/// in place, and nothing is copied or allocated on the way.
pub struct ObservationsMut<'a> {
    /// `OBSERVATION_SIZE` floats per environment (`amnav::OBSERVATION_FIELDS`).
    pub values: &'a mut [f32],
    /// The scalar reward.
    pub rewards: &'a mut [f32],
    /// The episode reached the target.
    pub terminated: &'a mut [bool],
    /// The episode ended without reaching it.
    pub truncated: &'a mut [bool],
    /// The model's signals.
    pub signals: &'a mut [Signals],
    /// The environment's robot has ended its episode.
    pub done: &'a mut [bool],
    /// The environment's robot has reached its target in this episode.
    pub reached: &'a mut [bool],
}

impl<'a> ObservationsMut<'a> {
    /// The same rows, borrowed for a shorter while.
    pub fn reborrow(&mut self) -> ObservationsMut<'_> {
        ObservationsMut {
            values: self.values,
            rewards: self.rewards,
            terminated: self.terminated,
            truncated: self.truncated,
            signals: self.signals,
            done: self.done,
            reached: self.reached,
        }
    }

    /// The rows of each run of `size` environments, in parallel.
    fn split(self, size: usize) -> impl IndexedParallelIterator<Item = ObservationsMut<'a>> {
        (
            self.values.par_chunks_mut(size * OBSERVATION_SIZE),
            self.rewards.par_chunks_mut(size),
            self.terminated.par_chunks_mut(size),
            self.truncated.par_chunks_mut(size),
            self.signals.par_chunks_mut(size),
            self.done.par_chunks_mut(size),
            self.reached.par_chunks_mut(size),
        )
            .into_par_iter()
            .map(
                |(values, rewards, terminated, truncated, signals, done, reached)| {
                    ObservationsMut {
                        values,
                        rewards,
                        terminated,
                        truncated,
                        signals,
                        done,
                        reached,
                    }
                },
            )
    }
}

/// What a call sees its environments into: the caller's rows, and what the session keeps of
/// each environment between calls. A stepper splits it into runs of whole worlds
/// ([`Frame::split`]) and hands each run's share to the session's [`See`], on the CPU in the
/// task that stepped those worlds.
pub struct Frame<'a> {
    /// The robots of a world: its environments are consecutive, robot 0 first.
    pub robots: usize,
    /// The caller's rows.
    pub rows: ObservationsMut<'a>,
    /// What each environment was after the call before, for its step's signals and flags.
    pub last: &'a mut [Last],
    /// Whether each environment's robot has reached its target in its episode.
    pub reached: &'a mut [bool],
}

impl<'a> Frame<'a> {
    /// Its runs of `size` environments (whole worlds), in parallel: a frame of each.
    pub fn split(self, size: usize) -> impl IndexedParallelIterator<Item = Frame<'a>> {
        debug_assert_eq!(size % self.robots, 0, "a frame splits into whole worlds");
        let r = self.robots;
        (
            self.rows.split(size),
            self.last.par_chunks_mut(size),
            self.reached.par_chunks_mut(size),
        )
            .into_par_iter()
            .map(move |(rows, last, reached)| Frame {
                robots: r,
                rows,
                last,
                reached,
            })
    }
}

/// The most environments a stepper hands the session's [`See`] at once (whole worlds: a world
/// of the most robots fits): a run's sights fit on the stack.
pub const SEEN_RUN: usize = 64;
const _: () = assert!(SEEN_RUN >= amnav_kernel::layout::MAX_ROBOTS);

/// The environments of a run of at most `most` (up to [`SEEN_RUN`]) in worlds of `robots`:
/// whole worlds, at least one.
pub fn whole_worlds_run(most: usize, robots: usize) -> usize {
    (most.min(SEEN_RUN) / robots).max(1) * robots
}

/// How a session sees a run of whole worlds' robots at the end of a call: environments
/// `first ..`, one for each of `sights`, into the run's share of the call's [`Frame`]; the
/// decisions they made in the call.
pub type See<'a> = dyn Fn(usize, &[Sight], Frame<'_>) -> u64 + Sync + 'a;

/// Who picks the actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// The memory's recall: the model itself (`amnav::Session::advance`).
    Memory,
    /// The caller's agent (`amnav::Session::step`); a punishment retreats only when `retreat` is set.
    Agent {
        /// Apply the model's retreat after a punishment, as the built-in controller does.
        retreat: bool,
    },
}

/// Where a batch's stepping reports the instances done, and what stops it: a batch is its
/// backend's stepper run under the memory to the end (`backend/cpu.rs`, `gpu/stepper.rs`).
#[derive(Clone, Copy)]
pub struct Watch<'a> {
    /// Hears of the instances done.
    pub progress: &'a crate::progress::Progress,
    /// Its `stop` ends the run.
    pub options: &'a super::RunOptions,
}

/// The state a backend's driver keeps: the CPU's arrays, or the GPU's buffers.
pub trait Stepper: Send + Sync {
    /// Overwrites environment `env`'s instance and state.
    fn write(&mut self, env: usize, instance: Instance, state: State) -> Result<()>;
    /// Builds the memory of every environment that has none, then runs each for at most
    /// `budget` steps under `control`, with `actions` (one per environment) for an agent.
    /// `moves`, when given, are the moves of the environments whose action is
    /// [`amnav_kernel::layout::AGENT_MOVE`]. With `seen`, each world's robots are then seen
    /// into the frame, by its `See` (on the CPU in the task that stepped them); the decisions
    /// they made, as it counts them (0 without).
    fn advance(
        &mut self,
        control: Control,
        actions: &[u32],
        moves: Option<&[Move]>,
        budget: u32,
        seen: Option<(&See<'_>, Frame<'_>)>,
    ) -> Result<u64>;
    /// Every environment's state as of the last call.
    fn states(&mut self) -> Result<&[State]>;
    /// Every environment's records.
    fn records(&mut self) -> Result<Vec<TrialRecord>>;
    /// The bytes read back from the device so far (0 on the CPU).
    fn bytes_read(&self) -> u64 {
        0
    }
    /// `cpu` or `gpu`.
    fn name(&self) -> &'static str;
}
