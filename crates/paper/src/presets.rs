//! Sections 5 and 7: the presets side by side on every shipped world, with the evidence for
//! why the literal reading does worse, and what each does in the dead end (`trap`).

use super::{image, num, params, percent, table, worlds, Context};
use amnav::report::summarise;
use amnav_engine::batch::{Batch, Outcome};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::progress::Progress;
use amnav_kernel::cpu::memory::{recall, slot_action};
use amnav_kernel::cpu::trial::{advance, build_memory, Policy};
use amnav_kernel::cpu::Scene;
use amnav_kernel::layout::{
    Instance, State, TrialRecord, PARAM_LEARN, PENDING, PENDING_KNOWN, STATE_DONE,
};
use bytemuck::Zeroable;
use rayon::prelude::*;
use std::fmt::Write as _;

/// The presets compared: (label, preset, settings on top).
const COMPARED: [(&str, Preset, &[&str]); 4] = [
    ("paper", Preset::Paper, &[]),
    ("default", Preset::Default, &[]),
    ("expert", Preset::Expert, &[]),
    (
        "default, memory=hebbian-verified",
        Preset::Default,
        &["memory=hebbian-verified"],
    ),
];

/// The columns of a three-trial summary row.
const PER_TRIAL: [&str; 6] = [
    "success 1",
    "success 2",
    "success 3",
    "decisions 1",
    "decisions 2",
    "decisions 3",
];

pub struct Findings {
    pub markdown: String,
    pub trap_markdown: String,
    /// Where the results differ from the paper's, in sentences.
    pub differences: Vec<String>,
    /// Lines for the findings in brief.
    pub headline: Vec<String>,
}

/// What a decision-by-decision replay on the CPU sees that the records do not hold.
#[derive(Clone, Copy, Debug, Default)]
struct Observed {
    decisions: u64,
    /// Decisions made while the target was hidden.
    hidden: u64,
    /// Memorisations (punishments with learning on).
    memorised: u64,
    /// Memorisations after which the punished situation still recalls the punished action.
    unchanged: u64,
}

impl std::ops::Add for Observed {
    type Output = Observed;
    fn add(self, o: Observed) -> Observed {
        Observed {
            decisions: self.decisions + o.decisions,
            hidden: self.hidden + o.hidden,
            memorised: self.memorised + o.memorised,
            unchanged: self.unchanged + o.unchanged,
        }
    }
}

fn punishments(s: &State) -> u32 {
    s.counts.obstacle_punishments + s.counts.target_punishments + s.counts.stall_punishments
}

/// Replays one instance a step at a time with the CPU twin, watching each memorisation.
fn replay(scene: &Scene, instance: &Instance, stride: usize) -> (Observed, Vec<TrialRecord>) {
    let p = scene.params;
    let mut state = State::zeroed();
    build_memory(scene, instance, &mut state);
    let mut records = vec![TrialRecord::default(); stride];
    let mut seen = Observed::default();
    while state.flags & STATE_DONE == 0 {
        let pending = state.pending;
        let before = punishments(&state);
        advance(
            scene,
            instance,
            &mut state,
            1,
            &mut records,
            None,
            None,
            Policy::Recall,
        );
        if pending & PENDING != 0 && punishments(&state) > before && p.flags & PARAM_LEARN != 0 {
            let slot = (pending >> 6) & 7;
            let x = (pending >> 9) & 127;
            let punished = (pending >> 4) & 3;
            let now = recall(&state.w, x, p.tie_rule, slot_action(state.slots, slot));
            seen.memorised += 1;
            seen.unchanged += (now == punished) as u64;
        }
        if state.pending & PENDING != 0 {
            seen.decisions += 1;
            seen.hidden += (state.pending & PENDING_KNOWN == 0) as u64;
        }
    }
    (seen, records)
}

