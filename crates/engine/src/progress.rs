//! Progress on stderr: an indicatif bar when stderr is a terminal, otherwise one line at the
//! start and one at the end.

use crate::stdout::noteln;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Progress of a run on stderr.
#[derive(Debug)]
pub struct Progress {
    label: String,
    /// What is counted: `instances`, or `worlds`.
    noun: &'static str,
    total: AtomicU64,
    bar: Option<ProgressBar>,
    decisions: AtomicU64,
    done: AtomicU64,
    started: Instant,
    quiet: bool,
}

impl Progress {
    /// Starts reporting on `total` instances.
    pub fn start(label: &str, total: u64) -> Progress {
        Progress::counting(label, total, "instances")
    }

    /// Starts reporting on `total` things of `noun` (no decisions are counted).
    pub fn counting(label: &str, total: u64, noun: &'static str) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg}, eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar
        });
        if bar.is_none() {
            noteln!("{label}: started, {total} {noun}");
        }
        Progress {
            label: label.to_string(),
            noun,
            total: AtomicU64::new(total),
            bar,
            decisions: AtomicU64::new(0),
            done: AtomicU64::new(0),
            started: Instant::now(),
            quiet: false,
        }
    }

    /// A reporter that prints nothing (tests, nested runs).
    pub fn silent() -> Progress {
        Progress {
            label: String::new(),
            noun: "instances",
            total: AtomicU64::new(0),
            bar: None,
            decisions: AtomicU64::new(0),
            done: AtomicU64::new(0),
            started: Instant::now(),
            quiet: true,
        }
    }

    /// Counts `instances` finished instances that made `decisions` decisions.
    pub fn advance(&self, instances: u64, decisions: u64) {
        self.done.fetch_add(instances, Ordering::Relaxed);
        let total = self.decisions.fetch_add(decisions, Ordering::Relaxed) + decisions;
        if let Some(bar) = &self.bar {
            bar.inc(instances);
            let rate = total as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(if total > 0 {
                format!("{}, {:.2}M decisions/s", self.noun, rate / 1e6)
            } else {
                self.noun.to_string()
            });
        }
    }

    /// Sets what a silent reporter counts towards (a sweep knows it once it has read its
    /// folder).
    pub fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }

    /// What it counts towards.
    pub fn total(&self) -> u64 {
        self.total.load(Ordering::Relaxed)
    }

    /// The instances (or worlds) finished so far.
    pub fn done(&self) -> u64 {
        self.done.load(Ordering::Relaxed)
    }

    /// The decisions made so far.
    pub fn decisions(&self) -> u64 {
        self.decisions.load(Ordering::Relaxed)
    }

    /// Ends the report.
    pub fn finish(&self) {
        let secs = self.started.elapsed().as_secs_f64();
        let decisions = self.decisions.load(Ordering::Relaxed);
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        if !self.quiet {
            let done = self.done.load(Ordering::Relaxed);
            let total = self.total();
            let count = if done == total {
                done.to_string()
            } else {
                format!("{done} of {total}")
            };
            if decisions == 0 {
                noteln!("{}: done, {count} {} in {secs:.2} s", self.label, self.noun);
            } else {
                noteln!(
                    "{}: done, {count} {}, {decisions} decisions in {secs:.2} s ({:.2}M decisions/s)",
                    self.label,
                    self.noun,
                    decisions as f64 / secs.max(1e-9) / 1e6
                );
            }
        }
    }
}
