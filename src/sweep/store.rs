//! A sweep's output folder:
//! - `manifest.json`: the definition, the cells, the engine, and each run's backend, times and
//!   speed;
//! - `cells/NNNNNN.trials.csv` and `cells/NNNNNN.cells.csv`: one finished cell's rows, written
//!   through temporary files, the cells file last (its presence marks the cell done);
//! - `cells.csv` and `trials.csv`: those rows in cell order under one header.

use super::{Cell, Plan, Shard};
use crate::backend::Backend;
use crate::batch::{Batch, Outcome};
use crate::error::{Error, Result};
use crate::report::{opt_fixed, record_fields, wilson, write_atomic, Summary, RECORD_COLUMNS};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The columns of `cells.csv` after the cell's own (cell, world, preset, the axes).
pub const SUMMARY_COLUMNS: [&str; 20] = [
    "trial",
    "instances",
    "reached",
    "success_rate",
    "success_lo95",
    "success_hi95",
    "spl",
    "decisions_median",
    "decisions_p25",
    "decisions_p75",
    "improvement_trial",
    "improvement_median",
    "improvement_p25",
    "improvement_p75",
    "improvement_n",
    "mean_obstacle_punishments",
    "mean_target_punishments",
    "mean_stall_punishments",
    "mean_collisions",
    "mean_retreats",
];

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

pub struct Store {
    dir: PathBuf,
    /// The runs recorded so far, from an earlier manifest.
    runs: Vec<Value>,
    started: String,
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

fn read_manifest(dir: &Path) -> Result<Option<Value>> {
    let path = dir.join("manifest.json");
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|source| Error::Read {
        path: path.clone(),
        source,
    })?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| sweep_err(&path, format!("not a sweep manifest: {e}")))
}

/// The first key whose value differs between two JSON objects, in words.
fn first_difference(a: &Value, b: &Value) -> String {
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (k, va) in a {
            match b.get(k) {
                Some(vb) if vb == va => {}
                Some(vb) => return format!("`{k}` is {vb} there, {va} here"),
                None => return format!("`{k}` is missing there"),
            }
        }
        if let Some(k) = b.keys().find(|k| !a.contains_key(*k)) {
            return format!("`{k}` is set there, not here");
        }
    }
    "they differ".into()
}

fn shard_json(shard: Option<Shard>) -> Value {
    match shard {
        Some(s) => json!({ "index": s.index, "count": s.count }),
        None => Value::Null,
    }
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

fn cell_file(dir: &Path, cell: usize, kind: &str) -> PathBuf {
    dir.join("cells").join(format!("{cell:06}.{kind}.csv"))
}

/// The finished cells under `dir`.
fn finished_in(dir: &Path) -> Result<Vec<usize>> {
    let cells = dir.join("cells");
    if !cells.exists() {
        return Ok(Vec::new());
    }
    let entries = std::fs::read_dir(&cells).map_err(|source| Error::Read {
        path: cells.clone(),
        source,
    })?;
    let mut done = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(n) = name.strip_suffix(".cells.csv") {
            if let Ok(i) = n.parse::<usize>() {
                done.push(i);
            }
        }
    }
    done.sort_unstable();
    Ok(done)
}

impl Store {
    /// Opens (or starts) the folder of a sweep; refuses one that holds another definition or
    /// another shard.
    pub fn open(dir: &Path, plan: &Plan, shard: Option<Shard>) -> Result<Store> {
        let mut store = Store {
            dir: dir.to_path_buf(),
            runs: Vec::new(),
            started: now(),
        };
        if let Some(old) = read_manifest(dir)? {
            let here = plan.definition_json();
            let there = old.get("definition").cloned().unwrap_or(Value::Null);
            if there != here {
                return Err(sweep_err(
                    dir,
                    format!(
                        "holds a sweep of another definition ({}); give another --out, or remove the folder to start again",
                        first_difference(&here, &there)
                    ),
                ));
            }
            let old_shard = old.get("shard").cloned().unwrap_or(Value::Null);
            if old_shard != shard_json(shard) {
                return Err(sweep_err(
                    dir,
                    format!(
                        "holds shard {old_shard} of this sweep, not {}",
                        shard_json(shard)
                    ),
                ));
            }
            store.runs = old
                .get("runs")
                .and_then(Value::as_array)
                .cloned()
                .unwrap_or_default();
        } else if !finished_in(dir)?.is_empty() {
            return Err(sweep_err(
                dir,
                "has finished cells but no manifest.json: it was not written by this sweep".into(),
            ));
        }
        Ok(store)
    }

    pub fn finished_cells(&self) -> Result<Vec<usize>> {
        finished_in(&self.dir)
    }

