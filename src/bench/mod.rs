//! `amnav bench`: decisions per second of each backend, with setup, upload and stepping timed
//! apart. The standard rows run whole trials (the default preset, 3 trials of at most 20,000
//! decisions), which is what users run: dense12 at 1,000 and 10,000 seeds, then sparse6,
//! empty, a generated world of 48 obstacles and the forest family. The scaling rows stop every
//! trial at 500 decisions, so that a row of 100,000 instances takes seconds: they show how the
//! rate scales with the instances and the obstacles, not what a user's run makes. The session
//! rows ([`session`]) measure an agent's steps beside the built-in controller's decisions.

mod session;

use crate::backend::{Backend, BackendChoice};
use crate::batch::Batch;
use crate::batch::RunOptions;
use crate::gpu::Gpu;
use crate::model::family::Family;
use crate::model::params::Params;
use crate::model::world::{embedded, World};
use crate::rng::draw;
use crate::stdout::{noteln, sayln};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The forest family, as shipped.
const FOREST: &str = include_str!("../../worlds/families/forest.toml");
/// The scaling rows' many-world row: worlds 0..10,000 of the forest family, one seed each.
const FOREST_WORLDS: u32 = 10_000;
/// The standard rows' many-world row: worlds 0..1,000, one seed each.
const FOREST_WORLDS_WHOLE: u32 = 1_000;
/// The decisions a scaling row stops each trial at.
const SCALING_DECISIONS: u32 = 500;

/// Which rows `amnav bench` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Rows {
    /// Whole trials (at most 20,000 decisions each): the standard workload.
    Standard,
    /// Trials stopped at 500 decisions, up to 100,000 instances.
    Scaling,
    /// Both, standard first.
    All,
    /// An agent's steps in a stepping session of 4,096 environments beside the built-in
    /// controller's decisions, on dense12 and on 1,000 forest worlds.
    Session,
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Which backends to measure: auto measures the CPU and, when there is an adapter, the GPU.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// The graphics API to reach the GPU through: auto (WGPU_BACKEND when set, otherwise
    /// Vulkan, Metal or DX12, then OpenGL), vulkan, gl, metal, dx12.
    #[arg(long, value_enum, default_value_t = crate::gpu::GpuApi::Auto)]
    pub(crate) gpu_api: crate::gpu::GpuApi,
    /// The rows: standard (whole trials), scaling (trials stopped at 500 decisions), all of
    /// those, or session (an agent's steps beside the built-in controller's decisions).
    #[arg(long, value_enum, default_value_t = Rows::All)]
    rows: Rows,
    /// Measure this world only (with --instances, or 10,000 instances), whole trials unless
    /// --max-decisions says otherwise.
    #[arg(long)]
    world: Option<PathBuf>,
    /// Measure this many instances only (on dense12, or on --world).
    #[arg(long)]
    instances: Option<u32>,
    /// Decisions per trial before a timeout, for a --world or --instances row (default: the
    /// preset's 20,000); the default preset's other values are kept.
    #[arg(long)]
    max_decisions: Option<u32>,
    /// Worker threads of the CPU path (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// A deterministic world of `count` circles in the 10 x 10 m arena, clear of the start and
/// the target (the bench's 48-obstacle row).
pub fn generated_world(count: usize) -> World {
    let mut circles = Vec::new();
    let mut k = 0u32;
    while circles.len() < count {
        let u = |c: u32| draw(48, 1, c) as f64 / 4294967296.0;
        let (x, y, r) = (
            0.6 + 8.8 * u(3 * k),
            0.6 + 8.8 * u(3 * k + 1),
            0.15 + 0.25 * u(3 * k + 2),
        );
        k += 1;
        let clear =
            |px: f64, py: f64, gap: f64| ((x - px).powi(2) + (y - py).powi(2)).sqrt() > r + gap;
        if clear(1.0, 1.0, 0.6)
            && clear(9.0, 9.0, 0.4)
            && x - r > 0.0
            && y - r > 0.0
            && x + r < 10.0
            && y + r < 10.0
        {
            circles.push(format!("  {{ x = {x:.3}, y = {y:.3}, r = {r:.3} }},"));
        }
    }
    let text = format!(
        "name = \"generated{count}\"\narena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 1.0, heading = 0.0 }}\ntarget = {{ x = 9.0, y = 9.0 }}\ncircles = [\n{}\n]\n",
        circles.join("\n")
    );
    World::parse(
        &text,
        &format!("generated{count}"),
        &format!("generated{count}"),
    )
    .expect("the generated world is valid")
}

struct Row {
    world: String,
    obstacles: usize,
    instances: u32,
    /// Decisions a trial stops at.
    max_decisions: u32,
}

