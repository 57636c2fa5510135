//! The reflectance-sharing estimators (docs/method.md §1): RBF interpolants over a joint spatial and
//! angular domain, each one a [`Reflectance`](refshare_core::Reflectance) model.
//!
//! | model | domain `q` | metric `M` | file |
//! |---|---|---|---|
//! | homogeneous | `(u, v, w)` | `diag(1, 1, m_w)` | [`plain`](super::plain) |
//! | spatial | `(x, y, u, v, w)` | `diag(m_xy, m_xy, 1, 1, m_w)` | [`plain`](super::plain) |
//! | albedo-modulated | `a(x) · d(x, y, u, v, w)` | spatial | [`albedo`](super::albedo) |
//! | dichromatic | `a_k(x) d_k(x, y, u, v, w) + g(x, y, u, v, w)` | spatial | [`dichromatic`](super::dichromatic) |
//! | single image | `a_k(x)/π + g(x, y, u, v)` | `diag(m_xy, m_xy, 1, 1)` | [`single_image`](super::single_image) |
//! | regions | one model per label | — | [`regions`](super::regions) |
//!
//! This module holds what they share: the [`Domain`] (sample and query coordinates), the fit
//! settings [`RbfSettings`], and [`RbfPart`], one fitted interpolant with its fast evaluator and
//! its model-file tensors.

use super::{fit_greedy, GreedyOptions, GreedyRound};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::{angles, Error, Result, ShadingPoint};
use refshare_rbf::{Evaluator, Interpolant};
use serde::{Deserialize, Serialize};

/// Default `m_w` (weight of `w = 2θd/π` in the metric); the paper's range is `[0.1, 0.5]`.
///
/// Measured (test error, relative RMS; 1000 centres, seed 0; `cargo run --release -p refshare-lab --example sharing_measure`):
///
/// | scene | m_w = 0.1 | 0.25 | **0.5** | 1.0 | 2.0 |
/// |---|---|---|---|---|---|
/// | S1 Oren–Nayar, 100², 10 in / 21 test | 0.0246 | 0.0209 | 0.0260 | 0.0485 | 0.1079 |
/// | S1 blue-metallic-paint, same | 0.1960 | 0.0753 | 0.0461 | 0.0420 | 0.0966 |
/// | S2 spatial (m_xy 0.3), 128², 10 in / 40 test | — | 0.0037 | 0.0033 | 0.0040 | — |
///
/// Small `m_w` squeezes the per-image sheets of samples together and hurts the metal (docs/protocol.md
/// pitfalls); large `m_w` hurts everything. 0.5 is within 25 % of the best on each scene.
pub const DEFAULT_M_W: f64 = 0.5;
/// Default `m_xy` (weight of the surface coordinates in the spatial metric); paper `[0.2, 0.4]`.
///
/// Measured on S2, 128², 10 inputs / 40 test lights, 1000 centres, m_w 0.5: test error
/// 0.0037 (m_xy 0.2), **0.0033 (0.3)**, 0.0035 (0.4), 0.0073 (1.0); homogeneous: 0.0248.
pub const DEFAULT_M_XY: f64 = 0.3;
/// Default centre budget of a greedy fit.
pub const DEFAULT_CENTRES: usize = 1000;

/// The coordinates an RBF model interpolates over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Domain {
    /// `(u, v, w)`: one BRDF shared by the whole surface.
    Homogeneous,
    /// `(x, y, u, v, w)`: a spatially varying BRDF.
    Spatial,
    /// `(x, y, u, v)`: one orthographic directional image, where every sample has the same `θd`.
    SingleImage,
}

impl Domain {
    /// Number of coordinates.
    pub fn dim(self) -> usize {
        match self {
            Domain::Homogeneous => 3,
            Domain::Spatial => 5,
            Domain::SingleImage => 4,
        }
    }

    /// How many leading coordinates are the surface point `(x, y)`: what all the queries of one
    /// pixel share (its many lights or sampled directions).
    pub fn surface_dims(self) -> usize {
        match self {
            Domain::Homogeneous => 0,
            Domain::Spatial | Domain::SingleImage => 2,
        }
    }

