//! The in-memory capture: images + per-image light + camera + per-pixel geometry.
//!
//! Invariants (checked by [`Capture::validate`], which every reader calls):
//! - every image and every geometry plane has `width × height` pixels, row-major, row 0 at the top;
//! - pixel values are finite, linear radiance (already divided by the light intensity only if the
//!   reader says so: see [`Light::intensity`]);
//! - normals inside the mask are unit length (within 1e-3) and finite;
//! - the mask selects at least one pixel.

use refshare_core::{Error, Result, Vec3};
use std::path::PathBuf;

/// Where a light is.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum LightKind {
    /// A distant light; `direction` is the unit vector *towards* the light.
    Directional {
        /// Unit vector from the surface towards the light.
        direction: Vec3,
    },
    /// A point light at `position` (world units); irradiance falls off as `1/d²`.
    Point {
        /// World position of the light.
        position: Vec3,
    },
}

/// One light: where it is and its RGB intensity (irradiance at normal incidence for a directional
/// light, radiant intensity for a point light).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Light {
    /// Position or direction.
    #[serde(flatten)]
    pub kind: LightKind,
    /// RGB intensity, each channel > 0.
    pub intensity: [f32; 3],
}

impl Light {
    /// A directional light of the given unit direction and RGB intensity.
    pub fn directional(direction: Vec3, intensity: [f32; 3]) -> Light {
        Light { kind: LightKind::Directional { direction }, intensity }
    }

    /// Unit direction from the surface point `p` towards the light, and the irradiance scale
    /// (1 for directional lights, `1/d²` for point lights).
    pub fn towards(&self, p: Vec3) -> (Vec3, f64) {
        match self.kind {
            LightKind::Directional { direction } => (direction, 1.0),
            LightKind::Point { position } => {
                let d = position - p;
                let d2 = d.dot(d).max(1e-300);
                (d / d2.sqrt(), 1.0 / d2)
            }
        }
    }
}

/// The camera that took every image of a capture (one fixed view per capture).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Camera {
    /// Orthographic; `direction` is the unit vector from the scene *towards* the camera
    /// (canonical: `+z`).
    Orthographic {
        /// Unit vector towards the camera.
        direction: Vec3,
    },
    /// Pinhole camera at `position`; the view direction at a surface point is towards it.
    Perspective {
        /// Centre of projection, world units.
        position: Vec3,
    },
}

impl Camera {
    /// The canonical camera: orthographic, on `+z` looking down `−z`.
    pub const CANONICAL: Camera = Camera::Orthographic { direction: Vec3::Z };

    /// Unit direction from surface point `p` towards the camera.
    pub fn towards(&self, p: Vec3) -> Vec3 {
        match *self {
            Camera::Orthographic { direction } => direction,
            Camera::Perspective { position } => (position - p).try_normalize().unwrap_or(Vec3::Z),
        }
    }
}

/// Per-pixel geometry of the object as seen by the capture's camera. All planes `width × height`,
/// row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// True where the pixel sees the object.
    pub mask: Vec<bool>,
    /// Unit outward normals (world frame); meaningful inside the mask.
    pub normal: Vec<[f32; 3]>,
    /// World positions; meaningful inside the mask. For an orthographic height field without
    /// depth, `z` may be 0: only point lights and perspective cameras read positions.
    pub position: Vec<[f32; 3]>,
    /// Surface coordinates `(x, y)` in `[0, 1]²`.
    pub surface: Vec<[f32; 2]>,
}

impl Geometry {
    /// Number of pixels (`width × height`).
    pub fn len(&self) -> usize {
        self.width * self.height
    }
    /// True when the image has no pixels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Number of pixels inside the mask.
    pub fn mask_count(&self) -> usize {
        self.mask.iter().filter(|&&m| m).count()
    }
    /// An orthographic height field seen from `+z`: `mask` and `normal` per pixel, positions and
    /// surface coordinates from the image plane ([`Geometry::image_plane_position`],
    /// [`Geometry::image_plane_surface`]).
    pub fn image_plane(width: usize, height: usize, mask: Vec<bool>, normal: Vec<[f32; 3]>) -> Geometry {
        Geometry {
            width,
            height,
            mask,
            normal,
            position: Geometry::image_plane_position(width, height),
            surface: Geometry::image_plane_surface(width, height),
        }
    }

