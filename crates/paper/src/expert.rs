//! Sections 1 and 2: the paper's expert memories (Tables 2 and 3, Fig. 6) with learning off,
//! and how Table 3's memory generalises to the situations outside X1..X8 (Fig. 7).

use super::{image, outcome_word, params, table, worlds, Context};
use amnav_engine::batch::{Batch, Job};
use amnav_engine::error::Result;
use amnav_engine::model::params::{Init, Preset};
use amnav_kernel::cpu::memory::{
    action_components, build_weights, output_sum, recall, slot_action,
};
use amnav_kernel::cpu::situation::{
    canonical_situation, component, encode, X_BIAS, X_NO, X_OF, X_OL, X_OR, X_TL, X_TR,
};
use amnav_kernel::cpu::sonar::{sense, NoiseKey};
use amnav_kernel::fixed::len_to_metres;
use amnav_kernel::layout::{TrialRecord, TIE_POSITIVE};
use std::fmt::Write as _;

/// The components of X, in order.
pub const X_NAMES: [&str; 7] = ["1", "OL", "OF", "OR", "NO", "TL", "TR"];

/// What the later sections reuse.
pub struct Findings {
    pub markdown: String,
    /// Table 3's record in each shipped world, by world name.
    pub table3: Vec<(String, TrialRecord)>,
    /// Where the results differ from the paper's, in sentences.
    pub differences: Vec<String>,
}

/// An action as its two wheel signs, `(+,-)`.
pub fn action_name(a: u32) -> String {
    let (l, r) = action_components(a);
    let s = |v: i32| if v > 0 { "+" } else { "-" };
    format!("({},{})", s(l), s(r))
}

/// What an action does, in words.
fn action_words(a: u32) -> &'static str {
    ["forward", "turn right", "turn left", "slow forward"][a as usize]
}

/// A situation by its firing components, e.g. `OL·OF·TR`.
pub fn situation_name(x: u32) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for (bit, name) in [
        (X_OL, "OL"),
        (X_OF, "OF"),
        (X_OR, "OR"),
        (X_NO, "NO"),
        (X_TL, "TL"),
        (X_TR, "TR"),
    ] {
        if x & bit != 0 {
            parts.push(name);
        }
    }
    parts.join("·")
}

/// W as a markdown table: a row per X component, a column per Y component.
fn weights_table(w: &[i32; 21]) -> String {
    let rows: Vec<Vec<String>> = (0..7)
        .map(|i| {
            let mut r = vec![format!("**{}**", X_NAMES[i])];
            r.extend((0..3).map(|j| w[i * 3 + j].to_string()));
            r
        })
        .collect();
    table(&["W (row: X, column: Y)", "1", "LWV", "RWV"], &rows)
}

/// Each canonical situation with its stored action, the output sums and the recalled action.
fn recall_table(slots: u32) -> (String, usize) {
    let w = build_weights(slots);
    let mut exact = 0;
    let rows: Vec<Vec<String>> = (0..8)
        .map(|n| {
            let x = canonical_situation(n);
            let stored = slot_action(slots, n);
            let got = recall(&w, x, TIE_POSITIVE, stored);
            exact += (got == stored) as usize;
            vec![
                format!("X{}", n + 1),
                situation_name(x),
                action_name(stored),
                output_sum(&w, x, 1).to_string(),
                output_sum(&w, x, 2).to_string(),
                action_name(got),
            ]
        })
        .collect();
    (
        table(
            &[
                "slot",
                "situation",
                "stored Y",
                "(WᵀX) LWV",
                "(WᵀX) RWV",
                "recalled",
            ],
            &rows,
        ),
        exact,
    )
}

/// Section 1's batch: Table 2 in `empty`, then Table 3 in every shipped world; returns it with
/// the index of `empty`.
fn expert_batch(max_decisions: u32) -> Result<(Batch, usize)> {
    let all = worlds()?;
    let table2 = params(Preset::Expert, max_decisions, 1, &["init=table2"])?;
    let table3 = params(Preset::Expert, max_decisions, 1, &[])?;
    // Instance 0: Table 2 in empty; then Table 3 in every world. A fixed memory with learning
    // off draws no random number, so one seed says all.
    let empty = all.iter().position(|w| w.name == "empty").unwrap_or(0);
    let mut jobs = vec![Job {
        robot: 0,
        world: empty,
        params: 0,
        seed: 0,
    }];
    jobs.extend((0..all.len()).map(|world| Job {
        robot: 0,
        world,
        params: 1,
        seed: 0,
    }));
    let batch = Batch {
        worlds: all,
        params: vec![table2, table3],
        jobs,
    };
    Ok((batch, empty))
}

