//! DiLiGenT's photometric-stereo layout (Shi et al., CVPR 2016), at any image size.
//!
//! A DiLiGenT directory holds:
//! - `filenames.txt`: one image file name per line (16-bit RGB PNG, linear);
//! - `light_directions.txt`: one `x y z` row per image, unit vector towards the light, x right,
//!   y up, z towards the camera — the same frame as refshare's world frame;
//! - `light_intensities.txt` (optional; all 1 when absent): one `r g b` row per image;
//! - `mask.png`: nonzero inside the object;
//! - `Normal_gt.mat`: MATLAB v5, variable `Normal_gt`, `rows × cols × 3` doubles, column-major
//!   (element `(i, j, k)` at `i + H·(j + W·k)`), unit normals inside the mask.
//!
//! A pixel of `mask.png` whose normal is zero-length or not finite (DiLiGenT's pot2 has 73) is
//! left out of the mask, counted in [`Capture::notes`]
//! ([`crate::checks::drop_missing_normals`]); a normal of any other length than 1 is an error.
//!
//! Conventions this reader applies (checked against the ball's photographs by the tests: pixels
//! brighten where `n · l` is large only with these):
//! - the normals' components are taken as stored: `x` right, `y` up, `z` towards the camera;
//! - each image is divided channel by channel by its light intensity, so the [`Light`] of every
//!   image has intensity `[1, 1, 1]` and pixels are radiance per unit light;
//! - a light direction whose length is within 1 % of 1 (the files keep 4 decimals) is
//!   normalized; further off is an error;
//! - a pixel whose 16-bit code is ≥ [`SATURATION_CODE`] in a channel is saturated there: each
//!   image's `saturation` is `SATURATION_CODE / 65535 / intensity` per channel, in pixel units;
//! - camera orthographic along `+z` ([`Camera::CANONICAL`]); surface coordinates and positions
//!   from the image plane ([`Geometry::image_plane_surface`], [`Geometry::image_plane_position`]).

use crate::image_io::{self, Encoding};
use crate::photos::{orthographic_capture, read_photo};
use crate::types::{Camera, Capture, Geometry, ImageRole, Light};
use crate::types::{CaptureGeometry, ImageInfo};
use refshare_core::{Error, Result, Vec3};
use std::path::Path;

pub use crate::image_io::SATURATION_CODE_16 as SATURATION_CODE;

/// Largest accepted deviation of a light direction's length from 1 before it is an error.
pub const LIGHT_LENGTH_TOLERANCE: f64 = 1e-2;

/// True when `dir` looks like a DiLiGenT directory (`filenames.txt` and `light_directions.txt`).
pub fn is_diligent_dir(dir: &Path) -> bool {
    dir.join("filenames.txt").is_file() && dir.join("light_directions.txt").is_file()
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// Non-empty lines, with their 1-based line numbers.
fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty())
}

/// Rows of exactly three finite numbers.
fn read_rows3(path: &Path) -> Result<Vec<[f64; 3]>> {
    let text = read_text(path)?;
    let mut rows = Vec::new();
    for (line_no, line) in lines(&text) {
        let values: Vec<&str> =
            line.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()).collect();
        let parsed: Option<Vec<f64>> =
            values.iter().map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite())).collect();
        match parsed {
            Some(v) if v.len() == 3 => rows.push([v[0], v[1], v[2]]),
            _ => {
                return Err(Error::format(
                    path,
                    format!("line {line_no}: expected three finite numbers, found {line:?}"),
                ))
            }
        }
    }
    Ok(rows)
}

pub use crate::normal_mat::read_normal_mat;

/// What a DiLiGenT directory says besides its photographs: the image names, the normalized light
/// directions, the intensity rows, the geometry and the notes for [`Capture::notes`]. Errors name
/// the file and line.
struct Layout {
    names: Vec<String>,
    lights: Vec<Light>,
    intensities: Vec<[f64; 3]>,
    geometry: Geometry,
    notes: Vec<String>,
}

fn read_layout(dir: &Path) -> Result<Layout> {
    let names_path = dir.join("filenames.txt");
    let names: Vec<String> = lines(&read_text(&names_path)?).map(|(_, l)| l.to_string()).collect();
    if names.is_empty() {
        return Err(Error::format(&names_path, "lists no images"));
    }
    let dirs_path = dir.join("light_directions.txt");
    let directions = read_rows3(&dirs_path)?;
    if directions.len() != names.len() {
        return Err(Error::format(
            &dirs_path,
            format!("has {} light rows but filenames.txt lists {} images", directions.len(), names.len()),
        ));
    }
    read_named_layout(dir, names, &directions)
}

