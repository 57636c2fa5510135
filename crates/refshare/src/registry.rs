//! The registry: the one place that dispatches on a model kind — `fit`, `load_model`,
//! `save_model` and the settings of every kind. It reads the table each kind's file adds its
//! entry to (`fitting::KINDS`, by `register_kind!`), so it names no kind; each kind's behaviour
//! lives in its own file (its [`Kind`](crate::fitting::Kind) impl).

pub use crate::fitting::{FitProgress, FitReport, FitSettings, ModelKind, SavedModel};

use crate::fitting::FitContext;
use crate::gpu::{GpuRecipe, GpuRecipeFn};
use crate::model_file::{ModelFile, Provenance};
use crate::samples::{self, SampleSet};
use refshare_capture::Capture;
use refshare_core::{Error, Result};
use serde_json::{Map, Value};
use std::path::Path;

/// The setting names of `kind` (its flags without `--`, `_` for `-`).
pub fn setting_names(kind: ModelKind) -> Vec<String> {
    (kind.entry().ops.setting_names)()
}

/// Whether `settings` fit a model that renders cast shadows
/// ([`Kind::predicts_cast_shadows`](crate::fitting::Kind::predicts_cast_shadows)): the default of
/// [`SampleOptions::cast_shadows`](crate::samples::SampleOptions) for them.
pub fn predicts_cast_shadows(settings: &FitSettings) -> Result<bool> {
    (settings.kind.entry().ops.predicts_cast_shadows)(&settings.params, &predicts_cast_shadows)
}

/// Every setting of `settings.kind`, defaults filled in; an error names a setting the
/// kind does not have or a value of the wrong type.
pub fn resolved_settings(settings: &FitSettings) -> Result<Value> {
    (settings.kind.entry().ops.resolved_settings)(&settings.params)
}

fn gpu_form_of(kind: ModelKind) -> Option<GpuRecipeFn> {
    kind.entry().ops.gpu_form
}

/// Whether models of `kind` have a GPU form ([`Kind::GPU_FORM`](crate::fitting::Kind::GPU_FORM)).
pub fn has_gpu_form(kind: ModelKind) -> bool {
    gpu_form_of(kind).is_some()
}

/// The names of the kinds with a GPU form, comma-separated (for error messages).
pub fn gpu_kind_names() -> String {
    let names: Vec<&str> = ModelKind::all().iter().filter(|&&k| has_gpu_form(k)).map(|k| k.name()).collect();
    names.join(", ")
}

/// The GPU form of a model file as its kind states it ([`crate::gpu`]); `None` for a kind
/// without one. A combinator's parts are asked the same way, and a part without a form is an
/// error naming its kind.
pub fn gpu_recipe(file: &ModelFile) -> Result<Option<GpuRecipe>> {
    let Some(recipe) = gpu_form_of(ModelKind::from_name(&file.kind)?) else { return Ok(None) };
    let sub = |part: &ModelFile| {
        gpu_recipe(part)?.ok_or_else(|| {
            Error::invalid(
                format!("model {}", file.path.display()),
                format!("its part of kind `{}` has no GPU form", part.kind),
            )
        })
    };
    recipe(file, &sub).map(Some)
}

fn to_json(settings: &impl serde::Serialize) -> Result<Value> {
    serde_json::to_value(settings).map_err(|e| Error::invalid("settings", e.to_string()))
}

/// The settings a model file records of a fit (`provenance.settings`): `settings` with every
/// param filled in — the kind's resolved defaults, and where a default is only decided during the
/// fit (null once resolved), the value the fitted model's own metadata holds under `settings`.
pub fn recorded_settings(settings: &FitSettings, fitted: &dyn SavedModel) -> Result<Value> {
    let mut recorded = to_json(settings)?;
    let mut params = resolved_settings(settings)?;
    let meta = fitted.to_file().meta;
    if let (Some(params), Some(used)) =
        (params.as_object_mut(), meta.get("settings").and_then(Value::as_object))
    {
        for (key, value) in params.iter_mut() {
            if value.is_null() {
                if let Some(v) = used.get(key) {
                    *value = v.clone();
                }
            }
        }
    }
    recorded["params"] = params;
    Ok(recorded)
}

/// The params of a `regions` fit from the settings given for it and its regions' kind: the keys
/// of the regions kind itself stay with it, the rest go to each region's model (and are checked
/// against that kind); `labels` is the label-map path, or null to find materials by clustering.
pub fn regions_params(
    given: Map<String, Value>,
    region_model: ModelKind,
    labels: Value,
) -> Result<Map<String, Value>> {
    let own = setting_names(ModelKind::Regions);
    let (mut mine, theirs): (Map<String, Value>, Map<String, Value>) =
        given.into_iter().partition(|(k, _)| own.contains(k));
    resolved_settings(&FitSettings { params: theirs.clone(), ..FitSettings::new(region_model) })?;
    mine.insert("labels".into(), labels);
    mine.insert("region_model".into(), Value::from(region_model.name()));
    mine.insert("region_settings".into(), Value::Object(theirs));
    Ok(mine)
}

