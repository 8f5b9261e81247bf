//! Section 10, many robots in one world: worlds of the shipped `swarm` family with 1, 2, 4 and
//! 8 robots (each a body in the others' sonar, stepped in lockstep), own memories against one
//! shared memory, trial 1 against trial 3: what do the others cost a robot, and does a swarm
//! that learns together learn faster?

use super::{num, table, Context};
use amnav::report::{summarise, summarise_robots};
use amnav_engine::batch::Batch;
use amnav_engine::error::Result;
use amnav_engine::model::family::Family;
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::World;
use amnav_render::figures::{curves, Curve};
use std::fmt::Write as _;

/// The family, as shipped.
const SWARM: &str = include_str!("../../../worlds/families/swarm.toml");

pub struct Findings {
    pub markdown: String,
    pub headline: Vec<String>,
}

/// How big the section is: worlds 0..`worlds` of the family, `seeds` seeds each, at each robot
/// count of `robots`.
struct Size {
    worlds: u32,
    seeds: u32,
    robots: Vec<u32>,
}

fn size(ctx: &Context) -> Size {
    if ctx.scale.atlas_decisions < ctx.scale.max_decisions {
        // --quick
        Size {
            worlds: 8,
            seeds: 2,
            robots: vec![1, 2, 4],
        }
    } else {
        Size {
            worlds: 100,
            seeds: 5,
            robots: vec![1, 2, 4, 8],
        }
    }
}

/// Worlds 0..n of the family with `most` robots each: a cell of R robots keeps the first R of
/// each world, so that every count runs in the same worlds.
fn swarm(n: u32, most: u32) -> Result<Vec<World>> {
    let family = Family::parse(SWARM, "worlds/families/swarm.toml")?.with_robots(most)?;
    Ok(family
        .worlds(0..n, &|| ())?
        .into_iter()
        .map(|g| g.world)
        .collect())
}

/// Trials 1 and 3 of one cell: success per robot, the worlds whose robots all arrived,
/// median decisions of those that reached, contacts per robot.
struct Cell {
    robots: u32,
    shared: bool,
    success: [f64; 2],
    all: [f64; 2],
    decisions: [Option<f64>; 2],
    contacts: [f64; 2],
}

fn cell(
    ctx: &mut Context,
    worlds: &[World],
    robots: u32,
    shared: bool,
    seeds: u32,
) -> Result<Cell> {
    let params = Params {
        shared_memory: shared,
        ..super::params(Preset::Default, ctx.scale.max_decisions, 3, &[])?
    };
    let worlds: Vec<World> = worlds
        .iter()
        .map(|w| {
            let mut w = w.clone();
            w.robots.truncate(robots as usize - 1);
            w
        })
        .collect();
    let seeds: Vec<u32> = (0..seeds).collect();
    let batch = Batch::worlds_and_seeds(worlds, params, &seeds);
    let compiled = batch.compile()?;
    let memory = if shared { "shared" } else { "own" };
    let label = format!("many robots: {robots} a world, {memory} memories");
    let out = ctx.run(&label, &compiled, &[], false)?;
    let all: Vec<usize> = (0..batch.jobs.len()).collect();
    let s = summarise(&out.records, out.stride, &all, 3, &[]);
    let by_world = |t: usize| {
        summarise_robots(&batch, &out).map_or(s.trials[t].success_rate, |r| r[t].all_reached_rate)
    };
    let contacts = |t: usize| {
        let n = batch.jobs.len().max(1) as f64;
        (0..batch.jobs.len())
            .map(|i| out.record(i, t).contacts as f64)
            .sum::<f64>()
            / n
    };
    let (a, b) = (&s.trials[0], &s.trials[2]);
    Ok(Cell {
        robots,
        shared,
        success: [a.success_rate, b.success_rate],
        all: [by_world(0), by_world(2)],
        decisions: [a.decisions_median, b.decisions_median],
        contacts: [contacts(0), contacts(2)],
    })
}

/// A cell's table row: each quantity as trial 1 -> trial 3.
fn row(c: &Cell) -> Vec<String> {
    let pct = |v: f64| format!("{:.1}%", 100.0 * v);
    vec![
        c.robots.to_string(),
        if c.shared { "shared" } else { "own" }.to_string(),
        format!("{} -> {}", pct(c.success[0]), pct(c.success[1])),
        format!("{} -> {}", pct(c.all[0]), pct(c.all[1])),
        format!("{} -> {}", num(c.decisions[0], 0), num(c.decisions[1], 0)),
        format!("{:.2} -> {:.2}", c.contacts[0], c.contacts[1]),
    ]
}

