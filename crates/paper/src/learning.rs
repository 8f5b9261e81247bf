//! Sections 3 and 4: learning over six trials with the paper's setting changes (Fig. 8), one
//! instance and then many, and the paper's plots of one instance (Figs. 9-12).

use super::{
    image, num, outcome_word, params, percent, table, world, Context, PAPER_FIRST, PAPER_LAST,
};
use amnav::report::summarise;
use amnav_engine::batch::Batch;
use amnav_engine::error::Result;
use amnav_engine::model::params::{Params, Preset};
use amnav_kernel::cpu::memory::{recall, slot_action, with_slot};
use amnav_kernel::cpu::situation::canonical_situation;
use amnav_kernel::fixed::len_to_metres;
use amnav_kernel::layout::{State, TrialRecord, OUTCOME_REACHED};
use amnav_render::figures::{learning, over_decisions, paths};
use amnav_render::{TraceRow, TrialRow, TRACE_FIGURES};
use std::fmt::Write as _;

/// Seeds traced, so that one of them can be pictured.
const TRACED: u32 = 16;

/// What later sections reuse.
pub struct Findings {
    pub markdown: String,
    pub headline: Vec<String>,
    /// The pictured instance's seed.
    pub seed: u32,
    /// Per seed, the slot table its memory recalls on X1..X8 after trial 3 and after trial 6.
    pub learned3: Vec<u32>,
    pub learned6: Vec<u32>,
    /// Where the results differ from the paper's, in sentences.
    pub differences: Vec<String>,
}

/// The slot table a memory recalls on the eight canonical situations: for a slot-based rule
/// its own table when it recalls every slot exactly, and in general what it does there.
/// `tie` is the fixed-point tie rule (`FixedParams::tie_rule`).
pub fn recalled_table(state: &State, tie: u32) -> u32 {
    (0..8).fold(0, |code, n| {
        with_slot(
            code,
            n,
            recall(
                &state.w,
                canonical_situation(n),
                tie,
                slot_action(state.slots, n),
            ),
        )
    })
}

