//! The command line: raw arguments become a validated batch before anything runs, then the
//! drivers run it and write their outputs through temporary files.

use amnav::stdout::{count, noteln, say, sayln};
use amnav::{
    check_image_size, embedded, parse_worlds, table, BackendChoice, BenchRequest, Choice,
    CurriculumRequest, EngineSpec, Error, Family, GpuApi, Progress, RunOptions, RunRequest, World,
};
use anyhow::{Context, Result};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

/// The command line's spelling of an option's mark: `⟨image_size⟩` is `--image-size`,
/// `⟨backend gpu⟩` is `--backend gpu`.
pub fn flag(name: &str, value: Option<&str>) -> String {
    let flag = format!("--{}", name.replace('_', "-"));
    match value {
        Some(value) => format!("{flag} {value}"),
        None => flag,
    }
}

use crate::table::{BenchArgs, CheckArgs, RenderArgs, RunArgs, SweepArgs};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "amnav",
    version,
    about = "Batched mobile robots that learn to navigate with an associative memory",
    long_about = "Batched mobile robots that learn to navigate with an associative memory.\n\nWith no command, runs the demo: sparse6, the default preset, 1,000 seeds, 3 trials, into out/demo/."
)]
struct Cli {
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
    Bench(BenchArgs),
    /// Sweep parameters over a grid: every cell x seed as one batch, a summary per cell.
    Sweep(SweepArgs),
    /// Merge the shard folders of one sweep into the outputs of an unsharded run.
    Merge(MergeArgs),
    /// Redraw every picture of a finished run or sweep folder, without running anything.
    Render(RenderArgs),
    /// Run every experiment of the paper, and the ones the engine adds, and write a report.
    Paper(PaperArgs),
    /// List the GPU adapters wgpu finds through each graphics API, a line each.
    Adapters,
    /// Work with world files.
    World {
        #[command(subcommand)]
        command: WorldCommand,
    },
}

#[derive(Subcommand, Debug)]
enum WorldCommand {
    /// Validate a world file, or the worlds A..B of a family file, and print a summary with the
    /// shortest path.
    Check {
        /// A world file or a family file.
        file: PathBuf,
        /// The robot radius the start must clear, in metres.
        #[arg(long, default_value_t = 0.15)]
        radius: f64,
        /// Worlds A..B (A to B-1) of a family file.
        #[arg(long, value_name = "A..B")]
        worlds: Option<String>,
    },
}

#[derive(Args, Debug, Clone)]
struct PaperArgs {
    /// The folder REPORT.md and its figures go to.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
    /// Instances of the learning experiment (section 3); sections 5 and 7 use a tenth.
    #[arg(long, default_value_t = 10_000)]
    seeds: u32,
    #[arg(long, value_parser = choice::<BackendChoice>(), default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// The graphics API to reach the GPU through: auto (WGPU_BACKEND when set, otherwise
    /// Vulkan, Metal or DX12, then OpenGL), vulkan, gl, metal, dx12.
    #[arg(long, value_parser = choice::<GpuApi>(), default_value_t = GpuApi::Auto)]
    gpu_api: GpuApi,
    /// A small version that runs in seconds (for the tests).
    #[arg(long)]
    quick: bool,
    /// Pixels on the long side of each figure.
    #[arg(long, default_value_t = amnav::DEFAULT_IMAGE_SIZE)]
    image_size: u32,
    /// Replace an output folder amnav made for another command or definition (its files only).
    #[arg(long)]
    force: bool,
}

#[derive(Args, Debug, Clone)]
struct MergeArgs {
    /// The shard folders (OUT/shard-I-of-N) of one sweep.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where to write the merged cells.csv, trials.csv and manifest.json (it may hold the
    /// shard folders).
    #[arg(long)]
    out: PathBuf,
    /// Replace an output folder amnav made for another command or definition (its files only).
    #[arg(long)]
    force: bool,
}

/// A clap parser of a [`Choice`]: its names, each with its help, as `--help` lists them.
fn choice<T: Choice>() -> impl TypedValueParser<Value = T> {
    let values = T::CHOICES
        .iter()
        .map(|(_, name, help)| PossibleValue::new(*name).help(*help));
    PossibleValuesParser::new(values).try_map(|name| {
        T::from_choice(&name).ok_or_else(|| format!("`{name}` is not one of the choices"))
    })
}

