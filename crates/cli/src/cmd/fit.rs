//! `refshare fit`: fit a reflectance model to a capture's input images and save it as a model
//! file, with a progress bar over the greedy rounds and a fit report at the end.

use crate::util;
use anyhow::{bail, Result};
use refshare::capture::Capture;
use refshare::model_file::Provenance;
use refshare::policy;
use refshare::registry::{self, FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use serde_json::{Map, Value};
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `refshare fit`.
#[derive(clap::Args, Debug, Clone)]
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
    /// The model: `auto` (chosen by cross-validation over the inputs) or a kind.
    #[arg(long, value_enum, ignore_case = true, default_value = "auto")]
    pub model: ModelArg,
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
    /// The kind fitted in each region (--model regions) [default: diffuse-base]; the kind-specific
    /// flags above then apply to it.
    #[arg(long = "region-model", value_enum, ignore_case = true)]
    pub region_model: Option<ModelKind>,
    /// `regions` only: write the label map it used (given or found by clustering) to this 8-bit
    /// grey PNG, code value = label, reusable as `--regions`
    #[arg(long = "labels-out")]
    pub labels_out: Option<PathBuf>,
    /// Any setting of the kind by name, `KEY=VALUE` (repeatable; VALUE as JSON, else a string):
    /// e.g. `--set albedo=global` for diffuse-base. `refshare fit --model K --set help=1` lists
    /// the kind's settings in the error.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Leave out pixels in cast shadow by the capture's height field, and render the model with
    /// those shadows [default: on for diffuse-base, off otherwise].
    #[arg(long = "cast-shadows", value_enum)]
    pub cast_shadows: Option<Switch>,
    /// Output model file (conventionally `.rsm`).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// `--model`: `auto` or one kind (the kinds' names come from the kind list, so they cannot drift).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelArg {
    /// Cross-validation over the input images chooses (refshare::auto).
    Auto,
    /// This kind.
    Kind(ModelKind),
}

impl clap::ValueEnum for ModelArg {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::LazyLock<Vec<ModelArg>> = std::sync::LazyLock::new(|| {
            std::iter::once(ModelArg::Auto)
                .chain(ModelKind::all().iter().map(|&k| ModelArg::Kind(k)))
                .collect()
        });
        &ALL
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        match self {
            ModelArg::Auto => Some(
                clap::builder::PossibleValue::new("auto")
                    .help("Choose among diffuse-base (per-pixel or one albedo), lambertian and the hybrid by cross-validation over the inputs"),
            ),
            ModelArg::Kind(k) => k.to_possible_value(),
        }
    }
}

impl ModelArg {
    /// The kind, for `auto` the kind whose flags apply (diffuse-base).
    pub fn kind(self) -> ModelKind {
        match self {
            ModelArg::Auto => ModelKind::DiffuseBase,
            ModelArg::Kind(k) => k,
        }
    }
}

/// On or off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// Enabled.
    On,
    /// Disabled.
    Off,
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
    for pair in &args.set {
        let Some((key, value)) = pair.split_once('=') else {
            bail!("--set: `{pair}` is not KEY=VALUE");
        };
        let key = key.trim().replace('-', "_");
        let value = serde_json::from_str(value.trim()).unwrap_or_else(|_| Value::from(value.trim()));
        given.insert(key, value);
    }
    Ok(given)
}

/// The keys given with `--set KEY=VALUE` (normalized as `given_params` does).
fn set_keys(args: &Args) -> Vec<String> {
    args.set.iter().filter_map(|p| p.split_once('=')).map(|(k, _)| k.trim().replace('-', "_")).collect()
}

/// A setting the kind does not take, named as it was given: its flag, or its `--set` key, with
/// the kind's own in the same form.
fn check_kind_takes(kind: ModelKind, given: &Map<String, Value>, set: &[String]) -> Result<()> {
    let own = registry::setting_names(kind);
    let Some(bad) = given.keys().find(|k| !own.contains(k)) else { return Ok(()) };
    let list = |v: Vec<String>| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    if set.contains(bad) {
        bail!("--set {bad}: does not apply to model `{kind}` (its --set keys: {})", list(own));
    }
    let flags = own.iter().map(|n| util::flag_of(n)).collect();
    bail!("{}: does not apply to model `{kind}` (its settings: {})", util::flag_of(bad), list(flags));
}

/// The fit settings from the flags (the kind's defaults where a flag is absent), before the
/// capture has its say (`Scene::fit_settings`: cast shadows, a mesh's changes). A flag the kind
/// does not take is an error naming it.
pub fn settings_from(args: &Args) -> Result<FitSettings> {
    let given = given_params(args)?;
    let kind = args.model.kind();
    if args.model == ModelArg::Auto && (!given.is_empty() || args.cast_shadows.is_some()) {
        let mut flags: Vec<String> = given.keys().map(|k| util::flag_of(k)).collect();
        flags.extend(args.cast_shadows.map(|_| "--cast-shadows".to_string()));
        bail!(
            "{}: --model auto chooses its own settings; name a kind (--model diffuse-base ...) to set them",
            flags.join(", ")
        );
    }
    if kind != ModelKind::Regions {
        if args.regions.is_some() || args.region_model.is_some() || args.labels_out.is_some() {
            bail!("--regions, --region-model and --labels-out apply to --model regions only");
        }
        check_kind_takes(kind, &given, &set_keys(args))?;
    }
    // For regions, `--set` keys of the regions kind itself stay with it; the rest go to each
    // region's model.
    let labels = args.regions.as_ref().map(|p| p.display().to_string());
    Ok(policy::fit_settings(kind, given, args.region_model, labels, args.seed)?)
}

