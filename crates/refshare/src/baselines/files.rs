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

use super::analytic::{CookTorranceFamily, WardFamily};
use super::lafortune::LafortuneFamily;
use super::lambertian::LambertianMap;
use super::no_sharing::NoSharing;
use super::parametric::{Family, Homogeneous, PerPoint};
use crate::model_file::ModelFile;
use crate::registry::{ModelKind, SavedModel};
use refshare_core::{Error, Result};
use refshare_rbf::Interpolant;
use serde_json::json;

/// A family that knows how to describe itself in a model file.
pub trait StoredFamily: Family + Sized {
    /// The model kind it is saved under.
    fn kind(&self) -> ModelKind;
    /// Family settings for `meta` (lobes, fixed `f0`).
    fn meta(&self) -> serde_json::Value;
    /// The family described by `file.meta`.
    fn from_meta(file: &ModelFile) -> Result<Self>;
}

impl StoredFamily for WardFamily {
    fn kind(&self) -> ModelKind {
        ModelKind::Ward
    }
    fn meta(&self) -> serde_json::Value {
        json!({ "family": "ward", "params": "kd0 kd1 kd2 ks0 ks1 ks2 alpha" })
    }
    fn from_meta(_: &ModelFile) -> Result<Self> {
        Ok(WardFamily)
    }
}

impl StoredFamily for CookTorranceFamily {
    fn kind(&self) -> ModelKind {
        ModelKind::CookTorrance
    }
    fn meta(&self) -> serde_json::Value {
        json!({ "family": "cook-torrance", "f0": self.f0, "params": "kd0 kd1 kd2 ks0 ks1 ks2 m f0" })
    }
    fn from_meta(file: &ModelFile) -> Result<Self> {
        Ok(CookTorranceFamily { f0: file.meta_f64("f0")? })
    }
}

impl StoredFamily for LafortuneFamily {
    fn kind(&self) -> ModelKind {
        ModelKind::Lafortune
    }
    fn meta(&self) -> serde_json::Value {
        json!({ "family": "lafortune", "lobes": self.lobes, "params": "kd0 kd1 kd2, per lobe: cxy cz n rho0 rho1 rho2" })
    }
    fn from_meta(file: &ModelFile) -> Result<Self> {
        let lobes = file.meta_f64("lobes")?;
        if !(lobes >= 1.0 && lobes.fract() == 0.0 && lobes <= 1000.0) {
            return Err(Error::format(
                &file.path,
                format!("meta.lobes must be a positive integer, got {lobes}"),
            ));
        }
        LafortuneFamily::new(lobes as usize)
    }
}

fn with_meta(mut base: serde_json::Value, per_point: bool) -> serde_json::Value {
    base["per_point"] = json!(per_point);
    base["value"] = json!("RGB BRDF (1/sr); 0 below the horizon");
    base
}

/// `points` `[n, 2]` as the per-point models store it.
fn put_points(f: &mut ModelFile, points: &[[f32; 2]]) {
    f.put_f32(
        "points",
        &[points.len(), 2],
        points.as_flattened().to_vec(),
        "surface coordinates (x, y) of each fitted point",
    );
}

