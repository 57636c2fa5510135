//! Photometric stereo from Python: normals (and albedo) from a capture's photos, and the capture
//! with its normals replaced — what photometric-stereo relighting fits on.

use crate::capture::PyCapture;
use crate::{invalid, to_py};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use refshare::normals::{choose_normals, scoring_fit, NormalsCandidate};
use refshare_photometry::own_photos::with_stereo_normals;
use refshare_photometry::stereo::{photometric_stereo, StereoMethod, StereoSettings};
use std::sync::Arc;

fn settings(method: &str) -> PyResult<StereoSettings> {
    let method = match method {
        "robust" => StereoMethod::Robust,
        "least-squares" => StereoMethod::LeastSquares,
        other => {
            return Err(invalid("method", format!("{other:?}: expected \"robust\" or \"least-squares\"")))
        }
    };
    Ok(StereoSettings { method, ..Default::default() })
}

fn check_images(capture: &PyCapture, images: &[usize]) -> PyResult<()> {
    let n = capture.inner.images.len();
    match images.iter().find(|&&i| i >= n) {
        Some(i) => Err(invalid("images", format!("index {i} is out of range (the capture has {n} images)"))),
        None => Ok(()),
    }
}

/// Normals (h, w, 3) and grey albedo (h, w) by photometric stereo on the images `images`
/// (indices), and the count of mask pixels without a normal.
#[pyfunction]
pub fn photometric_stereo_arrays<'py>(
    py: Python<'py>,
    capture: &PyCapture,
    images: Vec<usize>,
    method: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, usize)> {
    check_images(capture, &images)?;
    let s = settings(method)?;
    let cap = capture.inner.clone();
    let r = py.detach(|| photometric_stereo(&cap, &images, &s)).map_err(to_py)?;
    let (h, w) = (cap.geometry.height, cap.geometry.width);
    let normals: Vec<f32> = r.normal.iter().flatten().copied().collect();
    let normals = PyArray1::from_vec(py, normals).reshape([h, w, 3])?.into_any();
    let albedo = PyArray1::from_vec(py, r.albedo).reshape([h, w])?.into_any();
    Ok((normals, albedo, r.unsolved))
}

/// The capture with its normals replaced by photometric stereo's on `images`; pixels without a
/// normal leave the mask.
#[pyfunction]
pub fn capture_with_stereo_normals(
    py: Python<'_>,
    capture: &PyCapture,
    images: Vec<usize>,
    method: &str,
) -> PyResult<PyCapture> {
    check_images(capture, &images)?;
    let s = settings(method)?;
    let cap = (*capture.inner).clone();
    let (out, _) = py.detach(|| with_stereo_normals(cap, &images, &s)).map_err(to_py)?;
    Ok(PyCapture { inner: Arc::new(out) })
}

/// The capture with its normals chosen by folds over `images` among `candidates` (names as
/// `NormalsCandidate::parse` reads them), and the choice's report lines. With a photometric-stereo
/// candidate the pixels robust photometric stereo cannot solve leave the mask first, as in
/// `refshare capture new --normals ps`; the other pixels keep the capture's normals for a
/// `given` candidate.
#[pyfunction]
pub fn capture_with_chosen_normals(
    py: Python<'_>,
    capture: &PyCapture,
    images: Vec<usize>,
    candidates: Vec<String>,
    seed: u64,
) -> PyResult<(PyCapture, Vec<String>)> {
    check_images(capture, &images)?;
    let candidates: Vec<NormalsCandidate> =
        candidates.iter().map(|n| NormalsCandidate::parse(n)).collect::<Result<_, _>>().map_err(to_py)?;
    let cap = (*capture.inner).clone();
    let (out, lines) = py
        .detach(|| -> refshare::Result<_> {
            let mut cap = cap;
            if candidates.iter().any(NormalsCandidate::is_stereo) {
                // Only the mask from robust photometric stereo: a "given" candidate keeps the
                // capture's own normals.
                let solved = with_stereo_normals(cap.clone(), &images, &StereoSettings::default())?.0;
                let g = &mut cap.geometry;
                for (p, &kept) in solved.geometry.mask.iter().enumerate() {
                    if g.mask[p] && !kept {
                        g.mask[p] = false;
                        g.normal[p] = [0.0; 3];
                    }
                }
                cap.notes = solved.notes;
            }
            let choice = choose_normals(&cap, &images, &candidates, &scoring_fit(seed), &mut |_| {})?;
            cap.geometry.normal = choice.normal.clone();
            Ok((cap, choice.lines()))
        })
        .map_err(to_py)?;
    Ok((PyCapture { inner: Arc::new(out) }, lines))
}