/// The worlds a row runs: its one world with `instances` seeds, or (`forest*N`) worlds 0..N
/// of the forest family with one seed each.
fn row_batch(worlds: &[World], forest: &[World], row: &Row) -> Batch {
    let params = &Params {
        max_decisions: row.max_decisions,
        ..Params::default()
    };
    match row.world.strip_prefix("forest*") {
        Some(_) => Batch::worlds_and_seeds(
            forest[..row.instances as usize].to_vec(),
            params.clone(),
            &[0],
        ),
        None => {
            let world = worlds
                .iter()
                .find(|w| w.name == row.world)
                .expect("row world");
            Batch::seeds(world.clone(), params.clone(), 0..row.instances)
        }
    }
}

fn measure(backend: &Backend, batch: &Batch) -> Result<(u64, f64, f64)> {
    let compile = Instant::now();
    let compiled = batch.compile()?;
    let prepare = compile.elapsed().as_secs_f64();
    let outcome = backend.run(&compiled, &RunOptions::default())?;
    let upload = prepare + outcome.gpu.as_ref().map_or(0.0, |s| s.upload_seconds);
    Ok((outcome.decisions, upload, outcome.seconds))
}

pub fn bench_command(args: &BenchArgs) -> Result<ExitCode> {
    crate::backend::set_threads(args.threads)?;
    if args.instances == Some(0) {
        return Err(crate::error::Error::Flag {
            flag: "--instances".into(),
            reason: "must be at least 1".into(),
        }
        .into());
    }
    if args.max_decisions == Some(0) {
        return Err(crate::error::Error::Flag {
            flag: "--max-decisions".into(),
            reason: "must be at least 1".into(),
        }
        .into());
    }
    if let Some(m) = args.max_decisions {
        // The parameter's own limits.
        Params::default()
            .set("max_decisions", &m.to_string())
            .map_err(|e| crate::error::Error::Flag {
                flag: "--max-decisions".into(),
                reason: e.to_string(),
            })?;
    }
    if args.rows == Rows::Session {
        if args.world.is_some() || args.instances.is_some() || args.max_decisions.is_some() {
            return Err(crate::error::Error::Flag {
                flag: "--rows session".into(),
                reason: "runs its own rows (4,096 environments on dense12 and on 1,000 forest worlds): drop --world, --instances and --max-decisions".into(),
            }
            .into());
        }
        let family = Family::parse(FOREST, "worlds/families/forest.toml")?;
        noteln!("amnav bench: drawing worlds 0..{FOREST_WORLDS_WHOLE} of the forest family");
        let forest: Vec<World> = family
            .worlds(0..FOREST_WORLDS_WHOLE, &|| ())?
            .into_iter()
            .map(|g| g.world)
            .collect();
        session::rows(args.backend, &forest)?;
        return Ok(ExitCode::SUCCESS);
    }
    let whole = Params::default().max_decisions;
    let mut backends = Vec::new();
    if args.backend != BackendChoice::Gpu {
        backends.push(Box::new(crate::backend::Cpu) as Backend);
    }
    if args.backend != BackendChoice::Cpu {
        let setup = Instant::now();
        match Gpu::open()? {
            Some(gpu) => {
                sayln!(
                    "GPU setup (adapter, device, pipeline): {:.2} s on {}",
                    setup.elapsed().as_secs_f64(),
                    gpu.adapter_name()
                );
                backends.push(Box::new(gpu));
            }
            None if args.backend == BackendChoice::Gpu => {
                return Err(crate::Error::Flag {
                    flag: "--backend gpu".into(),
                    reason: "no GPU adapter was found".into(),
                }
                .into())
            }
            None => sayln!("no GPU adapter found; measuring the CPU path only"),
        }
    }
    let mut worlds: Vec<World> = Vec::new();
    let mut forest: Vec<World> = Vec::new();
    let mut rows = Vec::new();
    let custom = args.world.is_some() || args.instances.is_some();
    if custom {
        let world = match &args.world {
            Some(p) if crate::model::family::is_family(&crate::model::read_input(p)?) => {
                return Err(crate::error::Error::Flag {
                    flag: "--world".into(),
                    reason: format!(
                        "{} is a family file: bench measures one world file (`amnav run --world FAMILY --worlds A..B` runs a family)",
                        p.display()
                    ),
                }
                .into())
            }
            Some(p) => World::load(p)?,
            None => embedded("dense12").expect("dense12 ships"),
        };
        crate::batch::check_memory(
            args.instances.unwrap_or(10_000) as usize,
            Params::default().trials as usize,
            "measure fewer --instances",
        )?;
        rows.push(Row {
            world: world.name.clone(),
            obstacles: world.shapes.len(),
            instances: args.instances.unwrap_or(10_000),
            max_decisions: args.max_decisions.unwrap_or(whole),
        });
        worlds.push(world);
    } else {
        for name in ["dense12", "sparse6", "empty"] {
            worlds.push(embedded(name).expect("shipped world"));
        }
        worlds.push(generated_world(48));
        // The forest family: world 0 with many seeds, and many worlds with one seed each.
        let family = Family::parse(FOREST, "worlds/families/forest.toml")?;
        noteln!("amnav bench: drawing worlds 0..{FOREST_WORLDS} of the forest family");
        forest = family
            .worlds(0..FOREST_WORLDS, &|| ())?
            .into_iter()
            .map(|g| g.world)
            .collect();
        worlds.push(forest[0].clone());
        let obstacles = |n: usize| forest[..n].iter().map(|w| w.shapes.len()).sum::<usize>() / n;
        // (world, instances) of each kind of row, the forest's many worlds last.
        let (plan, many, decisions): (Vec<(&World, u32)>, u32, u32) = match args.rows {
            Rows::Standard | Rows::All => (
                vec![
                    (&worlds[0], 1_000),
                    (&worlds[0], 10_000),
                    (&worlds[1], 1_000),
                    (&worlds[2], 1_000),
                    (&worlds[3], 1_000),
                    (&worlds[4], 1_000),
                ],
                FOREST_WORLDS_WHOLE,
                whole,
            ),
            Rows::Scaling | Rows::Session => (Vec::new(), 0, SCALING_DECISIONS),
        };
        let mut push = |plan: Vec<(&World, u32)>, many: u32, max_decisions: u32| {
            for (w, instances) in plan {
                rows.push(Row {
                    world: w.name.clone(),
                    obstacles: w.shapes.len(),
                    instances,
                    max_decisions,
                });
            }
            if many > 0 {
                rows.push(Row {
                    world: format!("forest*{many}"),
                    obstacles: obstacles(many as usize),
                    instances: many,
                    max_decisions,
                });
            }
        };
        push(plan, many, decisions);
        if args.rows != Rows::Standard {
            push(
                vec![
                    (&worlds[0], 1_000),
                    (&worlds[0], 10_000),
                    (&worlds[0], 100_000),
                    (&worlds[2], 10_000),
                    (&worlds[1], 10_000),
                    (&worlds[3], 10_000),
                    (&worlds[4], 10_000),
                ],
                FOREST_WORLDS,
                SCALING_DECISIONS,
            );
        }
    }
    sayln!(
        "amnav bench: default preset, 3 trials; whole: trials of at most {whole} decisions, scaling: stopped at {SCALING_DECISIONS}; CPU path on {} threads",
        rayon::current_num_threads()
    );
    sayln!(
        "{:<12} {:>9} {:>10} {:>9} {:>8} {:>13} {:>9} {:>9} {:>14}",
        "world",
        "obstacles",
        "instances",
        "trials",
        "backend",
        "decisions",
        "upload s",
        "step s",
        "decisions/s"
    );
    let mut rates = std::collections::HashMap::new();
    for row in &rows {
        let batch = row_batch(&worlds, &forest, row);
        let kind = if row.max_decisions == whole {
            "whole".to_string()
        } else {
            format!("to {}", row.max_decisions)
        };
        for backend in &backends {
            noteln!(
                "amnav bench: {} x {} on {}",
                row.world,
                row.instances,
                backend.name()
            );
            let (decisions, upload, step) = measure(backend, &batch)?;
            let rate = decisions as f64 / step.max(1e-9);
            rates.insert(
                (
                    row.world.clone(),
                    row.instances,
                    row.max_decisions,
                    backend.name(),
                ),
                rate,
            );
            sayln!(
                "{:<12} {:>9} {:>10} {:>9} {:>8} {:>13} {:>9.3} {:>9.3} {:>13.2}M",
                row.world,
                row.obstacles,
                row.instances,
                kind,
                backend.name(),
                decisions,
                upload,
                step,
                rate / 1e6
            );
        }
    }
    for backend in &backends {
        let name = backend.name();
        let one = rates.get(&(
            "forest-0".to_string(),
            FOREST_WORLDS,
            SCALING_DECISIONS,
            name,
        ));
        let many = rates.get(&(
            format!("forest*{FOREST_WORLDS}"),
            FOREST_WORLDS,
            SCALING_DECISIONS,
            name,
        ));
        if let (Some(one), Some(many)) = (one, many) {
            sayln!(
                "{name}: {FOREST_WORLDS} forest worlds of one seed run at {:.2} of one forest world's rate",
                many / one
            );
        }
    }
    for row in &rows {
        if let (Some(cpu), Some(gpu)) = (
            rates.get(&(row.world.clone(), row.instances, row.max_decisions, "cpu")),
            rates.get(&(row.world.clone(), row.instances, row.max_decisions, "gpu")),
        ) {
            sayln!(
                "GPU / CPU on {} x {} ({}): {:.2}",
                row.world,
                row.instances,
                if row.max_decisions == whole {
                    "whole trials".to_string()
                } else {
                    format!("trials to {}", row.max_decisions)
                },
                gpu / cpu
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
