//! One parameter set per surface point, regularized toward the homogeneous fit by a [`Prior`] and
//! checked by [`point_fit_verdict`].

use super::fitting::{coefficient_floor, encode};
use super::fitting::{eval_world, fit_family_with_prior, Prior};
use super::homogeneous::{CostReport, Homogeneous};
use super::{Family, ParametricOptions};
use crate::baselines::data::{radiance_cost, LocalSamples};
use crate::baselines::point_map::PointMap;
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint, Vec3};

/// One parameter set per surface point; points with too few samples use the homogeneous fit.
#[derive(Clone, Debug)]
pub struct PerPoint<F: Family> {
    /// The family.
    pub family: F,
    points: PointMap,
    models: Vec<F::Model>,
    /// True where the point carries the homogeneous parameters (too few samples, or its own fit
    /// was rejected).
    fallback: Vec<bool>,
}

impl<F: Family> PerPoint<F> {
    /// From stored parts (same lengths).
    pub fn from_parts(
        family: F,
        xy: Vec<[f32; 2]>,
        models: Vec<F::Model>,
        fallback: Vec<bool>,
    ) -> Result<Self> {
        if xy.len() != models.len() || xy.len() != fallback.len() {
            return Err(Error::invalid(
                format!("{} per-point model", family.name()),
                format!(
                    "{} points, {} parameter sets, {} fallback flags",
                    xy.len(),
                    models.len(),
                    fallback.len()
                ),
            ));
        }
        Ok(PerPoint { family, points: PointMap::new(xy), models, fallback })
    }

    /// Fits the homogeneous model first, then each surface point (source pixel) from its own
    /// samples, in parallel, starting from the homogeneous parameters and from the family's
    /// grid, pulled toward the homogeneous parameters by a [`Prior`] of
    /// `prior_samples` samples. Points with fewer than `min_point_samples` samples keep the
    /// homogeneous fit, and so do points whose fit is rejected by [`point_fit_verdict`].
    pub fn fit(family: F, samples: &SampleSet, opts: &ParametricOptions) -> Result<(Self, CostReport)> {
        use rayon::prelude::*;
        let (homogeneous, _) = Homogeneous::fit(family.clone(), samples, opts)?;
        let (coeffs, shape) = family.split(&homogeneous.model);
        let groups = crate::baselines::data::group_by_pixel(samples);
        let fitted: Vec<(F::Model, Verdict, f64, usize)> = groups
            .par_iter()
            .map(|(pixel, members)| {
                let data = LocalSamples::from_indices(samples, members.iter().copied());
                let hom_cost = radiance_cost(&data, |l, v| family.eval(&homogeneous.model, l, v));
                let homogeneous_point = |verdict| (homogeneous.model.clone(), verdict, hom_cost, data.len());
                if data.len() < opts.min_point_samples {
                    return homogeneous_point(Verdict::TooFewSamples);
                }
                let start = encode(&coeffs, &shape, coefficient_floor(&data));
                let prior = Prior::new(start.clone(), 3 * coeffs.len(), opts.prior_samples, &data);
                let seed = opts.seed ^ (*pixel as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
                let outcome =
                    fit_family_with_prior(&family, &data, &[start], 0, 2, seed, &opts.lm, Some(&prior));
                let Some(o) = outcome else { return homogeneous_point(Verdict::NotFinite) };
                let cost = radiance_cost(&data, |l, v| family.eval(&o.model, l, v));
                match point_fit_verdict(&family, &o.model, cost, &homogeneous.model, hom_cost, &data) {
                    Verdict::Fitted => (o.model, Verdict::Fitted, cost, data.len()),
                    rejected => homogeneous_point(rejected),
                }
            })
            .collect();
        let xy = groups.iter().map(|(_, m)| samples.xy[m[0]]).collect();
        let cost: f64 = fitted.iter().map(|f| f.2).sum();
        let n: usize = fitted.iter().map(|f| f.3).sum();
        let count = |v: Verdict| fitted.iter().filter(|f| f.1 == v).count();
        let notes = vec![format!(
            "{} points: {} fitted (prior {} samples); homogeneous fit kept at {} with fewer than {} samples, \
             {} not finite, {} worse than homogeneous at their samples, {} peaking above {}× their samples",
            fitted.len(),
            count(Verdict::Fitted),
            opts.prior_samples,
            count(Verdict::TooFewSamples),
            opts.min_point_samples,
            count(Verdict::NotFinite),
            count(Verdict::WorseThanHomogeneous),
            count(Verdict::PeakTooHigh),
            PEAK_FACTOR,
        )];
        let (models, fallback): (Vec<_>, Vec<_>) =
            fitted.into_iter().map(|f| (f.0, f.1 != Verdict::Fitted)).unzip();
        Ok((PerPoint::from_parts(family, xy, models, fallback)?, CostReport::from_cost(cost, n, notes)))
    }

    /// The fitted points' surface coordinates.
    pub fn points(&self) -> &[[f32; 2]] {
        self.points.points()
    }
    /// The parameters per point.
    pub fn models(&self) -> &[F::Model] {
        &self.models
    }
    /// Which points carry the homogeneous fit (too few samples, or their fit was rejected).
    pub fn fallback(&self) -> &[bool] {
        &self.fallback
    }
}

impl<F: Family> Reflectance for PerPoint<F> {
    fn name(&self) -> String {
        format!("{}(per point, {} points)", self.family.name(), self.models.len())
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = match self.points.nearest(q.xy) {
                Some(i) => eval_world(&self.family, &self.models[i], q),
                None => [0.0; 3],
            };
        }
    }
}

