//! `amnav bench --rows session`: an agent's steps per second in a stepping session beside the
//! built-in controller's decisions per second, on the same worlds, backend and robots, in one
//! run. The agent plays random actions from a seeded hash; its ended episodes are reset at the
//! next step, and steps are counted as Gymnasium's `benchmark_vector_step` counts them under
//! its default autoreset: every environment's step but those that only began a new episode.
//! Each row is measured with the four actions and with the agent's own wheel speeds
//! (random levels of 1,024). The last column is the bytes a step reads back from the device per
//! environment (0 on the CPU). On the CPU a third row, `memory`, steps the built-in controller
//! itself through a session, one step a call ([`Session::advance`]): the stepping loop's cost
//! beside the batch's, on the same robots' decisions, apart from what random actions make the
//! robots do.

use amnav_engine::backend::{Backend, BackendChoice, EngineSpec};
use amnav_engine::batch::{Batch, RunOptions};
use amnav_engine::gpu::Gpu;
use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;
use amnav_engine::session::{Session, SessionBackend};
use amnav_engine::stdout::noteln;
use amnav_engine::stdout::sayln;
use amnav_kernel::rng::draw;
use anyhow::Result;
use std::sync::Arc;
use std::time::Instant;

/// Environments in every session row.
pub const ENVS: u32 = 4096;
/// Decisions an episode (and a trial of the built-in controller) stops at.
const MAX_DECISIONS: u32 = 2000;
/// Steps each session row runs.
const STEPS: u32 = 1000;
/// Times each row measures the agent and the built-in controller, in turn.
const ROUNDS: usize = 3;

/// The median of `values` (sorted in place).
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// What an agent's steps measured: the steps counted, the seconds taken and the bytes read
/// back from the device per step and environment.
struct AgentRate {
    counted: u64,
    seconds: f64,
    bytes: f64,
}

/// The steps of the wheel speed range the `wheels` rows' random speeds take (as
/// `amnav.gym`'s `WHEEL_LEVELS`).
const WHEEL_LEVELS: u32 = 1024;

