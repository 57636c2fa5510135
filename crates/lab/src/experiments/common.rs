//! What every experiment does: synthesize a scene, fit a model from the inputs, score it on the
//! held-out images, and draw the plot and the image strip.

use super::table::Table;
use crate::figures::{colormap, GridRow, LinePlot, PictureGrid};
use refshare::eval::{self, EvalReport};
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::samples::{self, SampleOptions, SampleSet};
use refshare::sharing::plain::RbfModel;
use refshare::sharing::{Domain, RbfPart, RbfSettings};
use refshare::synth::{self, SynthSpec};
use refshare_capture::{Capture, ImageRole};
use refshare_core::{Error, Reflectance, Result};
use refshare_rbf::{fit_greedy, GreedyOptions, Interpolant};
use std::path::Path;
use std::time::Instant;

/// A synthetic capture split into its input and test images.
pub struct Scene {
    /// The capture (inputs first, then tests).
    pub capture: Capture,
    /// Indices of the input images.
    pub inputs: Vec<usize>,
    /// Indices of the test images.
    pub tests: Vec<usize>,
}

impl Scene {
    /// Synthesize `spec`.
    pub fn synthesize(spec: &SynthSpec) -> Result<Scene> {
        let (capture, _truth) = synth::synthesize(spec)?;
        let inputs = capture.with_role(ImageRole::Input);
        let tests = capture.with_role(ImageRole::Test);
        Ok(Scene { capture, inputs, tests })
    }

    /// The samples of the input images (default options: noise-free synthetic data).
    pub fn samples(&self) -> Result<SampleSet> {
        samples::extract(&self.capture, &self.inputs, &SampleOptions::default())
    }
}

/// A model scored on a scene's test images.
pub struct Scored {
    /// The test-set evaluation.
    pub report: EvalReport,
    /// The predicted test images, in the order of [`Scene::tests`].
    pub predicted: Vec<Vec<[f32; 3]>>,
    /// Seconds spent fitting.
    pub fit_seconds: f64,
}

/// Score a fitted model on the scene's test images.
pub fn score(model: &dyn Reflectance, scene: &Scene, fit_seconds: f64) -> Result<Scored> {
    let (report, predicted) = eval::evaluate_keeping(model, &scene.capture, &scene.tests)?;
    Ok(Scored { report, predicted, fit_seconds })
}

/// Samples a homogeneous Lafortune fit uses (a seeded subset; its cost is still reported on all),
/// full and `--quick`. The baselines' default (50 000) makes one 6-lobe fit at S1's 12 inputs
/// take minutes on this 2-core machine, and the experiments need 22 of them; a 6-lobe model has
/// 27 parameters, well determined by a few thousand samples spread over the sphere.
pub const LAFORTUNE_FIT_SAMPLES: [usize; 2] = [5_000, 2_000];

/// Fit `settings` to already extracted samples of `scene` and score the model on its tests.
pub fn fit_and_score(
    scene: &Scene,
    samples: &SampleSet,
    settings: &FitSettings,
    quick: bool,
) -> Result<Scored> {
    let start = Instant::now();
    let settings = if settings.kind == ModelKind::Lafortune {
        settings.clone().with("fit_samples", LAFORTUNE_FIT_SAMPLES[quick as usize])
    } else {
        settings.clone()
    };
    let mut report = FitReport::default();
    let model = registry::fit_samples(samples, &settings, &mut report, &mut |_| {})?;
    score(model.as_ref(), scene, start.elapsed().as_secs_f64())
}

/// Settings of a baseline or sharing fit with the experiment's seed.
pub fn settings(kind: ModelKind, seed: u64) -> FitSettings {
    FitSettings::new(kind).seeded(seed)
}

/// `settings` with `key` set to `value` if its kind has that setting (a sweep sets, say, the
/// centre budget of every RBF method and leaves the baselines alone).
pub fn where_accepted(settings: FitSettings, key: &str, value: impl serde::Serialize) -> FitSettings {
    if registry::accepts(settings.kind, key) {
        settings.with(key, value)
    } else {
        settings
    }
}

/// A greedy RBF run to the largest budget, from which the model at any smaller centre count is
/// rebuilt: the greedy adds centres in order of rank, so its first `k` centres are the centres a
/// run with budget `k` would have chosen, and the interpolant through them is unique.
pub struct GreedyPath {
    domain: Domain,
    settings: RbfSettings,
    points: Vec<f64>,
    values: Vec<f64>,
    order: Vec<usize>,
    /// Seconds of the greedy run.
    pub seconds: f64,
}