fn get_points(f: &ModelFile) -> Result<Vec<[f32; 2]>> {
    let (_, d) = f.get_f32("points", &[None, Some(2)])?;
    Ok(d.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

fn get_flags(f: &ModelFile, n: usize) -> Result<Vec<bool>> {
    let (_, d) = f.get_u8("fallback", &[Some(n)])?;
    Ok(d.into_iter().map(|b| b != 0).collect())
}

/// A bad model in a file → a format error naming the file.
fn in_file(file: &ModelFile, e: Error) -> Error {
    Error::format(&file.path, e.to_string())
}

impl SavedModel for LambertianMap {
    fn kind(&self) -> ModelKind {
        ModelKind::Lambertian
    }
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::new(ModelKind::Lambertian.name(), json!({ "value": "f = albedo / pi" }));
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

impl<F: StoredFamily> SavedModel for Homogeneous<F> {
    fn kind(&self) -> ModelKind {
        self.family.kind()
    }
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::new(self.family.kind().name(), with_meta(self.family.meta(), false));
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
        let mut f = ModelFile::new(self.family.kind().name(), with_meta(self.family.meta(), true));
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

impl SavedModel for NoSharing {
    fn kind(&self) -> ModelKind {
        ModelKind::NoSharing
    }
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::new(
            ModelKind::NoSharing.name(),
            json!({ "m_w": self.m_w(), "metric": [1.0, 1.0, self.m_w()], "value": "RGB BRDF (1/sr), clamped at 0" }),
        );
        put_points(&mut f, self.points());
        let n = self.interpolants().len();
        let mut offsets = vec![0u32];
        let (mut centres, mut lambda, mut poly) = (Vec::new(), Vec::new(), Vec::new());
        for r in self.interpolants() {
            centres.extend_from_slice(r.centres());
            lambda.extend_from_slice(r.lambda());
            poly.extend_from_slice(r.poly());
            offsets.push((centres.len() / 3) as u32);
        }
        let m = centres.len() / 3;
        f.put_u32("offsets", &[n + 1], offsets, "point i's centres are rows offsets[i]..offsets[i+1]");
        f.put_f64("centres", &[m, 3], centres, "RBF centres (u, v, w), all points concatenated");
        f.put_f64("lambda", &[m, 3], lambda, "RBF weights per centre, RGB");
        f.put_f64("poly", &[n, 4, 3], poly, "per point: constant row, then one row per u, v, w; RGB");
        let flags = self.fallback().iter().map(|&b| b as u8).collect();
        f.put_u8("fallback", &[n], flags, "1 where the point had too few samples: constant (Lambertian) fit");
        f
    }
}

fn homogeneous_from_file<F: StoredFamily>(file: &ModelFile) -> Result<Box<dyn SavedModel>>
where
    Homogeneous<F>: SavedModel,
    PerPoint<F>: SavedModel,
{
    let family = F::from_meta(file)?;
    let per_point = file.meta.get("per_point").and_then(|v| v.as_bool()).unwrap_or(false);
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

/// Rebuilds a baseline model from its file; `None` when the kind is not a baseline.
pub fn from_file(file: &ModelFile) -> Result<Option<Box<dyn SavedModel>>> {
    let kind = ModelKind::from_name(&file.kind).map_err(|e| in_file(file, e))?;
    Ok(Some(match kind {
        ModelKind::Lambertian => {
            let points = get_points(file)?;
            let (_, a) = file.get_f32("albedo", &[Some(points.len()), Some(3)])?;
            let albedo = a.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            Box::new(LambertianMap::from_parts(points, albedo).map_err(|e| in_file(file, e))?)
        }
        ModelKind::Ward => homogeneous_from_file::<WardFamily>(file)?,
        ModelKind::CookTorrance => homogeneous_from_file::<CookTorranceFamily>(file)?,
        ModelKind::Lafortune => homogeneous_from_file::<LafortuneFamily>(file)?,
        ModelKind::NoSharing => Box::new(no_sharing_from_file(file)?),
        _ => return Ok(None),
    }))
}

fn no_sharing_from_file(file: &ModelFile) -> Result<NoSharing> {
    let m_w = file.meta_f64("m_w")?;
    let points = get_points(file)?;
    let n = points.len();
    let (_, offsets) = file.get_u32("offsets", &[Some(n + 1)])?;
    let (_, centres) = file.get_f64("centres", &[None, Some(3)])?;
    let (_, lambda) = file.get_f64("lambda", &[Some(centres.len() / 3), Some(3)])?;
    let (_, poly) = file.get_f64("poly", &[Some(n), Some(4), Some(3)])?;
    let m = centres.len() / 3;
    let ok = offsets[0] == 0 && offsets.windows(2).all(|w| w[0] <= w[1]) && offsets[n] as usize == m;
    if !ok {
        return Err(Error::format(
            &file.path,
            format!("tensor `offsets` is not a non-decreasing 0..{m} partition"),
        ));
    }
    let metric = vec![1.0, 1.0, m_w];
    let mut interpolants = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
        let r = Interpolant::from_parts(
            3,
            3,
            metric.clone(),
            centres[3 * a..3 * b].to_vec(),
            lambda[3 * a..3 * b].to_vec(),
            poly[12 * i..12 * (i + 1)].to_vec(),
        )
        .map_err(|e| Error::format(&file.path, format!("no-sharing point {i}: {e}")))?;
        interpolants.push(r);
    }
    let fallback = get_flags(file, n)?;
    NoSharing::from_parts(points, interpolants, fallback, m_w).map_err(|e| in_file(file, e))
}