    /// Writes the manifest, with this run's entry: `result` is `None` while it runs.
    pub fn write_manifest(
        &self,
        plan: &Plan,
        shard: Option<Shard>,
        backend: &Backend,
        result: Option<Value>,
    ) -> Result<()> {
        let mut run = json!({
            "started": self.started,
            "ended": Value::Null,
            "backend": backend.info().json(),
        });
        if let Some(Value::Object(fields)) = result {
            run["ended"] = json!(now());
            for (k, v) in fields {
                run[k] = v;
            }
        }
        let mut runs = self.runs.clone();
        runs.push(run);
        let doc = json!({
            "engine": engine_json(),
            "definition": plan.definition_json(),
            "axes": plan.axes.iter().map(|a| a.key.clone()).collect::<Vec<_>>(),
            "cells": plan.cells_json(),
            "shard": shard_json(shard),
            "runs": runs,
        });
        write_json(&self.dir.join("manifest.json"), &doc)
    }

    /// Writes one finished cell's rows.
    pub fn write_cell(&self, r: &CellResult) -> Result<()> {
        let lead = leading(r.plan, r.cell);
        let seeds = r.plan.instances_per_cell();
        let mut trials = Vec::new();
        for (k, &i) in r.instances.iter().enumerate() {
            let job = &r.batch.jobs[i];
            for t in 0..r.cell.params.trials as usize {
                let mut row = lead.clone();
                row.extend(record_fields(
                    r.cell.index * seeds + k,
                    job.seed,
                    t,
                    &r.outcome.records[i * r.outcome.stride + t],
                ));
                trials.push(row);
            }
        }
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
        write_atomic(
            &cell_file(&self.dir, r.cell.index, "trials"),
            &csv_text(&trials)?,
        )?;
        write_atomic(
            &cell_file(&self.dir, r.cell.index, "cells"),
            &csv_text(&cells)?,
        )
    }

    /// Writes `cells.csv` and `trials.csv` of the finished ones among `cells`; returns the
    /// printed table.
    pub fn assemble(&self, plan: &Plan, dir: &Path, cells: &[usize]) -> Result<String> {
        let done = self.finished_cells()?;
        let sources: Vec<(PathBuf, usize)> = cells
            .iter()
            .filter(|c| done.binary_search(c).is_ok())
            .map(|&c| (dir.to_path_buf(), c))
            .collect();
        let axes: Vec<String> = plan.axes.iter().map(|a| a.key.clone()).collect();
        assemble(&sources, &axes, dir)
    }
}

/// The engine's name, version and (when it was built from a git checkout) commit.
pub fn engine_json() -> Value {
    let commit = env!("AMNAV_GIT_COMMIT");
    json!({
        "name": "amnav",
        "version": env!("CARGO_PKG_VERSION"),
        "git_commit": if commit.is_empty() { Value::Null } else { json!(commit) },
    })
}

