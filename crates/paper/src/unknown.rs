//! Section 8, unknown environments: what a memory learned in some worlds of the forest family
//! is worth in worlds it never met. Each instance (a seed) trains for one trial in each of the
//! training worlds 0..N in turn, and is then evaluated, still learning, for one trial in a
//! held-out world of its own (1000 + its index); the same for fixed memories (a fresh random
//! one, Table 3, and the atlas's best table) with learning off. Then the same against the
//! family's obstacle density.

use super::{num, percent, table, Context};
use amnav::curriculum::{run as run_curriculum, Curriculum};
use amnav::report::summarise;
use amnav_engine::batch::{Batch, Job, RunOptions, ShortestPaths};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::family::Family;
use amnav_engine::model::params::{Init, MemoryRule, Params, Preset};
use amnav_engine::model::world::World;
use amnav_kernel::layout::{TrialRecord, OUTCOME_REACHED};
use amnav_render::figures::{curves, world_sheet, Curve, WorldTile};
use std::fmt::Write as _;
use std::time::Instant;

/// The family, as shipped.
const FOREST: &str = include_str!("../../../worlds/families/forest.toml");
/// The first held-out world: far from the training worlds 0..N.
const HELD_OUT: u32 = 1000;

pub struct Findings {
    pub markdown: String,
    pub headline: Vec<String>,
}

/// How big the section is.
struct Size {
    held_out: u32,
    training: Vec<u32>,
    densities: Vec<f64>,
    density_training: u32,
}

fn size(ctx: &Context) -> Size {
    if ctx.scale.atlas_decisions < ctx.scale.max_decisions {
        // --quick
        Size {
            held_out: 24,
            training: vec![0, 1, 3],
            densities: vec![0.5, 2.0],
            density_training: 3,
        }
    } else {
        Size {
            held_out: 1000,
            training: vec![0, 1, 3, 10, 30],
            densities: vec![0.5, 1.0, 2.0, 3.0],
            density_training: 10,
        }
    }
}

fn bad(reason: impl std::fmt::Display) -> Error {
    Error::Paper {
        section: "unknown environments".into(),
        reason: reason.to_string(),
    }
}

/// The family at `density`, and its worlds `range`.
fn forest(density: f64, range: std::ops::Range<u32>) -> Result<Vec<World>> {
    let text = FOREST.replace("density = 1.0", &format!("density = {density}"));
    if !text.contains(&format!("density = {density}")) {
        return Err(bad("the forest family has no `density = 1.0` line to set"));
    }
    Ok(Family::parse(&text, "worlds/families/forest.toml")?
        .worlds(range, &|| ())?
        .into_iter()
        .map(|g| g.world)
        .collect())
}

/// Success and SPL of one evaluation record per held-out world.
struct Score {
    reached: usize,
    n: usize,
    spl: Option<f64>,
}

/// Seed `w` in world `w`, for each world: an instance a held-out world.
fn paired(worlds: &[World], params: &Params) -> Batch {
    Batch {
        worlds: worlds.to_vec(),
        params: vec![params.clone()],
        jobs: (0..worlds.len())
            .map(|w| Job {
                robot: 0,
                world: w,
                params: 0,
                seed: w as u32,
            })
            .collect(),
    }
}

/// `known` holds the shortest paths of `worlds` found so far (one cache a set of worlds).
fn score(
    records: &[TrialRecord],
    worlds: &[World],
    params: &Params,
    known: &mut ShortestPaths,
) -> Score {
    let batch = paired(worlds, params);
    let all: Vec<usize> = (0..records.len()).collect();
    let s = summarise(records, 1, &all, 1, &batch.shortest_paths_with(known));
    Score {
        reached: records
            .iter()
            .filter(|r| r.outcome == OUTCOME_REACHED)
            .count(),
        n: records.len(),
        spl: s.trials[0].spl,
    }
}