/// A per-point fit may exceed the larger of its samples' largest value and the homogeneous
/// fit's value at most this many times at the lobe peaks (mirror and retro directions) of its
/// own views and of a fixed fan of views.
pub const PEAK_FACTOR: f64 = 8.0;

/// What became of one point's fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Its own parameters are kept.
    Fitted,
    /// Fewer than `min_point_samples` samples: not fitted.
    TooFewSamples,
    /// The fit or its cost is not finite.
    NotFinite,
    /// Its radiance cost at its own samples exceeds the homogeneous fit's.
    WorseThanHomogeneous,
    /// At a lobe peak (see [`PEAK_FACTOR`]) it exceeds [`PEAK_FACTOR`] times the larger of its
    /// largest sample and the homogeneous fit's value there: a lobe the samples do not show.
    PeakTooHigh,
}

/// Judges a per-point fit (`model`, radiance cost `cost` at `data`) against the homogeneous one.
pub fn point_fit_verdict<F: Family>(
    family: &F,
    model: &F::Model,
    cost: f64,
    homogeneous: &F::Model,
    homogeneous_cost: f64,
    data: &LocalSamples,
) -> Verdict {
    if !cost.is_finite() || !family.natural(model).iter().all(|p| p.is_finite()) {
        return Verdict::NotFinite;
    }
    // A small tolerance: the homogeneous start is among the LM starts, so only rounding can
    // make a kept fit worse.
    if cost > homogeneous_cost * (1.0 + 1e-9) + 1e-300 {
        return Verdict::WorseThanHomogeneous;
    }
    let brightest = |f: [f64; 3]| f.iter().copied().fold(0.0f64, f64::max);
    let largest_sample = data.value.iter().map(|v| brightest(*v)).fold(0.0f64, f64::max);
    // The point's own views and a fixed fan of views up to 60° from the normal (unseen views are
    // where a lobe the samples do not constrain shows); at each, the mirror direction and the view
    // itself as the light: where the lobes of these families peak.
    let fan = (0..3).flat_map(|t| {
        (0..4).map(move |a| {
            let (theta, phi) = (t as f64 * 30f64.to_radians(), a as f64 * std::f64::consts::FRAC_PI_2);
            Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
        })
    });
    let mut peak_ratio = 0.0f64;
    for v in data.v.iter().copied().chain(fan) {
        for l in [Vec3::new(-v.x, -v.y, v.z), v] {
            let f = brightest(family.eval(model, l, v));
            if !f.is_finite() {
                return Verdict::NotFinite;
            }
            let allowed = brightest(family.eval(homogeneous, l, v)).max(largest_sample);
            peak_ratio = peak_ratio.max(f / allowed.max(f64::MIN_POSITIVE));
        }
    }
    if peak_ratio > PEAK_FACTOR {
        Verdict::PeakTooHigh
    } else {
        Verdict::Fitted
    }
}
