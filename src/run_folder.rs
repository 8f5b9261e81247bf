//! A run's folder: `trials.csv`, `summary.json`, `world.toml`, the traces and the heat map's
//! counts. [`RunSummary`] is `summary.json` as one serde type, written by the run and read
//! back by `amnav render`: a missing or malformed field is an error that names the file and
//! the field.

use crate::folder::write_atomic;
use crate::report::{trace_csv, trials_csv, Improvement, Summary, TrialSummary};
use crate::schema::{COUNTS_BIN, SUMMARY_JSON, SWARM_BIN, TRIALS_CSV, WORLD_TOML};
use amnav_engine::batch::{
    Batch, ContactSpec, EngineInfo, HeatGrids, HeatSpec, Outcome, SwarmSpec,
};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::{param, Params, PARAMS};
use amnav_engine::model::world::World;
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;

/// `Option<T>` that must be present, as `null` when empty: a missing field is an error.
fn nullable<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> std::result::Result<Option<T>, D::Error> {
    Option::deserialize(d)
}

/// The engine that wrote a file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineVersion {
    /// `amnav`.
    pub name: String,
    /// The crate's version.
    pub version: String,
}

impl EngineVersion {
    /// This engine.
    pub fn this() -> EngineVersion {
        EngineVersion {
            name: "amnav".into(),
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// The world a run ran in.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldInfo {
    /// Its name.
    pub name: String,
    /// The file it came from (or the shipped name).
    pub source: String,
    /// Its obstacles.
    pub obstacles: usize,
}

/// The seeds of a run: a range when they are contiguous, otherwise the list.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Seeds {
    /// Seeds `first..first + count`.
    Range {
        /// The first seed.
        first: u32,
        /// How many.
        count: usize,
    },
    /// These seeds, in order.
    List(Vec<u32>),
}

impl Seeds {
    /// `seeds`, as a range where it is one.
    pub fn of(seeds: &[u32]) -> Seeds {
        let contiguous = seeds.windows(2).all(|w| w[1] == w[0] + 1);
        match seeds.first() {
            Some(&first) if contiguous => Seeds::Range {
                first,
                count: seeds.len(),
            },
            _ => Seeds::List(seeds.to_vec()),
        }
    }
}

/// The heat map a run counted: its grid, where its counts are, and the picture's width.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeatmapInfo {
    /// The grid, as the kernel counted into it.
    #[serde(flatten)]
    pub grid: HeatSpec,
    /// The counts' file.
    pub counts: String,
    /// The picture's width, as the run chose it.
    pub image_width: u32,
}

/// The contact sheet a run counted: its tiles' grid, and where its counts are.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ContactInfo {
    /// The sheet, as the kernel counted into it.
    #[serde(flatten)]
    pub sheet: ContactSpec,
    /// Where its counts are.
    pub counts: String,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// The engine that wrote it.
    pub engine: EngineVersion,
    /// The backend that ran it.
    pub backend: EngineInfo,
    /// Index of the instance's world in the batch.
    pub world: WorldInfo,
    /// The preset.
    pub preset: String,
    /// Every parameter: numbers and booleans as such, words as strings.
    pub parameters: serde_json::Map<String, serde_json::Value>,
    /// The seeds.
    pub seeds: Seeds,
    /// Per trial, over all instances.
    pub trials: Vec<TrialSummary>,
    /// The last trial's improvement over trial 1.
    pub improvement: Improvement,
    /// Decisions made in the trial.
    pub decisions: u64,
    /// Seconds spent stepping.
    pub seconds: f64,
    /// Decisions per second of stepping.
    pub decisions_per_second: f64,
    /// The heat map counted, if any.
    #[serde(deserialize_with = "nullable")]
    pub heatmap: Option<HeatmapInfo>,
    /// The contact sheet counted, if any.
    #[serde(deserialize_with = "nullable")]
    pub contact: Option<ContactInfo>,
    /// The family's worlds the run ran in, when it ran in more than one.
    #[serde(deserialize_with = "nullable")]
    pub worlds: Option<WorldsInfo>,
    /// The swarm sampled for its animation (`--animate`); absent when it was not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swarm: Option<SwarmInfo>,
    /// With worlds of several robots: each trial by robot and by world; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robots: Option<Vec<crate::report::RobotTrial>>,
}