/// Replays the first `r` seeds of every world and preset on the CPU, a step at a time,
/// checking its records against the batch's: what each preset's memorisations did, summed.
fn replay_evidence(
    ctx: &mut Context,
    compiled: &amnav_engine::batch::Compiled,
    out: &Outcome,
    (worlds, presets, r): (usize, usize, usize),
    index: &(dyn Fn(usize, usize, usize) -> usize + Sync),
) -> Result<Vec<Observed>> {
    let bindings = compiled.bindings();
    let chosen: Vec<(usize, usize, usize)> = (0..worlds)
        .flat_map(|w| (0..presets).flat_map(move |p| (0..r).map(move |k| (w, p, k))))
        .collect();
    let started = std::time::Instant::now();
    let progress = Progress::start("amnav paper: replay on the CPU", chosen.len() as u64);
    let replayed: Vec<(usize, Observed)> = chosen
        .par_iter()
        .map(|&(w, p, k)| {
            let i = index(w, p, k);
            let instance = &compiled.instances[i];
            let (seen, records) = replay(&bindings.scene(instance), instance, out.stride);
            let ok = records[..] == *out.instance(i);
            progress.advance(1, seen.decisions);
            (if ok { p } else { usize::MAX }, seen)
        })
        .collect();
    progress.finish();
    ctx.runs.push((
        "replay of section 5 on the CPU, a step at a time".into(),
        chosen.len(),
        replayed.iter().map(|(_, o)| o.decisions).sum(),
        started.elapsed().as_secs_f64(),
    ));
    if replayed.iter().any(|(p, _)| *p == usize::MAX) {
        return Err(Error::Paper {
            section: "section 5".into(),
            reason: format!(
                "the CPU replay disagrees with the batch's records on {}",
                ctx.backend.describe()
            ),
        });
    }
    Ok((0..presets)
        .map(|p| {
            replayed
                .iter()
                .filter(|(q, _)| *q == p)
                .fold(Observed::default(), |a, (_, o)| a + *o)
        })
        .collect())
}

/// Section 5's table, a row per world and preset; with each preset's trial-3 instances that
/// reached the target over the worlds without a dead end, and those worlds' instances.
fn presets_table(
    all: &[amnav_engine::model::world::World],
    out: &Outcome,
    s: usize,
    index: &dyn Fn(usize, usize, usize) -> usize,
) -> (String, Vec<usize>, usize) {
    let mut rows = Vec::new();
    // Trial 3's reached instances per preset, over the worlds without a dead end.
    let mut open_reached = vec![0usize; COMPARED.len()];
    let mut open_instances = 0usize;
    for (w, world) in all.iter().enumerate() {
        if world.name != "trap" {
            open_instances += s;
        }
        for (p, (label, _, _)) in COMPARED.iter().enumerate() {
            let list: Vec<usize> = (0..s).map(|k| index(w, p, k)).collect();
            let sum = summarise(&out.records, out.stride, &list, 3, &[]);
            if world.name != "trap" {
                open_reached[p] += sum.trials[2].reached;
            }
            let mut row = vec![world.name.clone(), format!("`{label}`")];
            row.extend(sum.trials.iter().map(|t| percent(t.reached, t.instances)));
            row.extend(sum.trials.iter().map(|t| num(t.decisions_median, 0)));
            row.push(format!(
                "{}% ({})",
                num(sum.improvement.median.map(|v| 100.0 * v), 1),
                sum.improvement.n
            ));
            rows.push(row);
        }
    }
    let by_world = table(
        &[
            &["world", "preset"][..],
            &PER_TRIAL,
            &["improvement 3 over 1 (n)"],
        ]
        .concat(),
        &rows,
    );
    (by_world, open_reached, open_instances)
}

/// What the replay counted, in a table and in words: why `paper` does worse.
fn why_paper_does_worse(r: usize, evidence: &[Observed], sets: &[Params]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\n### Why `paper` does worse\n\nA replay of seeds 0-{} of every world and preset on \
         the CPU, a step at a time, counts what the records do not hold (its records equal the \
         batch's, which the run checks). A memorisation \"changes nothing\" when, after it, the \
         punished situation still recalls the punished action.\n",
        r - 1
    );
    let rows: Vec<Vec<String>> = COMPARED
        .iter()
        .zip(evidence)
        .map(|((label, _, _), o)| {
            vec![
                format!("`{label}`"),
                o.decisions.to_string(),
                o.memorised.to_string(),
                format!(
                    "{} ({})",
                    o.unchanged,
                    percent(o.unchanged as usize, o.memorised as usize)
                ),
                format!(
                    "{} ({})",
                    o.hidden,
                    percent(o.hidden as usize, o.decisions as usize)
                ),
            ]
        })
        .collect();
    md += &table(
        &[
            "preset",
            "decisions",
            "memorisations",
            "that changed nothing",
            "decisions with the target hidden",
        ],
        &rows,
    );
    let (paper, default) = (evidence[0], evidence[1]);
    let _ = writeln!(
        md,
        "\nIn words: with `paper`'s rule, {} of its {} memorisations left the punished \
         situation recalling the very action just punished, against {} of `default`'s {}. The \
         new action lands in one of eight slots, and the other seven slots' crosstalk in \
         W = Σ Xₙ Yₙᵀ outweighs it, so the next time the robot meets that situation it makes \
         the same move and is punished again. On top of that, {} of `paper`'s decisions were \
         made with the target hidden: the robot wanders with no target term at all until \
         something punishes it, and in open space nothing does (`default` reveals the target \
         at the start: {}). A retreat of one move (at most {} m) also barely leaves the spot \
         that was punished; the default walks back {} m.\n",
        percent(paper.unchanged as usize, paper.memorised as usize),
        paper.memorised,
        percent(default.unchanged as usize, default.memorised as usize),
        default.memorised,
        percent(paper.hidden as usize, paper.decisions as usize),
        percent(default.hidden as usize, default.decisions as usize),
        sets[0].v_high.abs().max(sets[0].v_low.abs()) * sets[0].dt,
        sets[1].retreat_distance,
    );
    md
}

