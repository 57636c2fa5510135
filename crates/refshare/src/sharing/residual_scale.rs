//! A per-texel scale on the diffuse base's shared residual: `f = max(a(x) + s(x)·r(q), 0)`.
//!
//! One shared residual gives every point the same highlight; on an object of several materials
//! (a painted metal, a glazed pot with matte parts) the highlights differ in strength from point
//! to point, and the per-pixel albedo cannot absorb that. After the backfitting rounds each texel
//! takes its own scale `s` of the shared residual and its albedo `a` again, by least squares on
//! its own samples' radiance,
//!
//! ```text
//! min  Σ_i Σ_k (R_ik − e_k − cos θi · a_k − s · cos θi · r_k(q_i))²  +  λ · Σ_i Σ_k P_ik² · (s − 1)²
//! ```
//!
//! where `P_ik = cos θi · (a_k + r_k(q_i)) + e_k` is the base's own prediction there, so the
//! ridge `λ` is relative to the texel's radiance and pulls `s` towards the shared residual
//! (`s = 1`, the model without the scale). `a_k` is eliminated in closed form, leaving one
//! quadratic in `s`; `s` is then clamped to `[0, MAX_SCALE]`: a residual never flips sign and is
//! never more than `MAX_SCALE` times the shared one. Texels without samples keep `s = 1`.

use crate::model_file::ModelFile;
use crate::texture::{Grid, TexelMap};
use refshare_core::{Error, Result};

/// The default ridge `λ`: chosen by leave-one-object-out over the eight DiLiGenT objects at
/// K ∈ {3, 5, 10} (docs/RESULTS.md, "The residual scale").
pub const SCALE_RIDGE: f64 = 0.01;

/// The largest scale a texel may take: a bound, not a tuned value (a texel whose own highlight
/// is four times the shared one is already far from what the few inputs can tell).
pub const MAX_SCALE: f64 = 4.0;

/// A per-texel scale map (`[H, W, 1]` in a model file; the convention of [`crate::texture`]).
pub type ScaleMap = TexelMap<f32>;

impl TexelMap<f32> {
    /// Write the map as f32 tensor `name` `[H, W, 1]`.
    pub fn to_file(&self, file: &mut ModelFile, name: &str, meaning: &str) {
        let Grid { width, height } = self.grid;
        file.put_f32(name, &[height, width, 1], self.texels.clone(), meaning);
    }

    /// Read what [`ScaleMap::to_file`] wrote.
    pub fn from_file(file: &ModelFile, name: &str) -> Result<ScaleMap> {
        let (shape, texels) = file.get_f32(name, &[None, None, Some(1)])?;
        if shape[0] == 0 || shape[1] == 0 {
            return Err(Error::format(&file.path, format!("tensor `{name}` is an empty map")));
        }
        if let Some(bad) = texels.iter().find(|s| !(s.is_finite() && (0.0..=MAX_SCALE as f32).contains(*s))) {
            return Err(Error::format(
                &file.path,
                format!("tensor `{name}` holds the scale {bad}, outside [0, {MAX_SCALE}]"),
            ));
        }
        Ok(ScaleMap { grid: Grid { width: shape[1], height: shape[0] }, texels })
    }
}

/// One texel's sums over its samples `i` (per channel `k` where indexed), with `t = R − e`
/// and `x = cos θi · r(q)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TexelSums {
    /// `Σ cos²`.
    pub cc: f64,
    /// `Σ cos · t_k`.
    pub ct: [f64; 3],
    /// `Σ cos · x_k`.
    pub cx: [f64; 3],
    /// `Σ x_k²`.
    pub xx: [f64; 3],
    /// `Σ x_k · t_k`.
    pub xt: [f64; 3],
    /// `Σ P_k²`, the base's predicted radiance squared.
    pub pp: f64,
    /// Number of samples.
    pub count: usize,
}

impl TexelSums {
    /// Add one sample: `cos θi`, `t_k = R_k − e_k`, the residual `r_k(q)` and the prediction `P_k`.
    pub fn add(&mut self, cos: f64, t: [f64; 3], r: [f64; 3], predicted: [f64; 3]) {
        self.cc += cos * cos;
        for k in 0..3 {
            let x = cos * r[k];
            self.ct[k] += cos * t[k];
            self.cx[k] += cos * x;
            self.xx[k] += x * x;
            self.xt[k] += x * t[k];
            self.pp += predicted[k] * predicted[k];
        }
        self.count += 1;
    }

    /// Add the albedo's prior `weight·(a − albedo)²` (the diffuse base's `Prior`): as a sample
    /// of `cos² = weight` whose residual term is 0 and whose target is `cos·albedo`.
    pub fn add_prior(&mut self, weight: f64, albedo: [f64; 3]) {
        if weight > 0.0 {
            self.cc += weight;
            for (ct, a) in self.ct.iter_mut().zip(albedo) {
                *ct += weight * a;
            }
        }
    }