    /// The name used in model files (`"homogeneous"`, `"spatial"`, `"single-image"`).
    pub fn name(self) -> &'static str {
        match self {
            Domain::Homogeneous => "homogeneous",
            Domain::Spatial => "spatial",
            Domain::SingleImage => "single-image",
        }
    }

    /// Parse [`Domain::name`].
    pub fn from_name(name: &str) -> Option<Domain> {
        [Domain::Homogeneous, Domain::Spatial, Domain::SingleImage].into_iter().find(|d| d.name() == name)
    }

    /// The diagonal metric `M` of this domain.
    pub fn metric(self, m_xy: f64, m_w: f64) -> Vec<f64> {
        match self {
            Domain::Homogeneous => vec![1.0, 1.0, m_w],
            Domain::Spatial => vec![m_xy, m_xy, 1.0, 1.0, m_w],
            Domain::SingleImage => vec![m_xy, m_xy, 1.0, 1.0],
        }
    }

    /// Write the coordinates of `(xy, uvw)` into `out[..dim]`.
    #[inline]
    fn write<T: From<f32> + Copy>(self, xy: [f32; 2], uvw: [f32; 3], out: &mut [T]) {
        match self {
            Domain::Homogeneous => {
                out[0] = uvw[0].into();
                out[1] = uvw[1].into();
                out[2] = uvw[2].into();
            }
            Domain::Spatial => {
                out[0] = xy[0].into();
                out[1] = xy[1].into();
                out[2] = uvw[0].into();
                out[3] = uvw[1].into();
                out[4] = uvw[2].into();
            }
            Domain::SingleImage => {
                out[0] = xy[0].into();
                out[1] = xy[1].into();
                out[2] = uvw[0].into();
                out[3] = uvw[1].into();
            }
        }
    }

    /// The samples' coordinates, `n × dim` row-major in f64 (what the fit wants).
    pub fn sample_points(self, samples: &SampleSet) -> Vec<f64> {
        let d = self.dim();
        let mut pts = vec![0.0f64; samples.len() * d];
        for (i, row) in pts.chunks_exact_mut(d).enumerate() {
            self.write(samples.xy[i], samples.uvw[i], row);
        }
        pts
    }

    /// The query coordinates of the shading points that are above both horizons, `m × dim`
    /// row-major f32 (what the evaluator wants), and for each shading point the row it got
    /// (`None` below the horizon, where every model returns 0).
    pub fn query_points(self, queries: &[ShadingPoint]) -> (Vec<f32>, Vec<Option<u32>>) {
        let d = self.dim();
        let mut pts = Vec::with_capacity(queries.len() * d);
        let mut rows = Vec::with_capacity(queries.len());
        let mut buf = [0.0f32; 5];
        for sp in queries {
            match angles::uvw_from_directions(sp.n, sp.l, sp.v) {
                Ok(uvw) => {
                    let xy = [sp.xy[0] as f32, sp.xy[1] as f32];
                    self.write(xy, [uvw[0] as f32, uvw[1] as f32, uvw[2] as f32], &mut buf);
                    rows.push(Some((pts.len() / d) as u32));
                    pts.extend_from_slice(&buf[..d]);
                }
                Err(_) => rows.push(None),
            }
        }
        (pts, rows)
    }
}

/// Settings of one greedy RBF fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfSettings {
    /// Centre budget.
    pub centres: usize,
    /// Metric weight of the surface coordinates (spatial domains).
    pub m_xy: f64,
    /// Metric weight of `w` (domains with `w`).
    pub m_w: f64,
    /// Spline smoothing `ρ ≥ 0` (`Ψ − ρI`); 0 interpolates the centres exactly.
    pub smoothing: f64,
    /// Seed of the initial random centres.
    pub seed: u64,
    /// Stop early when the weighted RMS residual reaches this value.
    pub target_rms: Option<f64>,
}

impl Default for RbfSettings {
    fn default() -> Self {
        RbfSettings {
            centres: DEFAULT_CENTRES,
            m_xy: DEFAULT_M_XY,
            m_w: DEFAULT_M_W,
            smoothing: 0.0,
            seed: 0,
            target_rms: None,
        }
    }
}

