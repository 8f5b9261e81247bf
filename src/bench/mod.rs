//! `amnav bench`: decisions per second of each backend, with setup, upload and stepping timed
//! apart. The standard rows run whole trials (the default preset, 3 trials of at most 20,000
//! decisions), which is what users run: dense12 at 1,000 and 10,000 seeds, then sparse6,
//! empty, a generated world of 48 obstacles and the forest family. The scaling rows stop every
//! trial at 500 decisions, so that a row of 100,000 instances takes seconds: they show how the
//! rate scales with the instances and the obstacles, not what a user's run makes. The session
//! rows ([`session`]) measure an agent's steps beside the built-in controller's decisions.

mod session;

use crate::options::{field, Field, FieldKind, Given, GPU_API, THREADS};
use crate::Choice;
use amnav_engine::backend::{Backend, BackendChoice, EngineSpec};
use amnav_engine::batch::Batch;
use amnav_engine::batch::RunOptions;
use amnav_engine::gpu::Gpu;
use amnav_engine::model::family::Family;
use amnav_engine::model::params::Params;
use amnav_engine::model::world::{embedded, World};
use amnav_engine::stdout::{noteln, sayln};
use amnav_kernel::rng::draw;
use anyhow::Result;
use std::path::PathBuf;
use std::time::Instant;

/// The forest family, as shipped.
const FOREST: &str = include_str!("../../worlds/families/forest.toml");
/// The scaling rows' many-world row: worlds 0..10,000 of the forest family, one seed each.
const FOREST_WORLDS: u32 = 10_000;
/// The standard rows' many-world row: worlds 0..1,000, one seed each.
const FOREST_WORLDS_WHOLE: u32 = 1_000;
/// The decisions a scaling row stops each trial at.
const SCALING_DECISIONS: u32 = 500;
/// The swarm family, whose worlds the robots' rows run.
const SWARM: &str = include_str!("../../worlds/families/swarm.toml");
/// Worlds of the swarm family the robots' rows run, and the robots of a world in the second.
const SWARM_WORLDS: u32 = 500;
const SWARM_ROBOTS: u32 = 8;

/// Which rows `amnav bench` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    /// The robots' rows of the scaling ones alone: 4,000 robots in 500 swarm worlds, alone
    /// and 8 to a world in lockstep.
    Robots,
}

impl Choice for Rows {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Rows::Standard,
            "standard",
            "Whole trials (at most 20,000 decisions each): the standard workload",
        ),
        (
            Rows::Scaling,
            "scaling",
            "Trials stopped at 500 decisions, up to 100,000 instances",
        ),
        (Rows::All, "all", "Both, standard first"),
        (
            Rows::Session,
            "session",
            "An agent's steps in a stepping session of 4,096 environments beside the built-in controller's decisions, on dense12 and on 1,000 forest worlds",
        ),
        (
            Rows::Robots,
            "robots",
            "The scaling rows' robots alone: 4,000 robots in 500 swarm worlds, one to a world and 8 to a world in lockstep",
        ),
    ];
}

impl std::fmt::Display for Rows {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.choice_name())
    }
}

/// What `amnav bench` measures.
#[derive(Clone, Debug)]
pub struct BenchRequest {
    /// Which backends to measure (`auto` measures the CPU and, when there is an adapter, the
    /// GPU), the graphics API and the CPU's threads.
    pub engine: EngineSpec,
    /// The rows: standard (whole trials), scaling (trials stopped at 500 decisions), all of
    /// those, or session (an agent's steps beside the built-in controller's decisions).
    pub rows: Rows,
    /// Measure this world only (with `instances`, or 10,000 instances), whole trials unless
    /// `max_decisions` says otherwise.
    pub world: Option<PathBuf>,
    /// Measure this many instances only (on dense12, or on `world`).
    pub instances: Option<u32>,
    /// Decisions per trial before a timeout, for a `world` or `instances` row (default: the
    /// preset's 20,000); the default preset's other values are kept.
    pub max_decisions: Option<u32>,
    /// Robots in the `world` or `instances` row's world, which then counts robot decisions:
    /// `instances` is its robots, a world a seed.
    pub robots: Option<u32>,
}

