//! The diffuse-base model for real, spatially varying objects:
//!
//! ```text
//! f_k(x, q) = max(a_k(x) + s(x) · r_k(q), 0),       radiance_k = E_k · (cos θi · f_k + e_k(x))
//! ```
//!
//! a robust per-point diffuse albedo `a(x)` (BRDF units, `ρ/π`) carries the texture, one RBF
//! `r(q)` over the homogeneous angular domain `q = (u, v, w)` — shared by the whole surface —
//! carries everything the albedo does not (highlights, retro-reflection, the departure from
//! Lambert), a per-point scale `s(x)` of it (1 without `residual_scale`) lets the highlight's
//! strength vary over the surface ([`super::residual_scale`]), and an optional per-point
//! light-independent term `e(x)` (radiance per unit light) absorbs what the surface receives
//! indirectly: interreflections in concavities. At worst the model is a per-pixel Lambertian
//! fit; the shared residual is what a few images cannot give a point on its own.
//!
//! | setting | meaning | default |
//! |---|---|---|
//! | `albedo` | `per-pixel` (one `a` per texel) or `global` (one `a` for the surface: one material) | `per-pixel` |
//! | `ambient` | fit `e(x) ≥ 0`, ridge `ambient_ridge · Σ cos²` toward 0 | on, 0.3 |
//! | `centres` | RBF centres (left to the default on fewer than 304 samples: half as many as samples, with a note) | 300 |
//! | `centre_choice` | `farthest` (farthest-point over 20 000 samples of the subset) or `greedy` (50 farthest, then batches of the 50 worst residuals ≥ 0.02 apart) | `farthest` |
//! | `m_w` | metric weight of `w` (`M = diag(1, 1, m_w)`) | 0.55 |
//! | `ridge` | relative ridge of the RBF weights | 1e-6 |
//! | `fit_samples` | random subset of samples the RBF is fitted on | 60 000 |
//! | `keep_highlights_deg` | samples with `θh` below this always in the subset (the others importance-weighted) | 0 |
//! | `rounds` | backfitting rounds | 4 |
//! | `anchor_radius` | zero anchors ([`super::anchors`]) in the part of `(u, v, w)` farther than this from every sample, so the residual tapers to the base there (0: none) | 0.15 |
//! | `residual_scale` | fit the per-point scale `s(x)` of the residual after the rounds (`per-pixel` only) | on (`global`: off) |
//! | `scale_ridge` | ridge `λ` of `s` towards 1, relative to the point's predicted radiance ([`super::residual_scale`]) | 0.01 |
//! | `albedo_prior` | prior of the per-point `a` towards the least-squares albedo of its surroundings, in samples of average `cos² θi` (`per-pixel` only; `auto`'s variant: 1) | 0 |
//! | `albedo_prior_radius` | the surroundings: texels within this half-width, a fraction of the grid's larger side (1: the whole surface; `auto`'s variant: 0.03) | 1 |
//!
//! **Fit.** `a` starts as a trimmed per-point least-squares Lambertian fit (with ≥ 4 samples the
//! brightest and the darkest go: a highlight and a shadow), `e = 0`. Each round: (1) `r` is the
//! least-squares RBF regression ([`refshare_rbf::fit_least_squares`]) of `f − a − e/cos θi` with
//! weights `cos² θi` (a radiance residual) on fixed centres, chosen in the first round;
//! (2) per point and channel, `(a, e)` solve the 2×2 weighted least squares of the radiance
//! residual `R − cos θi · r(q)` (with `e < 0` clamped to 0 and `a` refitted), plus, with
//! `albedo_prior` `τ`, the penalty `τ · mean(cos² θi) · (a − g)²` towards `g`, the
//! least-squares albedo of that residual over the texels within `albedo_prior_radius`, so a point
//! lit in few photographs leans on its surroundings and one lit in many on itself (the whole
//! surface as `g` fooled the folds where a second material is hardly lit, docs/RESULTS.md, "The
//! albedo prior"); `global` takes one
//! `a` over all points and no `e`. Pixels without samples take the median albedo of the others.
//! Then, with `residual_scale`, per point `(a, s)` solve the least squares of the radiance with
//! `r` and `e` fixed and the same prior ([`super::residual_scale`]).
//!
//! The settings were chosen on the DiLiGenT cat, reading and ball photographs by validation on
//! the input images (docs/protocol.md); `--model auto` picks `per-pixel` or `global` per capture.

use super::albedo::AlbedoMap;
use super::anchors::zero_anchors;
use super::residual_scale::{ScaleMap, TexelSums, SCALE_RIDGE};
use super::shared::{clamp_brdf, Domain, RbfPart};
use crate::fitting::{FitContext, FitProgress, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{Factor, GpuRecipe, GpuRecipeFn, Program, ScaleMapPart, StoredRbf, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use crate::texture::Grid;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};
use refshare_rbf::{farthest_points, fit_least_squares, Interpolant, SplitMix64};
use serde::{Deserialize, Serialize};

/// The default [`Recipe::anchor_radius`]: set on the DiLiGenT cat at K = 10 during development
/// (one albedo 2.71 → 0.37 on new lights), not chosen by leave-one-object-out; on the eight
/// DiLiGenT objects with it no candidate fails the screen (docs/RESULTS.md, "auto's screen").
pub const ANCHOR_RADIUS: f64 = 0.15;

/// Where the albedo varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AlbedoMode {
    /// One albedo per texel (textured, multi-material objects).
    PerPixel,
    /// One albedo for the whole surface (a single material).
    Global,
}

/// How the RBF centres are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CentreChoice {
    /// Farthest-point sampling of the angular domain.
    Farthest,
    /// Batches of the worst-fitted samples (sharp highlights get centres).
    Greedy,
}