/// Parses the command line and runs the command; the `amnav` binary prints any error. Output
/// to a closed pipe ends quietly; any other error writing stdout is an error once the command
/// is done.
pub fn run() -> Result<ExitCode> {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return refuse_arguments(e),
    };
    let code = command(cli)?;
    match amnav::stdout::finish() {
        Some(e) => Err(anyhow::anyhow!("cannot write to stdout: {e}")),
        None => Ok(code),
    }
}

/// `amnav adapters`: every GPU adapter found, a line each; exit code 1 when there is none.
fn adapters_command() -> Result<ExitCode> {
    let found = amnav::adapters();
    for a in &found {
        if let amnav::EngineInfo::Gpu {
            adapter,
            driver,
            driver_info,
            api,
            device_type,
        } = a
        {
            sayln!("{api}: {adapter} ({device_type}; {driver}, {driver_info})");
        }
    }
    if found.is_empty() {
        sayln!("no GPU adapter found through Vulkan, Metal, DX12 or OpenGL");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// `amnav paper`: the report, and where it was written.
fn paper_command(args: PaperArgs) -> Result<ExitCode> {
    check_image_size(args.image_size)?;
    if args.seeds == 0 {
        return Err(Error::Option {
            name: "seeds".into(),
            reason: "must be at least 1".into(),
        }
        .into());
    }
    let path = amnav_paper::run(&amnav_paper::Options {
        out: args.out,
        seeds: args.seeds,
        engine: EngineSpec {
            backend: args.backend,
            api: args.gpu_api,
            threads: None,
        },
        quick: args.quick,
        image_size: args.image_size,
        force: args.force,
    })?;
    sayln!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}

fn command(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        None => demo(),
        Some(Command::Run(args)) => {
            // Everything the run does, on its --threads.
            let engine = amnav::engine_spec(&args.given)?;
            engine.install(|| match args.given.text("train_worlds") {
                Some(_) => curriculum_command(&args, &engine),
                None => {
                    let (worlds, family) = load_worlds(
                        world_path(&args.given),
                        args.given.text("worlds"),
                        args.given.count("robots")?,
                    )?;
                    run_command(worlds, family, &args, &engine)
                }
            })?
        }
        Some(Command::Check(args)) => check_command(&args),
        Some(Command::Adapters) => adapters_command(),
        Some(Command::Bench(args)) => {
            amnav::bench(&BenchRequest::from_options(&args.given)?)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Sweep(args)) => sweep_command(&args),
        Some(Command::Render(args)) => render_command(&args),
        Some(Command::Merge(args)) => {
            let merged = amnav::merge_sweeps(&args.dirs, &args.out, args.force)?;
            say!("{}", merged.table);
            sayln!(
                "merged {} shard folders into {}",
                args.dirs.len(),
                args.out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Paper(args)) => paper_command(args),
        Some(Command::World {
            command:
                WorldCommand::Check {
                    file,
                    radius,
                    worlds,
                },
        }) => world_check(&file, radius, worlds.as_deref()),
    }
}

/// Help and the version print as clap prints them; any other argument error becomes one line
/// (its words, and where to look) for the caller to print.
fn refuse_arguments(e: clap::Error) -> Result<ExitCode> {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        // To stdout, as clap prints them; a closed pipe ends quietly, a full disk is an error.
        let printed = e
            .print()
            .and_then(|()| std::io::Write::flush(&mut std::io::stdout()));
        return match printed {
            Err(io) if io.kind() != std::io::ErrorKind::BrokenPipe => {
                Err(anyhow::anyhow!("cannot write to stdout: {io}"))
            }
            _ => Ok(ExitCode::from(e.exit_code() as u8)),
        };
    }
    let text = e.to_string();
    let words: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
        })
        .collect();
    let line = words.join(" ");
    let line = line.strip_prefix("error: ").unwrap_or(&line);
    Err(anyhow::anyhow!("{line} (see amnav --help)"))
}

/// The demo, as the command line it is: the embedded sparse6, the default preset, 1,000
/// seeds, 3 trials, its pictures and animations, tracing the 8 instances whose figures show
/// the one that learned most.
const DEMO: [&str; 14] = [
    "amnav",
    "run",
    "--world",
    "sparse6",
    "--seeds",
    "1000",
    "--trials",
    "3",
    "--trace",
    "8",
    "--render",
    "--animate",
    "--out",
    "out/demo",
];

