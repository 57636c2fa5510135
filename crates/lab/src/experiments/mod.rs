//! The paper's experiments E2–E7 (docs/protocol.md, "The paper's claims to reproduce"), each one
//! function that synthesizes its scene, fits every method from the same samples, scores them on
//! held-out images, and writes `DIR/<id>/`: `series.csv` (the measured series, [`Table`]),
//! `plot.png` (like the paper's figure) and `strip.png` (truth vs each method at a few test
//! conditions). [`results`] judges each claim from the CSVs and renders the
//! generated block `paper` of docs/RESULTS.md.
//!
//! | id | scene | series |
//! |---|---|---|
//! | E2 | S1 metallic blue, 10 inputs | RBF error vs centres; Lafortune 1…10 lobes |
//! | E3 | S1 metallic blue, 2–12 inputs | RBF (1000 centres), Ward, Lafortune (6 lobes) vs inputs |
//! | E4 | S1 Oren–Nayar, 2–12 inputs | RBF, Lambertian, Lafortune (6 lobes) vs inputs |
//! | E5 | S2, 10 inputs | spatial RBF error vs centres (to 3000) |
//! | E6 | S2 | sharing from 2, 5, 10 images vs no sharing from 5…150 |
//! | E7 | S2, 5 inputs, one light | error per novel view (±20°, ±40°) |
//!
//! `quick` shrinks the images (48 px) and the sweeps so that all six run in about a minute; the
//! full sizes are docs/protocol.md's (S1 100², S2 128²).
//!
//! Error-vs-centres curves come from one greedy run to the largest budget ([`GreedyPath`]): its
//! first `k` centres are those a run with budget `k` would choose, so each point is refitted
//! through them instead of rerunning the greedy loop.

mod common;
pub mod results;
mod s1;
mod s2;
pub mod table;

pub use common::{where_accepted, GreedyPath, Scene};
pub use table::{Row, Table};

use refshare_core::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One of the paper's experiments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExperimentId {
    /// Fig. 2: S1 metallic blue, error vs centres.
    E2,
    /// Fig. 3: S1 metallic blue, error vs inputs.
    E3,
    /// Fig. 4: S1 Oren–Nayar, error vs inputs.
    E4,
    /// Fig. 5: S2, error vs centres.
    E5,
    /// Fig. 6: S2, sharing vs no sharing.
    E6,
    /// Fig. 7: S2, novel views.
    E7,
}

impl ExperimentId {
    /// All experiments in order.
    pub const ALL: [ExperimentId; 6] = [
        ExperimentId::E2,
        ExperimentId::E3,
        ExperimentId::E4,
        ExperimentId::E5,
        ExperimentId::E6,
        ExperimentId::E7,
    ];

    /// `E2` … `E7`.
    pub fn name(self) -> &'static str {
        match self {
            ExperimentId::E2 => "E2",
            ExperimentId::E3 => "E3",
            ExperimentId::E4 => "E4",
            ExperimentId::E5 => "E5",
            ExperimentId::E6 => "E6",
            ExperimentId::E7 => "E7",
        }
    }

    /// Parse `E2`…`E7` (any case); `all` is the caller's business.
    pub fn from_name(name: &str) -> Result<ExperimentId> {
        ExperimentId::ALL.into_iter().find(|e| e.name().eq_ignore_ascii_case(name)).ok_or_else(|| {
            Error::invalid("experiment", format!("unknown experiment `{name}`; known: E2 … E7, all"))
        })
    }

    /// The paper's figure and scene, one line.
    pub fn title(self) -> &'static str {
        match self {
            ExperimentId::E2 => "Fig. 2: S1 metallic blue, 10 inputs, error vs centres",
            ExperimentId::E3 => "Fig. 3: S1 metallic blue, error vs number of inputs",
            ExperimentId::E4 => "Fig. 4: S1 Oren-Nayar, error vs number of inputs",
            ExperimentId::E5 => "Fig. 5: S2, 10 inputs, error vs centres",
            ExperimentId::E6 => "Fig. 6: S2, sharing vs no sharing",
            ExperimentId::E7 => "Fig. 7: S2, novel views from 5 inputs",
        }
    }
}

/// What `refshare experiment` runs: one of the paper's experiments, all of them, or ER (the
/// real-photograph benchmark). The conversions both ways are exhaustive `match`es, so a new
/// experiment cannot be forgotten on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// Fig. 2: S1 metallic blue, error vs centres.
    #[value(name = "E2")]
    E2,
    /// Fig. 3: S1 metallic blue, error vs inputs.
    #[value(name = "E3")]
    E3,
    /// Fig. 4: S1 Oren–Nayar, error vs inputs.
    #[value(name = "E4")]
    E4,
    /// Fig. 5: S2, error vs centres.
    #[value(name = "E5")]
    E5,
    /// Fig. 6: S2, sharing vs no sharing.
    #[value(name = "E6")]
    E6,
    /// Fig. 7: S2, novel views.
    #[value(name = "E7")]
    E7,
    /// E2–E7.
    #[value(name = "all")]
    All,
    /// The real-photograph benchmark (DiLiGenT objects, see --data).
    #[value(name = "ER")]
    Er,
}