/// The settings of the kind `diffuse-base`: `albedo` picks a preset ([`Recipe::per_pixel`],
/// [`Recipe::global`]) and any other field given overrides it (module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiffuseBaseParams {
    /// Per-pixel (default) or global albedo, and with it the preset of the other settings.
    pub albedo: Option<AlbedoMode>,
    /// Fit the light-independent term `e(x)`.
    pub ambient: Option<bool>,
    /// Ridge of `e` relative to `Σ cos² θi`.
    pub ambient_ridge: Option<f64>,
    /// RBF centres.
    pub centres: Option<usize>,
    /// How the centres are chosen.
    pub centre_choice: Option<CentreChoice>,
    /// Metric weight of `w`.
    pub m_w: Option<f64>,
    /// Relative ridge of the RBF weights.
    pub ridge: Option<f64>,
    /// Samples in the RBF's fitting subset.
    pub fit_samples: Option<usize>,
    /// Samples with `θh` below this many degrees are always in the subset.
    pub keep_highlights_deg: Option<f64>,
    /// Backfitting rounds.
    pub rounds: Option<usize>,
    /// Zero anchors farther than this from every sample (0: none).
    pub anchor_radius: Option<f64>,
    /// Fit the per-point scale of the residual.
    pub residual_scale: Option<bool>,
    /// Ridge of the scale towards 1.
    pub scale_ridge: Option<f64>,
    /// Prior of the per-point albedo towards its surroundings' albedo, in samples.
    pub albedo_prior: Option<f64>,
    /// Half-width of the prior's window, a fraction of the grid's larger side (1: the surface).
    pub albedo_prior_radius: Option<f64>,
}

impl DiffuseBaseParams {
    /// The preset of `albedo` with the given fields applied.
    pub fn recipe(&self) -> Recipe {
        let preset = match self.albedo.unwrap_or(AlbedoMode::PerPixel) {
            AlbedoMode::PerPixel => Recipe::per_pixel(),
            AlbedoMode::Global => Recipe::global(),
        };
        Recipe {
            albedo: preset.albedo,
            ambient: self.ambient.unwrap_or(preset.ambient),
            ambient_ridge: self.ambient_ridge.unwrap_or(preset.ambient_ridge),
            centres: self.centres.unwrap_or(preset.centres),
            centre_choice: self.centre_choice.unwrap_or(preset.centre_choice),
            m_w: self.m_w.unwrap_or(preset.m_w),
            ridge: self.ridge.unwrap_or(preset.ridge),
            fit_samples: self.fit_samples.unwrap_or(preset.fit_samples),
            keep_highlights_deg: self.keep_highlights_deg.unwrap_or(preset.keep_highlights_deg),
            rounds: self.rounds.unwrap_or(preset.rounds),
            anchor_radius: self.anchor_radius.unwrap_or(preset.anchor_radius),
            residual_scale: self.residual_scale.unwrap_or(preset.residual_scale),
            scale_ridge: self.scale_ridge.unwrap_or(preset.scale_ridge),
            albedo_prior: self.albedo_prior.unwrap_or(preset.albedo_prior),
            albedo_prior_radius: self.albedo_prior_radius.unwrap_or(preset.albedo_prior_radius),
        }
    }

    /// The one-material preset.
    pub fn global() -> Self {
        DiffuseBaseParams { albedo: Some(AlbedoMode::Global), ..Default::default() }
    }
}

/// A complete diffuse-base recipe (what a fit uses and a model file records).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Recipe {
    /// Per-pixel or global albedo.
    pub albedo: AlbedoMode,
    /// Fit the light-independent term `e(x)`.
    pub ambient: bool,
    /// Ridge of `e` relative to `Σ cos² θi`.
    pub ambient_ridge: f64,
    /// RBF centres.
    pub centres: usize,
    /// How the centres are chosen.
    pub centre_choice: CentreChoice,
    /// Metric weight of `w`.
    pub m_w: f64,
    /// Relative ridge of the RBF weights.
    pub ridge: f64,
    /// Samples in the RBF's fitting subset.
    pub fit_samples: usize,
    /// Samples with `θh` below this many degrees are always in the subset.
    pub keep_highlights_deg: f64,
    /// Backfitting rounds.
    pub rounds: usize,
    /// Zero anchors ([`super::anchors`]) farther than this metric distance from every sample;
    /// 0: none.
    pub anchor_radius: f64,
    /// Fit the per-point scale of the residual (absent from files written before it: off).
    #[serde(default)]
    pub residual_scale: bool,
    /// Ridge of the scale towards 1, relative to the point's predicted radiance.
    pub scale_ridge: f64,
    /// Prior of the per-point albedo towards its surroundings' albedo: the weight of that many
    /// samples of average `cos² θi` (0: none; absent from files written before it).
    #[serde(default)]
    pub albedo_prior: f64,
    /// The prior's target is the least-squares albedo of the texels within this half-width of
    /// the point, a fraction of the grid's larger side (1: the whole surface).
    #[serde(default = "whole_surface")]
    pub albedo_prior_radius: f64,
}

fn whole_surface() -> f64 {
    1.0
}

impl Default for Recipe {
    fn default() -> Self {
        Recipe::per_pixel()
    }
}

impl Recipe {
    /// The textured-object preset (the default).
    pub fn per_pixel() -> Self {
        Recipe {
            albedo: AlbedoMode::PerPixel,
            ambient: true,
            ambient_ridge: 0.3,
            centres: 300,
            centre_choice: CentreChoice::Farthest,
            m_w: 0.55,
            ridge: 1e-6,
            fit_samples: 60_000,
            keep_highlights_deg: 0.0,
            rounds: 4,
            anchor_radius: ANCHOR_RADIUS,
            residual_scale: true,
            scale_ridge: SCALE_RIDGE,
            albedo_prior: 0.0,
            albedo_prior_radius: 1.0,
        }
    }

    /// The one-material preset: one albedo, no ambient, greedy centres, sharp highlights kept.
    pub fn global() -> Self {
        Recipe {
            albedo: AlbedoMode::Global,
            ambient: false,
            centre_choice: CentreChoice::Greedy,
            // Chosen by leave-one-object-out over the eight DiLiGenT objects at K = 3, 5, 10
            // (docs/RESULTS.md, "The one-albedo ridge"); 1e-12 left the residual an
            // interpolant of its samples' noise.
            ridge: 1e-4,
            fit_samples: 30_000,
            keep_highlights_deg: 15.0,
            residual_scale: false,
            ..Recipe::per_pixel()
        }
    }

