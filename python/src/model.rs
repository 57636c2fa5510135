//! Models: load, save, describe, and evaluate the BRDF at numpy arrays of queries.

use crate::{invalid, to_py};
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rayon::prelude::*;
use refshare::core::Vec3;
use refshare::model_file::{ModelFile, Provenance};
use refshare::registry::{self, ModelKind, SavedModel};
use refshare::ShadingPoint;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A fitted model of any kind (docs/model-format.md).
#[pyclass(name = "Model", module = "refshare._refshare", frozen)]
pub struct PyModel {
    pub(crate) inner: Arc<dyn SavedModel>,
    pub(crate) provenance: Provenance,
    /// The fit's report as JSON text (None for a model read from a file).
    pub(crate) report: Option<String>,
}

impl PyModel {
    /// The model file as it would be saved: tensors, meta and provenance.
    fn file(&self) -> ModelFile {
        let mut file = self.inner.to_file();
        file.provenance = self.provenance.clone();
        file
    }
}

/// `clamp`ed as the renderer shades a BRDF value: negative to 0, non-finite to 0.
fn shade_value(f: f32) -> f32 {
    let v = f.max(0.0);
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// `obj` (any array-like) as rows of `C` float64: an (n, C) array, or one (C,) row repeated
/// `count` times when `count` is given.
fn rows<const C: usize>(name: &str, obj: &Bound<'_, PyAny>, count: Option<usize>) -> PyResult<Vec<[f64; C]>> {
    let np = obj.py().import("numpy")?;
    let mut a = np.call_method1("asarray", (obj, "float64"))?;
    if let (Some(n), 1) = (count, a.getattr("ndim")?.extract::<usize>()?) {
        a = np.call_method1("broadcast_to", (a, (n, C)))?;
    }
    let a: PyReadonlyArray2<'_, f64> =
        a.extract().map_err(|_| invalid(name, format!("must be an (n, {C}) array")))?;
    if a.shape()[1] != C || count.is_some_and(|n| a.shape()[0] != n) {
        return Err(invalid(
            name,
            format!("must be ({}, {C}); got {:?}", count.map_or("n".into(), |n| n.to_string()), a.shape()),
        ));
    }
    let a = a.as_array();
    let a = a.as_standard_layout();
    let flat = a.as_slice().expect("standard layout");
    Ok(flat.chunks_exact(C).map(|r| std::array::from_fn(|k| r[k])).collect())
}

/// JSON text as a Python object.
fn json_object<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl PyModel {
    /// The kind (`refshare fit --model` names).
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().name()
    }
    /// A short description, e.g. `rbf-spatial(1000 centres)`.
    #[getter]
    fn name(&self) -> String {
        self.inner.name()
    }
    /// True when the renderer traces cast shadows for it (fitted without cast-shadowed samples).
    #[getter]
    fn casts_shadows(&self) -> bool {
        self.inner.casts_shadows()
    }
    /// True when the model has a light-independent term (`ambient`).
    #[getter]
    fn has_ambient(&self) -> bool {
        self.inner.has_ambient()
    }
    /// The provenance: capture, inputs, settings, seed, version, command.
    #[getter]
    fn provenance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_object(py, &serde_json::to_string(&self.provenance).map_err(|e| invalid("provenance", e))?)
    }
    /// The fit report (samples, centres, rounds, seconds, residual, auto's table), None when read
    /// from a file.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.report.as_deref().map(|r| json_object(py, r)).transpose()
    }
    /// `refshare info --json`'s document (without `file` and `bytes`).
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let file = self.file();
        let tensors: Vec<serde_json::Value> = file
            .tensors
            .iter()
            .map(|(name, t)| serde_json::json!({ "name": name, "shape": t.shape, "meaning": t.meaning }))
            .collect();
        let doc = serde_json::json!({
            "kind": file.kind, "model": self.inner.name(), "meta": file.meta,
            "provenance": file.provenance, "tensors": tensors,
        });
        json_object(py, &doc.to_string())
    }
    /// BRDF values (n, 3) float32 at surface coordinates `xy` (n, 2) for unit world directions
    /// `normal`, `light` (towards the light) and `view` (towards the camera), each (n, 3) or one
    /// (3,) for all: the values the renderer shades with (`clamp`: negative and non-finite
    /// values to 0, as it does). The GIL is released while the model evaluates.
    #[pyo3(signature = (xy, normal, light, view, clamp=true))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        normal: &Bound<'py, PyAny>,
        light: &Bound<'py, PyAny>,
        view: &Bound<'py, PyAny>,
        clamp: bool,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let xy = rows::<2>("xy", xy, None)?;
        let count = Some(xy.len());
        let (n, l, v) = (
            rows::<3>("normal", normal, count)?,
            rows::<3>("light", light, count)?,
            rows::<3>("view", view, count)?,
        );
        let count = xy.len();
        let out = PyArray2::<f32>::zeros(py, [count, 3], false);
        // SAFETY: `out` is a fresh C-contiguous (count, 3) array no other code has seen yet; a
        // `[f32; 3]` has the layout of three consecutive f32.
        let values: &mut [[f32; 3]] = unsafe {
            let flat = out.as_slice_mut().expect("fresh contiguous array");
            std::slice::from_raw_parts_mut(flat.as_mut_ptr().cast(), count)
        };
        let model = &*self.inner;
        // Batches of the renderer's tile size, so each `eval_batch` call is shaped like its calls.
        let batch = refshare::render::RenderSettings::default().tile;
        py.detach(|| {
            values.par_chunks_mut(batch).enumerate().for_each(|(b, chunk)| {
                let queries: Vec<ShadingPoint> = (b * batch..b * batch + chunk.len())
                    .map(|i| ShadingPoint {
                        xy: xy[i],
                        n: Vec3::from_array(n[i]),
                        l: Vec3::from_array(l[i]),
                        v: Vec3::from_array(v[i]),
                    })
                    .collect();
                model.eval_batch(&queries, chunk);
                if clamp {
                    chunk.iter_mut().flatten().for_each(|f| *f = shade_value(*f));
                }
            })
        });
        Ok(out)
    }
    /// The light-independent term (n, 3) float32 at surface coordinates `xy` (n, 2) float64:
    /// radiance per unit light intensity, as the renderer adds it (0 for most kinds).
    fn ambient<'py>(&self, py: Python<'py>, xy: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let xy = rows::<2>("xy", xy, None)?;
        let values: Vec<f32> = xy.iter().flat_map(|&p| self.inner.ambient_at(p).map(shade_value)).collect();
        numpy::PyArray1::from_vec(py, values).reshape([xy.len(), 3])
    }
    /// Write the model file (atomically); an existing file is refused unless `force`.
    #[pyo3(signature = (path, force=false))]
    fn save(&self, py: Python<'_>, path: PathBuf, force: bool) -> PyResult<()> {
        check_output_file(&path, force)?;
        py.detach(|| registry::save_model(&*self.inner, &self.provenance, &path)).map_err(to_py)
    }
    /// The model file's bytes (what `save` writes).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = self.file().to_bytes().map_err(to_py)?;
        Ok(PyBytes::new(py, &bytes))
    }
    /// Pickling (Dask, multiprocessing) goes through the model file's bytes.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let rebuild = slf.py().import("refshare._refshare")?.getattr("Model")?.getattr("from_bytes")?;
        Ok((rebuild, (slf.get().to_bytes(slf.py())?,)))
    }
    /// A model from a model file's bytes.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<PyModel> {
        let file = py.detach(|| ModelFile::from_bytes(data, Path::new("<bytes>"))).map_err(to_py)?;
        from_file(py, file)
    }
    fn __repr__(&self) -> String {
        format!("Model({}, {})", self.inner.kind().name(), self.inner.name())
    }
}