/// The settings of the spatial RBF kinds (`spatial`, `albedo`, `dichromatic`), as flags give them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpatialParams {
    /// Greedy centre budget.
    pub centres: usize,
    /// Metric weight of the surface coordinates `(x, y)`.
    pub m_xy: f64,
    /// Metric weight of `w = 2θd/π`.
    pub m_w: f64,
    /// Spline smoothing `ρ ≥ 0`.
    pub smoothing: f64,
    /// Stop adding centres once the weighted RMS radiance residual is below this.
    pub target_rms: Option<f64>,
}

impl Default for SpatialParams {
    fn default() -> Self {
        SpatialParams {
            centres: DEFAULT_CENTRES,
            m_xy: DEFAULT_M_XY,
            m_w: DEFAULT_M_W,
            smoothing: 0.0,
            target_rms: None,
        }
    }
}

impl SpatialParams {
    /// The RBF settings with `seed`.
    pub fn rbf(&self, seed: u64) -> RbfSettings {
        RbfSettings {
            centres: self.centres,
            m_xy: self.m_xy,
            m_w: self.m_w,
            smoothing: self.smoothing,
            seed,
            target_rms: self.target_rms,
        }
    }
}

/// The settings of the homogeneous RBF kind (no surface coordinates, so no `m_xy`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HomogeneousParams {
    /// Greedy centre budget.
    pub centres: usize,
    /// Metric weight of `w = 2θd/π`.
    pub m_w: f64,
    /// Spline smoothing `ρ ≥ 0`.
    pub smoothing: f64,
    /// Stop adding centres once the weighted RMS radiance residual is below this.
    pub target_rms: Option<f64>,
}

impl Default for HomogeneousParams {
    fn default() -> Self {
        HomogeneousParams { centres: DEFAULT_CENTRES, m_w: DEFAULT_M_W, smoothing: 0.0, target_rms: None }
    }
}

impl HomogeneousParams {
    /// The RBF settings with `seed`.
    pub fn rbf(&self, seed: u64) -> RbfSettings {
        let SpatialParams { m_xy, .. } = SpatialParams::default();
        RbfSettings {
            centres: self.centres,
            m_xy,
            m_w: self.m_w,
            smoothing: self.smoothing,
            seed,
            target_rms: self.target_rms,
        }
    }
}

/// The settings of the single-image kind (every sample has the same `θd`, so no `m_w`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SingleImageParams {
    /// Greedy centre budget.
    pub centres: usize,
    /// Metric weight of the surface coordinates `(x, y)`.
    pub m_xy: f64,
    /// Spline smoothing `ρ ≥ 0`.
    pub smoothing: f64,
    /// Stop adding centres once the weighted RMS radiance residual is below this.
    pub target_rms: Option<f64>,
}

impl Default for SingleImageParams {
    fn default() -> Self {
        SingleImageParams { centres: DEFAULT_CENTRES, m_xy: DEFAULT_M_XY, smoothing: 0.0, target_rms: None }
    }
}

impl SingleImageParams {
    /// The RBF settings with `seed`.
    pub fn rbf(&self, seed: u64) -> RbfSettings {
        RbfSettings {
            centres: self.centres,
            m_xy: self.m_xy,
            m_w: DEFAULT_M_W,
            smoothing: self.smoothing,
            seed,
            target_rms: self.target_rms,
        }
    }
}

/// What every RBF kind records in its model file's `meta` (fields a kind does not have are
/// absent; files from before a field existed read with its default).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RbfMeta {
    /// The domain of the (first) RBF: `homogeneous`, `spatial` or `single-image`.
    pub domain: String,
    /// Channels of the (first) RBF, where it is not implied.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channels: Option<usize>,
    /// The diagonal of the metric `M`.
    pub metric: Vec<f64>,
    /// Metric weight of `(x, y)` (spatial domains).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m_xy: Option<f64>,
    /// Metric weight of `w` (domains with `w`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m_w: Option<f64>,
    /// Spline smoothing `ρ`.
    pub smoothing: f64,
    /// Total centres.
    pub centres: usize,
    /// Seed of the fit.
    pub seed: u64,
    /// How the model's value is formed from its tensors.
    pub value: String,
}

