//! Section 6: the policy atlas. Every one of the 4^8 = 65,536 slot tables runs as a fixed
//! `hebbian` memory with learning off from the start of four worlds, as one batch. A fixed
//! memory draws no random number, so each figure is exact, not a sample.

use super::{expert, image, learning, percent, table, world, Context};
use amnav_engine::batch::{Batch, Job};
use amnav_engine::error::Result;
use amnav_engine::model::params::{Init, Params, Preset};
use amnav_kernel::cpu::memory::{build_weights, recall, slot_action};
use amnav_kernel::cpu::situation::{
    canonical_situation, X_BIAS, X_NO, X_OF, X_OL, X_OR, X_TL, X_TR,
};
use amnav_kernel::layout::{OUTCOME_REACHED, TIE_POSITIVE};
use amnav_render::figures::{histograms, paths, HistogramPanel};
use std::fmt::Write as _;

/// The worlds of the atlas.
pub const ATLAS_WORLDS: [&str; 4] = ["empty", "sparse6", "dense12", "rooms"];
/// Every slot table.
pub const TABLES: u32 = 1 << 16;
/// The tables recalled exactly on all eight canonical situations with tie +1, as the model
/// file states it (a test checks the count independently).
const EXACT_TABLES: usize = 8100;

pub struct Findings {
    pub markdown: String,
    pub headline: Vec<String>,
    /// The table with the fewest decisions over the four worlds among those that reach the
    /// target in all of them, if any does (the unknown-environments section tries it).
    pub best_everywhere: Option<u32>,
}

/// The atlas's parameters for table `code`.
fn fixed(code: u32, max_decisions: u32) -> Result<Params> {
    let mut p = Params::preset(Preset::Default);
    p.set("memory", "hebbian")?;
    p.set("learn", "false")?;
    p.init = Init::Code(code as u16);
    p.trials = 1;
    p.max_decisions = max_decisions;
    Ok(p)
}

/// Decisions to the target per table of one world (`None`: it did not reach the target).
struct World1 {
    name: String,
    decisions: Vec<Option<u32>>,
    /// The decisions of the tables that reached the target, ascending.
    sorted: Vec<u32>,
}

impl World1 {
    fn new(name: String, decisions: Vec<Option<u32>>) -> World1 {
        let mut sorted: Vec<u32> = decisions.iter().flatten().copied().collect();
        sorted.sort_unstable();
        World1 {
            name,
            decisions,
            sorted,
        }
    }
    fn reached(&self) -> usize {
        self.sorted.len()
    }
    /// 1 + the tables that reached the target in fewer decisions; `None` when it did not.
    fn rank(&self, code: u32) -> Option<usize> {
        let mine = self.decisions[code as usize]?;
        Some(1 + self.sorted.partition_point(|&v| v < mine))
    }
    /// The fastest table (the lowest code among equals).
    fn best(&self) -> Option<(u32, u32)> {
        (0..TABLES)
            .filter_map(|c| self.decisions[c as usize].map(|d| (d, c)))
            .min()
            .map(|(d, c)| (c, d))
    }
}

