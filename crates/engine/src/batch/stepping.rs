//! The contract of a backend's one driver, its [`Stepper`]: it holds every environment's
//! instance and state between calls and advances them all at once, under the memory's recall or
//! an agent's actions. A stepping session (`amnav::Session`) drives it a call at a time; a batch
//! is the same stepper under the memory, run to the end of every instance's last trial.

use crate::error::Result;
use amnav_kernel::layout::{Counts, Instance, Move, Sight, State, TrialRecord};
use bytemuck::Zeroable;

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

/// What a session makes of one environment at the end of a call: its observation, its step
/// and what it now is.
#[derive(Clone, Copy, Debug, Default)]
pub struct Seen {
    /// The observation, [`OBSERVATION_SIZE`] floats.
    pub values: [f32; OBSERVATION_SIZE],
    /// What happened in the step.
    pub signals: Signals,
    /// The step's reward.
    pub reward: f32,
    /// The episode ended at the target.
    pub terminated: bool,
    /// The episode ended without reaching the target.
    pub truncated: bool,
    /// Decisions made in the call.
    pub decisions: u32,
    /// The episode began in the call: nothing happened in it yet.
    pub fresh: bool,
    /// What the environment now is.
    pub last: Last,
}

/// How a session sees environment i at the end of a call, from its [`Sight`].
pub type See<'a> = dyn Fn(usize, &Sight) -> Seen + Sync + 'a;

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
    /// `budget` steps under `control`, with `actions` (one per environment) for an agent;
    /// under an agent, `seen[i]` is what `see` makes of environment i's sight at the end.
    /// `moves`, when given, are the moves of the environments whose action is
    /// [`amnav_kernel::layout::AGENT_MOVE`].
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &mut self,
        control: Control,
        actions: &[u32],
        moves: Option<&[Move]>,
        budget: u32,
        see: &See<'_>,
        seen: &mut [Seen],
    ) -> Result<()>;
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