/// True when `settings.kind` has a setting called `name` (so that a sweep can set, say,
/// `smoothing` on the kinds that take it).
pub fn accepts(kind: ModelKind, name: &str) -> bool {
    setting_names(kind).iter().any(|n| n == name)
}

/// Fit a model of `settings.kind` to the listed images of `capture`.
pub fn fit(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let start = std::time::Instant::now();
    resolved_settings(settings)?;
    for &i in inputs.iter().filter(|&&i| i < capture.images.len()) {
        refshare_capture::checks::check_input_usable(capture, i)?;
    }
    if let Some(fitted) = (settings.kind.entry().ops.fit_capture)(capture, inputs, settings, progress) {
        return fitted;
    }
    progress(&FitProgress::Stage("extracting samples".into()));
    let samples = samples::extract(capture, inputs, &settings.samples)?;
    let mut report = FitReport { samples: samples.report, ..FitReport::default() };
    let model = fit_samples(&samples, settings, &mut report, progress)?;
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report))
}

/// Fit a model to samples already extracted (the experiments reuse one sample set for many fits).
pub fn fit_samples(
    samples: &SampleSet,
    settings: &FitSettings,
    report: &mut FitReport,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<Box<dyn SavedModel>> {
    let ops = &settings.kind.entry().ops;
    // Refuse, naming --centres, a dense solve that cannot fit in the free memory.
    crate::limits::check_fit_memory_now((ops.dense_centres)(&settings.params)?, samples.len())?;
    let mut ctx = FitContext { seed: settings.seed, report, progress, sub_fit: &fit_samples };
    (ops.fit)(samples, &settings.params, &mut ctx)
}

/// Rebuild a model from a model file, dispatching on its kind.
pub fn model_from_file(file: &ModelFile) -> Result<Box<dyn SavedModel>> {
    let kind = ModelKind::from_name(&file.kind)
        .map_err(|_| Error::format(&file.path, format!("unknown model kind `{}`", file.kind)))?;
    (kind.entry().ops.load)(file, &model_from_file)
}

/// Read a model file and rebuild its model.
pub fn load_model(path: &Path) -> Result<Box<dyn SavedModel>> {
    model_from_file(&ModelFile::load(path)?)
}

/// Save a model with its provenance, atomically.
pub fn save_model(model: &dyn SavedModel, provenance: &Provenance, path: &Path) -> Result<()> {
    let mut file = model.to_file();
    file.provenance = provenance.clone();
    file.save(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regions_model_casts_shadows_as_the_kind_in_its_regions_does() {
        for (region_model, expected) in
            [(ModelKind::DiffuseBase, true), (ModelKind::Hybrid, true), (ModelKind::Spatial, false)]
        {
            let mut regions = FitSettings::new(ModelKind::Regions);
            regions.params = regions_params(Map::new(), region_model, Value::Null).unwrap();
            let own = predicts_cast_shadows(&FitSettings::new(region_model)).unwrap();
            assert_eq!(
                (predicts_cast_shadows(&regions).unwrap(), own),
                (expected, expected),
                "{region_model}"
            );
        }
    }

    #[test]
    fn every_kind_has_settings_that_resolve_to_their_defaults() {
        for &kind in ModelKind::all() {
            let all = resolved_settings(&FitSettings::new(kind)).unwrap();
            let names: Vec<String> = all.as_object().unwrap().keys().cloned().collect();
            assert_eq!(names, setting_names(kind), "{kind}");
        }
    }

    #[test]
    fn a_setting_of_another_kind_is_an_error_naming_the_setting_not_a_flag() {
        let e = resolved_settings(&FitSettings::new(ModelKind::Spatial).with("lobes", 4)).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("setting `lobes`") && text.contains("spatial") && text.contains("centres"),
            "{text}"
        );
        assert!(!text.contains("--"), "the library names settings, not the CLI's flags: {text}");
        let e = resolved_settings(&FitSettings::new(ModelKind::Homogeneous).with("m_xy", 0.3)).unwrap_err();
        assert!(e.to_string().contains("setting `m_xy`"), "{e}");
        let e =
            resolved_settings(&FitSettings::new(ModelKind::Lafortune).with("lobes", "three")).unwrap_err();
        assert!(e.to_string().contains("setting `lobes`"), "{e}");
        assert!(accepts(ModelKind::Albedo, "smoothing") && !accepts(ModelKind::Ward, "smoothing"));
    }
}