/// The options of `amnav bench` (the command line alone takes them), declared as `run`'s are.
pub const BENCH: [Field; 8] = [
    field("backend", FieldKind::Value, Some("auto"), "Which backends to measure: auto measures the CPU and, when there is an adapter, the GPU").choice::<BackendChoice>(),
    GPU_API,
    field("rows", FieldKind::Value, Some("all"), "The rows: standard (whole trials), scaling (trials stopped at 500 decisions), all of those, or session (an agent's steps beside the built-in controller's decisions)").choice::<Rows>(),
    field("world", FieldKind::Value, None, "Measure this world only (with ⟨instances⟩, or 10,000 instances), whole trials unless ⟨max_decisions⟩ says otherwise"),
    field("instances", FieldKind::Value, None, "Measure this many instances only (on dense12, or on ⟨world⟩)").count(),
    field("max_decisions", FieldKind::Value, None, "Decisions per trial before a timeout, for a ⟨world⟩ or ⟨instances⟩ row (default: the preset's 20,000); the default preset's other values are kept").count(),
    field("robots", FieldKind::Value, None, "R robots in the ⟨world⟩ (or dense12) row's world, side by side: the row counts robot decisions, ⟨instances⟩ robots").count().shown("R"),
    THREADS,
];

impl BenchRequest {
    /// The benchmark the options `given` ask for.
    pub fn from_options(given: &Given) -> amnav_engine::error::Result<BenchRequest> {
        Ok(BenchRequest {
            engine: crate::run::engine_spec(given)?,
            rows: given.choice("rows")?,
            world: given.text("world").map(PathBuf::from),
            instances: given.count("instances")?,
            max_decisions: given.count("max_decisions")?,
            robots: given.count("robots")?,
        })
    }
}

impl Default for BenchRequest {
    fn default() -> Self {
        BenchRequest {
            engine: EngineSpec::default(),
            rows: Rows::All,
            world: None,
            instances: None,
            max_decisions: None,
            robots: None,
        }
    }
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

/// dense12 with every one of its 12 circles moving: each back and forth on 0.8 m from where
/// it stands, in the first of eight directions that keeps it in the arena and clear of the
/// start and the target, at 0.2 to 0.42 m/s from phases spread over the cycle (the bench's
/// mover row, beside dense12 standing still).
pub fn moving_dense12() -> World {
    let still = embedded("dense12").expect("shipped world");
    let mut circles: Vec<String> = Vec::new();
    for (i, shape) in still.shapes.iter().enumerate() {
        let amnav_engine::model::world::Shape::Circle { x, y, r } = *shape else {
            continue;
        };
        let keys = (0..8).find_map(|k| {
            let a = (i as f64 * 2.4) + k as f64 * std::f64::consts::FRAC_PI_4;
            let (x1, y1) = (x + 0.8 * a.cos(), y + 0.8 * a.sin());
            let keys = format!(
                "{{ x = {x}, y = {y}, r = {r}, path = [[{x}, {y}], [{x1:.3}, {y1:.3}]], speed = {:.2}, phase = {:.3} }}",
                0.2 + 0.02 * i as f64,
                i as f64 / 12.0
            );
            let text = format!("arena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 1.0 }}\ntarget = {{ x = 9.0, y = 9.0 }}\ncircles = [ {keys} ]\n");
            let one = World::parse(&text, "one", "one").ok()?;
            one.check_movers(0.3).ok().map(|_| keys)
        });
        circles.push(format!("  {},", keys.expect("a way to move")));
    }
    let text = format!(
        "name = \"dense12-moving\"\narena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 1.0, heading = 0.0 }}\ntarget = {{ x = 9.0, y = 9.0 }}\ncircles = [\n{}\n]\n",
        circles.join("\n")
    );
    World::parse(&text, "dense12-moving", "dense12-moving").expect("the moving world is valid")
}

struct Row {
    world: String,
    obstacles: usize,
    instances: u32,
    /// Decisions a trial stops at.
    max_decisions: u32,
}

impl Row {
    /// Its rate's key on a backend.
    fn key(&self, backend: &'static str) -> RateKey {
        (
            self.world.clone(),
            self.instances,
            self.max_decisions,
            backend,
        )
    }