/// A slot table as its eight actions, X1..X8.
fn table_name(code: u32) -> String {
    (0..8)
        .map(|n| expert::action_name(slot_action(code, n)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The action a table's W recalls in each of the 16 situations with the target known, 2 bits
/// each (tie positive).
fn policy(code: u32) -> u32 {
    let w = build_weights(code);
    (0..16u32).fold(0, |key, k| {
        let mut x = X_BIAS | if k & 8 != 0 { X_TL } else { X_TR };
        for (bit, s) in [(1, X_OL), (2, X_OF), (4, X_OR)] {
            if k & bit != 0 {
                x |= s;
            }
        }
        if k & 7 == 0 {
            x |= X_NO;
        }
        key | recall(&w, x, TIE_POSITIVE, 0) << (2 * k)
    })
}

/// Whether a table's W recalls all eight of its own slots (tie positive).
fn exact(code: u32) -> bool {
    let w = build_weights(code);
    (0..8).all(|n| recall(&w, canonical_situation(n), TIE_POSITIVE, 0) == slot_action(code, n))
}

fn describe_rank(w: &World1, code: u32) -> String {
    match w.rank(code) {
        Some(r) => format!(
            "{} ({} decisions; rank {r} of {} that reach)",
            w.name,
            w.decisions[code as usize].unwrap_or(0),
            w.reached()
        ),
        None => format!("{}: does not reach", w.name),
    }
}

/// The atlas's batch: every slot table, fixed, in each atlas world; with the worlds.
fn atlas_batch(bound: u32) -> Result<(Vec<amnav_engine::model::world::World>, Batch)> {
    let worlds: Vec<amnav_engine::model::world::World> = ATLAS_WORLDS
        .iter()
        .map(|n| world(n))
        .collect::<Result<_>>()?;
    let params: Vec<Params> = (0..TABLES)
        .map(|c| fixed(c, bound))
        .collect::<Result<_>>()?;
    let jobs: Vec<Job> = (0..worlds.len())
        .flat_map(|w| {
            (0..TABLES as usize).map(move |p| Job {
                robot: 0,
                world: w,
                params: p,
                seed: 0,
            })
        })
        .collect();
    let batch = Batch {
        worlds: worlds.clone(),
        params,
        jobs,
    };
    Ok((worlds, batch))
}

/// Each world's decisions per table, and how many tables ran to an outcome there.
fn tally(
    worlds: &[amnav_engine::model::world::World],
    out: &amnav_engine::batch::Outcome,
) -> (Vec<World1>, Vec<usize>) {
    let atlas: Vec<World1> = worlds
        .iter()
        .enumerate()
        .map(|(w, world)| {
            World1::new(
                world.name.clone(),
                (0..TABLES as usize)
                    .map(|c| {
                        let r = out.record(w * TABLES as usize + c, 0);
                        (r.outcome == OUTCOME_REACHED).then_some(r.decisions)
                    })
                    .collect(),
            )
        })
        .collect();
    let ran: Vec<usize> = (0..worlds.len())
        .map(|w| {
            (0..TABLES as usize)
                .filter(|c| out.record(w * TABLES as usize + c, 0).outcome != 0)
                .count()
        })
        .collect();
    (atlas, ran)
}

/// A row per world: the tables that reach, the spread of their decisions, and Table 3's rank.
fn worlds_table(atlas: &[World1], ran: &[usize], exact_codes: &[bool], code3: u32) -> String {
    let exact_count = exact_codes.iter().filter(|e| **e).count();
    let mut rows = Vec::new();
    for (w, a) in atlas.iter().enumerate() {
        let reached = &a.sorted;
        let q = |f: f64| {
            reached
                .get(((reached.len() as f64 - 1.0) * f).round() as usize)
                .map_or("–".into(), |v| v.to_string())
        };
        let exact_reach = (0..TABLES as usize)
            .filter(|&c| exact_codes[c] && a.decisions[c].is_some())
            .count();
        rows.push(vec![
            a.name.clone(),
            ran[w].to_string(),
            format!(
                "{} ({})",
                a.reached(),
                percent(a.reached(), TABLES as usize)
            ),
            q(0.0),
            q(0.5),
            q(1.0),
            format!("{exact_reach} of {exact_count}"),
            match a.rank(code3) {
                Some(r) => format!(
                    "{r} ({} decisions)",
                    a.decisions[code3 as usize].unwrap_or(0)
                ),
                None => "does not reach".into(),
            },
        ]);
    }
    table(
        &[
            "world",
            "tables run",
            "reach the target",
            "fewest decisions",
            "median",
            "most",
            "exactly recalled tables that reach",
            "Table 3's rank",
        ],
        &rows,
    )
}

/// The tables that reach the target in every world, and the fastest of them over all:
/// (prose, (decisions in all, code)).
fn everywhere(atlas: &[World1], exact_count: usize, code3: u32) -> (String, Option<(u64, u32)>) {
    let mut md = String::new();
    let everywhere: Vec<u32> = (0..TABLES)
        .filter(|&c| atlas.iter().all(|a| a.decisions[c as usize].is_some()))
        .collect();
    let best_everywhere = everywhere
        .iter()
        .map(|&c| {
            (
                atlas
                    .iter()
                    .map(|a| a.decisions[c as usize].unwrap_or(0) as u64)
                    .sum::<u64>(),
                c,
            )
        })
        .min();
    let _ = writeln!(
        md,
        "\nRanks count the tables that reach the target in fewer decisions, plus one. \
         \"Exactly recalled\" tables are those whose W gives back all eight of their own \
         actions ({} of {TABLES}; the model file states {EXACT_TABLES}{}); the others behave \
         as a different table would. {} tables reach the target in all four worlds{}.\n",
        exact_count,
        if exact_count == EXACT_TABLES { ", and so it is" } else { ": **they differ**" },
        everywhere.len(),
        match best_everywhere {
            Some((sum, c)) => format!(
                "; the one with the fewest decisions over the four is code {c} ({}), {sum} decisions in all, and Table 3 (code {code3}) {}",
                table_name(c),
                if everywhere.contains(&code3) {
                    format!("takes {} in all", atlas.iter().map(|a| a.decisions[code3 as usize].unwrap_or(0) as u64).sum::<u64>())
                } else {
                    "is not among them".into()
                }
            ),
            None => String::new(),
        }
    );
    (md, best_everywhere)
}

/// Tables of one policy must move alike: checks that their records agree, and says so.
fn policies_agree(out: &amnav_engine::batch::Outcome, worlds: usize) -> String {
    let mut md = String::new();
    // Tables whose W recalls the same action in each of the 16 situations met with the target
    // known steer alike: their records must agree in every field but the memory's code.
    let mut policies: std::collections::HashMap<u32, Vec<u32>> = Default::default();
    for c in 0..TABLES {
        policies.entry(policy(c)).or_default().push(c);
    }
    let alike = |a: &amnav_kernel::layout::TrialRecord, b: &amnav_kernel::layout::TrialRecord| {
        let (mut a, mut b) = (*a, *b);
        a.memory_code = 0;
        b.memory_code = 0;
        a == b
    };
    let split: usize = policies
        .values()
        .filter(|members| {
            (0..worlds).any(|w| {
                let r = |c: u32| out.record(w * TABLES as usize + c as usize, 0);
                members.iter().any(|&c| !alike(r(c), r(members[0])))
            })
        })
        .count();
    let _ = writeln!(
        md,
        "The {TABLES} tables recall only {} distinct policies over the 16 situations a robot \
         meets with its target known (section 2's table). Tables of one policy must move \
         alike, so their records must agree in everything but the memory's code: {}\n",
        policies.len(),
        if split == 0 {
            format!(
                "they do, for all {} policies in all {} worlds, a check of the engine that costs \
                 nothing.",
                policies.len(),
                worlds
            )
        } else {
            format!("**{split} policies have tables whose records differ**.")
        }
    );
    md
}

/// The histogram of every table's decisions, a panel per world, Table 3 marked.
fn histogram(ctx: &Context, atlas: &[World1], code3: u32, bound: u32) -> Result<String> {
    // The histogram.
    let top = bound;
    let panels: Vec<HistogramPanel> = atlas
        .iter()
        .map(|a| HistogramPanel {
            title: format!("{}: {} of {TABLES} tables reach", a.name, a.reached()),
            values: a.sorted.clone(),
            marks: a.decisions[code3 as usize]
                .map(|d| vec![("Table 3".to_string(), d as f64)])
                .unwrap_or_default(),
        })
        .collect();
    let path = ctx.figure("atlas_histogram.png");
    histograms(
        &path,
        "Decisions to the target of every slot table (log count)",
        &panels,
        top,
        100,
        ctx.long,
    )?;
    Ok(image("histogram of the atlas's decisions", &path))
}

/// The fastest table of each world, and how it does elsewhere.
fn best_table(atlas: &[World1], best: &[(usize, u32, u32)], exact_codes: &[bool]) -> String {
    let mut md = String::new();
    let mut rows = Vec::new();
    for &(w, c, d) in best {
        let elsewhere: Vec<String> = atlas
            .iter()
            .enumerate()
            .filter(|(v, _)| *v != w)
            .map(|(_, a)| describe_rank(a, c))
            .collect();
        rows.push(vec![
            atlas[w].name.clone(),
            c.to_string(),
            table_name(c),
            d.to_string(),
            if exact_codes[c as usize] { "yes" } else { "no" }.into(),
            elsewhere.join("; "),
        ]);
    }
    md += "\nThe fastest table of each world (its actions for X1..X8 in the paper's order \
           NO·TR, OR·TR, OF·TR, OL·TR, NO·TL, OR·TL, OF·TL, OL·TL; (+,-) is left wheel high, \
           right low, a right turn), and how it does elsewhere:\n\n";
    md += &table(
        &[
            "world",
            "code",
            "actions X1..X8",
            "decisions",
            "exactly recalled",
            "in the other worlds",
        ],
        &rows,
    );
    md
}

/// Section 1 ran Table 3 through the `expert` preset (its W the same, built once); the atlas's
/// code for it must tell the same story wherever both bounds allow.
fn table3_agrees(atlas: &[World1], experts: &expert::Findings, code3: u32, bound: u32) -> String {
    let mut md = String::new();
    let agree: Vec<String> = experts
        .table3
        .iter()
        .filter_map(|(name, r)| {
            let a = atlas.iter().find(|a| &a.name == name)?;
            let here = a.decisions[code3 as usize];
            let there =
                (r.outcome == OUTCOME_REACHED && r.decisions <= bound).then_some(r.decisions);
            Some(if here == there {
                format!("{name}: the same")
            } else {
                format!("{name}: **differs** (atlas {here:?}, section 1 {there:?})")
            })
        })
        .collect();
    let _ = writeln!(
        md,
        "\nTable 3 for comparison: code {code3}, {}. Its atlas outcome against section 1's run of the `expert` preset: {}.\n",
        table_name(code3),
        agree.join(", ")
    );
    md
}

/// Each world's fastest table run again, traced, and its path drawn.
fn best_paths(
    ctx: &mut Context,
    atlas: &[World1],
    worlds: &[amnav_engine::model::world::World],
    best: &[(usize, u32, u32)],
    bound: u32,
) -> Result<String> {
    let mut md = String::new();
    if !best.is_empty() {
        let jobs: Vec<Job> = best
            .iter()
            .enumerate()
            .map(|(k, &(w, _, _))| Job {
                robot: 0,
                world: w,
                params: k,
                seed: 0,
            })
            .collect();
        let params: Vec<Params> = best
            .iter()
            .map(|&(_, c, _)| fixed(c, bound))
            .collect::<Result<_>>()?;
        let again = Batch {
            worlds: worlds.to_vec(),
            params,
            jobs,
        };
        let trace: Vec<usize> = (0..best.len()).collect();
        let traced = ctx.run(
            "the atlas's best tables, traced",
            &again.compile()?,
            &trace,
            false,
        )?;
        for (k, &(w, c, d)) in best.iter().enumerate() {
            let rows = ctx.trace_rows(
                &format!("atlas_best_{}", atlas[w].name),
                &again.params[k],
                &traced.traces[&k],
            )?;
            let path = ctx.figure(&format!("atlas_best_{}.png", atlas[w].name));
            paths(
                &path,
                &worlds[w],
                again.params[k].dt,
                &format!(
                    "The fastest table in {}: code {c}, {d} decisions",
                    atlas[w].name
                ),
                &rows,
                1,
                ctx.long,
            )?;
            md += &image(&format!("the fastest table in {}", atlas[w].name), &path);
        }
    }

    Ok(md)
}

/// Where the tables that section 3's memories recall rank in `sparse6`'s atlas: the prose and
/// a headline.
fn learned_ranks(a: &World1, learned: &learning::Findings) -> (String, String) {
    let mut md = String::new();
    md += "\n### Where the tables that learning ends with rank\n\n";
    let _ = writeln!(
        md,
        "Section 3's memories are corrected W matrices, not slot tables; each is read as the \
         table it recalls on X1..X8 and looked up in `sparse6`'s atlas. Run as a fixed \
         memory, such a table agrees with the learned W on the eight canonical situations \
         but may differ on the eight others, so its atlas figure describes what learning \
         settled on, not the learned robot itself.\n"
    );
    let mut rows = Vec::new();
    for (label, tables) in [
        ("after trial 3", &learned.learned3),
        ("after trial 6", &learned.learned6),
    ] {
        let n = tables.len();
        let reach: Vec<usize> = tables.iter().filter_map(|&c| a.rank(c)).collect();
        let mut sorted = reach.clone();
        sorted.sort_unstable();
        let median = sorted.get(sorted.len() / 2).copied();
        let mut distinct = tables.clone();
        distinct.sort_unstable();
        distinct.dedup();
        let top = sorted.iter().filter(|&&r| r * 10 <= a.reached()).count();
        rows.push(vec![
            label.to_string(),
            n.to_string(),
            distinct.len().to_string(),
            format!("{} ({})", reach.len(), percent(reach.len(), n)),
            median.map_or("–".into(), |m| format!("{m} of {}", a.reached())),
            format!("{} ({})", top, percent(top, n)),
            match learned.learned6.get(learned.seed as usize) {
                Some(&c) if label.ends_with('6') => describe_rank(a, c),
                _ => learned
                    .learned3
                    .get(learned.seed as usize)
                    .map_or("–".into(), |&c| describe_rank(a, c)),
            },
        ]);
    }
    md += &table(
        &[
            "memory",
            "instances",
            "distinct tables",
            "reach as a fixed memory",
            "median rank of those",
            "in the fastest tenth",
            &format!("seed {} (section 3's instance)", learned.seed),
        ],
        &rows,
    );
    let reach6 = learned
        .learned6
        .iter()
        .filter(|&&c| a.rank(c).is_some())
        .count();
    let line = format!(
        "Of the {} tables section 3's memories recall after trial 6, {} reach the target in sparse6 when run as fixed memories, against {} of all {TABLES} tables.",
        learned.learned6.len(),
        percent(reach6, learned.learned6.len()),
        percent(a.reached(), TABLES as usize)
    );
    (md, line)
}

pub fn run(
    ctx: &mut Context,
    experts: &expert::Findings,
    learned: &learning::Findings,
) -> Result<Findings> {
    let bound = ctx.scale.atlas_decisions;
    let (worlds, batch) = atlas_batch(bound)?;
    let compiled = batch.compile()?;
    let out = ctx.run("policy atlas", &compiled, &[], false)?;
    let (atlas, ran) = tally(&worlds, &out);
    let code3 = Init::Table3.code().unwrap_or(0);
    let exact_codes: Vec<bool> = (0..TABLES).map(exact).collect();
    let exact_count = exact_codes.iter().filter(|e| **e).count();

    let mut md = String::from("## 6. The policy atlas\n\n");
    let _ = writeln!(
        md,
        "A slot table gives each of the eight canonical situations one of four actions: \
         4^8 = {TABLES} tables. The paper could test a handful; here every one runs as a fixed \
         `hebbian` memory (W built from the table, learning off, tie +1) from the start of \
         {}, as one batch of {} instances, at most {bound} decisions each (a table that has not \
         reached the target by then counts as not reaching it). With no random number drawn, \
         every count below is exact.\n",
        ATLAS_WORLDS.join(", "),
        batch.jobs.len()
    );
    md += &worlds_table(&atlas, &ran, &exact_codes, code3);
    let (everywhere_md, best_everywhere) = everywhere(&atlas, exact_count, code3);
    md += &everywhere_md;
    md += &policies_agree(&out, worlds.len());
    md += &histogram(ctx, &atlas, code3, bound)?;
    // The best table of each world, and its path.
    let best: Vec<(usize, u32, u32)> = atlas
        .iter()
        .enumerate()
        .filter_map(|(w, a)| a.best().map(|(c, d)| (w, c, d)))
        .collect();
    md += &best_table(&atlas, &best, &exact_codes);
    md += &table3_agrees(&atlas, experts, code3, bound);
    md += &best_paths(ctx, &atlas, &worlds, &best, bound)?;

    // Where learning ends.
    let sparse = atlas.iter().find(|a| a.name == "sparse6");
    let mut headline = vec![format!(
        "Policy atlas (section 6, all {TABLES} slot tables x {} worlds = {} instances, at most {bound} decisions): {}; Table 3 ranks {}.",
        atlas.len(),
        batch.jobs.len(),
        atlas.iter().map(|a| format!("{} reach in {}", a.reached(), a.name)).collect::<Vec<_>>().join(", "),
        atlas
            .iter()
            .map(|a| match a.rank(code3) {
                Some(r) => format!("{r} in {}", a.name),
                None => format!("nowhere in {} (does not reach)", a.name),
            })
            .collect::<Vec<_>>()
            .join(", ")
    )];
    if let Some(a) = sparse {
        let (learned_md, line) = learned_ranks(a, learned);
        md += &learned_md;
        headline.push(line);
    }
    md.push('\n');
    Ok(Findings {
        markdown: md,
        headline,
        best_everywhere: best_everywhere.map(|(_, c)| c),
    })
}
