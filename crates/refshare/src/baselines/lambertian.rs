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
use super::files::{get_points, in_file, put_points};
use super::parametric::CostReport;
use super::point_map::PointMap;
use super::{check_samples, model_cost, record_cost};
use crate::fitting::{FitContext, FitProgress, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{Factor, GpuRecipe, GpuRecipeFn, Program, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};
use serde::{Deserialize, Serialize};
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

impl SavedModel for LambertianMap {
    fn kind(&self) -> ModelKind {
        ModelKind::Lambertian
    }
    /// Tensors `points` f32 `[n, 2]` (surface `(x, y)`) and `albedo` f32 `[n, 3]` (`f = ρ/π`).
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::with_meta(ModelKind::Lambertian.name(), &LambertianMeta::default());
        put_points(&mut f, self.points());
        f.put_f32(
            "albedo",
            &[self.albedo().len(), 3],
            self.albedo().as_flattened().to_vec(),
            "albedo rho per point, RGB",
        );
        f
    }
}

/// The `meta` of a Lambertian model file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
struct LambertianMeta {
    value: String,
}

impl Default for LambertianMeta {
    fn default() -> Self {
        LambertianMeta { value: "f = albedo / pi".into() }
    }
}

/// The settings of the kind `lambertian`: none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LambertianParams {}

/// `ρ/π` of the nearest fitted point (in tensor `points`), asked of the model itself.
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    let factor = Some(Factor::NearestPoint { file: file.clone() });
    Ok(Terms { factor, ..Terms::new(Program::PerPixel) }.into())
}

/// The kind `lambertian`.
pub struct LambertianKind;

crate::fitting::register_kind! {
    /// Baseline: per-point Lambertian albedo.
    Lambertian "lambertian" Baseline LambertianKind
}

impl Kind for LambertianKind {
    const KIND: ModelKind = ModelKind::Lambertian;
    type Settings = LambertianParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn fit(
        samples: &SampleSet,
        _: &LambertianParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        check_samples(samples, "lambertian")?;
        (ctx.progress)(&FitProgress::Stage("fitting lambertian".into()));
        let m = LambertianMap::fit(samples)?;
        let notes = vec![format!("{} points", m.albedo().len())];
        record_cost(ctx, CostReport::from_cost(model_cost(&m, samples), samples.len(), notes));
        Ok(Box::new(m))
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        let _: LambertianMeta = file.meta_as()?;
        let points = get_points(file)?;
        let (_, a) = file.get_f32("albedo", &[Some(points.len()), Some(3)])?;
        let albedo = a.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Ok(Box::new(LambertianMap::from_parts(points, albedo).map_err(|e| in_file(file, e))?))
    }
}
