//! Sweeps: a grid of parameter values times a number of seeds, run as one large batch split
//! into parts by the memory budget, with a summary per cell.
//!
//! A sweep is a [`Definition`] (from a TOML file, flags, or both). Its cells are the Cartesian
//! product of its axes, the first axis outermost; every cell runs the same seeds, so cells
//! compare pair by pair. [`run`] writes each finished cell into `DIR/cells/` as it completes,
//! then assembles `cells.csv` and `trials.csv` from those files in cell order, so a resumed,
//! a sharded-and-merged and an uninterrupted sweep write the same bytes.

pub mod grid;
pub mod store;

use crate::options::Given;
use crate::pictures::check_image_size;
use crate::report::summarise;
use crate::run::engine_spec;
use amnav_engine::backend::EngineSpec;
use amnav_engine::batch::{Batch, Job, Outcome, RunOptions};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::{embedded, World};
use amnav_engine::progress::Progress;
use grid::{parse_axis, Axis};
use serde::Deserialize;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use store::{CellResult, Store};

/// Instances per part on the CPU path, when `--chunk` is not given: a few seconds of work, so
/// that an interrupted sweep loses little.
pub const CPU_PART_INSTANCES: usize = 1024;

/// Bytes a sweep holds per cell beyond its parts: its plan entry and its two parts' manifest
/// entries.
const CELL_BYTES: u64 = 1024;
/// Bytes a part's summary holds per instance: its index, its world's shortest path and the
/// decisions and SPL terms it sorts.
const SUMMARY_BYTES: u64 = 48;
/// Bytes a sweep holds per cell and trial: the cell's rows of `cells.csv`, kept until the end.
const CELL_ROW_BYTES: u64 = 512;

/// What a sweep runs. Everything that changes its results is here; how and where it runs
/// (backend, shard, output folder) is not.
#[derive(Clone, Debug, PartialEq)]
pub struct Definition {
    /// World files (or shipped world names); several make an implicit `world` axis.
    pub worlds: Vec<String>,
    /// The preset.
    pub preset: String,
    /// The swept axes.
    pub axes: Vec<Axis>,
    /// `KEY=VALUE` settings for every cell, applied after the preset and before the axes.
    pub sets: Vec<String>,
    /// The seeds.
    pub seeds: u32,
    /// Trials per instance, carrying the memory forward.
    pub trials: Option<u32>,
    /// Worlds A..B of each family file in `worlds`: every cell runs the seeds in each of
    /// them, and its summary is over all of them.
    pub world_range: Option<std::ops::Range<u32>>,
}

/// The sweep file: every key optional, so that flags can supply or override any of them.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    world: Option<OneOrMany>,
    preset: Option<String>,
    #[serde(default)]
    grid: Vec<String>,
    #[serde(default)]
    set: Vec<String>,
    seeds: Option<u32>,
    trials: Option<u32>,
    worlds: Option<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

/// What the flags give; each overrides the file's value.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// The worlds the jobs index.
    pub worlds: Vec<String>,
    /// The preset.
    pub preset: Option<String>,
    /// Swept keys, `KEY=SPEC`.
    pub grid: Vec<String>,
    /// `KEY=VALUE` settings, in order.
    pub sets: Vec<String>,
    /// The seeds.
    pub seeds: Option<u32>,
    /// Trials per instance, carrying the memory forward.
    pub trials: Option<u32>,
    /// Worlds `A..B` of each family file.
    pub world_range: Option<String>,
}

/// The line of byte offset `at` in `text`, from 1.
fn line_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

/// A sweep file's contents; an error names the file and line.
fn read_sweep_file(path: &Path) -> Result<SweepFile> {
    let text = amnav_engine::model::read_input(path)?;
    toml::from_str(&text).map_err(|e| Error::Sweep {
        place: match e.span() {
            Some(span) => format!("{}:{}", path.display(), line_of(&text, span.start)),
            None => path.display().to_string(),
        },
        reason: amnav_engine::model::toml_reason(&e),
    })
}

/// A cell's parameters: its preset, the definition's settings, then its axes' values (all but
/// `world`, `preset` and a family's knobs); an error names the cell.
fn cell_params(
    definition: &Definition,
    preset: &str,
    axes: &[Axis],
    values: &[String],
    index: usize,
) -> Result<Params> {
    let mut params = Params::build(Preset::parse(preset)?, definition.trials, &definition.sets)?;
    let in_cell = |e: Error| in_cell(e, index, axes, values);
    for (a, v) in axes.iter().zip(values) {
        if a.key != "world" && a.key != "preset" && grid::world_knob(&a.key).is_none() {
            params.set(&a.key, v).map_err(in_cell)?;
        }
    }
    params.validate().map_err(in_cell)?;
    Ok(params)
}

