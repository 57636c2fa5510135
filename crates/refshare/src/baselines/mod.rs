//! The baselines that reflectance sharing is judged against (DESIGN.md §2), fitted from the same
//! samples as the RBF models and usable by the same renderer and evaluator.
//!
//! | kind | what | fit |
//! |---|---|---|
//! | `lambertian` | albedo per surface point | closed-form weighted least squares |
//! | `ward`, `cook-torrance` | one parameter set, or one per point (`per_point`) | Levenberg–Marquardt |
//! | `lafortune` | `N` lobes + diffuse, homogeneous | Levenberg–Marquardt |
//! | `no-sharing` | per point, an RBF over `(u, v, w)` of its own samples | direct RBF solve |
//!
//! Every fit minimizes (or, for no sharing, interpolates) the radiance residual
//! `(f_model − f_sample)·cos θi` per channel, the weighting of the RBF fits, and reports the final
//! cost over *all* samples. Per-point models answer a query with the nearest fitted point in
//! `(x, y)`.
//!
//! - [`lm`]: a small Levenberg–Marquardt solver (dense normal equations, Cholesky).
//! - [`data`]: local-frame samples, seeded subsets, grouping by surface point.
//! - [`point_map`]: nearest fitted point by surface coordinates.
//! - [`lambertian`]: per-point albedo, closed form.
//! - [`parametric`]: any analytic family with linear RGB coefficients, homogeneous or per point.
//! - [`analytic`]: the Ward and Cook–Torrance families; [`lafortune`]: Lafortune with N lobes.
//! - [`no_sharing`]: per-point angular interpolation.
//! - [`files`]: their model files.

pub mod analytic;
pub mod data;
pub mod files;
pub mod lafortune;
pub mod lambertian;
pub mod lm;
pub mod no_sharing;
pub mod parametric;
pub mod point_map;

use crate::registry::{FitProgress, FitSettings, ModelKind, SavedModel};
use crate::samples::SampleSet;
use analytic::{CookTorranceFamily, WardFamily};
use lafortune::LafortuneFamily;
use lambertian::LambertianMap;
use no_sharing::{NoSharing, NoSharingOptions};
use parametric::{CostReport, Homogeneous, ParametricOptions, PerPoint};
use refshare_core::{Error, Result};

pub use files::from_file;

/// Samples the Lafortune fit uses at most (a seeded subset; the cost is still reported on all):
/// with `N` lobes each LM iteration costs `~(2N + 1)·N` lobe evaluations per sample, so the
/// 50 000 of the other families made 6–10 lobes take minutes at PROTOCOL.md's S1 size.
pub const LAFORTUNE_FIT_SAMPLES: usize = 15_000;

/// A fitted baseline and what its fit reports.
pub struct BaselineFit {
    /// The model, ready to render, evaluate or save.
    pub model: Box<dyn SavedModel>,
    /// Final cost over all samples, weighted RMS, notes.
    pub report: CostReport,
}

/// Fits the baseline `settings.kind` to `samples`. Uses `settings.seed`, `settings.lobes`
/// (Lafortune), `settings.per_point` (Ward, Cook–Torrance) and `settings.m_w` (no sharing;
/// default the sharing models' [`crate::sharing::DEFAULT_M_W`]).
pub fn fit(
    samples: &SampleSet,
    settings: &FitSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<BaselineFit> {
    if samples.is_empty() {
        return Err(Error::numerical(format!("{} fit", settings.kind), "no samples"));
    }
    let opts = ParametricOptions { seed: settings.seed, ..ParametricOptions::default() };
    progress(&FitProgress::Stage(format!("fitting {}", settings.kind)));
    let fit = match settings.kind {
        ModelKind::Lambertian => {
            let m = LambertianMap::fit(samples)?;
            let report = lambertian_cost(&m, samples);
            BaselineFit { model: Box::new(m), report }
        }
        ModelKind::Ward => parametric(WardFamily, samples, settings.per_point, &opts)?,
        ModelKind::CookTorrance => {
            parametric(CookTorranceFamily::default(), samples, settings.per_point, &opts)?
        }
        ModelKind::Lafortune => {
            if settings.per_point {
                return Err(Error::invalid("--per-point", "Lafortune is fitted homogeneous only"));
            }
            let opts = ParametricOptions { max_fit_samples: LAFORTUNE_FIT_SAMPLES, ..opts };
            parametric(LafortuneFamily::new(settings.lobes)?, samples, false, &opts)?
        }
        ModelKind::NoSharing => {
            let m_w = settings.m_w.unwrap_or(crate::sharing::DEFAULT_M_W);
            let m = NoSharing::fit(samples, &NoSharingOptions { m_w, ..NoSharingOptions::default() })?;
            let own = m.fallback().iter().filter(|f| !**f).count();
            let notes = vec![format!(
                "{} points: {own} with their own RBF, {} with too few samples use a constant (Lambertian) fit",
                m.fallback().len(),
                m.fallback().len() - own
            )];
            let report = CostReport::from_cost(model_cost(&m, samples), samples.len(), notes);
            BaselineFit { model: Box::new(m), report }
        }
        other => return Err(Error::invalid("--model", format!("`{other}` is not a baseline"))),
    };
    Ok(fit)
}

fn parametric<F>(
    family: F,
    samples: &SampleSet,
    per_point: bool,
    opts: &ParametricOptions,
) -> Result<BaselineFit>
where
    F: files::StoredFamily,
    Homogeneous<F>: SavedModel,
    PerPoint<F>: SavedModel,
{
    Ok(if per_point {
        let (m, report) = PerPoint::fit(family, samples, opts)?;
        BaselineFit { model: Box::new(m), report }
    } else {
        let (m, report) = Homogeneous::fit(family, samples, opts)?;
        BaselineFit { model: Box::new(m), report }
    })
}

fn lambertian_cost(m: &LambertianMap, samples: &SampleSet) -> CostReport {
    let notes = vec![format!("{} points", m.albedo().len())];
    CostReport::from_cost(model_cost(m, samples), samples.len(), notes)
}

/// Sum of squared radiance residuals of any model at the samples, evaluated through
/// [`refshare_core::Reflectance`] (what a renderer would see).
pub fn model_cost(model: &dyn refshare_core::Reflectance, samples: &SampleSet) -> f64 {
    let queries: Vec<refshare_core::ShadingPoint> = (0..samples.len())
        .map(|i| refshare_core::ShadingPoint {
            xy: samples.xy[i].map(|c| c as f64),
            n: samples.normal[i],
            l: samples.light[i],
            v: samples.view[i],
        })
        .collect();
    let mut out = vec![[0.0f32; 3]; queries.len()];
    model.eval_batch(&queries, &mut out);
    let mut cost = 0.0;
    for ((predicted, value), &w) in out.iter().zip(&samples.value).zip(&samples.weight) {
        for (p, v) in predicted.iter().zip(value) {
            let r = (*p as f64 - *v as f64) * w as f64;
            cost += r * r;
        }
    }
    cost
}
