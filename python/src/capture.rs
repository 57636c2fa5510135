//! Captures: read from a directory (`refshare.load_capture`), or made from arrays of geometry
//! alone (`refshare.geometry`, something to render at), and their content as numpy arrays.

use crate::{invalid, to_py};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use refshare::capture::{Camera, Capture, Geometry, ImageRole, LightKind};
use refshare::core::Vec3;
use std::path::PathBuf;
use std::sync::Arc;

/// A capture: camera, per-pixel geometry and images under known lights (docs/capture-format.md).
#[pyclass(name = "Capture", module = "refshare._refshare", frozen)]
pub struct PyCapture {
    pub(crate) inner: Arc<Capture>,
}

/// An (h, w, c) numpy array from per-pixel values (one copy: the capture keeps its own).
fn plane<'py, const C: usize, T: numpy::Element + Copy>(
    py: Python<'py>,
    g: &Geometry,
    values: &[[T; C]],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<T> = values.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([g.height, g.width, C])?.into_any())
}

fn role_name(role: ImageRole) -> &'static str {
    match role {
        ImageRole::Input => "input",
        ImageRole::Test => "test",
        ImageRole::Unmarked => "unmarked",
    }
}

#[pymethods]
impl PyCapture {
    /// The directory it was read from ("" for a capture made from arrays).
    #[getter]
    fn source(&self) -> String {
        self.inner.source.display().to_string()
    }
    #[getter]
    fn width(&self) -> usize {
        self.inner.width()
    }
    #[getter]
    fn height(&self) -> usize {
        self.inner.height()
    }
    /// Image names, as `fit(inputs=...)` and `evaluate(images=...)` take them.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.images.iter().map(|im| im.name.clone()).collect()
    }
    /// Per image: "input", "test" or "unmarked".
    #[getter]
    fn roles(&self) -> Vec<&'static str> {
        self.inner.images.iter().map(|im| role_name(im.role)).collect()
    }
    /// Every image, (n, h, w, 3) float32 linear radiance, row 0 at the top.
    #[getter]
    fn images<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let c = &self.inner;
        let flat: Vec<f32> = c.images.iter().flat_map(|im| im.pixels.iter().flatten().copied()).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([c.images.len(), c.height(), c.width(), 3])?.into_any())
    }
    /// Per image: (kind, xyz, rgb) with kind "directional" (xyz the unit vector towards the
    /// light) or "point" (xyz its position), rgb its intensity.
    #[getter]
    fn lights(&self) -> Vec<(&'static str, [f64; 3], [f32; 3])> {
        let light = |k: &LightKind| match *k {
            LightKind::Directional { direction } => ("directional", direction.to_array()),
            LightKind::Point { position } => ("point", position.to_array()),
        };
        self.inner
            .images
            .iter()
            .map(|im| {
                let (kind, xyz) = light(&im.light.kind);
                (kind, xyz, im.light.intensity)
            })
            .collect()
    }
    /// Per image: the per-channel saturation level, or None.
    #[getter]
    fn saturation(&self) -> Vec<Option<[f32; 3]>> {
        self.inner.images.iter().map(|im| im.saturation).collect()
    }
    /// (h, w) bool: pixels that see the object.
    #[getter]
    fn mask<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let g = &self.inner.geometry;
        Ok(PyArray1::from_vec(py, g.mask.clone()).reshape([g.height, g.width])?.into_any())
    }
    /// (h, w, 3) float32 unit normals, world frame (x right, y up, z towards the camera).
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plane(py, &self.inner.geometry, &self.inner.geometry.normal)
    }
    /// (h, w, 3) float32 world positions.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plane(py, &self.inner.geometry, &self.inner.geometry.position)
    }
    /// (h, w, 2) float32 surface coordinates (x, y) in [0, 1]², y up.
    #[getter]
    fn surface<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plane(py, &self.inner.geometry, &self.inner.geometry.surface)
    }
    /// ("orthographic", direction towards the camera) or ("perspective", its position).
    #[getter]
    fn camera(&self) -> (&'static str, [f64; 3]) {
        match self.inner.camera {
            Camera::Orthographic { direction } => ("orthographic", direction.to_array()),
            Camera::Perspective { position } => ("perspective", position.to_array()),
        }
    }
    fn __len__(&self) -> usize {
        self.inner.images.len()
    }
    fn __repr__(&self) -> String {
        let c = &self.inner;
        format!("Capture({:?}, {}x{}, {} images)", self.source(), c.width(), c.height(), c.images.len())
    }
}

