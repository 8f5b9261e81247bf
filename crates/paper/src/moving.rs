//! Section 9, moving worlds: the paper's future work. Worlds of the shipped `traffic` family
//! (trees that stand still, movers across the straight line), against the movers' speed and
//! their count, under the default preset and the paper's, trial 1 against trial 3: does the
//! memory still improve from trial to trial when the world moves?

use super::{num, table, Context};
use amnav::report::summarise;
use amnav_engine::batch::Batch;
use amnav_engine::error::Result;
use amnav_engine::model::family::Family;
use amnav_engine::model::params::Preset;
use amnav_engine::model::world::World;
use amnav_render::figures::{curves, Curve};
use std::fmt::Write as _;

/// The family, as shipped.
const TRAFFIC: &str = include_str!("../../../worlds/families/traffic.toml");

pub struct Findings {
    pub markdown: String,
    pub headline: Vec<String>,
}

/// How big the section is: worlds 0..`worlds` of the family, `seeds` seeds each, at each
/// speed (with `movers_at_speed` movers) and each count (at `speed_at_count` m/s).
struct Size {
    worlds: u32,
    seeds: u32,
    speeds: Vec<f64>,
    movers_at_speed: u32,
    counts: Vec<u32>,
    speed_at_count: f64,
}

fn size(ctx: &Context) -> Size {
    if ctx.scale.atlas_decisions < ctx.scale.max_decisions {
        // --quick
        Size {
            worlds: 12,
            seeds: 2,
            speeds: vec![0.1, 0.3],
            movers_at_speed: 3,
            counts: vec![0, 2, 4],
            speed_at_count: 0.2,
        }
    } else {
        Size {
            worlds: 200,
            seeds: 5,
            speeds: vec![0.05, 0.1, 0.2, 0.3, 0.4],
            movers_at_speed: 3,
            counts: vec![0, 1, 2, 4, 8],
            speed_at_count: 0.2,
        }
    }
}

/// Worlds 0..n of the family with its knobs set.
fn traffic(knobs: &[(&str, String)], n: u32) -> Result<Vec<World>> {
    let mut family = Family::parse(TRAFFIC, "worlds/families/traffic.toml")?;
    for (key, value) in knobs {
        family.set(key, value)?;
    }
    Ok(family
        .worlds(0..n, &|| ())?
        .into_iter()
        .map(|g| g.world)
        .collect())
}

/// Trials 1 and 3 of one cell: success, median decisions of those that reached, SPL.
struct Cell {
    success: [f64; 2],
    decisions: [Option<f64>; 2],
    spl: [Option<f64>; 2],
}

fn cell(
    ctx: &mut Context,
    label: &str,
    worlds: &[World],
    preset: Preset,
    seeds: u32,
) -> Result<Cell> {
    let params = super::params(preset, ctx.scale.max_decisions, 3, &[])?;
    let seeds: Vec<u32> = (0..seeds).collect();
    let batch = Batch::worlds_and_seeds(worlds.to_vec(), params, &seeds);
    let compiled = batch.compile()?;
    let out = ctx.run(label, &compiled, &[], false)?;
    let all: Vec<usize> = (0..batch.jobs.len()).collect();
    let s = summarise(&out.records, out.stride, &all, 3, &batch.shortest_paths());
    let (a, b) = (&s.trials[0], &s.trials[2]);
    Ok(Cell {
        success: [a.success_rate, b.success_rate],
        decisions: [a.decisions_median, b.decisions_median],
        spl: [a.spl, b.spl],
    })
}

/// A cell's table row after its axis value and preset: each quantity as trial 1 -> trial 3.
fn row(value: String, preset: &str, c: &Cell) -> Vec<String> {
    let pct = |v: f64| format!("{:.1}%", 100.0 * v);
    vec![
        value,
        preset.to_string(),
        format!("{} -> {}", pct(c.success[0]), pct(c.success[1])),
        format!("{} -> {}", num(c.decisions[0], 0), num(c.decisions[1], 0)),
        format!("{} -> {}", num(c.spl[0], 3), num(c.spl[1], 3)),
    ]
}