    /// The scale and the albedo that minimise the module's objective with ridge `lambda`
    /// (`None` without samples: the texel keeps its albedo and `s = 1`).
    pub fn solve(&self, lambda: f64) -> Option<(f64, [f64; 3])> {
        if self.count == 0 || self.cc <= 0.0 {
            return None;
        }
        // With a_k eliminated: t̃ = t − cos·Σct/Σcc, x̃ likewise; s minimises Σ(t̃ − s x̃)² + λ·pp·(s − 1)².
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..3 {
            num += self.xt[k] - self.ct[k] * self.cx[k] / self.cc;
            den += self.xx[k] - self.cx[k] * self.cx[k] / self.cc;
        }
        let ridge = lambda * self.pp;
        let s = if den + ridge > 0.0 { (num + ridge) / (den + ridge) } else { 1.0 };
        let s = if s.is_finite() { s.clamp(0.0, MAX_SCALE) } else { 1.0 };
        let a = std::array::from_fn(|k| (self.ct[k] - s * self.cx[k]) / self.cc);
        Some((s, a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples of `R = cos·a + s·cos·r + e` at a few directions.
    fn sums_of(a: [f64; 3], s: f64, e: [f64; 3], lambda_prediction_scale: f64) -> TexelSums {
        let mut sums = TexelSums::default();
        for (i, &c) in [0.2, 0.45, 0.6, 0.8, 0.95].iter().enumerate() {
            let r = [0.1 * i as f64, 0.05 * (i * i) as f64, 0.3 - 0.05 * i as f64];
            let radiance: [f64; 3] = std::array::from_fn(|k| c * a[k] + s * c * r[k] + e[k]);
            let t = std::array::from_fn(|k| radiance[k] - e[k]);
            let p = std::array::from_fn(|k| lambda_prediction_scale * radiance[k]);
            sums.add(c, t, r, p);
        }
        sums
    }

    #[test]
    fn the_scale_and_albedo_are_recovered_without_a_ridge() {
        let sums = sums_of([0.3, 0.2, 0.1], 1.7, [0.01, 0.0, 0.02], 1.0);
        let (s, a) = sums.solve(0.0).unwrap();
        assert!((s - 1.7).abs() < 1e-9, "{s}");
        for (got, want) in a.iter().zip([0.3, 0.2, 0.1]) {
            assert!((got - want).abs() < 1e-9, "{a:?}");
        }
    }

    #[test]
    fn the_albedo_prior_is_a_sample_with_no_residual_term() {
        let (p, g) = (0.4, [0.25, 0.15, 0.05]);
        let mut with_prior = sums_of([0.3, 0.2, 0.1], 1.7, [0.01, 0.0, 0.02], 1.0);
        let mut as_sample = with_prior;
        with_prior.add_prior(p, g);
        as_sample.add(p.sqrt(), g.map(|a| p.sqrt() * a), [0.0; 3], [0.0; 3]);
        let ((s1, a1), (s2, a2)) = (with_prior.solve(0.0).unwrap(), as_sample.solve(0.0).unwrap());
        assert!((s1 - s2).abs() < 1e-12, "{s1} {s2}");
        for k in 0..3 {
            assert!((a1[k] - a2[k]).abs() < 1e-12, "{a1:?} {a2:?}");
        }
        // The prior moved the albedo towards g.
        let (_, plain) = sums_of([0.3, 0.2, 0.1], 1.7, [0.01, 0.0, 0.02], 1.0).solve(0.0).unwrap();
        assert!((0..3).all(|k| (a1[k] - g[k]).abs() < (plain[k] - g[k]).abs()), "{a1:?} {plain:?}");
    }

    #[test]
    fn scale_maps_round_trip_and_bad_ones_are_refused_by_name() {
        let grid = Grid::new(3, 2, "test").unwrap();
        let map = ScaleMap { grid, texels: vec![0.0, 0.5, 1.0, 2.0, 3.5, 4.0] };
        let mut file = ModelFile::new("diffuse-base", serde_json::Value::Null);
        map.to_file(&mut file, "residual_scale", "test");
        let back = ScaleMap::from_file(&file, "residual_scale").unwrap();
        assert_eq!((back.grid, back.texels), (map.grid, map.texels));
        let bad = |data: Vec<f32>, shape: &[usize]| {
            let mut f = ModelFile::new("diffuse-base", serde_json::Value::Null);
            f.put_f32("residual_scale", shape, data, "test");
            ScaleMap::from_file(&f, "residual_scale").unwrap_err().to_string()
        };
        let e = bad(vec![1.0, 5.0], &[1, 2, 1]);
        assert!(e.contains("residual_scale") && e.contains("outside [0, 4]"), "{e}");
        assert!(bad(vec![1.0, f32::NAN], &[1, 2, 1]).contains("outside"));
        assert!(bad(vec![-0.5, 1.0], &[1, 2, 1]).contains("outside"));
        assert!(bad(vec![1.0; 6], &[1, 2, 3]).contains("residual_scale"));
        assert!(bad(vec![], &[0, 2, 1]).contains("empty"));
    }

    #[test]
    fn the_ridge_pulls_towards_one_and_the_scale_stays_in_bounds() {
        let sums = sums_of([0.3, 0.2, 0.1], 1.7, [0.0; 3], 1.0);
        let (weak, _) = sums.solve(1e-3).unwrap();
        let (strong, _) = sums.solve(1e3).unwrap();
        assert!(weak > 1.5 && weak < 1.7, "{weak}");
        assert!((strong - 1.0).abs() < 0.01, "{strong}");
        let (high, _) = sums_of([0.3; 3], 9.0, [0.0; 3], 1.0).solve(0.0).unwrap();
        assert_eq!(high, MAX_SCALE);
        let (low, _) = sums_of([0.3; 3], -2.0, [0.0; 3], 1.0).solve(0.0).unwrap();
        assert_eq!(low, 0.0);
        assert!(TexelSums::default().solve(0.01).is_none());
    }
}