/// The trials of the schedule: (last trial of the run, retreat distance, what changed).
fn schedule(default: f64) -> [(u32, f64, &'static str); 4] {
    [
        (3, default, "defaults (Figs. 8a-c)"),
        (
            4,
            default * 2.0,
            "retreat doubled: more sensitive to punishment (Fig. 8d)",
        ),
        (5, default / 2.0, "retreat halved: less sensitive (Fig. 8e)"),
        (6, default, "back to the defaults (Fig. 8f)"),
    ]
}

fn path_m(r: &TrialRecord) -> f64 {
    len_to_metres(r.path_length() as i64)
}

/// The six trials' phases: (last trial of the run, retreat distance, what changed, params).
type Phases = Vec<(u32, f64, &'static str, Params)>;

/// What the schedule's batches left: six records per seed, the traced instances' traces, the
/// tables recalled after trial 3 and after trial 6, and the phases run.
struct Schedule {
    records: Vec<TrialRecord>,
    traces: Vec<Vec<amnav_kernel::layout::TraceEntry>>,
    learned3: Vec<u32>,
    learned6: Vec<u32>,
    phases: Phases,
}

/// Runs the schedule: a batch per phase, each going on from the states the last one ended
/// with.
fn train(
    ctx: &mut Context,
    w: &amnav_engine::model::world::World,
    base: &Params,
    n: u32,
    traced: &[usize],
) -> Result<Schedule> {
    let tie = base.to_fixed().tie_rule;
    let mut records = vec![TrialRecord::default(); n as usize * 6];
    let mut traces: Vec<Vec<amnav_kernel::layout::TraceEntry>> = vec![Vec::new(); traced.len()];
    let mut states: Option<Vec<State>> = None;
    let mut learned3 = Vec::new();
    let mut phases = Vec::new();
    for (last, retreat, what) in schedule(base.retreat_distance) {
        let mut p = base.clone();
        p.trials = last;
        p.retreat_distance = retreat;
        let batch = Batch::seeds(w.clone(), p.clone(), 0..n);
        let mut compiled = batch.compile()?;
        if let Some(s) = &states {
            compiled.resume(s);
        }
        let out = ctx.run(
            &format!("learning, trials to {last}"),
            &compiled,
            traced,
            true,
        )?;
        for i in 0..n as usize {
            let first = if last == 3 { 0 } else { last as usize - 1 };
            for t in first..last as usize {
                records[i * 6 + t] = *out.record(i, t);
            }
        }
        for (k, &i) in traced.iter().enumerate() {
            traces[k].extend_from_slice(&out.traces[&i]);
        }
        if last == 3 {
            learned3 = out.states.iter().map(|s| recalled_table(s, tie)).collect();
        }
        phases.push((last, retreat, what, p));
        states = Some(out.states);
    }
    let final_states = states.unwrap_or_default();
    let learned6: Vec<u32> = final_states
        .iter()
        .map(|s| recalled_table(s, tie))
        .collect();
    Ok(Schedule {
        records,
        traces,
        learned3,
        learned6,
        phases,
    })
}

/// The representative instance: of the traced seeds whose six trials all reach the target,
/// the one with the median improvement of trial 6 over trial 1; with how many there were.
fn representative(records: &[TrialRecord], traced: &[usize]) -> (usize, usize) {
    let reached_all = |i: usize| {
        records[i * 6..i * 6 + 6]
            .iter()
            .all(|r| r.outcome == OUTCOME_REACHED)
    };
    let mut candidates: Vec<(f64, usize)> = traced
        .iter()
        .copied()
        .filter(|&i| reached_all(i))
        .map(|i| {
            (
                1.0 - records[i * 6 + 5].decisions as f64 / records[i * 6].decisions as f64,
                i,
            )
        })
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let pick = candidates
        .get(candidates.len().saturating_sub(1) / 2)
        .map_or(0, |c| c.1);
    (pick, candidates.len())
}

/// The traced instance's trials (`mine`) as the table's rows, each with its phase's retreat
/// and setting.
fn instance_rows(phases: &Phases, mine: &[TrialRecord]) -> Vec<Vec<String>> {
    phases
        .iter()
        .zip(0..)
        .flat_map(|((last, retreat, what, _), k)| {
            let first = if k == 0 { 0 } else { *last as usize - 1 };
            (first..*last as usize).map(move |t| (t, *retreat, *what))
        })
        .map(|(t, retreat, what)| {
            let r = &mine[t];
            vec![
                (t + 1).to_string(),
                format!("{retreat} m"),
                what.to_string(),
                outcome_word(r).into(),
                r.decisions.to_string(),
                format!("{:.2}", path_m(r)),
                (r.counts.obstacle_punishments
                    + r.counts.target_punishments
                    + r.counts.stall_punishments)
                    .to_string(),
                r.counts.retreats.to_string(),
                r.counts.rewards.to_string(),
            ]
        })
        .collect()
}

/// Section 3's one instance: its six trials in a table, against the paper's robot, and its
/// paths.
fn one_instance(
    ctx: &Context,
    w: &amnav_engine::model::world::World,
    seed: u32,
    (traced, candidates): (usize, usize),
    phases: &Phases,
    mine: &[TrialRecord],
    rows6: &[TraceRow],
) -> Result<String> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "### One instance\n\nSeed {seed}: of seeds 0-{}, the {} whose six trials all reach the \
         target, the one with the median improvement of trial 6 over trial 1 (a typical \
         instance, not the best).\n",
        traced.saturating_sub(1),
        candidates
    );
    let rows = instance_rows(phases, mine);
    md += &table(
        &[
            "trial",
            "retreat",
            "setting",
            "outcome",
            "decisions",
            "path (m)",
            "punishments",
            "retreats",
            "rewards",
        ],
        &rows,
    );
    let gain = |a: u32, b: u32| 100.0 * (1.0 - b as f64 / a as f64);
    let _ = writeln!(
        md,
        "\nThis instance: trial 1 took {} decisions, trial 3 {} ({:.1}% fewer) and trial 6 {} \
         ({:.1}% fewer). The paper's robot: {PAPER_FIRST} decisions in Fig. 8a and {PAPER_LAST} \
         in Fig. 8f, {:.1}% fewer.\n",
        mine[0].decisions,
        mine[2].decisions,
        gain(mine[0].decisions, mine[2].decisions),
        mine[5].decisions,
        gain(mine[0].decisions, mine[5].decisions),
        gain(PAPER_FIRST, PAPER_LAST),
    );
    let path = ctx.figure("learning_paths.png");
    paths(
        &path,
        w,
        phases[0].3.dt,
        &format!("Six trials of seed {seed} in sparse6 (Fig. 8a-f)"),
        rows6,
        6,
        ctx.long,
    )?;
    md += &image("the six trials' paths", &path);

    Ok(md)
}

