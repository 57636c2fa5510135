//! `refshare.transfer`: a view's precomputed SH transfer (`refshare::transfer`), relit by any
//! environment map and rotation without the model; saved and read as `refshare transfer`'s files.

use crate::capture::PyCapture;
use crate::model::{check_output_file, PyModel};
use crate::{invalid, to_py};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use refshare::capture::envmap::read_envmap;
use refshare::model_file::Provenance;
use refshare::transfer::{Transfer, TransferSettings};
use refshare::Reflectance;
use std::path::PathBuf;
use std::sync::Arc;

/// A view's SH transfer: per masked pixel and channel the SH coefficients of reflectance ×
/// cosine × visibility (docs/method.md, "Environment lighting").
#[pyclass(name = "Transfer", module = "refshare._refshare", frozen)]
pub struct PyTransfer {
    inner: Arc<Transfer>,
    provenance: Provenance,
}

#[pymethods]
impl PyTransfer {
    /// Image width.
    #[getter]
    fn width(&self) -> usize {
        self.inner.width
    }
    /// Image height.
    #[getter]
    fn height(&self) -> usize {
        self.inner.height
    }
    /// SH order L ((L+1)² coefficients per pixel and channel).
    #[getter]
    fn order(&self) -> usize {
        self.inner.settings.order
    }
    /// Quadrature directions it was computed over.
    #[getter]
    fn directions(&self) -> usize {
        self.inner.settings.directions
    }
    /// Whether visibility (cast shadows) is in it.
    #[getter]
    fn shadows(&self) -> bool {
        self.inner.shadows
    }
    /// The (h, w, 3) float32 image under the equirectangular map at `envmap` rotated by `rotate`
    /// degrees about +y (as `render`'s): a dot product per pixel, the model is not queried.
    #[pyo3(signature = (envmap, rotate=0.0))]
    fn relight<'py>(&self, py: Python<'py>, envmap: PathBuf, rotate: f64) -> PyResult<Bound<'py, PyAny>> {
        if !rotate.is_finite() {
            return Err(invalid("rotate", format!("{rotate} must be a finite number of degrees")));
        }
        let map = py.detach(|| read_envmap(&envmap)).map_err(to_py)?;
        let pixels = py.detach(|| refshare::transfer::relight(&self.inner, &map, rotate));
        let flat: Vec<f32> = pixels.into_iter().flatten().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([self.inner.height, self.inner.width, 3])?.into_any())
    }
    /// Write the transfer file (atomically), as `refshare transfer` does; an existing file is
    /// refused unless `force`.
    #[pyo3(signature = (path, force=false))]
    fn save(&self, py: Python<'_>, path: PathBuf, force: bool) -> PyResult<()> {
        check_output_file(&path, force)?;
        py.detach(|| self.inner.save(&path, self.provenance.clone())).map_err(to_py)
    }
    fn __repr__(&self) -> String {
        let t = &self.inner;
        format!(
            "Transfer({}x{}, SH order {}, {} directions, shadows {})",
            t.width,
            t.height,
            t.settings.order,
            t.settings.directions,
            if t.shadows { "on" } else { "off" }
        )
    }
}

/// Precompute the transfer of `model` at `capture`'s view (its camera, pixels, normals), with
/// cast shadows from the capture's height field for the kinds `render` gives them to, unless
/// `shadows` is False.
#[pyfunction]
#[pyo3(signature = (model, capture, order, directions, shadows))]
pub fn transfer(
    py: Python<'_>,
    model: &PyModel,
    capture: &PyCapture,
    order: usize,
    directions: usize,
    shadows: bool,
) -> PyResult<PyTransfer> {
    let settings = checked_settings(order, directions)?;
    let capture = &*capture.inner;
    let reflectance: &dyn Reflectance = &*model.inner;
    let heights = if shadows {
        py.detach(|| refshare::eval::shadows_for(reflectance, capture)).map_err(to_py)?
    } else {
        None
    };
    let occluder = heights.as_ref().map(|h| h as &dyn refshare::shadows::Occluder);
    let inner = py
        .detach(|| {
            Transfer::compute(reflectance, &capture.camera, &capture.geometry, &settings, occluder, None)
        })
        .map_err(to_py)?;
    Ok(PyTransfer::computed(inner, &capture.source, model, &settings))
}

/// The settings `order`, `directions`, checked.
pub(crate) fn checked_settings(order: usize, directions: usize) -> PyResult<TransferSettings> {
    let settings = TransferSettings { order, directions };
    settings.validate().map_err(|_| {
        invalid(
            "transfer",
            format!(
                "order={order} must be at most {} and directions={directions} in {}..={}",
                refshare::transfer::MAX_ORDER,
                2 * refshare::transfer::coefficients(order.min(refshare::transfer::MAX_ORDER)),
                1 << 20
            ),
        )
    })?;
    Ok(settings)
}

impl PyTransfer {
    /// A transfer just computed from `model` at a view of the capture in `source`, with the
    /// provenance `refshare transfer` writes.
    pub(crate) fn computed(
        inner: Transfer,
        source: &std::path::Path,
        model: &PyModel,
        settings: &TransferSettings,
    ) -> PyTransfer {
        let provenance = Provenance::now(
            source.display().to_string(),
            model.provenance.inputs.clone(),
            serde_json::json!({ "model": model.inner.name(), "transfer": settings }),
            0,
        )
        .of_size(inner.width, inner.height);
        PyTransfer { inner: Arc::new(inner), provenance }
    }
}

/// Read a transfer file written by `refshare transfer` or `Transfer.save`.
#[pyfunction]
pub fn load_transfer(py: Python<'_>, path: PathBuf) -> PyResult<PyTransfer> {
    let (inner, provenance) = py
        .detach(|| {
            let file = refshare::model_file::ModelFile::load(&path)?;
            Ok::<_, refshare::Error>((Transfer::from_file(&file, &path)?, file.provenance))
        })
        .map_err(to_py)?;
    Ok(PyTransfer { inner: Arc::new(inner), provenance })
}