    fn validate(&self) -> Result<()> {
        let positive = |flag: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(flag, format!("{v} must be finite and > 0")))
            }
        };
        positive("m_w", self.m_w)?;
        if !(self.anchor_radius.is_finite() && self.anchor_radius >= 0.0) {
            return Err(Error::invalid(
                "anchor_radius",
                format!("{} must be finite and ≥ 0", self.anchor_radius),
            ));
        }
        if self.residual_scale && self.albedo == AlbedoMode::Global {
            return Err(Error::invalid("residual_scale", "a per-point scale needs `albedo` per-pixel"));
        }
        if !(self.ridge.is_finite()
            && self.ridge >= 0.0
            && self.scale_ridge.is_finite()
            && self.scale_ridge >= 0.0
            && self.ambient_ridge.is_finite()
            && self.ambient_ridge >= 0.0)
        {
            return Err(Error::invalid("ridge", "must be finite and ≥ 0"));
        }
        if !(self.albedo_prior.is_finite() && self.albedo_prior >= 0.0) {
            return Err(Error::invalid(
                "albedo_prior",
                format!("{} must be finite and ≥ 0", self.albedo_prior),
            ));
        }
        if !(self.albedo_prior_radius > 0.0 && self.albedo_prior_radius <= 1.0) {
            return Err(Error::invalid(
                "albedo_prior_radius",
                format!("{} must be in (0, 1]", self.albedo_prior_radius),
            ));
        }
        if self.centres < 8 || self.fit_samples < self.centres || self.rounds == 0 {
            return Err(Error::invalid(
                "centres",
                format!(
                    "{} centres, {} fit samples, {} rounds: need ≥ 8 centres, ≥ as many samples, ≥ 1 round",
                    self.centres, self.fit_samples, self.rounds
                ),
            ));
        }
        Ok(())
    }
}

/// `f = max(a(x) + r(q), 0)` plus the light-independent `e(x)` (module docs).
pub struct DiffuseBaseModel {
    /// Diffuse albedo `a(x)`, BRDF units (`ρ/π`), per texel.
    pub diffuse: AlbedoMap,
    /// Light-independent radiance per unit light `e(x)`, per texel (`None`: none).
    pub ambient: Option<AlbedoMap>,
    /// The residual's scale `s(x)`, per texel (`None`: 1 everywhere).
    pub residual_scale: Option<ScaleMap>,
    /// The shared residual `r(u, v, w)`, 3 channels.
    pub residual: RbfPart,
    /// Fitted without cast-shadowed samples: render with the capture's cast shadows.
    pub cast_shadows: bool,
    /// The settings it was fitted with.
    pub settings: Recipe,
    /// The seed it was fitted with.
    pub seed: u64,
}

/// Per-sample data the fit works on.
struct Data {
    /// Texel per sample.
    texel: Vec<usize>,
    /// `cos θi` per sample.
    cos: Vec<f64>,
    /// Radiance per unit light `R = f · cos θi`, per sample and channel.
    radiance: Vec<[f64; 3]>,
    /// `(u, v, w)` per sample, f64 row-major.
    points: Vec<f64>,
}

/// Samples a fit needs beyond its centres (the albedo and ambient maps and the polynomial take
/// a few degrees of freedom of their own).
pub const MIN_SPARE_SAMPLES: usize = 4;

impl DiffuseBaseModel {
    /// Fit to the samples (module docs); the maps have a texel per cell of the samples' grid.
    pub fn fit(
        samples: &SampleSet,
        settings: &Recipe,
        seed: u64,
        on_round: &mut dyn FnMut(usize),
    ) -> Result<DiffuseBaseModel> {
        settings.validate()?;
        let grid = Grid::new(samples.grid.width, samples.grid.height, "diffuse-base maps")?;
        if samples.len() < settings.centres + MIN_SPARE_SAMPLES {
            return Err(Error::numerical(
                "diffuse-base fit",
                format!("{} samples are too few for {} centres", samples.len(), settings.centres),
            ));
        }
        let data = Data {
            texel: samples.xy.iter().map(|xy| grid.texel_of([xy[0] as f64, xy[1] as f64])).collect(),
            cos: samples.weight.iter().map(|&c| c as f64).collect(),
            radiance: samples
                .value
                .iter()
                .zip(&samples.weight)
                .map(|(f, &c)| f.map(|v| v as f64 * c as f64))
                .collect(),
            points: Domain::Homogeneous.sample_points(samples),
        };
        let metric = [1.0, 1.0, settings.m_w];
        let (subset, importance) = fit_subset(samples, settings, seed);
        let mut base = Base::initial(&data, grid, settings.albedo);
        let mut centres: Vec<f64> = Vec::new();
        let mut residual = None;
        let mut at_samples = Vec::new();
        let mut sub_points: Vec<f64> =
            subset.iter().flat_map(|&i| data.points[3 * i..3 * i + 3].to_vec()).collect();
        let anchors = zero_anchors(&sub_points, &metric, settings.anchor_radius, seed);
        sub_points.extend_from_slice(&anchors);
        for round in 0..settings.rounds {
            let (mut target, mut weight) = residual_targets(&data, &base, &subset, &importance);
            let anchor_weight = weight.iter().sum::<f64>() / weight.len().max(1) as f64;
            target.resize(target.len() + anchors.len(), 0.0);
            weight.resize(weight.len() + anchors.len() / 3, anchor_weight);
            if round == 0 {
                centres = choose_centres(&sub_points, &target, &weight, &metric, settings, seed)?;
            }
            let r = fit_least_squares(&sub_points, 3, &target, 3, &weight, &metric, &centres, settings.ridge)
                .map_err(|e| Error::numerical("diffuse-base residual fit", e.to_string()))?;
            at_samples = eval_all(&r, &data.points);
            base.refit(&data, &at_samples, settings);
            residual = Some(r);
            on_round(round);
        }
        let residual = residual.expect("at least one round");
        let residual_scale =
            settings.residual_scale.then(|| base.fit_scale(&data, &at_samples, settings.scale_ridge));
        Ok(DiffuseBaseModel {
            diffuse: base.albedo_map(),
            ambient: settings.ambient.then(|| base.ambient_map()),
            residual_scale,
            residual: RbfPart::new(Domain::Homogeneous, residual),
            cast_shadows: samples.without_cast_shadows,
            settings: settings.clone(),
            seed,
        })
    }

