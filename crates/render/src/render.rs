//! The renderer: any [`Reflectance`] model + camera + per-pixel geometry + lights → linear radiance.
//!
//! For every masked pixel with surface point `p`, normal `n`, view `v = camera.towards(p)` and
//! light `(l, s) = light.towards(p)` (`s` the irradiance scale, `1/d²` for point lights):
//!
//! ```text
//! I_k = E_k · s · max(f_k(x, n, l, v), 0) · (n·l) + E_k · a_k(x)    if n·l > 0 and the light is seen,
//! I_k = E_k · a_k(x)                                                  otherwise,
//! ```
//!
//! with `a_k(x)` the model's light-independent term ([`Reflectance::ambient_at`], 0 for physical
//! BRDFs). Attached shadows (`n·l ≤ 0`) always; *cast* shadows only when an [`Occluder`] is given
//! (a height field of the capture, [`crate::shadows`]). Unmasked pixels are 0. Negative BRDF values (an interpolant can undershoot)
//! are unphysical and are clamped to 0 by default (docs/protocol.md, pitfalls).
//!
//! The hot path is the model: pixels are grouped into tiles of [`RenderSettings::tile`] pixels,
//! each tile calls [`Reflectance::eval_batch`] once (the RBF models evaluate a batch with SIMD),
//! and tiles run in parallel on rayon's pool.

use crate::shadows::Occluder;
use crate::{Reflectance, ShadingPoint};
use rayon::prelude::*;
use refshare_capture::{Camera, Geometry, Light};
use refshare_core::Vec3;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Clamp negative BRDF values to 0 before shading (default `true`).
    pub clamp_negative: bool,
    /// Pixels per tile, i.e. per `eval_batch` call (default 4096; at least 1 is used).
    pub tile: usize,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings { clamp_negative: true, tile: 4096 }
    }
}

/// A progress callback: `(pixels done, pixels in total)`. Called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Render one image of `geometry` seen by `camera` under `light` with the default settings.
/// Returns `width × height` RGB radiance values, row-major.
pub fn render(
    model: &dyn Reflectance,
    camera: &Camera,
    geometry: &Geometry,
    light: &Light,
    progress: Option<Progress<'_>>,
) -> Vec<[f32; 3]> {
    render_with(model, camera, geometry, light, &RenderSettings::default(), None, progress)
}

/// Render one image with explicit [`RenderSettings`] and cast shadows from `shadows` when given.
/// See the module documentation for the formula.
pub fn render_with(
    model: &dyn Reflectance,
    camera: &Camera,
    geometry: &Geometry,
    light: &Light,
    settings: &RenderSettings,
    shadows: Option<&dyn Occluder>,
    progress: Option<Progress<'_>>,
) -> Vec<[f32; 3]> {
    let lights = std::slice::from_ref(light);
    render_lights(model, camera, geometry, lights, settings, shadows, progress).pop().unwrap_or_default()
}

/// One image per light, as [`render_with`] renders each (the same values), in one pass: every
/// pixel's lights are shaded together, so a model sees each surface point's queries side by
/// side (the spatial RBF kinds then compute the spatial part of their distances once per pixel,
/// `refshare_rbf::Evaluator::eval_grouped`). Holds `lights.len()` images; callers batch long
/// light lists.
pub fn render_lights(
    model: &dyn Reflectance,
    camera: &Camera,
    geometry: &Geometry,
    lights: &[Light],
    settings: &RenderSettings,
    shadows: Option<&dyn Occluder>,
    progress: Option<Progress<'_>>,
) -> Vec<Vec<[f32; 3]>> {
    if lights.is_empty() {
        return Vec::new();
    }
    let scene = Scene { model, camera, geometry, lights, clamp_negative: settings.clamp_negative, shadows };
    let total = geometry.len();
    let count = lights.len();
    // Pixel-major: `shaded[pixel × count + light]`.
    let mut shaded = vec![[0.0f32; 3]; total * count];
    let tile = (settings.tile / count).max(1);
    let done = AtomicUsize::new(0);
    // Scratch buffers are reused across the tiles of one rayon job: a fresh 4096-query buffer per
    // tile is a large allocation (fresh zeroed pages) every time.
    shaded.par_chunks_mut(tile * count).enumerate().for_each_init(Scratch::default, |scratch, (t, out)| {
        shade_tile(&scene, t * tile, out, scratch);
        if let Some(report) = progress {
            let pixels = out.len() / count;
            let now = done.fetch_add(pixels, Ordering::Relaxed) + pixels;
            report(now, total);
        }
    });
    if count == 1 {
        return vec![shaded];
    }
    (0..count).into_par_iter().map(|k| shaded.iter().skip(k).step_by(count).copied().collect()).collect()
}

/// Render one image per light (the default settings), in order.
pub fn render_many(
    model: &dyn Reflectance,
    camera: &Camera,
    geometry: &Geometry,
    lights: &[Light],
) -> Vec<Vec<[f32; 3]>> {
    let settings = RenderSettings::default();
    let batch = batch_size(geometry.len());
    lights
        .chunks(batch)
        .flat_map(|some| render_lights(model, camera, geometry, some, &settings, None, None))
        .collect()
}

