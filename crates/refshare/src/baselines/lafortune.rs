//! The isotropic Lafortune family with `N` lobes plus a diffuse term, for the parametric fits.
//!
//! `f = kd/π + Σⱼ ρⱼ · (cxyⱼ (lx vx + ly vy) + czⱼ lz vz)₊^nⱼ` (refshare-core's [`Lafortune`]).
//!
//! A lobe's scale trades off exactly against `ρ` (scaling `C` by `s` scales the lobe by `sⁿ`),
//! so the fit fixes `cz = 1` and keeps the ratio `k = cxy/cz` (`k = −1` is the mirror direction,
//! `|k| < 1` tilts the lobe towards the normal, `k > 0` is retro-reflective); `ρ` carries the
//! magnitude. With `cz = 1` the mirror lobe peaks at exactly 1, which keeps `ρ` of the order of
//! the data for any exponent (a unit-length `C` would need `ρ ~ √3ⁿ`). Lobes with `cz ≤ 0` (lit
//! only at grazing angles) are outside the family.
//!
//! The ratio is bounded, `k ∈ [−1, 1]`, through `k = sin t`. Then `|k (lx vx + ly vy) + lz vz| ≤
//! |l_xy| |v_xy| + lz vz ≤ 1` (Cauchy–Schwarz), so every lobe is at most `ρ` in every direction
//! and the model at most `kd/π + Σρ`, reached at `l = v = n` (where photometric captures
//! sample; for `k = −1` along the whole mirror direction). Unbounded, a fit from a few photographs could pick `|k| > 1`, a lobe growing like
//! `|k|ⁿ` towards grazing angles no sample sees (relative RMS 1e17 on DiLiGenT's cat from three
//! photographs). This leaves out lobes with `|cxy| > cz` (off-specular peaks towards grazing).
//! The sine, unlike a logistic, reaches the mirror `k = −1` at a finite `t` where the cost is
//! smooth in `t`, so a boundary optimum converges instead of creeping towards `t → −∞`.
//! The magnitudes conserve energy in the capture's unit: `kd ≤ A` and each lobe's `ρ ≤ A (n + 2)/(2π)`
//! (its directional albedo at normal view at most `A`), with `A = max(1, π f_max)` and `f_max`
//! the largest BRDF value the samples observed (the unit a white Lambertian surface as bright as
//! the brightest observation would have; the screen of `auto` uses the same unit). Without it a
//! lobe of exponent ~5000 aimed exactly at `l = v = n`, which no photograph samples, took
//! `ρ ≈ 10¹⁷` (DiLiGenT ball, 5 photographs: relative error 2.5·10¹¹ on new lights). Such a lobe
//! still conserves energy at `ρ ≈ 800 A`, so a lobe's peak `ρ` is also at most
//! [`PEAK_FACTOR`]` · f_max`, the screen's radiance bound (DiLiGenT cat, 10 photographs: 44 on new
//! lights with the energy bound alone, 0.47 with both; the ball unchanged at 0.078–0.080).
//! The exponent is bounded, `n ∈ (0.5, 5000)`, by a logistic in log space. Starts: every lobe
//! just inside the mirror direction (at the mirror itself `dk/dt = 0`, and LM could not leave it)
//! with exponents spread log-evenly over `[3, 300]`; the same with alternate lobes tilted
//! towards the normal (off-specular, `k = −0.8`); then seeded random ones.

use super::analytic::{bounded_from_unconstrained, unconstrained_from_bounded};
use super::data::{LocalSamples, SplitMix64};
use super::files::lobe_recipe;
use super::files::{parametric_from_file, ParametricMeta, StoredFamily};
use super::parametric::{Family, ParametricOptions};
use super::{fit_parametric, LAFORTUNE_FIT_SAMPLES};
use crate::fitting::{FitContext, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{GpuRecipe, GpuRecipeFn, LobeFamily, SubRecipe};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::models::{Lafortune, LafortuneLobe};
use refshare_core::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Bounds of a lobe's exponent.
pub const EXPONENT_BOUNDS: (f64, f64) = (0.5, 5000.0);

/// `k = cxy/cz` of the starts on the mirror direction: just inside `k = −1`, where `dk/dt` is
/// not 0 (0.14).
const MIRROR_START: f64 = -0.99;

/// `k = sin t`: the lobe ratio in `[−1, 1]` from its unconstrained parameter.
pub fn ratio_from_unconstrained(t: f64) -> f64 {
    t.sin()
}

/// The inverse of [`ratio_from_unconstrained`] on `[−π/2, π/2]` (ratios outside `[−1, 1]` are
/// clamped to it).
pub fn unconstrained_from_ratio(k: f64) -> f64 {
    k.clamp(-1.0, 1.0).asin()
}

/// Lafortune with `lobes` lobes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LafortuneFamily {
    /// Number of lobes (≥ 1).
    pub lobes: usize,
    /// The largest directional albedo of the diffuse term and of each lobe, in the capture's
    /// radiance unit (module docs); infinite when not fitting.
    pub albedo_limit: f64,
    /// The largest peak `ρ` of a lobe (module docs); infinite when not fitting.
    pub peak_limit: f64,
}

