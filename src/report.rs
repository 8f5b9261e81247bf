//! Reports: `trials.csv`, the per-trial summary with its improvement figures, the printed
//! table, and traces. Floats appear here only, converted from the fixed-point records.

use crate::schema::TRIALS_CSV;
use amnav_engine::batch::{Batch, Outcome};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::Params;
use amnav_kernel::fixed::{len_to_metres, turn_to_degrees_signed};
use amnav_kernel::layout::{TraceEntry, TrialRecord, OUTCOME_REACHED};
use serde::Serialize;

/// The `q`-quantile of sorted values, interpolating linearly between ranks.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

/// z of the two-sided 95% normal interval.
const Z95: f64 = 1.959_963_984_540_054;

/// The 95% Wilson score interval of `k` successes in `n` tries; `None` when `n` is 0.
pub fn wilson(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denominator;
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// One trial over a set of instances.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrialSummary {
    /// The trial, from 0 (in a summary, from 1).
    pub trial: u32,
    /// Instances.
    pub instances: usize,
    /// Instances that reached the target.
    pub reached: usize,
    /// `reached / instances`.
    pub success_rate: f64,
    /// Success weighted by path length: the mean of `S l / max(p, l)` over the instances whose
    /// shortest path `l` is known; `None` when none is.
    pub spl: Option<f64>,
    /// Median decisions of those that reached the target.
    pub decisions_median: Option<f64>,
    /// Their 25th percentile.
    pub decisions_p25: Option<f64>,
    /// Their 75th percentile.
    pub decisions_p75: Option<f64>,
    /// Mean obstacle punishments.
    pub mean_obstacle_punishments: f64,
    /// Mean target punishments.
    pub mean_target_punishments: f64,
    /// Mean stall punishments.
    pub mean_stall_punishments: f64,
    /// Mean collisions.
    pub mean_collisions: f64,
    /// Mean retreats.
    pub mean_retreats: f64,
}

/// The improvement `1 - decisions_k / decisions_1` of the last trial over trial 1, over the
/// instances that reached the target in both.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Improvement {
    /// The trial, from 0 (in a summary, from 1).
    pub trial: u32,
    /// Instances that reached the target in both trials.
    pub n: usize,
    /// The median improvement.
    pub median: Option<f64>,
    /// Its 25th percentile.
    pub p25: Option<f64>,
    /// Its 75th percentile.
    pub p75: Option<f64>,
}

#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// A run's summary: every trial, and the improvement of the last over the first.
pub struct Summary {
    /// Trials per instance, carrying the memory forward.
    pub trials: Vec<TrialSummary>,
    /// The last trial's improvement over trial 1.
    pub improvement: Improvement,
    /// With worlds of several robots: each trial by robot and by world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robots: Option<Vec<RobotTrial>>,
}

/// One trial of a run with worlds of several robots, by robot and by world.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotTrial {
    /// The trial, from 1.
    pub trial: u32,
    /// Worlds run: each world, parameter set and seed, its robots together.
    pub worlds: usize,
    /// Those whose robots all reached their targets.
    pub all_reached: usize,
    /// `all_reached / worlds`.
    pub all_reached_rate: f64,
    /// The success of robot `r` (from 0), over the worlds that hold it.
    pub success_by_robot: Vec<f64>,
    /// Mean moves refused for another robot, per robot.
    pub mean_contacts: f64,
}

/// Each trial of a batch's records by robot and by world, when a world holds several robots.
pub fn summarise_robots(batch: &Batch, outcome: &Outcome) -> Option<Vec<RobotTrial>> {
    if !batch.has_robots() {
        return None;
    }
    let trials = batch.params.iter().map(|p| p.trials).max().unwrap_or(1);
    let groups: Vec<std::ops::Range<usize>> = (0..batch.jobs.len())
        .filter(|&i| batch.jobs[i].robot == 0)
        .map(|i| i..i + batch.worlds[batch.jobs[i].world].robot_count())
        .collect();
    let most = groups.iter().map(|g| g.len()).max().unwrap_or(1);
    let rows = (0..trials as usize)
        .map(|t| {
            let reached = |i: usize| outcome.record(i, t).outcome == OUTCOME_REACHED;
            let all_reached = groups.iter().filter(|g| (*g).clone().all(reached)).count();
            let success_by_robot = (0..most)
                .map(|r| {
                    let held: Vec<usize> = groups
                        .iter()
                        .filter(|g| g.len() > r)
                        .map(|g| g.start + r)
                        .collect();
                    held.iter().filter(|&&i| reached(i)).count() as f64 / held.len().max(1) as f64
                })
                .collect();
            let contacts: u64 = (0..batch.jobs.len())
                .map(|i| outcome.record(i, t).contacts as u64)
                .sum();
            RobotTrial {
                trial: t as u32 + 1,
                worlds: groups.len(),
                all_reached,
                all_reached_rate: all_reached as f64 / groups.len().max(1) as f64,
                success_by_robot,
                mean_contacts: contacts as f64 / batch.jobs.len().max(1) as f64,
            }
        })
        .collect();
    Some(rows)
}

