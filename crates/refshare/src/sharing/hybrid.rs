//! The hybrid: a parametric lobe fitted first, reflectance sharing on what it leaves.
//!
//! ```text
//! f_k(x, q) = max(lobe_k(n, l, v) + a_k(x) + r_k(q), 0)
//! ```
//!
//! The lobe (a homogeneous Ward, Cook–Torrance or Lafortune fit, [`crate::baselines`]) gives the
//! highlight a shape that extrapolates: where the peak is clipped in every input photograph, no
//! sample says how bright it is, and an RBF fitted to the unclipped samples flattens it, while a
//! lobe continues its shoulders. A [`DiffuseBaseModel`] is then fitted to the samples minus the
//! lobe, so the per-point albedo, the shared residual and the light-independent term correct
//! what the family cannot express. The sum is clamped at 0, once.
//!
//! | setting | meaning | default |
//! |---|---|---|
//! | `lobe` | the parametric kind: `ward`, `cook-torrance` or `lafortune` | `ward` |
//! | `lobe_settings` | its settings (as `FitSettings::params`) | none |
//! | `base` | the diffuse-base settings of the rest | its one-albedo preset |
//!
//! File: kind `hybrid`; the lobe's tensors under `lobe/`, the rest's under `rest/`; `meta`
//! records both parts' kind and meta.

use super::diffuse_base::{DiffuseBaseModel, DiffuseBaseParams};
use crate::fitting::{
    FitContext, FitProgress, FitReport, FitSettings, Kind, ModelKind, SavedModel, SubLoader,
};
use crate::gpu::{GpuRecipe, GpuRecipeFn, Program, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The settings of the kind `hybrid` (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HybridParams {
    /// The parametric kind of the lobe.
    pub lobe: ModelKind,
    /// Its settings.
    pub lobe_settings: Map<String, Value>,
    /// The rest's settings.
    pub base: DiffuseBaseParams,
}

impl Default for HybridParams {
    fn default() -> Self {
        HybridParams {
            // Ward: chosen for every object held out of the eight DiLiGenT objects by the other
            // seven (docs/RESULTS.md, "The hybrid's default lobe"; scripts/hybrid_lobe_loo.py).
            lobe: ModelKind::Ward,
            lobe_settings: Map::new(),
            base: DiffuseBaseParams::global(),
        }
    }
}

/// Fits the lobe: a sample set and the lobe's settings to a model.
pub type LobeFitter<'a> = dyn FnMut(&SampleSet, &FitSettings) -> Result<Box<dyn SavedModel>> + 'a;

/// `max(lobe + a(x) + r(q), 0)` (module docs).
pub struct HybridModel {
    /// The parametric lobe.
    pub lobe: Box<dyn SavedModel>,
    /// Diffuse base and shared residual of what the lobe leaves.
    pub rest: DiffuseBaseModel,
}

impl HybridModel {
    /// Fit the lobe with `fit_lobe`, then the rest to the samples minus the lobe.
    pub fn fit(
        samples: &SampleSet,
        params: &HybridParams,
        seed: u64,
        fit_lobe: &mut LobeFitter<'_>,
        on_round: &mut dyn FnMut(usize),
    ) -> Result<HybridModel> {
        if !matches!(params.lobe, ModelKind::Ward | ModelKind::CookTorrance | ModelKind::Lafortune) {
            return Err(Error::invalid(
                "lobe",
                format!("`{}` is not a parametric lobe: use ward, cook-torrance or lafortune", params.lobe),
            ));
        }
        let settings = FitSettings {
            params: params.lobe_settings.clone(),
            ..FitSettings::new(params.lobe).seeded(seed)
        };
        let lobe = fit_lobe(samples, &settings)?;
        let mut at_samples = vec![[0.0f32; 3]; samples.len()];
        lobe.eval_batch(&samples.shading_points(), &mut at_samples);
        let mut rest_samples = samples.clone();
        for (v, l) in rest_samples.value.iter_mut().zip(&at_samples) {
            for (c, lc) in v.iter_mut().zip(l) {
                *c -= lc.max(0.0);
            }
        }
        let rest = DiffuseBaseModel::fit(&rest_samples, &params.base.recipe(), seed, on_round)?;
        Ok(HybridModel { lobe, rest })
    }
}

impl Reflectance for HybridModel {
    fn name(&self) -> String {
        format!("hybrid({} + {})", self.lobe.name(), self.rest.name())
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        self.lobe.eval_batch(queries, out);
        let mut rest = vec![[0.0f32; 3]; queries.len()];
        self.rest.eval_unclamped(queries, &mut rest);
        for (o, r) in out.iter_mut().zip(&rest) {
            for (o, r) in o.iter_mut().zip(r) {
                let v = o.max(0.0) + r;
                *o = if v > 0.0 { v } else { 0.0 };
            }
        }
    }

    fn has_ambient(&self) -> bool {
        self.rest.has_ambient()
    }

    fn ambient_at(&self, xy: [f64; 2]) -> [f32; 3] {
        self.rest.ambient_at(xy)
    }

    fn casts_shadows(&self) -> bool {
        self.rest.casts_shadows()
    }
}

/// The `meta` of a hybrid model file: each part's kind and meta.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
struct HybridMeta {
    value: String,
    lobe_kind: String,
    lobe_meta: Value,
    rest_meta: Value,
}

impl SavedModel for HybridModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Hybrid
    }

    fn to_file(&self) -> ModelFile {
        let (lobe, rest) = (self.lobe.to_file(), self.rest.to_file());
        let meta = HybridMeta {
            value: "BRDF_k = max(lobe_k + rest_k, 0), rest = diffuse-base before its clamp".into(),
            lobe_kind: lobe.kind.clone(),
            lobe_meta: lobe.meta.clone(),
            rest_meta: rest.meta.clone(),
        };
        let mut f = ModelFile::with_meta(ModelKind::Hybrid.name(), &meta);
        f.nest("lobe/", lobe);
        f.nest("rest/", rest);
        f
    }
}

