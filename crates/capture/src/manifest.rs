//! refshare's own capture directory: `capture.json` plus image files.
//!
//! This is what `refshare synth` writes and the generic route for users' own data: images in any
//! format [`crate::image_io`] reads, a normal map (EXR, 16-bit PNG or `.npy`), a mask, and the
//! lights in the JSON. The format is versioned (`"format": "refshare-capture", "version": 1`) and
//! documented field by field in `docs/capture-format.md`.
//!
//! [`write`] stores radiance as f32 EXR (lossless), geometry as f32 EXR + an 8-bit mask PNG, and
//! sRGB previews under `preview/`; every file is written atomically and `capture.json` last, so a
//! directory with a manifest is complete. [`read`] gives back exactly what was written.

use crate::checks::check_images_usable;
use crate::fsutil::atomic_write;
use crate::image_io::{self, Encoding};
use crate::types::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light, LightKind};
use crate::types::{CaptureGeometry, ImageInfo};
use refshare_core::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The manifest's file name inside a capture directory.
pub const MANIFEST_NAME: &str = "capture.json";
/// The value of the manifest's `format` field.
pub const FORMAT_NAME: &str = "refshare-capture";
/// The manifest version this code writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// The version of a multi-view manifest (`crate::multiview`), which this reader refuses by name.
pub const MULTIVIEW_FORMAT_VERSION: u32 = 2;

