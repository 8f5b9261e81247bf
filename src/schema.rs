//! The outputs' schema, declared once: the files an output folder holds, and the columns of
//! its CSV files with their types. The writers take their headers from here, the readers
//! deserialise the rows they need as the row types below ([`read_csv`]: a `trials.csv` row,
//! a trace's decision), and the Python package makes its NumPy dtypes from the types.

use amnav_engine::error::{Error, Result};
use std::path::Path;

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

/// One row of a sweep's `cells.csv` as a reader takes it: the cell and the figures of
/// [`CELL_SUMMARY`] that the sweep's table and pictures show (the cell's own columns, the
/// axes' values, vary with the sweep: a reader takes them by position from the row's record).
/// A figure is `None` where its field is empty (a cell no instance of which reached it).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct CellsRow {
    /// The cell, from 0.
    pub cell: usize,
    /// The trial, from 1.
    pub trial: u32,
    /// The share of its instances that reached the target.
    pub success_rate: Option<f64>,
    /// The success rate's 95% interval (Wilson).
    pub success_lo95: Option<f64>,
    /// Its upper end.
    pub success_hi95: Option<f64>,
    /// Success weighted by path length.
    pub spl: Option<f64>,
    /// The decisions of the trials that reached the target: median and quartiles.
    pub decisions_median: Option<f64>,
    /// The lower quartile.
    pub decisions_p25: Option<f64>,
    /// The upper quartile.
    pub decisions_p75: Option<f64>,
    /// The median improvement over the first trial.
    pub improvement_median: Option<f64>,
    /// The instances the improvement is over.
    pub improvement_n: u64,
}

/// One row of a run's `trials.csv` as a reader takes it: the columns of [`TRIALS`] (a
/// sweep's lead columns, and a robots run's [`TRIALS_ROBOTS`], are not read).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct TrialsRow {
    /// The world's index in its family (0 for a world file).
    pub world: u32,
    /// The instance, from 0.
    pub instance: usize,
    /// Its seed.
    pub seed: u32,
    /// The trial, from 1.
    pub trial: u32,
    /// `reached` or `timeout`.
    pub outcome: String,
    /// Decisions made.
    pub decisions: u32,
    /// Punishments for coming too close to an obstacle.
    pub obstacle_punishments: u32,
    /// Punishments for too little progress towards the target.
    pub target_punishments: u32,
    /// Punishments of the stall rule.
    pub stall_punishments: u32,
    /// Rewarded decisions.
    pub rewards: u32,
    /// Moves refused for overlapping an obstacle or a wall.
    pub collisions: u32,
    /// Retreats after a punishment.
    pub retreats: u32,
    /// The path's length (m).
    pub path_length_m: f64,
    /// The distance to the target at the trial's end (m).
    pub final_distance_m: f64,
    /// Empty when the trial was never punished.
    pub first_punishment_decision: Option<u32>,
    /// The memory's slot table after the trial.
    pub memory_code: u32,
}

impl TrialsRow {
    /// Whether the trial reached the target.
    pub fn reached(&self) -> bool {
        self.outcome == "reached"
    }
}

/// One decision of a trace, as a reader takes it from [`TRACE`]'s columns (the wheels'
/// actions, `target_known` and `collided` are not read).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct TraceRow {
    /// The trial, from 1.
    pub trial: usize,
    /// The decision, from 1.
    pub decision: u32,
    #[serde(rename = "x_m")]
    /// Where the robot was (m).
    pub x: f64,
    #[serde(rename = "y_m")]
    /// Where the robot was (m).
    pub y: f64,
    /// Its heading (degrees).
    pub heading_deg: f64,
    /// The left wheel's speed of the decision's move (m/s).
    pub v_left: f64,
    /// The right wheel's speed (m/s).
    pub v_right: f64,
    #[serde(rename = "distance_m")]
    /// Its distance to the target (m).
    pub distance: f64,
    /// Its rotational difference to the target (degrees).
    pub rd_deg: f64,
    /// How the move was judged: `none`, `reward`, `obstacle`, `target` or `stall`.
    pub judged: String,
    /// The situation's 7-bit mask; `None` in a trace written before traces kept it.
    #[serde(default)]
    pub situation: Option<u32>,
}

impl TraceRow {
    /// Whether the decision was punished (and its move undone by a retreat).
    pub fn punished(&self) -> bool {
        matches!(self.judged.as_str(), "obstacle" | "target" | "stall")
    }
}

/// The rows of a CSV file's `text` (read from `path`), each deserialised by its header's
/// names; a row that does not fit is refused with the file, its line and its column.
pub fn read_csv<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<Vec<T>> {
    Ok(read_csv_records(path, text.as_bytes())?
        .into_iter()
        .map(|(_, row)| row)
        .collect())
}

/// [`read_csv`]'s rows, each beside its record (its fields as text, for the columns that vary
/// from file to file: a sweep's axes).
pub fn read_csv_records<T: serde::de::DeserializeOwned>(
    path: &Path,
    bytes: &[u8],
) -> Result<Vec<(csv::StringRecord, T)>> {
    let refused = |reason: String| Error::Input {
        path: path.display().to_string(),
        reason,
    };
    let mut reader = csv::Reader::from_reader(bytes);
    let header = reader
        .headers()
        .map_err(|e| refused(e.to_string()))?
        .clone();
    let fails = |e: csv::Error| {
        let line = e.position().map_or(0, csv::Position::line);
        let reason = match e.kind() {
            csv::ErrorKind::Deserialize { err, .. } => match err.field() {
                Some(i) => format!(
                    "column {}: {}",
                    header.get(i as usize).unwrap_or("?"),
                    err.kind()
                ),
                None => err.kind().to_string(),
            },
            _ => e.to_string(),
        };
        refused(format!("line {line}: {reason}"))
    };
    reader
        .records()
        .map(|record| {
            let record = record.map_err(fails)?;
            let row = record.deserialize(Some(&header)).map_err(fails)?;
            Ok((record, row))
        })
        .collect()
}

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
