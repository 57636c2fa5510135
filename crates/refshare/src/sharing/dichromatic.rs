//! The dichromatic model (docs/method.md §1, "Texture and colour"):
//! `f_k(x, θ) = a_k(x) · d_k(x, θ) + g(x, θ)`, so radiance `I_k = s_k (a_k d_k + g) cos θi`.
//!
//! | part | what |
//! |---|---|
//! | `a_k(x)` | per-texel diffuse albedo: median over the point's diffuse samples of `π · f_diffuse,k` |
//! | `d_k(x, θ)` | 5-D spatial RBF, 3 channels, fitted to `f_diffuse,k / a_k` (weights `cos θi · mean a`) |
//! | `g(x, θ)` | 5-D spatial RBF, 1 channel: the specular BRDF, the same in every channel |
//!
//! Because sample values are BRDF values (radiance already divided by the light's RGB intensity
//! `s_k`), a specular reflection that has the light's colour in radiance is *white* in `f`: the
//! specular term is one scalar `g`, and rendering multiplies by `s_k` like for any BRDF.
//!
//! Two ways to get diffuse and specular samples:
//! 1. **Separate captures** ([`DichromaticModel::fit_separated`]): a diffuse capture (e.g.
//!    cross-polarized) and a specular capture (parallel − cross) of the same object under the same
//!    lights; the specular sample value is the mean of its three channels.
//! 2. **Colour separation** ([`separate_by_colour`]), SUV-style (Mallick et al. 2005): rotate RGB so
//!    one axis `S = (1, 1, 1)/√3` is the source colour in `f` space. The `U, V` part of a sample
//!    is purely diffuse, so it gives the diffuse hue; the diffuse part's `S` component follows from
//!    the point's *least specular* sample: the ratio `ρ(x) = min over the point's samples of
//!    S / |UV|` (specular only ever adds to `S`). Then `diffuse = UV + ρ|UV| Ŝ` and
//!    `g = max(0, (S − ρ|UV|)/√3)`. A grey (colourless) diffuse point has `|UV| ≈ 0` and cannot be
//!    separated by colour: its samples stay wholly diffuse (counted in the fit notes).

use super::albedo::AlbedoMap;
use super::shared::{clamp_brdf, Domain, RbfMeta, RbfPart, RbfSettings, SpatialParams};
use super::GreedyRound;
use crate::fitting::{
    FitContext, FitProgress, FitReport, FitSettings, Kind, ModelKind, SavedModel, SubLoader,
};
use crate::gpu::{Factor, GpuRecipe, GpuRecipeFn, Program, StoredRbf, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use crate::texture::Grid;
use refshare_capture::Capture;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};

/// `|UV| / |f|` below which a sample's colour says nothing about its diffuse hue.
const GREY_RATIO: f32 = 1e-3;

/// Samples split into a diffuse RGB part and a scalar specular part (same order as the input).
#[derive(Clone, Debug)]
pub struct Separation {
    /// Diffuse BRDF value per sample, RGB.
    pub diffuse: Vec<[f32; 3]>,
    /// Specular BRDF value per sample (white).
    pub specular: Vec<f32>,
    /// Per sample: its point's colour did not allow a separation (left wholly diffuse).
    pub grey: Vec<bool>,
    /// Number of `true` in `grey`.
    pub grey_samples: usize,
}

/// SUV-style colour separation of samples whose light colour is divided out (module docs).
/// Points are the texels of the samples' grid.
pub fn separate_by_colour(samples: &SampleSet) -> Result<Separation> {
    separate_by_colour_windowed(samples, 0)
}

