//! The isotropic Lafortune family with `N` lobes plus a diffuse term, for the parametric fits.
//!
//! `f = kd/π + Σⱼ ρⱼ · (cxyⱼ (lx vx + ly vy) + czⱼ lz vz)₊^nⱼ` (refshare-core's [`Lafortune`]).
//!
//! A lobe's scale trades off exactly against `ρ` (scaling `C` by `s` scales the lobe by `sⁿ`),
//! so the fit fixes `cz = 1` and keeps the ratio `k = cxy/cz` (unconstrained; `k = −1` is the
//! mirror direction, `|k| < 1` tilts the lobe towards the normal, `k > 0` is retro-reflective);
//! `ρ` carries the magnitude. With `cz = 1` the mirror lobe peaks at exactly 1, which keeps `ρ` of
//! the order of the data for any exponent (a unit-length `C` would need `ρ ~ √3ⁿ`). Lobes with
//! `cz ≤ 0` (lit only at grazing angles) are outside the family. The exponent is bounded,
//! `n ∈ (0.5, 5000)`, by a logistic in log space. Starts: every lobe on the mirror direction with
//! exponents spread log-evenly over `[3, 300]`; the same with alternate lobes tilted towards the
//! normal (off-specular, `k = −0.8`); then seeded random ones.

use super::analytic::{bounded_from_unconstrained, unconstrained_from_bounded};
use super::data::{LocalSamples, SplitMix64};
use super::files::parametric_from_file;
use super::parametric::{Family, ParametricOptions};
use super::{fit_parametric, LAFORTUNE_FIT_SAMPLES};
use crate::fitting::{FitContext, Kind, ModelKind, SavedModel, SubLoader};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::models::{Lafortune, LafortuneLobe};
use refshare_core::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Bounds of a lobe's exponent.
pub const EXPONENT_BOUNDS: (f64, f64) = (0.5, 5000.0);

/// `k = cxy/cz` of the mirror direction.
const MIRROR: f64 = -1.0;

/// Lafortune with `lobes` lobes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LafortuneFamily {
    /// Number of lobes (≥ 1).
    pub lobes: usize,
}

impl LafortuneFamily {
    /// A family of `lobes` lobes; at least one.
    pub fn new(lobes: usize) -> Result<Self> {
        if lobes == 0 {
            return Err(Error::invalid("--lobes", "Lafortune needs at least one lobe"));
        }
        Ok(LafortuneFamily { lobes })
    }
}