/// The held-out evaluation after training in worlds `train`, one record per held-out world.
fn trained(
    ctx: &mut Context,
    label: &str,
    train: &[World],
    held_out: &[World],
    params: &Params,
) -> Result<Vec<TrialRecord>> {
    let started = Instant::now();
    let curriculum = Curriculum {
        train: train.to_vec(),
        eval: held_out.to_vec(),
        params: params.clone(),
        seeds: (0..held_out.len() as u32).collect(),
        eval_trials: 1,
        frozen: false,
        paired: true,
    };
    let progress = std::sync::Arc::new(amnav_engine::progress::Progress::start(
        &format!("amnav paper: {label} ({})", ctx.backend.name()),
        (held_out.len() * (train.len() + 1)) as u64,
    ));
    let options = RunOptions {
        progress: Some(progress.clone()),
        ..RunOptions::default()
    };
    let out = run_curriculum(ctx.backend.as_ref(), &curriculum, &options)?;
    progress.finish();
    ctx.runs.push((
        label.to_string(),
        held_out.len() * (train.len() + 1),
        out.decisions,
        started.elapsed().as_secs_f64(),
    ));
    Ok(out.eval)
}

/// A fixed memory (learning off) in each held-out world, traced for the first `traced`.
fn fixed(
    ctx: &mut Context,
    label: &str,
    held_out: &[World],
    params: &Params,
    traced: usize,
) -> Result<amnav_engine::batch::Outcome> {
    let batch = paired(held_out, params);
    let trace: Vec<usize> = (0..traced.min(held_out.len())).collect();
    ctx.run(label, &batch.compile()?, &trace, false)
}

fn base(preset: Preset, max_decisions: u32) -> Params {
    Params {
        max_decisions,
        trials: 1,
        ..Params::preset(preset)
    }
}

/// What section 8 does, in a paragraph.
fn intro(size: &Size, max: u32) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "The paper's title promises navigation in unknown environments, yet its robot meets one \
         map. Here each instance trains for one trial in each of the forest family's worlds \
         0..N in turn (`worlds/families/forest.toml`: 6 to 10 trees between fixed ends), its \
         memory carried from world to world, and is then evaluated, still learning, for one \
         trial in a held-out world of its own, worlds {HELD_OUT}..{} ({} of them, one an \
         instance). Fixed memories (learning off) are evaluated in the same held-out worlds. \
         SPL is success weighted by path length (Anderson et al. 2018) against each world's \
         shortest path. At most {max} decisions a trial.\n",
        HELD_OUT + size.held_out,
        size.held_out
    );
    md
}

/// Rows and curves of the held-out worlds' success and SPL against the number of training
/// worlds, for each preset.
type TrainingCurves = (Vec<Vec<String>>, Vec<Curve>, Vec<Curve>);

/// Trains each of three presets on 0..N forest worlds and scores it on the held-out worlds.
fn against_training(
    ctx: &mut Context,
    size: &Size,
    train_worlds: &[World],
    held_out: &[World],
    paths: &mut ShortestPaths,
) -> Result<TrainingCurves> {
    let max = ctx.scale.max_decisions;
    let presets: [(&str, Params); 3] = [
        ("default", base(Preset::Default, max)),
        ("paper", base(Preset::Paper, max)),
        (
            "hebbian-verified",
            Params {
                memory: MemoryRule::HebbianVerified,
                ..base(Preset::Default, max)
            },
        ),
    ];
    let mut rows = Vec::new();
    let mut success_curves: Vec<Curve> = Vec::new();
    let mut spl_curves: Vec<Curve> = Vec::new();
    for (name, params) in &presets {
        let mut success = Vec::new();
        let mut spl = Vec::new();
        for &n in &size.training {
            let records = trained(
                ctx,
                &format!("unknown environments: {name}, {n} training worlds"),
                &train_worlds[..n as usize],
                held_out,
                params,
            )?;
            let s = score(&records, held_out, params, paths);
            success.push((n as f64, 100.0 * s.reached as f64 / s.n.max(1) as f64));
            spl.push((n as f64, s.spl.unwrap_or(0.0)));
            rows.push(vec![
                name.to_string(),
                n.to_string(),
                percent(s.reached, s.n),
                num(s.spl, 3),
            ]);
        }
        success_curves.push((name.to_string(), success));
        spl_curves.push((name.to_string(), spl));
    }
    Ok((rows, success_curves, spl_curves))
}

/// A row per fixed memory (learning off) on the held-out worlds, and Table 3's score:
/// (reached, instances, SPL).
type FixedRows = (Vec<Vec<String>>, Option<(usize, usize, Option<f64>)>);