/// As [`separate_by_colour`], but the diffuse ratio `ρ` of a texel is the minimum over the
/// `(2·radius + 1)²` texels around it: with one sample per point (one image) the point itself
/// cannot tell diffuse from specular, its neighbours (same diffuse chroma, other `θh`) can.
pub fn separate_by_colour_windowed(samples: &SampleSet, radius: usize) -> Result<Separation> {
    let probe = Grid::new(samples.grid.width, samples.grid.height, "dichromatic separation")?;
    let Grid { width, height } = probe;
    let inv_sqrt3 = 1.0 / 3f32.sqrt();
    let s_and_uv = |f: [f32; 3]| {
        let s = (f[0] + f[1] + f[2]) * inv_sqrt3;
        let uv = [f[0] - s * inv_sqrt3, f[1] - s * inv_sqrt3, f[2] - s * inv_sqrt3];
        (s, (uv[0] * uv[0] + uv[1] * uv[1] + uv[2] * uv[2]).sqrt())
    };
    // Per texel: the minimum of S/|UV| over coloured samples (grey samples skipped).
    let mut own = vec![f32::INFINITY; width * height];
    let texel: Vec<usize> =
        samples.xy.iter().map(|xy| probe.texel_of([xy[0] as f64, xy[1] as f64])).collect();
    for (i, f) in samples.value.iter().enumerate() {
        let (s, uv) = s_and_uv(*f);
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if uv > GREY_RATIO * norm && uv > 0.0 {
            own[texel[i]] = own[texel[i]].min(s / uv);
        }
    }
    let ratio = if radius == 0 {
        own
    } else {
        let mut out = vec![f32::INFINITY; width * height];
        for r in 0..height {
            for c in 0..width {
                let mut m = f32::INFINITY;
                for rr in r.saturating_sub(radius)..(r + radius + 1).min(height) {
                    for cc in c.saturating_sub(radius)..(c + radius + 1).min(width) {
                        m = m.min(own[rr * width + cc]);
                    }
                }
                out[r * width + c] = m;
            }
        }
        out
    };
    let mut out = Separation {
        diffuse: Vec::with_capacity(samples.len()),
        specular: Vec::with_capacity(samples.len()),
        grey: Vec::with_capacity(samples.len()),
        grey_samples: 0,
    };
    for (i, f) in samples.value.iter().enumerate() {
        let rho = ratio[texel[i]];
        let (s, uv) = s_and_uv(*f);
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if !rho.is_finite() || uv <= GREY_RATIO * norm {
            out.grey_samples += 1;
            out.grey.push(true);
            out.diffuse.push(*f);
            out.specular.push(0.0);
            continue;
        }
        let g = ((s - rho * uv) * inv_sqrt3).max(0.0);
        out.diffuse.push(f.map(|c| (c - g).max(0.0)));
        out.specular.push(g);
        out.grey.push(false);
    }
    Ok(out)
}

/// `f_k = a_k(x) d_k(x, θ) + g(x, θ)`.
pub struct DichromaticModel {
    /// Diffuse albedo `a_k(x)` (`π · f` units).
    pub albedo: AlbedoMap,
    /// Normalized diffuse `d_k`, 3 channels, spatial domain.
    pub diffuse: RbfPart,
    /// Specular `g`, 1 channel, spatial domain.
    pub specular: RbfPart,
    /// The settings both RBFs were fitted with.
    pub settings: RbfSettings,
}

