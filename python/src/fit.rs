//! `refshare.fit`: a model of any kind (or `auto`) from a capture's input images, with the same
//! settings, input choice and provenance as `refshare fit`.

use crate::capture::PyCapture;
use crate::model::PyModel;
use crate::views::PyViews;
use crate::{invalid, to_py};
use pyo3::prelude::*;
use refshare::model_file::Provenance;
use refshare::registry::{self, FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use refshare::scene::Scene;
use serde_json::{json, Map, Value};
use std::sync::Arc;

/// Fit settings of `kind` from the keyword settings, by the library's rule
/// ([`refshare::policy::fit_settings`]; `region_model` and `labels` are `regions`' own keywords).
fn settings_of(kind: ModelKind, mut given: Map<String, Value>, seed: u64) -> PyResult<FitSettings> {
    let region_model = match given.remove("region_model") {
        Some(Value::String(name)) => Some(ModelKind::from_name(&name).map_err(to_py)?),
        Some(other) => return Err(invalid("region_model", format!("{other} is not a kind name"))),
        None => None,
    };
    let labels = match given.remove("labels") {
        Some(Value::String(path)) => Some(path),
        Some(Value::Null) | None => None,
        Some(other) => return Err(invalid("labels", format!("{other} is not a path"))),
    };
    refshare::policy::fit_settings(kind, given, region_model, labels, seed).map_err(to_py)
}

/// A progress event as the dict handed to Python's callback.
fn event_json(p: &FitProgress) -> Value {
    match p {
        FitProgress::Stage(s) => json!({ "stage": s }),
        FitProgress::Round { part, round, centres, weighted_rms, max_abs } => {
            json!({ "part": part, "round": round, "centres": centres, "weighted_rms": weighted_rms, "max_abs": max_abs })
        }
        FitProgress::Iteration { iteration, cost } => json!({ "iteration": iteration, "cost": cost }),
    }
}

/// The fit report as JSON (the numbers `refshare fit` prints).
fn report_json(r: &FitReport, auto: Option<Vec<String>>) -> Value {
    json!({
        "samples": r.samples, "centres": r.centres, "rounds": r.rounds.len(), "seconds": r.seconds,
        "weighted_rms": r.weighted_rms, "final_cost": r.final_cost, "notes": r.notes, "auto": auto,
    })
}

/// The settings the keywords ask for, and whether `model` is `auto` (which takes none).
fn requested(
    model: &str,
    settings_json: &str,
    seed: u64,
    cast_shadows: Option<bool>,
) -> PyResult<(bool, FitSettings)> {
    let given: Map<String, Value> =
        serde_json::from_str(settings_json).map_err(|e| invalid("settings", e))?;
    let auto = model.eq_ignore_ascii_case("auto");
    if auto && (!given.is_empty() || cast_shadows.is_some()) {
        let keys: Vec<&String> = given.keys().collect();
        return Err(invalid("settings", format!("{keys:?}: model=\"auto\" chooses its own settings; name a kind (model=\"diffuse-base\", ...) to set them")));
    }
    let kind = if auto { ModelKind::DiffuseBase } else { ModelKind::from_name(model).map_err(to_py)? };
    Ok((auto, settings_of(kind, given, seed)?))
}

/// What a fit gives back: the model, its report (JSON), the settings it used, `auto`'s record.
type Fitted = (Box<dyn SavedModel>, Value, FitSettings, Option<Value>);

/// Run `work` without the GIL, calling `progress(json_text)` with it held between stretches of
/// work; an exception raised by the callback is raised once the work returns.
fn with_progress(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&mut dyn FnMut(&FitProgress)) -> refshare::Result<Fitted> + Send,
) -> PyResult<Fitted> {
    let mut callback_error: Option<PyErr> = None;
    let mut on_progress = |p: &FitProgress| {
        if let (Some(cb), None) = (&progress, &callback_error) {
            let text = event_json(p).to_string();
            callback_error = Python::attach(|py| cb.call1(py, (text,)).err());
        }
    };
    let result = py.detach(|| work(&mut on_progress));
    if let Some(e) = callback_error {
        return Err(e);
    }
    result.map_err(to_py)
}

/// The model of a finished fit, with the provenance `refshare fit` writes.
fn model_of(
    fitted: Fitted,
    source: &std::path::Path,
    names: Vec<String>,
    size: Option<(usize, usize)>,
) -> PyResult<PyModel> {
    let (fitted, report, settings, auto_record) = fitted;
    let recorded = registry::recorded_settings(&settings, fitted.as_ref()).map_err(to_py)?;
    let mut provenance = Provenance::now(source.display().to_string(), names, recorded, settings.seed);
    if let Some((w, h)) = size {
        provenance = provenance.of_size(w, h);
    }
    if let Some(record) = auto_record {
        provenance = provenance.with_auto(record);
    }
    Ok(PyModel { inner: Arc::from(fitted), provenance, report: Some(report.to_string()) })
}

/// Fit to a `Capture` or a `Views`, as `refshare fit` does (the library's [`Scene`]: its input
/// choice, its settings on a mesh, its candidates for `auto`); `settings_json` is a JSON object
/// of the kind's settings; `progress(json_text)` is called with the GIL held, between stretches
/// of work that run without it. An exception raised by it is raised once the fit returns.
#[pyfunction]
#[pyo3(signature = (capture, model, inputs, k, seed, cast_shadows, settings_json, progress))]
#[allow(clippy::too_many_arguments)] // the Python signature, one argument per keyword
pub fn fit(
    py: Python<'_>,
    capture: &Bound<'_, PyAny>,
    model: &str,
    inputs: Option<Vec<String>>,
    k: Option<usize>,
    seed: u64,
    cast_shadows: Option<bool>,
    settings_json: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyModel> {
    let scene = scene_of(capture)?;
    let (auto, given) = requested(model, settings_json, seed, cast_shadows)?;
    let chosen = scene.choose_inputs(inputs.as_deref(), k, seed).map_err(to_py)?;
    let settings = scene.fit_settings(&given, cast_shadows).map_err(to_py)?;
    let fitted = with_progress(py, progress, |on_progress| {
        if auto {
            let (model, report, table) = scene.fit_auto(&chosen, seed, on_progress)?;
            let (lines, record) = (table.lines(), table.record());
            Ok((model, report_json(&report, Some(lines)), table.settings, Some(record)))
        } else {
            scene
                .fit(&chosen, &settings, on_progress)
                .map(|(m, r)| (m, report_json(&r, None), settings, None))
        }
    })?;
    let names = chosen.iter().map(|&at| scene.image_name(at).to_string()).collect();
    model_of(fitted, scene.source(), names, scene.capture_size())
}

/// The library's scene of a `Capture` or a `Views` (sharing its data, no copy).
fn scene_of(capture: &Bound<'_, PyAny>) -> PyResult<Scene> {
    if let Ok(one) = capture.extract::<PyRef<'_, PyCapture>>() {
        return Ok(Scene::OneView(Arc::clone(&one.inner)));
    }
    if let Ok(views) = capture.extract::<PyRef<'_, PyViews>>() {
        return Ok(Scene::Views(Arc::clone(&views.inner)));
    }
    Err(invalid("capture", "expected a Capture or a Views"))
}