/// Fit with a progress bar (hidden when stderr is not a terminal) and return the model and report.
pub fn fit_with_progress(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let budget: usize = settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES);
    let bar = util::Progress::new(budget as u64, settings.kind.name());
    let result = registry::fit(capture, inputs, settings, &mut on_fit_progress(&bar));
    bar.finish();
    Ok(result?)
}

/// A fit's progress events shown on `bar`.
pub fn on_fit_progress(bar: &util::Progress) -> impl FnMut(&FitProgress) + '_ {
    move |p: &FitProgress| match p {
        FitProgress::Stage(s) => bar.stage(s),
        FitProgress::Round { part, round, centres, weighted_rms, .. } => {
            bar.set_position(*centres as u64);
            bar.detail(format!("{part} round {round}: weighted RMS {weighted_rms:.3e}"));
        }
        FitProgress::Iteration { iteration, cost } => {
            bar.detail(format!("iteration {iteration}: cost {cost:.4e}"));
        }
    }
}

/// The fit report, as printed: samples kept and excluded by reason, centres, time, residual,
/// memory estimate.
pub fn report_text(report: &FitReport, settings: &FitSettings) -> String {
    let s = &report.samples;
    // Every pixel considered is kept or excluded for one reason, so the numbers add up.
    let mut out = format!(
        "samples: {} kept of {} pixels considered; excluded: masked {}, shadowed {}, cast shadow {}, \
         saturated {}, dark {}, non-finite {}, outliers {}\n",
        s.kept,
        s.considered,
        s.masked,
        s.shadowed,
        s.cast_shadowed,
        s.saturated,
        s.dark,
        s.non_finite,
        s.outliers
    );
    if settings.kind.is_sharing() {
        let budget: usize = settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES);
        // Kinds fitted without greedy rounds (diffuse-base, hybrid) report no residual: say so
        // rather than print 0 rounds and a zero residual, which read as a perfect fit.
        out += &if report.rounds.is_empty() {
            format!(
                "centres: {} (budget {budget}), chosen without greedy rounds (no residual reported)\n",
                report.centres
            )
        } else {
            format!(
                "centres: {} (budget {budget}), greedy rounds: {}, weighted RMS radiance residual: {:.4e}\n",
                report.centres,
                report.rounds.len(),
                report.weighted_rms
            )
        };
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

/// Write a regions model's label map (`--labels-out`).
fn write_labels(model: &dyn SavedModel, path: &std::path::Path) -> Result<()> {
    if model.kind() != ModelKind::Regions {
        bail!("--labels-out: the fitted model is {}, not regions", model.kind());
    }
    let (shape, labels) = model.to_file().get_u8("labels", &[None, None])?;
    refshare::capture::image_io::write_labels_png(path, shape[1], shape[0], &labels)?;
    let count = labels.iter().copied().max().map_or(0, |m| m as usize + 1);
    println!("wrote {} (label map, labels 0..{})", path.display(), count.saturating_sub(1));
    Ok(())
}

/// Run `refshare fit`: one path for a capture of one view or many ([`refshare::scene::Scene`]).
pub fn run(args: Args) -> Result<()> {
    let given = settings_from(&args)?;
    util::check_output_file(&args.out, args.force, "--out")?;
    let scene = super::multiview::load_scene(&args.capture)?;
    let settings = scene.fit_settings(&given, args.cast_shadows.map(|s| s == Switch::On))?;
    let inputs = scene.choose_inputs(args.inputs.as_deref(), args.k, args.seed)?;
    let names: Vec<String> = inputs.iter().map(|&at| scene.image_name(at).to_string()).collect();
    let what = if args.model == ModelArg::Auto {
        "auto (cross-validation)".to_string()
    } else {
        settings.kind.to_string()
    };
    let views: BTreeSet<usize> = inputs.iter().map(|&(v, _)| v).collect();
    let from = if scene.views().len() > 1 { format!(" from {} view(s)", views.len()) } else { String::new() };
    println!(
        "fitting {what} to {} input image(s){from} of {}: {}",
        inputs.len(),
        args.capture.display(),
        names.join(", ")
    );
    let start = Instant::now();
    let mut auto_record = None;
    let (model, report, settings) = if args.model == ModelArg::Auto {
        let bar = util::Progress::new(0, "auto");
        let result = scene.fit_auto(&inputs, args.seed, &mut on_fit_progress(&bar));
        bar.finish();
        let (model, report, auto) = result?;
        for line in auto.lines() {
            println!("{line}");
        }
        auto_record = Some(auto.record());
        (model, report, auto.settings)
    } else {
        let budget: usize = settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES);
        let bar = util::Progress::new(budget as u64, settings.kind.name());
        let result = scene.fit(&inputs, &settings, &mut on_fit_progress(&bar));
        bar.finish();
        let (model, report) = result?;
        (model, report, settings)
    };
    let mut provenance = Provenance::now(
        args.capture.display().to_string(),
        names,
        registry::recorded_settings(&settings, model.as_ref())?,
        settings.seed,
    );
    if let Some((w, h)) = scene.capture_size() {
        provenance = provenance.of_size(w, h);
    }
    if let Some(record) = auto_record {
        provenance = provenance.with_auto(record);
    }
    registry::save_model(model.as_ref(), &provenance, &args.out)?;
    if let Some(path) = &args.labels_out {
        write_labels(model.as_ref(), path)?;
    }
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
