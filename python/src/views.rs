//! Multi-view captures (`refshare.load_views`): a mesh seen from calibrated pinhole views, each
//! view's pixels as a single-view `Capture`, a view rendered (one light or an environment map) or
//! its SH transfer precomputed with the **mesh's shadow rays**, as `refshare render --view-of`
//! and `refshare transfer --view-of` do, and a model scored on every view's images as `refshare
//! eval` does (fitting: `fit::fit_views`).

use crate::capture::PyCapture;
use crate::model::PyModel;
use crate::render::{env_map_and_settings, image, light_of, Lighting};
use crate::transfer::{checked_settings, PyTransfer};
use crate::{invalid, to_py};
use pyo3::prelude::*;
use refshare::capture::multiview::{MultiView, View};
use refshare::policy::ImageChoice;
use refshare::Reflectance;
use std::path::PathBuf;
use std::sync::Arc;

/// A multi-view capture: the mesh, its views (each a pinhole camera and the images taken from
/// it), the surface coordinates they share (docs/multiview.md).
#[pyclass(name = "Views", module = "refshare._refshare", frozen)]
pub struct PyViews {
    pub(crate) inner: Arc<MultiView>,
}

impl PyViews {
    /// The view called `name`, or the first when `None`.
    fn view(&self, name: Option<&str>) -> PyResult<&View> {
        let mv = &self.inner;
        match name {
            None => mv.views.first().ok_or_else(|| invalid("view_of", "the capture has no view")),
            Some(name) => mv.view(name).ok_or_else(|| {
                let names: Vec<&str> = mv.views.iter().map(|v| v.name.as_str()).collect();
                invalid("view_of", format!("no view called {name} (the capture has {})", names.join(", ")))
            }),
        }
    }
}

#[pymethods]
impl PyViews {
    /// The directory it was read from.
    #[getter]
    fn source(&self) -> String {
        self.inner.source.display().to_string()
    }
    /// The views' names, in manifest order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.views.iter().map(|v| v.name.clone()).collect()
    }
    /// Triangles of the mesh.
    #[getter]
    fn triangles(&self) -> usize {
        self.inner.mesh.triangles.len()
    }
    /// View `name` as a single-view capture: its images and lights, the perspective camera at
    /// the pinhole's centre, the geometry cast from the mesh. Rendering that `Capture` directly
    /// gives no mesh cast shadows: render the view with `render(model, views, view_of=name)`.
    fn capture(&self, name: &str) -> PyResult<PyCapture> {
        Ok(PyCapture { inner: Arc::new(self.view(Some(name))?.capture.clone()) })
    }
    fn __len__(&self) -> usize {
        self.inner.views.len()
    }
    fn __repr__(&self) -> String {
        let mv = &self.inner;
        let images: usize = mv.views.iter().map(|v| v.capture.images.len()).sum();
        format!(
            "Views({}: {} views, {} images, mesh of {} triangles)",
            mv.source.display(),
            mv.views.len(),
            images,
            mv.mesh.triangles.len()
        )
    }
}

/// Whether `path` (a folder or its `capture.json`) holds many views (`"views"`) or one
/// (`"one-view"`), by its files alone (`refshare_capture::capture_kind`).
#[pyfunction]
pub fn capture_kind(path: PathBuf) -> &'static str {
    match refshare::capture::capture_kind(&path) {
        refshare::capture::CaptureKind::OneView => "one-view",
        refshare::capture::CaptureKind::Views => "views",
    }
}

/// Read a multi-view capture: a version-2 `capture.json` or a DiLiGenT-MV object folder.
#[pyfunction]
pub fn load_views(py: Python<'_>, dir: PathBuf) -> PyResult<PyViews> {
    let inner = py.detach(|| refshare::capture::load_multiview(&dir)).map_err(to_py)?;
    Ok(PyViews { inner: Arc::new(inner) })
}

/// Render `model` at view `view_of` (None: the first) of `views` under `lighting`, cast shadows
/// from the mesh's shadow rays. Returns (h, w, 3) float32 linear radiance.
#[pyfunction]
#[pyo3(signature = (model, views, lighting, view_of=None))]
pub fn render_view<'py>(
    py: Python<'py>,
    model: &PyModel,
    views: &PyViews,
    lighting: Lighting,
    view_of: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let view = views.view(view_of.as_deref())?;
    let (mv, model): (&MultiView, &dyn Reflectance) = (&views.inner, &*model.inner);
    let pixels = match lighting {
        Lighting::One((kind, xyz, intensity)) => {
            let light = light_of(&kind, xyz, intensity)?;
            py.detach(|| refshare::multiview::render_view(model, mv, view, &light))
        }
        Lighting::Env(env) => {
            let (map, settings) = env_map_and_settings(py, env)?;
            py.detach(|| refshare::multiview::render_view_env(model, mv, view, &map, &settings, None))
        }
    };
    image(py, &view.capture, pixels)
}

/// The SH transfer of `model` at view `view_of` (None: the first) of `views`, with the mesh's
/// shadow ray towards every quadrature direction unless `shadows` is False.
#[pyfunction]
#[pyo3(signature = (model, views, order, directions, shadows, view_of=None))]
pub fn transfer_view(
    py: Python<'_>,
    model: &PyModel,
    views: &PyViews,
    order: usize,
    directions: usize,
    shadows: bool,
    view_of: Option<String>,
) -> PyResult<PyTransfer> {
    let settings = checked_settings(order, directions)?;
    let view = views.view(view_of.as_deref())?;
    let (mv, reflectance): (&MultiView, &dyn Reflectance) = (&views.inner, &*model.inner);
    let inner = py
        .detach(|| refshare::multiview::transfer_view(reflectance, mv, view, &settings, shadows, None))
        .map_err(to_py)?;
    Ok(PyTransfer::computed(inner, &mv.source, model, &settings))
}

/// Score `model` against the images of `views` that `choice` names ("all", "test", or "named":
/// `names`): `refshare eval --json`'s pooled `report`, as JSON text.
#[pyfunction]
pub fn evaluate_views(
    py: Python<'_>,
    model: &PyModel,
    views: &PyViews,
    choice: &str,
    names: Vec<String>,
) -> PyResult<String> {
    let choice = match choice {
        "all" => ImageChoice::All,
        "test" => ImageChoice::Test,
        _ => ImageChoice::Named(names),
    };
    let mv: &MultiView = &views.inner;
    let images =
        refshare::policy::choose_view_images(mv, &choice, &model.provenance.inputs).map_err(to_py)?;
    let reflectance: &dyn Reflectance = &*model.inner;
    let report = py.detach(|| refshare::multiview::evaluate(reflectance, mv, &images)).map_err(to_py)?;
    serde_json::to_string(&report).map_err(|e| invalid("report", e))
}