impl GreedyPath {
    /// Run the greedy fit over `domain` to `settings.centres` centres.
    pub fn fit(domain: Domain, samples: &SampleSet, settings: &RbfSettings) -> Result<GreedyPath> {
        settings.validate()?;
        let start = Instant::now();
        let dim = domain.dim();
        let points = domain.sample_points(samples);
        let values: Vec<f64> = samples.value.iter().flat_map(|v| v.map(f64::from)).collect();
        let weights: Vec<f64> = samples.weight.iter().map(|&w| w as f64).collect();
        let metric = domain.metric(settings.m_xy, settings.m_w);
        let options = GreedyOptions {
            max_centres: settings.centres.min(samples.len()),
            seed: settings.seed,
            smoothing: settings.smoothing,
            ..GreedyOptions::default()
        };
        let fit = fit_greedy(&points, dim, &values, 3, &weights, &metric, &options, &mut |_| {})
            .map_err(|e| Error::numerical(format!("{} greedy fit", domain.name()), e.to_string()))?;
        Ok(GreedyPath {
            domain,
            settings: settings.clone(),
            points,
            values,
            order: fit.centre_indices,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Centres the run reached.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True when the run has no centres (never, for a successful fit).
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The model through the first `k` centres of the greedy order (`k` clamped to the run).
    pub fn model(&self, k: usize) -> Result<RbfModel> {
        let dim = self.domain.dim();
        let k = k.min(self.order.len());
        let mut pts = Vec::with_capacity(k * dim);
        let mut vals = Vec::with_capacity(k * 3);
        for &i in &self.order[..k] {
            pts.extend_from_slice(&self.points[i * dim..(i + 1) * dim]);
            vals.extend_from_slice(&self.values[i * 3..(i + 1) * 3]);
        }
        let metric = self.domain.metric(self.settings.m_xy, self.settings.m_w);
        let interpolant = Interpolant::fit(&pts, dim, &vals, 3, &metric, self.settings.smoothing)
            .map_err(|e| Error::numerical(format!("{k}-centre refit"), e.to_string()))?;
        let settings = RbfSettings { centres: k, ..self.settings.clone() };
        Ok(RbfModel { rbf: RbfPart::new(self.domain, interpolant), settings })
    }
}

/// The line plot of a table: one series per method, except methods that `flat` maps to
/// horizontal lines across the x range (a baseline that does not depend on `x`).
pub fn plot_table(table: &Table, title: &str, x_label: &str, flat: &[&str], path: &Path) -> Result<()> {
    let xs: Vec<f64> =
        table.rows.iter().filter(|r| !flat.contains(&r.method.as_str())).map(|r| r.x).collect();
    let (x0, x1) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let mut plot = LinePlot::new(title, x_label, "relative RMS error");
    // A baseline that blows up (e.g. Lafortune extrapolating from 2 inputs) would flatten every
    // other curve on a linear axis: switch to log10 when the errors span more than 20x.
    let (lo, hi) = table
        .rows
        .iter()
        .map(|r| r.relative_rms)
        .filter(|e| e.is_finite() && *e > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), e| (a.min(e), b.max(e)));
    plot.log_y = hi > 20.0 * lo;
    plot.y_from_zero = !plot.log_y;
    for m in table.methods() {
        let pts = table.series(&m);
        let pts = if flat.contains(&m.as_str()) && x0.is_finite() {
            let e = pts.first().map_or(f64::NAN, |p| p.1);
            vec![(x0, e), (x1, e)]
        } else {
            pts
        };
        plot = plot.series(&m, pts);
    }
    plot.save_png(path)
}

/// One row of an image strip: a test condition, its true image and each method's prediction.
pub struct StripRow<'a> {
    /// Row label (the test light or view).
    pub label: String,
    /// The true radiance image.
    pub truth: &'a [[f32; 3]],
    /// One predicted image per method column.
    pub predicted: Vec<&'a [[f32; 3]]>,
}

/// An image strip: one row per test condition, the truth then one column per method, all at one
/// exposure (the brightest true pixel shown is white).
pub fn image_strip(
    width: usize,
    height: usize,
    methods: &[String],
    rows: &[StripRow<'_>],
    caption: &str,
    path: &Path,
) -> Result<()> {
    let peak = rows.iter().flat_map(|r| r.truth.iter().flatten()).copied().fold(0.0f32, f32::max);
    let exposure = if peak > 0.0 { 1.0 / peak } else { 1.0 };
    let mut column_titles = vec!["truth".to_string()];
    column_titles.extend(methods.iter().cloned());
    let grid_rows = rows
        .iter()
        .map(|r| {
            let mut cells = vec![colormap::preview(r.truth, exposure)];
            cells.extend(r.predicted.iter().map(|p| colormap::preview(p, exposure)));
            GridRow { label: r.label.clone(), cells }
        })
        .collect();
    let grid = PictureGrid {
        width,
        height,
        column_titles,
        rows: grid_rows,
        colour_bar_scale: None,
        caption: caption.to_string(),
    };
    grid.render()?.save_png(path)
}

/// `count` indices spread evenly over `0..n` (first and last included when `count ≥ 2`).
pub fn spread(n: usize, count: usize) -> Vec<usize> {
    if n == 0 || count == 0 {
        return Vec::new();
    }
    if count == 1 || n == 1 {
        return vec![n / 2];
    }
    let mut out: Vec<usize> = (0..count).map(|i| i * (n - 1) / (count - 1)).collect();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_covers_the_range_without_repeats() {
        assert_eq!(spread(21, 3), vec![0, 10, 20]);
        assert_eq!(spread(2, 4), vec![0, 1]);
        assert_eq!(spread(5, 1), vec![2]);
        assert!(spread(0, 3).is_empty());
    }
}
