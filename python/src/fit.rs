//! `refshare.fit`: a model of any kind (or `auto`) from a capture's input images, with the same
//! settings, input choice and provenance as `refshare fit`.

use crate::capture::PyCapture;
use crate::model::PyModel;
use crate::views::PyViews;
use crate::{invalid, to_py};
use pyo3::prelude::*;
use refshare::model_file::Provenance;
use refshare::registry::{self, FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use serde_json::{json, Map, Value};
use std::sync::Arc;

/// Fit settings of `kind` from the keyword settings; `regions` hands the keys that are not its
/// own to each region's kind (`region_model`, default diffuse-base), as `refshare fit` does.
fn settings_of(
    kind: ModelKind,
    mut given: Map<String, Value>,
    seed: u64,
    cast_shadows: Option<bool>,
) -> PyResult<FitSettings> {
    let mut settings = FitSettings::new(kind).seeded(seed);
    if kind == ModelKind::Regions {
        let region_model = match given.remove("region_model") {
            Some(Value::String(name)) => ModelKind::from_name(&name).map_err(to_py)?,
            Some(other) => return Err(invalid("region_model", format!("{other} is not a kind name"))),
            None => ModelKind::DiffuseBase,
        };
        let labels = given.remove("labels").unwrap_or(Value::Null);
        settings.params = registry::regions_params(given, region_model, labels).map_err(to_py)?;
    } else {
        settings.params = given;
    }
    registry::resolved_settings(&settings).map_err(to_py)?;
    settings.samples.cast_shadows = match cast_shadows {
        Some(on) => on,
        None => registry::predicts_cast_shadows(&settings).map_err(to_py)?,
    };
    Ok(settings)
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
    Ok((auto, settings_of(kind, given, seed, cast_shadows)?))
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

/// Fit; `settings_json` is a JSON object of the kind's settings; `progress(json_text)` is called
/// with the GIL held, between stretches of work that run without it. An exception raised by it
/// is raised once the fit returns.
#[pyfunction]
#[pyo3(signature = (capture, model, inputs, k, seed, cast_shadows, settings_json, progress))]
#[allow(clippy::too_many_arguments)] // the Python signature, one argument per keyword
pub fn fit(
    py: Python<'_>,
    capture: &PyCapture,
    model: &str,
    inputs: Option<Vec<String>>,
    k: Option<usize>,
    seed: u64,
    cast_shadows: Option<bool>,
    settings_json: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyModel> {
    let (auto, settings) = requested(model, settings_json, seed, cast_shadows)?;
    let capture = Arc::clone(&capture.inner);
    let chosen = refshare::policy::choose_inputs(&capture, inputs.as_deref(), k, seed).map_err(to_py)?;
    let fitted = with_progress(py, progress, |on_progress| {
        if auto {
            let candidates = refshare::auto::default_candidates(seed);
            let (model, report, table) = refshare::auto::fit(&capture, &chosen, &candidates, on_progress)?;
            let (lines, record) = (table.lines(), table.record());
            Ok((model, report_json(&report, Some(lines)), table.settings, Some(record)))
        } else {
            registry::fit(&capture, &chosen, &settings, on_progress)
                .map(|(m, r)| (m, report_json(&r, None), settings, None))
        }
    })?;
    let names = chosen.iter().map(|&i| capture.images[i].name.clone()).collect();
    model_of(fitted, &capture.source, names, Some((capture.width(), capture.height())))
}

/// Fit to a multi-view capture's input images (`inputs` by name, else those marked input), with
/// the mesh's settings and candidates, as `refshare fit` does on one.
#[pyfunction]
#[pyo3(signature = (views, model, inputs, seed, settings_json, progress))]
pub fn fit_views(
    py: Python<'_>,
    views: &PyViews,
    model: &str,
    inputs: Option<Vec<String>>,
    seed: u64,
    settings_json: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyModel> {
    let (auto, settings) = requested(model, settings_json, seed, None)?;
    let mv = Arc::clone(&views.inner);
    let chosen = refshare::policy::choose_view_inputs(&mv, inputs.as_deref()).map_err(to_py)?;
    let fitted = with_progress(py, progress, |on_progress| {
        if auto {
            let (model, report, table) = refshare::multiview::fit_auto(&mv, &chosen, seed, on_progress)?;
            let (lines, record) = (table.lines(), table.record());
            Ok((model, report_json(&report, Some(lines)), table.settings, Some(record)))
        } else {
            let settings = refshare::multiview::mesh_settings(&settings);
            refshare::multiview::fit(&mv, &chosen, &settings, on_progress)
                .map(|(m, r)| (m, report_json(&r, None), settings, None))
        }
    })?;
    let names = chosen.iter().map(|&(v, i)| mv.views[v].capture.images[i].name.clone()).collect();
    model_of(fitted, &mv.source, names, None)
}
