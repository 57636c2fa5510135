//! The "no sharing" baseline: at each surface point, interpolation in the angular dimensions only,
//! from that point's own samples (one per input image).
//!
//! Each point gets its own 3-D RBF over `(u, v, w)` — linear kernel, degree-1 polynomial, metric
//! `diag(1, 1, m_w)` as the homogeneous sharing model — through its samples, when it has at least
//! `min_rbf_samples` (default 5) distinct, non-degenerate ones. Otherwise (fewer samples, exact
//! duplicates only, or all in a plane of the angular domain) the point falls back to its
//! Lambertian fit: a constant BRDF, the weighted least-squares `Σ f w² / Σ w²` (the same as the
//! Lambertian baseline), stored as an interpolant with no centres and a constant polynomial, so
//! one representation covers both. Predictions are clamped at 0 (the affine part extrapolates).
//! A query is answered by the nearest fitted point in `(x, y)`.
//!
//! It is the paper's foil: without sharing across the surface, each point's BRDF is known only
//! at as many directions as there are images.

use super::data::group_by_pixel;
use super::files::{get_flags, get_points, in_file, put_points};
use super::parametric::CostReport;
use super::point_map::PointMap;
use super::{check_samples, model_cost, record_cost};
use crate::fitting::{FitContext, FitProgress, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::GpuRecipeFn;
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use crate::sharing::DEFAULT_M_W;
use refshare_core::angles::uvw_from_directions;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};
use refshare_rbf::Interpolant;
use serde::{Deserialize, Serialize};

/// Settings of the no-sharing fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoSharingOptions {
    /// Metric weight of `w` (as the homogeneous sharing model's `m_w`).
    pub m_w: f64,
    /// Fewest distinct samples at a point for its own RBF (≥ 5: `dim + 1 = 4` only fits a plane).
    pub min_rbf_samples: usize,
}

impl Default for NoSharingOptions {
    fn default() -> Self {
        NoSharingOptions { m_w: DEFAULT_M_W, min_rbf_samples: 5 }
    }
}

/// Per-point angular interpolants.
#[derive(Clone, Debug)]
pub struct NoSharing {
    points: PointMap,
    interpolants: Vec<Interpolant>,
    fallback: Vec<bool>,
    m_w: f64,
}

impl NoSharing {
    /// Fits every surface point (source pixel) of `samples` from its own samples, in parallel.
    pub fn fit(samples: &SampleSet, opts: &NoSharingOptions) -> Result<NoSharing> {
        use rayon::prelude::*;
        if !(opts.m_w > 0.0 && opts.m_w.is_finite()) {
            return Err(Error::invalid("m_w", format!("must be a positive number, got {}", opts.m_w)));
        }
        if opts.min_rbf_samples < 5 {
            return Err(Error::invalid("no-sharing min_rbf_samples", "must be at least 5"));
        }
        let metric = [1.0, 1.0, opts.m_w];
        let groups = group_by_pixel(samples);
        let fitted: Vec<Option<(Interpolant, bool)>> = groups
            .par_iter()
            .map(|(_, members)| fit_point(samples, members, &metric, opts.min_rbf_samples))
            .collect();
        let mut xy = Vec::new();
        let mut interpolants = Vec::new();
        let mut fallback = Vec::new();
        for ((_, members), f) in groups.iter().zip(fitted) {
            if let Some((interp, fell_back)) = f {
                xy.push(samples.xy[members[0]]);
                interpolants.push(interp);
                fallback.push(fell_back);
            }
        }
        if xy.is_empty() {
            return Err(Error::numerical("no-sharing fit", "no surface point has a usable sample"));
        }
        Ok(NoSharing { points: PointMap::new(xy), interpolants, fallback, m_w: opts.m_w })
    }

    /// From stored parts; every interpolant must be 3-D with 3 channels.
    pub fn from_parts(
        xy: Vec<[f32; 2]>,
        interpolants: Vec<Interpolant>,
        fallback: Vec<bool>,
        m_w: f64,
    ) -> Result<Self> {
        if xy.len() != interpolants.len() || xy.len() != fallback.len() {
            return Err(Error::invalid(
                "no-sharing model",
                format!(
                    "{} points, {} interpolants, {} fallback flags",
                    xy.len(),
                    interpolants.len(),
                    fallback.len()
                ),
            ));
        }
        if let Some(i) = interpolants.iter().position(|r| r.dim() != 3 || r.channels() != 3) {
            return Err(Error::invalid("no-sharing model", format!("interpolant {i} is not 3-D RGB")));
        }
        Ok(NoSharing { points: PointMap::new(xy), interpolants, fallback, m_w })
    }