/// `capture.json`, as stored.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    format: String,
    version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    width: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height: Option<usize>,
    camera: CameraJson,
    geometry: GeometryJson,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    encoding: Option<Encoding>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    saturation: Option<SaturationJson>,
    images: Vec<ImageJson>,
    /// The exposure of `preview/` (written by [`write`]), so that a render can match the previews
    /// without reading every image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    preview_exposure: Option<f32>,
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    provenance: serde_json::Value,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum CameraJson {
    Orthographic { direction: [f64; 3] },
    Perspective { position: [f64; 3] },
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub(crate) enum LightJson {
    Directional { direction: [f64; 3] },
    Point { position: [f64; 3] },
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryJson {
    normal: String,
    mask: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    position: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    surface: Option<String>,
}

/// A saturation level: one value for all channels, or one per channel.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub(crate) enum SaturationJson {
    Level(f32),
    Rgb([f32; 3]),
}

impl SaturationJson {
    pub(crate) fn rgb(self) -> [f32; 3] {
        match self {
            SaturationJson::Level(v) => [v; 3],
            SaturationJson::Rgb(v) => v,
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImageJson {
    file: String,
    #[serde(default, skip_serializing_if = "is_unmarked")]
    role: ImageRole,
    light: LightJson,
    intensity: [f32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    saturation: Option<SaturationJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    encoding: Option<Encoding>,
    /// The image's cross-polarized exposure (same view, same light, diffuse only), read with the
    /// image's encoding ([`CaptureImage::cross_polarized`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cross_polarized: Option<String>,
}

fn is_unmarked(role: &ImageRole) -> bool {
    *role == ImageRole::Unmarked
}

/// The file an image's cross-polarized exposure is written to: `a.exr` → `a.cross.exr`.
pub fn cross_file_name(image_file: &str) -> String {
    Path::new(image_file).with_extension("cross.exr").to_string_lossy().into_owned()
}

/// The file an image called `name` is written to: the name itself when it ends in `.exr`,
/// otherwise the name with its extension replaced by `.exr` (`a.png` → `a.exr`).
pub fn exr_file_name(name: &str) -> String {
    if name.to_ascii_lowercase().ends_with(".exr") {
        name.to_string()
    } else {
        Path::new(name).with_extension("exr").to_string_lossy().into_owned()
    }
}

fn check_plain_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && !name.contains(['/', '\\'])
        && name != "."
        && name != ".."
        && name != MANIFEST_NAME
        && !name.starts_with('.');
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            format!("image name {name:?}"),
            "must be a plain file name (no folders, not hidden, not capture.json)",
        ))
    }
}

/// Write `capture` as a capture directory `dir` (created if missing): `capture.json`,
/// `normal.exr`, `mask.png`, `position.exr`, `surface.exr`, one f32 EXR per image (see
/// [`exr_file_name`]) and 8-bit sRGB previews in `preview/` (one exposure for all images).
/// `provenance` is stored as given (use `serde_json::Value::Null` for none). The capture is
/// validated first; image names must be plain, distinct file names.
pub fn write(capture: &Capture, dir: &Path, provenance: serde_json::Value) -> Result<()> {
    capture.validate()?;
    let g = &capture.geometry;
    let (w, h) = (g.width, g.height);
    let mut files = Vec::with_capacity(capture.images.len());
    for im in &capture.images {
        check_plain_name(&im.name)?;
        let file = exr_file_name(&im.name);
        if files.contains(&file) || ["normal.exr", "position.exr", "surface.exr"].contains(&file.as_str()) {
            return Err(Error::invalid(
                format!("image name {:?}", im.name),
                format!("its file {file} is used by another image or by the geometry"),
            ));
        }
        files.push(file);
    }
    let cross_files: Vec<Option<String>> = capture
        .images
        .iter()
        .zip(&files)
        .map(|(im, f)| im.cross_polarized.as_ref().map(|_| cross_file_name(f)))
        .collect();
    for (im, cross) in capture.images.iter().zip(&cross_files) {
        if let Some(cross) = cross.as_ref().filter(|c| files.contains(c)) {
            return Err(Error::invalid(
                format!("image name {:?}", im.name),
                format!("its cross-polarized file {cross} is another image's"),
            ));
        }
    }
    let preview_dir = dir.join("preview");
    std::fs::create_dir_all(&preview_dir).map_err(|e| Error::io(&preview_dir, e))?;

    image_io::write_exr(&dir.join("normal.exr"), w, h, &g.normal)?;
    image_io::write_mask_png(&dir.join("mask.png"), w, h, &g.mask)?;
    image_io::write_exr(&dir.join("position.exr"), w, h, &g.position)?;
    let surface: Vec<[f32; 3]> = g.surface.iter().map(|s| [s[0], s[1], 0.0]).collect();
    image_io::write_exr(&dir.join("surface.exr"), w, h, &surface)?;
    image_io::write_normal_png(&preview_dir.join("normal.png"), w, h, &g.normal, &g.mask)?;

    let exposure = capture.preview_exposure();
    let mut images = Vec::with_capacity(capture.images.len());
    for ((im, file), cross_file) in capture.images.iter().zip(&files).zip(cross_files) {
        image_io::write_exr(&dir.join(file), w, h, &im.pixels)?;
        if let (Some(cross), Some(name)) = (&im.cross_polarized, &cross_file) {
            image_io::write_exr(&dir.join(name), w, h, cross)?;
        }
        let preview = Path::new(file).with_extension("png");
        image_io::write_png_preview(&preview_dir.join(preview), w, h, &im.pixels, exposure)?;
        images.push(ImageJson {
            file: file.clone(),
            role: im.role,
            light: LightJson::of(im.light.kind),
            intensity: im.light.intensity,
            saturation: im.saturation.map(SaturationJson::Rgb),
            encoding: None,
            cross_polarized: cross_file,
        });
    }
    let manifest = ManifestFile {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        width: Some(w),
        height: Some(h),
        camera: match capture.camera {
            Camera::Orthographic { direction } => {
                CameraJson::Orthographic { direction: direction.to_array() }
            }
            Camera::Perspective { position } => CameraJson::Perspective { position: position.to_array() },
        },
        geometry: GeometryJson {
            normal: "normal.exr".into(),
            mask: "mask.png".into(),
            position: Some("position.exr".into()),
            surface: Some("surface.exr".into()),
        },
        encoding: None,
        saturation: None,
        images,
        preview_exposure: Some(exposure),
        provenance,
    };
    atomic_write(&dir.join(MANIFEST_NAME), |out| {
        serde_json::to_writer_pretty(&mut *out, &manifest)?;
        std::io::Write::write_all(out, b"\n")
    })
}

impl LightJson {
    pub(crate) fn kind(&self) -> LightKind {
        match *self {
            LightJson::Directional { direction } => {
                LightKind::Directional { direction: Vec3::from_array(direction) }
            }
            LightJson::Point { position } => LightKind::Point { position: Vec3::from_array(position) },
        }
    }
    pub(crate) fn of(kind: LightKind) -> LightJson {
        match kind {
            LightKind::Directional { direction } => {
                LightJson::Directional { direction: direction.to_array() }
            }
            LightKind::Point { position } => LightJson::Point { position: position.to_array() },
        }
    }
}

/// The `version` of the manifest `capture.json` at `path` (read without the rest of the schema),
/// so that a reader can pick the version's schema.
pub fn manifest_version(path: &Path) -> Result<u64> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Error::format(path, format!("invalid manifest: {e}")))?;
    value
        .get("version")
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| Error::format(path, "field `version` is missing or not a whole number"))
}

