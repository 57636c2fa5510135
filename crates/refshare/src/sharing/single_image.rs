//! The single-image model (docs/method.md §1): from one orthographic image under one directional
//! light every sample has the same `θd`, so the domain is `(x, y, u, v)`:
//! `f_k(x, θ) = a_k(x)/π + g(x, y, u, v)`, a Lambertian diffuse albedo plus a 4-D specular RBF.
//!
//! | part | estimate |
//! |---|---|
//! | `a_k(x)` | colour separation ([`separate_by_colour_windowed`](super::dichromatic::separate_by_colour_windowed), the diffuse ratio from the 9×9 texels around the point) where the diffuse colour differs from the light's; at grey points, the 20th percentile of `π·f_k` over the 9×9 texels around the point (specular light only adds, so a low percentile over a neighbourhood is the diffuse level where the albedo varies slowly) |
//! | `g` | `max(0, mean_k (f_k − a_k/π))` per sample, fitted with a 4-D RBF, metric `diag(m_xy, m_xy, 1, 1)`, weights `cos θi` |
//!
//! Given more than one image the model still fits (it ignores `w`), but it is meant for one.

use super::albedo::AlbedoMap;
use super::dichromatic::separate_by_colour_windowed;
use super::shared::{clamp_brdf, Domain, RbfMeta, RbfPart, RbfSettings, SingleImageParams};
use super::GreedyRound;
use crate::fitting::{FitContext, FitProgress, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{Factor, GpuRecipe, GpuRecipeFn, Program, StoredRbf, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use crate::texture::Grid;
use refshare_core::{Reflectance, Result, ShadingPoint};

/// Half-width of the neighbourhood for grey points, texels.
const WINDOW_RADIUS: usize = 4;
/// Percentile of `π·f` over the neighbourhood taken as the diffuse albedo at grey points.
const WINDOW_PERCENTILE: f64 = 0.2;

/// `f_k = a_k(x)/π + g(x, y, u, v)`.
pub struct SingleImageModel {
    /// Lambertian albedo per texel.
    pub albedo: AlbedoMap,
    /// Specular `g`, 1 channel, domain `(x, y, u, v)`.
    pub specular: RbfPart,
    /// Fit settings.
    pub settings: RbfSettings,
}

impl SingleImageModel {
    /// Fit to the samples (normally of one image); the albedo map is the samples' grid.
    /// Returns the number of samples at grey points (albedo from the neighbourhood) too.
    pub fn fit(
        samples: &SampleSet,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&GreedyRound),
    ) -> Result<(SingleImageModel, Vec<GreedyRound>, usize)> {
        let pi = std::f32::consts::PI;
        let sep = separate_by_colour_windowed(samples, WINDOW_RADIUS)?;
        let Grid { width, height } = samples.grid;
        let (mut albedo, texel) = AlbedoMap::median_of_samples(samples, |i| sep.diffuse[i].map(|f| pi * f))?;
        // Texels whose samples are all grey: a low percentile of the raw π·f around them.
        let (raw, _) = AlbedoMap::median_of_samples(samples, |i| samples.value[i].map(|f| pi * f))?;
        let mut grey = vec![false; width * height];
        let mut has = vec![false; width * height];
        for (i, &t) in texel.iter().enumerate() {
            has[t as usize] = true;
            if sep.grey[i] {
                grey[t as usize] = true;
            }
        }
        let mut window = Vec::new();
        for r in 0..height {
            for c in 0..width {
                let t = r * width + c;
                if !grey[t] {
                    continue;
                }
                window.clear();
                for rr in r.saturating_sub(WINDOW_RADIUS)..(r + WINDOW_RADIUS + 1).min(height) {
                    for cc in c.saturating_sub(WINDOW_RADIUS)..(c + WINDOW_RADIUS + 1).min(width) {
                        if has[rr * width + cc] {
                            window.push(raw.texels[rr * width + cc]);
                        }
                    }
                }
                let mut ch = Vec::with_capacity(window.len());
                for k in 0..3 {
                    ch.clear();
                    ch.extend(window.iter().map(|w| w[k]));
                    let idx = ((ch.len() - 1) as f64 * WINDOW_PERCENTILE).round() as usize;
                    ch.select_nth_unstable_by(idx, |a, b| a.total_cmp(b));
                    albedo.texels[t][k] = ch[idx];
                }
            }
        }
        let values: Vec<f64> = (0..samples.len())
            .map(|i| {
                let a = albedo.texels[texel[i] as usize];
                let f = samples.value[i];
                let excess: f32 = (0..3).map(|k| f[k] - a[k] / pi).sum::<f32>() / 3.0;
                excess.max(0.0) as f64
            })
            .collect();
        let weights: Vec<f64> = samples.weight.iter().map(|&w| w as f64).collect();
        let (specular, rounds) = RbfPart::fit(
            "single-image specular fit",
            Domain::SingleImage,
            samples,
            &values,
            1,
            &weights,
            settings,
            on_round,
        )?;
        let grey_samples = texel.iter().filter(|&&t| grey[t as usize]).count();
        Ok((SingleImageModel { albedo, specular, settings: settings.clone() }, rounds, grey_samples))
    }

    /// Centres of the specular RBF.
    pub fn centres(&self) -> usize {
        self.specular.interpolant.len()
    }

    /// The model file: kind `single-image`, tensors `albedo` and `specular.*` (d = 4, 1 channel).
    pub fn to_file(&self) -> ModelFile {
        let value = "BRDF_k = albedo_k(x) / pi + specular(x, y, u, v), clamped at 0";
        let metric = self.specular.interpolant.metric();
        let meta = RbfMeta::new(Domain::SingleImage, metric, &self.settings, self.centres(), value);
        let mut f = ModelFile::with_meta("single-image", &meta);
        self.albedo.to_file(
            &mut f,
            "albedo",
            "per-texel Lambertian albedo a_k, row 0 at y = 1, nearest texel",
        );
        self.specular.to_file(&mut f, "specular.");
        f
    }

    /// Read a model file written by [`SingleImageModel::to_file`].
    pub fn from_file(file: &ModelFile) -> Result<SingleImageModel> {
        let meta: RbfMeta = file.meta_as()?;
        let albedo = AlbedoMap::from_file(file, "albedo")?;
        let specular = RbfPart::from_file(file, "specular.", Domain::SingleImage, 1)?;
        let settings = RbfSettings::from_meta(&meta, specular.interpolant.len());
        Ok(SingleImageModel { albedo, specular, settings })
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

/// `max(a/π + max(g(x, y, u, v), 0), 0)`: the albedo map divided by π (as the model divides, in
/// f32) and the one-channel RBF under `specular.`.
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    Ok(Terms {
        rbf: Some(StoredRbf::new(file, "specular.", 1)),
        factor: Some(Factor::map(file, "albedo", std::f32::consts::FRAC_1_PI)),
        ..Terms::new(Program::PlusGloss)
    }
    .into())
}

/// The kind `single-image`.
pub struct SingleImageKind;

crate::fitting::register_kind! {
    /// One input image: Lambertian albedo + a 4-D specular RBF over `(x, y, u, v)`.
    SingleImage "single-image" Sharing SingleImageKind
}

impl Kind for SingleImageKind {
    const KIND: ModelKind = ModelKind::SingleImage;
    type Settings = SingleImageParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn dense_centres(settings: &SingleImageParams) -> usize {
        settings.centres
    }
    fn fit(
        samples: &SampleSet,
        settings: &SingleImageParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let images = {
            let mut v = samples.image.clone();
            v.sort_unstable();
            v.dedup();
            v.len()
        };
        if images > 1 {
            ctx.report.notes.push(format!(
                "single-image model fitted from {images} images: it ignores w = 2 theta_d / pi"
            ));
        }
        let progress = &mut *ctx.progress;
        let (m, rounds, grey) = SingleImageModel::fit(samples, &settings.rbf(ctx.seed), &mut |r| {
            progress(&FitProgress::round("specular", r))
        })?;
        if grey > 0 {
            ctx.report.notes.push(format!(
                "{grey} samples at grey points: diffuse albedo from the 20th percentile of their 9x9 neighbourhood"
            ));
        }
        ctx.report.set_rounds(rounds, m.centres());
        Ok(Box::new(m))
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(SingleImageModel::from_file(file)?))
    }
}

impl Reflectance for SingleImageModel {
    fn name(&self) -> String {
        format!("rbf-single-image({} specular centres)", self.centres())
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        let mut spec = vec![0.0f32; queries.len()];
        self.specular.eval_points(queries, &mut spec);
        let inv_pi = std::f32::consts::FRAC_1_PI;
        for ((q, o), g) in queries.iter().zip(out.iter_mut()).zip(&spec) {
            let above = q.n.dot(q.l) > 0.0 && q.n.dot(q.v) > 0.0;
            if !above {
                *o = [0.0; 3];
                continue;
            }
            let a = self.albedo.lookup(q.xy);
            let g = clamp_brdf(*g);
            *o = a.map(|a| clamp_brdf(a * inv_pi + g));
        }
    }
}
