//! The outputs' schema, declared once: the files an output folder holds, and the columns of
//! its CSV files with their types. The writers take their headers from here, `amnav render`
//! reads the same names, and the Python package makes its NumPy dtypes from the types.

/// How a column's values read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// A signed integer.
    Int,
    /// An unsigned 32-bit code (a memory's slot table).
    UInt,
    /// A number; an empty field has none (NaN for NumPy).
    Float,
    /// A word.
    Text,
}

/// A column of a CSV file: its name in the header, and its type.
pub type Column = (&'static str, ColumnType);

use ColumnType::{Float, Int, Text, UInt};

/// A run's `trials.csv`: the world's index in its family (0 for a world file), then one
/// trial's record, a row per instance and trial.
pub const TRIALS: [Column; 16] = [
    ("world", Int),
    ("instance", Int),
    ("seed", Int),
    ("trial", Int),
    ("outcome", Text),
    ("decisions", Int),
    ("obstacle_punishments", Int),
    ("target_punishments", Int),
    ("stall_punishments", Int),
    ("rewards", Int),
    ("collisions", Int),
    ("retreats", Int),
    ("path_length_m", Float),
    ("final_distance_m", Float),
    ("first_punishment_decision", Float),
    ("memory_code", UInt),
];

/// The columns a run's `trials.csv` ends its rows with when a world of the run holds several
/// robots: the row's robot in its world (from 0), and its moves refused for another robot.
pub const TRIALS_ROBOTS: [Column; 2] = [("robot", Int), ("contacts", Int)];

/// A trial's record, as every `trials.csv` ends its rows (a sweep's and a curriculum's lead with
/// columns of their own).
pub fn record() -> &'static [Column] {
    &TRIALS[1..]
}

/// A trace, `traces/instance_NNNNNN.csv`: a row per decision of the traced instance.
pub const TRACE: [Column; 15] = [
    ("trial", Int),
    ("decision", Int),
    ("x_m", Float),
    ("y_m", Float),
    ("heading_deg", Float),
    ("lwv", Int),
    ("rwv", Int),
    ("v_left", Float),
    ("v_right", Float),
    ("distance_m", Float),
    ("rd_deg", Float),
    ("target_known", Int),
    ("collided", Int),
    ("judged", Text),
    ("situation", Int),
];

/// A sweep's `cells.csv`: after the cell's own columns (cell, world, preset, the axes' values),
/// one trial's summary over the cell's instances, a row per cell and trial.
pub const CELL_SUMMARY: [Column; 20] = [
    ("trial", Int),
    ("instances", Int),
    ("reached", Int),
    ("success_rate", Float),
    ("success_lo95", Float),
    ("success_hi95", Float),
    ("spl", Float),
    ("decisions_median", Float),
    ("decisions_p25", Float),
    ("decisions_p75", Float),
    ("improvement_trial", Int),
    ("improvement_median", Float),
    ("improvement_p25", Float),
    ("improvement_p75", Float),
    ("improvement_n", Int),
    ("mean_obstacle_punishments", Float),
    ("mean_target_punishments", Float),
    ("mean_stall_punishments", Float),
    ("mean_collisions", Float),
    ("mean_retreats", Float),
];

/// The names of some columns, in order.
pub fn names(columns: &[Column]) -> Vec<&'static str> {
    columns.iter().map(|(name, _)| *name).collect()
}

/// Every trial's record: a run's, a sweep's (after the cell's own columns) and a curriculum's.
pub const TRIALS_CSV: &str = "trials.csv";
/// A sweep's cells, a row each, with their summaries.
pub const CELLS_CSV: &str = "cells.csv";
/// A run's summary: its definition, its per-trial figures and its grids' specs.
pub const SUMMARY_JSON: &str = "summary.json";
/// A run's (first) world, as the pictures draw it.
pub const WORLD_TOML: &str = "world.toml";
/// What an output folder holds and which command made it: see `folder.rs`.
pub const MANIFEST_JSON: &str = "manifest.json";
/// The heat map's counts, then the contact sheet's: little-endian `u32`s, as
/// `summary.json`'s grids lay them out.
pub const COUNTS_BIN: &str = "heatmap_counts.bin";
/// The swarm's samples, as `summary.json`'s swarm spec lays them out.
pub const SWARM_BIN: &str = "swarm.bin";
/// The folder of the traces.
pub const TRACES_DIR: &str = "traces";

/// The trace of instance `instance`, within its folder.
pub fn trace_file(instance: usize) -> String {
    format!("{TRACES_DIR}/instance_{instance:06}.csv")
}
