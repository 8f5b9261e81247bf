//! A sweep's output folder, claimed through [`crate::folder`]:
//! - `manifest.json`: the definition, the cells, the engine, each run's backend, times and
//!   speed, and every file written with its row count and content hash;
//! - `cells/NNNNNN.trials.csv` and `cells/NNNNNN.cells.csv`: one finished cell's rows. A cell is
//!   done when the manifest records both and both still match their hashes; any other is
//!   recomputed;
//! - `cells.csv` and `trials.csv`: those rows in cell order under one header, written only once
//!   every cell is done.

use super::{Cell, Plan, Shard};
use crate::folder::{first_difference, Claim, Files, Folder, Kind, Manifest};
use crate::folder::{COMPLETE, WRITING};
use crate::report::{opt_fixed, record_fields, wilson, Summary};
use crate::schema::{read_csv_records, CellsRow, CELLS_CSV, TRIALS_CSV};
use amnav_engine::backend::Backend;
use amnav_engine::batch::{Batch, Outcome};
use amnav_engine::error::{Error, Result};
use amnav_engine::stdout::noteln;
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The most cells the printed table lists.
const TABLE_ROWS: usize = 40;

/// One finished cell, ready to write.
pub struct CellResult<'a> {
    pub plan: &'a Plan,
    pub cell: &'a Cell,
    pub batch: &'a Batch,
    pub outcome: &'a Outcome,
    /// The cell's instances in `batch`.
    pub instances: &'a [usize],
    pub summary: &'a Summary,
}

/// What a finished sweep's assembly gives: `cells.csv` as written (read by the caller from
/// here, under the folder's lock, rather than from the folder, which another command may be
/// rewriting by then) and the printed table.
#[derive(Clone, Debug, Default)]
pub struct Assembled {
    pub cells_csv: Vec<u8>,
    pub table: String,
}

pub struct Store {
    folder: Folder,
    /// The runs recorded so far, from an earlier manifest.
    runs: Vec<Value>,
    started: String,
    /// The files the manifest vouches for: the parts verified when the store opened, and this
    /// run's.
    files: Files,
}

fn now() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}

fn sweep_err(place: &Path, reason: String) -> Error {
    Error::Sweep {
        place: place.display().to_string(),
        reason,
    }
}

fn shard_json(shard: Option<Shard>) -> Value {
    match shard {
        Some(s) => json!({ "index": s.index, "count": s.count }),
        None => Value::Null,
    }
}

/// The two parts of a cell, by their names in the folder.
fn part_names(cell: usize) -> [String; 2] {
    [
        format!("cells/{cell:06}.cells.csv"),
        format!("cells/{cell:06}.trials.csv"),
    ]
}

/// The cells both of whose parts `files` lists.
fn cells_in(files: &Files) -> Vec<usize> {
    let mut cells: Vec<usize> = files
        .keys()
        .filter_map(|n| {
            n.strip_prefix("cells/")?
                .strip_suffix(".cells.csv")?
                .parse()
                .ok()
        })
        .filter(|&c| part_names(c).iter().all(|n| files.contains_key(n)))
        .collect();
    cells.sort_unstable();
    cells
}

/// The parts of `manifest` that still match their hashes; each one that does not is reported
/// on stderr and dropped with its cell's other part, and so is every part the manifest does
/// not list, so that the cell is recomputed.
fn verified_parts(dir: &Path, manifest: &Manifest) -> Files {
    let mut files = Files::new();
    for cell in cells_in(&manifest.files) {
        let names = part_names(cell);
        let failed = names.iter().find_map(|n| {
            manifest.files[n]
                .check(&dir.join(n))
                .err()
                .map(|why| format!("{n} {why}"))
        });
        match failed {
            None => {
                for n in names {
                    let entry = manifest.files[&n].clone();
                    files.insert(n, entry);
                }
            }
            Some(why) => noteln!(
                "amnav sweep: {}: {why}; recomputing cell {cell}",
                dir.display()
            ),
        }
    }
    files
}