    /// The fitted points' surface coordinates.
    pub fn points(&self) -> &[[f32; 2]] {
        self.points.points()
    }
    /// The interpolant of each point (no centres where the point fell back to a constant).
    pub fn interpolants(&self) -> &[Interpolant] {
        &self.interpolants
    }
    /// Which points fell back to the constant (Lambertian) fit.
    pub fn fallback(&self) -> &[bool] {
        &self.fallback
    }
    /// The metric weight of `w`.
    pub fn m_w(&self) -> f64 {
        self.m_w
    }
}

/// One point: its own RBF, or the constant fallback (`true`); `None` without a usable sample.
fn fit_point(
    samples: &SampleSet,
    members: &[usize],
    metric: &[f64; 3],
    min: usize,
) -> Option<(Interpolant, bool)> {
    let usable: Vec<usize> = members
        .iter()
        .copied()
        .filter(|&i| {
            let w = samples.weight[i];
            w > 0.0
                && w.is_finite()
                && samples.value[i].iter().all(|c| c.is_finite())
                && samples.uvw[i].iter().all(|c| c.is_finite())
        })
        .collect();
    if usable.is_empty() {
        return None;
    }
    // Distinct directions only (two images with the same light and view are one direction).
    let mut points: Vec<f64> = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    for &i in &usable {
        let q = samples.uvw[i].map(|c| c as f64);
        let duplicate = points.chunks_exact(3).any(|p| p.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7));
        if !duplicate {
            points.extend_from_slice(&q);
            values.extend(samples.value[i].iter().map(|&c| c as f64));
        }
    }
    if points.len() / 3 >= min {
        if let Ok(interp) = Interpolant::fit(&points, 3, &values, 3, metric, 0.0) {
            return Some((interp, false));
        }
    }
    let (mut num, mut den) = ([0.0f64; 3], 0.0f64);
    for &i in &usable {
        let w2 = (samples.weight[i] as f64).powi(2);
        for (n, &f) in num.iter_mut().zip(&samples.value[i]) {
            *n += f as f64 * w2;
        }
        den += w2;
    }
    let mut poly = vec![0.0; 4 * 3];
    for (p, n) in poly.iter_mut().zip(num) {
        *p = (n / den).max(0.0);
    }
    let constant = Interpolant::from_parts(3, 3, metric.to_vec(), vec![], vec![], poly).ok()?;
    Some((constant, true))
}

impl Reflectance for NoSharing {
    fn name(&self) -> String {
        let own = self.fallback.iter().filter(|f| !**f).count();
        format!("no-sharing({} points, {} with their own RBF)", self.interpolants.len(), own)
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        let mut f = [0.0f64; 3];
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = [0.0; 3];
            let (Some(i), Ok(uvw)) = (self.points.nearest(q.xy), uvw_from_directions(q.n, q.l, q.v)) else {
                continue;
            };
            self.interpolants[i].eval_f64(&uvw, &mut f);
            *o = f.map(|c| if c.is_finite() { c.max(0.0) as f32 } else { 0.0 });
        }
    }
}

