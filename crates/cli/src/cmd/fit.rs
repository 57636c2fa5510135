//! `refshare fit`: fit a reflectance model to a capture's input images and save it as a model
//! file, with a progress bar over the greedy rounds and a fit report at the end.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::Capture;
use refshare::model_file::Provenance;
use refshare::registry::{self, FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `refshare fit`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Capture directory (refshare manifest or DiLiGenT layout).
    #[arg(long)]
    pub capture: PathBuf,
    /// Input images by name, comma-separated (default: the images the capture marks as input).
    #[arg(long, value_delimiter = ',', conflicts_with = "k")]
    pub inputs: Option<Vec<String>>,
    /// Pick K spread-out lights (farthest-point on the light directions) among the marked inputs,
    /// or among all images when none is marked.
    #[arg(long)]
    pub k: Option<usize>,
    /// Seed of every random choice (first light of --k, initial centres).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Model kind: homogeneous, spatial, albedo, dichromatic, single-image, lambertian, ward,
    /// cook-torrance, lafortune, no-sharing.
    #[arg(long)]
    pub model: String,
    /// Greedy centre budget (RBF models).
    #[arg(long)]
    pub centres: Option<usize>,
    /// Metric weight of the surface coordinates (x, y) (spatial models).
    #[arg(long = "m-xy", allow_hyphen_values = true)]
    pub m_xy: Option<f64>,
    /// Metric weight of the angular coordinate w.
    #[arg(long = "m-w", allow_hyphen_values = true)]
    pub m_w: Option<f64>,
    /// Spline smoothing ρ ≥ 0 (noisy photographs).
    #[arg(long, allow_hyphen_values = true)]
    pub smoothing: Option<f64>,
    /// Stop adding centres once the weighted RMS radiance residual is below this.
    #[arg(long = "target-rms", allow_hyphen_values = true)]
    pub target_rms: Option<f64>,
    /// Number of lobes (lafortune).
    #[arg(long)]
    pub lobes: Option<usize>,
    /// Output model file (conventionally `.rsm`).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The fit settings from the flags (library defaults where a flag is absent).
pub fn settings_from(args: &Args) -> Result<FitSettings> {
    let kind = ModelKind::from_name(&args.model)?;
    let mut s = FitSettings::new(kind);
    if let Some(c) = args.centres {
        if c == 0 {
            bail!("--centres: must be at least 1");
        }
        s.centres = c;
    }
    for (flag, v) in [("--m-xy", args.m_xy), ("--m-w", args.m_w), ("--smoothing", args.smoothing)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{flag}: {v} must be a finite number ≥ 0");
            }
        }
    }
    s.m_xy = args.m_xy.or(s.m_xy);
    s.m_w = args.m_w.or(s.m_w);
    s.smoothing = args.smoothing.unwrap_or(s.smoothing);
    if let Some(t) = args.target_rms {
        if !(t.is_finite() && t > 0.0) {
            bail!("--target-rms: {t} must be a finite number > 0");
        }
    }
    s.target_rms = args.target_rms.or(s.target_rms);
    s.lobes = args.lobes.unwrap_or(s.lobes);
    s.seed = args.seed;
    Ok(s)
}

/// Fit with a progress bar (hidden when stderr is not a terminal) and return the model and report.
pub fn fit_with_progress(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let bar = util::progress_bar(settings.centres as u64, settings.kind.name());
    let mut on_progress = |p: &FitProgress| match p {
        FitProgress::Stage(s) => bar.set_message(s.clone()),
        FitProgress::Round { part, round, centres, weighted_rms, .. } => {
            bar.set_position(*centres as u64);
            bar.set_message(format!("{part} round {round}: weighted RMS {weighted_rms:.3e}"));
        }
        FitProgress::Iteration { iteration, cost } => {
            bar.set_message(format!("iteration {iteration}: cost {cost:.4e}"));
        }
    };
    let result = registry::fit(capture, inputs, settings, &mut on_progress);
    bar.finish_and_clear();
    Ok(result?)
}

/// The fit report, as printed: samples kept and excluded by reason, centres, time, residual,
/// memory estimate.
pub fn report_text(report: &FitReport, settings: &FitSettings) -> String {
    let s = &report.samples;
    let mut out = format!(
        "samples: {} kept of {} pixels considered; excluded: masked {}, shadowed {}, saturated {}, dark {}, \
         non-finite {}, outliers {}\n",
        s.kept, s.considered, s.masked, s.shadowed, s.saturated, s.dark, s.non_finite, s.outliers
    );
    if settings.kind.is_sharing() {
        out += &format!(
            "centres: {} (budget {}), greedy rounds: {}, weighted RMS radiance residual: {:.4e}\n",
            report.centres,
            settings.centres,
            report.rounds.len(),
            report.weighted_rms
        );
    }
    if let Some(cost) = report.final_cost {
        out += &format!("final least-squares cost: {cost:.6e}\n");
    }
    // The estimate the fit was checked against before it started (refshare::limits): samples and
    // their work arrays, and the peak of the growing dense factor of the centres fitted.
    let memory = refshare::limits::fit_memory(report.centres, s.kept);
    out += &format!(
        "time: {:.2} s; memory estimate: samples {} + dense system {}\n",
        report.seconds,
        util::human_bytes(memory.sample_bytes),
        util::human_bytes(memory.dense_bytes)
    );
    for note in &report.notes {
        out += &format!("note: {note}\n");
    }
    out
}

/// Run `refshare fit`.
pub fn run(args: Args) -> Result<()> {
    let settings = settings_from(&args)?;
    util::check_output_file(&args.out, args.force, "--out")?;
    let capture = util::load_capture(&args.capture)?;
    let inputs = util::select_inputs(&capture, args.inputs.as_deref(), args.k, args.seed)?;
    let names: Vec<String> = inputs.iter().map(|&i| capture.images[i].name.clone()).collect();
    println!(
        "fitting {} to {} input image(s) of {}: {}",
        settings.kind,
        inputs.len(),
        args.capture.display(),
        names.join(", ")
    );
    let start = Instant::now();
    let (model, report) = fit_with_progress(&capture, &inputs, &settings)?;
    let provenance = Provenance::now(
        args.capture.display().to_string(),
        names,
        serde_json::to_value(&settings).context("settings to JSON")?,
        settings.seed,
    );
    registry::save_model(model.as_ref(), &provenance, &args.out)?;
    print!("{}", report_text(&report, &settings));
    if let Some(peak) = util::peak_rss_bytes() {
        println!("peak memory (resident): {}", util::human_bytes(peak));
    }
    let size = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    println!(
        "wrote {} ({}, {}) in {:.2} s",
        args.out.display(),
        model.name(),
        util::human_bytes(size),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