pub fn run(ctx: &mut Context) -> Result<Findings> {
    let size = size(ctx);
    let most = *size.robots.last().expect("robot counts");
    let worlds = swarm(size.worlds, most)?;
    let mut cells = Vec::new();
    for &r in &size.robots {
        cells.push(cell(ctx, &worlds, r, false, size.seeds)?);
        if r > 1 {
            cells.push(cell(ctx, &worlds, r, true, size.seeds)?);
        }
    }
    let mut md = format!(
        "## 10. Many robots in one world\n\nThe paper's robot is alone. Worlds 0..{} of the shipped \
         family `swarm` (6-10 trees; each robot starts on the west side and has a target of its \
         own on the east side), with 1 to {most} robots a world, {} seeds each, 3 trials of at \
         most {} decisions under the default preset. Each robot is a disc in the others' sonar \
         and in their moves; the robots of a world step in lockstep, and a move onto another \
         robot is refused, a contact, punished as a collision (docs/robots.md). A cell of R \
         robots keeps the first R of each world's {most}, so that every count runs in the same \
         worlds. `own`: each robot keeps its own memory; `shared`: the robots of a world teach \
         one memory, in robot order. Each cell is trial 1 -> trial 3.\n\n",
        size.worlds,
        size.seeds,
        ctx.scale.max_decisions
    );
    let header = [
        "robots",
        "memory",
        "success (per robot)",
        "all of a world arrived",
        "decisions (median of reached)",
        "contacts a robot",
    ];
    md += &table(&header, &cells.iter().map(row).collect::<Vec<_>>());
    md.push('\n');
    let path = ctx.figure("robots_count.png");
    let line = |shared: bool, t: usize, f: &dyn Fn(&Cell) -> f64| -> Curve {
        let memory = if shared { "shared" } else { "own" };
        let points = cells
            .iter()
            .filter(|c| c.shared == shared || (shared && c.robots == 1))
            .map(|c| (c.robots as f64, f(c)))
            .collect();
        (format!("{memory}, trial {}", [1, 3][t]), points)
    };
    let success: Vec<Curve> = [(false, 0), (false, 1), (true, 0), (true, 1)]
        .iter()
        .map(|&(s, t)| line(s, t, &|c: &Cell| 100.0 * c.success[t]))
        .collect();
    let contacts: Vec<Curve> = [(false, 0), (false, 1), (true, 0), (true, 1)]
        .iter()
        .map(|&(s, t)| line(s, t, &|c: &Cell| c.contacts[t]))
        .collect();
    let title = "Swarm worlds against the robots of a world";
    curves(
        &path,
        title,
        "robots a world",
        &[
            ("success (%)", 100.0, success),
            ("contacts a robot", 1.0, contacts),
        ],
        ctx.long,
    )?;
    md += &super::image(title, &path);
    md.push('\n');
    Ok(findings(&cells, md))
}

/// What the numbers say, from the numbers: the paragraph that ends the section, and the
/// headline.
fn findings(cells: &[Cell], mut md: String) -> Findings {
    let pct = |v: f64| format!("{:.1}%", 100.0 * v);
    let alone = &cells[0];
    let own = cells.iter().rev().find(|c| !c.shared).expect("an own cell");
    let shared = cells
        .iter()
        .rev()
        .find(|c| c.shared)
        .expect("a shared cell");
    let costs = if own.success[1] < alone.success[1] {
        "the others cost a robot success"
    } else {
        "the others cost a robot no success"
    };
    let together = if shared.success[1] > own.success[1] {
        "a shared memory does better than own memories by trial 3"
    } else {
        "a shared memory does no better than own memories by trial 3"
    };
    let _ = writeln!(
        md,
        "A robot alone reaches its target in {} of trials 1 and {} of trials 3. With {} robots a \
         world and own memories, {} and {}, with {:.2} and {:.2} contacts a robot: {costs}. With \
         one shared memory, {} and {}: {together}.\n",
        pct(alone.success[0]),
        pct(alone.success[1]),
        own.robots,
        pct(own.success[0]),
        pct(own.success[1]),
        own.contacts[0],
        own.contacts[1],
        pct(shared.success[0]),
        pct(shared.success[1]),
    );
    let headline = vec![format!(
        "Many robots (swarm): with {} robots a world, trial-3 success per robot is {} with own memories and {} with a shared one (alone: {}).",
        own.robots,
        pct(own.success[1]),
        pct(shared.success[1]),
        pct(alone.success[1]),
    )];
    Findings {
        markdown: md,
        headline,
    }
}
