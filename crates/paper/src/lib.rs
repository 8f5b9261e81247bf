//! `amnav paper`: every experiment of the paper, and the ones a batch engine makes cheap, run
//! in one go and written up as `REPORT.md` with its figures beside it.
//!
//! Each section is a module that runs its batches through [`Context::run`] and returns its
//! markdown. Every number in the report comes from those runs; the only numbers typed in are
//! the paper's own, and they are labelled as such ([`PAPER_FIRST`], [`PAPER_LAST`]).

mod atlas;
mod expert;
mod learning;
mod moving;
mod presets;
mod robots;
mod unknown;

use amnav::folder::{write_atomic, Claim, Folder, Kind};
use amnav_engine::backend::{Backend, EngineSpec};
use amnav_engine::batch::Outcome;
use amnav_engine::batch::RunOptions;
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::{embedded, World, EMBEDDED_WORLDS};
use amnav_engine::progress::Progress;
use amnav_engine::stdout::noteln;
use amnav_kernel::layout::{TraceEntry, TrialRecord, OUTCOME_REACHED};
use amnav_render::TraceRow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The paper's Fig. 8a: decisions of the first trial.
pub const PAPER_FIRST: u32 = 2565;
/// The paper's Fig. 8f: decisions of the sixth trial.
pub const PAPER_LAST: u32 = 1755;

/// What `amnav paper` was asked for.
#[derive(Clone, Debug)]
pub struct Options {
    /// The output folder.
    pub out: PathBuf,
    /// Instances of the learning experiment (section 3).
    pub seeds: u32,
    /// Where it runs: the backend and the graphics API.
    pub engine: EngineSpec,
    /// A small version, for the tests.
    pub quick: bool,
    /// Pixels on the long side of each figure.
    pub image_size: u32,
    /// Replace a folder of another kind or definition, removing amnav's files only.
    pub force: bool,
}

/// How big each experiment is.
#[derive(Clone, Copy, Debug)]
pub struct Scale {
    /// Section 3's instances.
    pub seeds: u32,
    /// Instances per preset and world in sections 5 and 7.
    pub preset_seeds: u32,
    /// Of those, how many the CPU replays to count what the records do not hold.
    pub replay_seeds: u32,
    /// Section 6's bound: a table that has not reached the target by then counts as not
    /// reaching it.
    pub atlas_decisions: u32,
    /// Decisions per trial everywhere else.
    pub max_decisions: u32,
}

impl Scale {
    pub fn of(options: &Options) -> Scale {
        if options.quick {
            Scale {
                seeds: options.seeds.min(40),
                preset_seeds: 8,
                replay_seeds: 4,
                atlas_decisions: 300,
                max_decisions: 4000,
            }
        } else {
            Scale {
                seeds: options.seeds,
                preset_seeds: (options.seeds / 10).clamp(1, 1000),
                replay_seeds: (options.seeds / 50).clamp(1, 200),
                atlas_decisions: Params::default().max_decisions,
                max_decisions: Params::default().max_decisions,
            }
        }
    }
}

/// What every section shares: the backend, the output folder, and the wall-time ledger.
pub struct Context {
    pub backend: Backend,
    pub out: PathBuf,
    pub scale: Scale,
    pub long: u32,
    /// (what ran, instances, decisions, seconds), in order.
    pub runs: Vec<(String, usize, u64, f64)>,
}

impl Context {
    /// Runs a batch on the chosen backend with progress on stderr, tracing `trace` and keeping
    /// the final states when `keep`.
    pub fn run(
        &mut self,
        label: &str,
        compiled: &amnav_engine::batch::Compiled,
        trace: &[usize],
        keep: bool,
    ) -> Result<Outcome> {
        let start = Instant::now();
        let progress = std::sync::Arc::new(Progress::start(
            &format!("amnav paper: {label} ({})", self.backend.name()),
            compiled.instances.len() as u64,
        ));
        let options = RunOptions {
            trace: trace.to_vec(),
            keep_states: keep,
            heat: None,
            progress: Some(progress.clone()),
            stop: None,
        };
        let outcome = self.backend.run(compiled, &options)?;
        progress.finish();
        self.runs.push((
            label.to_string(),
            compiled.instances.len(),
            outcome.decisions,
            start.elapsed().as_secs_f64(),
        ));
        Ok(outcome)
    }

    /// Writes a trace as `data/NAME.csv` and reads it back as the figures' rows.
    pub fn trace_rows(
        &self,
        name: &str,
        params: &Params,
        entries: &[TraceEntry],
    ) -> Result<Vec<TraceRow>> {
        let path = self.out.join("data").join(format!("{name}.csv"));
        write_atomic(&path, &amnav::report::trace_csv(params, entries))?;
        amnav_render::read_trace(&path)
    }