/// Summarises `trials` trials over the given instances' records (`stride` per instance).
///
/// `shortest` holds each batch instance's shortest path (m), SPL's `l`, by batch index, or is
/// empty when the caller has none: SPL is then `None`. SPL is the mean over the instances whose
/// `l` is known (a world without a collision-free path has none).
pub fn summarise(
    records: &[TrialRecord],
    stride: usize,
    instances: &[usize],
    trials: u32,
    shortest: &[Option<f64>],
) -> Summary {
    let mean = |f: &dyn Fn(&TrialRecord) -> u32, t: usize| {
        if instances.is_empty() {
            0.0
        } else {
            instances
                .iter()
                .map(|&i| f(&records[i * stride + t]) as f64)
                .sum::<f64>()
                / instances.len() as f64
        }
    };
    let per_trial = (0..trials as usize)
        .map(|t| {
            let mut reached: Vec<f64> = instances
                .iter()
                .map(|&i| &records[i * stride + t])
                .filter(|r| r.outcome == OUTCOME_REACHED)
                .map(|r| r.decisions as f64)
                .collect();
            reached.sort_by(f64::total_cmp);
            let spl = spl(records, stride, instances, t, shortest);
            TrialSummary {
                trial: t as u32 + 1,
                instances: instances.len(),
                reached: reached.len(),
                success_rate: if instances.is_empty() {
                    0.0
                } else {
                    reached.len() as f64 / instances.len() as f64
                },
                spl,
                decisions_median: quantile(&reached, 0.5),
                decisions_p25: quantile(&reached, 0.25),
                decisions_p75: quantile(&reached, 0.75),
                mean_obstacle_punishments: mean(&|r| r.counts.obstacle_punishments, t),
                mean_target_punishments: mean(&|r| r.counts.target_punishments, t),
                mean_stall_punishments: mean(&|r| r.counts.stall_punishments, t),
                mean_collisions: mean(&|r| r.counts.collisions, t),
                mean_retreats: mean(&|r| r.counts.retreats, t),
            }
        })
        .collect();
    Summary {
        robots: None,
        trials: per_trial,
        improvement: improvement(records, stride, instances, trials),
    }
}

/// SPL of trial `t` (from 0) over the instances whose shortest path is known: the mean of
/// S_i * l_i / max(p_i, l_i) (Anderson et al. 2018); `None` when none is.
fn spl(
    records: &[TrialRecord],
    stride: usize,
    instances: &[usize],
    t: usize,
    shortest: &[Option<f64>],
) -> Option<f64> {
    let weighted: Vec<f64> = instances
        .iter()
        .filter_map(|&i| {
            let l = (*shortest.get(i)?)?;
            let r = &records[i * stride + t];
            let p = len_to_metres(r.path_length() as i64);
            Some(if r.outcome == OUTCOME_REACHED {
                if l <= 0.0 {
                    1.0
                } else {
                    l / p.max(l)
                }
            } else {
                0.0
            })
        })
        .collect();
    (!weighted.is_empty()).then(|| weighted.iter().sum::<f64>() / weighted.len() as f64)
}

/// How much shorter trial `trials` was than trial 1, over the instances that reached the
/// target in both.
fn improvement(
    records: &[TrialRecord],
    stride: usize,
    instances: &[usize],
    trials: u32,
) -> Improvement {
    let last = trials as usize - 1;
    let mut gains: Vec<f64> = instances
        .iter()
        .filter_map(|&i| {
            let first = &records[i * stride];
            let end = &records[i * stride + last];
            (first.outcome == OUTCOME_REACHED
                && end.outcome == OUTCOME_REACHED
                && first.decisions > 0)
                .then(|| 1.0 - end.decisions as f64 / first.decisions as f64)
        })
        .collect();
    gains.sort_by(f64::total_cmp);
    Improvement {
        trial: trials,
        n: gains.len(),
        median: quantile(&gains, 0.5),
        p25: quantile(&gains, 0.25),
        p75: quantile(&gains, 0.75),
    }
}