const PRESETS: [(Preset, &str); 2] = [(Preset::Default, "default"), (Preset::Paper, "paper")];

/// An axis run: its table's rows, its curves of success and SPL, its cells.
type Axis = (Vec<Vec<String>>, [Vec<Curve>; 2], Vec<Cell>);

/// Runs one axis: each value's worlds under each preset. Gives the table's rows, the curves
/// of success and SPL (a line per preset and trial), and the cells in (value, preset) order.
fn axis(
    ctx: &mut Context,
    size: &Size,
    values: &[(f64, Vec<(&str, String)>)],
    what: &str,
) -> Result<Axis> {
    let mut rows = Vec::new();
    let mut cells = Vec::new();
    let mut success: Vec<Curve> = Vec::new();
    let mut spl: Vec<Curve> = Vec::new();
    for (p, (preset, name)) in PRESETS.iter().enumerate() {
        for t in [1, 3] {
            success.push((format!("{name}, trial {t}"), Vec::new()));
            spl.push((format!("{name}, trial {t}"), Vec::new()));
        }
        for (x, knobs) in values {
            let worlds = traffic(knobs, size.worlds)?;
            let label = format!(
                "moving worlds: {name}, {what} {}",
                amnav_engine::model::number(*x)
            );
            let c = cell(ctx, &label, &worlds, *preset, size.seeds)?;
            for k in 0..2 {
                success[2 * p + k].1.push((*x, 100.0 * c.success[k]));
                if let Some(v) = c.spl[k] {
                    spl[2 * p + k].1.push((*x, v));
                }
            }
            rows.push(row(amnav_engine::model::number(*x), name, &c));
            cells.push(c);
        }
    }
    Ok((rows, [success, spl], cells))
}

/// The section's opening paragraph.
fn intro(size: &Size, max_decisions: u32) -> String {
    format!(
        "## 9. Moving worlds\n\nThe paper's future work is a world that moves. Worlds 0..{} of \
         the shipped family `traffic` (3-6 trees that stand still, and movers, circles and boxes \
         of 0.2-0.35 m, going back and forth across the straight line from the start to the \
         target or round loops about it), {} seeds each, 3 trials of at most {max_decisions} \
         decisions. A mover's place is a pure function of the decision, the same bits on every \
         backend; the sonar sees it, and a mover that comes onto the robot is a collision, \
         punished (docs/worlds.md). SPL is against the shortest path among the trees alone. \
         Each cell is trial 1 -> trial 3: the memory carries over, and the movers start their \
         paths again each trial.\n\n",
        size.worlds, size.seeds
    )
}

/// One axis's paragraph, table and figure; its cells in (preset, value) order.
#[allow(clippy::too_many_arguments)]
fn axis_section(
    ctx: &mut Context,
    size: &Size,
    values: &[(f64, Vec<(&str, String)>)],
    (what, column, lead): (&str, &str, String),
    (file, title, x): (&str, &str, &str),
    md: &mut String,
) -> Result<Vec<Cell>> {
    let (rows, [success, spl], cells) = axis(ctx, size, values, what)?;
    let _ = writeln!(md, "{lead}\n");
    let header = [
        column,
        "preset",
        "success",
        "decisions (median of reached)",
        "SPL",
    ];
    *md += &table(&header, &rows);
    md.push('\n');
    let path = ctx.figure(file);
    curves(
        &path,
        title,
        x,
        &[("success (%)", 100.0, success), ("SPL", 1.0, spl)],
        ctx.long,
    )?;
    *md += &super::image(title, &path);
    md.push('\n');
    Ok(cells)
}