    /// The path of figure `name` in the output folder.
    pub fn figure(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }
}

/// A shipped world by name.
pub fn world(name: &str) -> Result<World> {
    embedded(name).ok_or_else(|| Error::Paper {
        section: "worlds".into(),
        reason: format!("the shipped world `{name}` is missing"),
    })
}

/// Every shipped world that stands still, in the order the engine lists them: the paper's
/// worlds have no movers (its section on moving worlds draws its own).
pub fn worlds() -> Result<Vec<World>> {
    let all: Result<Vec<World>> = EMBEDDED_WORLDS.iter().map(|(n, _)| world(n)).collect();
    Ok(all?.into_iter().filter(|w| w.movers.is_empty()).collect())
}

/// A preset with `max_decisions` and `trials` set, and then `sets` (KEY=VALUE).
pub fn params(preset: Preset, max_decisions: u32, trials: u32, sets: &[&str]) -> Result<Params> {
    let bound = format!("max_decisions={max_decisions}");
    let sets: Vec<&str> = std::iter::once(bound.as_str())
        .chain(sets.iter().copied())
        .collect();
    Params::build(preset, Some(trials), &sets)
}

/// A markdown table.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("| {} |\n|", header.join(" | "));
    for _ in header {
        s += "---|";
    }
    s.push('\n');
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

/// A share as a percentage with one decimal.
pub fn percent(k: usize, n: usize) -> String {
    if n == 0 {
        "n/a".into()
    } else {
        format!("{:.1}%", 100.0 * k as f64 / n as f64)
    }
}

/// An optional number with `decimals` decimals, or a dash.
pub fn num(v: Option<f64>, decimals: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.decimals$}"))
}

/// "reached" or "timeout".
pub fn outcome_word(r: &TrialRecord) -> &'static str {
    if r.outcome == OUTCOME_REACHED {
        "reached"
    } else {
        "timeout"
    }
}

/// A markdown image line for a figure in the output folder.
pub fn image(alt: &str, path: &Path) -> String {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    format!("![{alt}]({name})\n")
}

/// What decides a report's contents, for its folder's manifest.
fn definition(options: &Options) -> serde_json::Value {
    serde_json::json!({
        "seeds": options.seeds,
        "quick": options.quick,
        "image_size": options.image_size,
    })
}

/// Runs every section into a staging folder and moves the report and its figures into the
/// output folder at once; returns the report's path.
pub fn run(options: &Options) -> Result<PathBuf> {
    let started = Instant::now();
    let scale = Scale::of(options);
    let mut folder = Folder::claim(
        &options.out,
        &Claim {
            kind: Kind::Paper,
            identity: vec![("definition", definition(options))],
            force: options.force,
            allowed: &[],
        },
    )?;
    let staging = folder.stage()?;
    let backend = options.engine.open()?;
    amnav_render::figures::register_font()?;
    let mut ctx = Context {
        backend,
        out: staging.clone(),
        scale,
        long: options.image_size,
        runs: Vec::new(),
    };
    noteln!(
        "amnav paper: started, {} seeds{}, into {}",
        scale.seeds,
        if options.quick { " (quick)" } else { "" },
        options.out.display()
    );
    let experts = expert::run(&mut ctx)?;
    let schedule = learning::run(&mut ctx)?;
    let compared = presets::run(&mut ctx)?;
    let atlas = atlas::run(&mut ctx, &experts, &schedule)?;
    let unknown = unknown::run(&mut ctx, atlas.best_everywhere)?;
    let moving = moving::run(&mut ctx)?;
    let robots = robots::run(&mut ctx)?;
    let seconds = started.elapsed().as_secs_f64();
    let sections = Sections {
        experts,
        schedule,
        compared,
        atlas,
        unknown,
        moving,
        robots,
    };
    let doc = report(options, &ctx, seconds, &sections);
    write_atomic(&staging.join("REPORT.md"), doc.as_bytes())?;
    folder.commit(&serde_json::Map::new(), false)?;
    let path = options.out.join("REPORT.md");
    let runs_decisions: u64 = ctx.runs.iter().map(|r| r.2).sum();
    noteln!(
        "amnav paper: done in {seconds:.1} s, {runs_decisions} decisions; wrote {}",
        path.display()
    );
    Ok(path)
}

/// What each section found.
struct Sections {
    experts: expert::Findings,
    schedule: learning::Findings,
    compared: presets::Findings,
    atlas: atlas::Findings,
    unknown: unknown::Findings,
    moving: moving::Findings,
    robots: robots::Findings,
}