/// The swarm's samples: every `every` decisions, the first `count` seeds' positions.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SwarmInfo {
    /// What it sampled, as the kernel sampled it.
    #[serde(flatten)]
    pub spec: SwarmSpec,
    /// The samples' file: four little-endian u32 words a sample (x, y in length units,
    /// punishments so far, 1 once written), instance-major, then trial, then frame.
    pub samples: String,
}

/// The worlds of a run over a family: `world` above is the first, the one the pictures show.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldsInfo {
    /// The first world's index in its family.
    pub first: u32,
    /// How many, from the first.
    pub count: usize,
    /// The worlds whose instances the pictures draw (traces and paths), by name.
    pub pictured: Vec<String>,
    /// The contact sheet's tiles, a world each, when the run drew one.
    pub sheet: Vec<SheetTile>,
}

/// The file in the run folder that keeps a pictured world: `worlds/NAME.toml` when its name is
/// a plain file name ([`crate::folder::plain_name`]), `worlds/world-INDEX.toml` otherwise. A
/// world's name comes from its family's file, so it never becomes a path as it is.
pub fn sheet_file(world: &World) -> String {
    match crate::folder::plain_name(&world.name) {
        Some(name) => format!("worlds/{name}.toml"),
        None => format!("worlds/world-{}.toml", world.index),
    }
}

/// One tile of a many-world run's contact sheet: a world, kept in the folder, and the traced
/// instance whose last trial it shows.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetTile {
    /// The world's name.
    pub world: String,
    /// Its file in the run folder (`worlds/NAME.toml`, see [`sheet_file`]).
    pub file: String,
    /// The traced instance.
    pub instance: usize,
}

impl RunSummary {
    /// Reads `path`; every field must be there and well formed.
    pub fn read(path: &Path) -> Result<RunSummary> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| Error::Render {
            file: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// The run's parameters; every key must be there, with a value `--set` would take.
    pub fn params(&self, path: &Path) -> Result<Params> {
        let bad = |reason: String| Error::Render {
            file: path.display().to_string(),
            reason,
        };
        if let Some(key) = self.parameters.keys().find(|k| param(k).is_none()) {
            return Err(bad(format!("unknown parameter `{key}`")));
        }
        let mut params = Params::default();
        for def in &PARAMS {
            let text = match self.parameters.get(def.name) {
                None => return Err(bad(format!("missing parameter `{}`", def.name))),
                Some(serde_json::Value::String(s)) => s.clone(),
                Some(other) => other.to_string(),
            };
            params
                .set(def.name, &text)
                .map_err(|e| bad(format!("parameters: {e}")))?;
        }
        Ok(params)
    }

    /// The heat map's grid and the contact sheet's, when the run counted them.
    pub fn grids(&self) -> Option<HeatGrids> {
        let h = self.heatmap.as_ref()?;
        Some(HeatGrids {
            heat: h.grid,
            contact: self.contact.as_ref().map(|c| ContactSpec {
                columns: c.sheet.columns.max(1),
                ..c.sheet
            }),
            swarm: self.swarm.as_ref().map(|s| SwarmSpec {
                every: s.spec.every.max(1),
                ..s.spec
            }),
        })
    }
}

/// The counts as the run folder keeps them: little-endian u32.
pub fn counts_bytes(counts: &[u32]) -> Vec<u8> {
    counts.iter().flat_map(|c| c.to_le_bytes()).collect()
}

/// Reads the counts of `path`.
pub fn read_counts(path: &Path) -> Result<Vec<u32>> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(bytes
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

/// What a run folder records.
pub struct RunOutputs<'a> {
    /// The batch that ran.
    pub batch: &'a Batch,
    /// The preset.
    pub preset: &'a str,
    /// The seeds.
    pub seeds: &'a [u32],
    /// `OUTCOME_REACHED` or `OUTCOME_TIMEOUT`; 0 while unwritten.
    pub outcome: &'a Outcome,
    /// Its summary.
    pub summary: &'a Summary,
    /// The backend that ran it.
    pub backend: EngineInfo,
    /// The heat map's grid, the contact sheet's, and the picture's width.
    pub heat: Option<(HeatGrids, u32)>,
    /// The family file the worlds were drawn from, if any (kept as `family.toml`).
    pub family: Option<&'a str>,
    /// A many-world run's contact sheet: (world in the batch, traced instance) per tile.
    pub sheet: Vec<(usize, usize)>,
}

impl RunOutputs<'_> {
    /// `summary.json`'s contents.
    pub fn summary(&self) -> RunSummary {
        let world = &self.batch.worlds[0];
        let outcome = self.outcome;
        RunSummary {
            engine: EngineVersion::this(),
            backend: self.backend.clone(),
            world: WorldInfo {
                name: world.name.clone(),
                source: world.source.clone(),
                obstacles: world.shapes.len(),
            },
            preset: self.preset.to_string(),
            parameters: self.batch.params[0].to_json(),
            seeds: Seeds::of(self.seeds),
            trials: self.summary.trials.clone(),
            improvement: self.summary.improvement.clone(),
            decisions: outcome.decisions,
            seconds: outcome.seconds,
            decisions_per_second: outcome.decisions as f64 / outcome.seconds.max(1e-9),
            heatmap: self.heat.map(|(g, image_width)| HeatmapInfo {
                grid: g.heat,
                counts: COUNTS_BIN.into(),
                image_width,
            }),
            worlds: (self.batch.worlds.len() > 1).then(|| {
                let sheet: Vec<SheetTile> = self
                    .sheet
                    .iter()
                    .map(|&(w, instance)| SheetTile {
                        world: self.batch.worlds[w].name.clone(),
                        file: sheet_file(&self.batch.worlds[w]),
                        instance,
                    })
                    .collect();
                let mut pictured = vec![world.name.clone()];
                pictured.extend(sheet.iter().map(|t| t.world.clone()));
                pictured.dedup();
                WorldsInfo {
                    first: world.index,
                    count: self.batch.worlds.len(),
                    pictured,
                    sheet,
                }
            }),
            contact: self
                .heat
                .and_then(|(g, _)| g.contact)
                .map(|sheet| ContactInfo {
                    sheet,
                    counts: format!("{COUNTS_BIN}, after the heat map's"),
                }),
            swarm: self.heat.and_then(|(g, _)| g.swarm).map(|spec| SwarmInfo {
                spec,
                samples: SWARM_BIN.into(),
            }),
            robots: self.summary.robots.clone(),
        }
    }