/// A value with `decimals` decimals for a CSV cell; empty when there is none.
pub fn opt_fixed(v: Option<f64>, decimals: usize) -> String {
    v.map(|v| format!("{v:.decimals$}")).unwrap_or_default()
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|v| format!("{v:.decimals$}"))
        .unwrap_or_else(|| "-".into())
}

/// The printed table of a summary.
pub fn table(summary: &Summary) -> String {
    let mut out = String::from(
        "trial  instances  success    SPL  decisions median [p25, p75]  obstacle/target/stall punishments (mean)\n",
    );
    for t in &summary.trials {
        out += &format!(
            "{:>5}  {:>9}  {:>6.1}%  {:>5}  {:>16} [{}, {}]  {:.1} / {:.1} / {:.1}\n",
            t.trial,
            t.instances,
            100.0 * t.success_rate,
            opt(t.spl, 3),
            opt(t.decisions_median, 0),
            opt(t.decisions_p25, 0),
            opt(t.decisions_p75, 0),
            t.mean_obstacle_punishments,
            t.mean_target_punishments,
            t.mean_stall_punishments,
        );
    }
    for r in summary.robots.iter().flatten() {
        let by_robot: Vec<String> = r
            .success_by_robot
            .iter()
            .map(|s| format!("{:.0}%", 100.0 * s))
            .collect();
        out += &format!(
            "trial {}: all robots of a world reached their targets in {:.1}% of {} worlds; by robot {}; {:.1} contacts a robot\n",
            r.trial,
            100.0 * r.all_reached_rate,
            r.worlds,
            by_robot.join(" "),
            r.mean_contacts
        );
    }
    let i = &summary.improvement;
    if i.trial <= 1 {
        out += "improvement: none to measure in one trial\n";
        return out;
    }
    out += &format!(
        "improvement of trial {} over trial 1: median {} [p25 {}, p75 {}], n = {}\n",
        i.trial,
        opt(i.median.map(|v| 100.0 * v), 1) + "%",
        opt(i.p25.map(|v| 100.0 * v), 1) + "%",
        opt(i.p75.map(|v| 100.0 * v), 1) + "%",
        i.n
    );
    out
}

/// The record columns of one record, as text.
pub fn record_fields(instance: usize, seed: u32, trial: usize, r: &TrialRecord) -> Vec<String> {
    vec![
        instance.to_string(),
        seed.to_string(),
        (trial + 1).to_string(),
        if r.outcome == OUTCOME_REACHED {
            "reached"
        } else {
            "timeout"
        }
        .to_string(),
        r.decisions.to_string(),
        r.counts.obstacle_punishments.to_string(),
        r.counts.target_punishments.to_string(),
        r.counts.stall_punishments.to_string(),
        r.counts.rewards.to_string(),
        r.counts.collisions.to_string(),
        r.counts.retreats.to_string(),
        format!("{:.6}", len_to_metres(r.path_length() as i64)),
        format!("{:.6}", len_to_metres(r.final_distance as i64)),
        if r.counts.first_punishment == 0 {
            String::new()
        } else {
            r.counts.first_punishment.to_string()
        },
        r.memory_code.to_string(),
    ]
}

/// The value `trials.csv` gives a length of `l` units when it is read back: its metres
/// written to 6 decimals (`{:.6}`, rounding half to even), as the nearest `f64`. Computed in
/// integers, with no text in between: `l` units are `l * 15625 / 1024` micrometres exactly.
pub fn metres_as_written(l: i64) -> f64 {
    let micro = l * 15_625;
    let (mut q, r) = (micro.div_euclid(1024), micro.rem_euclid(1024));
    if r > 512 || (r == 512 && q % 2 != 0) {
        q += 1;
    }
    // Both exact, and IEEE division rounds to the nearest: what parsing the text gives.
    q as f64 / 1e6
}

/// `trials.csv`: one row per instance and trial.
pub fn trials_csv(batch: &Batch, outcome: &Outcome) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| Error::Write {
        path: TRIALS_CSV.into(),
        source: std::io::Error::other(e),
    };
    // The world's index in its family first: 0 for a world file, a family of one.
    // A run with worlds of several robots ends each row with its robot and contacts.
    let robots = batch.has_robots();
    let mut header = crate::schema::names(&crate::schema::TRIALS);
    if robots {
        header.extend(crate::schema::names(&crate::schema::TRIALS_ROBOTS));
    }
    w.write_record(header).map_err(csv_err)?;
    for (i, job) in batch.jobs.iter().enumerate() {
        for t in 0..batch.params[job.params].trials as usize {
            let mut row = vec![batch.worlds[job.world].index.to_string()];
            let r = outcome.record(i, t);
            row.extend(record_fields(i, job.seed, t, r));
            if robots {
                row.extend([job.robot.to_string(), r.contacts.to_string()]);
            }
            w.write_record(row).map_err(csv_err)?;
        }
    }
    w.into_inner().map_err(|e| Error::Write {
        path: TRIALS_CSV.into(),
        source: std::io::Error::other(e.to_string()),
    })
}