/// How many lights to shade per [`render_lights`] pass for images of `pixels` pixels: up to 32
/// (a SIMD group of one pixel's queries), fewer for large images so that a pass holds at most
/// 2²⁴ pixel-lights (about 400 MB with the images it returns).
pub fn batch_size(pixels: usize) -> usize {
    ((1usize << 24) / pixels.max(1)).clamp(1, 32)
}

/// Per-job buffers of [`shade_tile`].
#[derive(Default)]
struct Scratch {
    queries: Vec<ShadingPoint>,
    /// Per lit (pixel, light): its offset in the tile's output, the light, and the factor
    /// `s · cos θi` (without `E`).
    lit: Vec<(usize, usize, f32)>,
    brdf: Vec<[f32; 3]>,
}

/// What the images are rendered from.
struct Scene<'a> {
    model: &'a dyn Reflectance,
    camera: &'a Camera,
    geometry: &'a Geometry,
    lights: &'a [Light],
    clamp_negative: bool,
    shadows: Option<&'a dyn Occluder>,
}

/// Shade the pixels from `start` on (`out` holds every light of each, pixel-major) with one
/// `eval_batch` call.
fn shade_tile(scene: &Scene<'_>, start: usize, out: &mut [[f32; 3]], scratch: &mut Scratch) {
    let Scene { model, camera, geometry, lights, clamp_negative, shadows } = *scene;
    let count = lights.len();
    let ambient = model.has_ambient();
    let Scratch { queries, lit, brdf } = scratch;
    queries.clear();
    lit.clear();
    out.fill([0.0; 3]);
    for (offset, pixel) in out.chunks_exact_mut(count).enumerate() {
        let i = start + offset;
        if !geometry.mask[i] {
            continue;
        }
        let xy = geometry.surface[i];
        let xy = [xy[0] as f64, xy[1] as f64];
        if ambient {
            let a = model.ambient_at(xy);
            for (value, light) in pixel.iter_mut().zip(lights) {
                *value = std::array::from_fn(|k| {
                    if a[k].is_finite() {
                        light.intensity[k] * a[k].max(0.0)
                    } else {
                        0.0
                    }
                });
            }
        }
        let Some(n) = Vec3::from_f32(geometry.normal[i]).try_normalize() else { continue };
        let p = Vec3::from_f32(geometry.position[i]);
        let v = camera.towards(p);
        for (j, light) in lights.iter().enumerate() {
            let (l, scale) = light.towards(p);
            let cos_i = n.dot(l);
            if cos_i.is_nan() || cos_i <= 0.0 {
                continue; // attached shadow
            }
            if shadows.is_some_and(|s| s.occluded(i, l)) {
                continue; // cast shadow
            }
            queries.push(ShadingPoint { xy, n, l, v });
            lit.push((offset * count + j, j, (scale * cos_i) as f32));
        }
    }
    if queries.is_empty() {
        return;
    }
    brdf.clear();
    brdf.resize(queries.len(), [0.0; 3]);
    model.eval_batch(queries, brdf);
    for (&(at, j, factor), f) in lit.iter().zip(brdf.iter()) {
        let intensity = lights[j].intensity;
        for k in 0..3 {
            let value = if clamp_negative { f[k].max(0.0) } else { f[k] };
            // A model must not return NaN; if one does, a black pixel is safer than a NaN image.
            out[at][k] += if value.is_finite() { intensity[k] * factor * value } else { 0.0 };
        }
    }
}

/// `v` rotated about the world `y` axis by `degrees` (right-handed: `+z` turns towards `+x`).
pub fn rotate_about_y(v: Vec3, degrees: f64) -> Vec3 {
    AboutY::new(degrees).apply(v)
}

/// A rotation about `+y` by a fixed angle, its sine and cosine computed once (for loops that
/// rotate many directions by the same angle); the same rotation as [`rotate_about_y`].
#[derive(Clone, Copy, Debug)]
pub struct AboutY {
    sin: f64,
    cos: f64,
}

impl AboutY {
    /// The rotation by `degrees` (`+z` turns towards `+x` for a positive angle).
    pub fn new(degrees: f64) -> AboutY {
        let (sin, cos) = degrees.to_radians().sin_cos();
        AboutY { sin, cos }
    }

    /// `v` rotated.
    #[inline]
    pub fn apply(self, v: Vec3) -> Vec3 {
        Vec3::new(self.cos * v.x + self.sin * v.z, v.y, -self.sin * v.x + self.cos * v.z)
    }
}

/// The camera rotated about the world `y` axis through the origin by `degrees` (see
/// [`rotate_about_y`]): an orthographic camera's direction turns, a pinhole camera's position moves.
pub fn rotate_view(camera: &Camera, degrees: f64) -> Camera {
    match *camera {
        Camera::Orthographic { direction } => {
            Camera::Orthographic { direction: rotate_about_y(direction, degrees) }
        }
        Camera::Perspective { position } => {
            Camera::Perspective { position: rotate_about_y(position, degrees) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_about_y_turns_z_towards_x_and_keeps_length() {
        let r = rotate_about_y(Vec3::Z, 90.0);
        assert!((r - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        let v = Vec3::new(0.3, -0.7, 0.2);
        let back = rotate_about_y(rotate_about_y(v, 37.0), -37.0);
        assert!((back - v).length() < 1e-12);
        assert!((rotate_about_y(v, 123.0).length() - v.length()).abs() < 1e-12);
    }
}