/// Refuse to overwrite without `force`, and a missing folder, as the CLI's `--out` checks do.
pub(crate) fn check_output_file(path: &Path, force: bool) -> PyResult<()> {
    if path.is_dir() {
        return Err(invalid("path", format!("{} is a directory, expected a file path", path.display())));
    }
    if path.exists() && !force {
        return Err(invalid(
            "path",
            format!("{} already exists (pass force=True to replace it)", path.display()),
        ));
    }
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(parent) if !parent.is_dir() => {
            Err(invalid("path", format!("folder {} does not exist", parent.display())))
        }
        _ => Ok(()),
    }
}

fn from_file(py: Python<'_>, file: ModelFile) -> PyResult<PyModel> {
    let model = py.detach(|| registry::model_from_file(&file)).map_err(to_py)?;
    Ok(PyModel { inner: Arc::from(model), provenance: file.provenance, report: None })
}

/// Read a model file written by `refshare fit` or `Model.save`.
#[pyfunction]
pub fn load_model(py: Python<'_>, path: PathBuf) -> PyResult<PyModel> {
    let file = py.detach(|| ModelFile::load(&path)).map_err(to_py)?;
    from_file(py, file)
}

/// Every model kind's name, as `fit(model=...)` takes them (besides "auto").
#[pyfunction]
pub fn kinds() -> Vec<&'static str> {
    ModelKind::all().iter().map(|k| k.name()).collect()
}
