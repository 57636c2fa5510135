//! Model files of the baselines (see `docs/model-format.md` for the container).
//!
//! | kind | `meta` | tensors |
//! |---|---|---|
//! | `lambertian` | — | `points` f32 `[n, 2]` surface `(x, y)`; `albedo` f32 `[n, 3]` (`f = ρ/π`) |
//! | `ward`, `cook-torrance`, `lafortune` (homogeneous) | `family`, `per_point: false`, `lobes`, `f0` | `params` f64 `[P]` |
//! | the same, per point | `per_point: true` | `points` `[n, 2]`; `params` f64 `[n, P]`; `fallback` u8 `[n]` (1: homogeneous fit) |
//! | `no-sharing` | `m_w` | `points` `[n, 2]`; `offsets` u32 `[n + 1]`; `centres` f64 `[m, 3]` `(u, v, w)`; `lambda` f64 `[m, 3]`; `poly` f64 `[n, 4, 3]`; `fallback` u8 `[n]` |
//!
//! Natural parameter layouts `P`: Ward `kd₀ kd₁ kd₂ ks₀ ks₁ ks₂ α` (7); Cook–Torrance the same then
//! `m f0` (8); Lafortune `kd₀ kd₁ kd₂`, then per lobe `cxy cz n ρ₀ ρ₁ ρ₂` (3 + 6N).
//! No-sharing: point `i`'s centres are rows `offsets[i]..offsets[i+1]`; its value is
//! `poly[i,0] + Σⱼ poly[i,1+j]·qⱼ + Σ λ ‖diag(1, 1, m_w)(q − centre)‖`, clamped at 0.

use super::parametric::{Family, Homogeneous, PerPoint};
use crate::fitting::{ModelKind, SavedModel};
use crate::gpu::{GpuRecipe, LobeFamily, LobePart, Program, Terms};
use crate::model_file::ModelFile;
use refshare_core::{Error, Result};
use serde::{Deserialize, Serialize};

/// The `meta` of a Ward, Cook–Torrance or Lafortune model file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ParametricMeta {
    /// The family (`ward`, `cook-torrance`, `lafortune`).
    pub family: String,
    /// One parameter set per point (`points`, `params [n, P]`, `fallback`) or one in all.
    pub per_point: bool,
    /// The natural parameter layout `P`.
    pub params: String,
    /// Lafortune: the number of lobes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lobes: Option<usize>,
    /// Cook–Torrance: the fixed Fresnel reflectance at normal incidence.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f0: Option<f64>,
    /// How the value is formed.
    pub value: String,
}

/// A family that knows how to describe itself in a model file.
pub trait StoredFamily: Family + Sized {
    /// The model kind it is saved under.
    fn kind(&self) -> ModelKind;
    /// Its `meta` (family, layout, lobes, fixed `f0`); `per_point` and `value` are filled in by
    /// the caller.
    fn meta(&self) -> ParametricMeta;
    /// The family described by `meta` (errors name the file).
    fn from_meta(meta: &ParametricMeta, file: &ModelFile) -> Result<Self>;
}

/// The GPU form of a parametric model file of `family`: `max(lobe, 0)`, one parameter set or one
/// per fitted point as its metadata says.
pub(crate) fn lobe_recipe(file: &ModelFile, family: LobeFamily) -> Result<GpuRecipe> {
    let meta: ParametricMeta = file.meta_as()?;
    let lobe = LobePart { file: file.clone(), family, per_point: meta.per_point };
    Ok(Terms { lobe: Some(lobe), ..Terms::new(Program::Lobe) }.into())
}

fn with_meta(family: ParametricMeta, per_point: bool) -> ParametricMeta {
    ParametricMeta { per_point, value: "RGB BRDF (1/sr); 0 below the horizon".into(), ..family }
}

/// `points` `[n, 2]` as the per-point models store it.
pub(crate) fn put_points(f: &mut ModelFile, points: &[[f32; 2]]) {
    f.put_f32(
        "points",
        &[points.len(), 2],
        points.as_flattened().to_vec(),
        "surface coordinates (x, y) of each fitted point",
    );
}

/// The fitted points' surface coordinates of a per-point model file.
pub fn get_points(f: &ModelFile) -> Result<Vec<[f32; 2]>> {
    let (_, d) = f.get_f32("points", &[None, Some(2)])?;
    Ok(d.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

pub(crate) fn get_flags(f: &ModelFile, n: usize) -> Result<Vec<bool>> {
    let (_, d) = f.get_u8("fallback", &[Some(n)])?;
    Ok(d.into_iter().map(|b| b != 0).collect())
}

/// A bad model in a file → a format error naming the file.
pub(crate) fn in_file(file: &ModelFile, e: Error) -> Error {
    Error::format(&file.path, e.to_string())
}

impl<F: StoredFamily> SavedModel for Homogeneous<F> {
    fn kind(&self) -> ModelKind {
        self.family.kind()
    }
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::with_meta(self.family.kind().name(), &with_meta(self.family.meta(), false));
        let p = self.family.natural(&self.model);
        f.put_f64("params", &[p.len()], p, "natural parameters, layout in meta.params");
        f
    }
}

impl<F: StoredFamily> SavedModel for PerPoint<F> {
    fn kind(&self) -> ModelKind {
        self.family.kind()
    }
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::with_meta(self.family.kind().name(), &with_meta(self.family.meta(), true));
        put_points(&mut f, self.points());
        let n = self.models().len();
        let params: Vec<f64> = self.models().iter().flat_map(|m| self.family.natural(m)).collect();
        f.put_f64(
            "params",
            &[n, self.family.natural_len()],
            params,
            "natural parameters per point, layout in meta.params",
        );
        let flags = self.fallback().iter().map(|&b| b as u8).collect();
        f.put_u8(
            "fallback",
            &[n],
            flags,
            "1 where the point had too few samples and uses the homogeneous fit",
        );
        f
    }
}

/// Rebuild a Ward, Cook–Torrance or Lafortune model (homogeneous or per point) from its file.
pub fn parametric_from_file<F: StoredFamily>(file: &ModelFile) -> Result<Box<dyn SavedModel>> {
    let meta: ParametricMeta = file.meta_as()?;
    let family = F::from_meta(&meta, file)?;
    let per_point = meta.per_point;
    let len = family.natural_len();
    if per_point {
        let points = get_points(file)?;
        let n = points.len();
        let (_, p) = file.get_f64("params", &[Some(n), Some(len)])?;
        let models: Vec<F::Model> = p
            .chunks_exact(len)
            .map(|c| family.model_from_natural(c))
            .collect::<Result<_>>()
            .map_err(|e| in_file(file, e))?;
        let fallback = get_flags(file, n)?;
        Ok(Box::new(PerPoint::from_parts(family, points, models, fallback).map_err(|e| in_file(file, e))?))
    } else {
        let (_, p) = file.get_f64("params", &[Some(len)])?;
        let model = family.model_from_natural(&p).map_err(|e| in_file(file, e))?;
        Ok(Box::new(Homogeneous { family, model }))
    }
}
