//! The isotropic Ward and Cook–Torrance families for the parametric fits.
//!
//! | family | coefficients (RGB, ≥ 0) | shape (fitted) | fixed |
//! |---|---|---|---|
//! | [`WardFamily`] | `kd`, `ks` | `alpha ∈ (0.005, 1)` | — |
//! | [`CookTorranceFamily`] | `kd`, `ks` | Beckmann `m ∈ (0.005, 1)` | Schlick `f0` (default 0.04) |
//!
//! `ks` is per channel (coloured highlights, e.g. metals), the roughness is one scalar. The
//! Cook–Torrance `f0` is not fitted: away from grazing angles it only rescales `ks`, so fitting
//! both is ill-conditioned; docs/protocol.md's S2 uses 0.04, and the value is settable.
//! The roughness is bounded through a logistic in log space: `α = lo·(hi/lo)^σ(t)`.

use super::data::SplitMix64;
use super::files::lobe_recipe;
use super::files::{parametric_from_file, ParametricMeta, StoredFamily};
use super::parametric::{Family, ParametricOptions};
use super::{fit_parametric, ParametricParams};
use crate::fitting::{FitContext, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{GpuRecipeFn, LobeFamily};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::models::{CookTorrance, Ward};
use refshare_core::{Error, Result, Vec3};

/// Lower and upper bounds of the roughness of both families.
pub const ROUGHNESS_BOUNDS: (f64, f64) = (0.005, 1.0);

/// Fixed roughness grid the starts always include.
const ROUGHNESS_GRID: [f64; 5] = [0.03, 0.08, 0.15, 0.3, 0.6];

/// `lo·(hi/lo)^σ(t)`: maps ℝ onto `(lo, hi)` smoothly in log space.
pub fn bounded_from_unconstrained(t: f64, (lo, hi): (f64, f64)) -> f64 {
    let s = 1.0 / (1.0 + (-t.clamp(-700.0, 700.0)).exp());
    lo * (hi / lo).powf(s)
}

/// The inverse of [`bounded_from_unconstrained`] (values outside are clamped just inside).
pub fn unconstrained_from_bounded(value: f64, (lo, hi): (f64, f64)) -> f64 {
    let s = ((value / lo).ln() / (hi / lo).ln()).clamp(1e-9, 1.0 - 1e-9);
    (s / (1.0 - s)).ln()
}

fn roughness_starts(rng: &mut SplitMix64, random: usize) -> Vec<Vec<f64>> {
    let mut starts: Vec<Vec<f64>> =
        ROUGHNESS_GRID.iter().map(|&a| vec![unconstrained_from_bounded(a, ROUGHNESS_BOUNDS)]).collect();
    for _ in 0..random {
        let a = (rng.range(0.01f64.ln(), 0.8f64.ln())).exp();
        starts.push(vec![unconstrained_from_bounded(a, ROUGHNESS_BOUNDS)]);
    }
    starts
}

fn check_natural(name: &str, p: &[f64], expected: usize) -> Result<()> {
    if p.len() != expected {
        return Err(Error::invalid(
            format!("{name} parameters"),
            format!("{} values, expected {expected}", p.len()),
        ));
    }
    if let Some(i) = p.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!("{name} parameters"), format!("value {i} is {}", p[i])));
    }
    Ok(())
}

fn check_coefficients(name: &str, p: &[f64]) -> Result<()> {
    if let Some(i) = p.iter().position(|v| *v < 0.0) {
        return Err(Error::invalid(
            format!("{name} parameters"),
            format!("coefficient {i} is negative ({})", p[i]),
        ));
    }
    Ok(())
}

/// Isotropic Ward (refshare-core's normalized variant): `kd/π + ks · spec(α)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WardFamily;

impl Family for WardFamily {
    type Model = Ward;
    fn name(&self) -> String {
        "ward".into()
    }
    fn bases(&self) -> usize {
        2
    }
    fn shape_params(&self) -> usize {
        1
    }
    fn build(&self, coeffs: &[[f64; 3]], shape: &[f64]) -> Ward {
        Ward { kd: coeffs[0], ks: coeffs[1], alpha: bounded_from_unconstrained(shape[0], ROUGHNESS_BOUNDS) }
    }
    fn split(&self, m: &Ward) -> (Vec<[f64; 3]>, Vec<f64>) {
        (vec![m.kd, m.ks], vec![unconstrained_from_bounded(m.alpha, ROUGHNESS_BOUNDS)])
    }
    #[inline]
    fn eval(&self, m: &Ward, l: Vec3, v: Vec3) -> [f64; 3] {
        m.eval_local(l, v)
    }
    fn shape_starts(&self, rng: &mut SplitMix64, random: usize) -> Vec<Vec<f64>> {
        roughness_starts(rng, random)
    }
    fn natural(&self, m: &Ward) -> Vec<f64> {
        let mut p = m.kd.to_vec();
        p.extend_from_slice(&m.ks);
        p.push(m.alpha);
        p
    }
    fn natural_len(&self) -> usize {
        7
    }
    fn model_from_natural(&self, p: &[f64]) -> Result<Ward> {
        check_natural("ward", p, 7)?;
        check_coefficients("ward", &p[..6])?;
        if p[6] <= 0.0 {
            return Err(Error::invalid("ward parameters", format!("alpha must be > 0, got {}", p[6])));
        }
        Ok(Ward { kd: [p[0], p[1], p[2]], ks: [p[3], p[4], p[5]], alpha: p[6] })
    }
}