pub fn run(ctx: &mut Context) -> Result<Findings> {
    let scale = ctx.scale;
    let all = worlds()?;
    let sets: Vec<Params> = COMPARED
        .iter()
        .map(|(_, preset, sets)| params(*preset, scale.max_decisions, 3, sets))
        .collect::<Result<_>>()?;
    let s = scale.preset_seeds as usize;
    let batch = Batch::grid(all.clone(), sets.clone(), s as u32);
    let index = |w: usize, p: usize, seed: usize| (w * sets.len() + p) * s + seed;
    let trace: Vec<usize> = (0..all.len())
        .flat_map(|w| (0..sets.len()).map(move |p| (w, p)))
        .map(|(w, p)| index(w, p, 0))
        .collect();
    let compiled = batch.compile()?;
    let out = ctx.run("presets on every world", &compiled, &trace, false)?;

    // The evidence: a CPU replay of the first seeds of every world and preset.
    let r = scale.replay_seeds.min(scale.preset_seeds) as usize;
    let evidence = replay_evidence(ctx, &compiled, &out, (all.len(), sets.len(), r), &index)?;

    let mut md = String::from("## 5. The presets side by side\n\n");
    let _ = writeln!(
        md,
        "Each preset on every shipped world, seeds 0-{}, three trials of at most {} decisions. \
         `paper` is the literal reading (Hebbian memorisation by slot replacement, a retreat \
         of one move, the target hidden until the first punishment, punishment for any lost \
         progress, no stall rule); `default` is the working variant; `expert` is Table 3 with \
         learning off; the last is the default with memorisation by slot replacement checked \
         against recall. Success is the share of instances that reached the target; decisions \
         are the median over those that did; improvement is the median of 1 - decisions(3) / \
         decisions(1) over the instances that reached the target in both.\n",
        s - 1,
        scale.max_decisions
    );
    let (by_world, open_reached, open_instances) = presets_table(&all, &out, s, &index);
    md += &by_world;
    md += &why_paper_does_worse(r, &evidence, &sets);
    let paper = evidence[0];

    // Section 7: the dead end.
    let trap = all.iter().position(|w| w.name == "trap");
    let mut tm = String::from("## 7. The dead end (`trap`)\n\n");
    let mut trap_line = None;
    if let Some(w) = trap {
        let (text, line) = dead_end(ctx, &batch, &out, w, s, &index)?;
        tm += &text;
        trap_line = Some(line);
    } else {
        tm += "The shipped worlds hold no `trap`.\n\n";
    }
    let share = |p: usize| percent(open_reached[p], open_instances);
    let open = all.iter().filter(|w| w.name != "trap").count();
    let mut headline = vec![format!(
        "Presets (section 5, {s} seeds per world): in trial 3, over the {open} worlds without a dead end, `paper` reached the target in {}, `default` in {}, `expert` in {} and `hebbian-verified` in {}; {} of `paper`'s memorisations left the punished action in place.",
        share(0),
        share(1),
        share(2),
        share(3),
        percent(paper.unchanged as usize, paper.memorised as usize)
    )];
    headline.extend(trap_line);
    let differences = vec![format!(
        "The paper's rules read literally: the paper reports a robot that learned to reach its \
         target. The `paper` preset reaches it in trial 3 in {} of instances over the {open} \
         worlds without a dead end, against {} for `default`: the literal reading does not \
         reproduce the paper's success, for the reasons section 5 counts. The engine's \
         defaults are the variant that does.",
        share(0),
        share(1)
    )];
    Ok(Findings {
        markdown: md,
        trap_markdown: tm,
        differences,
        headline,
    })
}