/// Read a capture directory (refshare manifest or DiLiGenT layout).
#[pyfunction]
pub fn load_capture(py: Python<'_>, dir: PathBuf) -> PyResult<PyCapture> {
    let capture = py.detach(|| refshare::capture::load_capture(&dir)).map_err(to_py)?;
    Ok(PyCapture { inner: Arc::new(capture) })
}

/// A capture without images: geometry to render at. `normals` (h, w, 3) float32; `mask` (h, w)
/// bool; `surface` (h, w, 2) and `positions` (h, w, 3) float32, or None for the image plane's
/// (x right, y up, row 0 at the top); `view` the direction towards an orthographic camera.
#[pyfunction]
#[pyo3(signature = (normals, mask, surface=None, positions=None, view=[0.0, 0.0, 1.0]))]
pub fn geometry_capture(
    normals: PyReadonlyArray3<'_, f32>,
    mask: numpy::PyReadonlyArray2<'_, bool>,
    surface: Option<PyReadonlyArray3<'_, f32>>,
    positions: Option<PyReadonlyArray3<'_, f32>>,
    view: [f64; 3],
) -> PyResult<PyCapture> {
    let [h, w, c] = normals.shape().try_into().expect("3-d array");
    if c != 3 || mask.shape() != [h, w] {
        return Err(invalid(
            "geometry",
            format!(
                "normals must be (h, w, 3) and mask (h, w); got {:?} and {:?}",
                normals.shape(),
                mask.shape()
            ),
        ));
    }
    let mask_values = mask.as_array().iter().copied().collect();
    let mut g = Geometry::image_plane(w, h, mask_values, triples(&normals.as_array())?);
    if let Some(s) = surface {
        if s.shape() != [h, w, 2] {
            return Err(invalid(
                "surface",
                format!("must be (h, w, 2) = ({h}, {w}, 2); got {:?}", s.shape()),
            ));
        }
        g.surface = s
            .as_array()
            .as_standard_layout()
            .as_slice()
            .expect("standard layout")
            .chunks(2)
            .map(|p| [p[0], p[1]])
            .collect();
    }
    if let Some(p) = positions {
        if p.shape() != [h, w, 3] {
            return Err(invalid(
                "positions",
                format!("must be (h, w, 3) = ({h}, {w}, 3); got {:?}", p.shape()),
            ));
        }
        g.position = triples(&p.as_array())?;
    }
    let direction =
        Vec3::from_array(view).try_normalize().ok_or_else(|| invalid("view", "the zero vector"))?;
    let capture = Capture {
        source: PathBuf::new(),
        camera: Camera::Orthographic { direction },
        geometry: g,
        images: vec![],
        notes: vec![],
    };
    Ok(PyCapture { inner: Arc::new(capture) })
}

/// Rows of three from an (…, 3) array.
fn triples<D: numpy::ndarray::Dimension>(
    a: &numpy::ndarray::ArrayView<'_, f32, D>,
) -> PyResult<Vec<[f32; 3]>> {
    let a = a.as_standard_layout();
    let flat = a.as_slice().ok_or_else(|| invalid("array", "not contiguous"))?;
    Ok(flat.chunks(3).map(|p| [p[0], p[1], p[2]]).collect())
}