    /// Number of RBF centres.
    pub fn centres(&self) -> usize {
        self.residual.interpolant.len()
    }
}

/// The subset the RBF is fitted on and each member's importance weight (module docs).
fn fit_subset(samples: &SampleSet, settings: &Recipe, seed: u64) -> (Vec<usize>, Vec<f64>) {
    let sin_keep = settings.keep_highlights_deg.to_radians().sin();
    let kept: Vec<usize> = if settings.keep_highlights_deg > 0.0 {
        (0..samples.len())
            .filter(|&i| (samples.uvw[i][0].hypot(samples.uvw[i][1]) as f64) < sin_keep)
            .collect()
    } else {
        Vec::new()
    };
    let mut is_kept = vec![false; samples.len()];
    kept.iter().for_each(|&i| is_kept[i] = true);
    let others: Vec<usize> = (0..samples.len()).filter(|&i| !is_kept[i]).collect();
    let room = settings.fit_samples.saturating_sub(kept.len());
    let chosen = random_subset(others.len(), room, seed);
    let weight = if chosen.is_empty() { 1.0 } else { others.len() as f64 / chosen.len() as f64 };
    let mut subset = kept.clone();
    subset.extend(chosen.iter().map(|&j| others[j]));
    let mut importance = vec![1.0; kept.len()];
    importance.resize(subset.len(), weight);
    (subset, importance)
}