/// Refuses two world names whose worlds carry the same label under the same knobs: their
/// cells could not be told apart.
fn no_label_twice(drawn: &[Drawn], world_names: &[String]) -> Result<()> {
    for (i, (a, _, label)) in drawn.iter().enumerate() {
        if let Some((b, _, _)) = drawn[..i]
            .iter()
            .find(|(b, _, l)| l == label && b.0 != a.0 && b.1 == a.1)
        {
            return Err(Error::Sweep {
                place: "⟨world⟩".into(),
                reason: format!(
                    "{} and {} are both named {label}: their cells could not be told apart",
                    world_names[b.0], world_names[a.0]
                ),
            });
        }
    }
    Ok(())
}

/// Refuses two cells that would run the same instances: the same worlds and the same
/// parameters once they are in the engine's fixed point (grid values one ulp apart), whose
/// records could only be identical.
fn no_cell_twice(cells: &[Cell], axes: &[Axis]) -> Result<()> {
    use std::collections::hash_map::Entry;
    let mut seen: std::collections::HashMap<(std::ops::Range<usize>, Vec<u8>), &Cell> =
        std::collections::HashMap::with_capacity(cells.len());
    for c in cells {
        let mut key = bytemuck::bytes_of(&c.params.to_fixed()).to_vec();
        key.extend(c.params.trials.to_le_bytes());
        match seen.entry((c.worlds.clone(), key)) {
            Entry::Vacant(slot) => {
                slot.insert(c);
            }
            Entry::Occupied(first) => {
                let a = first.get();
                return Err(Error::Sweep {
                    place: "⟨grid⟩".into(),
                    reason: format!(
                        "{} and {} are the same setting once in the engine's fixed point, so their records would be identical: give values further apart",
                        cell_place(a.index, axes, &a.values),
                        cell_place(c.index, axes, &c.values)
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Refuses a world given twice: its cells could not be told apart.
fn no_world_twice(worlds: &[String], place: &str) -> Result<()> {
    for (i, w) in worlds.iter().enumerate() {
        if worlds[..i].contains(w) {
            return Err(Error::Sweep {
                place: place.into(),
                reason: format!("the world {w} is given twice: its cells could not be told apart"),
            });
        }
    }
    Ok(())
}

/// The file's axes, then the flags': a flag's axis replaces the file's of the same key. A key
/// swept twice in the file, or in the flags, is refused.
fn axes_of(
    file_grid: &[String],
    flag_grid: &[String],
    beside: &dyn Fn(String) -> String,
    place: &str,
) -> Result<Vec<Axis>> {
    let mut axes: Vec<Axis> = Vec::new();
    for (i, text) in file_grid.iter().enumerate() {
        let mut axis = parse_axis(text, &format!("{place}: grid[{i}]"))?;
        if axis.key == "world" {
            axis.values = axis.values.into_iter().map(beside).collect();
        }
        axes.push(axis);
    }
    let mut flag_keys: Vec<String> = Vec::new();
    for text in flag_grid {
        let axis = parse_axis(text, "⟨grid⟩")?;
        if flag_keys.contains(&axis.key) {
            return Err(Error::Option {
                name: "grid".into(),
                reason: format!(
                    "`{}` is swept twice: give it once, with all its values",
                    axis.key
                ),
            });
        }
        flag_keys.push(axis.key.clone());
        match axes.iter_mut().find(|a| a.key == axis.key) {
            Some(a) => *a = axis,
            None => axes.push(axis),
        }
    }
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.key == a.key) {
            return Err(Error::Sweep {
                place: format!("{place}: grid[{i}]"),
                reason: format!("`{}` is swept twice", a.key),
            });
        }
    }
    Ok(axes)
}

/// The worlds come from `world` or from a `world` axis: exactly one of them.
fn one_source_of_worlds(axes: &[Axis], worlds: &[String]) -> Result<()> {
    let world_axis = axes.iter().any(|a| a.key == "world");
    if world_axis && !worlds.is_empty() {
        return Err(Error::Sweep {
            place: "⟨world⟩".into(),
            reason: "the worlds are a grid axis already: give them either as `world` or as ⟨grid world=...⟩".into(),
        });
    }
    if !world_axis && worlds.is_empty() {
        return Err(Error::Sweep {
            place: "⟨world⟩".into(),
            reason: "a sweep needs a world: ⟨world FILE⟩, `world = ...` in the sweep file, or ⟨grid world=...⟩".into(),
        });
    }
    Ok(())
}

/// The family worlds A..B of `--worlds`, or else of the sweep file's `worlds` key (an error
/// names that key).
fn world_range_of(
    flag: Option<&str>,
    file: Option<&str>,
    place: &str,
) -> Result<Option<std::ops::Range<u32>>> {
    match (flag, file) {
        (Some(range), _) => Ok(Some(amnav_engine::model::family::parse_worlds(range)?)),
        (None, Some(range)) => Ok(Some(
            amnav_engine::model::family::parse_worlds(range).map_err(|e| match e {
                Error::Option { reason, .. } => Error::Sweep {
                    place: format!("{place}: `worlds`"),
                    reason,
                },
                e => e,
            })?,
        )),
        (None, None) => Ok(None),
    }
}

impl Definition {
    /// The definition of a sweep file (if any) with the flags applied over it.
    pub fn build(file: Option<&Path>, flags: &Overrides) -> Result<Definition> {
        let (spec, place) = match file {
            Some(path) => (read_sweep_file(path)?, path.display().to_string()),
            None => (SweepFile::default(), String::new()),
        };
        // A sweep file's world paths are relative to the sweep file.
        let beside = |w: String| match file.and_then(Path::parent) {
            Some(folder) if !Path::new(&w).is_absolute() && embedded(&w).is_none() => {
                folder.join(&w).display().to_string()
            }
            _ => w,
        };
        let worlds = if !flags.worlds.is_empty() {
            flags.worlds.clone()
        } else {
            match spec.world {
                Some(OneOrMany::One(w)) => vec![beside(w)],
                Some(OneOrMany::Many(w)) => w.into_iter().map(beside).collect(),
                None => Vec::new(),
            }
        };
        let world_place = if flags.worlds.is_empty() {
            place.as_str()
        } else {
            "⟨world⟩"
        };
        no_world_twice(&worlds, world_place)?;
        let axes = axes_of(&spec.grid, &flags.grid, &beside, &place)?;
        one_source_of_worlds(&axes, &worlds)?;
        let mut sets = spec.set.clone();
        sets.extend(flags.sets.iter().cloned());
        let seeds = flags.seeds.or(spec.seeds).unwrap_or(100);
        if seeds == 0 {
            return Err(Error::Option {
                name: "seeds".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(Definition {
            worlds,
            preset: flags
                .preset
                .clone()
                .or(spec.preset)
                .unwrap_or_else(|| "default".into()),
            axes,
            sets,
            seeds,
            trials: flags.trials.or(spec.trials),
            world_range: world_range_of(
                flags.world_range.as_deref(),
                spec.worlds.as_deref(),
                &place,
            )?,
        })
    }

    /// The axes the cells span: several worlds without a `world` axis make one, first.
    pub fn cell_axes(&self) -> Vec<Axis> {
        let mut axes = self.axes.clone();
        if self.worlds.len() > 1 {
            axes.insert(
                0,
                Axis {
                    key: "world".into(),
                    spec: self.worlds.join(","),
                    values: self.worlds.clone(),
                },
            );
        }
        axes
    }
}

/// One cell: its index, its value on each axis, its worlds and its parameters.
#[derive(Clone, Debug)]
pub struct Cell {
    pub index: usize,
    pub values: Vec<String>,
    /// The first of its worlds (the plan's index).
    pub world: usize,
    /// Its worlds: one, or a family's range.
    pub worlds: std::ops::Range<usize>,
    /// Its world as the tables name it: the world's name, or `FAMILY A..B`.
    pub label: String,
    pub preset: String,
    pub params: Params,
}

/// A definition made concrete: its worlds loaded and its cells expanded and validated.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The definition.
    pub definition: Definition,
    /// The swept axes.
    pub axes: Vec<Axis>,
    /// The worlds the jobs index.
    pub worlds: Vec<World>,
    /// How each world was named in the definition.
    pub world_names: Vec<String>,
    /// For each of `worlds`, the index in `world_names` of the name it was drawn from.
    pub drawn_from: Vec<usize>,
    /// Cells.
    pub cells: Vec<Cell>,
}

/// The worlds a definition's world names: a world file or a shipped world's name, or with a
/// range, that range of a family file's worlds.
///
/// `knobs` turn the family's knobs first (`family.density=2` as `("density", "2")`).
fn load_worlds(
    name: &str,
    range: Option<&std::ops::Range<u32>>,
    knobs: &[(&str, &str)],
) -> Result<(Vec<World>, String)> {
    // `robots` gives each world its robots; the others turn the family's knobs.
    let mut robots = None;
    let mut family_knobs = Vec::new();
    for &(key, value) in knobs {
        if key == "robots" {
            let r = value.trim().parse::<u32>().map_err(|_| Error::Param {
                key: "robots".into(),
                reason: format!("`{value}` is not a whole number"),
            })?;
            amnav_engine::model::robots::check_robots(r)?;
            robots = Some(r);
        } else {
            family_knobs.push((key, value));
        }
    }
    let knobs = &family_knobs[..];
    let Some(range) = range else {
        if !knobs.is_empty() {
            return Err(Error::Sweep {
                place: "⟨worlds⟩".into(),
                reason: "a family's knob is swept over a range of its worlds: give ⟨worlds A..B⟩ (or `worlds` in the sweep file)".into(),
            });
        }
        let world = load_world(name)?;
        let label = world.name.clone();
        return Ok((
            amnav_engine::model::robots::with_robots(vec![world], robots)?,
            label,
        ));
    };
    let not_a_family = |what: &str| Error::Sweep {
        place: "⟨worlds⟩".into(),
        reason: format!("{name} is {what}, not a family file: a range of worlds needs one"),
    };
    let mut family = match amnav_engine::model::resolve_as(Path::new(name), true)? {
        amnav_engine::model::Input::Family(family) => family,
        amnav_engine::model::Input::World(_) if !amnav_engine::model::is_input(Path::new(name)) => {
            return Err(not_a_family("a shipped world"))
        }
        amnav_engine::model::Input::World(_) => return Err(not_a_family("a world file")),
    };
    for (key, value) in knobs {
        family.set(key, value)?;
    }
    if let Some(r) = robots {
        family = family.with_robots(r)?;
    }
    let label = format!("{} {}..{}", family.name, range.start, range.end);
    let worlds = family
        .worlds(range.clone(), &|| ())?
        .into_iter()
        .map(|g| g.world)
        .collect();
    Ok((worlds, label))
}

/// An error of cell `index`, said with the cell's values, and every cause under it (the OS's
/// reason a file cannot be read); a sweep without a grid has one cell, and its errors are said
/// as they are.
fn in_cell(e: Error, index: usize, axes: &[Axis], values: &[String]) -> Error {
    if describe(axes, values).is_empty() {
        return e;
    }
    let mut reason = e.to_string();
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        reason = format!("{reason}: {c}");
        cause = c.source();
    }
    Error::Sweep {
        place: cell_place(index, axes, values),
        reason,
    }
}

/// Where a cell's error happened: `cell 3 (eta=0.2)`, or `cell 0` when nothing is swept.
fn cell_place(index: usize, axes: &[Axis], values: &[String]) -> String {
    match describe(axes, values) {
        d if d.is_empty() => format!("cell {index}"),
        d => format!("cell {index} ({d})"),
    }
}

/// A world by file, or by the name of a shipped world when no such file exists.
pub fn load_world(name: &str) -> Result<World> {
    let path = Path::new(name);
    if !amnav_engine::model::is_input(path) {
        if let Some(w) = embedded(name) {
            return Ok(w);
        }
    }
    World::load(path)
}

/// Worlds drawn for a plan: (world name's index, the family's knobs), their range in the
/// plan's worlds, and their label.
type Drawn = (
    (usize, Vec<(String, String)>),
    std::ops::Range<usize>,
    String,
);

/// The worlds of each (name, family knobs) a plan's cells use, one after another, each drawn
/// once.
struct Drawer<'a> {
    definition: &'a Definition,
    world_names: &'a [String],
    worlds: Vec<World>,
    /// The world name each world was drawn from.
    drawn_from: Vec<usize>,
    drawn: Vec<Drawn>,
}

impl Drawer<'_> {
    /// The range in the plan's worlds of world name `named`'s worlds under `knobs`, and their
    /// label: drawn now, or as they were drawn before.
    fn worlds_of(
        &mut self,
        named: usize,
        knobs: Vec<(String, String)>,
    ) -> Result<(std::ops::Range<usize>, String)> {
        let key = (named, knobs);
        if let Some((_, range, label)) = self.drawn.iter().find(|d| d.0 == key) {
            return Ok((range.clone(), label.clone()));
        }
        let turned: Vec<(&str, &str)> = key
            .1
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        let (these, label) = load_worlds(
            &self.world_names[named],
            self.definition.world_range.as_ref(),
            &turned,
        )?;
        let range = self.worlds.len()..self.worlds.len() + these.len();
        self.drawn_from
            .extend(std::iter::repeat_n(named, these.len()));
        self.worlds.extend(these);
        self.drawn.push((key, range.clone(), label.clone()));
        Ok((range, label))
    }
}

impl Plan {
    /// Expands a definition into its cells, checking every value.
    pub fn new(definition: &Definition) -> Result<Plan> {
        let axes = definition.cell_axes();
        let mut world_names: Vec<String> = definition.worlds.clone();
        if let Some(a) = axes.iter().find(|a| a.key == "world") {
            world_names = a.values.clone();
        }
        world_names.dedup();
        let mut drawer = Drawer {
            definition,
            world_names: &world_names,
            worlds: Vec::new(),
            drawn_from: Vec::new(),
            drawn: Vec::new(),
        };
        let mut cells = Vec::with_capacity(grid::check_cells(&axes)?);
        for (index, picks) in grid::expand(&axes).into_iter().enumerate() {
            let values: Vec<String> = picks
                .iter()
                .zip(&axes)
                .map(|(&i, a)| a.values[i].clone())
                .collect();
            let value_of = |key: &str| {
                axes.iter()
                    .position(|a| a.key == key)
                    .map(|k| values[k].clone())
            };
            let preset = value_of("preset").unwrap_or_else(|| definition.preset.clone());
            let world_name = value_of("world").unwrap_or_else(|| world_names[0].clone());
            let named = world_names
                .iter()
                .position(|w| *w == world_name)
                .unwrap_or(0);
            let knobs: Vec<(String, String)> = axes
                .iter()
                .zip(&values)
                .filter_map(|(a, v)| grid::world_knob(&a.key).map(|k| (k.to_string(), v.clone())))
                .collect();
            let (range, label) = drawer
                .worlds_of(named, knobs)
                .map_err(|e| in_cell(e, index, &axes, &values))?;
            let world = range.start;
            let params = cell_params(definition, &preset, &axes, &values, index)?;
            cells.push(Cell {
                index,
                values,
                world,
                worlds: range,
                label,
                preset,
                params,
            });
        }
        let Drawer {
            worlds,
            drawn_from,
            drawn,
            ..
        } = drawer;
        no_label_twice(&drawn, &world_names)?;
        no_cell_twice(&cells, &axes)?;
        for c in &cells {
            for w in c.worlds.clone() {
                worlds[w].check_start(c.params.radius)?;
            }
        }
        Ok(Plan {
            definition: definition.clone(),
            axes,
            worlds,
            world_names,
            drawn_from,
            cells,
        })
    }

    /// The fingerprint of every world drawn from world name `named`, in the plan's order: one
    /// world's own [`World::fingerprint`], or FNV-1a over all of a family's (every knob and
    /// every world of the range), so that a family edited between two runs is another
    /// definition.
    fn fingerprint_of(&self, named: usize) -> u32 {
        let drawn: Vec<&World> = self
            .worlds
            .iter()
            .zip(&self.drawn_from)
            .filter(|(_, n)| **n == named)
            .map(|(w, _)| w)
            .collect();
        match drawn[..] {
            [one] => one.fingerprint(),
            _ => {
                let mut h = amnav_kernel::rng::Fnv1a::default();
                for w in drawn {
                    h.write_u32(w.fingerprint());
                }
                h.finish()
            }
        }
    }

    /// The definition as JSON, with a fingerprint of each world's geometry: two runs with the
    /// same JSON compute the same results.
    pub fn definition_json(&self) -> serde_json::Value {
        let d = &self.definition;
        let mut doc = json!({
            // By what they are, not by the path they were given as (which the manifest keeps
            // apart, as `world_files`): the same sweep resumed from another folder is the same.
            "worlds": (0..self.world_names.len()).map(|k| json!({
                "world": self.drawn_from.iter().position(|&d| d == k).map(|w| &self.worlds[w].name),
                "fingerprint": format!("{:08x}", self.fingerprint_of(k)),
            })).collect::<Vec<_>>(),
            "preset": d.preset,
            "grid": d.axes.iter().map(|a| json!({
                "key": a.key, "spec": a.spec, "values": a.values,
            })).collect::<Vec<_>>(),
            "set": d.sets,
            "seeds": d.seeds,
            "trials": d.trials,
            "instances_per_cell": self.instances_per_cell(),
            "cells": self.cells.len(),
        });
        // Only a sweep over a range of worlds says so, so that the definitions of earlier
        // sweep folders read the same.
        if let Some(r) = &d.world_range {
            doc["world_range"] = json!({ "first": r.start, "end": r.end });
        }
        doc
    }

    /// Instances of one cell: the seeds in each of its worlds, each world's robots apart (the
    /// most of any cell).
    pub fn instances_per_cell(&self) -> usize {
        // A world's robots are instances each: the most any cell holds.
        let robots =
            |c: &Cell| -> usize { c.worlds.clone().map(|w| self.worlds[w].robot_count()).sum() };
        let most = self.cells.iter().map(robots).max().unwrap_or(1);
        self.definition.seeds as usize * most
    }

    /// The cells as JSON: index and value per axis.
    pub fn cells_json(&self) -> serde_json::Value {
        serde_json::Value::Array(
            self.cells
                .iter()
                .map(|c| {
                    let mut m = serde_json::Map::new();
                    m.insert("cell".into(), json!(c.index));
                    for (a, v) in self.axes.iter().zip(&c.values) {
                        m.insert(a.key.clone(), json!(v));
                    }
                    serde_json::Value::Object(m)
                })
                .collect(),
        )
    }
}

/// `key=value, ...` of a cell.
fn describe(axes: &[Axis], values: &[String]) -> String {
    axes.iter()
        .zip(values)
        .map(|(a, v)| format!("{}={v}", a.key))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `I/N`: this run does the cells whose index is I modulo N.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// How many shards the sweep is split into.
    pub count: usize,
}

impl Shard {
    /// Reads `I/N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let err = |reason: &str| Error::Option {
            name: "shard".into(),
            reason: format!("`{text}`: {reason}"),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| err("write it as I/N, e.g. 0/4"))?;
        let index: usize = i.trim().parse().map_err(|_| err("I is not a number"))?;
        let count: usize = n.trim().parse().map_err(|_| err("N is not a number"))?;
        if count == 0 {
            return Err(err("N must be at least 1"));
        }
        if index >= count {
            return Err(err("I must be below N (shards are numbered from 0)"));
        }
        Ok(Shard { index, count })
    }

    /// Whether cell `cell` is this shard's.
    pub fn holds(&self, cell: usize) -> bool {
        cell % self.count == self.index
    }

    /// The shard's own folder under the sweep's output folder.
    pub fn folder(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

/// How a sweep runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The output folder.
    pub out: PathBuf,
    /// Run only this shard's cells.
    pub shard: Option<Shard>,
    /// Where it runs: the backend, the graphics API and the CPU's threads.
    pub engine: EngineSpec,
    /// Instances per part (default: the GPU's memory budget, or 1,024 on the CPU).
    pub chunk: Option<usize>,
    /// Stop after this many parts, as an interruption would (for tests).
    pub stop_after: Option<usize>,
    /// Report progress on stderr.
    pub progress: bool,
    /// Count progress here instead (silently), its total set once the folder is read: the
    /// Python package's callback watches it.
    pub reporter: Option<Arc<Progress>>,
    /// Stop within the current part when this is set (default: the flag the command line's
    /// Ctrl-C handler sets).
    pub stop: Option<Arc<AtomicBool>>,
    /// Replace a folder of another definition or shard, removing amnav's files only.
    pub force: bool,
    /// The caller draws the pictures once every cell is done (`--render`): until they are in,
    /// the folder says `writing`, and `amnav_render::render_folder` makes it `complete`.
    pub then_render: bool,
}

/// What `amnav sweep` and `amnav.sweep` are asked, read once from the options (the
/// command line's flags or Python's keywords): the sweep's plan, how it runs, and the size of
/// the cells' pictures once every cell is done.
#[derive(Clone, Debug)]
pub struct Request {
    /// The cells.
    pub plan: Plan,
    /// How it runs (without progress: the caller says how it shows it).
    pub options: Options,
    /// Draw the cells' pictures this many pixels on the long side (⟨render⟩).
    pub pictures: Option<u32>,
}

impl Request {
    /// The sweep the options `given` ask for: the file's definition with the options over it
    /// (⟨robots R⟩ as the axis `robots=R`, after the others), its plan, the shard and chunk,
    /// the picture size and the engine, each checked.
    pub fn from_options(given: &Given) -> Result<Request> {
        let overrides = Overrides {
            worlds: given.many("world").to_vec(),
            preset: given.text("preset").map(str::to_owned),
            grid: robot_axis(given.many("grid"), given.count("robots")?)?,
            sets: given.many("set").to_vec(),
            seeds: given.count("seeds")?,
            trials: given.count("trials")?,
            world_range: given.text("worlds").map(str::to_owned),
        };
        let definition = Definition::build(given.text("file").map(Path::new), &overrides)?;
        let plan = Plan::new(&definition)?;
        let shard = given.text("shard").map(Shard::parse).transpose()?;
        let chunk = given.count::<usize>("chunk")?;
        if chunk == Some(0) {
            return Err(Error::Option {
                name: "chunk".into(),
                reason: "must be at least 1".into(),
            });
        }
        let pictures = match given.flag("render") {
            true => Some(check_image_size(
                given.count::<u64>("image_size")?.unwrap_or(0),
            )?),
            false => None,
        };
        let options = Options {
            out: PathBuf::from(given.text("out").unwrap_or_default()),
            shard,
            engine: engine_spec(given)?,
            chunk,
            stop_after: None,
            progress: false,
            reporter: None,
            stop: None,
            force: given.flag("force"),
            then_render: pictures.is_some(),
        };
        Ok(Request {
            plan,
            options,
            pictures,
        })
    }
}

/// The sweep's axes `grid` with ⟨robots R⟩ as the axis `robots=R`, after the others.
fn robot_axis(grid: &[String], robots: Option<u32>) -> Result<Vec<String>> {
    let mut grid = grid.to_vec();
    if let Some(r) = robots {
        amnav_engine::model::robots::check_robots(r)?;
        grid.push(format!("robots={r}"));
    }
    Ok(grid)
}

/// What a sweep run did.
#[derive(Clone, Debug)]
pub struct Report {
    /// Where it wrote.
    pub dir: PathBuf,
    /// The cells of this run (its shard), and how many were already done before it.
    pub cells: usize,
    /// Cells done before this run.
    pub skipped: usize,
    /// Whether every cell of this run is done.
    pub finished: bool,
    /// Parts run.
    pub parts: usize,
    /// GPU dispatches.
    pub dispatches: usize,
    /// Decisions made in the trial.
    pub decisions: u64,
    /// Seconds spent stepping.
    pub seconds: f64,
    /// The printed table, best first.
    pub table: String,
    /// `cells.csv` as this run wrote it, once every cell is done: what a caller reads of the
    /// results, taken under the folder's lock (the folder itself may be rewritten by another
    /// command as soon as this one lets go of it).
    pub cells_csv: Option<Vec<u8>>,
}

/// Runs the cells of `plan` that `options` selects and has not done yet.
pub fn run(plan: &Plan, options: &Options) -> Result<Report> {
    options.engine.install(|| run_on_threads(plan, options))?
}

/// [`run`], on the options' threads.
fn run_on_threads(plan: &Plan, options: &Options) -> Result<Report> {
    let dir = match options.shard {
        Some(s) => options.out.join(s.folder()),
        None => options.out.clone(),
    };
    let mine: Vec<&Cell> = plan
        .cells
        .iter()
        .filter(|c| options.shard.is_none_or(|s| s.holds(c.index)))
        .collect();
    // Refused before anything is opened where a part on the CPU would not fit, and again,
    // before the folder is claimed, with the backend's own parts.
    plan.fits(mine.len(), plan.cells_per_part(options.chunk, None), None)?;
    let backend = options.engine.open()?;
    let gpu_chunk = backend.chunk_instances(plan.stride());
    let cells_per_part = plan.cells_per_part(options.chunk, gpu_chunk);
    plan.fits(mine.len(), cells_per_part, gpu_chunk)?;
    let mut store = Store::open(&dir, plan, options.shard, options.force)?;
    let done = store.finished_cells();
    let todo: Vec<&Cell> = mine
        .iter()
        .copied()
        .filter(|c| !done.contains(&c.index))
        .collect();
    store.write_manifest(plan, &backend, None)?;
    let seeds = plan.instances_per_cell();
    let progress = options.progress_for(backend.name(), (todo.len() * seeds) as u64);
    let stop = options
        .stop
        .clone()
        .unwrap_or_else(crate::interrupt::stop_flag);
    let run_options = RunOptions {
        progress: Some(progress.clone()),
        stop: Some(stop.clone()),
        ..RunOptions::default()
    };
    let mut report = Report {
        skipped: mine.len() - todo.len(),
        ..Report::new(dir, mine.len())
    };
    let mut stopped = false;
    // The cells' worlds are the plan's, in every part: each shortest path is found once.
    let mut paths = amnav_engine::batch::ShortestPaths::default();
    for part in todo.chunks(cells_per_part) {
        if stop.load(Ordering::SeqCst) || options.stop_after.is_some_and(|k| report.parts >= k) {
            stopped = true;
            break;
        }
        let batch = plan.part_batch(part);
        let compiled = batch.compile()?;
        let outcome = match backend.run(&compiled, &run_options) {
            Err(Error::Interrupted) => {
                stopped = true;
                break;
            }
            other => other?,
        };
        let shortest = batch.shortest_paths_with(&mut paths);
        report.parts += 1;
        report.dispatches += outcome.gpu.as_ref().map_or(0, |s| s.dispatches);
        report.decisions += outcome.decisions;
        report.seconds += outcome.seconds;
        write_part(&mut store, plan, part, &batch, &outcome, &shortest)?;
        // The part's cells count once the manifest records them.
        store.write_manifest(plan, &backend, None)?;
        crate::folder::hold("part");
    }
    progress.finish();
    report.finished = !stopped && {
        let finished_now = store.finished_cells();
        mine.iter().all(|c| finished_now.contains(&c.index))
    };
    finish(&mut store, plan, &mine, &backend, options, &mut report)?;
    Ok(report)
}

/// Writes each cell of a part that ran: its summary, from its instances of the part's
/// `outcome`.
fn write_part(
    store: &mut Store,
    plan: &Plan,
    part: &[&Cell],
    batch: &Batch,
    outcome: &Outcome,
    shortest: &[Option<f64>],
) -> Result<()> {
    for (p, cell) in part.iter().enumerate() {
        // The part's jobs of cell p: its seeds in its worlds, each world's robots together.
        let instances: Vec<usize> = (0..batch.jobs.len())
            .filter(|&i| batch.jobs[i].params == p)
            .collect();
        let summary = summarise(
            &outcome.records,
            outcome.stride,
            &instances,
            cell.params.trials,
            shortest,
        );
        let result = CellResult {
            plan,
            cell,
            batch,
            outcome,
            instances: &instances,
            summary: &summary,
        };
        store.write_cell(&result)?;
    }
    Ok(())
}

/// Assembles a finished sweep's outputs (or the table so far of one that stopped) and writes
/// its final manifest.
fn finish(
    store: &mut Store,
    plan: &Plan,
    mine: &[&Cell],
    backend: &amnav_engine::backend::Backend,
    options: &Options,
    report: &mut Report,
) -> Result<()> {
    let cells: Vec<usize> = mine.iter().map(|c| c.index).collect();
    report.table = if report.finished {
        let assembled = store.assemble(plan, &cells)?;
        report.cells_csv = Some(assembled.cells_csv);
        assembled.table
    } else {
        store.partial_table(plan, &cells)?
    };
    let rate = report.decisions as f64 / report.seconds.max(1e-9);
    store.write_manifest_final(
        plan,
        backend,
        options.then_render,
        json!({
            "finished": report.finished,
            "parts": report.parts,
            "dispatches": report.dispatches,
            "decisions": report.decisions,
            "seconds": report.seconds,
            "decisions_per_second": rate,
            "cells_done_before": report.skipped,
        }),
    )
}

impl Options {
    /// What counts the sweep's progress: the caller's reporter (its total set here), a bar on
    /// stderr, or nothing.
    fn progress_for(&self, backend: &str, total: u64) -> Arc<Progress> {
        match &self.reporter {
            Some(reporter) => {
                reporter.set_total(total);
                reporter.clone()
            }
            None if self.progress => {
                Arc::new(Progress::start(&format!("amnav sweep ({backend})"), total))
            }
            None => Arc::new(Progress::silent()),
        }
    }
}

impl Report {
    /// Nothing run yet, of `cells` cells, into `dir`.
    fn new(dir: PathBuf, cells: usize) -> Report {
        Report {
            dir,
            cells,
            skipped: 0,
            finished: false,
            parts: 0,
            dispatches: 0,
            decisions: 0,
            seconds: 0.0,
            table: String::new(),
            cells_csv: None,
        }
    }
}

impl Plan {
    /// Records per instance: the most trials of any cell.
    fn stride(&self) -> usize {
        self.cells
            .iter()
            .map(|c| c.params.trials as usize)
            .max()
            .unwrap_or(1)
    }

    /// The cells a part runs: `chunk` instances, or as many as the backend's chunk holds at
    /// once (`gpu_chunk`; on the CPU, 1,024), in whole cells.
    fn cells_per_part(&self, chunk: Option<usize>, gpu_chunk: Option<usize>) -> usize {
        let part_instances = chunk.or(gpu_chunk).unwrap_or(CPU_PART_INSTANCES);
        (part_instances / self.instances_per_cell()).max(1)
    }

    /// Refuses, before the folder is claimed, a sweep of `cells` cells whose largest part (of
    /// `cells_per_part` cells) would not fit in the memory available. A part holds its batch,
    /// its records and its summary (and, on the GPU, one chunk's buffers); its rows go straight
    /// to their file, but are counted as a run's are ([`amnav_engine::batch::peak_bytes`]), a margin
    /// for the allocator; the sweep holds every cell's rows of `cells.csv` and manifest
    /// entries; the assembled `trials.csv` is written part by part, never held whole.
    fn fits(&self, cells: usize, cells_per_part: usize, gpu_chunk: Option<usize>) -> Result<()> {
        let trials = self.stride();
        let part = cells_per_part
            .min(cells)
            .saturating_mul(self.instances_per_cell());
        let gpu = gpu_chunk.map_or(0, |chunk| {
            amnav_engine::batch::gpu_chunk_bytes(chunk.min(part), trials)
        });
        let need = amnav_engine::batch::peak_bytes(part, trials)
            .saturating_add((part as u64).saturating_mul(SUMMARY_BYTES))
            .saturating_add(gpu)
            .saturating_add(
                (cells as u64).saturating_mul(CELL_BYTES + trials as u64 * CELL_ROW_BYTES),
            );
        // What helps: a part of several cells shrinks with --chunk, and the cells' own share
        // with shards; one cell's part only with fewer seeds or trials.
        let mut advice = "sweep fewer seeds or trials per cell".to_string();
        if cells_per_part.min(cells) > 1 {
            advice += ", or give a smaller ⟨chunk⟩";
        }
        if cells > 1 {
            advice += ", or run it in shards (⟨shard⟩)";
        }
        amnav_engine::batch::within_available(need, |need, free| {
            format!(
                "a sweep of {} whose parts hold {} x {} each needs about {need:.1} GB at its peak (a part's records and rows), more than the {free:.1} GB available: {advice}",
                amnav_engine::stdout::count(cells as u64, "cell"),
                amnav_engine::stdout::count(part as u64, "instance"),
                amnav_engine::stdout::count(trials as u64, "trial"),
            )
        })
    }

    /// The batch of a part's cells: each cell's seeds in each of its worlds.
    fn part_batch(&self, part: &[&Cell]) -> Batch {
        Batch {
            worlds: self.worlds.clone(),
            params: part.iter().map(|c| c.params.clone()).collect(),
            // A world's robots after its robot 0, as every batch of several robots lays them.
            jobs: Batch::robot_jobs(
                &self.worlds,
                part.iter().enumerate().flat_map(|(p, c)| {
                    c.worlds.clone().flat_map(move |world| {
                        (0..self.definition.seeds).map(move |seed| Job {
                            robot: 0,
                            world,
                            params: p,
                            seed,
                        })
                    })
                }),
            ),
        }
    }
}

/// Merges the shard folders `dirs` of one sweep into `out`: the `cells.csv` and `trials.csv`
/// that one unsharded run writes. Refuses shards of different definitions, and missing or
/// overlapping cells.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<store::Assembled> {
    store::merge(dirs, out, force)
}