/// Every trial over all instances, in a table.
fn over_instances(s6: &amnav::report::Summary, phases: &Phases) -> String {
    let rows: Vec<Vec<String>> = s6
        .trials
        .iter()
        .zip(phases.iter().flat_map(|(last, retreat, _, _)| {
            let k = if *last == 3 { 3 } else { 1 };
            std::iter::repeat_n(*retreat, k)
        }))
        .map(|(t, retreat)| {
            vec![
                t.trial.to_string(),
                format!("{retreat} m"),
                format!(
                    "{} ({} of {})",
                    percent(t.reached, t.instances),
                    t.reached,
                    t.instances
                ),
                num(t.spl, 3),
                num(t.decisions_median, 0),
                format!("{}-{}", num(t.decisions_p25, 0), num(t.decisions_p75, 0)),
                format!("{:.1}", t.mean_obstacle_punishments),
                format!("{:.1}", t.mean_target_punishments),
                format!("{:.1}", t.mean_stall_punishments),
                format!("{:.1}", t.mean_collisions),
            ]
        })
        .collect();
    table(
        &[
            "trial",
            "retreat",
            "reached",
            "SPL",
            "decisions median",
            "inter-quartile range",
            "obstacle punishments (mean)",
            "target punishments",
            "stall punishments",
            "collisions",
        ],
        &rows,
    )
}

/// The improvement of trials 3 and 6 over trial 1, beside the one instance's and the paper's.
fn improvements(
    s3: &amnav::report::Summary,
    s6: &amnav::report::Summary,
    mine: &[TrialRecord],
) -> String {
    let gain = |a: u32, b: u32| 100.0 * (1.0 - b as f64 / a as f64);
    let pct = |v: Option<f64>| num(v.map(|v| 100.0 * v), 1);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\nDecisions are over the instances that reached the target. The improvement \
         1 - decisions(trial k) / decisions(trial 1), over the instances that reached the target \
         in both trials:\n"
    );
    let versus = |label: &str, s: &amnav::report::Summary, t: usize| {
        vec![
            label.to_string(),
            format!("{}%", pct(s.improvement.median)),
            format!("{}% to {}%", pct(s.improvement.p25), pct(s.improvement.p75)),
            s.improvement.n.to_string(),
            format!(
                "{} → {}: {:.1}%",
                mine[0].decisions,
                mine[t].decisions,
                gain(mine[0].decisions, mine[t].decisions)
            ),
        ]
    };
    let imp_rows = vec![
        versus("trial 3 over trial 1 (the abstract's comparison)", s3, 2),
        versus("trial 6 over trial 1 (Fig. 8a against 8f)", s6, 5),
        vec![
            "the paper, one robot".into(),
            format!("{:.1}%", gain(PAPER_FIRST, PAPER_LAST)),
            "–".into(),
            "1".into(),
            format!("{PAPER_FIRST} → {PAPER_LAST} (Fig. 8a → 8f)"),
        ],
    ];
    md += &table(
        &[
            "comparison",
            "median improvement",
            "inter-quartile range",
            "instances",
            "one instance",
        ],
        &imp_rows,
    );
    let ratio_median = |t: usize| s6.trials[t].decisions_median;
    let _ = writeln!(
        md,
        "\nThe median decisions of trial 1 and trial 6 over all instances are {} and {}; the \
         paper's single robot took {PAPER_FIRST} and {PAPER_LAST}. The worlds differ (the \
         paper's scene is not published), so the decisions themselves are not comparable; the \
         relative improvement is.\n",
        num(ratio_median(0), 0),
        num(ratio_median(5), 0)
    );
    md
}

