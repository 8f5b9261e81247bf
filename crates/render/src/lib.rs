//! amnav's pictures, drawn from what a run or sweep folder holds: `summary.json`, `world.toml`,
//! the traces and the counts. `amnav run --render` writes and commits its folder, then draws
//! its pictures into it with [`draw_run`], as `amnav render DIR` does ([`render_folder`]), so
//! the two draw the same bytes. This crate sits above the library: nothing
//! below it depends on plotters, png or image.

pub mod animate;
pub mod cells;
pub mod figures;
pub mod heat;

use amnav::pictures::Animation;
use amnav::run_folder::{read_counts, RunSummary};
use amnav::schema::{read_csv, TrialsRow};
use amnav::schema::{COUNTS_BIN, SUMMARY_JSON, SWARM_BIN, TRACES_DIR, TRIALS_CSV, WORLD_TOML};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;
use amnav_engine::stdout::noteln;
use std::path::{Path, PathBuf};

pub use amnav::schema::TraceRow;

/// One trial of `summary.json` over all instances.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRow {
    pub trial: usize,
    pub success_rate: f64,
    pub median: Option<f64>,
    pub p25: Option<f64>,
    pub p75: Option<f64>,
}

impl TrialRow {
    /// Each trial of a summary, as the learning figure draws it.
    pub fn of(trials: &[amnav::report::TrialSummary]) -> Vec<TrialRow> {
        trials
            .iter()
            .map(|t| TrialRow {
                trial: t.trial as usize,
                success_rate: t.success_rate,
                median: t.decisions_median,
                p25: t.decisions_p25,
                p75: t.decisions_p75,
            })
            .collect()
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })
}