fn demo() -> Result<ExitCode> {
    let Some(Command::Run(args)) = Cli::try_parse_from(DEMO)?.command else {
        anyhow::bail!("the demo is a run");
    };
    // The embedded world, whatever the working folder holds.
    let world = vec![embedded("sparse6").context("the demo world is missing")?];
    run_command(world, None, &args, &amnav::engine_spec(&args.given)?)
}

/// The `--world` given to `run`.
fn world_path(given: &amnav::options::Given) -> &std::path::Path {
    std::path::Path::new(given.text("world").unwrap_or(""))
}

/// The worlds a `--world` file names: a world file is a family of one (`--worlds 0..1` at most);
/// a family file gives its worlds `--worlds A..B`.
fn load_worlds(
    path: &std::path::Path,
    worlds: Option<&str>,
    robots: Option<u32>,
) -> Result<(Vec<World>, Option<Family>)> {
    let range = worlds.map(parse_worlds).transpose()?;
    // With a range, a name is a shipped family's first.
    let world = match amnav::resolve_as(path, range.is_some())? {
        amnav::Input::World(world) => world,
        amnav::Input::Family(family) => {
            // A family draws the robots it is asked for, each with a path of its own.
            let family = match robots {
                Some(r) => family.with_robots(r)?,
                None => family,
            };
            let range = range.ok_or_else(|| Error::Option {
                name: "worlds".into(),
                reason: format!(
                    "{} is a family: say which of its worlds, as --worlds A..B",
                    path.display()
                ),
            })?;
            let progress = Progress::counting(
                "amnav: drawing worlds",
                (range.end - range.start) as u64,
                "worlds",
            );
            let worlds = family.worlds(range, &|| progress.advance(1, 0))?;
            progress.finish();
            return Ok((worlds.into_iter().map(|g| g.world).collect(), Some(family)));
        }
    };
    if range.as_ref().is_some_and(|r| *r != (0..1)) {
        return Err(Error::Option {
            name: "worlds".into(),
            reason: format!(
                "{} is a world file, a family of one world: only --worlds 0..1",
                path.display()
            ),
        }
        .into());
    }
    Ok((vec![world], None))
}

/// `amnav world check`: one world file, or worlds A..B of a family, with their shortest paths.
fn world_check(file: &std::path::Path, radius: f64, worlds: Option<&str>) -> Result<ExitCode> {
    if !(radius.is_finite() && (0.01..=1.0).contains(&radius)) {
        return Err(Error::Option {
            name: "radius".into(),
            reason: format!("{} is outside 0.01 to 1 m", amnav::number(radius)),
        }
        .into());
    }
    let family = match amnav::resolve_as(file, worlds.is_some())? {
        amnav::Input::Family(family) => family,
        amnav::Input::World(world) => {
            if worlds
                .map(parse_worlds)
                .transpose()?
                .is_some_and(|r| r != (0..1))
            {
                return Err(Error::Option {
                    name: "worlds".into(),
                    reason: format!(
                        "{} is a world file, a family of one world: only --worlds 0..1",
                        file.display()
                    ),
                }
                .into());
            }
            return world_file_check(&world, radius);
        }
    };
    let range = parse_worlds(worlds.unwrap_or("0..100"))?;
    let progress = Progress::counting(
        "amnav world check",
        (range.end - range.start) as u64,
        "worlds",
    );
    let generated = family.worlds(range.clone(), &|| progress.advance(1, 0))?;
    progress.finish();
    family_report(&family, range, &generated);
    Ok(ExitCode::SUCCESS)
}

/// `amnav world check` of one world file: its start for a robot of `radius`, its shortest path
/// and its movers.
fn world_file_check(world: &World, radius: f64) -> Result<ExitCode> {
    world.check_start(radius)?;
    let path = match world.shortest_path(radius, 0.15) {
        Some(l) => format!("shortest path {l:.2} m"),
        None => "no collision-free path from the start to the target".to_string(),
    };
    sayln!("ok: {}; {path} (radius {radius} m)", world.summary());
    for line in world.mover_lines() {
        sayln!("  {line}");
    }
    Ok(ExitCode::SUCCESS)
}