/// The headline and the difference from the paper.
fn findings(
    n: u32,
    s3: &amnav::report::Summary,
    s6: &amnav::report::Summary,
) -> (Vec<String>, Vec<String>) {
    let gain = |a: u32, b: u32| 100.0 * (1.0 - b as f64 / a as f64);
    let pct = |v: Option<f64>| num(v.map(|v| 100.0 * v), 1);
    let headline = vec![
        format!(
            "Learning (section 3, {n} instances in sparse6): trial 1 reached the target in {}, trial 3 in {}, trial 6 in {}; median decisions {} → {} → {}; median improvement of trial 3 over trial 1 {}% (n = {}), of trial 6 over trial 1 {}% (n = {}); the paper's one robot: {:.1}% ({PAPER_FIRST} → {PAPER_LAST}).",
            percent(s6.trials[0].reached, n as usize),
            percent(s6.trials[2].reached, n as usize),
            percent(s6.trials[5].reached, n as usize),
            num(s6.trials[0].decisions_median, 0),
            num(s6.trials[2].decisions_median, 0),
            num(s6.trials[5].decisions_median, 0),
            pct(s3.improvement.median),
            s3.improvement.n,
            pct(s6.improvement.median),
            s6.improvement.n,
            gain(PAPER_FIRST, PAPER_LAST)
        ),
    ];
    let paper = gain(PAPER_FIRST, PAPER_LAST) / 100.0;
    let place = |lo: Option<f64>, hi: Option<f64>| match (lo, hi) {
        (Some(lo), Some(_)) if paper < lo => "below the engine's inter-quartile range",
        (Some(_), Some(hi)) if paper > hi => "above the engine's inter-quartile range",
        (Some(_), Some(_)) => "inside the engine's inter-quartile range",
        _ => "beside no engine figure (too few instances reached the target in both trials)",
    };
    let differences = vec![format!(
        "Learning: the paper's one robot needed {:.1}% fewer decisions in Fig. 8f than in Fig. 8a. \
         Over {n} instances the engine's median improvement of trial 6 over trial 1 is {}% \
         (inter-quartile range {}% to {}%), so the paper's figure lies {}; of trial 3 over \
         trial 1, {}%. Learning does not reach the target every time: trial 1 reached it in {} \
         of instances and trial 6 in {}.",
        100.0 * paper,
        pct(s6.improvement.median),
        pct(s6.improvement.p25),
        pct(s6.improvement.p75),
        place(s6.improvement.p25, s6.improvement.p75),
        pct(s3.improvement.median),
        percent(s6.trials[0].reached, n as usize),
        percent(s6.trials[5].reached, n as usize),
    )];
    (headline, differences)
}

pub fn run(ctx: &mut Context) -> Result<Findings> {
    let scale = ctx.scale;
    let w = world("sparse6")?;
    let n = scale.seeds;
    let base = params(Preset::Default, scale.max_decisions, 3, &[])?;
    let traced: Vec<usize> = (0..TRACED.min(n) as usize).collect();
    let run = train(ctx, &w, &base, n, &traced)?;
    let (pick, candidates) = representative(&run.records, &traced);
    let seed = pick as u32;
    let mine = &run.records[pick * 6..pick * 6 + 6];

    let mut md = String::from("## 3. Learning over trials (Fig. 8)\n\n");
    let _ = writeln!(
        md,
        "The paper trained one robot over six runs in one scene, each run starting with the \
         memory the last one ended with: runs a-c with one setting, run d with a higher \
         sensitivity to punishment (the robot retreats further), run e with a lower one, and \
         run f as before. The engine does the same on `sparse6`, with the default parameters and \
         a random initial memory: trials 1-3 at the defaults (retreat {} m), trial 4 with \
         the retreat doubled, trial 5 with it halved, trial 6 at the default again. Each change \
         is a new batch that goes on from the states the last one ended with.\n",
        base.retreat_distance
    );
    let k = traced.iter().position(|&i| i == pick).unwrap_or(0);
    let rows6 = ctx.trace_rows(&format!("learning_seed{seed}"), &base, &run.traces[k])?;
    md += &one_instance(
        ctx,
        &w,
        seed,
        (traced.len(), candidates),
        &run.phases,
        mine,
        &rows6,
    )?;

    // Over all instances.
    let all: Vec<usize> = (0..n as usize).collect();
    // Every instance runs in sparse6 with the default robot: one shortest path for SPL.
    let defaults = Params::default();
    let shortest = vec![w.shortest_path(defaults.radius, defaults.target_radius); n as usize];
    let s6 = summarise(&run.records, 6, &all, 6, &shortest);
    let s3 = summarise(&run.records, 6, &all, 3, &shortest);
    let _ = writeln!(md, "\n### Over {n} instances (seeds 0-{})\n", n - 1);
    md += &over_instances(&s6, &run.phases);
    md += &improvements(&s3, &s6, mine);
    let trial_rows = TrialRow::of(&s6.trials);
    let path = ctx.figure("learning_over_trials.png");
    learning(
        &path,
        &format!("{n} instances in sparse6 over the six trials"),
        &trial_rows,
        ctx.long,
    )?;
    md += &image("success and decisions per trial", &path);
    md.push('\n');
    md += &plots(ctx, seed, &rows6)?;

    let (headline, differences) = findings(n, &s3, &s6);
    Ok(Findings {
        markdown: md,
        headline,
        seed,
        learned3: run.learned3,
        learned6: run.learned6,
        differences,
    })
}