fn bad(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Render {
        file: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Reads a trace CSV.
pub fn read_trace(path: &Path) -> Result<Vec<TraceRow>> {
    read_csv(path, &read(path)?)
}

/// Reads a run's `trials.csv`.
fn read_trials(path: &Path) -> Result<Vec<TrialsRow>> {
    read_csv(path, &read(path)?)
}

/// Per instance of `trials.csv`, `1 - decisions_last / decisions_1` when both trials reached
/// the target.
fn improvements(path: &Path) -> Result<std::collections::HashMap<usize, f64>> {
    // (trial 1's decisions if reached, the last trial seen, its decisions if reached)
    let mut seen: std::collections::HashMap<usize, (Option<f64>, u32, Option<f64>)> =
        Default::default();
    for r in read_trials(path)? {
        let reached = r.reached().then_some(r.decisions as f64);
        let e = seen.entry(r.instance).or_insert((None, 0, None));
        if r.trial == 1 {
            e.0 = reached;
        }
        if r.trial >= e.1 {
            e.1 = r.trial;
            e.2 = reached;
        }
    }
    Ok(seen
        .into_iter()
        .filter_map(|(i, (first, last_trial, last))| match (first, last) {
            (Some(a), Some(b)) if last_trial > 1 && a > 0.0 => Some((i, 1.0 - b / a)),
            _ => None,
        })
        .collect())
}

/// A figure of a trace against the decision number: its file, what it shows, the unit, and
/// the quantities drawn.
pub type TraceFigure = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(&'static str, figures::Series)],
);

/// The paper's Figs. 9-12 for one instance: distance, rotational difference, wheel speeds.
pub const TRACE_FIGURES: [TraceFigure; 3] = [
    (
        "distance.png",
        "Distance to the target",
        "m",
        &[("distance", |r: &TraceRow| r.distance)],
    ),
    (
        "direction.png",
        "Rotational difference to the target",
        "degrees",
        &[("rotational difference", |r: &TraceRow| r.rd_deg)],
    ),
    (
        "wheels.png",
        "Wheel speeds",
        "m/s",
        &[
            ("left wheel", |r: &TraceRow| r.v_left),
            ("right wheel", |r: &TraceRow| r.v_right),
        ],
    ),
];

/// What the figures of a run need, read back from its folder.
pub struct RunFolder {
    pub world: World,
    /// The heat map's grid and counts, when the run counted one.
    pub heat: Option<(amnav_engine::batch::HeatSpec, Vec<u32>)>,
    /// The heat map picture's width, as the run chose it.
    pub heat_long: u32,
    /// The contact sheet's tiles and counts, when the run counted one.
    pub contact: Option<(amnav_engine::batch::ContactSpec, Vec<u32>)>,
    pub params: Params,
    pub trials: Vec<TrialRow>,
    /// The pictured instance's index and trace, if any instance was traced: of the traced
    /// instances, the one whose last trial improved most on trial 1 (both reaching the
    /// target), or the first when none did.
    pub trace: Option<(usize, Vec<TraceRow>)>,
    /// A many-world run's contact sheet: each tile's world, the last trial's path of its
    /// traced instance, and whether that trial reached the target.
    pub sheet: Vec<figures::WorldTile>,
    /// The pictures whose data failed its check, each with why.
    pub not_drawn: Vec<(String, String)>,
    /// The swarm the run sampled, if it did (its samples are read only to animate it).
    pub swarm: Option<amnav_engine::batch::SwarmSpec>,
    /// Why the swarm cannot be animated, when its data failed its check.
    pub swarm_damage: Option<String>,
    /// Whether the run ran in many worlds (its swarm is not drawn: the panels show one).
    pub many_worlds: bool,
    /// With several robots in its first world, the traces of the first seed's robots, each
    /// with its robot: instances 0.. of the run, when they were traced.
    pub robots: Vec<(usize, Vec<TraceRow>)>,
}

/// What [`render_folder`] (or a run's `--render`) drew.
#[derive(Clone, Debug, Default)]
pub struct Rendered {
    /// The pictures written.
    pub written: Vec<PathBuf>,
    /// The pictures not drawn, each with why.
    pub not_drawn: Vec<(String, String)>,
}

/// Damaged files (by their name in the folder) and why, from the manifest's check.
pub type Damaged = std::collections::BTreeMap<String, String>;

/// The first damaged file among those `wanted` picks, as a reason.
fn damage(damaged: &Damaged, wanted: impl Fn(&str) -> bool) -> Option<String> {
    damaged
        .iter()
        .find(|(n, _)| wanted(n))
        .map(|(n, why)| format!("{n} {why}"))
}

/// The outcome of each instance's last trial in `trials.csv`: whether it reached the target.
fn last_outcomes(path: &Path) -> Result<std::collections::HashMap<usize, bool>> {
    let mut last: std::collections::HashMap<usize, (u32, bool)> = Default::default();
    for r in read_trials(path)? {
        let e = last.entry(r.instance).or_insert((0, false));
        if r.trial >= e.0 {
            *e = (r.trial, r.reached());
        }
    }
    Ok(last
        .into_iter()
        .map(|(i, (_, reached))| (i, reached))
        .collect())
}

/// The tiles of a many-world run's contact sheet, read from the folder.
fn sheet(dir: &Path, summary: &RunSummary) -> Result<Vec<figures::WorldTile>> {
    let Some(worlds) = &summary.worlds else {
        return Ok(Vec::new());
    };
    if worlds.sheet.is_empty() {
        return Ok(Vec::new());
    }
    let outcomes = last_outcomes(&dir.join(TRIALS_CSV))?;
    worlds
        .sheet
        .iter()
        .map(|tile| {
            // Only a file of the run's own worlds/ folder, as the run names them.
            let plain = tile
                .file
                .strip_prefix("worlds/")
                .and_then(amnav::folder::plain_name)
                .is_some();
            if !plain {
                return Err(bad(
                    &dir.join(SUMMARY_JSON),
                    format!(
                        "names `{}` as a world's file, not one of worlds/",
                        tile.file
                    ),
                ));
            }
            let file = dir.join(&tile.file);
            let world = World::parse(&read(&file)?, &file.display().to_string(), &tile.world)?;
            let trace = dir
                .join(TRACES_DIR)
                .join(format!("instance_{:06}.csv", tile.instance));
            let rows = read_trace(&trace)?;
            let last = rows.iter().map(|r| r.trial).max().unwrap_or(1);
            Ok(figures::WorldTile {
                world,
                path: rows
                    .iter()
                    .filter(|r| r.trial == last)
                    .map(|r| (r.x, r.y))
                    .collect(),
                reached: outcomes.get(&tile.instance).copied().unwrap_or(false),
            })
        })
        .collect()
}

/// The traced instances of a run folder, by index.
fn traced(dir: &Path) -> Vec<(usize, PathBuf)> {
    let mut out: Vec<(usize, PathBuf)> = std::fs::read_dir(dir.join(TRACES_DIR))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let i = name
                .strip_prefix("instance_")?
                .strip_suffix(".csv")?
                .parse()
                .ok()?;
            Some((i, e.path()))
        })
        .collect();
    out.sort();
    out
}

