//! The contract a backend keeps for a stepping session ([`crate::Session`]): it holds every
//! environment's instance and state between calls and advances them all at once, under the
//! memory's recall or an agent's actions.

use crate::error::Result;
use crate::layout::{Instance, State, TrialRecord};

/// Who picks the actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// The memory's recall: the model itself ([`Session::advance`]).
    Memory,
    /// The caller's agent ([`Session::step`]); a punishment retreats only when `retreat` is set.
    Agent {
        /// Apply the model's retreat after a punishment, as the built-in controller does.
        retreat: bool,
    },
}

/// The state a session's backend keeps: the CPU's arrays, or the GPU's buffers.
pub(crate) trait Stepper: Send + Sync {
    /// Overwrites environment `env`'s instance and state.
    fn write(&mut self, env: usize, instance: Instance, state: State) -> Result<()>;
    /// Builds the memory of every environment that has none, then runs each for at most
    /// `budget` steps under `control`, with `actions` (one per environment) for an agent.
    fn advance(&mut self, control: Control, actions: &[u32], budget: u32) -> Result<()>;
    /// Every environment's state as of the last call.
    fn states(&mut self) -> Result<&[State]>;
    /// Every environment's records.
    fn records(&mut self) -> Result<Vec<TrialRecord>>;
    /// `cpu` or `gpu`.
    fn name(&self) -> &'static str;
}