pub fn run(ctx: &mut Context) -> Result<Findings> {
    let (batch, empty) = expert_batch(ctx.scale.max_decisions)?;
    let trace: Vec<usize> = (0..batch.jobs.len()).collect();
    let compiled = batch.compile()?;
    let out = ctx.run("expert memories", &compiled, &trace, false)?;

    let mut md = String::from("## 1. The expert memories (the paper's Tables 2 and 3, Fig. 6)\n\n");
    md += "The paper first tested the associative memory with hand-written situation-action \
           pairs and no learning: Table 2 seeks the target only (Fig. 6a, no obstacles); \
           Table 3 adds obstacle avoidance (Fig. 6b). Here both run with learning off (the \
           `expert` preset), Table 2 in `empty` and Table 3 in every shipped world.\n\n";
    let (rows, table3_records, figures) = paths(ctx, &batch, &out)?;
    md += &table(
        &[
            "memory",
            "world",
            "outcome",
            "decisions",
            "path (m)",
            "final distance (m)",
            "collisions",
            "obstacle punishments",
            "target punishments",
        ],
        &rows,
    );
    md += "\nPunishments are counted but change nothing with learning off. The paths (start: \
           black triangle; target: circled cross; punished decisions: red crosses, the first \
           marked P):\n\n";
    md += &figures;
    let in_empty: Vec<u32> = batch
        .jobs
        .iter()
        .enumerate()
        .filter(|(_, j)| j.world == empty)
        .map(|(i, _)| out.record(i, 0).decisions)
        .collect();
    let (code2, code3) = (
        Init::Table2.code().unwrap_or(0),
        Init::Table3.code().unwrap_or(0),
    );
    let no_slots = [0, 4].map(|n| (slot_action(code2, n), slot_action(code3, n)));
    if in_empty.len() == 2 && in_empty[0] == in_empty[1] && no_slots.iter().all(|(a, b)| a == b) {
        let _ = writeln!(
            md,
            "\nIn `empty` no sonar fires on the way, so Table 3 acts as Table 2 does (both give \
             {} for NO·TR and {} for NO·TL): the same path, decision for decision.",
            action_name(no_slots[0].0),
            action_name(no_slots[1].0)
        );
    }
    md += &weights(code2, code3);
    md += &generalisation(&batch, &compiled, &out, code3);
    let differences = vec![table3_difference(&table3_records)];
    Ok(Findings {
        markdown: md,
        differences,
        table3: table3_records,
    })
}

/// Section 1's paths: a table row each, each world's Table 3 record, and their figures.
type Paths = (Vec<Vec<String>>, Vec<(String, TrialRecord)>, String);

/// Draws section 1's paths, and gives back their rows, Table 3's records and the figures.
fn paths(ctx: &mut Context, batch: &Batch, out: &amnav_engine::batch::Outcome) -> Result<Paths> {
    let mut rows = Vec::new();
    let mut table3_records = Vec::new();
    let mut figures = String::new();
    for (i, job) in batch.jobs.iter().enumerate() {
        let w = &batch.worlds[job.world];
        let r = *out.record(i, 0);
        let name = if job.params == 0 {
            "Table 2"
        } else {
            "Table 3"
        };
        rows.push(vec![
            name.to_string(),
            w.name.clone(),
            outcome_word(&r).into(),
            r.decisions.to_string(),
            format!("{:.2}", len_to_metres(r.path_length() as i64)),
            format!("{:.2}", len_to_metres(r.final_distance as i64)),
            r.counts.collisions.to_string(),
            r.counts.obstacle_punishments.to_string(),
            r.counts.target_punishments.to_string(),
        ]);
        if job.params == 1 {
            table3_records.push((w.name.clone(), r));
        }
        let file = format!("expert_{}_{}", name.replace(' ', "").to_lowercase(), w.name);
        let p = &batch.params[job.params];
        let trace_rows = ctx.trace_rows(&file, p, &out.traces[&i])?;
        let path = ctx.figure(&format!("{file}.png"));
        amnav_render::figures::paths(
            &path,
            w,
            p.dt,
            &format!(
                "{name} (learning off) in {}: {}, {} decisions",
                w.name,
                outcome_word(&r),
                r.decisions
            ),
            &trace_rows,
            1,
            ctx.long,
        )?;
        let _ = write!(
            figures,
            "{}",
            image(&format!("{name} in {}", w.name), &path)
        );
    }
    Ok((rows, table3_records, figures))
}