/// The trace the figures draw: of the traced instances of the first world, the one whose
/// decisions improved most over its trials (the first traced, when none did).
fn best_trace(dir: &Path, summary: &RunSummary) -> Result<Option<(usize, Vec<TraceRow>)>> {
    // The paths figure draws world.toml, the first world: only its instances are candidates.
    let first_world = match (&summary.worlds, &summary.seeds) {
        (Some(_), amnav::run_folder::Seeds::Range { count, .. }) => *count,
        (Some(_), amnav::run_folder::Seeds::List(list)) => list.len(),
        (None, _) => usize::MAX,
    };
    let candidates: Vec<(usize, PathBuf)> = traced(dir)
        .into_iter()
        .filter(|(i, _)| *i < first_world)
        .collect();
    let gains = improvements(&dir.join(TRIALS_CSV))?;
    let best = candidates
        .iter()
        .filter_map(|(i, p)| gains.get(i).map(|g| (*g, *i, p)))
        .fold(None, |best: Option<(f64, usize, &PathBuf)>, c| match best {
            Some(b) if b.0 >= c.0 => Some(b),
            _ => Some(c),
        })
        .map(|(_, i, p)| (i, p))
        .or_else(|| candidates.first().map(|(i, p)| (*i, p)));
    match best {
        Some((i, path)) => Ok(Some((i, read_trace(path)?))),
        None => Ok(None),
    }
}

/// A grid and its counts, if there are any.
type Counted<S> = Option<(S, Vec<u32>)>;

/// The heat map's and the contact sheet's grids with their counts, as the summary names
/// them; none when the counts were damaged (saying so in `not_drawn`).
fn grids(
    dir: &Path,
    summary: &RunSummary,
    counts_damage: Option<String>,
    not_drawn: &mut Vec<(String, String)>,
) -> Result<(
    Counted<amnav_engine::batch::HeatSpec>,
    Counted<amnav_engine::batch::ContactSpec>,
)> {
    Ok(match summary.grids() {
        Some(grids) if counts_damage.is_some() => {
            let why = counts_damage.unwrap_or_default();
            not_drawn.push(("heatmap.png".into(), why.clone()));
            if grids.contact.is_some() {
                not_drawn.push(("contact.png".into(), why));
            }
            (None, None)
        }
        Some(grids) => {
            let path = dir.join(COUNTS_BIN);
            let mut counts = read_counts(&path)?;
            if counts.len() < grids.heat.len() {
                return Err(bad(&path, "is shorter than its heat map"));
            }
            let sheet = counts.split_off(grids.heat.len());
            (
                Some((grids.heat, counts)),
                grids.contact.map(|c| (c, sheet)),
            )
        }
        None => (None, None),
    })
}

/// The traces of instances `0..robots` (the first world's robots, its first seed), those that
/// were traced; none unless two were.
fn robot_traces(dir: &Path, robots: usize) -> Result<Vec<(usize, Vec<TraceRow>)>> {
    let mut traces = Vec::new();
    for robot in 0..robots {
        let path = dir.join(amnav::schema::trace_file(robot));
        if path.exists() {
            traces.push((robot, read_trace(&path)?));
        }
    }
    if traces.len() < 2 {
        traces.clear();
    }
    Ok(traces)
}

