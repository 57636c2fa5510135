//! One parameter set for the whole surface.

use super::fitting::{eval_world, fit_family};
use super::{Family, ParametricOptions};
use crate::baselines::data::{radiance_cost, subsample, LocalSamples};
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};

/// One parameter set for the whole surface.
#[derive(Clone, Debug)]
pub struct Homogeneous<F: Family> {
    /// The family.
    pub family: F,
    /// The fitted parameters.
    pub model: F::Model,
}

/// What a fit reports.
#[derive(Clone, Debug, PartialEq)]
pub struct CostReport {
    /// Sum over all samples and channels of the squared radiance residual.
    pub cost: f64,
    /// `sqrt(cost / (3 · samples))`: weighted RMS radiance residual.
    pub weighted_rms: f64,
    /// Samples the cost is over.
    pub samples: usize,
    /// Human-readable notes (subset sizes, fallbacks, LM stops).
    pub notes: Vec<String>,
}

impl CostReport {
    /// A report from a cost over `samples` samples.
    pub fn from_cost(cost: f64, samples: usize, notes: Vec<String>) -> CostReport {
        CostReport { cost, weighted_rms: (cost / (3 * samples).max(1) as f64).sqrt(), samples, notes }
    }
}

impl<F: Family> Homogeneous<F> {
    /// Fits one parameter set to all of `samples` (a seeded subset when there are more than
    /// `max_fit_samples`; the cost is reported on all).
    pub fn fit(family: F, samples: &SampleSet, opts: &ParametricOptions) -> Result<(Self, CostReport)> {
        let all = LocalSamples::all(samples);
        if all.is_empty() {
            return Err(Error::numerical(format!("{} fit", family.name()), "no usable samples"));
        }
        let subset = subsample(all.len(), opts.max_fit_samples, opts.seed);
        let fit_data = if subset.len() == all.len() { all.clone() } else { select(&all, &subset) };
        let outcome =
            fit_family(&family, &fit_data, &[], opts.random_starts, opts.restarts, opts.seed, &opts.lm)
                .expect("fit data is not empty");
        let cost = radiance_cost(&all, |l, v| family.eval(&outcome.model, l, v));
        let notes = vec![
            format!("fitted on {} of {} samples (seed {})", fit_data.len(), all.len(), opts.seed),
            format!("LM: {} iterations, stop {:?}", outcome.iterations, outcome.stop),
        ];
        Ok((Homogeneous { family, model: outcome.model }, CostReport::from_cost(cost, all.len(), notes)))
    }
}

/// The samples of `data` at `indices`.
pub(super) fn select(data: &LocalSamples, indices: &[usize]) -> LocalSamples {
    LocalSamples {
        l: indices.iter().map(|&i| data.l[i]).collect(),
        v: indices.iter().map(|&i| data.v[i]).collect(),
        value: indices.iter().map(|&i| data.value[i]).collect(),
        weight: indices.iter().map(|&i| data.weight[i]).collect(),
    }
}

impl<F: Family> Reflectance for Homogeneous<F> {
    fn name(&self) -> String {
        format!("{}(homogeneous)", self.family.name())
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = eval_world(&self.family, &self.model, q);
        }
    }
}