/// Scores the fixed memories on the held-out worlds: a fresh random one, Table 3, and the
/// atlas's best table when there is one.
fn fixed_memories(
    ctx: &mut Context,
    held_out: &[World],
    atlas_best: Option<u32>,
    paths: &mut ShortestPaths,
) -> Result<FixedRows> {
    let max = ctx.scale.max_decisions;
    // Fixed memories, learning off.
    let mut fixed_rows = Vec::new();
    let mut baselines: Vec<(String, Params)> = vec![
        (
            "a fresh random memory, fixed".into(),
            Params {
                learn: false,
                ..base(Preset::Default, max)
            },
        ),
        (
            "Table 3 (the expert preset)".into(),
            base(Preset::Expert, max),
        ),
    ];
    if let Some(code) = atlas_best {
        baselines.push((
            format!("the atlas's best table over four worlds (code {code})"),
            Params {
                memory: MemoryRule::Hebbian,
                learn: false,
                init: Init::Code(code as u16),
                ..base(Preset::Default, max)
            },
        ));
    }
    let mut table3_score = None;
    for (k, (name, params)) in baselines.iter().enumerate() {
        let out = fixed(
            ctx,
            &format!("unknown environments: {name}"),
            held_out,
            params,
            0,
        )?;
        let s = score(&out.records, held_out, params, paths);
        if k == 1 {
            table3_score = Some((s.reached, s.n, s.spl));
        }
        fixed_rows.push(vec![name.clone(), percent(s.reached, s.n), num(s.spl, 3)]);
    }
    Ok((fixed_rows, table3_score))
}

/// Success against the obstacle density, for the default preset untrained, trained and as
/// Table 3: the table's rows and the curves.
fn against_density(ctx: &mut Context, size: &Size) -> Result<(Vec<Vec<String>>, Vec<Curve>)> {
    let max = ctx.scale.max_decisions;
    // Against the obstacle density, for the default preset.
    let mut density_rows = Vec::new();
    let mut density_success: Vec<Curve> = vec![
        ("no training".into(), Vec::new()),
        (
            format!("{} training worlds", size.density_training),
            Vec::new(),
        ),
        ("Table 3, fixed".into(), Vec::new()),
    ];
    let params = base(Preset::Default, max);
    for &d in &size.densities {
        let train = forest(d, 0..size.density_training)?;
        let held = forest(d, HELD_OUT..HELD_OUT + size.held_out)?;
        let obstacles =
            held.iter().map(|w| w.shapes.len()).sum::<usize>() as f64 / held.len() as f64;
        let fresh = trained(
            ctx,
            &format!("unknown environments: density {d}, no training"),
            &[],
            &held,
            &params,
        )?;
        let taught = trained(
            ctx,
            &format!(
                "unknown environments: density {d}, {} training worlds",
                size.density_training
            ),
            &train,
            &held,
            &params,
        )?;
        let expert = fixed(
            ctx,
            &format!("unknown environments: density {d}, Table 3"),
            &held,
            &base(Preset::Expert, max),
            0,
        )?;
        let mut known = ShortestPaths::default();
        let scores = [
            score(&fresh, &held, &params, &mut known),
            score(&taught, &held, &params, &mut known),
            score(
                &expert.records,
                &held,
                &base(Preset::Expert, max),
                &mut known,
            ),
        ];
        let mut row = vec![format!("{d}"), format!("{obstacles:.1}")];
        for (k, s) in scores.iter().enumerate() {
            row.push(format!("{} / {}", percent(s.reached, s.n), num(s.spl, 3)));
            density_success[k]
                .1
                .push((d, 100.0 * s.reached as f64 / s.n.max(1) as f64));
        }
        density_rows.push(row);
    }
    Ok((density_rows, density_success))
}