impl RunFolder {
    /// Reads the folder; the pictures that need a file of `damaged` are left out, and say so.
    pub fn read(dir: &Path, damaged: &Damaged) -> Result<RunFolder> {
        if let Some(why) = damage(damaged, |n| n == SUMMARY_JSON || n == WORLD_TOML) {
            return Err(bad(dir, format!("no picture can be drawn: {why}")));
        }
        let mut not_drawn = Vec::new();
        let trace_damage = damage(damaged, |n| n.starts_with("traces/") || n == TRIALS_CSV);
        if let Some(why) = &trace_damage {
            for file in ["paths.png"]
                .into_iter()
                .chain(TRACE_FIGURES.iter().map(|f| f.0))
            {
                not_drawn.push((file.to_string(), why.clone()));
            }
        }
        let counts_damage = damage(damaged, |n| n == COUNTS_BIN);
        let sheet_damage = trace_damage
            .clone()
            .or_else(|| damage(damaged, |n| n.starts_with("worlds/")));
        let summary_path = dir.join(SUMMARY_JSON);
        let summary = RunSummary::read(&summary_path)?;
        let world_path = dir.join(WORLD_TOML);
        let world = World::parse(
            &read(&world_path)?,
            &world_path.display().to_string(),
            "world",
        )?;
        let params = summary.params(&summary_path)?;
        let trials = TrialRow::of(&summary.trials);
        let sheet = match &sheet_damage {
            Some(why) if summary.worlds.as_ref().is_some_and(|w| !w.sheet.is_empty()) => {
                not_drawn.push(("contact.png".into(), why.clone()));
                Vec::new()
            }
            Some(_) => Vec::new(),
            None => sheet(dir, &summary)?,
        };
        let trace = match trace_damage {
            Some(_) => None,
            None => best_trace(dir, &summary)?,
        };
        let robots = match (&trace_damage, &summary.robots) {
            (None, Some(r)) => {
                robot_traces(dir, r.first().map_or(0, |t| t.success_by_robot.len()))?
            }
            (Some(why), Some(_)) => {
                not_drawn.push(("robots.png".into(), why.clone()));
                Vec::new()
            }
            _ => Vec::new(),
        };
        let heat_long = summary.heatmap.as_ref().map_or(0, |h| h.image_width);
        let (heat, contact) = grids(dir, &summary, counts_damage, &mut not_drawn)?;
        let swarm_damage = damage(damaged, |n| n == SWARM_BIN || n == TRIALS_CSV);
        Ok(RunFolder {
            swarm: summary.grids().and_then(|g| g.swarm),
            swarm_damage,
            many_worlds: summary.worlds.is_some(),
            world,
            heat,
            heat_long,
            contact,
            params,
            trials,
            trace,
            sheet,
            not_drawn,
            robots,
        })
    }

    /// The figures' title: the world and the parameters that differ from the defaults.
    pub fn title(&self) -> String {
        let d = self.params.differences();
        if d.is_empty() {
            format!("{} (default parameters)", self.world.name)
        } else {
            format!("{}: {}", self.world.name, d.join(", "))
        }
    }
}

/// Whether each trial of each of the swarm's instances reached the target, from `trials.csv`:
/// instance `k` of the swarm is the seed `first_seed + k`.
fn swarm_outcomes(path: &Path, spec: &amnav_engine::batch::SwarmSpec) -> Result<Vec<bool>> {
    let mut reached = vec![false; (spec.count * spec.trials) as usize];
    for r in read_trials(path)? {
        let k = r.seed.wrapping_sub(spec.first_seed);
        let t = r.trial.wrapping_sub(1);
        if k < spec.count && t < spec.trials {
            reached[(k * spec.trials + t) as usize] = r.reached();
        }
    }
    Ok(reached)
}

/// Draws every picture of a finished run or sweep folder from its data alone: the folder is
/// locked, its files checked against the manifest, and the pictures whose data fails the check
/// are left out and named. Drawing none is an error.
pub fn render_folder(dir: &Path, long: u32, animation: Option<&Animation>) -> Result<Rendered> {
    use amnav::folder::{Folder, Kind};
    let mut folder = Folder::reopen(dir, &[Kind::Run, Kind::Sweep, Kind::Merge])?;
    let manifest = folder
        .previous
        .clone()
        .ok_or_else(|| bad(dir, "has no manifest"))?;
    let mut damaged: Damaged = manifest
        .problems(dir)
        .into_iter()
        .filter(|(n, _)| !n.ends_with(".png"))
        .collect();
    for name in manifest.unlisted(dir)? {
        damaged.insert(
            name,
            format!(
                "is not listed in {}: nothing vouches for it",
                amnav::schema::MANIFEST_JSON
            ),
        );
    }
    let staging = folder.stage()?;
    let rendered = if manifest.kind == Kind::Run {
        let definition = manifest.get("definition");
        if definition.is_some_and(|d| d.get("curriculum").is_some()) {
            return Err(bad(
                dir,
                "holds a curriculum, whose trials.csv alone draws no picture",
            ));
        }
        if !manifest.complete() {
            return Err(bad(
                dir,
                "is not complete: the run that wrote it was interrupted; rerun it",
            ));
        }
        render_run(dir, &staging, long, animation, &damaged)?
    } else {
        cells::render_sweep(dir, &staging, long, &manifest, &damaged)?
    };
    if rendered.written.is_empty() {
        let why: Vec<String> = rendered
            .not_drawn
            .iter()
            .map(|(f, why)| format!("{f}: {why}"))
            .collect();
        return Err(bad(dir, format!("drew no picture ({})", why.join("; "))));
    }
    let mut fields = manifest.doc.clone();
    for key in ["kind", "engine", "state", "files"] {
        fields.remove(key);
    }
    // A sweep drawn after its last run (`sweep --render`) is complete once they are in.
    if let Some(last) = fields
        .get_mut("runs")
        .and_then(serde_json::Value::as_array_mut)
        .and_then(|runs| runs.last_mut())
    {
        if last.get("pictures").is_some() {
            last["pictures"] = serde_json::json!("drawn");
        }
    }
    folder.commit(&fields, true)?;
    Ok(Rendered {
        written: rendered
            .written
            .iter()
            .filter_map(|p| p.strip_prefix(&staging).ok().map(|n| dir.join(n)))
            .collect(),
        not_drawn: rendered.not_drawn,
    })
}