    /// World positions of an orthographic image plane when no depth is known: pixel centres at a
    /// pitch of `1 / max(width, height)` (so aspect is kept), `x` to the right, `y` *up* (row 0 at
    /// the top has the largest `y`), `z = 0`. Only point lights and perspective cameras read
    /// positions, so this is enough for directional lights with an orthographic camera.
    pub fn image_plane_position(width: usize, height: usize) -> Vec<[f32; 3]> {
        let pitch = 1.0 / width.max(height).max(1) as f32;
        let mut p = Vec::with_capacity(width * height);
        for r in 0..height {
            for c in 0..width {
                p.push([(c as f32 + 0.5) * pitch, (height as f32 - r as f32 - 0.5) * pitch, 0.0]);
            }
        }
        p
    }
    /// Surface coordinates of an orthographic height field: pixel centres scaled to `[0, 1]²`,
    /// `x` to the right, `y` *up* (row 0 is `y = 1`).
    pub fn image_plane_surface(width: usize, height: usize) -> Vec<[f32; 2]> {
        let mut s = Vec::with_capacity(width * height);
        for r in 0..height {
            for c in 0..width {
                let x = (c as f32 + 0.5) / width as f32;
                let y = 1.0 - (r as f32 + 0.5) / height as f32;
                s.push([x, y]);
            }
        }
        s
    }
}

/// Whether an image of a capture is meant for fitting, for testing, or neither said.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImageRole {
    /// Marked as a fitting input.
    Input,
    /// Marked as a held-out test image.
    Test,
    /// Not marked (e.g. a DiLiGenT capture): the command line chooses.
    #[default]
    Unmarked,
}

/// One image of a capture and the light it was taken under.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureImage {
    /// Name (file name without directory, e.g. `001.png` or `input-03.exr`), used by `--inputs`.
    pub name: String,
    /// Where it was read from (for error messages); empty for in-memory captures.
    pub path: PathBuf,
    /// Input, test, or unmarked.
    pub role: ImageRole,
    /// The light.
    pub light: Light,
    /// Linear RGB radiance, row-major, row 0 at the top, `width × height`.
    pub pixels: Vec<[f32; 3]>,
    /// Per-channel value at or above which a pixel is saturated (`None`: never saturated, as in
    /// synthetic f32 data). In the same units as `pixels`.
    pub saturation: Option<[f32; 3]>,
    /// The same view and light through a camera polariser crossed with the light's: the diffuse
    /// reflection alone, in the units of `pixels` (`None`: no such exposure). `pixels − cross` is
    /// taken as the specular part, so the cross exposure must carry the image's diffuse level:
    /// with ideal polarisers and the image itself taken through a parallel polariser both carry
    /// half the diffuse light (`parallel = D/2 + S`, `cross = D/2`) and no scaling is needed
    /// (docs/capture-format.md, "Polarization pairs").
    pub cross_polarized: Option<Vec<[f32; 3]>>,
}

/// A capture: one camera, per-pixel geometry, and images under known lights.
#[derive(Clone, Debug, PartialEq)]
pub struct Capture {
    /// Where it was read from (directory), for messages and provenance.
    pub source: PathBuf,
    /// The camera.
    pub camera: Camera,
    /// Per-pixel geometry.
    pub geometry: Geometry,
    /// The images.
    pub images: Vec<CaptureImage>,
    /// What the reader left out or changed, in words for the user (e.g. DiLiGenT pixels without
    /// a normal taken out of the mask); empty for most captures. Commands print them as warnings.
    pub notes: Vec<String>,
}

impl Capture {
    /// Image width.
    pub fn width(&self) -> usize {
        self.geometry.width
    }
    /// Image height.
    pub fn height(&self) -> usize {
        self.geometry.height
    }
    /// Index of the image called `name`.
    pub fn find_image(&self, name: &str) -> Option<usize> {
        self.images.iter().position(|im| im.name == name)
    }
    /// One exposure for every preview of a capture, so previews can be compared by eye: the 99th
    /// percentile of the brightest channel over the mask pixels of all images maps to 1.
    pub fn preview_exposure(&self) -> f32 {
        let mut peaks: Vec<f32> = self
            .images
            .iter()
            .flat_map(|im| {
                im.pixels
                    .iter()
                    .zip(&self.geometry.mask)
                    .filter(|(_, &m)| m)
                    .map(|(p, _)| p[0].max(p[1]).max(p[2]))
            })
            .collect();
        if peaks.is_empty() {
            return 1.0;
        }
        let k = ((peaks.len() - 1) as f64 * 0.99).round() as usize;
        let (_, &mut p99, _) = peaks.select_nth_unstable_by(k, f32::total_cmp);
        if p99 > 0.0 && p99.is_finite() {
            1.0 / p99
        } else {
            1.0
        }
    }

