//! The albedo-modulated model: `f_k(x, θ) = a_k(x) · d_k(x, θ)`, a per-point albedo map times a
//! smooth spatial RBF (docs/method.md §1, "Texture and colour").
//!
//! Rapid spatial change (texture) goes into the albedo; the RBF then only has to share the smooth
//! remainder, which it does far better than raw textured values.
//!
//! | parameter | meaning |
//! |---|---|
//! | `a_k(x)` | per texel and channel: the **median over the point's samples of `π · f_k`**, i.e. the Lambertian albedo each sample implies; the median ignores the few samples a highlight lifts. Texels without samples get the median over all texels. Floored at 1e-3 × that median (and 1e-8) so `f / a` stays finite |
//! | `d_k(x, θ)` | 5-D spatial RBF (3 channels, shared centres) fitted to `f_k / a_k(x)` with weight `cos θi · mean_k a_k(x)`, so the greedy residual is still a radiance residual |
//!
//! For a Lambertian surface `d ≡ 1/π`, which the RBF's polynomial reproduces exactly: a textured
//! Lambertian object is modelled without error. Without a diffuse/specular split the albedo also
//! scales the specular part, which hurts metals (docs/protocol.md pitfalls): choose by validation.

use super::shared::{clamp_brdf, Domain, RbfMeta, RbfPart, RbfSettings, SpatialParams};
use super::GreedyRound;
use crate::fitting::{FitContext, FitProgress, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{Factor, GpuRecipe, GpuRecipeFn, Program, StoredRbf, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use crate::stats::median;
use crate::texture::{Grid, TexelMap};
use refshare_core::{Error, Reflectance, Result, ShadingPoint};

/// A per-texel RGB map over surface coordinates (the convention of [`crate::texture`]).
pub type AlbedoMap = TexelMap<[f32; 3]>;

impl TexelMap<[f32; 3]> {
    /// Per-texel, per-channel median of `value(i)` over the samples `i` that fall in each texel
    /// of the samples' grid;
    /// texels without samples get the median over filled texels. Returns the map and, per sample,
    /// its texel index.
    pub fn median_of_samples(
        samples: &SampleSet,
        value: impl Fn(usize) -> [f32; 3],
    ) -> Result<(AlbedoMap, Vec<u32>)> {
        let grid = Grid::new(samples.grid.width, samples.grid.height, "albedo map")?;
        let (width, height) = (grid.width, grid.height);
        let mut map = AlbedoMap::filled(grid, [0.0; 3]);
        let texel: Vec<u32> =
            samples.xy.iter().map(|xy| grid.texel_of([xy[0] as f64, xy[1] as f64]) as u32).collect();
        // Group sample indices by texel (counting sort keeps it O(n) and deterministic).
        let mut start = vec![0usize; width * height + 1];
        for &t in &texel {
            start[t as usize + 1] += 1;
        }
        for i in 0..width * height {
            start[i + 1] += start[i];
        }
        let mut order = vec![0usize; samples.len()];
        let mut fill = start.clone();
        for (i, &t) in texel.iter().enumerate() {
            order[fill[t as usize]] = i;
            fill[t as usize] += 1;
        }
        let mut filled = vec![false; width * height];
        let mut scratch: Vec<f32> = Vec::new();
        for t in 0..width * height {
            let members = &order[start[t]..start[t + 1]];
            if members.is_empty() {
                continue;
            }
            filled[t] = true;
            let vals: Vec<[f32; 3]> = members.iter().map(|&i| value(i)).collect();
            for k in 0..3 {
                scratch.clear();
                scratch.extend(vals.iter().map(|v| v[k]));
                map.texels[t][k] = median(&mut scratch);
            }
        }
        let mut global = [0.0f32; 3];
        for (k, g) in global.iter_mut().enumerate() {
            scratch.clear();
            scratch.extend((0..width * height).filter(|&t| filled[t]).map(|t| map.texels[t][k]));
            if scratch.is_empty() {
                return Err(Error::numerical("albedo map", "no sample falls inside the map"));
            }
            *g = median(&mut scratch);
        }
        for t in (0..width * height).filter(|&t| !filled[t]) {
            map.texels[t] = global;
        }
        Ok((map, texel))
    }

    /// Median over texels per channel.
    pub fn global_median(&self) -> [f32; 3] {
        let mut out = [0.0; 3];
        let mut s = Vec::with_capacity(self.texels.len());
        for (k, o) in out.iter_mut().enumerate() {
            s.clear();
            s.extend(self.texels.iter().map(|t| t[k]));
            *o = median(&mut s);
        }
        out
    }

    /// Store as an f32 tensor `[height, width, 3]`.
    pub fn to_file(&self, file: &mut ModelFile, name: &str, meaning: &str) {
        let Grid { width, height } = self.grid;
        file.put_f32(name, &[height, width, 3], self.texels.as_flattened().to_vec(), meaning);
    }

    /// Read what [`AlbedoMap::to_file`] wrote.
    pub fn from_file(file: &ModelFile, name: &str) -> Result<AlbedoMap> {
        let (shape, data) = file.get_f32(name, &[None, None, Some(3)])?;
        if shape[0] == 0 || shape[1] == 0 {
            return Err(Error::format(&file.path, format!("tensor `{name}` is an empty map")));
        }
        let texels = data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Ok(AlbedoMap { grid: Grid { width: shape[1], height: shape[0] }, texels })
    }
}

/// `f_k = a_k(x) · d_k(x, θ)`: an albedo map times a smooth 5-D RBF.
pub struct AlbedoModel {
    /// Per-texel albedo `a_k(x)` (a Lambertian-equivalent albedo, `π · f` units).
    pub albedo: AlbedoMap,
    /// The smooth factor `d_k(x, θ)` (3 channels).
    pub rbf: RbfPart,
    /// The settings it was fitted with.
    pub settings: RbfSettings,
}

impl AlbedoModel {
    /// Fit to the samples. The albedo map has a texel per pixel of the samples' grid.
    pub fn fit(
        samples: &SampleSet,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&GreedyRound),
    ) -> Result<(AlbedoModel, Vec<GreedyRound>)> {
        let pi = std::f32::consts::PI;
        let (mut albedo, texel) =
            AlbedoMap::median_of_samples(samples, |i| samples.value[i].map(|f| pi * f))?;
        let g = albedo.global_median();
        for t in albedo.texels.iter_mut() {
            for (a, g) in t.iter_mut().zip(&g) {
                *a = a.max(g * 1e-3).max(1e-8);
            }
        }
        let mut values = Vec::with_capacity(samples.len() * 3);
        let mut weights = Vec::with_capacity(samples.len());
        for ((&t, f), &w) in texel.iter().zip(&samples.value).zip(&samples.weight) {
            let a = albedo.texels[t as usize];
            values.extend(f.iter().zip(&a).map(|(&f, &a)| f as f64 / a as f64));
            weights.push(w as f64 * (a[0] + a[1] + a[2]) as f64 / 3.0);
        }
        let (rbf, rounds) =
            RbfPart::fit("albedo fit", Domain::Spatial, samples, &values, 3, &weights, settings, on_round)?;
        Ok((AlbedoModel { albedo, rbf, settings: settings.clone() }, rounds))
    }

    /// Number of centres.
    pub fn centres(&self) -> usize {
        self.rbf.interpolant.len()
    }

    /// The model file: kind `albedo`, tensors `albedo [H, W, 3]` and `rbf.*`.
    pub fn to_file(&self) -> ModelFile {
        let value = "BRDF_k = albedo_k(x) * rbf_k(x, y, u, v, w), clamped at 0";
        let meta = RbfMeta {
            channels: Some(3),
            ..RbfMeta::new(
                Domain::Spatial,
                self.rbf.interpolant.metric(),
                &self.settings,
                self.centres(),
                value,
            )
        };
        let mut f = ModelFile::with_meta("albedo", &meta);
        self.albedo.to_file(
            &mut f,
            "albedo",
            "per-texel albedo a_k (median of pi*f over the texel's samples), row 0 at y = 1, nearest-texel lookup",
        );
        self.rbf.to_file(&mut f, "rbf.");
        f
    }

    /// Read a model file written by [`AlbedoModel::to_file`].
    pub fn from_file(file: &ModelFile) -> Result<AlbedoModel> {
        let meta: RbfMeta = file.meta_as()?;
        let albedo = AlbedoMap::from_file(file, "albedo")?;
        let rbf = RbfPart::from_file(file, "rbf.", Domain::Spatial, 3)?;
        let settings = RbfSettings::from_meta(&meta, rbf.interpolant.len());
        Ok(AlbedoModel { albedo, rbf, settings })
    }
}

impl SavedModel for AlbedoModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Albedo
    }
    fn to_file(&self) -> ModelFile {
        AlbedoModel::to_file(self)
    }
}