/// `count` of `0..n`, seeded, in increasing order (all when `n ≤ count`).
fn random_subset(n: usize, count: usize, seed: u64) -> Vec<usize> {
    if n <= count {
        return (0..n).collect();
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix64::new(seed ^ 0xd1ff_05e0);
    for i in 0..count {
        let j = i + rng.below(n - i);
        idx.swap(i, j);
    }
    idx.truncate(count);
    idx.sort_unstable();
    idx
}

/// The RBF's targets `f − a − e/cos θi` (BRDF units) and weights `cos² θi · importance`.
fn residual_targets(data: &Data, base: &Base, subset: &[usize], importance: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut target = Vec::with_capacity(3 * subset.len());
    let mut weight = Vec::with_capacity(subset.len());
    for (&i, &iw) in subset.iter().zip(importance) {
        let (a, e) = base.at(data.texel[i]);
        let c = data.cos[i];
        for k in 0..3 {
            target.push((data.radiance[i][k] - e[k]) / c - a[k]);
        }
        weight.push(c * c * iw);
    }
    (target, weight)
}

/// The centres, raw `(u, v, w)` rows (module docs, `centre_choice`).
fn choose_centres(
    points: &[f64],
    target: &[f64],
    weight: &[f64],
    metric: &[f64],
    settings: &Recipe,
    seed: u64,
) -> Result<Vec<f64>> {
    let n = weight.len();
    let probe = random_subset(n, 20_000, seed ^ 1);
    let probe_points: Vec<f64> = probe.iter().flat_map(|&i| points[3 * i..3 * i + 3].to_vec()).collect();
    let rows = |idx: &[usize], from: &[f64]| -> Vec<f64> {
        idx.iter().flat_map(|&i| from[3 * i..3 * i + 3].to_vec()).collect()
    };
    if settings.centre_choice == CentreChoice::Farthest {
        return Ok(rows(&farthest_points(&probe_points, 3, metric, settings.centres, seed), &probe_points));
    }
    const BATCH: usize = 50;
    const MIN_SEPARATION: f64 = 0.02;
    let mut centres =
        rows(&farthest_points(&probe_points, 3, metric, BATCH.min(settings.centres), seed), &probe_points);
    while centres.len() / 3 < settings.centres {
        let fit = fit_least_squares(points, 3, target, 3, weight, metric, &centres, settings.ridge)
            .map_err(|e| Error::numerical("diffuse-base greedy centres", e.to_string()))?;
        let predicted = eval_all(&fit, points);
        let mut worst: Vec<(f64, usize)> = (0..n)
            .map(|i| {
                let e2: f64 = (0..3).map(|k| (target[3 * i + k] - predicted[i][k]).powi(2)).sum();
                ((weight[i] * e2).sqrt(), i)
            })
            .collect();
        worst.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let far_enough = |c: &[f64], p: &[f64]| {
            c.chunks_exact(3).all(|q| {
                (0..3).map(|k| ((q[k] - p[k]) * metric[k]).powi(2)).sum::<f64>()
                    >= MIN_SEPARATION * MIN_SEPARATION
            })
        };
        let before = centres.len();
        let mut added = Vec::new();
        for &(_, i) in &worst {
            if added.len() / 3 >= BATCH || (centres.len() + added.len()) / 3 >= settings.centres {
                break;
            }
            let p = &points[3 * i..3 * i + 3];
            if far_enough(&centres, p) && far_enough(&added, p) {
                added.extend_from_slice(p);
            }
        }
        centres.extend(added);
        if centres.len() == before {
            break; // every candidate is within the separation of a centre
        }
    }
    Ok(centres)
}

/// `r` at every row of `points`, RGB.
fn eval_all(r: &Interpolant, points: &[f64]) -> Vec<[f64; 3]> {
    let q: Vec<f32> = points.iter().map(|&v| v as f32).collect();
    let mut out = vec![0.0f32; q.len()];
    r.evaluator().eval(&q, &mut out);
    out.chunks_exact(3).map(|c| [c[0] as f64, c[1] as f64, c[2] as f64]).collect()
}

/// The per-texel (or global) albedo and ambient being fitted.
struct Base {
    grid: Grid,
    mode: AlbedoMode,
    albedo: Vec<[f64; 3]>,
    ambient: Vec<[f64; 3]>,
    /// Texels that have samples.
    seen: Vec<bool>,
    /// The albedo's prior of the last refit.
    prior: Prior,
}

impl Base {
    /// The trimmed per-texel Lambertian start (module docs); global: one least-squares albedo.
    fn initial(data: &Data, grid: Grid, mode: AlbedoMode) -> Base {
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); grid.len()];
        for (i, &t) in data.texel.iter().enumerate() {
            members[t].push(i);
        }
        let seen: Vec<bool> = members.iter().map(|m| !m.is_empty()).collect();
        let lambert = |idx: &[usize]| -> [f64; 3] {
            let scc: f64 = idx.iter().map(|&i| data.cos[i] * data.cos[i]).sum();
            std::array::from_fn(|k| {
                idx.iter().map(|&i| data.radiance[i][k] * data.cos[i]).sum::<f64>() / scc.max(1e-300)
            })
        };
        let albedo = match mode {
            AlbedoMode::Global => vec![lambert(&(0..data.cos.len()).collect::<Vec<_>>()); grid.len()],
            AlbedoMode::PerPixel => members
                .iter()
                .map(|m| {
                    if m.is_empty() {
                        return [0.0; 3];
                    }
                    let mut sorted = m.clone();
                    let luminance = |i: usize| (0..3).map(|k| data.radiance[i][k]).sum::<f64>() / data.cos[i];
                    sorted.sort_by(|&a, &b| luminance(a).total_cmp(&luminance(b)).then(a.cmp(&b)));
                    if sorted.len() >= 4 {
                        lambert(&sorted[1..sorted.len() - 1])
                    } else {
                        lambert(&sorted)
                    }
                })
                .collect(),
        };
        Base { grid, mode, albedo, ambient: vec![[0.0; 3]; grid.len()], seen, prior: Prior::default() }
    }

    fn at(&self, t: usize) -> ([f64; 3], [f64; 3]) {
        (self.albedo[t], self.ambient[t])
    }

    /// Refit `a` (and `e`) to the radiance residual `R − cos θi · r(q)` (module docs).
    fn refit(&mut self, data: &Data, r: &[[f64; 3]], settings: &Recipe) {
        // Per texel and channel: S_cc, S_c, S_1, S_ct, S_t.
        let mut sums = vec![[[0.0f64; 5]; 3]; self.grid.len()];
        for (i, &t) in data.texel.iter().enumerate() {
            let c = data.cos[i];
            for k in 0..3 {
                let target = data.radiance[i][k] - c * r[i][k];
                let s = &mut sums[t][k];
                s[0] += c * c;
                s[1] += c;
                s[2] += 1.0;
                s[3] += c * target;
                s[4] += target;
            }
        }
        if self.mode == AlbedoMode::Global {
            let a: [f64; 3] = std::array::from_fn(|k| {
                let (scc, sct) = sums.iter().fold((0.0, 0.0), |acc, s| (acc.0 + s[k][0], acc.1 + s[k][3]));
                sct / scc.max(1e-300)
            });
            self.albedo.iter_mut().for_each(|t| *t = a);
            return;
        }
        self.prior = Prior::of(&sums, data, self.grid, settings);
        let prior = &self.prior;
        for (t, s) in sums.iter().enumerate().filter(|(t, _)| self.seen[*t]) {
            for (k, &[scc, sc, s1, sct, st]) in s.iter().enumerate() {
                let (pw, pa) = (prior.weight, prior.weight * prior.target(t)[k]);
                let (a, e) = if settings.ambient {
                    solve_albedo_ambient(scc, sc, s1, sct, st, settings.ambient_ridge, pw, pa)
                } else {
                    ((sct + pa) / (scc + pw).max(1e-300), 0.0)
                };
                self.albedo[t][k] = a;
                self.ambient[t][k] = e;
            }
        }
    }

    /// The per-texel scale of the residual `r` (at the samples: `r`), refitting the albedo with
    /// it ([`super::residual_scale`]); texels without samples keep `s = 1`.
    fn fit_scale(&mut self, data: &Data, r: &[[f64; 3]], lambda: f64) -> ScaleMap {
        let mut sums = vec![TexelSums::default(); self.grid.len()];
        for (i, &t) in data.texel.iter().enumerate() {
            let (a, e) = (self.albedo[t], self.ambient[t]);
            let c = data.cos[i];
            let target = std::array::from_fn(|k| data.radiance[i][k] - e[k]);
            let predicted = std::array::from_fn(|k| c * (a[k] + r[i][k]) + e[k]);
            sums[t].add(c, target, r[i], predicted);
        }
        for (t, s) in sums.iter_mut().enumerate() {
            s.add_prior(self.prior.weight, self.prior.target(t));
        }
        let mut scale = ScaleMap::filled(self.grid, 1.0);
        for (t, s) in sums.iter().enumerate() {
            if let Some((s, a)) = s.solve(lambda) {
                scale.texels[t] = s as f32;
                self.albedo[t] = a;
            }
        }
        scale
    }

    /// The albedo map; texels without samples take the median of the others per channel.
    fn albedo_map(&self) -> AlbedoMap {
        self.map(&self.albedo, true)
    }

    fn ambient_map(&self) -> AlbedoMap {
        self.map(&self.ambient, false)
    }

    fn map(&self, values: &[[f64; 3]], fill_median: bool) -> AlbedoMap {
        let mut texels: Vec<[f32; 3]> = values.iter().map(|v| v.map(|c| c as f32)).collect();
        let fill: [f32; 3] = std::array::from_fn(|k| {
            let mut seen: Vec<f32> =
                (0..texels.len()).filter(|&t| self.seen[t]).map(|t| texels[t][k]).collect();
            if fill_median {
                crate::stats::median(&mut seen)
            } else {
                0.0
            }
        });
        for (t, v) in texels.iter_mut().enumerate() {
            if !self.seen[t] {
                *v = fill;
            }
        }
        AlbedoMap { grid: self.grid, texels }
    }
}

