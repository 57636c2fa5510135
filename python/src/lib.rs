//! `refshare._refshare`: the native half of the Python package `refshare` (python/refshare).
//!
//! A thin layer over the library: captures are read by `refshare::capture`, models fitted by
//! `refshare::registry` (or `refshare::auto`), rendered by `refshare::render` and scored by
//! `refshare::eval` — no reflectance maths lives here. numpy arrays come in as read-only views
//! (no copy when C-contiguous) and results are written straight into freshly allocated numpy
//! arrays. Every long call releases the GIL. Errors become `refshare.RefshareError` carrying the
//! library's message, the text the CLI prints after `error: `.

mod capture;
mod fit;
mod model;
mod policy;
mod render;
mod stereo;
mod transfer;
mod views;

use pyo3::prelude::*;

pyo3::create_exception!(
    _refshare,
    RefshareError,
    pyo3::exceptions::PyException,
    "An error of refshare: the message names the file, flag or setting and the problem, as the CLI's `error:` line does."
);

/// The library's error as a Python exception with the same message.
pub(crate) fn to_py(e: refshare::Error) -> PyErr {
    RefshareError::new_err(e.to_string())
}

/// A Python exception for a problem found by the bindings themselves (bad array shape, unknown
/// name), worded like the library's `Invalid` errors: `what: problem`.
pub(crate) fn invalid(what: &str, problem: impl std::fmt::Display) -> PyErr {
    RefshareError::new_err(format!("{what}: {problem}"))
}

#[pymodule]
fn _refshare(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RefshareError", m.py().get_type::<RefshareError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<capture::PyCapture>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<transfer::PyTransfer>()?;
    m.add_class::<views::PyViews>()?;
    m.add_function(wrap_pyfunction!(capture::load_capture, m)?)?;
    m.add_function(wrap_pyfunction!(capture::geometry_capture, m)?)?;
    m.add_function(wrap_pyfunction!(model::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(model::kinds, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(render::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(stereo::photometric_stereo_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(stereo::capture_with_stereo_normals, m)?)?;
    m.add_function(wrap_pyfunction!(stereo::capture_with_chosen_normals, m)?)?;
    m.add_function(wrap_pyfunction!(transfer::transfer, m)?)?;
    m.add_function(wrap_pyfunction!(transfer::load_transfer, m)?)?;
    m.add_function(wrap_pyfunction!(views::load_views, m)?)?;
    m.add_function(wrap_pyfunction!(views::capture_kind, m)?)?;
    m.add_function(wrap_pyfunction!(views::render_view, m)?)?;
    m.add_function(wrap_pyfunction!(views::transfer_view, m)?)?;
    m.add_function(wrap_pyfunction!(views::evaluate_views, m)?)?;
    m.add_function(wrap_pyfunction!(policy::choose_images, m)?)?;
    m.add_function(wrap_pyfunction!(policy::test_images, m)?)?;
    m.add_function(wrap_pyfunction!(policy::images_by_name, m)?)?;
    Ok(())
}
