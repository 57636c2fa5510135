//! The model registry: every model kind by name, one `fit` entry point, and loading/saving model
//! files with dispatch on their kind. The CLI and the experiments only talk to this module.

use crate::model_file::{ModelFile, Provenance};
use crate::samples::{self, SampleOptions, SampleReport, SampleSet};
use crate::sharing::albedo::AlbedoModel;
use crate::sharing::dichromatic::DichromaticModel;
use crate::sharing::plain::RbfModel;
use crate::sharing::regions::RegionsModel;
use crate::sharing::single_image::SingleImageModel;
use crate::sharing::GreedyRound;
use crate::sharing::{Domain, RbfSettings, DEFAULT_CENTRES, DEFAULT_M_W, DEFAULT_M_XY};
use refshare_capture::Capture;
use refshare_core::{Error, Reflectance, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Every model kind refshare can fit, save and load.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Reflectance sharing, one BRDF: RBF over `(u, v, w)`.
    Homogeneous,
    /// Reflectance sharing, spatially varying: RBF over `(x, y, u, v, w)`.
    Spatial,
    /// Albedo map times a smooth spatial RBF.
    Albedo,
    /// Dichromatic: diffuse albedo × per-channel RBF + scalar specular RBF.
    Dichromatic,
    /// One input image: Lambertian albedo + 4-D specular RBF over `(x, y, u, v)`.
    SingleImage,
    /// Baseline: per-point Lambertian albedo.
    Lambertian,
    /// Baseline: isotropic Ward.
    Ward,
    /// Baseline: Cook–Torrance.
    CookTorrance,
    /// Baseline: isotropic Lafortune with N lobes.
    Lafortune,
    /// Baseline: per-point angular interpolation of the point's own samples.
    NoSharing,
    /// A label map with one model per region (fitted with `RegionsModel::fit`, which needs the map).
    Regions,
}

impl ModelKind {
    /// Every kind, in the order the CLI lists them.
    pub const ALL: [ModelKind; 11] = [
        ModelKind::Homogeneous,
        ModelKind::Spatial,
        ModelKind::Albedo,
        ModelKind::Dichromatic,
        ModelKind::SingleImage,
        ModelKind::Lambertian,
        ModelKind::Ward,
        ModelKind::CookTorrance,
        ModelKind::Lafortune,
        ModelKind::NoSharing,
        ModelKind::Regions,
    ];

    /// The name used on the command line and in model files (`"single-image"`, `"cook-torrance"`...).
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Homogeneous => "homogeneous",
            ModelKind::Spatial => "spatial",
            ModelKind::Albedo => "albedo",
            ModelKind::Dichromatic => "dichromatic",
            ModelKind::SingleImage => "single-image",
            ModelKind::Lambertian => "lambertian",
            ModelKind::Ward => "ward",
            ModelKind::CookTorrance => "cook-torrance",
            ModelKind::Lafortune => "lafortune",
            ModelKind::NoSharing => "no-sharing",
            ModelKind::Regions => "regions",
        }
    }

    /// Parse [`ModelKind::name`]; unknown names are an error listing the known ones.
    pub fn from_name(name: &str) -> Result<ModelKind> {
        ModelKind::ALL.into_iter().find(|k| k.name() == name).ok_or_else(|| {
            Error::invalid(
                "--model",
                format!("unknown model `{name}`; known: {}", ModelKind::ALL.map(|k| k.name()).join(", ")),
            )
        })
    }

    /// True for the reflectance-sharing (RBF) kinds, false for the baselines.
    pub fn is_sharing(self) -> bool {
        matches!(
            self,
            ModelKind::Homogeneous
                | ModelKind::Spatial
                | ModelKind::Albedo
                | ModelKind::Dichromatic
                | ModelKind::SingleImage
                | ModelKind::Regions
        )
    }
}