/// The weight matrices the engine built for Tables 2 and 3, beside the paper's, and their
/// recall of the canonical situations.
fn weights(code2: u32, code3: u32) -> String {
    let mut md = String::new();
    let (t2, exact2) = recall_table(code2);
    let (t3, exact3) = recall_table(code3);
    let w2 = build_weights(code2);
    md += "\n### The weight matrices the engine built\n\n";
    md += "W = Σₙ Xₙ Yₙᵀ over the eight slots (X = (1, OL, OF, OR, NO, TL, TR), \
           Y = (1, LWV, RWV)). **Table 2** (slot table code ";
    let _ = writeln!(md, "{code2}):\n");
    md += &weights_table(&w2);
    let paper_rows: [[i32; 7]; 3] = [
        [8, -4, -4, -4, -4, 0, 0],
        [0, 0, 0, 0, 0, -8, 8],
        [0, 0, 0, 0, 0, 8, -8],
    ];
    let engine_rows: Vec<[i32; 7]> = (0..3)
        .map(|j| std::array::from_fn(|i| w2[i * 3 + j]))
        .collect();
    let same = (0..3).all(|j| engine_rows[j] == paper_rows[j]);
    let _ = writeln!(
        md,
        "\nThe paper prints Wᵀ for Table 2 with the rows (8, -4, -4, -4, -4, 0, 0), \
         (0, 0, 0, 0, 0, -8, 8) and (0, 0, 0, 0, 0, 8, -8). The engine's Wᵀ rows are {}: {}.\n",
        engine_rows
            .iter()
            .map(|r| format!("{r:?}"))
            .collect::<Vec<_>>()
            .join(", "),
        if same { "identical" } else { "**they differ**" }
    );
    let _ = writeln!(
        md,
        "Recall of Table 2's canonical situations ({exact2} of 8 exact):\n"
    );
    md += &t2;
    let _ = writeln!(md, "\n**Table 3** (slot table code {code3}):\n");
    md += &weights_table(&build_weights(code3));
    let _ = writeln!(
        md,
        "\nThe copy of the paper the engine follows gives Table 3 as situation-action pairs \
         but no legible W, so there is nothing to set this one beside; its recall of the \
         canonical situations ({exact3} of 8 exact, no zero sum when all are exact):\n"
    );
    md += &t3;
    md.push('\n');
    md
}

/// Where Table 3 reached the target, and where it did not, against the paper's Fig. 6b.
fn table3_difference(table3_records: &[(String, TrialRecord)]) -> String {
    let reached: Vec<&str> = table3_records
        .iter()
        .filter(|(_, r)| r.outcome == amnav_kernel::layout::OUTCOME_REACHED)
        .map(|(n, _)| n.as_str())
        .collect();
    let failed: Vec<String> = table3_records
        .iter()
        .filter(|(_, r)| r.outcome != amnav_kernel::layout::OUTCOME_REACHED)
        .map(|(n, r)| {
            format!(
                "{n} ({} collisions in {} decisions)",
                r.counts.collisions, r.decisions
            )
        })
        .collect();
    format!(
        "Table 3: the paper's expert memory reached the target among its obstacles (Fig. 6b). \
         The engine's reaches it in {} of {} shipped worlds ({}){}.",
        reached.len(),
        table3_records.len(),
        reached.join(", "),
        if failed.is_empty() {
            String::new()
        } else {
            format!(
                "; it does not in {}: a fixed reactive table pushes into some obstacle \
                 arrangements and stays there",
                failed.join(", ")
            )
        }
    )
}

/// How often Table 3's paths met each situation: decisions per situation on every path and
/// on the paths that reached the target, with the worlds each was met in.
struct Met {
    met: [u64; 128],
    met_reaching: [u64; 128],
    total: u64,
    total_reaching: u64,
    worlds_met: Vec<Vec<String>>,
}