impl Family for LafortuneFamily {
    type Model = Lafortune;
    fn name(&self) -> String {
        format!("lafortune-{}", self.lobes)
    }
    fn bases(&self) -> usize {
        1 + self.lobes
    }
    fn shape_params(&self) -> usize {
        2 * self.lobes
    }
    fn build(&self, coeffs: &[[f64; 3]], shape: &[f64]) -> Lafortune {
        let lobes = (0..self.lobes)
            .map(|j| LafortuneLobe {
                cxy: shape[2 * j],
                cz: 1.0,
                exponent: bounded_from_unconstrained(shape[2 * j + 1], EXPONENT_BOUNDS),
                rho: coeffs[1 + j],
            })
            .collect();
        Lafortune { kd: coeffs[0], lobes }
    }
    fn split(&self, m: &Lafortune) -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut coeffs = vec![m.kd];
        let mut shape = Vec::with_capacity(2 * m.lobes.len());
        for lobe in &m.lobes {
            let cz = lobe.cz.max(1e-6);
            coeffs.push(lobe.rho.map(|r| r * cz.powf(lobe.exponent)));
            shape.push(lobe.cxy / cz);
            shape.push(unconstrained_from_bounded(lobe.exponent, EXPONENT_BOUNDS));
        }
        (coeffs, shape)
    }
    #[inline]
    fn eval(&self, m: &Lafortune, l: Vec3, v: Vec3) -> [f64; 3] {
        m.eval_local(l, v)
    }
    fn basis_table(&self, shape: &[f64], data: &LocalSamples) -> Vec<f64> {
        // One pass over the lobes per sample (the default would evaluate every lobe per basis).
        let unit = self.build(&vec![[1.0; 3]; 1 + self.lobes], shape);
        let mut table = Vec::with_capacity(data.len() * (1 + self.lobes));
        for (l, v) in data.l.iter().zip(&data.v) {
            let lit = l.z > 0.0 && v.z > 0.0;
            table.push(if lit { std::f64::consts::FRAC_1_PI } else { 0.0 });
            table.extend(unit.lobes.iter().map(|lobe| if lit { lobe.shape(*l, *v) } else { 0.0 }));
        }
        table
    }
    fn shape_starts(&self, rng: &mut SplitMix64, random: usize) -> Vec<Vec<f64>> {
        let n = self.lobes;
        let exponent = |j: usize| if n == 1 { 30.0 } else { 3.0 * 100f64.powf(j as f64 / (n - 1) as f64) };
        let mut starts = Vec::new();
        for tilted in [MIRROR, -0.8] {
            let mut s = Vec::with_capacity(2 * n);
            for j in 0..n {
                s.push(if j % 2 == 1 || n == 1 { tilted } else { MIRROR });
                s.push(unconstrained_from_bounded(exponent(j), EXPONENT_BOUNDS));
            }
            starts.push(s);
        }
        for _ in 0..random {
            let mut s = Vec::with_capacity(2 * n);
            for _ in 0..n {
                s.push(rng.range(-1.3, -0.5));
                let e = rng.range(2f64.ln(), 500f64.ln()).exp();
                s.push(unconstrained_from_bounded(e, EXPONENT_BOUNDS));
            }
            starts.push(s);
        }
        starts
    }
    fn natural(&self, m: &Lafortune) -> Vec<f64> {
        let mut p = m.kd.to_vec();
        for lobe in &m.lobes {
            p.extend_from_slice(&[lobe.cxy, lobe.cz, lobe.exponent]);
            p.extend_from_slice(&lobe.rho);
        }
        p
    }
    fn natural_len(&self) -> usize {
        3 + 6 * self.lobes
    }
    fn model_from_natural(&self, p: &[f64]) -> Result<Lafortune> {
        let what = format!("lafortune-{} parameters", self.lobes);
        if p.len() != self.natural_len() {
            return Err(Error::invalid(what, format!("{} values, expected {}", p.len(), self.natural_len())));
        }
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(what, format!("value {i} is {}", p[i])));
        }
        let kd = [p[0], p[1], p[2]];
        let mut lobes = Vec::with_capacity(self.lobes);
        for (j, c) in p[3..].chunks_exact(6).enumerate() {
            let rho = [c[3], c[4], c[5]];
            if c[2] <= 0.0 || rho.iter().chain(&kd).any(|r| *r < 0.0) {
                return Err(Error::invalid(what, format!("lobe {j}: exponent must be > 0 and ρ, kd ≥ 0")));
            }
            lobes.push(LafortuneLobe { cxy: c[0], cz: c[1], exponent: c[2], rho });
        }
        Ok(Lafortune { kd, lobes })
    }
}

/// The settings of the kind `lafortune`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LafortuneParams {
    /// Number of lobes.
    pub lobes: usize,
    /// Samples the fit uses at most (a seeded subset; the cost is reported on all).
    pub fit_samples: usize,
}

impl Default for LafortuneParams {
    fn default() -> Self {
        LafortuneParams { lobes: 3, fit_samples: LAFORTUNE_FIT_SAMPLES }
    }
}

/// The kind `lafortune` (homogeneous only).
pub struct LafortuneKind;

impl Kind for LafortuneKind {
    const KIND: ModelKind = ModelKind::Lafortune;
    type Settings = LafortuneParams;

    fn fit(
        samples: &SampleSet,
        settings: &LafortuneParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let opts = ParametricOptions {
            seed: ctx.seed,
            max_fit_samples: settings.fit_samples,
            ..ParametricOptions::default()
        };
        fit_parametric(LafortuneFamily::new(settings.lobes)?, samples, false, &opts, ctx)
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        parametric_from_file::<LafortuneFamily>(file)
    }
}