    /// "whole" for whole trials, otherwise "to N".
    fn kind(&self, whole: u32) -> String {
        if self.max_decisions == whole {
            "whole".to_string()
        } else {
            format!("to {}", self.max_decisions)
        }
    }
}

/// The worlds a row runs: its one world with `instances` seeds, (`forest*N`) worlds 0..N
/// of the forest family with one seed each, or (`swarm-r8`, `swarm-r1`) the swarm family's
/// worlds with their 8 robots and one seed, or with robot 0 alone and 8 seeds: as many robots
/// in the same worlds.
fn row_batch(layout: &Layout, row: &Row) -> Batch {
    let (worlds, forest) = (&layout.worlds, &layout.forest);
    let params = &Params {
        max_decisions: row.max_decisions,
        ..Params::default()
    };
    if let Some(r) = row.world.strip_prefix("swarm-r") {
        let alone = r == "1";
        let worlds: Vec<World> = layout
            .swarm
            .iter()
            .map(|w| if alone { w.as_robot(0) } else { w.clone() })
            .collect();
        let seeds: Vec<u32> = if alone {
            (0..SWARM_ROBOTS).collect()
        } else {
            vec![0]
        };
        return Batch::worlds_and_seeds(worlds, params.clone(), &seeds);
    }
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
            // A world of several robots: as many of them as the row's instances, a seed each.
            let seeds = row.instances.div_ceil(world.robot_count() as u32);
            Batch::seeds(world.clone(), params.clone(), 0..seeds)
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

/// Runs `amnav bench`: checks the request, opens the backends, lays out the rows and prints
/// a line per row and backend, then the ratios between them.
pub fn bench(request: &BenchRequest) -> Result<()> {
    request.engine.install(|| bench_rows(request))?
}

/// [`bench`], on the request's threads.
fn bench_rows(request: &BenchRequest) -> Result<()> {
    check(request)?;
    if request.rows == Rows::Session {
        let forest = forest_worlds(FOREST_WORLDS_WHOLE)?;
        return session::rows(&request.engine, &forest);
    }
    let backends = open_backends(&request.engine)?;
    let layout =
        if request.world.is_some() || request.instances.is_some() || request.robots.is_some() {
            Layout::custom(request)?
        } else {
            Layout::standard(request.rows)?
        };
    let rates = measure_rows(&layout, &backends)?;
    print_ratios(&layout.rows, &backends, &rates);
    Ok(())
}

/// Refuses what no row can measure, naming the option.
fn check(request: &BenchRequest) -> Result<()> {
    let flag = |name: &str, reason: &str| amnav_engine::error::Error::Option {
        name: name.into(),
        reason: reason.into(),
    };
    if request.instances == Some(0) {
        return Err(flag("instances", "must be at least 1").into());
    }
    if request.max_decisions == Some(0) {
        return Err(flag("max_decisions", "must be at least 1").into());
    }
    if let Some(m) = request.max_decisions {
        // The parameter's own limits.
        Params::default()
            .set("max_decisions", &m.to_string())
            .map_err(|e| flag("max_decisions", &e.to_string()))?;
    }
    let custom = request.world.is_some()
        || request.instances.is_some()
        || request.max_decisions.is_some()
        || request.robots.is_some();
    if request.rows == Rows::Session && custom {
        return Err(flag(
            "rows session",
            "runs its own rows (4,096 environments on dense12 and on 1,000 forest worlds): drop ⟨world⟩, ⟨instances⟩ and ⟨max_decisions⟩",
        )
        .into());
    }
    Ok(())
}

/// Worlds 0..`count` of the forest family, as shipped.
fn forest_worlds(count: u32) -> Result<Vec<World>> {
    let family = Family::parse(FOREST, "worlds/families/forest.toml")?;
    noteln!("amnav bench: drawing worlds 0..{count} of the forest family");
    Ok(family
        .worlds(0..count, &|| ())?
        .into_iter()
        .map(|g| g.world)
        .collect())
}

/// The backends a spec measures: the CPU path unless `gpu`, the GPU unless `cpu`.
fn open_backends(engine: &EngineSpec) -> Result<Vec<Backend>> {
    let choice = engine.backend;
    let mut backends = Vec::new();
    if choice != BackendChoice::Gpu {
        backends.push(Box::new(amnav_engine::backend::Cpu) as Backend);
    }
    if choice != BackendChoice::Cpu {
        let setup = Instant::now();
        match Gpu::open_api(engine.api)? {
            Some(gpu) => {
                sayln!(
                    "GPU setup (adapter, device, pipeline): {:.2} s on {}",
                    setup.elapsed().as_secs_f64(),
                    gpu.adapter_name()
                );
                backends.push(Box::new(gpu));
            }
            // What to install, or which --gpu-api to give, in the API's own words.
            None if choice == BackendChoice::Gpu => return Err(engine.no_gpu().into()),
            None => sayln!("no GPU adapter found; measuring the CPU path only"),
        }
    }
    Ok(backends)
}

/// The rows a bench runs and the worlds they draw on.
struct Layout {
    worlds: Vec<World>,
    forest: Vec<World>,
    /// The swarm family's worlds with their robots, for the robots' rows.
    swarm: Vec<World>,
    rows: Vec<Row>,
}

/// Worlds 0..[`SWARM_WORLDS`] of the swarm family, [`SWARM_ROBOTS`] robots each.
fn swarm_worlds() -> Result<Vec<World>> {
    let family = Family::parse(SWARM, "worlds/families/swarm.toml")?.with_robots(SWARM_ROBOTS)?;
    noteln!("amnav bench: drawing worlds 0..{SWARM_WORLDS} of the swarm family, {SWARM_ROBOTS} robots each");
    Ok(family
        .worlds(0..SWARM_WORLDS, &|| ())?
        .into_iter()
        .map(|g| g.world)
        .collect())
}

impl Layout {
    /// One row: `--world` (or dense12) with `--instances` (or 10,000) seeds.
    fn custom(request: &BenchRequest) -> Result<Layout> {
        let world = match &request.world {
            Some(p) => match amnav_engine::model::resolve(p)? {
                amnav_engine::model::Input::World(world) => world,
                amnav_engine::model::Input::Family(_) => {
                    return Err(amnav_engine::error::Error::Option {
                        name: "world".into(),
                        reason: format!(
                            "{} is a family file: bench measures one world file (a run with ⟨world FAMILY⟩ and ⟨worlds A..B⟩ runs a family)",
                            p.display()
                        ),
                    }
                    .into())
                }
            },
            None => embedded("dense12").expect("dense12 ships"),
        };
        let world = amnav_engine::model::robots::with_robots(vec![world], request.robots)?
            .pop()
            .expect("one world");
        let instances = request.instances.unwrap_or(10_000);
        amnav_engine::batch::check_memory(
            instances as usize,
            Params::default().trials as usize,
            "measure fewer ⟨instances⟩",
        )?;
        let rows = vec![Row {
            world: world.name.clone(),
            obstacles: world.shapes.len(),
            instances,
            max_decisions: request
                .max_decisions
                .unwrap_or(Params::default().max_decisions),
        }];
        Ok(Layout {
            worlds: vec![world],
            forest: Vec::new(),
            swarm: Vec::new(),
            rows,
        })
    }

    /// The standard rows (whole trials) and the scaling rows (trials stopped at 500
    /// decisions), as `rows` asks.
    fn standard(which: Rows) -> Result<Layout> {
        if which == Rows::Robots {
            let mut layout = Layout {
                worlds: Vec::new(),
                forest: Vec::new(),
                swarm: swarm_worlds()?,
                rows: Vec::new(),
            };
            layout.push_robots();
            return Ok(layout);
        }
        let mut worlds: Vec<World> = ["dense12", "sparse6", "empty"]
            .iter()
            .map(|name| embedded(name).expect("shipped world"))
            .collect();
        worlds.push(generated_world(48));
        worlds.push(moving_dense12());
        // The forest family: world 0 with many seeds, and many worlds with one seed each.
        let forest = forest_worlds(FOREST_WORLDS)?;
        worlds.push(forest[0].clone());
        let scaling_rows = which != Rows::Standard;
        let mut layout = Layout {
            worlds,
            forest,
            swarm: if scaling_rows {
                swarm_worlds()?
            } else {
                Vec::new()
            },
            rows: Vec::new(),
        };
        let whole = Params::default().max_decisions;
        if matches!(which, Rows::Standard | Rows::All) {
            let standard = [
                (0, 1_000),
                (0, 10_000),
                (1, 1_000),
                (2, 1_000),
                (3, 1_000),
                (5, 1_000),
            ];
            layout.push(&standard, FOREST_WORLDS_WHOLE, whole);
        }
        if scaling_rows {
            let scaling = [
                (0, 1_000),
                (0, 10_000),
                (0, 100_000),
                (4, 10_000),
                (2, 10_000),
                (1, 10_000),
                (3, 10_000),
                (5, 10_000),
            ];
            layout.push(&scaling, FOREST_WORLDS, SCALING_DECISIONS);
        }
        if scaling_rows {
            layout.push_robots();
        }
        Ok(layout)
    }

    /// The robots' rows: the same robots in the same swarm worlds, one to a world and
    /// [`SWARM_ROBOTS`] to a world in lockstep.
    fn push_robots(&mut self) {
        let robots: usize = self.swarm.iter().map(World::robot_count).sum();
        let obstacles =
            self.swarm.iter().map(|w| w.shapes.len()).sum::<usize>() / self.swarm.len().max(1);
        for r in [1, SWARM_ROBOTS] {
            self.rows.push(Row {
                world: format!("swarm-r{r}"),
                obstacles,
                instances: robots as u32,
                max_decisions: SCALING_DECISIONS,
            });
        }
    }

    /// Rows of (world index, instances), then the forest's `many` worlds of one seed each.
    fn push(&mut self, plan: &[(usize, u32)], many: u32, max_decisions: u32) {
        for &(w, instances) in plan {
            let world = &self.worlds[w];
            self.rows.push(Row {
                world: world.name.clone(),
                obstacles: world.shapes.len(),
                instances,
                max_decisions,
            });
        }
        if many > 0 {
            let n = many as usize;
            let obstacles = self.forest[..n]
                .iter()
                .map(|w| w.shapes.len())
                .sum::<usize>()
                / n;
            self.rows.push(Row {
                world: format!("forest*{many}"),
                obstacles,
                instances: many,
                max_decisions,
            });
        }
    }
}

/// A measured rate's key: the row's world, instances and decision cap, and the backend.
type RateKey = (String, u32, u32, &'static str);

/// Runs every row on every backend, printing a line each, and gives back the rates.
fn measure_rows(
    layout: &Layout,
    backends: &[Backend],
) -> Result<std::collections::HashMap<RateKey, f64>> {
    let whole = Params::default().max_decisions;
    sayln!(
        "amnav bench: default preset, 3 trials; whole: trials of at most {whole} decisions, scaling: stopped at {SCALING_DECISIONS}; CPU path on {} threads",
        rayon::current_num_threads()
    );
    sayln!(
        "{:<14} {:>9} {:>10} {:>9} {:>8} {:>13} {:>9} {:>9} {:>14}",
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
    for row in &layout.rows {
        let batch = row_batch(layout, row);
        for backend in backends {
            noteln!(
                "amnav bench: {} x {} on {}",
                row.world,
                row.instances,
                backend.name()
            );
            let (decisions, upload, step) = measure(backend, &batch)?;
            let rate = decisions as f64 / step.max(1e-9);
            rates.insert(row.key(backend.name()), rate);
            sayln!(
                "{:<14} {:>9} {:>10} {:>9} {:>8} {:>13} {:>9.3} {:>9.3} {:>13.2}M",
                row.world,
                row.obstacles,
                row.instances,
                row.kind(whole),
                backend.name(),
                decisions,
                upload,
                step,
                rate / 1e6
            );
        }
    }
    Ok(rates)
}

/// The many forest worlds' rate against one forest world's, and the GPU's against the CPU's
/// on each row both ran.
fn print_ratios(
    rows: &[Row],
    backends: &[Backend],
    rates: &std::collections::HashMap<RateKey, f64>,
) {
    for backend in backends {
        let name = backend.name();
        let key = |world: String| (world, FOREST_WORLDS, SCALING_DECISIONS, name);
        let one = rates.get(&key("forest-0".to_string()));
        let many = rates.get(&key(format!("forest*{FOREST_WORLDS}")));
        if let (Some(one), Some(many)) = (one, many) {
            sayln!(
                "{name}: {FOREST_WORLDS} forest worlds of one seed run at {:.2} of one forest world's rate",
                many / one
            );
        }
    }
    for backend in backends {
        let name = backend.name();
        let key = |world: &str| (world.to_string(), 10_000, SCALING_DECISIONS, name);
        if let (Some(still), Some(moving)) = (
            rates.get(&key("dense12")),
            rates.get(&key("dense12-moving")),
        ) {
            sayln!(
                "{name}: dense12 with its 12 circles moving runs at {:.2} of its rate standing still",
                moving / still
            );
        }
        let robots = |r: u32| {
            rates.get(&(
                format!("swarm-r{r}"),
                SWARM_WORLDS * SWARM_ROBOTS,
                SCALING_DECISIONS,
                name,
            ))
        };
        if let (Some(alone), Some(together)) = (robots(1), robots(SWARM_ROBOTS)) {
            sayln!(
                "{name}: {SWARM_ROBOTS} robots to a world, in lockstep, make robot decisions at {:.2} of the rate of one robot alone in the same {SWARM_WORLDS} swarm worlds",
                together / alone
            );
        }
    }
    let whole = Params::default().max_decisions;
    for row in rows {
        if let (Some(cpu), Some(gpu)) = (rates.get(&row.key("cpu")), rates.get(&row.key("gpu"))) {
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
}