fn write_json(path: &Path, doc: &Value) -> Result<()> {
    let mut text = serde_json::to_string_pretty(doc).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Concatenates the cell files of `sources` (folder, cell), in that order, under their headers
/// into `out/cells.csv` and `out/trials.csv`; returns the printed table of the cells.
fn assemble(sources: &[(PathBuf, usize)], axes: &[String], out: &Path) -> Result<String> {
    let lead = leading_columns(axes);
    let header = |rest: &[&str]| {
        let mut cols = lead.clone();
        cols.extend(rest.iter().map(|s| s.to_string()));
        cols
    };
    let cells_header = header(&SUMMARY_COLUMNS);
    let mut cells = csv_text(std::slice::from_ref(&cells_header))?;
    let mut trials = csv_text(&[header(&RECORD_COLUMNS)])?;
    for (dir, cell) in sources {
        cells.extend(read_text(&cell_file(dir, *cell, "cells"))?.into_bytes());
        trials.extend(read_text(&cell_file(dir, *cell, "trials"))?.into_bytes());
    }
    write_atomic(&out.join("trials.csv"), &trials)?;
    write_atomic(&out.join("cells.csv"), &cells)?;
    table(&cells, &cells_header, lead.len())
}

/// The cells best first, by last-trial success and then by median decisions.
fn table(cells_csv: &[u8], header: &[String], lead: usize) -> Result<String> {
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or(0);
    let spl = col("spl");
    let (trial, success, lo, hi, median, imp, imp_n) = (
        col("trial"),
        col("success_rate"),
        col("success_lo95"),
        col("success_hi95"),
        col("decisions_median"),
        col("improvement_median"),
        col("improvement_n"),
    );
    let mut reader = csv::ReaderBuilder::new().from_reader(cells_csv);
    // The last trial's row of each cell.
    let mut last: BTreeMap<usize, csv::StringRecord> = BTreeMap::new();
    for row in reader.records() {
        let row = row.map_err(|e| Error::Write {
            path: "cells.csv".into(),
            source: std::io::Error::other(e),
        })?;
        let cell: usize = row.get(0).and_then(|v| v.parse().ok()).unwrap_or(0);
        let t: u32 = row.get(trial).and_then(|v| v.parse().ok()).unwrap_or(0);
        let newer = last
            .get(&cell)
            .and_then(|r| r.get(trial))
            .and_then(|v| v.parse::<u32>().ok())
            .is_none_or(|old| t > old);
        if newer {
            last.insert(cell, row);
        }
    }
    let num = |r: &csv::StringRecord, i: usize| r.get(i).and_then(|v| v.parse::<f64>().ok());
    let mut rows: Vec<&csv::StringRecord> = last.values().collect();
    rows.sort_by(|a, b| {
        let s = num(b, success)
            .unwrap_or(0.0)
            .total_cmp(&num(a, success).unwrap_or(0.0));
        let m = num(a, median)
            .unwrap_or(f64::INFINITY)
            .total_cmp(&num(b, median).unwrap_or(f64::INFINITY));
        s.then(m)
    });
    let names: Vec<String> = header[1..lead].to_vec();
    let widths: Vec<usize> = (1..lead)
        .map(|i| {
            rows.iter()
                .map(|r| r.get(i).map_or(0, str::len))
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
    for r in rows.iter().take(TABLE_ROWS) {
        out += &format!("{:>5}", r.get(0).unwrap_or(""));
        for (i, w) in (1..lead).zip(&widths) {
            out += &format!("  {:<w$}", r.get(i).unwrap_or(""));
        }
        let pct = |i: usize| {
            num(r, i)
                .map(|v| format!("{:.1}", 100.0 * v))
                .unwrap_or_else(|| "-".into())
        };
        out += &format!(
            "  {:>6}% [{:>5}, {:>5}]  {:>5}   {:>16}  {:>6}% ({})\n",
            pct(success),
            pct(lo),
            pct(hi),
            num(r, spl)
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "-".into()),
            num(r, median)
                .map(|v| format!("{v:.0}"))
                .unwrap_or_else(|| "-".into()),
            pct(imp),
            r.get(imp_n).unwrap_or("0"),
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

/// See [`super::merge`].
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String> {
    if dirs.is_empty() {
        return Err(Error::Flag {
            flag: "amnav merge".into(),
            reason: "give the shard folders to merge".into(),
        });
    }
    let mut first: Option<(PathBuf, Value)> = None;
    let mut owner: BTreeMap<usize, PathBuf> = BTreeMap::new();
    let mut shards = Vec::new();
    for dir in dirs {
        let manifest = read_manifest(dir)?
            .ok_or_else(|| sweep_err(dir, "has no manifest.json: not a sweep folder".into()))?;
        match &first {
            None => first = Some((dir.clone(), manifest.clone())),
            Some((first_dir, m)) => {
                if m.get("definition") != manifest.get("definition") {
                    return Err(sweep_err(
                        dir,
                        format!(
                            "is a shard of another sweep than {} ({})",
                            first_dir.display(),
                            first_difference(
                                manifest.get("definition").unwrap_or(&Value::Null),
                                m.get("definition").unwrap_or(&Value::Null)
                            )
                        ),
                    ));
                }
            }
        }
        for cell in finished_in(dir)? {
            if let Some(other) = owner.insert(cell, dir.clone()) {
                return Err(sweep_err(
                    dir,
                    format!(
                        "cell {cell} is in {} too: the shards overlap",
                        other.display()
                    ),
                ));
            }
        }
        shards.push(json!({
            "folder": dir.display().to_string(),
            "shard": manifest.get("shard").cloned().unwrap_or(Value::Null),
            "runs": manifest.get("runs").cloned().unwrap_or(Value::Null),
        }));
    }
    let (_, manifest) = first.unwrap_or_default();
    let count = manifest
        .get("cells")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let missing: Vec<usize> = (0..count).filter(|c| !owner.contains_key(c)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|c| c.to_string()).collect();
        return Err(sweep_err(
            out,
            format!(
                "{} of {count} cells are in none of the shards (cells {}{}): run the missing shards first",
                missing.len(),
                shown.join(", "),
                if missing.len() > 10 { ", ..." } else { "" }
            ),
        ));
    }
    let axes: Vec<String> = manifest
        .get("axes")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let sources: Vec<(PathBuf, usize)> = owner.into_iter().map(|(c, d)| (d, c)).collect();
    let table = assemble(&sources, &axes, out)?;
    let doc = json!({
        "engine": engine_json(),
        "definition": manifest.get("definition"),
        "axes": axes,
        "cells": manifest.get("cells"),
        "shard": Value::Null,
        "merged_from": shards,
        "merged": now(),
    });
    write_json(&out.join("manifest.json"), &doc)?;
    Ok(table)
}