/// How often the rotational difference changes sign within a trial.
fn zero_crossings(rows: &[&TraceRow]) -> usize {
    rows.windows(2)
        .filter(|w| (w[0].rd_deg < 0.0) != (w[1].rd_deg < 0.0))
        .count()
}

/// Section 4: the paper's plots for the pictured instance, trial 1 against trial 6.
fn plots(ctx: &Context, seed: u32, rows: &[TraceRow]) -> Result<String> {
    let mut md = String::from("## 4. The paper's plots (Figs. 9-12)\n\n");
    let _ = writeln!(
        md,
        "For seed {seed} of section 3, trial 1 (the paper's Fig. 8a) against trial 6 (Fig. 8f). \
         The paper plots these against time; one decision is a fixed time step, so the x axis \
         is the decision number.\n"
    );
    // The paper's order: wheels (Fig. 9a), distance (9b, 11), direction (10, 12).
    let paper_figs = [
        ("wheels.png", "Fig. 9a"),
        ("distance.png", "Figs. 9b and 11"),
        ("direction.png", "Figs. 10 and 12"),
    ];
    for (file, paper) in paper_figs {
        let Some((_, what, unit, quantities)) = TRACE_FIGURES.iter().find(|f| f.0 == file) else {
            continue;
        };
        let path = ctx.figure(&format!("plot_{file}"));
        over_decisions(
            &path,
            &format!("{what}, seed {seed}, trials 1 and 6 ({paper})"),
            unit,
            quantities,
            rows,
            &[1, 6],
            ctx.long,
        )?;
        md += &image(&format!("{what} ({paper})"), &path);
    }
    let trial = |t: usize| -> Vec<&TraceRow> { rows.iter().filter(|r| r.trial == t).collect() };
    let (first, last) = (trial(1), trial(6));
    let mean_abs =
        |r: &[&TraceRow]| r.iter().map(|r| r.rd_deg.abs()).sum::<f64>() / r.len().max(1) as f64;
    let switches = |r: &[&TraceRow]| {
        r.windows(2)
            .filter(|w| w[0].v_left != w[1].v_left || w[0].v_right != w[1].v_right)
            .count()
    };
    let rows = vec![
        vec![
            "decisions".into(),
            first.len().to_string(),
            last.len().to_string(),
        ],
        vec![
            "sign changes of the rotational difference".into(),
            zero_crossings(&first).to_string(),
            zero_crossings(&last).to_string(),
        ],
        vec![
            "mean absolute rotational difference (degrees)".into(),
            format!("{:.1}", mean_abs(&first)),
            format!("{:.1}", mean_abs(&last)),
        ],
        vec![
            "changes of wheel speeds between decisions".into(),
            switches(&first).to_string(),
            switches(&last).to_string(),
        ],
    ];
    md += "\nThe paper reads smoothness off Figs. 10 and 12 (\"at many points crosses zero\"); \
           counted here:\n\n";
    md += &table(&["", "trial 1", "trial 6"], &rows);
    md.push('\n');
    Ok(md)
}