/// A lobe's peak is at most this many times the largest BRDF value observed: the screen's
/// radiance bound.
pub const PEAK_FACTOR: f64 = crate::screen::RADIANCE_FACTOR;

impl LafortuneFamily {
    /// A family of `lobes` lobes; at least one. No albedo limit.
    pub fn new(lobes: usize) -> Result<Self> {
        if lobes == 0 {
            return Err(Error::invalid("lobes", "Lafortune needs at least one lobe"));
        }
        Ok(LafortuneFamily { lobes, albedo_limit: f64::INFINITY, peak_limit: f64::INFINITY })
    }

    /// With the albedo limit `max(1, π · f_max)` and the peak limit `PEAK_FACTOR · f_max`,
    /// `f_max` the largest BRDF value observed.
    pub fn limited_by(self, f_max: f64) -> Self {
        LafortuneFamily {
            albedo_limit: (std::f64::consts::PI * f_max).max(1.0),
            peak_limit: PEAK_FACTOR * f_max,
            ..self
        }
    }
}

/// The largest `ρ` of a lobe of exponent `n` whose directional albedo at normal view,
/// `ρ ∫ (cos θ)ⁿ cos θ dω = ρ · 2π/(n + 2)`, is at most `albedo_limit`.
pub fn max_rho(exponent: f64, albedo_limit: f64) -> f64 {
    albedo_limit * (exponent + 2.0) / (2.0 * std::f64::consts::PI)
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
            .map(|j| {
                let exponent = bounded_from_unconstrained(shape[2 * j + 1], EXPONENT_BOUNDS);
                let cap = max_rho(exponent, self.albedo_limit).min(self.peak_limit);
                LafortuneLobe {
                    cxy: ratio_from_unconstrained(shape[2 * j]),
                    cz: 1.0,
                    exponent,
                    rho: coeffs[1 + j].map(|c| c.min(cap)),
                }
            })
            .collect();
        Lafortune { kd: coeffs[0].map(|c| c.min(self.albedo_limit)), lobes }
    }
    fn split(&self, m: &Lafortune) -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut coeffs = vec![m.kd];
        let mut shape = Vec::with_capacity(2 * m.lobes.len());
        for lobe in &m.lobes {
            let cz = lobe.cz.max(1e-6);
            coeffs.push(lobe.rho.map(|r| r * cz.powf(lobe.exponent)));
            shape.push(unconstrained_from_ratio(lobe.cxy / cz));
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
        for tilted in [MIRROR_START, -0.8] {
            let mut s = Vec::with_capacity(2 * n);
            for j in 0..n {
                let k = if j % 2 == 1 || n == 1 { tilted } else { MIRROR_START };
                s.push(unconstrained_from_ratio(k));
                s.push(unconstrained_from_bounded(exponent(j), EXPONENT_BOUNDS));
            }
            starts.push(s);
        }
        for _ in 0..random {
            let mut s = Vec::with_capacity(2 * n);
            for _ in 0..n {
                s.push(unconstrained_from_ratio(rng.range(-1.0, -0.5)));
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

/// The lobe with its file's lobe count.
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    let meta: ParametricMeta = file.meta_as()?;
    let lobes =
        meta.lobes.ok_or_else(|| Error::format(&file.path, "model metadata has no number `meta.lobes`"))?;
    lobe_recipe(file, LobeFamily::Lafortune { lobes })
}

/// The kind `lafortune` (homogeneous only).
pub struct LafortuneKind;

crate::fitting::register_kind! {
    /// Baseline: isotropic Lafortune with N lobes.
    Lafortune "lafortune" Baseline LafortuneKind
}

impl Kind for LafortuneKind {
    const KIND: ModelKind = ModelKind::Lafortune;
    type Settings = LafortuneParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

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
        let family = LafortuneFamily::new(settings.lobes)?.limited_by(samples.largest_value());
        fit_parametric(family, samples, false, &opts, ctx)
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        parametric_from_file::<LafortuneFamily>(file)
    }
}

// How the family is described in its model file (baselines/files.rs stores every family alike).
impl StoredFamily for LafortuneFamily {
    fn kind(&self) -> ModelKind {
        ModelKind::Lafortune
    }
    fn meta(&self) -> ParametricMeta {
        ParametricMeta {
            family: "lafortune".into(),
            lobes: Some(self.lobes),
            params: "kd0 kd1 kd2, per lobe: cxy cz n rho0 rho1 rho2".into(),
            ..Default::default()
        }
    }
    fn from_meta(meta: &ParametricMeta, file: &ModelFile) -> Result<Self> {
        match meta.lobes {
            Some(lobes) if (1..=1000).contains(&lobes) => LafortuneFamily::new(lobes),
            other => Err(Error::format(
                &file.path,
                format!("meta.lobes must be a positive integer up to 1000, got {other:?}"),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::lm::LmOptions;
    use crate::baselines::parametric::fit_family;
    use std::f64::consts::PI;

    /// A unit vector uniform over the cap `z ≥ cos(max_angle)` (the hemisphere for 90°).
    fn cap(rng: &mut SplitMix64, max_angle: f64) -> Vec3 {
        let z = 1.0 - rng.unit_f64() * (1.0 - max_angle.cos());
        let phi = 2.0 * PI * rng.unit_f64();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    /// `count` samples of `truth` with `l` and `v` both within `max_angle` of the normal.
    fn samples(truth: &Lafortune, count: usize, max_angle: f64, seed: u64) -> LocalSamples {
        let mut rng = SplitMix64::new(seed);
        let mut data = LocalSamples::default();
        for _ in 0..count {
            let (l, v) = (cap(&mut rng, max_angle), cap(&mut rng, max_angle));
            data.l.push(l);
            data.v.push(v);
            data.value.push(truth.eval_local(l, v));
            data.weight.push(l.z);
        }
        data
    }

    fn fit(lobes: usize, data: &LocalSamples) -> Lafortune {
        let family = LafortuneFamily::new(lobes).unwrap();
        fit_family(&family, data, &[], 4, 4, 1, &LmOptions::default()).unwrap().model
    }

    /// The closed-form bound `kd/π + Σρ` per channel.
    fn bound(m: &Lafortune) -> [f64; 3] {
        std::array::from_fn(|c| m.kd[c] / PI + m.lobes.iter().map(|lobe| lobe.rho[c]).sum::<f64>())
    }

    /// Largest value of `m` over `count` random pairs of the whole hemisphere, per channel.
    fn hemisphere_max(m: &Lafortune, count: usize, seed: u64) -> [f64; 3] {
        let mut rng = SplitMix64::new(seed);
        let mut max = [0.0f64; 3];
        for _ in 0..count {
            let f = m.eval_local(cap(&mut rng, PI / 2.0), cap(&mut rng, PI / 2.0));
            for c in 0..3 {
                max[c] = max[c].max(f[c]);
            }
        }
        max
    }

    #[test]
    fn the_ratio_map_covers_exactly_minus_one_to_one_and_inverts() {
        for k in [-1.0, -0.99, -0.3, 0.0, 0.7, 1.0] {
            assert!((ratio_from_unconstrained(unconstrained_from_ratio(k)) - k).abs() < 1e-12, "{k}");
        }
        assert_eq!(unconstrained_from_ratio(-1.7), unconstrained_from_ratio(-1.0));
        let mut rng = SplitMix64::new(3);
        assert!((0..1000).all(|_| ratio_from_unconstrained(rng.range(-1e3, 1e3)).abs() <= 1.0));
    }

    #[test]
    fn a_fitted_model_never_exceeds_its_closed_form_bound() {
        // Data from a lobe whose normalized ratio is −0.8/0.75 ≈ −1.07: a fit free to copy it
        // would grow like 1.07¹⁸ ≈ 3.2 towards grazing mirror directions, above kd/π + Σρ.
        let truth = Lafortune {
            kd: [0.3, 0.25, 0.2],
            lobes: vec![LafortuneLobe { cxy: -0.8, cz: 0.75, exponent: 18.0, rho: [0.9, 1.0, 1.1] }],
        };
        for lobes in [1, 2] {
            let m = fit(lobes, &samples(&truth, 3000, 80f64.to_radians(), 7));
            for lobe in &m.lobes {
                assert!(lobe.cxy.abs() <= lobe.cz && lobe.rho.iter().all(|&r| r >= 0.0), "{m:?}");
            }
            assert!(m.kd.iter().all(|&k| k >= 0.0), "{m:?}");
            let (max, bound) = (hemisphere_max(&m, 200_000, 11), bound(&m));
            for c in 0..3 {
                assert!(max[c] <= bound[c] * (1.0 + 1e-12), "channel {c}: {max:?} above {bound:?}, {m:?}");
            }
        }
    }

    #[test]
    fn a_fit_on_a_small_cone_stays_bounded_outside_it() {
        // Inside 25° of the normal this lobe (ratio −1.2) is a modest highlight; copied, it would
        // reach 1.2²⁰ ≈ 38 times its peak at grazing mirror directions no sample sees.
        let truth = Lafortune {
            kd: [0.4, 0.35, 0.3],
            lobes: vec![LafortuneLobe { cxy: -1.2, cz: 1.0, exponent: 20.0, rho: [0.5, 0.5, 0.6] }],
        };
        let data = samples(&truth, 2000, 25f64.to_radians(), 5);
        let m = fit(2, &data);
        let seen = data.value.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
        let max = hemisphere_max(&m, 200_000, 13);
        assert!(max.iter().all(|&f| f <= 1.5 * seen), "max {max:?} over the hemisphere, {seen} seen, {m:?}");
        // And it still fits what it saw, as well as a bounded lobe can: the truth is outside
        // the family (|k| > 1), so the fit cannot be exact (measured: 5.0 % of the peak).
        let rms = (crate::baselines::data::radiance_cost(&data, |l, v| m.eval_local(l, v))
            / (3 * data.len()) as f64)
            .sqrt();
        eprintln!("cone fit: weighted rms {rms:.2e}, data peak {seen:.3}, {m:?}");
        assert!(rms < 0.08 * seen, "rms {rms} against a data peak {seen}");
    }
}