/// The kind `albedo`.
pub struct AlbedoKind;

crate::fitting::register_kind! {
    /// An albedo map times a smooth spatial RBF.
    Albedo "albedo" Sharing AlbedoKind
}

impl Kind for AlbedoKind {
    const KIND: ModelKind = ModelKind::Albedo;
    type Settings = SpatialParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn dense_centres(settings: &SpatialParams) -> usize {
        settings.centres
    }
    fn fit(
        samples: &SampleSet,
        settings: &SpatialParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let progress = &mut *ctx.progress;
        let (m, rounds) = AlbedoModel::fit(samples, &settings.rbf(ctx.seed), &mut |r| {
            progress(&FitProgress::round("rbf", r))
        })?;
        ctx.report.set_rounds(rounds, m.centres());
        Ok(Box::new(m))
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(AlbedoModel::from_file(file)?))
    }
}

/// `max(A · rbf, 0)`: the albedo map `albedo` times the RBF under `rbf.`.
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    Ok(Terms {
        rbf: Some(StoredRbf::new(file, "rbf.", 3)),
        factor: Some(Factor::map(file, "albedo", 1.0)),
        ..Terms::new(Program::TimesRbf)
    }
    .into())
}

impl Reflectance for AlbedoModel {
    fn name(&self) -> String {
        format!(
            "rbf-albedo({} centres, {}x{} albedo)",
            self.centres(),
            self.albedo.grid.width,
            self.albedo.grid.height
        )
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        self.rbf.eval_points(queries, out.as_flattened_mut());
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            let a = self.albedo.lookup(q.xy);
            for (o, a) in o.iter_mut().zip(&a) {
                *o = clamp_brdf(*o * a);
            }
        }
    }
}