impl RbfMeta {
    /// The meta of a model in `domain` fitted with `settings`, `centres` centres in all.
    pub fn new(
        domain: Domain,
        metric: &[f64],
        settings: &RbfSettings,
        centres: usize,
        value: &str,
    ) -> RbfMeta {
        RbfMeta {
            domain: domain.name().to_string(),
            channels: None,
            metric: metric.to_vec(),
            m_xy: (domain != Domain::Homogeneous).then_some(settings.m_xy),
            m_w: (domain != Domain::SingleImage).then_some(settings.m_w),
            smoothing: settings.smoothing,
            centres,
            seed: settings.seed,
            value: value.to_string(),
        }
    }
}

impl RbfSettings {
    /// The settings recorded in a model file's metadata, for a model with `centres` centres.
    pub fn from_meta(meta: &RbfMeta, centres: usize) -> RbfSettings {
        RbfSettings {
            centres,
            m_xy: meta.m_xy.unwrap_or(DEFAULT_M_XY),
            m_w: meta.m_w.unwrap_or(DEFAULT_M_W),
            smoothing: meta.smoothing,
            seed: meta.seed,
            target_rms: None,
        }
    }

    /// Reject settings that cannot give a model (errors name the command-line flag).
    pub fn validate(&self) -> Result<()> {
        if self.centres < 8 {
            return Err(Error::invalid("centres", format!("{} is too few: use at least 8", self.centres)));
        }
        for (flag, v) in [("m_xy", self.m_xy), ("m_w", self.m_w)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(flag, format!("{v} must be finite and > 0")));
            }
        }
        if !(self.smoothing.is_finite() && self.smoothing >= 0.0) {
            return Err(Error::invalid("smoothing", format!("{} must be finite and ≥ 0", self.smoothing)));
        }
        if let Some(t) = self.target_rms {
            if !(t.is_finite() && t >= 0.0) {
                return Err(Error::invalid("target_rms", format!("{t} must be finite and ≥ 0")));
            }
        }
        Ok(())
    }
}

/// One fitted interpolant, its fast evaluator, and the domain it lives in.
pub struct RbfPart {
    /// The coordinates it interpolates over.
    pub domain: Domain,
    /// The fitted interpolant (f64 parts, for files and reference evaluation).
    pub interpolant: Interpolant,
    /// The f32 SIMD evaluator built from it.
    pub evaluator: Evaluator,
}

impl RbfPart {
    /// Wrap an interpolant (builds the evaluator once).
    pub fn new(domain: Domain, interpolant: Interpolant) -> RbfPart {
        let evaluator = interpolant.evaluator();
        RbfPart { domain, interpolant, evaluator }
    }