/// Cook–Torrance (Beckmann, V-cavity G, Schlick F with fixed `f0`): `kd/π + ks · DGF/(4 cos cos)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CookTorranceFamily {
    /// Schlick's reflectance at normal incidence, held fixed during the fit.
    pub f0: f64,
}

impl Default for CookTorranceFamily {
    fn default() -> Self {
        CookTorranceFamily { f0: 0.04 }
    }
}

impl Family for CookTorranceFamily {
    type Model = CookTorrance;
    fn name(&self) -> String {
        "cook-torrance".into()
    }
    fn bases(&self) -> usize {
        2
    }
    fn shape_params(&self) -> usize {
        1
    }
    fn build(&self, coeffs: &[[f64; 3]], shape: &[f64]) -> CookTorrance {
        CookTorrance {
            kd: coeffs[0],
            ks: coeffs[1],
            roughness: bounded_from_unconstrained(shape[0], ROUGHNESS_BOUNDS),
            f0: self.f0,
        }
    }
    fn split(&self, m: &CookTorrance) -> (Vec<[f64; 3]>, Vec<f64>) {
        (vec![m.kd, m.ks], vec![unconstrained_from_bounded(m.roughness, ROUGHNESS_BOUNDS)])
    }
    #[inline]
    fn eval(&self, m: &CookTorrance, l: Vec3, v: Vec3) -> [f64; 3] {
        m.eval_local(l, v)
    }
    fn shape_starts(&self, rng: &mut SplitMix64, random: usize) -> Vec<Vec<f64>> {
        roughness_starts(rng, random)
    }
    fn natural(&self, m: &CookTorrance) -> Vec<f64> {
        let mut p = m.kd.to_vec();
        p.extend_from_slice(&m.ks);
        p.push(m.roughness);
        p.push(m.f0);
        p
    }
    fn natural_len(&self) -> usize {
        8
    }
    fn model_from_natural(&self, p: &[f64]) -> Result<CookTorrance> {
        check_natural("cook-torrance", p, 8)?;
        check_coefficients("cook-torrance", &p[..6])?;
        if p[6] <= 0.0 || !(0.0..=1.0).contains(&p[7]) {
            return Err(Error::invalid(
                "cook-torrance parameters",
                format!("need roughness > 0 and f0 in [0, 1], got {} and {}", p[6], p[7]),
            ));
        }
        Ok(CookTorrance { kd: [p[0], p[1], p[2]], ks: [p[3], p[4], p[5]], roughness: p[6], f0: p[7] })
    }
}

/// The kind `ward`.
pub struct WardKind;

crate::fitting::register_kind! {
    /// Baseline: isotropic Ward.
    Ward "ward" Baseline WardKind
}

impl Kind for WardKind {
    const KIND: ModelKind = ModelKind::Ward;
    type Settings = ParametricParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(|file, _| lobe_recipe(file, LobeFamily::Ward));

    fn fit(
        samples: &SampleSet,
        settings: &ParametricParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let opts = ParametricOptions { seed: ctx.seed, ..ParametricOptions::default() };
        fit_parametric(WardFamily, samples, settings.per_point, &opts, ctx)
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        parametric_from_file::<WardFamily>(file)
    }
}

/// The kind `cook-torrance` (Schlick `f0` fixed at 0.04).
pub struct CookTorranceKind;

crate::fitting::register_kind! {
    /// Baseline: Cook–Torrance (Beckmann, Schlick).
    CookTorrance "cook-torrance" Baseline CookTorranceKind
}

impl Kind for CookTorranceKind {
    const KIND: ModelKind = ModelKind::CookTorrance;
    type Settings = ParametricParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(|file, _| lobe_recipe(file, LobeFamily::CookTorrance));

    fn fit(
        samples: &SampleSet,
        settings: &ParametricParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let opts = ParametricOptions { seed: ctx.seed, ..ParametricOptions::default() };
        fit_parametric(CookTorranceFamily::default(), samples, settings.per_point, &opts, ctx)
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        parametric_from_file::<CookTorranceFamily>(file)
    }
}

// How the family is described in its model file (baselines/files.rs stores every family alike).
impl StoredFamily for WardFamily {
    fn kind(&self) -> ModelKind {
        ModelKind::Ward
    }
    fn meta(&self) -> ParametricMeta {
        ParametricMeta {
            family: "ward".into(),
            params: "kd0 kd1 kd2 ks0 ks1 ks2 alpha".into(),
            ..Default::default()
        }
    }
    fn from_meta(_: &ParametricMeta, _: &ModelFile) -> Result<Self> {
        Ok(WardFamily)
    }
}

impl StoredFamily for CookTorranceFamily {
    fn kind(&self) -> ModelKind {
        ModelKind::CookTorrance
    }
    fn meta(&self) -> ParametricMeta {
        ParametricMeta {
            family: "cook-torrance".into(),
            f0: Some(self.f0),
            params: "kd0 kd1 kd2 ks0 ks1 ks2 m f0".into(),
            ..Default::default()
        }
    }
    fn from_meta(meta: &ParametricMeta, file: &ModelFile) -> Result<Self> {
        let f0 =
            meta.f0.ok_or_else(|| Error::format(&file.path, "model metadata has no number `meta.f0`"))?;
        Ok(CookTorranceFamily { f0 })
    }
}