/// Each value of an axis with the knobs it sets: `movers` and `mover_speed`.
fn knobs(
    values: &[f64],
    set: impl Fn(f64) -> (String, String),
) -> Vec<(f64, Vec<(&'static str, String)>)> {
    values
        .iter()
        .map(|&v| {
            let (movers, speed) = set(v);
            (v, vec![("movers", movers), ("mover_speed", speed)])
        })
        .collect()
}

pub fn run(ctx: &mut Context) -> Result<Findings> {
    let size = size(ctx);
    let mut md = intro(&size, ctx.scale.max_decisions);
    let speeds = knobs(&size.speeds, |v| {
        (size.movers_at_speed.to_string(), v.to_string())
    });
    let speed_cells = axis_section(
        ctx,
        &size,
        &speeds,
        (
            "speed",
            "speed (m/s)",
            format!(
                "Against the movers' speed, {} movers a world (the robot's `v_high` is 0.3 m/s):",
                size.movers_at_speed
            ),
        ),
        (
            "moving_speed.png",
            "Traffic worlds against the movers' speed",
            "mover speed (m/s)",
        ),
        &mut md,
    )?;
    let counts: Vec<f64> = size.counts.iter().map(|&n| n as f64).collect();
    let counts = knobs(&counts, |n| {
        (n.to_string(), size.speed_at_count.to_string())
    });
    let count_cells = axis_section(
        ctx,
        &size,
        &counts,
        (
            "movers",
            "movers",
            format!(
                "Against the number of movers, at {} m/s (0: the same trees, standing alone):",
                size.speed_at_count
            ),
        ),
        (
            "moving_count.png",
            "Traffic worlds against the number of movers",
            "movers a world",
        ),
        &mut md,
    )?;
    Ok(findings(&size, &speed_cells, &count_cells, md))
}

/// What the numbers say, from the numbers: the paragraph that ends the section, and the
/// headline.
fn findings(size: &Size, speed_cells: &[Cell], count_cells: &[Cell], mut md: String) -> Findings {
    let all: Vec<&Cell> = speed_cells.iter().chain(count_cells).collect();
    let improved = all
        .iter()
        .filter(|c| {
            c.success[1] > c.success[0] || c.spl[1].zip(c.spl[0]).is_some_and(|(b, a)| b > a)
        })
        .count();
    let still = &count_cells[0];
    let most = &count_cells[size.counts.len() - 1];
    let fastest = &speed_cells[size.speeds.len() - 1];
    let pct = |v: f64| format!("{:.1}%", 100.0 * v);
    let improves = if 2 * improved > all.len() {
        "the memory still improves from trial to trial when the world moves"
    } else {
        "the memory does not reliably improve from trial to trial when the world moves"
    };
    let spl_falls = match (still.spl[1], most.spl[1]) {
        (Some(a), Some(b)) if b < a => format!(
            " Trial 3's SPL falls from {a:.3} with the trees alone to {b:.3} with {} movers: the \
             shortest path it is measured against ignores them, and a robot that waits, is \
             pushed back or goes round a mover drives further than the trees alone ask.",
            size.counts[size.counts.len() - 1]
        ),
        _ => String::new(),
    };
    let _ = writeln!(
        md,
        "Under the default preset the trees alone are reached by {} in trial 1 and {} in trial 3; \
         with {} movers at {} m/s, {} and {}; with {} movers at {} m/s, {} and {}. In {} of the \
         {} cells trial 3 beats trial 1 in success or SPL: {improves}.{spl_falls}\n",
        pct(still.success[0]),
        pct(still.success[1]),
        size.counts[size.counts.len() - 1],
        size.speed_at_count,
        pct(most.success[0]),
        pct(most.success[1]),
        size.movers_at_speed,
        size.speeds[size.speeds.len() - 1],
        pct(fastest.success[0]),
        pct(fastest.success[1]),
        improved,
        all.len()
    );
    let headline = vec![format!(
        "Moving worlds (traffic): with {} movers a world, default-preset success goes from {} in trial 1 to {} in trial 3 (the trees alone: {} to {}); trial 3 beats trial 1 in {} of {} cells.",
        size.counts[size.counts.len() - 1],
        pct(most.success[0]),
        pct(most.success[1]),
        pct(still.success[0]),
        pct(still.success[1]),
        improved,
        all.len()
    )];
    Findings {
        markdown: md,
        headline,
    }
}