/// Senses each decision of Table 3's traced paths again from its pose, and counts the
/// situations met.
fn situations_met(
    batch: &Batch,
    compiled: &amnav_engine::batch::Compiled,
    out: &amnav_engine::batch::Outcome,
) -> Met {
    let bindings = compiled.bindings();
    let mut met = [0u64; 128];
    let mut met_reaching = [0u64; 128];
    let (mut total, mut total_reaching) = (0u64, 0u64);
    let mut worlds_met: Vec<Vec<String>> = vec![Vec::new(); 128];
    for (i, job) in batch.jobs.iter().enumerate() {
        if job.params != 1 {
            continue;
        }
        let scene = bindings.scene(&compiled.instances[i]);
        let range = scene.params.sensor_range;
        let reaching = out.record(i, 0).outcome == amnav_kernel::layout::OUTCOME_REACHED;
        for e in &out.traces[&i] {
            // Decision k sensed with k - 1 decisions made: the movers where they were then.
            let places = amnav_kernel::cpu::movers::place_all(&scene, e.decision - 1);
            let readings = sense::<true>(&scene, &places, e.x, e.y, e.heading, NoiseKey::default());
            let x = encode(&readings, range, e.rd, e.target_known != 0) as usize;
            met[x] += 1;
            total += 1;
            if reaching {
                met_reaching[x] += 1;
                total_reaching += 1;
            }
            let name = &batch.worlds[job.world].name;
            if !worlds_met[x].contains(name) {
                worlds_met[x].push(name.clone());
            }
        }
    }
    Met {
        met,
        met_reaching,
        total,
        total_reaching,
        worlds_met,
    }
}

/// The situation vector's bits for the target on `side` and the sonars that fired in
/// `sensors` (bit 0 the left, 1 the front, 2 the right): none firing is `NO`.
fn situation_of(side: u32, sensors: u32) -> u32 {
    let mut x = X_BIAS | side;
    if sensors & 1 != 0 {
        x |= X_OL;
    }
    if sensors & 2 != 0 {
        x |= X_OF;
    }
    if sensors & 4 != 0 {
        x |= X_OR;
    }
    if sensors == 0 {
        x |= X_NO;
    }
    x
}

/// Section 2: the 16 combinations of sensors and target side, what Table 3 recalls for each,
/// and how often Table 3's paths met each.
fn generalisation(
    batch: &Batch,
    compiled: &amnav_engine::batch::Compiled,
    out: &amnav_engine::batch::Outcome,
    code3: u32,
) -> String {
    let Met {
        met,
        met_reaching,
        total,
        total_reaching,
        worlds_met,
    } = situations_met(batch, compiled, out);
    let w = build_weights(code3);
    let mut rows = Vec::new();
    let (mut outside_met, mut outside_reaching) = (0u64, 0u64);
    for side in [X_TR, X_TL] {
        for sensors in 0..8u32 {
            let x = situation_of(side, sensors);
            let canonical = (0..8).find(|&n| canonical_situation(n) == x);
            let (l, r) = (output_sum(&w, x, 1), output_sum(&w, x, 2));
            let a = recall(&w, x, TIE_POSITIVE, 0);
            if canonical.is_none() {
                outside_met += met[x as usize];
                outside_reaching += met_reaching[x as usize];
            }
            let vector: Vec<String> = (0..7).map(|i| format!("{:+}", component(x, i))).collect();
            let zero = if l == 0 || r == 0 {
                " (a zero sum: tie rule)"
            } else {
                ""
            };
            rows.push(vec![
                match canonical {
                    Some(n) => format!("X{}", n + 1),
                    None => "**outside**".into(),
                },
                situation_name(x),
                vector.join(" "),
                format!("{l}, {r}{zero}"),
                format!("{} {}", action_name(a), action_words(a)),
                met[x as usize].to_string(),
                met_reaching[x as usize].to_string(),
                worlds_met[x as usize].join(", "),
            ]);
        }
    }
    let mut md = String::from("## 2. Generalisation (Fig. 7)\n\n");
    md += "Several sonars can fire at once, which gives a situation outside X1..X8. The memory \
           recalls an action for it all the same (the paper's \"generalization\", Fig. 7a-b). \
           Below is every combination of the three sonars (fired or not) with the target to \
           the left or right: the vector X, Table 3's output sums WᵀX for LWV and RWV, the \
           action recalled (a zero sum counts +1), and how many decisions of Table 3's \
           paths in section 1 met it (each decision's situation is sensed again from its pose).\n\n";
    md += &table(
        &[
            "slot",
            "situation",
            "X = (1, OL, OF, OR, NO, TL, TR)",
            "WᵀX (LWV, RWV)",
            "recalled action",
            "decisions met",
            "of those, on paths that reached the target",
            "in worlds",
        ],
        &rows,
    );
    let _ = writeln!(
        md,
        "\nOf {total} decisions along Table 3's paths, {outside_met} ({}) met one of the 8 \
         situations outside X1..X8, {} of them on the paths that did not reach the target. Of \
         the {total_reaching} decisions on the paths that reached it, {outside_reaching} ({}) \
         did, and the recalled actions carried those robots through.\n",
        super::percent(outside_met as usize, total as usize),
        outside_met - outside_reaching,
        super::percent(outside_reaching as usize, total_reaching as usize)
    );
    md
}