impl DichromaticModel {
    /// Fit from samples and their separation into diffuse and specular values.
    pub fn fit_separation(
        samples: &SampleSet,
        separation: &Separation,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&str, &GreedyRound),
    ) -> Result<(DichromaticModel, Vec<GreedyRound>)> {
        if separation.diffuse.len() != samples.len() || separation.specular.len() != samples.len() {
            return Err(Error::invalid("dichromatic fit", "separation and samples differ in length"));
        }
        let pi = std::f32::consts::PI;
        let (mut albedo, texel) =
            AlbedoMap::median_of_samples(samples, |i| separation.diffuse[i].map(|f| pi * f))?;
        let g = albedo.global_median();
        for t in albedo.texels.iter_mut() {
            for (a, g) in t.iter_mut().zip(&g) {
                *a = a.max(g * 1e-3).max(1e-8);
            }
        }
        let mut dvals = Vec::with_capacity(samples.len() * 3);
        let mut dweights = Vec::with_capacity(samples.len());
        for ((&t, f), &w) in texel.iter().zip(&separation.diffuse).zip(&samples.weight) {
            let a = albedo.texels[t as usize];
            dvals.extend(f.iter().zip(&a).map(|(&f, &a)| f as f64 / a as f64));
            dweights.push(w as f64 * (a[0] + a[1] + a[2]) as f64 / 3.0);
        }
        let (diffuse, _) = RbfPart::fit(
            "dichromatic diffuse fit",
            Domain::Spatial,
            samples,
            &dvals,
            3,
            &dweights,
            settings,
            &mut |r| on_round("diffuse", r),
        )?;
        let svals: Vec<f64> = separation.specular.iter().map(|&g| g as f64).collect();
        let sweights: Vec<f64> = samples.weight.iter().map(|&w| w as f64).collect();
        let (specular, rounds) = RbfPart::fit(
            "dichromatic specular fit",
            Domain::Spatial,
            samples,
            &svals,
            1,
            &sweights,
            settings,
            &mut |r| on_round("specular", r),
        )?;
        Ok((DichromaticModel { albedo, diffuse, specular, settings: settings.clone() }, rounds))
    }

    /// Fit from one capture's samples, separated by colour ([`separate_by_colour`]). Returns the
    /// number of samples that could not be separated too.
    pub fn fit_by_colour(
        samples: &SampleSet,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&str, &GreedyRound),
    ) -> Result<(DichromaticModel, Vec<GreedyRound>, usize)> {
        let sep = separate_by_colour(samples)?;
        let (m, rounds) = DichromaticModel::fit_separation(samples, &sep, settings, on_round)?;
        Ok((m, rounds, sep.grey_samples))
    }

    /// Fit from a diffuse and a specular sample set of the same object and lights (e.g. cross- and
    /// parallel-minus-cross-polarized captures). Samples are matched by (image, pixel); a diffuse
    /// sample without a specular partner gets specular 0.
    pub fn fit_separated(
        diffuse: &SampleSet,
        specular: &SampleSet,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&str, &GreedyRound),
    ) -> Result<(DichromaticModel, Vec<GreedyRound>)> {
        let mut spec_of = std::collections::HashMap::with_capacity(specular.len());
        for i in 0..specular.len() {
            let v = specular.value[i];
            spec_of.insert((specular.image[i], specular.pixel[i]), ((v[0] + v[1] + v[2]) / 3.0).max(0.0));
        }
        let sep = Separation {
            diffuse: diffuse.value.clone(),
            specular: (0..diffuse.len())
                .map(|i| spec_of.get(&(diffuse.image[i], diffuse.pixel[i])).copied().unwrap_or(0.0))
                .collect(),
            grey: vec![false; diffuse.len()],
            grey_samples: 0,
        };
        DichromaticModel::fit_separation(diffuse, &sep, settings, on_round)
    }

    /// Total centres of both RBFs.
    pub fn centres(&self) -> usize {
        self.diffuse.interpolant.len() + self.specular.interpolant.len()
    }

    /// The model file: kind `dichromatic`, tensors `albedo`, `diffuse.*` (3 channels) and
    /// `specular.*` (1 channel).
    pub fn to_file(&self) -> ModelFile {
        let value = "BRDF_k = albedo_k(x) * diffuse_k(x,y,u,v,w) + specular(x,y,u,v,w), clamped at 0";
        let metric = self.diffuse.interpolant.metric();
        let meta = RbfMeta::new(Domain::Spatial, metric, &self.settings, self.centres(), value);
        let mut f = ModelFile::with_meta("dichromatic", &meta);
        self.albedo.to_file(&mut f, "albedo", "per-texel diffuse albedo a_k, row 0 at y = 1, nearest texel");
        self.diffuse.to_file(&mut f, "diffuse.");
        self.specular.to_file(&mut f, "specular.");
        f
    }

    /// Read a model file written by [`DichromaticModel::to_file`].
    pub fn from_file(file: &ModelFile) -> Result<DichromaticModel> {
        let meta: RbfMeta = file.meta_as()?;
        let albedo = AlbedoMap::from_file(file, "albedo")?;
        let diffuse = RbfPart::from_file(file, "diffuse.", Domain::Spatial, 3)?;
        let specular = RbfPart::from_file(file, "specular.", Domain::Spatial, 1)?;
        let centres = diffuse.interpolant.len().max(specular.interpolant.len());
        let settings = RbfSettings::from_meta(&meta, centres);
        Ok(DichromaticModel { albedo, diffuse, specular, settings })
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

/// `max(max(A · d, 0) + max(g, 0), 0)`: the albedo map, the diffuse RBF `d` under `diffuse.` and
/// the one-channel specular RBF `g` under `specular.`.
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    Ok(Terms {
        rbf: Some(StoredRbf::new(file, "diffuse.", 3)),
        specular: Some(StoredRbf::new(file, "specular.", 1)),
        factor: Some(Factor::map(file, "albedo", 1.0)),
        ..Terms::new(Program::Dichromatic)
    }
    .into())
}