/// REPORT.md: the run, the findings in brief, each section, the differences from the paper,
/// the choices made, and the batches with their wall time.
fn report(options: &Options, ctx: &Context, seconds: f64, sections: &Sections) -> String {
    let Sections {
        experts,
        schedule,
        compared,
        atlas,
        unknown,
        moving,
        robots,
    } = sections;
    let mut doc = String::new();
    let _ = writeln!(
        doc,
        "# amnav reproduces \"Automatic navigation of mobile robots in unknown environments\"\n"
    );
    let _ = writeln!(
        doc,
        "Motlagh, Nakhaeinia, Tang, Karasfi and Khaksar (Neural Computing and Applications, 2014) \
         taught a simulated differential-drive robot with three sonars to reach a target among \
         unknown obstacles: an associative memory maps sensed situations to wheel actions, and \
         punishments, rewards and retreats correct it. They ran one robot at a time in one \
         simulator (MobotSim). This report reruns every experiment of the paper on the amnav \
         engine, many instances at once, and adds what a batch engine makes cheap. Every number \
         below was produced by the run that wrote this file, except the paper's own figures, \
         which are marked as the paper's.\n"
    );
    let _ = writeln!(doc, "## The run\n");
    doc += &table(&["", ""], &run_rows(options, ctx, seconds));
    doc.push('\n');
    doc += &summary_points(&[
        schedule.headline.clone(),
        compared.headline[..1].to_vec(),
        atlas.headline.clone(),
        compared.headline[1..].to_vec(),
        unknown.headline.clone(),
        moving.headline.clone(),
        robots.headline.clone(),
    ]);
    doc += &experts.markdown;
    doc += &schedule.markdown;
    doc += &compared.markdown;
    doc += &atlas.markdown;
    doc += &compared.trap_markdown;
    doc += &unknown.markdown;
    doc += &moving.markdown;
    doc += &robots.markdown;
    doc += "## Where the results differ from the paper's\n\n";
    for line in experts
        .differences
        .iter()
        .chain(&schedule.differences)
        .chain(&compared.differences)
    {
        let _ = writeln!(doc, "- {line}");
    }
    doc.push('\n');
    doc += &choices();
    doc += "## Batches and wall time\n\n";
    doc += &batches_table(ctx);
    doc
}

/// The run's table: the engine, commit, backend, command, seeds, decisions and wall time.
fn run_rows(options: &Options, ctx: &Context, seconds: f64) -> Vec<Vec<String>> {
    let scale = ctx.scale;
    let runs_decisions: u64 = ctx.runs.iter().map(|r| r.2).sum();
    vec![
        vec!["engine".into(), format!("amnav {}", env!("CARGO_PKG_VERSION"))],
        vec!["git commit".into(), amnav::folder::GIT_COMMIT.to_string()],
        vec!["backend".into(), ctx.backend.describe()],
        vec![
            "command".into(),
            // The report's own line: a shell command, not a message.
            format!(
                "`amnav paper --seeds {}{}`", // a shell command, not a message
                options.seeds,
                if options.quick { " --quick" } else { "" } // a shell command, not a message
            ),
        ],
        vec![
            "seeds".into(),
            format!(
                "0..{} in section 3; 0..{} per preset and world in sections 5 and 7 (of which 0..{} replayed on the CPU for the evidence of section 5); the fixed memories of sections 1, 2 and 6 draw no random numbers",
                scale.seeds - 1,
                scale.preset_seeds - 1,
                scale.replay_seeds - 1
            ),
        ],
        vec![
            "decisions".into(),
            format!(
                "{runs_decisions} in {} batches; at most {} per trial{}",
                ctx.runs.len(),
                scale.max_decisions,
                if scale.atlas_decisions == scale.max_decisions {
                    String::new()
                } else {
                    format!(" ({} in section 6)", scale.atlas_decisions)
                }
            ),
        ],
        vec!["wall time".into(), format!("{seconds:.1} s")],
        vec![
            "data".into(),
            "`data/*.csv`: every path drawn, a row per decision (not kept with the committed copy of this report)".into(),
        ],
    ]
}

/// The batches the report ran, with their instances, decisions, seconds and rate.
fn batches_table(ctx: &Context) -> String {
    let rows: Vec<Vec<String>> = ctx
        .runs
        .iter()
        .map(|(what, n, d, s)| {
            vec![
                what.clone(),
                n.to_string(),
                d.to_string(),
                format!("{s:.1}"),
                format!("{:.2}", *d as f64 / s.max(1e-9) / 1e6),
            ]
        })
        .collect();
    table(
        &[
            "batch",
            "instances",
            "decisions",
            "seconds",
            "M decisions/s",
        ],
        &rows,
    )
}