    /// Greedy fit of `values` (`n × channels`, row-major) at the samples' coordinates in `domain`,
    /// with per-sample radiance weights `weights` (`n`). `what` names the fit in errors.
    #[allow(clippy::too_many_arguments)]
    pub fn fit(
        what: &str,
        domain: Domain,
        samples: &SampleSet,
        values: &[f64],
        channels: usize,
        weights: &[f64],
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&GreedyRound),
    ) -> Result<(RbfPart, Vec<GreedyRound>)> {
        settings.validate()?;
        let dim = domain.dim();
        if samples.len() < dim + 2 {
            return Err(Error::numerical(
                what,
                format!(
                    "{} samples are too few for a {dim}-D interpolant (need at least {})",
                    samples.len(),
                    dim + 2
                ),
            ));
        }
        let points = domain.sample_points(samples);
        let metric = domain.metric(settings.m_xy, settings.m_w);
        let options = GreedyOptions {
            max_centres: settings.centres.min(samples.len()),
            target_rms: settings.target_rms,
            seed: settings.seed,
            smoothing: settings.smoothing,
            ..GreedyOptions::default()
        };
        let fit = fit_greedy(&points, dim, values, channels, weights, &metric, &options, on_round).map_err(
            |e| match e {
                // Say what a user can change: under one directional light and a fixed camera every
                // sample has the same θd, so the samples span one dimension less than the domain.
                refshare_rbf::RbfError::Hyperplane { .. } => Error::numerical(
                    what,
                    format!(
                        "{e}: the samples do not vary in every coordinate (one light direction gives \
                         every sample the same θd); use more input images, or the single-image model"
                    ),
                ),
                other => Error::numerical(what, other.to_string()),
            },
        )?;
        Ok((RbfPart::new(domain, fit.interpolant), fit.rounds))
    }

    /// Evaluate at the shading points: `out[i]` gets the `channels` values at query `i`, or zeros
    /// below the horizon. `out` is `queries.len() × channels`, row-major.
    pub fn eval_points(&self, queries: &[ShadingPoint], out: &mut [f32]) {
        let ch = self.interpolant.channels();
        let (pts, rows) = self.domain.query_points(queries);
        let mut vals = vec![0.0f32; pts.len() / self.domain.dim() * ch];
        if !vals.is_empty() {
            // Runs of queries at one surface point (a pixel's lights or sampled directions) share
            // the spatial part of every distance; the grouped evaluation gives the same bits.
            match self.domain.surface_dims() {
                0 => self.evaluator.eval(&pts, &mut vals),
                k => self.evaluator.eval_grouped(k, &pts, &mut vals),
            }
        }
        for (i, row) in rows.iter().enumerate() {
            let dst = &mut out[i * ch..(i + 1) * ch];
            match row {
                Some(r) => dst.copy_from_slice(&vals[*r as usize * ch..(*r as usize + 1) * ch]),
                None => dst.fill(0.0),
            }
        }
    }

    /// Store as tensors `{prefix}centres [n, dim]`, `{prefix}lambda [n, channels]`,
    /// `{prefix}poly [dim + 1, channels]`, `{prefix}metric [dim]` (all f64).
    pub fn to_file(&self, file: &mut ModelFile, prefix: &str) {
        let ip = &self.interpolant;
        let (n, d, c) = (ip.len(), ip.dim(), ip.channels());
        let coords = "coordinates ".to_string() + self.domain.name();
        file.put_f64(
            &format!("{prefix}centres"),
            &[n, d],
            ip.centres().to_vec(),
            &format!("RBF centres q_i, raw {coords} coordinates (one row per centre)"),
        );
        file.put_f64(
            &format!("{prefix}lambda"),
            &[n, c],
            ip.lambda().to_vec(),
            "RBF weights lambda_i per channel: f(q) = p(q) + sum_i lambda_i * |M (q - q_i)|",
        );
        file.put_f64(
            &format!("{prefix}poly"),
            &[d + 1, c],
            ip.poly().to_vec(),
            "degree-1 polynomial per channel: row 0 constant, row 1+j coefficient of raw coordinate j",
        );
        file.put_f64(&format!("{prefix}metric"), &[d], ip.metric().to_vec(), "diagonal of the metric M");
    }

    /// Read what [`RbfPart::to_file`] wrote; shapes are checked and errors name the file and tensor.
    pub fn from_file(file: &ModelFile, prefix: &str, domain: Domain, channels: usize) -> Result<RbfPart> {
        let d = domain.dim();
        let (_, metric) = file.get_f64(&format!("{prefix}metric"), &[Some(d)])?;
        let (shape, centres) = file.get_f64(&format!("{prefix}centres"), &[None, Some(d)])?;
        let n = shape[0];
        let (_, lambda) = file.get_f64(&format!("{prefix}lambda"), &[Some(n), Some(channels)])?;
        let (_, poly) = file.get_f64(&format!("{prefix}poly"), &[Some(d + 1), Some(channels)])?;
        let ip = Interpolant::from_parts(d, channels, metric, centres, lambda, poly).map_err(|e| {
            let part = prefix.trim_end_matches(['.', '/']);
            Error::format(&file.path, format!("the RBF `{part}` (tensors {prefix}centres, {prefix}lambda, {prefix}poly, {prefix}metric) is invalid: {e}"))
        })?;
        Ok(RbfPart::new(domain, ip))
    }
}

/// Clamp a predicted BRDF value: negative values are unphysical (docs/protocol.md pitfalls), NaN
/// never leaves a model.
#[inline]
pub(crate) fn clamp_brdf(x: f32) -> f32 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}