/// The cell's leading columns: cell, world, preset, then each axis other than those two.
fn leading(plan: &Plan, cell: &Cell) -> Vec<String> {
    let mut row = vec![
        cell.index.to_string(),
        cell.label.clone(),
        cell.preset.clone(),
    ];
    for (a, v) in plan.axes.iter().zip(&cell.values) {
        if a.key != "world" && a.key != "preset" {
            row.push(v.clone());
        }
    }
    row
}

/// The leading column names of a plan's rows.
fn leading_columns(axes: &[String]) -> Vec<String> {
    let mut cols = vec!["cell".to_string(), "world".into(), "preset".into()];
    cols.extend(
        axes.iter()
            .filter(|k| *k != "world" && *k != "preset")
            .cloned(),
    );
    cols
}

fn csv_text(rows: &[Vec<String>]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for row in rows {
        w.write_record(row).map_err(|e| Error::Write {
            path: "a sweep's rows".into(),
            source: std::io::Error::other(e),
        })?;
    }
    w.into_inner().map_err(|e| Error::Write {
        path: "a sweep's rows".into(),
        source: std::io::Error::other(e.to_string()),
    })
}

impl Store {
    /// Claims the folder of a sweep (or starts one): refuses a folder of another definition or
    /// shard unless `force`, and keeps the finished cells whose parts still verify.
    pub fn open(dir: &Path, plan: &Plan, shard: Option<Shard>, force: bool) -> Result<Store> {
        let mut folder = Folder::claim(
            dir,
            &Claim {
                kind: Kind::Sweep,
                identity: vec![
                    ("definition", plan.definition_json()),
                    ("shard", shard_json(shard)),
                ],
                force,
                allowed: &[],
            },
        )?;
        // A sweep writes its parts in place: what --force replaces goes first.
        folder.clear_replaced()?;
        let (runs, mut files) = match &folder.previous {
            Some(m) => (
                m.get("runs")
                    .and_then(Value::as_array)
                    .cloned()
                    .unwrap_or_default(),
                verified_parts(dir, m),
            ),
            None => (Vec::new(), Files::new()),
        };
        // The pictures an earlier run of this definition drew stay listed while they verify,
        // so that a later --force removes them with the rest.
        if let Some(m) = &folder.previous {
            for (name, entry) in &m.files {
                if name.ends_with(".png") && entry.check(&dir.join(name)).is_ok() {
                    files.insert(name.clone(), entry.clone());
                }
            }
        }
        // The assembled files are rewritten once every cell is done; until then there are none,
        // so that an interrupted sweep has no summary that looks final. The manifest stops
        // saying `complete` (and listing them) before they go.
        let assembled = [CELLS_CSV, TRIALS_CSV];
        let previous = folder.previous_files();
        let listed = folder
            .previous
            .as_ref()
            .filter(|m| m.complete() || assembled.iter().any(|n| previous.contains_key(*n)))
            .map(|m| m.doc.clone());
        if let Some(fields) = listed {
            folder.write_manifest(&fields, WRITING, &files)?;
        }
        // Unlisted ones too: a sweep that wrote them and then could not write its manifest (a
        // full disk) left them, and they are not this definition's.
        for name in assembled {
            let path = dir.join(name);
            if let Err(source) = std::fs::remove_file(&path) {
                if source.kind() != std::io::ErrorKind::NotFound {
                    return Err(Error::Write { path, source });
                }
            }
        }
        Ok(Store {
            folder,
            runs,
            started: now(),
            files,
        })
    }

    /// The cells done, verified.
    pub fn finished_cells(&self) -> Vec<usize> {
        cells_in(&self.files)
    }

    /// Writes the manifest, with this run's entry: `result` is `None` while it runs. The folder
    /// is complete once `result` says every cell is finished and the assembled files are
    /// listed.
    pub fn write_manifest(
        &mut self,
        plan: &Plan,
        backend: &Backend,
        result: Option<Value>,
    ) -> Result<()> {
        let mut run = json!({
            "started": self.started,
            "ended": Value::Null,
            "backend": backend.info().json(),
        });
        let mut finished = false;
        if let Some(Value::Object(fields)) = result {
            run["ended"] = json!(now());
            for (k, v) in fields {
                if k == "finished" {
                    finished = v == json!(true);
                }
                run[k] = v;
            }
        }
        let mut runs = self.runs.clone();
        runs.push(run);
        let mut fields = Map::new();
        fields.insert(
            "axes".into(),
            json!(plan.axes.iter().map(|a| a.key.clone()).collect::<Vec<_>>()),
        );
        fields.insert("world_files".into(), json!(plan.world_names));
        fields.insert("cells".into(), plan.cells_json());
        fields.insert("runs".into(), json!(runs));
        let pending = runs.last().is_some_and(|r| r.get("pictures").is_some());
        let state = if finished && !pending {
            COMPLETE
        } else {
            WRITING
        };
        self.folder.write_manifest(&fields, state, &self.files)
    }