    /// Writes `trials.csv`, `summary.json`, `world.toml`, the traces and the heat map's counts
    /// into `out`.
    pub fn write(&self, out: &Path) -> Result<()> {
        let (batch, outcome) = (self.batch, self.outcome);
        let params = &batch.params[0];
        if let Some((grids, _)) = self.heat {
            let (counts, samples) = outcome
                .heat
                .split_at(grids.counted().min(outcome.heat.len()));
            write_atomic(&out.join(COUNTS_BIN), &counts_bytes(counts))?;
            if grids.swarm.is_some() {
                write_atomic(&out.join(SWARM_BIN), &counts_bytes(samples))?;
            }
        }
        write_atomic(&out.join(TRIALS_CSV), &trials_csv(batch, outcome)?)?;
        write_atomic(&out.join(WORLD_TOML), batch.worlds[0].text.as_bytes())?;
        if let Some(text) = self.family {
            write_atomic(&out.join("family.toml"), text.as_bytes())?;
        }
        for &(w, _) in &self.sheet {
            let world = &batch.worlds[w];
            write_atomic(&out.join(sheet_file(world)), world.text.as_bytes())?;
        }
        // Through a `Value`, whose objects keep their keys sorted: the file reads the same
        // whatever the order of the struct's fields.
        let doc = serde_json::to_value(self.summary()).map_err(|e| Error::Write {
            path: out.join(SUMMARY_JSON),
            source: std::io::Error::other(e),
        })?;
        let mut text = serde_json::to_string_pretty(&doc).map_err(|e| Error::Write {
            path: out.join(SUMMARY_JSON),
            source: std::io::Error::other(e),
        })?;
        text.push('\n');
        write_atomic(&out.join(SUMMARY_JSON), text.as_bytes())?;
        for (&i, entries) in &outcome.traces {
            write_atomic(
                &out.join(crate::schema::trace_file(i)),
                &trace_csv(params, entries),
            )?;
        }
        Ok(())
    }
}
