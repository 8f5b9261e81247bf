//! The command line: raw arguments become a validated batch before anything runs, then the
//! drivers run it and write their outputs through temporary files.

use crate::backend::{Backend, BackendChoice};
use crate::batch::{Batch, Outcome};
use crate::error::Error;
use crate::gpu::Split;
use crate::model::params::{Params, Preset, KEYS};
use crate::model::world::{embedded, World};
use crate::progress::Progress;
use crate::report::{summarise, table, trace_csv, trials_csv, write_atomic, Summary};
use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "amnav",
    version,
    about = "Batched mobile robots that learn to navigate with an associative memory",
    long_about = "Batched mobile robots that learn to navigate with an associative memory.\n\nWith no command, runs the demo: sparse6, the default preset, 1,000 seeds, 3 trials, into out/demo/."
)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a batch of seeds in one world and write trials.csv and summary.json.
    Run(RunArgs),
    /// Run the same batch on the CPU and the GPU and compare every record and final state.
    Check(CheckArgs),
    /// Measure decisions per second on each backend.
    Bench(crate::bench::BenchArgs),
    /// Sweep parameters over a grid: every cell x seed as one batch, a summary per cell.
    Sweep(SweepArgs),
    /// Merge the shard folders of one sweep into the outputs of an unsharded run.
    Merge(MergeArgs),
    /// Redraw every picture of a finished run or sweep folder, without running anything.
    Render {
        /// The run folder (holding summary.json) or sweep folder (holding manifest.json).
        dir: PathBuf,
        /// Pixels on the long side of each picture.
        #[arg(long, default_value_t = crate::render::DEFAULT_IMAGE_SIZE)]
        image_size: u32,
    },
    /// Run every experiment of the paper, and the ones the engine adds, and write a report.
    Paper(PaperArgs),
    /// Work with world files.
    World {
        #[command(subcommand)]
        command: WorldCommand,
    },
}

#[derive(Subcommand, Debug)]
enum WorldCommand {
    /// Validate a world file and print a one-line summary.
    Check {
        file: PathBuf,
        /// The robot radius the start must clear, in metres.
        #[arg(long, default_value_t = 0.15)]
        radius: f64,
    },
}

#[derive(Args, Debug, Clone)]
pub struct PaperArgs {
    /// The folder REPORT.md and its figures go to.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
    /// Instances of the learning experiment (section 3); sections 5 and 7 use a tenth.
    #[arg(long, default_value_t = 10_000)]
    seeds: u32,
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// A small version that runs in seconds (for the tests).
    #[arg(long)]
    quick: bool,
    /// Pixels on the long side of each figure.
    #[arg(long, default_value_t = crate::render::DEFAULT_IMAGE_SIZE)]
    image_size: u32,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// The world file.
    #[arg(long)]
    world: PathBuf,
    /// The preset, applied before every --set.
    #[arg(long, default_value = "default")]
    preset: String,
    /// Set a parameter, as KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Run seeds 0..N-1.
    #[arg(long, conflicts_with = "seed")]
    seeds: Option<u32>,
    /// Run the single seed S.
    #[arg(long)]
    seed: Option<u32>,
    /// Trials per instance (the same as --set trials=N).
    #[arg(long)]
    trials: Option<u32>,
    /// The output folder.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Write the trajectories of the first K instances to OUT/traces/.
    #[arg(long, default_value_t = 0, value_name = "K")]
    trace: usize,
    /// Where to run: a GPU adapter if there is one (auto), the CPU path, or the GPU.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Worker threads of the CPU path (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Draw the run's pictures into OUT/ (tracing the first instance for them).
    #[arg(long)]
    render: bool,
    /// Pixels on the long side of each picture.
    #[arg(long, default_value_t = crate::render::DEFAULT_IMAGE_SIZE)]
    image_size: u32,
}