    /// Writes the manifest once the run has ended, with its `result`; a finished sweep says
    /// `complete` unless pictures are still to come (`then_render`).
    pub fn write_manifest_final(
        &mut self,
        plan: &Plan,
        backend: &Backend,
        then_render: bool,
        mut result: Value,
    ) -> Result<()> {
        if then_render && result["finished"] == json!(true) {
            result["pictures"] = json!("to be drawn");
        }
        self.write_manifest(plan, backend, Some(result))
    }

    /// Writes one finished cell's parts; they count once the manifest records them.
    pub fn write_cell(&mut self, r: &CellResult) -> Result<()> {
        let lead = leading(r.plan, r.cell);
        let seeds = r.plan.instances_per_cell();
        // Each row goes straight into the part's file: a cell may hold millions.
        let [cells_name, trials_name] = part_names(r.cell.index);
        let entry = self.folder.write_file_with(&trials_name, |w| {
            let mut trials = csv::WriterBuilder::new().has_headers(false).from_writer(w);
            let write_err = |e: csv::Error| Error::Write {
                path: trials_name.clone().into(),
                source: std::io::Error::other(e),
            };
            for (k, &i) in r.instances.iter().enumerate() {
                let job = &r.batch.jobs[i];
                for t in 0..r.cell.params.trials as usize {
                    let mut row = lead.clone();
                    row.extend(record_fields(
                        r.cell.index * seeds + k,
                        job.seed,
                        t,
                        r.outcome.record(i, t),
                    ));
                    trials.write_record(&row).map_err(write_err)?;
                }
            }
            trials.flush().map_err(|e| write_err(e.into()))
        })?;
        self.files.insert(trials_name, entry);
        let imp = &r.summary.improvement;
        let cells: Vec<Vec<String>> = r
            .summary
            .trials
            .iter()
            .map(|t| {
                let (lo, hi) = wilson(t.reached, t.instances).unzip();
                let mut row = lead.clone();
                row.extend([
                    t.trial.to_string(),
                    t.instances.to_string(),
                    t.reached.to_string(),
                    format!("{:.6}", t.success_rate),
                    opt_fixed(lo, 6),
                    opt_fixed(hi, 6),
                    opt_fixed(t.spl, 6),
                    opt_fixed(t.decisions_median, 1),
                    opt_fixed(t.decisions_p25, 1),
                    opt_fixed(t.decisions_p75, 1),
                    imp.trial.to_string(),
                    opt_fixed(imp.median, 6),
                    opt_fixed(imp.p25, 6),
                    opt_fixed(imp.p75, 6),
                    imp.n.to_string(),
                    format!("{:.6}", t.mean_obstacle_punishments),
                    format!("{:.6}", t.mean_target_punishments),
                    format!("{:.6}", t.mean_stall_punishments),
                    format!("{:.6}", t.mean_collisions),
                    format!("{:.6}", t.mean_retreats),
                ]);
                row
            })
            .collect();
        let entry = self.folder.write_file(&cells_name, &csv_text(&cells)?)?;
        self.files.insert(cells_name, entry);
        Ok(())
    }