/// A DiLiGenT folder whose image names are `001.png`, `002.png`, … one per light row, as
/// DiLiGenT-MV's view folders are laid out (they have no `filenames.txt`; one there is used).
pub(crate) fn read_numbered(dir: &Path) -> Result<Capture> {
    if dir.join("filenames.txt").is_file() {
        return read(dir);
    }
    let directions = read_rows3(&dir.join("light_directions.txt"))?;
    let names: Vec<String> = (1..=directions.len()).map(|i| format!("{i:03}.png")).collect();
    read_photos(dir, read_named_layout(dir, names, &directions)?)
}

fn read_named_layout(dir: &Path, names: Vec<String>, directions: &[[f64; 3]]) -> Result<Layout> {
    let dirs_path = dir.join("light_directions.txt");
    if names.is_empty() {
        return Err(Error::format(&dirs_path, "lists no lights"));
    }
    let intensities = read_intensities(&dir.join("light_intensities.txt"), names.len())?;

    let normal_path = dir.join("Normal_gt.mat");
    let (w, h, normal) = read_normal_mat(&normal_path)?;
    let mask_path = dir.join("mask.png");
    let (mw, mh, mut mask) = image_io::read_mask(&mask_path)?;
    if (mw, mh) != (w, h) {
        return Err(Error::format(&mask_path, format!("mask is {mw}x{mh} but Normal_gt.mat is {w}x{h}")));
    }
    let notes: Vec<String> =
        crate::checks::drop_missing_normals(&mut mask, &normal, &mask_path, &normal_path)?
            .into_iter()
            .collect();
    crate::checks::check_mask_and_normals(&mask, &normal, w, &mask_path, &normal_path)?;
    let mut lights = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let d = Vec3::from_array(directions[i]);
        let len = d.length();
        if (len - 1.0).abs() > LIGHT_LENGTH_TOLERANCE || !len.is_finite() {
            return Err(Error::format(
                &dirs_path,
                format!("row {} (image {name}): light direction has length {len:.4}, expected 1", i + 1),
            ));
        }
        // Pixels are divided by the intensity, so each light is of intensity 1.
        lights.push(Light::directional(d / len, [1.0; 3]));
    }
    Ok(Layout { names, lights, intensities, geometry: Geometry::image_plane(w, h, mask, normal), notes })
}

/// Read the DiLiGenT directory `dir` (see the module documentation), validate it and check that
/// every image is usable. Errors name the file (and line or pixel) and the problem.
pub fn read(dir: &Path) -> Result<Capture> {
    read_photos(dir, read_layout(dir)?)
}

/// The photographs a layout names, divided by their intensities, into a validated capture.
fn read_photos(dir: &Path, layout: Layout) -> Result<Capture> {
    let Layout { names, lights, intensities, geometry, notes } = layout;
    let (w, h) = (geometry.width, geometry.height);
    let mut images = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let intensity = intensities[i].map(|c| c as f32);
        let mut image = read_photo(&dir.join(name), Encoding::Linear, (w, h), "Normal_gt.mat", intensity)?;
        image.name = name.clone();
        image.light = lights[i];
        images.push(image);
    }
    let capture = orthographic_capture(dir, geometry, images)?;
    Ok(Capture { notes, ..capture })
}

/// Everything of the DiLiGenT directory `dir` but its photographs ([`crate::geometry_only`]);
/// the preview exposure is unknown without them.
pub(crate) fn read_geometry_only(dir: &Path) -> Result<CaptureGeometry> {
    let Layout { names, lights, geometry, notes, .. } = read_layout(dir)?;
    geometry.validate(dir)?;
    let images = names
        .into_iter()
        .zip(lights)
        .map(|(name, light)| ImageInfo { name, role: ImageRole::Unmarked, light })
        .collect();
    Ok(CaptureGeometry {
        source: dir.to_path_buf(),
        camera: Camera::CANONICAL,
        geometry,
        images,
        preview_exposure: None,
        notes,
    })
}

/// `light_intensities.txt`: one positive RGB row per image; all ones when the file is absent.
fn read_intensities(path: &Path, images: usize) -> Result<Vec<[f64; 3]>> {
    if !path.exists() {
        return Ok(vec![[1.0; 3]; images]);
    }
    let rows = read_rows3(path)?;
    if rows.len() != images {
        return Err(Error::format(path, format!("has {} rows for {images} images", rows.len())));
    }
    if let Some(i) = rows.iter().position(|r| r.iter().any(|&c| c <= 0.0)) {
        return Err(Error::format(path, format!("row {}: intensities must be > 0", i + 1)));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests;