impl std::fmt::Display for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything `fit` needs besides the capture and its input images.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// Which model.
    pub kind: ModelKind,
    /// Greedy centre budget (RBF kinds).
    pub centres: usize,
    /// Metric weight of `(x, y)`; `None`: [`DEFAULT_M_XY`].
    pub m_xy: Option<f64>,
    /// Metric weight of `w`; `None`: [`DEFAULT_M_W`].
    pub m_w: Option<f64>,
    /// Spline smoothing `ρ ≥ 0` (RBF kinds).
    pub smoothing: f64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Stop the greedy fit at this weighted RMS radiance residual.
    pub target_rms: Option<f64>,
    /// How pixels become samples.
    pub samples: SampleOptions,
    /// Number of lobes (Lafortune).
    pub lobes: usize,
    /// Ward and Cook–Torrance: one parameter set per surface point instead of one for all.
    #[serde(default)]
    pub per_point: bool,
}

impl FitSettings {
    /// Defaults for `kind`: 1000 centres, paper-range metric, no smoothing, seed 0, 3 lobes.
    pub fn new(kind: ModelKind) -> FitSettings {
        FitSettings {
            kind,
            centres: DEFAULT_CENTRES,
            m_xy: None,
            m_w: None,
            smoothing: 0.0,
            seed: 0,
            target_rms: None,
            samples: SampleOptions::default(),
            lobes: 3,
            per_point: false,
        }
    }

    /// The RBF settings these imply (defaults filled in).
    pub fn rbf(&self) -> RbfSettings {
        RbfSettings {
            centres: self.centres,
            m_xy: self.m_xy.unwrap_or(DEFAULT_M_XY),
            m_w: self.m_w.unwrap_or(DEFAULT_M_W),
            smoothing: self.smoothing,
            seed: self.seed,
            target_rms: self.target_rms,
        }
    }
}

/// What a fit did, for the CLI's report and the experiments' tables.
#[derive(Debug, Default)]
pub struct FitReport {
    /// Samples kept and excluded, by reason.
    pub samples: SampleReport,
    /// Centres of the fitted RBF(s) (summed over the parts of multi-part models); 0 for baselines.
    pub centres: usize,
    /// The greedy rounds (of the last RBF fitted, for multi-part models).
    pub rounds: Vec<GreedyRound>,
    /// Wall-clock seconds of the whole fit (sample extraction included).
    pub seconds: f64,
    /// Final weighted RMS residual, radiance units (RBF kinds: the greedy's last round).
    pub weighted_rms: f64,
    /// A baseline's final least-squares cost.
    pub final_cost: Option<f64>,
    /// Anything worth telling the user (fallbacks taken, settings adjusted).
    pub notes: Vec<String>,
}

/// Progress of a running fit.
#[derive(Clone, Debug, PartialEq)]
pub enum FitProgress {
    /// A new stage started (`"extracting samples"`, `"fitting spatial RBF"`...).
    Stage(String),
    /// A greedy round finished.
    Round {
        /// Which RBF of the model (`"rbf"`, `"diffuse"`, `"specular"`...).
        part: String,
        /// Round number, from 0.
        round: usize,
        /// Centres after the round.
        centres: usize,
        /// Weighted RMS residual over all samples.
        weighted_rms: f64,
        /// Largest absolute weighted residual.
        max_abs: f64,
    },
    /// A baseline's optimizer iteration.
    Iteration {
        /// Iteration number.
        iteration: usize,
        /// Current cost.
        cost: f64,
    },
}

/// A fitted model that can be saved: a [`Reflectance`] that knows its kind and its file.
pub trait SavedModel: Reflectance {
    /// The kind.
    fn kind(&self) -> ModelKind;
    /// The model file (provenance left empty; [`save_model`] fills it in).
    fn to_file(&self) -> ModelFile;
}

impl SavedModel for RbfModel {
    fn kind(&self) -> ModelKind {
        match self.rbf.domain {
            Domain::Homogeneous => ModelKind::Homogeneous,
            _ => ModelKind::Spatial,
        }
    }
    fn to_file(&self) -> ModelFile {
        RbfModel::to_file(self)
    }
}