    /// Writes `cells.csv` and `trials.csv` of `cells`, every one of which must be done, and
    /// records them; returns what it wrote of them.
    pub fn assemble(&mut self, plan: &Plan, cells: &[usize]) -> Result<Assembled> {
        let dir = self.folder.dir().to_path_buf();
        let sources: Vec<(&Path, &Files, usize)> = cells
            .iter()
            .map(|&c| (dir.as_path(), &self.files, c))
            .collect();
        let axes: Vec<String> = plan.axes.iter().map(|a| a.key.clone()).collect();
        let mut assembled = None;
        let entry = self.folder.write_file_with(TRIALS_CSV, |w| {
            assembled = Some(assemble(&sources, &axes, Some(w))?);
            Ok(())
        })?;
        let (cells_csv, table) = assembled.unwrap_or_default();
        self.files.insert(TRIALS_CSV.into(), entry);
        let entry = self.folder.write_file(CELLS_CSV, &cells_csv)?;
        self.files.insert(CELLS_CSV.into(), entry);
        Ok(Assembled { cells_csv, table })
    }

    /// The table of the finished ones among `cells`, for a sweep that stopped before the end;
    /// nothing is written.
    pub fn partial_table(&self, plan: &Plan, cells: &[usize]) -> Result<String> {
        let done = self.finished_cells();
        let dir = self.folder.dir();
        let sources: Vec<(&Path, &Files, usize)> = cells
            .iter()
            .filter(|c| done.binary_search(c).is_ok())
            .map(|&c| (dir, &self.files, c))
            .collect();
        let axes: Vec<String> = plan.axes.iter().map(|a| a.key.clone()).collect();
        Ok(assemble(&sources, &axes, None)?.1)
    }
}

/// Concatenates the parts of `sources` (folder, its files, cell), in that order, under their
/// headers; each part must still match its hash. Returns `cells.csv` and the printed table of
/// the cells; `trials.csv` goes into `trials` part by part (only one part is in memory at a
/// time), when given.
fn assemble(
    sources: &[(&Path, &Files, usize)],
    axes: &[String],
    mut trials: Option<&mut dyn std::io::Write>,
) -> Result<(Vec<u8>, String)> {
    let lead = leading_columns(axes);
    let header = |rest: &[&str]| {
        let mut cols = lead.clone();
        cols.extend(rest.iter().map(|s| s.to_string()));
        cols
    };
    let cells_header = header(&crate::schema::names(&crate::schema::CELL_SUMMARY));
    let mut cells = csv_text(std::slice::from_ref(&cells_header))?;
    let write_err = |source| Error::Write {
        path: TRIALS_CSV.into(),
        source,
    };
    if let Some(w) = trials.as_mut() {
        let head = csv_text(&[header(&crate::schema::names(crate::schema::record()))])?;
        w.write_all(&head).map_err(write_err)?;
    }
    for (dir, files, cell) in sources {
        let [cells_name, trials_name] = part_names(*cell);
        let part = |name: &str| {
            files
                .get(name)
                .ok_or_else(|| "is not in the manifest".to_string())
                .and_then(|entry| entry.check(&dir.join(name)))
                .map_err(|why| {
                    sweep_err(
                        &dir.join(name),
                        format!("{why}; rerun the sweep to recompute cell {cell}"),
                    )
                })
        };
        cells.extend(part(&cells_name)?);
        match trials.as_mut() {
            Some(w) => w.write_all(&part(&trials_name)?).map_err(write_err)?,
            // Unread, it must still be vouched for.
            None => drop(part(&trials_name)?),
        }
    }
    let table = table(&cells, &cells_header, lead.len())?;
    Ok((cells, table))
}

/// A row of `cells.csv`: its fields as text (the cell's own columns lead it), and its figures.
type CellsRecord = (csv::StringRecord, CellsRow);

/// The last trial's row of each cell of `cells.csv`.
fn last_rows(cells_csv: &[u8]) -> Result<BTreeMap<usize, CellsRecord>> {
    let mut last: BTreeMap<usize, CellsRecord> = BTreeMap::new();
    for (record, row) in read_csv_records::<CellsRow>(Path::new(CELLS_CSV), cells_csv)? {
        if last
            .get(&row.cell)
            .is_none_or(|(_, old)| row.trial > old.trial)
        {
            last.insert(row.cell, (record, row));
        }
    }
    Ok(last)
}