impl SavedModel for NoSharing {
    fn kind(&self) -> ModelKind {
        ModelKind::NoSharing
    }
    fn to_file(&self) -> ModelFile {
        let meta = NoSharingMeta {
            m_w: self.m_w(),
            metric: vec![1.0, 1.0, self.m_w()],
            value: "RGB BRDF (1/sr), clamped at 0".into(),
        };
        let mut f = ModelFile::with_meta(ModelKind::NoSharing.name(), &meta);
        put_points(&mut f, self.points());
        let n = self.interpolants().len();
        let mut offsets = vec![0u32];
        let (mut centres, mut lambda, mut poly) = (Vec::new(), Vec::new(), Vec::new());
        for r in self.interpolants() {
            centres.extend_from_slice(r.centres());
            lambda.extend_from_slice(r.lambda());
            poly.extend_from_slice(r.poly());
            offsets.push((centres.len() / 3) as u32);
        }
        let m = centres.len() / 3;
        f.put_u32("offsets", &[n + 1], offsets, "point i's centres are rows offsets[i]..offsets[i+1]");
        f.put_f64("centres", &[m, 3], centres, "RBF centres (u, v, w), all points concatenated");
        f.put_f64("lambda", &[m, 3], lambda, "RBF weights per centre, RGB");
        f.put_f64("poly", &[n, 4, 3], poly, "per point: constant row, then one row per u, v, w; RGB");
        let flags = self.fallback().iter().map(|&b| b as u8).collect();
        f.put_u8("fallback", &[n], flags, "1 where the point had too few samples: constant (Lambertian) fit");
        f
    }
}

fn no_sharing_from_file(file: &ModelFile) -> Result<NoSharing> {
    let NoSharingMeta { m_w, .. } = file.meta_as()?;
    let points = get_points(file)?;
    let n = points.len();
    let (_, offsets) = file.get_u32("offsets", &[Some(n + 1)])?;
    let (_, centres) = file.get_f64("centres", &[None, Some(3)])?;
    let (_, lambda) = file.get_f64("lambda", &[Some(centres.len() / 3), Some(3)])?;
    let (_, poly) = file.get_f64("poly", &[Some(n), Some(4), Some(3)])?;
    let m = centres.len() / 3;
    let ok = offsets[0] == 0 && offsets.windows(2).all(|w| w[0] <= w[1]) && offsets[n] as usize == m;
    if !ok {
        return Err(Error::format(
            &file.path,
            format!("tensor `offsets` is not a non-decreasing 0..{m} partition"),
        ));
    }
    let metric = vec![1.0, 1.0, m_w];
    let mut interpolants = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
        let r = Interpolant::from_parts(
            3,
            3,
            metric.clone(),
            centres[3 * a..3 * b].to_vec(),
            lambda[3 * a..3 * b].to_vec(),
            poly[12 * i..12 * (i + 1)].to_vec(),
        )
        .map_err(|e| Error::format(&file.path, format!("no-sharing point {i}: {e}")))?;
        interpolants.push(r);
    }
    let fallback = get_flags(file, n)?;
    NoSharing::from_parts(points, interpolants, fallback, m_w).map_err(|e| in_file(file, e))
}

/// The `meta` of a no-sharing model file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
struct NoSharingMeta {
    m_w: f64,
    metric: Vec<f64>,
    value: String,
}

/// The settings of the kind `no-sharing`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoSharingParams {
    /// Metric weight of `w` (as the homogeneous sharing model's `m_w`).
    pub m_w: f64,
}

impl Default for NoSharingParams {
    fn default() -> Self {
        NoSharingParams { m_w: DEFAULT_M_W }
    }
}

/// The kind `no-sharing`.
pub struct NoSharingKind;

crate::fitting::register_kind! {
    /// Baseline: per-point angular interpolation of the point's own samples.
    NoSharing "no-sharing" Baseline NoSharingKind
}

impl Kind for NoSharingKind {
    const KIND: ModelKind = ModelKind::NoSharing;
    type Settings = NoSharingParams;
    const GPU_FORM: Option<GpuRecipeFn> = None;

    fn fit(
        samples: &SampleSet,
        settings: &NoSharingParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        check_samples(samples, "no-sharing")?;
        (ctx.progress)(&FitProgress::Stage("fitting no-sharing".into()));
        let m =
            NoSharing::fit(samples, &NoSharingOptions { m_w: settings.m_w, ..NoSharingOptions::default() })?;
        let own = m.fallback().iter().filter(|f| !**f).count();
        let notes = vec![format!(
            "{} points: {own} with their own RBF, {} with too few samples use a constant (Lambertian) fit",
            m.fallback().len(),
            m.fallback().len() - own
        )];
        record_cost(ctx, CostReport::from_cost(model_cost(&m, samples), samples.len(), notes));
        Ok(Box::new(m))
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(no_sharing_from_file(file)?))
    }
}