/// Draws a run's animations into `dir`: the traced instance's trajectory and the swarm, or
/// says why not.
fn animations(
    run: &RunFolder,
    from: &Path,
    dir: &Path,
    animation: &Animation,
    written: &mut Vec<PathBuf>,
    not_drawn: &mut Vec<(String, String)>,
) -> Result<()> {
    let path = dir.join("trajectory.png");
    match &run.trace {
        Some((instance, rows)) => {
            // In a world of several robots, the pictured robot's world mates beside it.
            let mates: Vec<(usize, Vec<TraceRow>)> =
                if run.robots.iter().any(|(r, _)| r == instance) {
                    run.robots
                        .iter()
                        .filter(|(r, _)| r != instance)
                        .cloned()
                        .collect()
                } else {
                    Vec::new()
                };
            animate::trajectory(
                &path,
                &run.world,
                &run.params,
                *instance,
                rows,
                &mates,
                animation,
            )?;
            written.push(path);
        }
        None => {
            // The traces' damage, if they were damaged (paths.png says why), else none.
            let why = not_drawn
                .iter()
                .find(|(f, _)| f == "paths.png")
                .map_or_else(|| "no instance was traced".into(), |(_, why)| why.clone());
            not_drawn.push(("trajectory.png".into(), why));
        }
    }
    let path = dir.join("swarm.png");
    match (run.swarm, &run.swarm_damage) {
        (_, Some(why)) => not_drawn.push(("swarm.png".into(), why.clone())),
        (None, None) => not_drawn.push((
            "swarm.png".into(),
            if run.many_worlds {
                "the swarm pictures one world: a run over many worlds samples none".into()
            } else {
                "the run did not sample its swarm: run it with ⟨animate⟩".into()
            },
        )),
        (Some(spec), None) => {
            swarm_animation(run, from, &path, spec, animation)?;
            written.push(path);
        }
    }
    Ok(())
}

/// Draws `swarm.png` at `path` from the run's samples (`swarm.bin` of `from`, checked against
/// the summary's `spec`) and its trials' outcomes.
fn swarm_animation(
    run: &RunFolder,
    from: &Path,
    path: &Path,
    spec: amnav_engine::batch::SwarmSpec,
    animation: &Animation,
) -> Result<()> {
    let samples = read_counts(&from.join(SWARM_BIN))?;
    if samples.len() != spec.len() {
        return Err(bad(
            &from.join(SWARM_BIN),
            format!(
                "holds {} words, not the {} its summary names",
                samples.len(),
                spec.len()
            ),
        ));
    }
    let reached = swarm_outcomes(&from.join(TRIALS_CSV), &spec)?;
    animate::swarm(
        path,
        &run.world,
        &animate::Swarm {
            spec,
            samples: &samples,
            reached: &reached,
            dt: run.params.dt,
        },
        animation,
    )?;
    Ok(())
}