/// The kind `dichromatic`: separated by the capture's cross-polarized pairs where it has them
/// ([`fit_pair`]), by colour otherwise.
pub struct DichromaticKind;

crate::fitting::register_kind! {
    /// Dichromatic: diffuse albedo × per-channel RBF + a scalar specular RBF.
    Dichromatic "dichromatic" Sharing DichromaticKind
}

impl Kind for DichromaticKind {
    const KIND: ModelKind = ModelKind::Dichromatic;
    type Settings = SpatialParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn dense_centres(settings: &SpatialParams) -> usize {
        settings.centres
    }
    fn fit_capture(
        capture: &Capture,
        inputs: &[usize],
        settings: &FitSettings,
        progress: &mut dyn FnMut(&FitProgress),
    ) -> Option<Result<(Box<dyn SavedModel>, FitReport)>> {
        let (diffuse, specular) = match capture.polarization_pair() {
            Ok(Some(pair)) => pair,
            Ok(None) => return None, // no pairs: separated by colour, from the samples
            Err(e) => return Some(Err(e)),
        };
        Some(fit_pair(&diffuse, &specular, inputs, settings, progress).map(|(model, mut report)| {
            report.notes.push(
                "diffuse and specular separated by the capture's cross-polarized pairs (diffuse: the \
                 cross exposure; specular: image − cross), not by colour"
                    .into(),
            );
            (model, report)
        }))
    }
    fn fit(
        samples: &SampleSet,
        settings: &SpatialParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let progress = &mut *ctx.progress;
        let (m, rounds, grey) =
            DichromaticModel::fit_by_colour(samples, &settings.rbf(ctx.seed), &mut |p, r| {
                progress(&FitProgress::round(p, r))
            })?;
        if grey > 0 {
            ctx.report.notes.push(format!(
                "{grey} of {} samples lie at grey points whose colour cannot separate diffuse from \
                 specular (light colour = diffuse colour); they were kept wholly diffuse",
                samples.len()
            ));
        }
        ctx.report.set_rounds(rounds, m.centres());
        Ok(Box::new(m))
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(DichromaticModel::from_file(file)?))
    }
}

impl Reflectance for DichromaticModel {
    fn name(&self) -> String {
        format!(
            "rbf-dichromatic({} diffuse + {} specular centres)",
            self.diffuse.interpolant.len(),
            self.specular.interpolant.len()
        )
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        self.diffuse.eval_points(queries, out.as_flattened_mut());
        let mut spec = vec![0.0f32; queries.len()];
        self.specular.eval_points(queries, &mut spec);
        for ((q, o), g) in queries.iter().zip(out.iter_mut()).zip(&spec) {
            let a = self.albedo.lookup(q.xy);
            let g = clamp_brdf(*g);
            for (o, a) in o.iter_mut().zip(&a) {
                *o = clamp_brdf(clamp_brdf(*o * a) + g);
            }
        }
    }
}

/// Fit the dichromatic model from a separate diffuse capture (e.g. cross-polarized) and specular
/// capture (parallel − cross) of the same object, camera and lights; `inputs` index both.
/// `settings.params` are the dichromatic kind's.
pub fn fit_pair(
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
    let params = crate::fitting::resolve::<DichromaticKind>(&settings.params)?;
    progress(&FitProgress::Stage("extracting samples".into()));
    let d = crate::samples::extract(diffuse, inputs, &settings.samples)?;
    // Specular samples may be dark (no highlight): never drop them as dark.
    let spec_opts = crate::samples::SampleOptions { dark_floor: None, ..settings.samples.clone() };
    let s = crate::samples::extract(specular, inputs, &spec_opts)?;
    let rbf = params.rbf(settings.seed);
    let (m, rounds) =
        DichromaticModel::fit_separated(&d, &s, &rbf, &mut |part, r| progress(&FitProgress::round(part, r)))?;
    let mut report = FitReport { samples: d.report, seconds: 0.0, ..FitReport::default() };
    report.set_rounds(rounds, m.centres());
    report.seconds = start.elapsed().as_secs_f64();
    Ok((Box::new(m), report))
}
