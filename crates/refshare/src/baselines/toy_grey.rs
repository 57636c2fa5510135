//! TOY (reverted): one Lambertian albedo for the whole surface, to count the places a new kind
//! with a viewer form touches.

use crate::fitting::{FitContext, Kind, ModelKind, SavedModel, SubLoader};
use crate::gpu::{Factor, GpuRecipe, GpuRecipeFn, Program, SubRecipe, Terms};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::{Reflectance, Result, ShadingPoint};
use serde::{Deserialize, Serialize};

/// One albedo everywhere.
#[derive(Clone, Debug)]
pub struct Grey {
    albedo: [f32; 3],
}

impl Reflectance for Grey {
    fn name(&self) -> String {
        "grey".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            let lit = q.n.dot(q.l) > 0.0 && q.n.dot(q.v) > 0.0;
            *o = if lit { self.albedo.map(|a| a * std::f32::consts::FRAC_1_PI) } else { [0.0; 3] };
        }
    }
}

impl SavedModel for Grey {
    fn kind(&self) -> ModelKind {
        ModelKind::Grey
    }
    fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::new("grey", serde_json::json!({}));
        f.put_f32("albedo", &[1, 1, 3], self.albedo.to_vec(), "one albedo, as a 1x1 map");
        f
    }
}

/// No settings.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GreyParams {}

/// `ρ/π`: the 1×1 albedo map divided by π.
fn gpu_recipe(file: &ModelFile, _: SubRecipe<'_>) -> Result<GpuRecipe> {
    let factor = Some(Factor::map(file, "albedo", std::f32::consts::FRAC_1_PI));
    Ok(Terms { factor, ..Terms::new(Program::PerPixel) }.into())
}

/// The kind `grey`.
pub struct GreyKind;

crate::fitting::register_kind! {
    /// TOY: one albedo everywhere.
    Grey "grey" Baseline GreyKind
}

impl Kind for GreyKind {
    const KIND: ModelKind = ModelKind::Grey;
    type Settings = GreyParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(gpu_recipe);

    fn fit(samples: &SampleSet, _: &GreyParams, _: &mut FitContext<'_>) -> Result<Box<dyn SavedModel>> {
        let (mut sum, mut n) = ([0.0f64; 3], 0.0f64);
        for v in &samples.value {
            (0..3).for_each(|k| sum[k] += v[k] as f64 * std::f64::consts::PI);
            n += 1.0;
        }
        Ok(Box::new(Grey { albedo: sum.map(|s| (s / n.max(1.0)) as f32) }))
    }
    fn load(file: &ModelFile, _: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        let (_, a) = file.get_f32("albedo", &[Some(1), Some(1), Some(3)])?;
        Ok(Box::new(Grey { albedo: [a[0], a[1], a[2]] }))
    }
}