/// Minimize `Σ (t − c·a − e)² + λ·S_cc·e² + P·(a − g)²` with `e ≥ 0` (`pw` = P, `pa` = P·g: the
/// albedo prior, [`Prior`]).
#[allow(clippy::too_many_arguments)]
fn solve_albedo_ambient(
    scc: f64,
    sc: f64,
    s1: f64,
    sct: f64,
    st: f64,
    lambda: f64,
    pw: f64,
    pa: f64,
) -> (f64, f64) {
    let (a11, a12, a22) = (scc + pw, sc, s1 + lambda * scc);
    let sct = sct + pa;
    let det = a11 * a22 - a12 * a12;
    if det > 1e-12 * a11 * a22 {
        let a = (a22 * sct - a12 * st) / det;
        let e = (a11 * st - a12 * sct) / det;
        if e >= 0.0 {
            return (a, e);
        }
    }
    (sct / a11.max(1e-300), 0.0)
}

/// The per-point albedo's prior: a penalty `P·(a − g)²` with `P` the weight of
/// [`Recipe::albedo_prior`] samples of average `cos² θi`, so that a point seen in few photographs
/// leans on its surroundings and a point seen in many on itself. `g` is the least-squares albedo
/// of the texels within [`Recipe::albedo_prior_radius`] of the point (the whole surface: one `g`).
#[derive(Clone, Debug, Default)]
struct Prior {
    weight: f64,
    target: Target,
}

/// The prior's `g`.
#[derive(Clone, Debug, Default)]
enum Target {
    /// No prior (weight 0).
    #[default]
    None,
    /// The whole surface's one albedo.
    Surface([f64; 3]),
    /// One per texel: its window's.
    Texels(Vec<[f64; 3]>),
}

impl Prior {
    /// From the per-texel sums of `refit` (`[S_cc, S_c, S_1, S_ct, S_t]` per channel).
    fn of(sums: &[[[f64; 5]; 3]], data: &Data, grid: Grid, recipe: &Recipe) -> Prior {
        if recipe.albedo_prior <= 0.0 || data.cos.is_empty() {
            return Prior::default();
        }
        let mean_cc = data.cos.iter().map(|c| c * c).sum::<f64>() / data.cos.len() as f64;
        let weight = recipe.albedo_prior * mean_cc;
        let half = (recipe.albedo_prior_radius * grid.width.max(grid.height) as f64).round() as usize;
        if half >= grid.width.max(grid.height) {
            let albedo = std::array::from_fn(|k| {
                let (scc, sct) = sums.iter().fold((0.0, 0.0), |acc, s| (acc.0 + s[k][0], acc.1 + s[k][3]));
                sct / scc.max(1e-300)
            });
            return Prior { weight, target: Target::Surface(albedo) };
        }
        Prior { weight, target: Target::Texels(window_albedo(sums, grid, half.max(1))) }
    }

    /// The target at texel `t`.
    fn target(&self, t: usize) -> [f64; 3] {
        match &self.target {
            Target::None => [0.0; 3],
            Target::Surface(g) => *g,
            Target::Texels(g) => g[t],
        }
    }
}

/// Per texel, `Σ S_ct / Σ S_cc` over the `(2·half + 1)²` window around it (clipped to the grid),
/// by summed-area tables. A window without samples takes 0 (its texels have none either).
fn window_albedo(sums: &[[[f64; 5]; 3]], grid: Grid, half: usize) -> Vec<[f64; 3]> {
    let (w, h) = (grid.width, grid.height);
    // table[(r)(w + 1) + c]: the sums over rows < r and columns < c, per channel (S_cc, S_ct).
    let mut table = vec![[[0.0f64; 2]; 3]; (w + 1) * (h + 1)];
    for r in 0..h {
        for c in 0..w {
            let s = &sums[r * w + c];
            for k in 0..3 {
                for (m, field) in [0, 3].into_iter().enumerate() {
                    table[(r + 1) * (w + 1) + c + 1][k][m] =
                        s[k][field] + table[r * (w + 1) + c + 1][k][m] + table[(r + 1) * (w + 1) + c][k][m]
                            - table[r * (w + 1) + c][k][m];
                }
            }
        }
    }
    let area = |r0: usize, c0: usize, r1: usize, c1: usize, k: usize, m: usize| {
        table[r1 * (w + 1) + c1][k][m] - table[r0 * (w + 1) + c1][k][m] - table[r1 * (w + 1) + c0][k][m]
            + table[r0 * (w + 1) + c0][k][m]
    };
    (0..grid.len())
        .map(|t| {
            let (r, c) = grid.row_col(t);
            let (r0, c0, r1, c1) = (
                r.saturating_sub(half),
                c.saturating_sub(half),
                (r + half + 1).min(h),
                (c + half + 1).min(w),
            );
            std::array::from_fn(|k| {
                let scc = area(r0, c0, r1, c1, k, 0);
                if scc > 0.0 {
                    area(r0, c0, r1, c1, k, 1) / scc
                } else {
                    0.0
                }
            })
        })
        .collect()
}

impl DiffuseBaseModel {
    /// Read a model file written by its `to_file` (errors name the file).
    pub fn from_file(file: &ModelFile) -> Result<DiffuseBaseModel> {
        let meta: DiffuseBaseMeta = file.meta_as()?;
        let diffuse = AlbedoMap::from_file(file, "diffuse")?;
        let ambient = if file.has("ambient") { Some(AlbedoMap::from_file(file, "ambient")?) } else { None };
        if ambient.as_ref().is_some_and(|a| a.grid != diffuse.grid) {
            return Err(Error::format(&file.path, "tensors `diffuse` and `ambient` differ in size"));
        }
        let residual_scale = if file.has("residual_scale") {
            Some(ScaleMap::from_file(file, "residual_scale")?)
        } else {
            None
        };
        if residual_scale.as_ref().is_some_and(|s| s.grid != diffuse.grid) {
            return Err(Error::format(&file.path, "tensors `diffuse` and `residual_scale` differ in size"));
        }
        let residual = RbfPart::from_file(file, "residual.", Domain::Homogeneous, 3)?;
        Ok(DiffuseBaseModel {
            diffuse,
            ambient,
            residual_scale,
            residual,
            cast_shadows: meta.cast_shadows,
            settings: meta.settings.unwrap_or_default(),
            seed: meta.seed,
        })
    }