#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    /// World files (repeatable; default: every shipped world).
    #[arg(long = "world")]
    worlds: Vec<PathBuf>,
    /// Seeds 0..N-1 for each world and preset.
    #[arg(long, default_value_t = 100)]
    seeds: u32,
    /// Presets (repeatable; default: all three).
    #[arg(long = "preset")]
    presets: Vec<String>,
    /// Trials per instance.
    #[arg(long)]
    trials: Option<u32>,
    /// Set a parameter for every preset, as KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// The sweep file (TOML: world, preset, grid, set, seeds, trials); the flags override it.
    file: Option<PathBuf>,
    /// A world file or shipped world name (repeatable: several make a `world` axis).
    #[arg(long = "world")]
    worlds: Vec<String>,
    /// The preset of every cell, applied before every --set [default: default].
    #[arg(long)]
    preset: Option<String>,
    /// A swept key: KEY=a,b,c (a list, or words), or KEY=LO:HI:STEP (inclusive); any
    /// parameter, `world` or `preset` (repeatable; one replaces the file's of the same key).
    #[arg(long = "grid", value_name = "KEY=SPEC")]
    grid: Vec<String>,
    /// Set a parameter in every cell, as KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Seeds 0..N-1 in every cell [default: 100].
    #[arg(long)]
    seeds: Option<u32>,
    /// Trials per instance (the same as --set trials=N).
    #[arg(long)]
    trials: Option<u32>,
    /// Where to run: a GPU adapter if there is one (auto), the CPU path, or the GPU.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// The output folder; a rerun into it skips the finished cells.
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// Run only the cells whose index is I modulo N, into OUT/shard-I-of-N/.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Instances per part, each part's results written as it completes (default: the GPU's
    /// memory budget, or 1,024 on the CPU).
    #[arg(long, value_name = "N")]
    chunk: Option<usize>,
    /// Worker threads of the CPU path (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Draw the cells' pictures (cells_success.png, cells_decisions.png) into the folder.
    #[arg(long)]
    render: bool,
    /// Pixels on the long side of each picture.
    #[arg(long, default_value_t = crate::render::DEFAULT_IMAGE_SIZE)]
    image_size: u32,
}

#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// The shard folders (OUT/shard-I-of-N) of one sweep.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where to write the merged cells.csv, trials.csv and manifest.json.
    #[arg(long)]
    out: PathBuf,
}