    /// Indices of the images with the given role.
    pub fn with_role(&self, role: ImageRole) -> Vec<usize> {
        (0..self.images.len()).filter(|&i| self.images[i].role == role).collect()
    }

    /// Check the invariants listed in the module documentation; errors name the file or field.
    pub fn validate(&self) -> Result<()> {
        let g = &self.geometry;
        let n = g.len();
        let src = &self.source;
        g.validate(src)?;
        if self.images.is_empty() {
            return Err(Error::format(src, "the capture has no images"));
        }
        for im in &self.images {
            let at = if im.path.as_os_str().is_empty() { src.join(&im.name) } else { im.path.clone() };
            if im.pixels.len() != n {
                return Err(Error::format(
                    &at,
                    format!("image has {} pixels, expected {}x{} = {n}", im.pixels.len(), g.width, g.height),
                ));
            }
            if let Some(i) = im.pixels.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
                return Err(Error::format(
                    &at,
                    format!("non-finite pixel value at (row {}, column {})", i / g.width, i % g.width),
                ));
            }
            im.light.validate(&at)?;
            if let Some(cross) = &im.cross_polarized {
                check_cross_polarized(cross, n, g.width, &at)?;
            }
        }
        Ok(())
    }

    /// The capture's polarization pairs as two captures of the same geometry and lights: the
    /// diffuse one (each image's cross-polarized exposure) and the specular one (`image − cross`,
    /// at least 0). `None` when no image has a cross-polarized exposure; an error naming the
    /// first image without one when only some have.
    pub fn polarization_pair(&self) -> Result<Option<(Capture, Capture)>> {
        let Some(diffuse) = self.paired_part(&|_, d| d)? else { return Ok(None) };
        let specular = self.paired_part(&|p, d| std::array::from_fn(|k| (p[k] - d[k]).max(0.0)))?;
        Ok(Some((diffuse, specular.expect("paired like the diffuse part"))))
    }

    /// The diffuse half of [`Capture::polarization_pair`] alone.
    pub fn diffuse_part(&self) -> Result<Option<Capture>> {
        self.paired_part(&|_, d| d)
    }

    /// The capture whose every pixel is `of(image, cross)`, the images' cross exposures dropped
    /// (see [`Capture::polarization_pair`]).
    fn paired_part(&self, of: &dyn Fn([f32; 3], [f32; 3]) -> [f32; 3]) -> Result<Option<Capture>> {
        let paired = self.images.iter().filter(|im| im.cross_polarized.is_some()).count();
        if paired == 0 {
            return Ok(None);
        }
        if let Some(im) = self.images.iter().find(|im| im.cross_polarized.is_none()) {
            return Err(Error::invalid(
                "cross_polarized",
                format!(
                    "{paired} of {} images of {} have a cross-polarized exposure, {} has none: \
                     pair every image or none",
                    self.images.len(),
                    self.source.display(),
                    im.name
                ),
            ));
        }
        // A pixel saturated in the image has no measured specular part: both halves carry the
        // saturation level there, so sample extraction leaves the pair out together.
        let part = |im: &CaptureImage| -> Vec<[f32; 3]> {
            let cross = im.cross_polarized.as_ref().expect("checked above");
            im.pixels
                .iter()
                .zip(cross)
                .map(|(&p, &d)| match im.saturation {
                    Some(s) if (0..3).any(|k| p[k] >= s[k]) => s,
                    _ => of(p, d),
                })
                .collect()
        };
        // Field by field: `..clone()` would copy every image's pixels only to replace them.
        let images = self
            .images
            .iter()
            .map(|im| CaptureImage {
                name: im.name.clone(),
                path: im.path.clone(),
                role: im.role,
                light: im.light,
                pixels: part(im),
                saturation: im.saturation,
                cross_polarized: None,
            })
            .collect();
        let (source, camera, geometry) = (self.source.clone(), self.camera, self.geometry.clone());
        Ok(Some(Capture { source, camera, geometry, images, notes: self.notes.clone() }))
    }
}