    /// `a(x) + s(x)·r(q)` without the clamp at 0 (0 below either horizon): what a composite
    /// adds to its other parts before clamping the sum.
    pub fn eval_unclamped(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        self.residual.eval_points(queries, out.as_flattened_mut());
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            // One texel for both maps: the loader checks that they share the grid.
            let t = self.diffuse.grid.texel_of(q.xy);
            let a = self.diffuse.texels[t];
            let s = self.residual_scale.as_ref().map_or(1.0, |m| m.texels[t]);
            let above = q.n.dot(q.l) > 0.0 && q.n.dot(q.v) > 0.0;
            for (o, a) in o.iter_mut().zip(&a) {
                *o = if above { s * *o + a } else { 0.0 };
            }
        }
    }
}

impl Reflectance for DiffuseBaseModel {
    fn name(&self) -> String {
        let mode = match self.settings.albedo {
            AlbedoMode::PerPixel => "per-pixel",
            AlbedoMode::Global => "global",
        };
        format!(
            "diffuse-base({mode} albedo + {} centres{}{})",
            self.centres(),
            if self.residual_scale.is_some() { " scaled per point" } else { "" },
            if self.ambient.is_some() { ", ambient" } else { "" }
        )
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        self.eval_unclamped(queries, out);
        for o in out.as_flattened_mut() {
            *o = clamp_brdf(*o);
        }
    }

    fn has_ambient(&self) -> bool {
        self.ambient.is_some()
    }

    fn ambient_at(&self, xy: [f64; 2]) -> [f32; 3] {
        self.ambient.as_ref().map_or([0.0; 3], |m| m.lookup(xy))
    }

    fn casts_shadows(&self) -> bool {
        self.cast_shadows
    }
}

/// The `meta` of a diffuse-base model file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
struct DiffuseBaseMeta {
    value: String,
    settings: Option<Recipe>,
    seed: u64,
    cast_shadows: bool,
    metric: Vec<f64>,
    centres: usize,
}

impl SavedModel for DiffuseBaseModel {
    fn kind(&self) -> ModelKind {
        ModelKind::DiffuseBase
    }

    /// Tensors `diffuse [H, W, 3]` (`a`, 1/sr), `residual_scale [H, W, 1]` (when fitted), `ambient [H, W, 3]` (when fitted; radiance per
    /// unit light) and `residual.*` (homogeneous, 3 channels).
    fn to_file(&self) -> ModelFile {
        let meta = DiffuseBaseMeta {
            value: "BRDF_k = max(diffuse_k(x) + residual_scale(x) * residual_k(u, v, w), 0) (residual_scale 1 when absent); radiance_k = E_k * (cos_i * BRDF_k + ambient_k(x)), \
                    cast shadows from the capture's height field when cast_shadows"
                .into(),
            settings: Some(self.settings.clone()),
            seed: self.seed,
            cast_shadows: self.cast_shadows,
            metric: self.residual.interpolant.metric().to_vec(),
            centres: self.centres(),
        };
        let mut f = ModelFile::with_meta(ModelKind::DiffuseBase.name(), &meta);
        self.diffuse.to_file(
            &mut f,
            "diffuse",
            "diffuse albedo a_k(x) in BRDF units (rho/pi), row 0 at y = 1, nearest texel",
        );
        if let Some(ambient) = &self.ambient {
            ambient.to_file(
                &mut f,
                "ambient",
                "light-independent radiance per unit light e_k(x), row 0 at y = 1",
            );
        }
        if let Some(scale) = &self.residual_scale {
            scale.to_file(
                &mut f,
                "residual_scale",
                "scale s(x) of the residual, in [0, 4], row 0 at y = 1, nearest texel",
            );
        }
        self.residual.to_file(&mut f, "residual.");
        f
    }
}

/// `max(a + s · rbf(u, v, w), 0)`: the diffuse map `diffuse` plus the residual RBF under
/// `residual.`, scaled by `residual_scale` where the file has it (the ambient term and cast
/// shadows come from the model itself).
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    Ok(Terms {
        rbf: Some(StoredRbf::new(file, "residual.", 3)),
        factor: Some(Factor::map(file, "diffuse", 1.0)),
        rbf_scale: file
            .has("residual_scale")
            .then(|| ScaleMapPart { file: file.clone(), tensor: "residual_scale".into() }),
        ..Terms::new(Program::PlusRbf)
    }
    .into())
}

/// The kind `diffuse-base`.
pub struct DiffuseBaseKind;

crate::fitting::register_kind! {
    /// Photographs of real objects: a per-point diffuse albedo, a shared RBF over `(u, v, w)` for
    /// the rest, a light-independent term, cast shadows.
    DiffuseBase "diffuse-base" Sharing DiffuseBaseKind
}

impl Kind for DiffuseBaseKind {
    const KIND: ModelKind = ModelKind::DiffuseBase;
    type Settings = DiffuseBaseParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn dense_centres(_: &DiffuseBaseParams) -> usize {
        0 // normal equations of a few hundred coefficients only
    }

    fn predicts_cast_shadows(
        _: &Self::Settings,
        _: &dyn Fn(&crate::fitting::FitSettings) -> Result<bool>,
    ) -> Result<bool> {
        Ok(true) // its diffuse base is shaded with shadow rays
    }