/// The headline findings, in a few lines at the top.
fn summary_points(lines: &[Vec<String>]) -> String {
    let mut s = String::from("## Findings in brief\n\n");
    for line in lines.iter().flatten() {
        let _ = writeln!(s, "- {line}");
    }
    s.push('\n');
    s
}

/// A parameter's value in `params`, as text.
fn g(params: &Params, k: &str) -> String {
    params.get(k).unwrap_or_default()
}

/// The choices of the robot, its sonars and its memory: defaults `d`, the `paper` preset `p`.
fn model_choices(d: &Params, p: &Params) -> Vec<Vec<String>> {
    vec![
        vec![
            "Robot geometry and speeds (Robot)".into(),
            "not given".into(),
            format!(
                "radius {} m, wheel base {} m, wheel speeds {} m/s (high) and {} m/s (low), one decision = {} s of motion",
                g(d, "radius"), g(d, "wheel_base"), g(d, "v_high"), g(d, "v_low"), g(d, "dt")
            ),
        ],
        vec![
            "Sonar cones (Sonar)".into(),
            "three sonars, range 0.4 m".into(),
            format!(
                "at +60, 0 and -60 degrees, cones of {} degrees sampled by {} rays, range {} m",
                g(d, "cone"), g(d, "rays"), g(d, "sensor_range")
            ),
        ],
        vec![
            "Several sensors firing (Situations and actions)".into(),
            "recall generalises".into(),
            "recall uses the full vector; learning corrects the slot of the nearest firing sensor (ties front, left, right)".into(),
        ],
        vec![
            "A zero output sum (Associative memory)".into(),
            "not discussed".into(),
            format!("tie rule `{}`: +1", g(d, "tie")),
        ],
        vec![
            "Memorisation (Associative memory)".into(),
            "replace the slot's action and rebuild W".into(),
            format!(
                "`paper`: `{}`, literally; default: `{}`, which corrects W until it recalls the new action",
                g(p, "memory"), g(d, "memory")
            ),
        ],
    ]
}

/// The choices of a trial's rules, the numbers and the worlds, as [`model_choices`].
fn trial_choices(d: &Params, p: &Params) -> Vec<Vec<String>> {
    vec![
        vec![
            "Retreat (One trial)".into(),
            "back to \"the previous position\"; a sensitivity to punishment".into(),
            format!(
                "`paper`: undo {} move; default: walk back {} m",
                g(p, "retreat_steps"), g(d, "retreat_distance")
            ),
        ],
        vec![
            "Target punishment (One trial)".into(),
            "punish moving away from or turning away from the target".into(),
            format!(
                "progress = distance gained + {} m/rad x turn gained; punished below {} x v_high x dt (`paper`: below 0)",
                g(d, "k_dir"), g(d, "eta")
            ),
        ],
        vec![
            "Limit cycles (One trial)".into(),
            "the robot \"does not realize\" them".into(),
            format!(
                "default: a stall punishment after {} decisions without {} m of progress; `paper`: off",
                g(d, "stall_decisions"), g(d, "stall_progress")
            ),
        ],
        vec![
            "When the target is known (One trial)".into(),
            "hidden until the first punishment in Fig. 8a".into(),
            format!("`paper`: `{}`; default: `{}`", g(p, "reveal"), g(d, "reveal")),
        ],
        vec![
            "Numbers (Determinism and number format)".into(),
            "floating point in MobotSim".into(),
            format!(
                "fixed point (lengths in 2^-{} m, headings in 2^-32 turn), so that the CPU and GPU paths agree bit for bit",
                amnav_kernel::fixed::LEN_ONE.trailing_zeros()
            ),
        ],
        vec![
            "Environment".into(),
            "one MobotSim scene, not published as data".into(),
            "five shipped worlds; `sparse6` stands in for Fig. 8's scene".into(),
        ],
    ]
}

/// What the paper leaves open and the engine had to choose, with the values this run used.
fn choices() -> String {
    let d = Params::default();
    let p = Params::preset(Preset::Paper);
    let mut s = String::from("## What the paper leaves open, and what the engine chose\n\n");
    s += "The engine's model file (SPEC, kept with the engine's sources) settles every point \
          below; its section names are given in words. Each choice is a parameter; the `paper` \
          preset is the literal reading of the text, and the defaults are a variant that works.\n\n";
    let mut rows = model_choices(&d, &p);
    rows.extend(trial_choices(&d, &p));
    s += &table(&["point", "the paper", "the engine"], &rows);
    s.push('\n');
    s
}