/// Each preset's paths of seed 0 in `trap`, as figures.
fn trap_paths(
    ctx: &Context,
    batch: &Batch,
    out: &Outcome,
    w: usize,
    index: &dyn Fn(usize, usize, usize) -> usize,
) -> Result<String> {
    let world = &batch.worlds[w];
    let mut md = String::new();
    for (p, (label, _, _)) in COMPARED.iter().enumerate() {
        let i = index(w, p, 0);
        let params = &batch.params[p];
        let name = format!("trap_{}", label.split(',').next().unwrap_or(label));
        let name = if p == 3 {
            "trap_hebbian-verified".to_string()
        } else {
            name
        };
        let rows = ctx.trace_rows(&name, params, &out.traces[&i])?;
        let path = ctx.figure(&format!("{name}.png"));
        let r = &out.instance(i)[..3];
        amnav_render::figures::paths(
            &path,
            world,
            params.dt,
            &format!(
                "{label} in trap, seed 0: {}",
                r.iter()
                    .map(|r| format!("{} ({})", super::outcome_word(r), r.decisions))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            &rows,
            3,
            ctx.long,
        )?;
        md += &image(&format!("{label} in trap"), &path);
    }
    Ok(md)
}

/// Each compared preset's row in the trap (its success and median decisions by trial, its
/// collisions and stall punishments per trial), and its success by trial.
fn dead_end_rows(
    out: &Outcome,
    w: usize,
    s: usize,
    index: &dyn Fn(usize, usize, usize) -> usize,
) -> (Vec<Vec<String>>, Vec<Vec<f64>>) {
    let mut rows = Vec::new();
    let mut success = Vec::new();
    for (p, (label, _, _)) in COMPARED.iter().enumerate() {
        let list: Vec<usize> = (0..s).map(|k| index(w, p, k)).collect();
        let sum = summarise(&out.records, out.stride, &list, 3, &[]);
        let mean = |f: fn(&TrialRecord) -> u32| {
            list.iter()
                .map(|&i| (0..3).map(|t| f(out.record(i, t)) as f64).sum::<f64>())
                .sum::<f64>()
                / (3 * list.len()) as f64
        };
        let mut row = vec![format!("`{label}`")];
        row.extend(sum.trials.iter().map(|t| percent(t.reached, t.instances)));
        row.extend(sum.trials.iter().map(|t| num(t.decisions_median, 0)));
        row.push(format!("{:.0}", mean(|r| r.counts.collisions)));
        row.push(format!("{:.0}", mean(|r| r.counts.stall_punishments)));
        success.push(
            sum.trials
                .iter()
                .map(|t| t.success_rate)
                .collect::<Vec<_>>(),
        );
        rows.push(row);
    }
    (rows, success)
}

/// What the default preset's success by trial in the trap says of learning.
fn learning_verdict(success: &[f64]) -> &'static str {
    if success.iter().all(|&v| v == 0.0) {
        "Learning does not get out of the dead end either."
    } else if success[2] < success[0] {
        "So learning does get out of the dead end, but it does not get better at it: the \
         default's success falls from trial 1 to trial 3."
    } else if success[2] > success[0] {
        "Learning gets out of the dead end, and more often with each trial."
    } else {
        "Learning gets out of the dead end as often in trial 3 as in trial 1."
    }
}

fn dead_end(
    ctx: &Context,
    batch: &Batch,
    out: &Outcome,
    w: usize,
    s: usize,
    index: &dyn Fn(usize, usize, usize) -> usize,
) -> Result<(String, String)> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "The paper leaves concave obstacles out: \"the robot does not realize limit cycles\", \
         and its rules cannot get out of a dead end. `trap` puts a U-shaped pocket, open \
         towards the start, between the start and the target. Each preset, seeds 0-{}, three \
         trials:\n",
        s - 1
    );
    let (rows, success) = dead_end_rows(out, w, s, index);
    md += &table(
        &[
            &["preset"][..],
            &PER_TRIAL,
            &["collisions per trial", "stall punishments per trial"],
        ]
        .concat(),
        &rows,
    );
    let best = |p: usize| success[p].iter().cloned().fold(0.0, f64::max) * 100.0;
    let _ = writeln!(
        md,
        "\nTable 3 with learning off (`expert`) reaches the target in {:.1}% of trials at best, \
         `paper` in {:.1}%; learning with the default rules reaches it in {:.1}% by trial 3 \
         ({:.1}% in trial 1), and `hebbian-verified` in {:.1}%. {} The paths of seed 0:\n",
        best(2),
        best(0),
        success[1][2] * 100.0,
        success[1][0] * 100.0,
        success[3][2] * 100.0,
        learning_verdict(&success[1]),
    );
    md += &trap_paths(ctx, batch, out, w, index)?;
    md.push('\n');
    let line = format!(
        "Dead end (section 7, trap): trial 3 reached the target with `paper` in {:.1}%, `default` in {:.1}% (trial 1: {:.1}%), `expert` in {:.1}%, `hebbian-verified` in {:.1}%.",
        success[0][2] * 100.0,
        success[1][2] * 100.0,
        success[1][0] * 100.0,
        success[2][2] * 100.0,
        success[3][2] * 100.0
    );
    Ok((md, line))
}