/// A curriculum's `trials.csv`: the training trials, then the held-out ones, each row with
/// its phase and the index of the world it ran in.
pub fn curriculum_csv(
    c: &crate::curriculum::Curriculum,
    out: &crate::curriculum::CurriculumOutcome,
) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| Error::Write {
        path: TRIALS_CSV.into(),
        source: std::io::Error::other(e),
    };
    let header = ["phase", "world"]
        .into_iter()
        .chain(crate::schema::names(crate::schema::record()));
    w.write_record(header).map_err(csv_err)?;
    let stages = c.train.len();
    for (s, &seed) in c.seeds.iter().enumerate() {
        for (k, world) in c.train.iter().enumerate() {
            let mut row = vec!["train".to_string(), world.index.to_string()];
            row.extend(record_fields(s, seed, k, &out.train[s * stages + k]));
            w.write_record(row).map_err(csv_err)?;
        }
    }
    let t = c.eval_trials as usize;
    for (e, world) in c.eval.iter().enumerate() {
        for (s, &seed) in c.seeds.iter().enumerate() {
            let job = e * c.seeds.len() + s;
            for k in 0..t {
                let mut row = vec!["eval".to_string(), world.index.to_string()];
                row.extend(record_fields(
                    s,
                    seed,
                    out.first_eval_trial as usize + k,
                    &out.eval[job * t + k],
                ));
                w.write_record(row).map_err(csv_err)?;
            }
        }
    }
    w.into_inner().map_err(|e| Error::Write {
        path: TRIALS_CSV.into(),
        source: std::io::Error::other(e.to_string()),
    })
}

/// One trace as CSV: a row per decision.
pub fn trace_csv(params: &Params, entries: &[TraceEntry]) -> Vec<u8> {
    let mut out = crate::schema::names(&crate::schema::TRACE).join(",") + "\n";
    for e in entries {
        let (vl, vr) = params.wheel_speeds(e.action);
        let judged = ["none", "reward", "obstacle", "target", "stall"][e.kind as usize];
        out += &format!(
            "{},{},{:.6},{:.6},{:.4},{},{},{},{},{:.6},{:.4},{},{},{},{}\n",
            e.trial + 1,
            e.decision,
            len_to_metres(e.x as i64),
            len_to_metres(e.y as i64),
            turn_to_degrees_signed(e.heading),
            if e.action & 2 == 0 { 1 } else { -1 },
            if e.action & 1 == 0 { 1 } else { -1 },
            vl,
            vr,
            len_to_metres(e.distance as i64),
            turn_to_degrees_signed(e.rd),
            e.target_known,
            e.collided,
            judged,
            e.situation
        );
    }
    out.into_bytes()
}

/// The first difference between two runs of one batch, in words; `None` when every record and
/// every final memory agree. `labels` names each parameter set.
pub fn first_difference(
    batch: &Batch,
    a: &Outcome,
    b: &Outcome,
    labels: &[String],
) -> Option<String> {
    for (i, job) in batch.jobs.iter().enumerate() {
        let at = |t: usize| {
            format!(
                "instance {i} (world {}, {} seed {}), trial {}",
                batch.worlds[job.world].name,
                labels
                    .get(job.params)
                    .map(String::as_str)
                    .unwrap_or("parameters"),
                job.seed,
                t + 1
            )
        };
        for t in 0..batch.params[job.params].trials as usize {
            let ra = a.record(i, t);
            let rb = b.record(i, t);
            for ((name, va), (_, vb)) in ra.fields().iter().zip(rb.fields().iter()) {
                if va != vb {
                    return Some(format!(
                        "differs: {}, field {name}: cpu {va}, gpu {vb}",
                        at(t)
                    ));
                }
            }
        }
        if let (Some(sa), Some(sb)) = (a.states.get(i), b.states.get(i)) {
            if sa.w != sb.w {
                return Some(format!(
                    "differs: {}, final memory W: cpu {:?}, gpu {:?}",
                    at(0),
                    sa.w,
                    sb.w
                ));
            }
            if sa != sb {
                return Some(format!(
                    "differs: {}, final state: cpu {sa:?}, gpu {sb:?}",
                    at(0)
                ));
            }
        }
    }
    None
}
