//! `refshare fit`: fit a reflectance model to a capture's input images and save it as a model
//! file, with a progress bar over the greedy rounds and a fit report at the end.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::Capture;
use refshare::model_file::Provenance;
use refshare::registry::{self, FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use serde_json::{Map, Value};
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
    /// The model kind.
    #[arg(long, value_enum, ignore_case = true)]
    pub model: ModelKind,
    /// Greedy centre budget (RBF kinds) [default: 1000].
    #[arg(long)]
    pub centres: Option<usize>,
    /// Metric weight of the surface coordinates (x, y) (spatial RBF kinds) [default: 0.3].
    #[arg(long = "m-xy", allow_hyphen_values = true)]
    pub m_xy: Option<f64>,
    /// Metric weight of the angular coordinate w (RBF kinds with w, no-sharing) [default: 0.5].
    #[arg(long = "m-w", allow_hyphen_values = true)]
    pub m_w: Option<f64>,
    /// Spline smoothing ρ ≥ 0 of the RBF kinds (noisy photographs) [default: 0].
    #[arg(long, allow_hyphen_values = true)]
    pub smoothing: Option<f64>,
    /// Stop adding centres once the weighted RMS radiance residual is below this (RBF kinds)
    /// [default: none, use the whole budget].
    #[arg(long = "target-rms", allow_hyphen_values = true)]
    pub target_rms: Option<f64>,
    /// Number of lobes (lafortune) [default: 3].
    #[arg(long)]
    pub lobes: Option<usize>,
    /// One parameter set per surface point (ward, cook-torrance) [default: off].
    #[arg(long = "per-point")]
    pub per_point: bool,
    /// Region labels for --model regions: an 8-bit grey PNG, one label per capture pixel.
    #[arg(long)]
    pub regions: Option<PathBuf>,
    /// The kind fitted in each region (--model regions) [default: spatial]; the kind-specific
    /// flags above then apply to it.
    #[arg(long = "region-model", value_enum, ignore_case = true)]
    pub region_model: Option<ModelKind>,
    /// Output model file (conventionally `.rsm`).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The kind-specific flags that were given, by setting name.
fn given_params(args: &Args) -> Result<Map<String, Value>> {
    if args.centres == Some(0) {
        bail!("--centres: must be at least 1");
    }
    for (flag, v) in [("--m-xy", args.m_xy), ("--m-w", args.m_w), ("--smoothing", args.smoothing)] {
        if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            bail!("{flag}: {v} must be a finite number ≥ 0");
        }
    }
    if let Some(t) = args.target_rms.filter(|t| !(t.is_finite() && *t > 0.0)) {
        bail!("--target-rms: {t} must be a finite number > 0");
    }
    let mut given = Map::new();
    let mut put = |name: &str, value: Option<Value>| {
        if let Some(v) = value {
            given.insert(name.to_string(), v);
        }
    };
    put("centres", args.centres.map(Value::from));
    put("m_xy", args.m_xy.map(Value::from));
    put("m_w", args.m_w.map(Value::from));
    put("smoothing", args.smoothing.map(Value::from));
    put("target_rms", args.target_rms.map(Value::from));
    put("lobes", args.lobes.map(Value::from));
    put("per_point", args.per_point.then_some(Value::Bool(true)));
    Ok(given)
}

/// The fit settings from the flags (the kind's defaults where a flag is absent). A flag the kind
/// does not take is an error naming it.
pub fn settings_from(args: &Args) -> Result<FitSettings> {
    let given = given_params(args)?;
    let mut settings = FitSettings::new(args.model).seeded(args.seed);
    if args.model == ModelKind::Regions {
        let region_model = args.region_model.unwrap_or(ModelKind::Spatial);
        registry::resolved_settings(&FitSettings {
            params: given.clone(),
            ..FitSettings::new(region_model)
        })?;
        let labels = args.regions.as_ref().map(|p| Value::from(p.display().to_string()));
        settings.params.insert("labels".into(), labels.unwrap_or(Value::Null));
        settings.params.insert("region_model".into(), Value::from(region_model.name()));
        settings.params.insert("region_settings".into(), Value::Object(given));
    } else {
        if args.regions.is_some() || args.region_model.is_some() {
            bail!("--regions and --region-model apply to --model regions only");
        }
        settings.params = given;
    }
    registry::resolved_settings(&settings)?;
    Ok(settings)
}

/// Fit with a progress bar (hidden when stderr is not a terminal) and return the model and report.
pub fn fit_with_progress(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let budget: usize = settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES);
    let bar = util::Progress::new(budget as u64, settings.kind.name());
    let mut on_progress = |p: &FitProgress| match p {
        FitProgress::Stage(s) => bar.stage(s),
        FitProgress::Round { part, round, centres, weighted_rms, .. } => {
            bar.set_position(*centres as u64);
            bar.detail(format!("{part} round {round}: weighted RMS {weighted_rms:.3e}"));
        }
        FitProgress::Iteration { iteration, cost } => {
            bar.detail(format!("iteration {iteration}: cost {cost:.4e}"));
        }
    };
    let result = registry::fit(capture, inputs, settings, &mut on_progress);
    bar.finish();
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
        let budget: usize = settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES);
        out += &format!(
            "centres: {} (budget {budget}), greedy rounds: {}, weighted RMS radiance residual: {:.4e}\n",
            report.centres,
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

/// The settings as recorded in the model file: the kind, every setting with defaults filled in,
/// the seed and the sample options.
pub fn provenance_settings(settings: &FitSettings) -> Result<Value> {
    let mut v = serde_json::to_value(settings).context("settings to JSON")?;
    v["params"] = registry::resolved_settings(settings)?;
    Ok(v)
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
        provenance_settings(&settings)?,
        settings.seed,
    )
    .of_size(capture.width(), capture.height());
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