/// Parses the arguments and runs the command. Errors are for the caller to print.
pub fn run() -> Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        None => demo(),
        Some(Command::Run(args)) => {
            let world = World::load(&args.world)?;
            run_command(world, &args)
        }
        Some(Command::Check(args)) => check_command(&args),
        Some(Command::Bench(args)) => crate::bench::bench_command(&args),
        Some(Command::Sweep(args)) => sweep_command(&args),
        Some(Command::Render { dir, image_size }) => {
            check_image_size(image_size)?;
            let written = crate::render::render_folder(&dir, image_size)?;
            println!("drew {} pictures into {}", written.len(), dir.display());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Merge(args)) => {
            let table = crate::sweep::merge(&args.dirs, &args.out)?;
            print!("{table}");
            println!(
                "merged {} shard folders into {}",
                args.dirs.len(),
                args.out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Paper(args)) => {
            check_image_size(args.image_size)?;
            if args.seeds == 0 {
                return Err(Error::Flag {
                    flag: "--seeds".into(),
                    reason: "must be at least 1".into(),
                }
                .into());
            }
            let path = crate::paper::run(&crate::paper::Options {
                out: args.out,
                seeds: args.seeds,
                backend: args.backend,
                quick: args.quick,
                image_size: args.image_size,
            })?;
            println!("wrote {}", path.display());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::World {
            command: WorldCommand::Check { file, radius },
        }) => {
            let world = World::load(&file)?;
            world.check_start(radius)?;
            println!("ok: {}", world.summary());
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn demo() -> Result<ExitCode> {
    let world = embedded("sparse6").context("the demo world is missing")?;
    let args = RunArgs {
        world: PathBuf::from("worlds/sparse6.toml"),
        preset: "default".into(),
        set: vec![],
        seeds: Some(1000),
        seed: None,
        trials: Some(3),
        out: PathBuf::from("out/demo"),
        // The figures show the traced instance that learned most.
        trace: 8,
        backend: BackendChoice::Auto,
        threads: None,
        render: true,
        image_size: crate::render::DEFAULT_IMAGE_SIZE,
    };
    run_command(world, &args)
}

fn check_image_size(size: u32) -> crate::Result<()> {
    if !(200..=8000).contains(&size) {
        return Err(Error::Flag {
            flag: "--image-size".into(),
            reason: format!("{size} is outside 200 to 8000 pixels"),
        });
    }
    Ok(())
}

/// The parameters of a run: the preset, then --trials, then each --set in order.
pub fn build_params(preset: &str, trials: Option<u32>, sets: &[String]) -> crate::Result<Params> {
    let mut params = Params::preset(Preset::parse(preset)?);
    if let Some(t) = trials {
        params.set("trials", &t.to_string())?;
    }
    for pair in sets {
        params.set_pair(pair)?;
    }
    params.validate()?;
    Ok(params)
}

/// Sizes the CPU path's thread pool, once per process.
pub fn set_threads(threads: Option<usize>) -> Result<()> {
    if let Some(threads) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("--threads: cannot start the thread pool")?;
    }
    Ok(())
}

fn run_command(world: World, args: &RunArgs) -> Result<ExitCode> {
    let params = build_params(&args.preset, args.trials, &args.set)?;
    let seeds: Vec<u32> = match (args.seeds, args.seed) {
        (_, Some(s)) => vec![s],
        (Some(0), _) => {
            return Err(Error::Flag {
                flag: "--seeds".into(),
                reason: "must be at least 1".into(),
            }
            .into())
        }
        (Some(n), _) => (0..n).collect(),
        (None, None) => (0..1000).collect(),
    };
    set_threads(args.threads)?;
    if args.render {
        check_image_size(args.image_size)?;
    }
    let batch = Batch::seeds(world, params.clone(), seeds.iter().copied());
    let compiled = batch.compile()?;
    let backend = Backend::open(args.backend)?;
    // The pictures need the first instance's trace.
    let traced = if args.render {
        args.trace.max(1)
    } else {
        args.trace
    };
    let trace: Vec<usize> = (0..traced.min(seeds.len())).collect();

    let progress = Progress::start(
        &format!("amnav run ({})", backend.name()),
        seeds.len() as u64,
    );
    let heat = args.render.then(|| {
        let world = &batch.worlds[0];
        let contact = crate::cpu::heat::ContactSpec::new(
            &world.header,
            seeds[0],
            seeds.len().min(crate::render::heat::CONTACT_TILES) as u32,
            args.image_size,
        );
        (
            crate::render::heat::spec_for(world, params.trials, args.image_size),
            Some(contact),
        )
    });
    let split = Split {
        heat,
        ..Split::default()
    };
    let (outcome, _) = backend.run(&compiled, &trace, &progress, split)?;
    progress.finish();

    let all: Vec<usize> = (0..seeds.len()).collect();
    let summary = summarise(&outcome.records, outcome.stride, &all, params.trials);
    write_run(
        &args.out,
        &RunOutputs {
            batch: &batch,
            preset: &args.preset,
            seeds: &seeds,
            outcome: &outcome,
            summary: &summary,
            backend: &backend,
            heat: heat.map(|(h, c)| (h, c, args.image_size)),
        },
    )?;
    println!(
        "amnav run on {}, preset {}, {} seeds, {} trials{}",
        batch.worlds[0].name,
        args.preset,
        seeds.len(),
        params.trials,
        if params.differences().is_empty() {
            String::new()
        } else {
            format!(" ({})", params.differences().join(", "))
        }
    );
    print!("{}", table(&summary));
    if args.render {
        let written = crate::render::render_run(&args.out, args.image_size)?;
        println!("drew {} pictures", written.len());
    }
    println!(
        "{} decisions in {:.2} s: {:.2}M decisions/s on {}; wrote {}",
        outcome.decisions,
        outcome.seconds,
        outcome.decisions as f64 / outcome.seconds.max(1e-9) / 1e6,
        backend.describe(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn seeds_json(seeds: &[u32]) -> serde_json::Value {
    let contiguous = seeds.windows(2).all(|w| w[1] == w[0] + 1);
    if contiguous && !seeds.is_empty() {
        json!({ "first": seeds[0], "count": seeds.len() })
    } else {
        json!(seeds)
    }
}

/// Every parameter as JSON, numbers and booleans as such.
pub fn params_json(params: &Params) -> serde_json::Map<String, serde_json::Value> {
    KEYS.iter()
        .map(|k| {
            let text = params.get(k).unwrap_or_default();
            let value = serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .filter(|v| v.is_number() || v.is_boolean())
                .unwrap_or(serde_json::Value::String(text));
            (k.to_string(), value)
        })
        .collect()
}

/// What a run folder records.
struct RunOutputs<'a> {
    batch: &'a Batch,
    preset: &'a str,
    seeds: &'a [u32],
    outcome: &'a Outcome,
    summary: &'a Summary,
    backend: &'a Backend,
    /// The heat map's grid, the contact sheet's, and the picture's width.
    heat: Option<(
        crate::cpu::heat::HeatSpec,
        Option<crate::cpu::heat::ContactSpec>,
        u32,
    )>,
}

/// Writes `trials.csv`, `summary.json`, `world.toml`, the traces and the heat map's counts of a
/// run into `out`.
fn write_run(out: &Path, run: &RunOutputs) -> Result<()> {
    let RunOutputs {
        batch,
        preset,
        seeds,
        outcome,
        summary,
        backend,
        heat,
    } = *run;
    let params = &batch.params[0];
    let world = &batch.worlds[0];
    let doc = json!({
        "engine": { "name": "amnav", "version": env!("CARGO_PKG_VERSION") },
        "backend": backend.json(),
        "world": {
            "name": world.name,
            "source": world.source,
            "obstacles": world.shapes.len(),
        },
        "preset": preset,
        "parameters": params_json(params),
        "seeds": seeds_json(seeds),
        "trials": summary.trials,
        "improvement": summary.improvement,
        "decisions": outcome.decisions,
        "seconds": outcome.seconds,
        "decisions_per_second": outcome.decisions as f64 / outcome.seconds.max(1e-9),
        "heatmap": match heat {
            Some((h, _, image_size)) => json!({
                "width": h.width, "height": h.height, "sx": h.sx, "sy": h.sy, "panels": h.panels,
                "counts": "heatmap_counts.bin",
                "image_width": image_size,
            }),
            None => serde_json::Value::Null,
        },
        "contact": match heat {
            Some((_, Some(c), _)) => json!({
                "first_seed": c.first_seed, "count": c.count, "columns": c.columns,
                "tile": { "width": c.tile.width, "height": c.tile.height, "sx": c.tile.sx, "sy": c.tile.sy },
                "counts": "heatmap_counts.bin, after the heat map's",
            }),
            _ => serde_json::Value::Null,
        },
    });
    if heat.is_some() {
        write_atomic(
            &out.join("heatmap_counts.bin"),
            &crate::render::heat::counts_bytes(&outcome.heat),
        )?;
    }
    write_atomic(&out.join("trials.csv"), &trials_csv(batch, outcome)?)?;
    write_atomic(&out.join("world.toml"), world.text.as_bytes())?;
    let mut text = serde_json::to_string_pretty(&doc)?;
    text.push('\n');
    write_atomic(&out.join("summary.json"), text.as_bytes())?;
    for (&i, entries) in &outcome.traces {
        write_atomic(
            &out.join("traces").join(format!("instance_{i:06}.csv")),
            &trace_csv(params, entries),
        )?;
    }
    Ok(())
}

fn check_command(args: &CheckArgs) -> Result<ExitCode> {
    let worlds: Vec<World> = if args.worlds.is_empty() {
        crate::model::world::EMBEDDED_WORLDS
            .iter()
            .filter_map(|(n, _)| embedded(n))
            .collect()
    } else {
        args.worlds
            .iter()
            .map(|p| World::load(p))
            .collect::<crate::Result<_>>()?
    };
    let presets: Vec<String> = if args.presets.is_empty() {
        Preset::ALL.iter().map(|p| p.name().to_string()).collect()
    } else {
        args.presets.clone()
    };
    let params: Vec<Params> = presets
        .iter()
        .map(|p| build_params(p, args.trials, &args.set))
        .collect::<crate::Result<_>>()?;
    if args.seeds == 0 {
        return Err(Error::Flag {
            flag: "--seeds".into(),
            reason: "must be at least 1".into(),
        }
        .into());
    }
    let batch = Batch::grid(worlds, params, args.seeds);
    let compiled = batch.compile()?;
    let gpu = Backend::open(BackendChoice::Gpu)?;
    let n = batch.jobs.len() as u64;
    let progress = Progress::start("amnav check (cpu)", n);
    let split = Split {
        keep_states: true,
        ..Split::default()
    };
    let (cpu, _) = Backend::Cpu.run(&compiled, &[], &progress, split)?;
    progress.finish();
    let progress = Progress::start("amnav check (gpu)", n);
    let (out, stats) = gpu.run(&compiled, &[], &progress, split)?;
    progress.finish();
    if let Some(stats) = stats {
        eprintln!(
            "amnav check: GPU ran {} chunk(s), {} dispatches of at most {} steps on {}",
            stats.chunks,
            stats.dispatches,
            stats.steps_per_dispatch,
            gpu.describe()
        );
    }
    match crate::report::first_difference(&batch, &cpu, &out, &presets) {
        None => {
            let trials: usize = batch
                .jobs
                .iter()
                .map(|j| batch.params[j.params].trials as usize)
                .sum();
            println!(
                "identical: {} instances, {} trials",
                batch.jobs.len(),
                trials
            );
            Ok(ExitCode::SUCCESS)
        }
        Some(diff) => {
            println!("{diff}");
            Ok(ExitCode::from(1))
        }
    }
}

fn sweep_command(args: &SweepArgs) -> Result<ExitCode> {
    use crate::sweep::{Definition, Options, Overrides, Plan, Shard};
    let flags = Overrides {
        worlds: args.worlds.clone(),
        preset: args.preset.clone(),
        grid: args.grid.clone(),
        sets: args.set.clone(),
        seeds: args.seeds,
        trials: args.trials,
    };
    let definition = Definition::build(args.file.as_deref(), &flags)?;
    let plan = Plan::new(&definition)?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    if args.chunk == Some(0) {
        return Err(Error::Flag {
            flag: "--chunk".into(),
            reason: "must be at least 1".into(),
        }
        .into());
    }
    if args.render {
        check_image_size(args.image_size)?;
    }
    set_threads(args.threads)?;
    crate::sweep::stop_on_ctrl_c();
    let report = crate::sweep::run(
        &plan,
        &Options {
            out: args.out.clone(),
            shard,
            backend: args.backend,
            chunk: args.chunk,
            stop_after: None,
            progress: true,
        },
    )?;
    println!(
        "amnav sweep: {} cells{} x {} seeds",
        report.cells,
        shard
            .map(|s| format!(" (shard {}/{} of {})", s.index, s.count, plan.cells.len()))
            .unwrap_or_default(),
        definition.seeds
    );
    print!("{}", report.table);
    println!(
        "{} parts, {} GPU dispatches, {} cells done before; {} decisions in {:.2} s: {:.2}M decisions/s; wrote {}",
        report.parts,
        report.dispatches,
        report.skipped,
        report.decisions,
        report.seconds,
        report.decisions as f64 / report.seconds.max(1e-9) / 1e6,
        report.dir.display()
    );
    if args.render {
        let written = crate::render::cells::render_sweep(&report.dir, args.image_size)?;
        println!("drew {} pictures", written.len());
    }
    if report.finished {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "amnav sweep: stopped before every cell was done; rerun the same command to finish"
        );
        Ok(ExitCode::from(130))
    }
}
