//! `refshare.render` (one light, or an environment map) and `refshare.evaluate`, both the
//! library's own renderer and scorer, with the GIL released.

use crate::capture::PyCapture;
use crate::model::PyModel;
use crate::{invalid, to_py};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use refshare::capture::envmap::EnvMap;
use refshare::capture::{Camera, Capture, Light, LightKind};
use refshare::core::Vec3;
use refshare::render::RenderSettings;
use refshare::render_env::EnvSettings;
use refshare::Reflectance;
use std::path::PathBuf;

/// The light: "directional" towards `xyz` (normalized) or "point" at `xyz`, of RGB `intensity`.
pub(crate) fn light_of(kind: &str, xyz: [f64; 3], intensity: [f32; 3]) -> PyResult<Light> {
    if !xyz.iter().all(|c| c.is_finite()) || !intensity.iter().all(|c| c.is_finite() && *c >= 0.0) {
        return Err(invalid(
            "light",
            format!("{xyz:?} with intensity {intensity:?}: must be finite (intensity ≥ 0)"),
        ));
    }
    let kind = match kind {
        "directional" => LightKind::Directional {
            direction: Vec3::from_array(xyz)
                .try_normalize()
                .ok_or_else(|| invalid("light", "the zero vector"))?,
        },
        "point" => LightKind::Point { position: Vec3::from_array(xyz) },
        other => return Err(invalid("light", format!("kind `{other}` is not \"directional\" or \"point\""))),
    };
    Ok(Light { kind, intensity })
}

/// The camera: "orthographic" towards `xyz` (normalized) or "perspective" with its centre at `xyz`.
fn camera_of(kind: &str, xyz: [f64; 3]) -> PyResult<Camera> {
    let v = Vec3::from_array(xyz);
    match kind {
        _ if !v.is_finite() => Err(invalid("camera", format!("{xyz:?} is not finite"))),
        "orthographic" => Ok(Camera::Orthographic {
            direction: v.try_normalize().ok_or_else(|| invalid("camera", "the zero vector"))?,
        }),
        "perspective" => Ok(Camera::Perspective { position: v }),
        other => Err(invalid("camera", format!("kind `{other}` is not \"orthographic\" or \"perspective\""))),
    }
}

/// The (h, w, 3) array of a rendered image.
pub(crate) fn image<'py>(
    py: Python<'py>,
    capture: &Capture,
    pixels: Vec<[f32; 3]>,
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = pixels.into_iter().flatten().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([capture.height(), capture.width(), 3])?.into_any())
}

/// What to light a render by.
#[derive(FromPyObject)]
pub enum Lighting {
    /// (kind, xyz, rgb intensity): one light.
    #[pyo3(transparent)]
    One((String, [f64; 3], [f32; 3])),
    /// (map path, rotation in degrees, samples per pixel (the cap), seed, noise target (0: exactly
    /// `samples`)): an environment map.
    #[pyo3(transparent)]
    Env((PathBuf, f64, usize, u64, f64)),
}

/// The map and sampling settings of [`Lighting::Env`], checked.
pub(crate) fn env_map_and_settings(
    py: Python<'_>,
    (path, rotate, samples, seed, noise): (PathBuf, f64, usize, u64, f64),
) -> PyResult<(EnvMap, EnvSettings)> {
    if samples == 0 || !rotate.is_finite() || !(noise.is_finite() && noise >= 0.0) {
        return Err(invalid(
            "envmap",
            "samples must be ≥ 1, rotate a finite number of degrees and noise a finite number ≥ 0",
        ));
    }
    let map = py.detach(|| refshare::capture::envmap::read_envmap(&path)).map_err(to_py)?;
    let noise = (noise > 0.0).then_some(noise);
    Ok((map, EnvSettings { rotate, seed, noise, ..EnvSettings::new(samples) }))
}

/// Render `model` at `capture`'s geometry (its pixels, normals, surface coordinates) seen from
/// its camera, or from `camera` = (kind, xyz) (same pixels, new `v`). Cast
/// shadows from the capture's height field for models fitted without them, unless `shadows` is
/// False. Returns (h, w, 3) float32 linear radiance.
#[pyfunction]
#[pyo3(signature = (model, capture, lighting, camera=None, shadows=true))]
pub fn render<'py>(
    py: Python<'py>,
    model: &PyModel,
    capture: &PyCapture,
    lighting: Lighting,
    camera: Option<(String, [f64; 3])>,
    shadows: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let own_view = camera.is_none();
    let capture = &*capture.inner;
    let model: &dyn Reflectance = &*model.inner;
    let camera = match camera {
        Some((kind, xyz)) => camera_of(&kind, xyz)?,
        None => capture.camera,
    };
    // The height field is of the capture's own view: no cast shadows from another one.
    let heights = if shadows && own_view {
        py.detach(|| refshare::eval::shadows_for(model, capture)).map_err(to_py)?
    } else {
        None
    };
    let occluder = heights.as_ref().map(|h| h as &dyn refshare::shadows::Occluder);
    let pixels = match lighting {
        Lighting::One((kind, xyz, intensity)) => {
            let light = light_of(&kind, xyz, intensity)?;
            let settings = RenderSettings::default();
            py.detach(|| {
                refshare::render::render_with(
                    model,
                    &camera,
                    &capture.geometry,
                    &light,
                    &settings,
                    occluder,
                    None,
                )
            })
        }
        Lighting::Env(env) => {
            let (map, settings) = env_map_and_settings(py, env)?;
            py.detach(|| {
                refshare::render_env::render_env(
                    model,
                    &camera,
                    &capture.geometry,
                    &map,
                    &settings,
                    occluder,
                    None,
                )
            })
        }
    };
    image(py, capture, pixels)
}

/// Score `model` against the listed images of `capture` (indices): `refshare eval --json`'s
/// `report`, as JSON text.
#[pyfunction]
pub fn evaluate(
    py: Python<'_>,
    model: &PyModel,
    capture: &PyCapture,
    images: Vec<usize>,
) -> PyResult<String> {
    let capture = &*capture.inner;
    if let Some(&bad) = images.iter().find(|&&i| i >= capture.images.len()) {
        return Err(invalid("images", format!("index {bad} is not in 0..{}", capture.images.len())));
    }
    let model: &dyn Reflectance = &*model.inner;
    let report = py.detach(|| refshare::eval::evaluate(model, capture, &images)).map_err(to_py)?;
    serde_json::to_string(&report).map_err(|e| invalid("report", e))
}