impl Target {
    /// The paper's experiments this target runs (none for ER).
    pub fn experiments(self) -> Vec<ExperimentId> {
        match self {
            Target::E2 => vec![ExperimentId::E2],
            Target::E3 => vec![ExperimentId::E3],
            Target::E4 => vec![ExperimentId::E4],
            Target::E5 => vec![ExperimentId::E5],
            Target::E6 => vec![ExperimentId::E6],
            Target::E7 => vec![ExperimentId::E7],
            Target::All => ExperimentId::ALL.to_vec(),
            Target::Er => Vec::new(),
        }
    }
}

impl From<ExperimentId> for Target {
    fn from(id: ExperimentId) -> Target {
        match id {
            ExperimentId::E2 => Target::E2,
            ExperimentId::E3 => Target::E3,
            ExperimentId::E4 => Target::E4,
            ExperimentId::E5 => Target::E5,
            ExperimentId::E6 => Target::E6,
            ExperimentId::E7 => Target::E7,
        }
    }
}

impl std::fmt::Display for ExperimentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How to run the experiments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExperimentOptions {
    /// Reduced sizes for CI (48-px images, short sweeps).
    pub quick: bool,
    /// Seed of every random choice (S2's light spiral, greedy initial centres, LM starts).
    pub seed: u64,
}

/// Progress of a running experiment: `done` of `total` steps, and what the next step is.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// Steps finished.
    pub done: usize,
    /// Steps in the experiment.
    pub total: usize,
    /// What is being done now.
    pub message: String,
}

/// A progress callback.
pub type OnProgress<'a> = &'a mut dyn FnMut(&Progress);

/// Counts the steps of an experiment and reports them.
pub(crate) struct Steps<'a> {
    done: usize,
    total: usize,
    on: OnProgress<'a>,
}

impl<'a> Steps<'a> {
    pub(crate) fn new(total: usize, on: OnProgress<'a>) -> Steps<'a> {
        Steps { done: 0, total, on }
    }
    /// Announce the next step.
    pub(crate) fn start(&mut self, message: impl Into<String>) {
        (self.on)(&Progress { done: self.done, total: self.total, message: message.into() });
    }
    /// Finish a step.
    pub(crate) fn finish(&mut self) {
        self.done = (self.done + 1).min(self.total);
        (self.on)(&Progress { done: self.done, total: self.total, message: String::new() });
    }
}

/// What an experiment left on disk.
#[derive(Clone, Debug)]
pub struct ExperimentOutput {
    /// Which experiment.
    pub id: ExperimentId,
    /// The measured series (also in `csv`).
    pub table: Table,
    /// `DIR/<id>/series.csv`.
    pub csv: PathBuf,
    /// `DIR/<id>/plot.png`.
    pub plot: PathBuf,
    /// `DIR/<id>/strip.png`.
    pub strip: PathBuf,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The files of experiment `id` under `dir`.
pub fn paths(dir: &Path, id: ExperimentId) -> (PathBuf, PathBuf, PathBuf) {
    let d = dir.join(id.name());
    (d.join("series.csv"), d.join("plot.png"), d.join("strip.png"))
}

/// Run one experiment, writing `dir/<id>/`.
pub fn run(
    id: ExperimentId,
    opts: &ExperimentOptions,
    dir: &Path,
    on: OnProgress<'_>,
) -> Result<ExperimentOutput> {
    let start = Instant::now();
    let sub = dir.join(id.name());
    std::fs::create_dir_all(&sub).map_err(|e| Error::io(&sub, e))?;
    let (csv, plot, strip) = paths(dir, id);
    let table = match id {
        ExperimentId::E2 => s1::e2(opts, &plot, &strip, on)?,
        ExperimentId::E3 => s1::e3(opts, &plot, &strip, on)?,
        ExperimentId::E4 => s1::e4(opts, &plot, &strip, on)?,
        ExperimentId::E5 => s2::e5(opts, &plot, &strip, on)?,
        ExperimentId::E6 => s2::e6(opts, &plot, &strip, on)?,
        ExperimentId::E7 => s2::e7(opts, &plot, &strip, on)?,
    };
    table.save(&csv)?;
    let seconds = start.elapsed().as_secs_f64();
    let timing = sub.join("seconds.txt");
    let text = format!("{seconds:.1}\n");
    refshare_capture::fsutil::atomic_write(&timing, |out| std::io::Write::write_all(out, text.as_bytes()))?;
    Ok(ExperimentOutput { id, table, csv, plot, strip, seconds })
}
