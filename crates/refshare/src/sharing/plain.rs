//! The plain reflectance-sharing models: one RGB interpolant of the BRDF value over the
//! homogeneous domain `(u, v, w)` or the spatial domain `(x, y, u, v, w)` (docs/method.md §1).
//!
//! | parameter | meaning | default |
//! |---|---|---|
//! | `centres` | greedy centre budget | 1000 |
//! | `m_w` | metric weight of `w = 2θd/π` | [`DEFAULT_M_W`](super::DEFAULT_M_W) |
//! | `m_xy` | metric weight of `(x, y)` (spatial only) | [`DEFAULT_M_XY`](super::DEFAULT_M_XY) |
//! | `smoothing` | spline smoothing `ρ` | 0 |
//!
//! The fit weights each sample by `cos θi`, so the greedy residual is a radiance residual; the
//! three channels share centres. Predicted values are clamped at 0.

use super::shared::{clamp_brdf, Domain, HomogeneousParams, RbfMeta, RbfPart, RbfSettings, SpatialParams};
use super::GreedyRound;
use crate::fitting::{FitContext, FitProgress, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{GpuRecipe, GpuRecipeFn, Program, StoredRbf, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};

/// An RGB BRDF interpolated over a homogeneous or spatial domain.
pub struct RbfModel {
    /// The fitted interpolant (3 channels).
    pub rbf: RbfPart,
    /// The settings it was fitted with.
    pub settings: RbfSettings,
}

impl RbfModel {
    /// Fit to the samples over `domain` ([`Domain::Homogeneous`] or [`Domain::Spatial`]).
    pub fn fit(
        domain: Domain,
        samples: &SampleSet,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&GreedyRound),
    ) -> Result<(RbfModel, Vec<GreedyRound>)> {
        let values: Vec<f64> = samples.value.iter().flat_map(|v| v.map(f64::from)).collect();
        let weights: Vec<f64> = samples.weight.iter().map(|&w| w as f64).collect();
        let what = format!("{} fit", domain.name());
        let (rbf, rounds) = RbfPart::fit(&what, domain, samples, &values, 3, &weights, settings, on_round)?;
        Ok((RbfModel { rbf, settings: settings.clone() }, rounds))
    }

    /// Number of centres.
    pub fn centres(&self) -> usize {
        self.rbf.interpolant.len()
    }

    /// The model file: kind = the domain name, tensors `rbf.*` (see [`RbfPart::to_file`]).
    pub fn to_file(&self) -> ModelFile {
        let ip = &self.rbf.interpolant;
        let value = "RGB BRDF (1/sr), clamped at 0 when evaluated";
        let meta = RbfMeta {
            channels: Some(3),
            ..RbfMeta::new(self.rbf.domain, ip.metric(), &self.settings, self.centres(), value)
        };
        let mut f = ModelFile::with_meta(self.rbf.domain.name(), &meta);
        self.rbf.to_file(&mut f, "rbf.");
        f
    }

    /// Read a model file written by [`RbfModel::to_file`] over `domain`.
    pub fn from_file(file: &ModelFile, domain: Domain) -> Result<RbfModel> {
        let meta: RbfMeta = file.meta_as()?;
        if meta.domain != domain.name() {
            return Err(Error::format(
                &file.path,
                format!("model of kind `{}` has RBF domain `{}`", file.kind, meta.domain),
            ));
        }
        let rbf = RbfPart::from_file(file, "rbf.", domain, 3)?;
        let settings = RbfSettings::from_meta(&meta, rbf.interpolant.len());
        Ok(RbfModel { rbf, settings })
    }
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

/// Fit an [`RbfModel`] over `domain`, reporting greedy rounds as part `rbf`.
fn fit_kind(
    domain: Domain,
    samples: &SampleSet,
    settings: &RbfSettings,
    ctx: &mut FitContext<'_>,
) -> Result<Box<dyn SavedModel>> {
    let progress = &mut *ctx.progress;
    let (m, rounds) =
        RbfModel::fit(domain, samples, settings, &mut |r| progress(&FitProgress::round("rbf", r)))?;
    ctx.report.set_rounds(rounds, m.centres());
    Ok(Box::new(m))
}

/// The kind `homogeneous`: one RGB RBF over `(u, v, w)`.
pub struct HomogeneousKind;

crate::fitting::register_kind! {
    /// Reflectance sharing, one BRDF: an RBF over `(u, v, w)`.
    Homogeneous "homogeneous" Sharing HomogeneousKind
}

impl Kind for HomogeneousKind {
    const KIND: ModelKind = ModelKind::Homogeneous;
    type Settings = HomogeneousParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(rbf_recipe);

    fn dense_centres(settings: &HomogeneousParams) -> usize {
        settings.centres
    }
    fn fit(
        samples: &SampleSet,
        settings: &HomogeneousParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        fit_kind(Domain::Homogeneous, samples, &settings.rbf(ctx.seed), ctx)
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(RbfModel::from_file(file, Domain::Homogeneous)?))
    }
}

/// The kind `spatial`: one RGB RBF over `(x, y, u, v, w)`.
pub struct SpatialKind;

crate::fitting::register_kind! {
    /// Reflectance sharing, spatially varying: an RBF over `(x, y, u, v, w)`.
    Spatial "spatial" Sharing SpatialKind
}

impl Kind for SpatialKind {
    const KIND: ModelKind = ModelKind::Spatial;
    type Settings = SpatialParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(rbf_recipe);

    fn dense_centres(settings: &SpatialParams) -> usize {
        settings.centres
    }
    fn fit(
        samples: &SampleSet,
        settings: &SpatialParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        fit_kind(Domain::Spatial, samples, &settings.rbf(ctx.seed), ctx)
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(RbfModel::from_file(file, Domain::Spatial)?))
    }
}

/// `max(rbf, 0)`, the RBF under `rbf.`.
fn rbf_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    Ok(Terms { rbf: Some(StoredRbf::new(file, "rbf.", 3)), ..Terms::new(Program::Rbf) }.into())
}

impl Reflectance for RbfModel {
    fn name(&self) -> String {
        format!("rbf-{}({} centres)", self.rbf.domain.name(), self.centres())
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        let flat = out.as_flattened_mut();
        self.rbf.eval_points(queries, flat);
        for x in flat.iter_mut() {
            *x = clamp_brdf(*x);
        }
    }
}