    fn fit(
        samples: &SampleSet,
        params: &DiffuseBaseParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let mut recipe = params.recipe();
        // The default centres on too few samples (a small region of a `regions` fit, a small
        // capture): half as many centres as samples, said in the report. Centres asked for
        // explicitly stay an error.
        if params.centres.is_none() && samples.len() < recipe.centres + MIN_SPARE_SAMPLES {
            let fewer = samples.len() / 2;
            ctx.report.notes.push(format!(
                "{} samples are too few for the default {} centres: {fewer} centres",
                samples.len(),
                recipe.centres
            ));
            recipe.centres = fewer;
        }
        let settings = &recipe;
        let progress = &mut *ctx.progress;
        let m = DiffuseBaseModel::fit(samples, settings, ctx.seed, &mut |round| {
            progress(&FitProgress::Stage(format!("diffuse-base round {} of {}", round + 1, settings.rounds)))
        })?;
        ctx.report.centres = m.centres();
        if m.cast_shadows {
            ctx.report.notes.push(format!(
                "{} samples in cast shadow left out; renders cast shadows",
                samples.report.cast_shadowed
            ));
        }
        Ok(Box::new(m))
    }

    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(DiffuseBaseModel::from_file(file)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn albedo_and_ambient_solve_their_closed_form() {
        // t = c·0.4 + 0.05 exactly, cos spread: the 2×2 system recovers both (tiny ridge).
        let cs = [0.2, 0.5, 0.7, 0.9];
        let (mut scc, mut sc, mut sct, mut st) = (0.0, 0.0, 0.0, 0.0);
        for &c in &cs {
            let t = 0.4 * c + 0.05;
            scc += c * c;
            sc += c;
            sct += c * t;
            st += t;
        }
        let (a, e) = solve_albedo_ambient(scc, sc, cs.len() as f64, sct, st, 1e-12, 0.0, 0.0);
        assert!((a - 0.4).abs() < 1e-6 && (e - 0.05).abs() < 1e-6, "{a} {e}");
        // A negative offset is clamped: e = 0 and a the plain least-squares albedo.
        let (a, e) = solve_albedo_ambient(
            scc,
            sc,
            cs.len() as f64,
            sct - 0.2 * sc,
            st - 0.2 * cs.len() as f64,
            1e-12,
            0.0,
            0.0,
        );
        assert_eq!(e, 0.0);
        assert!((a - (sct - 0.2 * sc) / scc).abs() < 1e-12);
    }

    #[test]
    fn the_albedo_prior_is_one_more_sample_at_the_surface_albedo() {
        // P·(a − g)² is the squared residual of a sample with cos = √P, target √P·g and no
        // ambient term (s1 unchanged): solve both ways.
        let (cs, ts) = ([0.3, 0.6, 0.8], [0.2, 0.31, 0.45]);
        let sums = |extra: Option<(f64, f64)>| {
            let (mut scc, mut sc, mut sct, mut st) = (0.0, 0.0, 0.0, 0.0);
            for (&c, &t) in cs.iter().zip(&ts) {
                scc += c * c;
                sc += c;
                sct += c * t;
                st += t;
            }
            if let Some((c, t)) = extra {
                scc += c * c;
                sct += c * t;
            }
            (scc, sc, sct, st)
        };
        let (p, g) = (0.7, 0.25);
        let (scc, sc, sct, st) = sums(None);
        let with_prior = solve_albedo_ambient(scc, sc, 3.0, sct, st, 0.3, p, p * g);
        let (scc2, sc2, sct2, st2) = sums(Some((p.sqrt(), p.sqrt() * g)));
        // The ambient ridge is relative to the data's Σ cos², not the prior's.
        let as_sample = solve_albedo_ambient(scc2, sc2, 3.0, sct2, st2, 0.3 * scc / scc2, 0.0, 0.0);
        assert!((with_prior.0 - as_sample.0).abs() < 1e-12 && (with_prior.1 - as_sample.1).abs() < 1e-12);
        // A strong prior holds the albedo at g; none leaves the plain solve.
        let (a, _) = solve_albedo_ambient(scc, sc, 3.0, sct, st, 0.3, 1e9, 1e9 * g);
        assert!((a - g).abs() < 1e-6, "{a}");
    }

    #[test]
    fn the_window_albedo_is_the_plain_sum_over_each_window() {
        let grid = Grid::new(5, 4, "test").unwrap();
        // Texel 7 has no samples; the others a made-up S_cc and S_ct per channel.
        let sums: Vec<[[f64; 5]; 3]> = (0..grid.len())
            .map(|t| {
                let scc = if t == 7 { 0.0 } else { 0.5 + (t % 3) as f64 };
                std::array::from_fn(|k| [scc, 0.0, 0.0, scc * (0.1 + 0.05 * k as f64 + 0.01 * t as f64), 0.0])
            })
            .collect();
        for half in [1, 2] {
            let fast = window_albedo(&sums, grid, half);
            for (t, got) in fast.iter().enumerate() {
                let (r, c) = grid.row_col(t);
                let near = |u: usize| {
                    let (ru, cu) = grid.row_col(u);
                    ru.abs_diff(r) <= half && cu.abs_diff(c) <= half
                };
                for k in 0..3 {
                    let (scc, sct) = (0..grid.len())
                        .filter(|&u| near(u))
                        .fold((0.0, 0.0), |acc, u| (acc.0 + sums[u][k][0], acc.1 + sums[u][k][3]));
                    assert!((got[k] - sct / scc).abs() < 1e-12, "texel {t}, half {half}: {got:?}");
                }
            }
        }
    }

    #[test]
    fn bad_albedo_priors_are_errors_naming_the_setting() {
        for (recipe, name) in [
            (Recipe { albedo_prior: -1.0, ..Recipe::per_pixel() }, "albedo_prior"),
            (Recipe { albedo_prior: f64::NAN, ..Recipe::per_pixel() }, "albedo_prior"),
            (Recipe { albedo_prior_radius: 0.0, ..Recipe::per_pixel() }, "albedo_prior_radius"),
            (Recipe { albedo_prior_radius: 1.5, ..Recipe::per_pixel() }, "albedo_prior_radius"),
        ] {
            let err = recipe.validate().unwrap_err().to_string();
            assert!(err.contains(name), "{err}");
        }
    }

    #[test]
    fn random_subsets_are_sorted_distinct_and_seeded() {
        let a = random_subset(1000, 100, 3);
        assert_eq!(a.len(), 100);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(a, random_subset(1000, 100, 3));
        assert_ne!(a, random_subset(1000, 100, 4));
        assert_eq!(random_subset(5, 10, 0), vec![0, 1, 2, 3, 4]);
    }
}