/// A cross-polarized exposure has the image's size and finite values that are not negative.
fn check_cross_polarized(cross: &[[f32; 3]], n: usize, width: usize, at: &std::path::Path) -> Result<()> {
    if cross.len() != n {
        return Err(Error::format(
            at,
            format!("cross-polarized exposure has {} pixels, expected {n}", cross.len()),
        ));
    }
    if let Some(i) = cross.iter().position(|p| !p.iter().all(|c| c.is_finite() && *c >= 0.0)) {
        return Err(Error::format(
            at,
            format!(
                "cross-polarized exposure: negative or non-finite value at (row {}, column {})",
                i / width,
                i % width
            ),
        ));
    }
    Ok(())
}

impl Geometry {
    /// Check the geometry invariants of the module documentation (plane sizes, a non-empty mask,
    /// unit normals inside it); errors name `src`.
    pub fn validate(&self, src: &std::path::Path) -> Result<()> {
        let g = self;
        let n = g.len();
        if n == 0 {
            return Err(Error::format(src, "the capture has zero-size images"));
        }
        for (plane, len) in [
            ("mask", g.mask.len()),
            ("normal", g.normal.len()),
            ("position", g.position.len()),
            ("surface", g.surface.len()),
        ] {
            if len != n {
                return Err(Error::format(
                    src,
                    format!("{plane} map has {len} pixels, expected {}x{} = {n}", g.width, g.height),
                ));
            }
        }
        if g.mask_count() == 0 {
            return Err(Error::format(src, "the mask is empty: no pixel sees the object"));
        }
        for (i, (&m, nrm)) in g.mask.iter().zip(&g.normal).enumerate() {
            if !m {
                continue;
            }
            let len = Vec3::from_f32(*nrm).length();
            if !(len.is_finite() && (len - 1.0).abs() < 1e-3) {
                return Err(Error::format(
                    src,
                    format!(
                        "normal at pixel (row {}, column {}) has length {len:.4}, expected unit length",
                        i / g.width,
                        i % g.width
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl Light {
    /// Check that the intensity is finite and positive and the direction unit (or the position
    /// finite); errors name `at` (the image the light belongs to).
    pub fn validate(&self, at: &std::path::Path) -> Result<()> {
        if !self.intensity.iter().all(|&c| c.is_finite() && c > 0.0) {
            return Err(Error::format(
                at,
                format!("light intensity {:?} must be finite and > 0", self.intensity),
            ));
        }
        match self.kind {
            LightKind::Directional { direction } => {
                let len = direction.length();
                if !(len.is_finite() && (len - 1.0).abs() < 1e-3) {
                    return Err(Error::format(
                        at,
                        format!("light direction has length {len:.4}, expected unit length"),
                    ));
                }
            }
            LightKind::Point { position } => {
                if !position.is_finite() {
                    return Err(Error::format(at, "point light position is not finite"));
                }
            }
        }
        Ok(())
    }
}

/// One image of a capture, without its pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageInfo {
    /// Name, as in [`crate::CaptureImage::name`].
    pub name: String,
    /// Input, test, or unmarked.
    pub role: ImageRole,
    /// The light.
    pub light: Light,
}

/// A capture's geometry, camera and image list, without its pixels ([`crate::geometry_only`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureGeometry {
    /// Where it was read from.
    pub source: PathBuf,
    /// The camera.
    pub camera: Camera,
    /// Per-pixel geometry (validated as a full read validates it).
    pub geometry: Geometry,
    /// The images, in the capture's order.
    pub images: Vec<ImageInfo>,
    /// The exposure of the capture's previews ([`Capture::preview_exposure`]) when the directory
    /// records it (manifests written by refshare do); `None` when only the pixels can tell.
    pub preview_exposure: Option<f32>,
    /// The reader's notes, as [`Capture::notes`].
    pub notes: Vec<String>,
}

impl CaptureGeometry {
    /// The geometry-only view of a capture already in memory (its exposure computed).
    pub fn of(capture: &Capture) -> CaptureGeometry {
        CaptureGeometry {
            source: capture.source.clone(),
            camera: capture.camera,
            geometry: capture.geometry.clone(),
            images: capture
                .images
                .iter()
                .map(|im| ImageInfo { name: im.name.clone(), role: im.role, light: im.light })
                .collect(),
            preview_exposure: Some(capture.preview_exposure()),
            notes: capture.notes.clone(),
        }
    }
}
