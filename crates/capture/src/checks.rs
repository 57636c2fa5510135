//! Checks every capture reader runs after [`Capture::validate`]: the images marked `input` must
//! be usable for fitting, not only well-formed (a fit checks the images it is given the same way).
//! Other images are measurements too: a dark or unlit *test* image is a valid (if easy) one.
//!
//! Rules for an input (documented in docs/capture-format.md):
//! - *all-dark*: an image in which no pixel inside the mask has any channel > 0 is an error;
//! - *all-saturated*: an image with a saturation level in which every pixel inside the mask has a
//!   channel at or above it is an error;
//! - *below the horizon*: an image whose light has `n · l ≤ 0` at every pixel inside the mask
//!   (for a directional light with the canonical camera and a visible surface, this is what a
//!   light with `z ≤ 0` does to a surface that faces the camera) is an error.
//!
//! Each error names the image's file and the problem.

use crate::types::{Capture, Geometry, ImageRole, Light, LightKind};
use refshare_core::{Error, Result, Vec3};
use std::path::{Path, PathBuf};

/// The geometry rules every reader shares: the mask selects at least one pixel (`mask_path` is
/// named otherwise) and every normal inside it is finite and of unit length within 1e-3
/// (`normal_path` is named otherwise, with the pixel). Planes are row-major, `width` wide.
pub fn check_mask_and_normals(
    mask: &[bool],
    normal: &[[f32; 3]],
    width: usize,
    mask_path: &Path,
    normal_path: &Path,
) -> Result<()> {
    if !mask.iter().any(|&m| m) {
        return Err(Error::format(mask_path, "the mask is empty: no pixel is inside"));
    }
    for (i, (&m, n)) in mask.iter().zip(normal).enumerate() {
        let len = Vec3::from_f32(*n).length();
        if m && !(len.is_finite() && (len - 1.0).abs() < 1e-3) {
            return Err(Error::format(
                normal_path,
                format!(
                    "normal at (row {}, column {}) has length {len:.4}, expected unit length inside the mask",
                    i / width,
                    i % width
                ),
            ));
        }
    }
    Ok(())
}

/// Below this length a normal is taken for "no normal here" rather than a wrong one: a zero
/// vector stored as a 16-bit PNG decodes to a length of about 3e-5, and no normal of a real
/// surface is this short, so the threshold only separates holes from normals.
pub const NO_NORMAL_LENGTH: f64 = 1e-3;

/// Take out of `mask` the pixels whose normal is zero-length (below [`NO_NORMAL_LENGTH`]) or not
/// finite, and say how many there were, as a note naming `normal_path`, or `None` when there were
/// none. For the DiLiGenT readers: DiLiGenT's own `Normal_gt.mat` files have such holes inside
/// `mask.png` (pot2 has 73 among 35,278 pixels), and a published benchmark is read as published,
/// whereas a refshare manifest is written by its user and stays strict
/// ([`check_mask_and_normals`]). A mask left empty by this is an error naming `normal_path`.
/// Normals of any other length are left for [`check_mask_and_normals`] to refuse.
pub fn drop_missing_normals(
    mask: &mut [bool],
    normal: &[[f32; 3]],
    mask_path: &Path,
    normal_path: &Path,
) -> Result<Option<String>> {
    let inside = mask.iter().filter(|&&m| m).count();
    let mut dropped = 0;
    for (m, n) in mask.iter_mut().zip(normal) {
        let len = Vec3::from_f32(*n).length();
        // Negated as a whole so that a NaN length, which fails every comparison, counts as missing.
        if *m && !(len.is_finite() && len >= NO_NORMAL_LENGTH) {
            *m = false;
            dropped += 1;
        }
    }
    if dropped == 0 {
        return Ok(None);
    }
    // The mask sits beside the normals; its file name is enough once the normals' path is given.
    let mask_name =
        mask_path.file_name().map_or(mask_path.display().to_string(), |n| n.to_string_lossy().into());
    let what = format!(
        "{dropped} of the {inside} pixels inside {mask_name} have a zero-length or non-finite normal"
    );
    if dropped == inside {
        return Err(Error::format(normal_path, format!("{what}: no pixel with a normal is left")));
    }
    Ok(Some(format!("{}: {what}; they are left out of the mask", normal_path.display())))
}

/// Where an image of `capture` came from, for messages.
pub(crate) fn image_path(capture: &Capture, index: usize) -> PathBuf {
    let im = &capture.images[index];
    if im.path.as_os_str().is_empty() {
        capture.source.join(&im.name)
    } else {
        im.path.clone()
    }
}

/// Run the usability checks of the module documentation on every image marked `input`.
pub fn check_images_usable(capture: &Capture) -> Result<()> {
    for index in capture.with_role(ImageRole::Input) {
        check_input_usable(capture, index)?;
    }
    Ok(())
}

/// Run the usability checks of the module documentation on image `index`, as a fitting input.
pub fn check_input_usable(capture: &Capture, index: usize) -> Result<()> {
    let g = &capture.geometry;
    let im = &capture.images[index];
    let inside = || g.mask.iter().zip(&im.pixels).filter(|(&m, _)| m).map(|(_, p)| p);
    if !inside().any(|p| p.iter().any(|&c| c > 0.0)) {
        return Err(Error::format(
            image_path(capture, index),
            "image is all dark: no pixel inside the mask is brighter than 0 (an input needs light)",
        ));
    }
    if let Some(level) = im.saturation {
        if inside().all(|p| (0..3).any(|c| p[c] >= level[c])) {
            return Err(Error::format(
                image_path(capture, index),
                format!("image is saturated at every pixel inside the mask (saturation level {level:?})"),
            ));
        }
    }
    if !lights_any_pixel(g, &im.light) {
        return Err(Error::format(
            image_path(capture, index),
            format!(
                "{} is below the horizon of every normal inside the mask (n·l ≤ 0 everywhere)",
                describe_light(&im.light.kind)
            ),
        ));
    }
    Ok(())
}

/// True when `light` is above the horizon (`n·l > 0`) of at least one normal inside the mask.
pub fn lights_any_pixel(g: &Geometry, light: &Light) -> bool {
    g.mask.iter().zip(&g.normal).zip(&g.position).any(|((&m, n), p)| {
        m && {
            let (l, _) = light.towards(Vec3::from_f32(*p));
            Vec3::from_f32(*n).dot(l) > 0.0
        }
    })
}

/// `directional light towards (0, 0, -1)` / `point light at (1, 2, 3)`, for messages.
pub fn describe_light(kind: &LightKind) -> String {
    let v = |v: Vec3| format!("({}, {}, {})", v.x, v.y, v.z);
    match *kind {
        LightKind::Directional { direction } => format!("directional light towards {}", v(direction)),
        LightKind::Point { position } => format!("point light at {}", v(position)),
    }
}