impl SavedModel for AlbedoModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Albedo
    }
    fn to_file(&self) -> ModelFile {
        AlbedoModel::to_file(self)
    }
}

impl SavedModel for DichromaticModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Dichromatic
    }
    fn to_file(&self) -> ModelFile {
        DichromaticModel::to_file(self)
    }
}

impl SavedModel for SingleImageModel {
    fn kind(&self) -> ModelKind {
        ModelKind::SingleImage
    }
    fn to_file(&self) -> ModelFile {
        SingleImageModel::to_file(self)
    }
}

impl SavedModel for RegionsModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Regions
    }
    fn to_file(&self) -> ModelFile {
        RegionsModel::to_file(self)
    }
}

/// Fit a model of `settings.kind` to the listed images of `capture`.
pub fn fit(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let start = std::time::Instant::now();
    progress(&FitProgress::Stage("extracting samples".into()));
    let samples = samples::extract(capture, inputs, &settings.samples)?;
    let mut report = FitReport { samples: samples.report, ..FitReport::default() };
    let model = fit_samples(&samples, capture.width(), capture.height(), settings, &mut report, progress)?;
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report))
}

/// Fit a model to samples already extracted (the experiments reuse one sample set for many fits).
/// `width × height` is the size of per-point maps (the capture's pixel grid).
pub fn fit_samples(
    samples: &SampleSet,
    width: usize,
    height: usize,
    settings: &FitSettings,
    report: &mut FitReport,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<Box<dyn SavedModel>> {
    // Refuse, naming --centres, a dense solve that cannot fit in the free memory (issue 7).
    let dense_centres = if settings.kind.is_sharing() { settings.centres } else { 0 };
    crate::limits::check_fit_memory_now(dense_centres, samples.len())?;
    let rbf = settings.rbf();
    let mut on_round = |part: &str, r: &GreedyRound| {
        progress(&FitProgress::Round {
            part: part.to_string(),
            round: r.round,
            centres: r.centres,
            weighted_rms: r.weighted_rms,
            max_abs: r.max_abs,
        })
    };
    let mut total_centres = None;
    let (model, rounds): (Box<dyn SavedModel>, Vec<GreedyRound>) = match settings.kind {
        ModelKind::Homogeneous | ModelKind::Spatial => {
            let domain =
                if settings.kind == ModelKind::Homogeneous { Domain::Homogeneous } else { Domain::Spatial };
            let (m, rounds) = RbfModel::fit(domain, samples, &rbf, &mut |r| on_round("rbf", r))?;
            (Box::new(m), rounds)
        }
        ModelKind::Albedo => {
            let (m, rounds) = AlbedoModel::fit(samples, width, height, &rbf, &mut |r| on_round("rbf", r))?;
            (Box::new(m), rounds)
        }
        ModelKind::Dichromatic => {
            let (m, rounds, grey) =
                DichromaticModel::fit_by_colour(samples, width, height, &rbf, &mut |p, r| on_round(p, r))?;
            if grey > 0 {
                report.notes.push(format!(
                    "{grey} of {} samples lie at grey points whose colour cannot separate diffuse from \
                     specular (light colour = diffuse colour); they were kept wholly diffuse",
                    samples.len()
                ));
            }
            total_centres = Some(m.centres());
            (Box::new(m), rounds)
        }
        ModelKind::SingleImage => {
            let images = {
                let mut v = samples.image.clone();
                v.sort_unstable();
                v.dedup();
                v.len()
            };
            if images > 1 {
                report.notes.push(format!(
                    "single-image model fitted from {images} images: it ignores w = 2 theta_d / pi"
                ));
            }
            let (m, rounds, grey) =
                SingleImageModel::fit(samples, width, height, &rbf, &mut |r| on_round("specular", r))?;
            if grey > 0 {
                report.notes.push(format!(
                    "{grey} samples at grey points: diffuse albedo from the 20th percentile of their 9x9 neighbourhood"
                ));
            }
            (Box::new(m), rounds)
        }
        ModelKind::Regions => {
            return Err(Error::invalid(
                "--model",
                "`regions` needs a label map: fit it with sharing::regions::RegionsModel::fit",
            ));
        }
        ModelKind::Lambertian
        | ModelKind::Ward
        | ModelKind::CookTorrance
        | ModelKind::Lafortune
        | ModelKind::NoSharing => {
            let fit = crate::baselines::fit(samples, settings, progress)?;
            report.final_cost = Some(fit.report.cost);
            report.weighted_rms = fit.report.weighted_rms;
            report.notes.extend(fit.report.notes);
            return Ok(fit.model);
        }
    };
    report.centres = total_centres.unwrap_or_else(|| rounds.last().map_or(0, |r| r.centres));
    report.weighted_rms = rounds.last().map_or(f64::NAN, |r| r.weighted_rms);
    report.rounds = rounds;
    Ok(model)
}

/// Fit the dichromatic model from a separate diffuse capture (e.g. cross-polarized) and specular
/// capture (parallel − cross) of the same object, camera and lights; `inputs` index both.
pub fn fit_dichromatic_pair(
    diffuse: &Capture,
    specular: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let start = std::time::Instant::now();
    if diffuse.geometry.len() != specular.geometry.len() || diffuse.images.len() != specular.images.len() {
        return Err(Error::invalid(
            "specular capture",
            format!(
                "{} does not match the diffuse capture {} (image size or count differs)",
                specular.source.display(),
                diffuse.source.display()
            ),
        ));
    }
    progress(&FitProgress::Stage("extracting samples".into()));
    let d = samples::extract(diffuse, inputs, &settings.samples)?;
    // Specular samples may be dark (no highlight): never drop them as dark or saturated-free.
    let spec_opts = SampleOptions { dark_floor: None, ..settings.samples.clone() };
    let s = samples::extract(specular, inputs, &spec_opts)?;
    let mut on_round = |part: &str, r: &GreedyRound| {
        progress(&FitProgress::Round {
            part: part.to_string(),
            round: r.round,
            centres: r.centres,
            weighted_rms: r.weighted_rms,
            max_abs: r.max_abs,
        })
    };
    let (m, rounds) = DichromaticModel::fit_separated(
        &d,
        &s,
        diffuse.width(),
        diffuse.height(),
        &settings.rbf(),
        &mut on_round,
    )?;
    let report = FitReport {
        samples: d.report,
        centres: m.centres(),
        weighted_rms: rounds.last().map_or(f64::NAN, |r| r.weighted_rms),
        rounds,
        seconds: start.elapsed().as_secs_f64(),
        ..FitReport::default()
    };
    Ok((Box::new(m), report))
}

/// Rebuild a model from a model file, dispatching on its kind.
pub fn model_from_file(file: &ModelFile) -> Result<Box<dyn SavedModel>> {
    let kind = ModelKind::from_name(&file.kind)
        .map_err(|_| Error::format(&file.path, format!("unknown model kind `{}`", file.kind)))?;
    Ok(match kind {
        ModelKind::Homogeneous | ModelKind::Spatial => Box::new(RbfModel::from_file(file)?),
        ModelKind::Albedo => Box::new(AlbedoModel::from_file(file)?),
        ModelKind::Dichromatic => Box::new(DichromaticModel::from_file(file)?),
        ModelKind::SingleImage => Box::new(SingleImageModel::from_file(file)?),
        ModelKind::Regions => Box::new(RegionsModel::from_file(file)?),
        other => crate::baselines::from_file(file)?.ok_or_else(|| {
            Error::format(
                &file.path,
                format!("model kind `{other}` cannot be loaded by this build of refshare"),
            )
        })?,
    })
}

/// Read a model file and rebuild its model.
pub fn load_model(path: &Path) -> Result<Box<dyn SavedModel>> {
    model_from_file(&ModelFile::load(path)?)
}

/// Save a model with its provenance, atomically.
pub fn save_model(model: &dyn SavedModel, provenance: &Provenance, path: &Path) -> Result<()> {
    let mut file = model.to_file();
    file.provenance = provenance.clone();
    file.save(path)
}