fn parse_manifest(path: &Path) -> Result<ManifestFile> {
    if manifest_version(path).ok() == Some(MULTIVIEW_FORMAT_VERSION as u64) {
        return Err(Error::format(
            path,
            "a version-2 (multi-view) capture: read it with refshare's multi-view reader (`fit`, `eval` \
             and `render` do; from Python, `refshare.load_views`)",
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    // serde_json's message carries the line and column of the problem.
    let manifest: ManifestFile =
        serde_json::from_str(&text).map_err(|e| Error::format(path, format!("invalid manifest: {e}")))?;
    if manifest.format != FORMAT_NAME {
        return Err(Error::format(
            path,
            format!("field `format` is {:?}, expected {FORMAT_NAME:?}", manifest.format),
        ));
    }
    if manifest.version != FORMAT_VERSION {
        return Err(Error::format(
            path,
            format!("field `version` is {}, this refshare reads version {FORMAT_VERSION}", manifest.version),
        ));
    }
    Ok(manifest)
}

/// The `provenance` object of the capture directory `dir` (`Null` when absent).
pub fn read_provenance(dir: &Path) -> Result<serde_json::Value> {
    Ok(parse_manifest(&dir.join(MANIFEST_NAME))?.provenance)
}

fn size_error(path: &Path, got: (usize, usize), want: (usize, usize), of: &str) -> Error {
    Error::format(
        path,
        format!("image is {}x{}, expected {}x{} (the size of {of})", got.0, got.1, want.0, want.1),
    )
}

fn read_geometry(dir: &Path, manifest: &ManifestFile, manifest_path: &Path) -> Result<Geometry> {
    // The optional maps decode on their own threads while the normal map and mask do (a render
    // reads nothing else); errors are still reported in the order of the checks below.
    std::thread::scope(|scope| {
        let spawn_read = |file: &Option<String>| {
            file.as_ref().map(|f| {
                let path = dir.join(f);
                scope.spawn(move || (image_io::read_image(&path, Encoding::Linear), path))
            })
        };
        let position = spawn_read(&manifest.geometry.position);
        let surface = spawn_read(&manifest.geometry.surface);
        let join = |h: std::thread::ScopedJoinHandle<'_, (Result<image_io::RgbImage>, PathBuf)>| {
            h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
        };
        read_geometry_with(dir, manifest, manifest_path, || position.map(join), || surface.map(join))
    })
}

type ReadResult = (Result<image_io::RgbImage>, PathBuf);

fn read_geometry_with(
    dir: &Path,
    manifest: &ManifestFile,
    manifest_path: &Path,
    position: impl FnOnce() -> Option<ReadResult>,
    surface: impl FnOnce() -> Option<ReadResult>,
) -> Result<Geometry> {
    let gj = &manifest.geometry;
    let normal_path = dir.join(&gj.normal);
    let (w, h, normal) = image_io::read_normal_map(&normal_path)?;
    for (field, value, got) in [("width", manifest.width, w), ("height", manifest.height, h)] {
        if let Some(v) = value {
            if v != got {
                return Err(Error::format(
                    manifest_path,
                    format!("field `{field}` is {v} but the normal map {} has {field} {got}", gj.normal),
                ));
            }
        }
    }
    let mask_path = dir.join(&gj.mask);
    let (mw, mh, mask) = image_io::read_mask(&mask_path)?;
    if (mw, mh) != (w, h) {
        return Err(size_error(&mask_path, (mw, mh), (w, h), &gj.normal));
    }
    crate::checks::check_mask_and_normals(&mask, &normal, w, &mask_path, &normal_path)?;
    let needs_position = matches!(manifest.camera, CameraJson::Perspective { .. })
        || manifest.images.iter().any(|im| matches!(im.light, LightJson::Point { .. }));
    let position = match position() {
        Some((img, path)) => {
            let img = img?;
            if (img.width, img.height) != (w, h) {
                return Err(size_error(&path, (img.width, img.height), (w, h), &gj.normal));
            }
            img.pixels
        }
        None if needs_position => {
            return Err(Error::format(
                manifest_path,
                "field `geometry.position` is required with a perspective camera or point lights",
            ))
        }
        None => Geometry::image_plane_position(w, h),
    };
    let surface = match surface() {
        Some((img, path)) => {
            let img = img?;
            if (img.width, img.height) != (w, h) {
                return Err(size_error(&path, (img.width, img.height), (w, h), &gj.normal));
            }
            img.pixels.iter().map(|p| [p[0], p[1]]).collect()
        }
        None => Geometry::image_plane_surface(w, h),
    };
    Ok(Geometry { width: w, height: h, mask, normal, position, surface })
}

fn read_camera(manifest: &ManifestFile, manifest_path: &Path) -> Result<Camera> {
    Ok(match manifest.camera {
        CameraJson::Orthographic { direction } => {
            let d = Vec3::from_array(direction);
            if !(d.is_finite() && (d.length() - 1.0).abs() < 1e-3) {
                return Err(Error::format(
                    manifest_path,
                    format!("field `camera.direction` has length {:.4}, expected unit length", d.length()),
                ));
            }
            Camera::Orthographic { direction: d }
        }
        CameraJson::Perspective { position } => Camera::Perspective { position: Vec3::from_array(position) },
    })
}

/// Read the capture directory `dir` (its `capture.json` and the files it names), validate it and
/// check that every image is usable (see [`crate::checks`]). Errors name the file or field.
pub fn read(dir: &Path) -> Result<Capture> {
    let manifest_path = dir.join(MANIFEST_NAME);
    let manifest = parse_manifest(&manifest_path)?;
    let geometry = read_geometry(dir, &manifest, &manifest_path)?;
    let (w, h) = (geometry.width, geometry.height);
    let camera = read_camera(&manifest, &manifest_path)?;
    if manifest.images.is_empty() {
        return Err(Error::format(&manifest_path, "field `images` is empty"));
    }
    let mut images = Vec::with_capacity(manifest.images.len());
    for (i, ij) in manifest.images.iter().enumerate() {
        let path = dir.join(&ij.file);
        let name = ij.name(i, &manifest_path)?;
        if images.iter().any(|im: &CaptureImage| im.name == name) {
            return Err(Error::format(
                &manifest_path,
                format!("images[{i}]: a second image is called {name}"),
            ));
        }
        let encoding = ij.encoding.or(manifest.encoding).unwrap_or_default();
        let img = image_io::read_image(&path, encoding)?;
        if (img.width, img.height) != (w, h) {
            return Err(size_error(&path, (img.width, img.height), (w, h), &manifest.geometry.normal));
        }
        // Integer images clip near their largest code value unless told otherwise.
        let saturation = ij
            .saturation
            .or(manifest.saturation)
            .map(SaturationJson::rgb)
            .or(img.bit_depth.default_saturation().map(|s| [s; 3]));
        let cross_polarized = match &ij.cross_polarized {
            Some(file) => {
                let cross_path = dir.join(file);
                let cross = image_io::read_image(&cross_path, encoding)?;
                if (cross.width, cross.height) != (w, h) {
                    return Err(size_error(
                        &cross_path,
                        (cross.width, cross.height),
                        (w, h),
                        &manifest.geometry.normal,
                    ));
                }
                Some(cross.pixels)
            }
            None => None,
        };
        images.push(CaptureImage {
            name,
            path,
            role: ij.role,
            light: ij.light(),
            pixels: img.pixels,
            saturation,
            cross_polarized,
        });
    }
    let capture = Capture { source: dir.to_path_buf(), camera, geometry, images, notes: Vec::new() };
    capture.validate()?;
    check_images_usable(&capture)?;
    Ok(capture)
}

impl ImageJson {
    fn light(&self) -> Light {
        Light { kind: self.light.kind(), intensity: self.intensity }
    }

    /// The image's name: its file name without folders.
    fn name(&self, i: usize, manifest_path: &Path) -> Result<String> {
        Path::new(&self.file).file_name().map(|n| n.to_string_lossy().into_owned()).ok_or_else(|| {
            Error::format(manifest_path, format!("images[{i}].file {:?} has no file name", self.file))
        })
    }
}

/// Everything of the capture directory `dir` but its pixels (see
/// [`crate::geometry_only`]): geometry, camera, each image's name, role and light, and the
/// preview exposure when the manifest records it. The images are not opened.
pub(crate) fn read_geometry_only(dir: &Path) -> Result<CaptureGeometry> {
    let manifest_path = dir.join(MANIFEST_NAME);
    let manifest = parse_manifest(&manifest_path)?;
    let geometry = read_geometry(dir, &manifest, &manifest_path)?;
    geometry.validate(dir)?;
    let camera = read_camera(&manifest, &manifest_path)?;
    if manifest.images.is_empty() {
        return Err(Error::format(&manifest_path, "field `images` is empty"));
    }
    let mut images: Vec<ImageInfo> = Vec::with_capacity(manifest.images.len());
    for (i, ij) in manifest.images.iter().enumerate() {
        let name = ij.name(i, &manifest_path)?;
        if images.iter().any(|im| im.name == name) {
            return Err(Error::format(
                &manifest_path,
                format!("images[{i}]: a second image is called {name}"),
            ));
        }
        let light = ij.light();
        light.validate(&dir.join(&ij.file))?;
        images.push(ImageInfo { name, role: ij.role, light });
    }
    if let Some(e) = manifest.preview_exposure.filter(|e| !(e.is_finite() && *e > 0.0)) {
        return Err(Error::format(
            &manifest_path,
            format!("field `preview_exposure` is {e}, expected a finite number > 0"),
        ));
    }
    Ok(CaptureGeometry {
        source: dir.to_path_buf(),
        camera,
        geometry,
        images,
        preview_exposure: manifest.preview_exposure,
        notes: Vec::new(),
    })
}

/// Where `capture.json` of `dir` is.
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join(MANIFEST_NAME)
}

#[cfg(test)]
mod tests;
