//! The baselines that reflectance sharing is judged against (docs/method.md §2), fitted from the same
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

use crate::fitting::{FitContext, FitProgress, SavedModel};
use crate::samples::SampleSet;
use parametric::{CostReport, Homogeneous, ParametricOptions, PerPoint};
use refshare_core::{Error, Result};
use serde::{Deserialize, Serialize};

/// Samples the Lafortune fit uses at most (a seeded subset; the cost is still reported on all):
/// with `N` lobes each LM iteration costs `~(2N + 1)·N` lobe evaluations per sample, so the
/// 50 000 of the other families made 6–10 lobes take minutes at docs/protocol.md's S1 size.
pub const LAFORTUNE_FIT_SAMPLES: usize = 15_000;

/// The settings of the Ward and Cook–Torrance kinds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParametricParams {
    /// One parameter set per surface point instead of one for the whole surface.
    pub per_point: bool,
}

/// Fit `family` (homogeneous, or per point) to the samples and record its cost in the report.
pub fn fit_parametric<F>(
    family: F,
    samples: &SampleSet,
    per_point: bool,
    opts: &ParametricOptions,
    ctx: &mut FitContext<'_>,
) -> Result<Box<dyn SavedModel>>
where
    F: files::StoredFamily,
{
    let kind = family.kind();
    check_samples(samples, &kind.to_string())?;
    (ctx.progress)(&FitProgress::Stage(format!("fitting {kind}")));
    let (model, report): (Box<dyn SavedModel>, CostReport) = if per_point {
        let (m, report) = PerPoint::fit(family, samples, opts)?;
        (Box::new(m), report)
    } else {
        let (m, report) = Homogeneous::fit(family, samples, opts)?;
        (Box::new(m), report)
    };
    record_cost(ctx, report);
    Ok(model)
}

/// A baseline fit needs samples.
pub(crate) fn check_samples(samples: &SampleSet, what: &str) -> Result<()> {
    if samples.is_empty() {
        return Err(Error::numerical(format!("{what} fit"), "no samples"));
    }
    Ok(())
}

/// Put a baseline's cost into the fit report.
pub(crate) fn record_cost(ctx: &mut FitContext<'_>, report: CostReport) {
    ctx.report.final_cost = Some(report.cost);
    ctx.report.weighted_rms = report.weighted_rms;
    ctx.report.notes.extend(report.notes);
}

/// Sum of squared radiance residuals of any model at the samples, evaluated through
/// [`refshare_core::Reflectance`] (what a renderer would see).
pub fn model_cost(model: &dyn refshare_core::Reflectance, samples: &SampleSet) -> f64 {
    let queries = samples.shading_points();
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