/// What `amnav world check` prints of a family's worlds `range`: the redraws, and the
/// spread of the shortest paths, the obstacles and the movers.
fn family_report(family: &Family, range: std::ops::Range<u32>, generated: &[amnav::Generated]) {
    let redrawn = generated.iter().filter(|g| g.redraws > 0).count();
    let redraws: u32 = generated.iter().map(|g| g.redraws).sum();
    let mut lengths: Vec<f64> = generated.iter().map(|g| g.shortest_path).collect();
    lengths.sort_by(f64::total_cmp);
    let mut obstacles: Vec<f64> = generated
        .iter()
        .map(|g| g.world.shapes.len() as f64)
        .collect();
    obstacles.sort_by(f64::total_cmp);
    let q = |v: &[f64], p: f64| amnav::quantile(v, p).unwrap_or(0.0);
    sayln!(
        "ok: family {}, worlds {}..{}: {} worlds, {redrawn} redrawn ({redraws} {} dropped for having no path for a robot of radius {} m)",
        family.name,
        range.start,
        range.end,
        generated.len(),
        if redraws == 1 { "attempt" } else { "attempts" },
        family.robot_radius
    );
    sayln!(
        "shortest path (m): min {:.2}, p25 {:.2}, median {:.2}, p75 {:.2}, max {:.2}",
        q(&lengths, 0.0),
        q(&lengths, 0.25),
        q(&lengths, 0.5),
        q(&lengths, 0.75),
        q(&lengths, 1.0)
    );
    sayln!(
        "obstacles: min {}, median {}, max {}",
        q(&obstacles, 0.0),
        q(&obstacles, 0.5),
        q(&obstacles, 1.0)
    );
    let mut movers: Vec<f64> = generated
        .iter()
        .map(|g| g.world.movers.len() as f64)
        .collect();
    movers.sort_by(f64::total_cmp);
    if movers.last().is_some_and(|&m| m > 0.0) {
        sayln!(
            "movers (of the obstacles; the shortest paths leave them out): min {}, median {}, max {}",
            q(&movers, 0.0),
            q(&movers, 0.5),
            q(&movers, 1.0)
        );
    }
}

/// The curriculum `run --train-worlds A..B --worlds C..D` asks for, checked before a world is
/// drawn or a seed listed.
fn curriculum_request(args: &RunArgs) -> Result<CurriculumRequest> {
    let path = world_path(&args.given);
    Ok(CurriculumRequest::from_options(&args.given, || {
        CurriculumRequest::family_at(path)
    })?)
}

