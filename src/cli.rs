//! The command line: raw arguments become a validated batch before anything runs, then the
//! drivers run it and write their outputs through temporary files.

use crate::batch::{run_cpu, Batch, Outcome};
use crate::error::Error;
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
    /// Worker threads of the CPU path (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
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
        trace: 1,
        threads: None,
    };
    run_command(world, &args)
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
    if let Some(threads) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("--threads: cannot start the thread pool")?;
    }
    let batch = Batch::seeds(world, params.clone(), seeds.iter().copied());
    let compiled = batch.compile()?;
    let trace: Vec<usize> = (0..args.trace.min(seeds.len())).collect();

    let progress = Progress::start("amnav run", seeds.len() as u64);
    let outcome = run_cpu(&compiled, &trace, &progress);
    progress.finish();

    let all: Vec<usize> = (0..seeds.len()).collect();
    let summary = summarise(&outcome.records, outcome.stride, &all, params.trials);
    write_run(&args.out, &batch, &args.preset, &seeds, &outcome, &summary)?;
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
    println!(
        "{} decisions in {:.2} s: {:.2}M decisions/s on the CPU ({} threads); wrote {}",
        outcome.decisions,
        outcome.seconds,
        outcome.decisions as f64 / outcome.seconds.max(1e-9) / 1e6,
        rayon::current_num_threads(),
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

/// Writes `trials.csv`, `summary.json` and the traces of a run into `out`.
fn write_run(
    out: &Path,
    batch: &Batch,
    preset: &str,
    seeds: &[u32],
    outcome: &Outcome,
    summary: &Summary,
) -> Result<()> {
    let params = &batch.params[0];
    let world = &batch.worlds[0];
    let parameters: serde_json::Map<String, serde_json::Value> = KEYS
        .iter()
        .map(|k| {
            let text = params.get(k).unwrap_or_default();
            let value = serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .filter(|v| v.is_number() || v.is_boolean())
                .unwrap_or(serde_json::Value::String(text));
            (k.to_string(), value)
        })
        .collect();
    let doc = json!({
        "engine": { "name": "amnav", "version": env!("CARGO_PKG_VERSION") },
        "backend": { "name": "cpu", "threads": rayon::current_num_threads() },
        "world": {
            "name": world.name,
            "source": world.source,
            "obstacles": world.shapes.len(),
        },
        "preset": preset,
        "parameters": parameters,
        "seeds": seeds_json(seeds),
        "trials": summary.trials,
        "improvement": summary.improvement,
        "decisions": outcome.decisions,
        "seconds": outcome.seconds,
        "decisions_per_second": outcome.decisions as f64 / outcome.seconds.max(1e-9),
    });
    write_atomic(&out.join("trials.csv"), &trials_csv(batch, outcome)?)?;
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