/// A contact sheet of the first held-out worlds, a tile each, with Table 3's path in each.
fn held_out_sheet(ctx: &mut Context, held_out: &[World]) -> Result<String> {
    let max = ctx.scale.max_decisions;
    let mut md = String::new();
    // A contact sheet: the first held-out worlds, a tile each, with Table 3's path in each.
    let shown = 16.min(held_out.len());
    let expert = fixed(
        ctx,
        "unknown environments: Table 3, traced",
        &held_out[..shown],
        &base(Preset::Expert, max),
        shown,
    )?;
    let tiles: Vec<WorldTile> = (0..shown)
        .map(|i| WorldTile {
            world: held_out[i].clone(),
            path: expert
                .traces
                .get(&i)
                .map(|t| {
                    t.iter()
                        .map(|e| {
                            (
                                amnav_kernel::fixed::len_to_metres(e.x as i64),
                                amnav_kernel::fixed::len_to_metres(e.y as i64),
                            )
                        })
                        .collect()
                })
                .unwrap_or_default(),
            reached: expert.record(i, 0).outcome == OUTCOME_REACHED,
        })
        .collect();
    let sheet = ctx.figure("unknown_worlds.png");
    world_sheet(
        &sheet,
        "Held-out worlds, a tile each: Table 3's path (green reached, red timed out)",
        &tiles,
        ctx.long,
    )?;
    md += &super::image("held-out worlds", &sheet);
    md.push('\n');
    Ok(md)
}

/// The section's part on the obstacle density: its table and figure.
fn density_part(ctx: &mut Context, size: &Size) -> Result<String> {
    let (density_rows, density_success) = against_density(ctx, size)?;
    let mut md = table(
        &[
            "density",
            "trees (mean)",
            "no training: success / SPL",
            &format!("{} training worlds", size.density_training),
            "Table 3, fixed",
        ],
        &density_rows,
    );
    md.push('\n');
    let density_path = ctx.figure("unknown_density.png");
    curves(
        &density_path,
        "Held-out forest worlds against the obstacle density (default preset)",
        "density (x the family's tree counts)",
        &[("success (%)", 100.0, density_success)],
        ctx.long,
    )?;
    md += &super::image("success against density", &density_path);
    md.push('\n');
    Ok(md)
}

pub fn run(ctx: &mut Context, atlas_best: Option<u32>) -> Result<Findings> {
    let size = size(ctx);
    let max = ctx.scale.max_decisions;
    let most = *size.training.iter().max().unwrap_or(&0);
    let train_worlds = forest(1.0, 0..most.max(1))?;
    let held_out = forest(1.0, HELD_OUT..HELD_OUT + size.held_out)?;
    let mut md = String::from("## 8. Unknown environments\n\n");
    md += &intro(&size, max);
    // The held-out worlds' shortest paths, found once for every score over them.
    let mut paths = ShortestPaths::default();
    let (rows, success_curves, spl_curves) =
        against_training(ctx, &size, &train_worlds, &held_out, &mut paths)?;
    let (fixed_rows, table3_score) = fixed_memories(ctx, &held_out, atlas_best, &mut paths)?;
    md += &table(&["preset", "training worlds", "success", "SPL"], &rows);
    md.push('\n');
    md += &table(
        &["fixed memory (learning off)", "success", "SPL"],
        &fixed_rows,
    );
    md.push('\n');
    let curve_path = ctx.figure("unknown_training.png");
    curves(
        &curve_path,
        "Held-out forest worlds against the number of training worlds",
        "training worlds",
        &[
            ("success (%)", 100.0, success_curves),
            ("SPL", 1.0, spl_curves),
        ],
        ctx.long,
    )?;
    md += &super::image("success and SPL against training worlds", &curve_path);
    md.push('\n');

    md += &density_part(ctx, &size)?;
    md += &held_out_sheet(ctx, &held_out)?;
    let first = |name: &str| {
        rows.iter()
            .filter(|r| r[0] == name)
            .map(|r| format!("{} with {} training worlds", r[2], r[1]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        md,
        "Success on the held-out worlds, default preset: {}. The literal reading (`paper`): {}.{}\n",
        first("default"),
        first("paper"),
        match table3_score {
            Some((k, n, spl)) => format!(
                " Table 3 with learning off reaches the target in {} of them (SPL {}).",
                percent(k, n),
                num(spl, 3)
            ),
            None => String::new(),
        }
    );
    let headline = vec![format!(
        "Unknown environments (section 8): after training in forest worlds, the default preset reaches the target in {} held-out worlds",
        first("default")
    )];
    Ok(Findings {
        markdown: md,
        headline,
    })
}