/// `run --train-worlds A..B --worlds C..D`: training in a family's worlds A..B, one trial
/// each, then evaluation in its held-out worlds C..D.
fn curriculum_command(args: &RunArgs, engine: &EngineSpec) -> Result<ExitCode> {
    let request = curriculum_request(args)?;
    let (train_range, eval_range) = (request.train.clone(), request.eval.clone());
    let drawing = Progress::counting(
        "amnav: drawing worlds",
        (train_range.len() + eval_range.len()) as u64,
        "worlds",
    );
    // Before the first start line: a Ctrl-C the moment it is seen stops the command (drawing
    // or running), not the process.
    let stop = amnav::interrupt::stop_on_ctrl_c("amnav run: stopping; nothing is written");
    let curriculum = match request.draw(&|| drawing.advance(1, 0), &stop) {
        Err(Error::Interrupted) => return Ok(interrupted("amnav run")),
        other => other?,
    };
    drawing.finish();
    let mut folder = request.claim(&curriculum, &args.out, args.force)?;
    let backend = engine.open()?;
    let (train, eval) = (curriculum.train.len(), curriculum.eval.len());
    let progress = std::sync::Arc::new(Progress::start(
        &format!("amnav run, a curriculum ({})", backend.name()),
        (request.seeds.len() * (train + eval)) as u64,
    ));
    let options = RunOptions {
        progress: Some(progress.clone()),
        stop: Some(stop),
        ..RunOptions::default()
    };
    let out = match amnav::run_curriculum(backend.as_ref(), &curriculum, &options) {
        Err(Error::Interrupted) => return Ok(interrupted("amnav run")),
        other => other?,
    };
    progress.finish();
    request.write_into(&curriculum, &out, &mut folder)?;
    let summary = request.summary(&curriculum, &out);
    sayln!(
        "amnav run on {}: trained on worlds {}..{} ({} trial each), then {} trial(s) in held-out worlds {}..{}{}, preset {}, {} seeds",
        request.family.name,
        train_range.start,
        train_range.end,
        1,
        request.eval_trials,
        eval_range.start,
        eval_range.end,
        if request.frozen { ", frozen" } else { ", still learning" },
        request.preset,
        request.seeds.len()
    );
    say!("{}", table(&summary));
    sayln!(
        "{} decisions in {:.2} s on {}; wrote {}",
        out.decisions,
        out.seconds,
        backend.describe(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// What a run stopped by Ctrl-C says and exits with: its folder is as it was before.
fn interrupted(command: &str) -> ExitCode {
    noteln!("{command}: stopped before the batch finished; nothing was written");
    ExitCode::from(130)
}

/// The first line `amnav run` prints: where it ran (a world, or worlds A..B of the family),
/// its preset, seeds and trials, and the parameters set beside the preset.
fn say_run_heading(worlds: &[World], request: &RunRequest, args: &RunArgs) {
    let place = match (worlds.first(), worlds.last()) {
        (Some(first), Some(last)) if worlds.len() > 1 => format!(
            "worlds {}..{} of {}",
            first.index,
            last.index + 1,
            world_path(&args.given).display()
        ),
        _ => worlds[0].name.clone(),
    };
    let params = &request.params;
    sayln!(
        "amnav run on {place}, preset {}, {}, {}{}",
        request.preset,
        count(request.seeds.len() as u64, "seed"),
        count(params.trials as u64, "trial"),
        if params.differences().is_empty() {
            String::new()
        } else {
            format!(" ({})", params.differences().join(", "))
        }
    );
}

fn run_command(
    worlds: Vec<World>,
    family: Option<Family>,
    args: &RunArgs,
    engine: &EngineSpec,
) -> Result<ExitCode> {
    let request = RunRequest::from_options(worlds, family.map(|f| f.text), &args.given)?;
    let robot_count: usize = request.worlds.iter().map(World::robot_count).sum();
    // Bad input (a start too close to an obstacle) is refused before the folder is claimed.
    request.batch().compile()?;
    let mut folder = request.claim(&args.out, args.force)?;
    let backend = engine.open()?;
    // Before the start line: a Ctrl-C the moment it is seen stops the run, not the process.
    let stop = amnav::interrupt::stop_on_ctrl_c("amnav run: stopping; nothing is written");
    let progress = std::sync::Arc::new(Progress::start(
        &format!("amnav run ({})", backend.name()),
        (request.seeds.len() * robot_count) as u64,
    ));
    let run = match request.run(backend.as_ref(), progress.clone(), Some(stop)) {
        Err(Error::Interrupted) => return Ok(interrupted("amnav run")),
        other => other?,
    };
    progress.finish();
    run.write_into(&mut folder)?;
    // The pictures are a step after the folder, drawn into it once it is committed.
    drop(folder);
    let pictures = amnav_render::draw_run(&run, &args.out)?;
    say_run_heading(&run.batch.worlds, &request, args);
    say!("{}", table(&run.summary));
    if request.pictures.is_some() {
        sayln!("drew {pictures} pictures");
    }
    let outcome = &run.outcome;
    sayln!(
        "{} decisions in {:.2} s: {:.2}M decisions/s on {}; wrote {}",
        outcome.decisions,
        outcome.seconds,
        outcome.decisions as f64 / outcome.seconds.max(1e-9) / 1e6,
        backend.describe(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `amnav render DIR`: every picture the folder's data allows, naming those it cannot draw.
fn render_command(args: &RenderArgs) -> Result<ExitCode> {
    let request = amnav::RenderRequest::from_options(&args.given)?;
    let dir = &request.dir;
    let rendered =
        amnav_render::render_folder(dir, request.image_size, request.animation.as_ref())?;
    for (file, why) in &rendered.not_drawn {
        noteln!("amnav render: {file} not drawn: {why}");
    }
    sayln!(
        "drew {} pictures into {}",
        rendered.written.len(),
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Prints a check's report after `prefix` (the API's name, with `--every-api`): whether the
/// paths agreed, or where they first differ, and the GPU's chunks on stderr; whether they
/// agreed.
fn say_check(report: &amnav::CheckReport, prefix: &str) -> bool {
    if let Some(stats) = &report.gpu {
        noteln!(
            "amnav check: GPU ran {} chunk(s), {} dispatches of at most {} steps on {}",
            stats.chunks,
            stats.dispatches,
            stats.steps_per_dispatch,
            report.adapter
        );
    }
    match &report.difference {
        None => sayln!(
            "{prefix}identical: {}, {}",
            count(report.instances as u64, "instance"),
            count(report.trials as u64, "trial")
        ),
        Some(diff) => sayln!("{prefix}{diff}"),
    }
    report.difference.is_none()
}

fn check_command(args: &CheckArgs) -> Result<ExitCode> {
    let given = &args.given;
    let worlds = match given.many("world") {
        [] => None,
        paths => {
            let mut all = Vec::new();
            for path in paths {
                let path = std::path::Path::new(path);
                all.extend(load_worlds(path, given.text("worlds"), given.count("robots")?)?.0);
            }
            Some(all)
        }
    };
    let request = amnav::CheckRequest::from_options(worlds, given)?;
    request.batch()?.compile()?;
    let said = say_check;
    if !given.flag("every_api") {
        let gpu = EngineSpec {
            backend: BackendChoice::Gpu,
            api: request.api,
            threads: None,
        }
        .open()?;
        let report = request.run(gpu.as_ref(), true)?;
        return Ok(if said(&report, "") {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    // Every API with an adapter, one after the other, a line each.
    let mut found = 0;
    let mut all = true;
    let mut cpu = None;
    for api in GpuApi::EACH {
        let Some(gpu) = amnav::Gpu::open_api(api)? else {
            noteln!("amnav check: no {} adapter", api.name());
            continue;
        };
        found += 1;
        if cpu.is_none() {
            // Both halves fit, now that the first adapter is open.
            let batch = request.batch()?;
            request.fits(&batch, Some(gpu.chunk_instances(batch.stride())))?;
            cpu = Some(request.run_on(&amnav::Cpu, true)?);
        }
        let Some(cpu) = &cpu else { continue };
        let report = request.compare(cpu, &gpu, true)?;
        all &= said(&report, &format!("{}: ", api.name()));
    }
    if found == 0 {
        return Err(Error::Option {
            name: "every_api".into(),
            reason: "no GPU adapter was found through any API (install mesa-vulkan-drivers, or libegl1 libegl-mesa0 libgl1-mesa-dri)".into(),
        }
        .into());
    }
    Ok(if all {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn sweep_command(args: &SweepArgs) -> Result<ExitCode> {
    let request = amnav::SweepRequest::from_options(&args.given)?;
    let (plan, shard) = (&request.plan, request.options.shard);
    amnav::interrupt::stop_on_ctrl_c("amnav sweep: stopping; the finished cells are kept");
    let report = amnav::run_sweep(
        plan,
        &amnav::SweepOptions {
            progress: true,
            ..request.options.clone()
        },
    )?;
    sayln!(
        "amnav sweep: {}{} x {}",
        count(report.cells as u64, "cell"),
        shard
            .map(|s| format!(" (shard {}/{} of {})", s.index, s.count, plan.cells.len()))
            .unwrap_or_default(),
        count(plan.definition.seeds as u64, "seed")
    );
    say!("{}", report.table);
    sayln!(
        "{} parts, {} GPU dispatches, {} cells done before; {} decisions in {:.2} s: {:.2}M decisions/s; wrote {}",
        report.parts,
        report.dispatches,
        report.skipped,
        report.decisions,
        report.seconds,
        report.decisions as f64 / report.seconds.max(1e-9) / 1e6,
        report.dir.display()
    );
    if let (Some(size), true) = (request.pictures, report.finished) {
        let rendered = amnav_render::render_folder(&report.dir, size, None)?;
        sayln!("drew {} pictures", rendered.written.len());
    }
    if report.finished {
        Ok(ExitCode::SUCCESS)
    } else {
        noteln!(
            "amnav sweep: stopped before every cell was done; rerun the same command to finish"
        );
        Ok(ExitCode::from(130))
    }
}