/// An agent's steps in `worlds` over `steps` calls: of the four actions, or with `wheels` of
/// its own wheel speeds.
fn agent_rate(
    worlds: Vec<World>,
    params: &Params,
    backend: SessionBackend,
    steps: u32,
    wheels: bool,
) -> Result<AgentRate> {
    let seeds: Vec<u32> = (0..ENVS).collect();
    let mut session = Session::agent(worlds, params, &seeds, false, backend)?;
    let n = ENVS as usize;
    let mut ended = vec![false; n];
    let mut actions = vec![0u32; n];
    let mut grid = vec![[0u32; 2]; n];
    let mut out = amnav_engine::session::Observations::default();
    let mut counted = 0u64;
    let read = session.bytes_read();
    let start = Instant::now();
    for step in 0..steps {
        for (i, (a, g)) in actions.iter_mut().zip(grid.iter_mut()).enumerate() {
            let r = draw(0xBE4C, step, i as u32);
            *a = r % 4;
            *g = [r % (WHEEL_LEVELS + 1), (r >> 16) % (WHEEL_LEVELS + 1)];
        }
        counted += ended.iter().filter(|&&e| !e).count() as u64;
        // The ended episodes begin again in the same call, as Gymnasium's autoreset has it.
        let rows = &mut out.rows(n);
        if wheels {
            session.step_wheels_into(&grid, WHEEL_LEVELS, Some(&ended), rows)?;
        } else {
            session.step_into(&actions, Some(&ended), rows)?;
        }
        for (i, e) in ended.iter_mut().enumerate() {
            *e = out.terminated[i] || out.truncated[i];
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let bytes = (session.bytes_read() - read) as f64 / (steps as f64 * n as f64);
    Ok(AgentRate {
        counted,
        seconds,
        bytes,
    })
}

/// The built-in controller's decisions per second on `worlds`, one trial of `ENVS` seeds.
fn memory_rate(engine: &Backend, worlds: Vec<World>, params: &Params) -> Result<f64> {
    let outcome = engine.run(
        &memory_batch(worlds, params).compile()?,
        &RunOptions::default(),
    )?;
    Ok(outcome.decisions as f64 / outcome.seconds.max(1e-9))
}

/// The built-in controller's decisions per second on the same batch, stepped through a CPU
/// session one step a call as an agent's are ([`Session::advance`]): what the stepping loop
/// costs beside the batch, apart from what an agent's actions make the robots do.
fn memory_stepped_rate(worlds: Vec<World>, params: &Params) -> Result<f64> {
    let mut session = Session::memory(memory_batch(worlds, params), SessionBackend::Cpu)?;
    let start = Instant::now();
    while !session.advance(1)? {}
    let seconds = start.elapsed().as_secs_f64();
    Ok(session.outcome()?.decisions as f64 / seconds.max(1e-9))
}

/// One trial of `ENVS` seeds on `worlds`, seed i in world i mod the worlds.
fn memory_batch(worlds: Vec<World>, params: &Params) -> Batch {
    let seeds: Vec<u32> = (0..ENVS).collect();
    if worlds.len() == 1 {
        Batch::seeds(worlds[0].clone(), params.clone(), seeds)
    } else {
        let jobs = seeds
            .iter()
            .map(|&seed| amnav_engine::batch::Job {
                robot: 0,
                world: seed as usize % worlds.len(),
                params: 0,
                seed,
            })
            .collect();
        Batch {
            worlds,
            params: vec![params.clone()],
            jobs,
        }
    }
}

/// The session rows: dense12, and worlds 0..1,000 of the forest family, on each backend asked
/// for.
pub fn rows(engine: &EngineSpec, forest: &[World]) -> Result<()> {
    let choice = engine.backend;
    let params = Params {
        max_decisions: MAX_DECISIONS,
        trials: 1,
        ..Params::default()
    };
    let dense12 = amnav_engine::model::world::embedded("dense12").expect("dense12 ships");
    let cases: [(&str, Vec<World>); 2] = [
        ("dense12", vec![dense12]),
        ("forest*1000", forest[..1000.min(forest.len())].to_vec()),
    ];
    let gpu = match choice {
        BackendChoice::Cpu => None,
        _ => Gpu::open_api(engine.api)?.map(Arc::new),
    };
    if choice == BackendChoice::Gpu && gpu.is_none() {
        // What to install, or which --gpu-api to give, in the API's own words.
        return Err(engine.no_gpu().into());
    }
    sayln!(
        "amnav bench, sessions: {ENVS} environments, random actions, episodes of at most {MAX_DECISIONS} decisions, {STEPS} steps; the built-in controller on the same worlds, one trial of {ENVS} seeds; the median of {ROUNDS} rounds of each, in turn"
    );
    sayln!(
        "{:<12} {:>8} {:>9} {:>14} {:>16} {:>8} {:>12}",
        "worlds",
        "backend",
        "actions",
        "agent steps/s",
        "built-in dec./s",
        "ratio",
        "read B/step"
    );
    for (name, worlds) in cases {
        let mut engines: Vec<Backend> = Vec::new();
        if choice != BackendChoice::Gpu {
            engines.push(Box::new(amnav_engine::backend::Cpu));
        }
        if let Some(gpu) = &gpu {
            engines.push(Box::new(gpu.clone()));
        }
        for engine in engines {
            measure_row(name, &engine, &worlds, &params, gpu.as_ref())?;
        }
    }
    Ok(())
}

/// One row of `name`'s worlds on `engine`: the built-in controller and the agent of each
/// action type in turn, `ROUNDS` times, then the medians (and on the CPU the built-in
/// controller stepped through a session).
fn measure_row(
    name: &str,
    engine: &Backend,
    worlds: &[World],
    params: &Params,
    gpu: Option<&Arc<Gpu>>,
) -> Result<()> {
    noteln!("amnav bench: session on {name}, {}", engine.name());
    let on_gpu = engine.name() == "gpu";
    // Fewer steps on a software adapter, whose round trips cost milliseconds.
    let steps = if on_gpu { STEPS / 4 } else { STEPS };
    // The two in turn, ROUNDS times, and the median of each: a machine's drift over
    // the run falls on both.
    // Per round: the built-in controller, then the agent of each action type.
    let (mut agent, mut built_in, mut bytes) = ([vec![], vec![]], vec![], 0.0);
    let mut stepped = vec![];
    for _ in 0..ROUNDS {
        built_in.push(memory_rate(engine, worlds.to_vec(), params)?);
        if !on_gpu {
            stepped.push(memory_stepped_rate(worlds.to_vec(), params)?);
        }
        for (wheels, rates) in agent.iter_mut().enumerate() {
            let session = match (gpu, on_gpu) {
                (Some(gpu), true) => SessionBackend::Gpu(gpu.clone().into()),
                _ => SessionBackend::Cpu,
            };
            let a = agent_rate(worlds.to_vec(), params, session, steps, wheels == 1)?;
            rates.push(a.counted as f64 / a.seconds.max(1e-9));
            bytes = a.bytes;
        }
    }
    let built_in = median(&mut built_in);
    for (actions, rates) in ["discrete", "wheels"].iter().zip(&mut agent) {
        let rate = median(rates);
        sayln!(
            "{:<12} {:>8} {:>9} {:>13.2}M {:>15.2}M {:>8.2} {:>12.0}",
            name,
            engine.name(),
            actions,
            rate / 1e6,
            built_in / 1e6,
            rate / built_in,
            bytes
        );
    }
    if !stepped.is_empty() {
        let rate = median(&mut stepped);
        sayln!(
            "{:<12} {:>8} {:>9} {:>13.2}M {:>15.2}M {:>8.2} {:>12}",
            name,
            engine.name(),
            "memory",
            rate / 1e6,
            built_in / 1e6,
            rate / built_in,
            "-"
        );
    }
    Ok(())
}