/// Draws every picture of the run folder `from` into `to` (the same folder, or a staging one);
/// the pictures that need a file of `damaged` are left out.
/// `robots.png`: the first seed's robots of the first world, each in its colour, in the last
/// trial.
fn robots_figure(run: &RunFolder, dir: &Path, title: &str, long: u32) -> Result<PathBuf> {
    let trials = run.trials.len().max(1);
    let path = dir.join("robots.png");
    figures::robots(
        &path,
        &run.world,
        run.params.dt,
        &format!(
            "The first seed's {} robots in trial {trials}, {title}",
            run.robots.len()
        ),
        &run.robots,
        trials,
        long,
    )?;
    Ok(path)
}

/// A run's pictures, when its request asked for them, drawn into its folder `dir` once the
/// run has written and committed it ([`amnav::FinishedRun::save`]): the step after the folder,
/// as [`render_folder`] draws it. Returns how many it drew.
pub fn draw_run(run: &amnav::FinishedRun, dir: &Path) -> Result<usize> {
    match run.request.pictures {
        Some(long) => Ok(render_folder(dir, long, run.request.animation.as_ref())?
            .written
            .len()),
        None => Ok(0),
    }
}

/// The traced instance's figures: its paths, and each quantity over its decisions.
fn trace_figures(
    run: &RunFolder,
    dir: &Path,
    title: &str,
    instance: usize,
    rows: &[TraceRow],
    long: u32,
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let trials = rows.iter().map(|r| r.trial).max().unwrap_or(1);
    let ends: Vec<usize> = if trials > 1 { vec![1, trials] } else { vec![1] };
    let path = dir.join("paths.png");
    figures::paths(
        &path,
        &run.world,
        run.params.dt,
        &format!("Instance {instance}, {title}"),
        rows,
        trials,
        long,
    )?;
    written.push(path);
    for (file, what, unit, quantities) in TRACE_FIGURES {
        let path = dir.join(file);
        figures::over_decisions(
            &path,
            &format!("{what}, instance {instance}, {title}"),
            unit,
            quantities,
            rows,
            &ends,
            long,
        )?;
        written.push(path);
    }
    Ok(())
}

/// A run's pictures from `from` into `to`, leaving out what `damaged` names.
pub fn render_run(
    from: &Path,
    to: &Path,
    long: u32,
    animation: Option<&Animation>,
    damaged: &Damaged,
) -> Result<Rendered> {
    let run = RunFolder::read(from, damaged)?;
    let dir = to;
    let mut written = Vec::new();
    let title = run.title();
    let path = dir.join("learning.png");
    figures::learning(
        &path,
        &format!("Learning over trials, {title}"),
        &run.trials,
        long,
    )?;
    written.push(path);
    if let Some((spec, counts)) = &run.heat {
        let path = dir.join("heatmap.png");
        heat::heatmap(&path, &run.world, spec, counts, run.heat_long)?;
        written.push(path);
    }
    if let Some((spec, counts)) = &run.contact {
        if counts.len() != spec.len() {
            return Err(bad(
                &dir.join(COUNTS_BIN),
                "does not hold the contact sheet its summary names",
            ));
        }
        let path = dir.join("contact.png");
        heat::contact(&path, &run.world, spec, counts)?;
        written.push(path);
    }
    if !run.sheet.is_empty() {
        let path = dir.join("contact.png");
        figures::world_sheet(
            &path,
            &format!(
                "The first {} worlds, a tile each: the last trial of their first seed (green reached, red timed out)",
                run.sheet.len()
            ),
            &run.sheet,
            long,
        )?;
        written.push(path);
    }
    if let Some((instance, rows)) = &run.trace {
        trace_figures(&run, dir, &title, *instance, rows, long, &mut written)?;
    }
    if !run.robots.is_empty() {
        written.push(robots_figure(&run, dir, &title, long)?);
    }
    let mut not_drawn = run.not_drawn.clone();
    if let Some(animation) = animation {
        animations(&run, from, dir, animation, &mut written, &mut not_drawn)?;
    }
    if run.heat.is_some() && run.heat_long != long {
        let files = if run.contact.is_some() {
            "heatmap.png and contact.png"
        } else {
            "heatmap.png"
        };
        noteln!(
            "amnav render: {files} keep the run's {} pixels, the grid their counts were taken on; rerun with ⟨image_size {long}⟩ to change it",
            run.heat_long
        );
    }
    not_drawn.dedup();
    Ok(Rendered { written, not_drawn })
}

#[cfg(test)]
mod tests;
