//! Per-point Lambertian baseline: an albedo map over surface coordinates.
//!
//! At each surface point (one capture pixel) the albedo is the weighted least-squares fit of
//! `ρ/π` to the point's samples under the radiance residual `(ρ/π − f)·cos θi`, in closed form
//!
//! ```text
//! ρₖ = π · Σ fₖ w² / Σ w²,     w = cos θi,
//! ```
//!
//! per channel. Least squares (not a median) so that Lambertian minimizes the same objective as
//! every other baseline; on a truly Lambertian surface both are exact. A query is answered by the
//! nearest fitted point in `(x, y)` ([`PointMap`]).

use super::data::group_by_pixel;
use super::point_map::PointMap;
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};
use std::f64::consts::PI;

/// A per-point Lambertian model: albedo `ρ` (so `f = ρ/π`) at each fitted surface point.
#[derive(Clone, Debug, PartialEq)]
pub struct LambertianMap {
    points: PointMap,
    albedo: Vec<[f32; 3]>,
}

impl LambertianMap {
    /// From fitted points and their albedos (same length, finite, ≥ 0).
    pub fn from_parts(xy: Vec<[f32; 2]>, albedo: Vec<[f32; 3]>) -> Result<LambertianMap> {
        if xy.len() != albedo.len() {
            return Err(Error::invalid(
                "lambertian model",
                format!("{} points but {} albedos", xy.len(), albedo.len()),
            ));
        }
        if let Some(i) = albedo.iter().position(|a| a.iter().any(|c| !c.is_finite() || *c < 0.0)) {
            return Err(Error::invalid(
                "lambertian model",
                format!("albedo of point {i} is {:?}", albedo[i]),
            ));
        }
        if let Some(i) = xy.iter().position(|p| !p[0].is_finite() || !p[1].is_finite()) {
            return Err(Error::invalid("lambertian model", format!("point {i} is at {:?}", xy[i])));
        }
        Ok(LambertianMap { points: PointMap::new(xy), albedo })
    }

    /// Fits one albedo per surface point (per source pixel) of `samples`.
    pub fn fit(samples: &SampleSet) -> Result<LambertianMap> {
        let groups = group_by_pixel(samples);
        let mut xy = Vec::with_capacity(groups.len());
        let mut albedo = Vec::with_capacity(groups.len());
        for (_, members) in &groups {
            let (mut num, mut den) = ([0.0f64; 3], 0.0f64);
            for &i in members {
                let w = samples.weight[i] as f64;
                let f = samples.value[i];
                if !(w > 0.0 && w.is_finite() && f.iter().all(|c| c.is_finite())) {
                    continue;
                }
                for k in 0..3 {
                    num[k] += f[k] as f64 * w * w;
                }
                den += w * w;
            }
            if den > 0.0 {
                xy.push(samples.xy[members[0]]);
                // Negative values (noise) would make an unphysical albedo: clamp at 0.
                albedo.push(num.map(|n| (PI * n / den).max(0.0) as f32));
            }
        }
        if xy.is_empty() {
            return Err(Error::numerical("lambertian fit", "no usable samples (all weights are 0)"));
        }
        LambertianMap::from_parts(xy, albedo)
    }

    /// The fitted points' surface coordinates.
    pub fn points(&self) -> &[[f32; 2]] {
        self.points.points()
    }

    /// Albedo `ρ` per fitted point.
    pub fn albedo(&self) -> &[[f32; 3]] {
        &self.albedo
    }
}

impl Reflectance for LambertianMap {
    fn name(&self) -> String {
        format!("lambertian({} points)", self.albedo.len())
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = [0.0; 3];
            if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
                continue;
            }
            if let Some(i) = self.points.nearest(q.xy) {
                *o = self.albedo[i].map(|a| a / PI as f32);
            }
        }
    }
}