/// `max(max(lobe, 0) + (a + rbf), 0)`: the lobe part's lobe and the diffuse-base rest's map and
/// residual, each as its own kind states it.
fn gpu_recipe(file: &ModelFile, sub: SubRecipe<'_>) -> Result<GpuRecipe> {
    let (lobe_file, rest_file) = parts(file)?;
    let bad = |what: &str| Error::format(&file.path, format!("hybrid model: its {what} has no GPU form"));
    let (GpuRecipe::Terms(lobe), GpuRecipe::Terms(rest)) = (sub(&lobe_file)?, sub(&rest_file)?) else {
        return Err(bad("lobe or rest"));
    };
    let lobe = lobe.lobe.ok_or_else(|| bad("lobe"))?;
    Ok(Terms { program: Program::LobePlusRbf, lobe: Some(lobe), ..*rest }.into())
}

/// The kind `hybrid`.
pub struct HybridKind;

crate::fitting::register_kind! {
    /// A parametric lobe fitted first, diffuse-base on what it leaves.
    Hybrid "hybrid" Combinator HybridKind
}

impl Kind for HybridKind {
    const KIND: ModelKind = ModelKind::Hybrid;
    type Settings = HybridParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn predicts_cast_shadows(_: &Self::Settings, _: &dyn Fn(&FitSettings) -> Result<bool>) -> Result<bool> {
        Ok(true) // its diffuse base is shaded with shadow rays
    }

    fn fit(
        samples: &SampleSet,
        params: &HybridParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        let sub_fit = ctx.sub_fit;
        let progress = &mut *ctx.progress;
        let mut lobe_report = FitReport::default();
        progress(&FitProgress::Stage(format!("fitting the {} lobe", params.lobe)));
        let mut fit_lobe =
            |s: &SampleSet, settings: &FitSettings| sub_fit(s, settings, &mut lobe_report, &mut |_| {});
        let m = HybridModel::fit(samples, params, ctx.seed, &mut fit_lobe, &mut |round| {
            progress(&FitProgress::Stage(format!("diffuse-base round {} of the rest", round + 1)))
        })?;
        ctx.report.notes.extend(lobe_report.notes.into_iter().map(|n| format!("lobe: {n}")));
        ctx.report.centres = m.rest.centres();
        Ok(Box::new(m))
    }

    fn load(file: &ModelFile, load_sub: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        let (lobe, rest) = parts(file)?;
        Ok(Box::new(HybridModel { lobe: load_sub(&lobe)?, rest: DiffuseBaseModel::from_file(&rest)? }))
    }
}

/// A hybrid model file's two parts: its lobe's file and its diffuse-base rest's.
pub fn parts(file: &ModelFile) -> Result<(ModelFile, ModelFile)> {
    let meta: HybridMeta = file.meta_as()?;
    let lobe = file.part("lobe/", &meta.lobe_kind, meta.lobe_meta);
    Ok((lobe, file.part("rest/", ModelKind::DiffuseBase.name(), meta.rest_meta)))
}