/// The cells best first, by last-trial success and then by median decisions.
fn table(cells_csv: &[u8], header: &[String], lead: usize) -> Result<String> {
    let last = last_rows(cells_csv)?;
    let mut rows: Vec<&CellsRecord> = last.values().collect();
    rows.sort_by(|(_, a), (_, b)| {
        let s = b
            .success_rate
            .unwrap_or(0.0)
            .total_cmp(&a.success_rate.unwrap_or(0.0));
        let m = a
            .decisions_median
            .unwrap_or(f64::INFINITY)
            .total_cmp(&b.decisions_median.unwrap_or(f64::INFINITY));
        s.then(m)
    });
    let names: Vec<String> = header[1..lead].to_vec();
    let widths: Vec<usize> = (1..lead)
        .map(|i| {
            rows.iter()
                .map(|(r, _)| r.get(i).map_or(0, str::len))
                .chain([header[i].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = format!("{:>5}", "cell");
    for (n, w) in names.iter().zip(&widths) {
        out += &format!("  {n:<w$}");
    }
    out += "  success (last trial) [95%]    SPL   decisions median  improvement (n)\n";
    let shown = |v: Option<f64>, text: &dyn Fn(f64) -> String| v.map_or_else(|| "-".into(), text);
    let pct = |v: Option<f64>| shown(v, &|v| format!("{:.1}", 100.0 * v));
    for (r, row) in rows.iter().take(TABLE_ROWS) {
        out += &format!("{:>5}", r.get(0).unwrap_or(""));
        for (i, w) in (1..lead).zip(&widths) {
            out += &format!("  {:<w$}", r.get(i).unwrap_or(""));
        }
        out += &format!(
            "  {:>6}% [{:>5}, {:>5}]  {:>5}   {:>16}  {:>6}% ({})\n",
            pct(row.success_rate),
            pct(row.success_lo95),
            pct(row.success_hi95),
            shown(row.spl, &|v| format!("{v:.3}")),
            shown(row.decisions_median, &|v| format!("{v:.0}")),
            pct(row.improvement_median),
            row.improvement_n,
        );
    }
    if rows.len() > TABLE_ROWS {
        out += &format!(
            "... and {} more cells in cells.csv\n",
            rows.len() - TABLE_ROWS
        );
    }
    Ok(out)
}

/// Refuses no shards, and an output folder that is a shard or lies in one: a shard's lock is
/// taken to read it.
fn check_merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    if dirs.is_empty() {
        return Err(Error::Argument {
            name: "merge".into(),
            reason: "give the shard folders to merge".into(),
        });
    }
    // A shard's lock is taken to read it: the output folder cannot be one of them, or lie in
    // one.
    let target = resolved(out);
    if let Some(dir) = dirs.iter().find(|d| target.starts_with(resolved(d))) {
        return Err(Error::Option {
            name: "out".into(),
            reason: format!(
                "{} {} the shard folder {}: merge into another folder (the one that holds the shards will do)",
                out.display(),
                if target == resolved(dir) { "is" } else { "lies inside" },
                dir.display()
            ),
        });
    }
    Ok(())
}

/// Refuses a merge that misses any of the `count` cells (`owner` maps each cell found to
/// its shard).
fn check_every_cell(out: &Path, count: usize, owner: &BTreeMap<usize, usize>) -> Result<()> {
    let missing: Vec<usize> = (0..count).filter(|c| !owner.contains_key(c)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let shown: Vec<String> = missing.iter().take(10).map(|c| c.to_string()).collect();
    Err(sweep_err(
        out,
        format!(
            "{} of {count} cells are in none of the shards (cells {}{}): run the missing shards first",
            missing.len(),
            shown.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        ),
    ))
}

/// The merged folder's manifest fields beside the definition's: its axes and cells, and the
/// shards it was merged from.
fn merged_fields(
    axes: &[String],
    manifest: &Map<String, Value>,
    shards: &[ShardRead],
) -> Map<String, Value> {
    let mut fields = Map::new();
    fields.insert("axes".into(), json!(axes));
    fields.insert(
        "cells".into(),
        manifest.get("cells").cloned().unwrap_or_default(),
    );
    fields.insert("shard".into(), Value::Null);
    fields.insert(
        "merged_from".into(),
        json!(shards
            .iter()
            .map(|(dir, _, m)| json!({
                "folder": dir.display().to_string(),
                "shard": m.get("shard").cloned().unwrap_or(Value::Null),
                "runs": m.get("runs").cloned().unwrap_or(Value::Null),
            }))
            .collect::<Vec<_>>()),
    );
    fields.insert("merged".into(), json!(now()));
    fields
}

/// See [`super::merge`].
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<Assembled> {
    check_merge(dirs, out)?;
    // The output folder is claimed first, as the first shard's definition's merge: a shard
    // given as the output is refused before any shard is locked.
    let first = Manifest::read(&dirs[0])?
        .ok_or_else(|| sweep_err(&dirs[0], "has no manifest.json: not a sweep folder".into()))?;
    let mut folder = Folder::claim(
        out,
        &Claim {
            kind: Kind::Merge,
            identity: vec![(
                "definition",
                first.get("definition").cloned().unwrap_or_default(),
            )],
            force,
            allowed: dirs,
        },
    )?;
    // Each shard is locked while it is read: a shard still running is waited for.
    let (shards, owner) = read_shards(dirs)?;
    let manifest = shards[0].2.doc.clone();
    let count = manifest
        .get("cells")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    check_every_cell(out, count, &owner)?;
    let axes: Vec<String> = manifest
        .get("axes")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let sources: Vec<(&Path, &Files, usize)> = owner
        .iter()
        .map(|(&c, &s)| (shards[s].0.as_path(), &shards[s].2.files, c))
        .collect();
    let staging = folder.stage()?;
    let mut assembled = None;
    crate::folder::write_atomic_with(&staging.join(TRIALS_CSV), |w| {
        assembled = Some(assemble(&sources, &axes, Some(w))?);
        Ok(())
    })?;
    let (cells_csv, table) = assembled.unwrap_or_default();
    crate::folder::write_atomic(&staging.join(CELLS_CSV), &cells_csv)?;
    folder.commit(&merged_fields(&axes, &manifest, &shards), false)?;
    Ok(Assembled { cells_csv, table })
}

/// A shard folder as merge reads it: its path, its folder (locked) and its manifest.
type ShardRead = (PathBuf, Folder, Manifest);

/// Reads every shard, each locked while it is read, and which shard holds each cell. Refuses a
/// shard given twice, a shard of another sweep and a cell in two shards.
fn read_shards(dirs: &[PathBuf]) -> Result<(Vec<ShardRead>, BTreeMap<usize, usize>)> {
    let mut shards: Vec<ShardRead> = Vec::new();
    let mut owner: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, dir) in dirs.iter().enumerate() {
        let same = |d: &PathBuf| match (std::fs::canonicalize(d), std::fs::canonicalize(dir)) {
            (Ok(a), Ok(b)) => a == b,
            _ => d == dir,
        };
        if let Some(twice) = dirs[..i].iter().find(|d| same(d)) {
            return Err(sweep_err(
                dir,
                format!(
                    "is given twice (as {} too): the shards overlap",
                    twice.display()
                ),
            ));
        }
        let folder = Folder::read(dir, &[Kind::Sweep])?;
        let manifest = folder
            .previous
            .clone()
            .ok_or_else(|| sweep_err(dir, "has no manifest.json: not a sweep folder".into()))?;
        if let Some((first_dir, _, first)) = shards.first() {
            let (here, there) = (manifest.get("definition"), first.get("definition"));
            if here != there {
                return Err(sweep_err(
                    dir,
                    format!(
                        "is a shard of another sweep than {} ({})",
                        first_dir.display(),
                        first_difference(
                            here.unwrap_or(&Value::Null),
                            there.unwrap_or(&Value::Null)
                        )
                    ),
                ));
            }
        }
        for cell in cells_in(&manifest.files) {
            if let Some(other) = owner.insert(cell, shards.len()) {
                return Err(sweep_err(
                    dir,
                    format!(
                        "cell {cell} is in {} too: the shards overlap",
                        shards[other].0.display()
                    ),
                ));
            }
        }
        shards.push((dir.clone(), folder, manifest));
    }
    Ok((shards, owner))
}

/// `path` made absolute with its links resolved, as far as it exists (the rest as given).
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut head = absolute.as_path();
    loop {
        if let Ok(real) = std::fs::canonicalize(head) {
            return rest.iter().rev().fold(real, |p, c| p.join(c));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                head = parent;
            }
            _ => return absolute,
        }
    }
}
