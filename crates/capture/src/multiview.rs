//! Multi-view captures: `capture.json` version 2 (docs/capture-format.md §7, docs/multiview.md):
//! a mesh, calibrated pinhole views, and images each taken from one view under one light.
//!
//! In memory a multi-view capture is a [`MultiView`]: the mesh, its BVH, and one [`View`] per
//! camera whose `capture` is an ordinary single-view [`Capture`] — the camera as
//! [`Camera::Perspective`] at the pinhole's centre, the geometry cast from the mesh
//! ([`view_geometry`]) and that view's images. So every single-view path (sample extraction,
//! rendering, scoring) runs per view unchanged, and the views share the mesh's surface
//! coordinates. Image names are their file paths relative to the capture directory
//! (`v00/l00.exr`), unique across views.

use crate::checks::check_images_usable;
use crate::fsutil::atomic_write;
use crate::image_io::{self, Encoding};
use crate::manifest::{LightJson, SaturationJson, FORMAT_NAME, MANIFEST_NAME};
use crate::mesh::{read_mesh, Mesh};
use crate::pinhole::Pinhole;
use crate::raycast::{view_geometry, MeshBvh, SurfaceDomain};
use crate::types::{Camera, Capture, CaptureImage, ImageRole, Light};
use refshare_core::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The manifest version of multi-view captures.
pub const FORMAT_VERSION: u32 = crate::manifest::MULTIVIEW_FORMAT_VERSION;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestV2 {
    format: String,
    version: u32,
    mesh: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    surface: Option<SurfaceDomain>,
    views: Vec<ViewJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    encoding: Option<Encoding>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    saturation: Option<SaturationJson>,
    images: Vec<ImageV2>,
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    provenance: serde_json::Value,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ViewJson {
    name: String,
    width: usize,
    height: usize,
    camera: CameraV2,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum CameraV2 {
    Pinhole(Pinhole),
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImageV2 {
    file: String,
    view: String,
    #[serde(default, skip_serializing_if = "is_unmarked")]
    role: ImageRole,
    light: LightJson,
    intensity: [f32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    saturation: Option<SaturationJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    encoding: Option<Encoding>,
}

fn is_unmarked(role: &ImageRole) -> bool {
    *role == ImageRole::Unmarked
}

/// One calibrated view of a multi-view capture.
#[derive(Clone, Debug)]
pub struct View {
    /// The view's name (`views[].name`).
    pub name: String,
    /// Its camera.
    pub camera: Pinhole,
    /// The view as a single-view capture: perspective camera at the pinhole's centre, geometry
    /// cast from the mesh, this view's images (possibly none).
    pub capture: Capture,
    /// The mesh triangle each pixel sees (`u32::MAX`: background).
    pub triangle: Vec<u32>,
}

/// A multi-view capture: a mesh, its BVH, the surface coordinates shared by all views, the views.
pub struct MultiView {
    /// The capture directory.
    pub source: PathBuf,
    /// The mesh.
    pub mesh: Mesh,
    /// Its BVH, for shadow rays.
    pub bvh: MeshBvh,
    /// Which surface coordinates the views' pixels carry.
    pub domain: SurfaceDomain,
    /// The views, in manifest order.
    pub views: Vec<View>,
    /// The manifest's `provenance`.
    pub provenance: serde_json::Value,
}

impl MultiView {
    /// The view called `name`.
    pub fn view(&self, name: &str) -> Option<&View> {
        self.views.iter().find(|v| v.name == name)
    }

    /// `(view index, image index)` of every image, in view order.
    pub fn all_images(&self) -> Vec<(usize, usize)> {
        self.views
            .iter()
            .enumerate()
            .flat_map(|(v, view)| (0..view.capture.images.len()).map(move |i| (v, i)))
            .collect()
    }

    /// `(view, image)` of the image called `name`.
    pub fn find_image(&self, name: &str) -> Option<(usize, usize)> {
        self.all_images().into_iter().find(|&(v, i)| self.views[v].capture.images[i].name == name)
    }
}

/// True when the directory (or `capture.json` path) holds a version-2 manifest.
pub fn is_version_2(dir: &Path) -> bool {
    let path = if dir.is_file() { dir.to_path_buf() } else { dir.join(MANIFEST_NAME) };
    crate::manifest::manifest_version(&path).ok() == Some(FORMAT_VERSION as u64)
}

/// A view's geometry from the mesh, as a single-view capture without images.
pub fn cast_view(
    mesh: &Mesh,
    bvh: &MeshBvh,
    name: &str,
    camera: &Pinhole,
    size: (usize, usize),
    domain: SurfaceDomain,
    source: &Path,
) -> Result<View> {
    let vg = view_geometry(mesh, bvh, camera, size.0, size.1, domain, &format!("view {name}"))?;
    let capture = Capture {
        source: source.to_path_buf(),
        camera: Camera::Perspective { position: camera.centre() },
        geometry: vg.geometry,
        images: Vec::new(),
        notes: Vec::new(),
    };
    Ok(View { name: name.to_string(), camera: *camera, capture, triangle: vg.triangle })
}

fn parse(path: &Path) -> Result<ManifestV2> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let m: ManifestV2 =
        serde_json::from_str(&text).map_err(|e| Error::format(path, format!("invalid manifest: {e}")))?;
    if m.format != FORMAT_NAME {
        return Err(Error::format(
            path,
            format!("field `format` is {:?}, expected {FORMAT_NAME:?}", m.format),
        ));
    }
    if m.version != FORMAT_VERSION {
        return Err(Error::format(
            path,
            format!("field `version` is {}, expected {FORMAT_VERSION}", m.version),
        ));
    }
    if m.views.is_empty() {
        return Err(Error::format(path, "field `views` is empty"));
    }
    if m.images.is_empty() {
        return Err(Error::format(path, "field `images` is empty"));
    }
    Ok(m)
}

/// Read a version-2 capture directory: the mesh, every view's geometry by ray casting, every
/// image; validate each view and check its input images are usable. Errors name the file or field.
pub fn read(dir: &Path) -> Result<MultiView> {
    let manifest_path = dir.join(MANIFEST_NAME);
    let m = parse(&manifest_path)?;
    let mesh = read_mesh(&dir.join(&m.mesh))?;
    let domain = m.surface.unwrap_or_else(|| SurfaceDomain::default_for(&mesh));
    if domain == SurfaceDomain::Uv && mesh.uvs.is_none() {
        return Err(Error::format(
            &manifest_path,
            format!("field `surface` is \"uv\" but {} has no texture coordinates", m.mesh),
        ));
    }
    let bvh = MeshBvh::new(&mesh);
    let mut views: Vec<View> = Vec::with_capacity(m.views.len());
    for (k, vj) in m.views.iter().enumerate() {
        if views.iter().any(|v| v.name == vj.name) {
            return Err(Error::format(
                &manifest_path,
                format!("views[{k}]: a second view is called {:?}", vj.name),
            ));
        }
        let CameraV2::Pinhole(camera) = &vj.camera;
        camera.validate(&format!("{}: views[{k}] ({}) camera", manifest_path.display(), vj.name))?;
        views.push(cast_view(&mesh, &bvh, &vj.name, camera, (vj.width, vj.height), domain, dir)?);
    }
    for (i, ij) in m.images.iter().enumerate() {
        let Some(view) = views.iter_mut().find(|v| v.name == ij.view) else {
            return Err(Error::format(
                &manifest_path,
                format!("images[{i}]: view {:?} is not among `views`", ij.view),
            ));
        };
        view.capture.images.push(read_image(dir, &m, ij)?);
    }
    let names: Vec<&str> =
        views.iter().flat_map(|v| v.capture.images.iter().map(|im| im.name.as_str())).collect();
    if let Some(dup) = names.iter().enumerate().find(|(k, n)| names[..*k].contains(n)) {
        return Err(Error::format(&manifest_path, format!("a second image is called {}", dup.1)));
    }
    for view in &views {
        if !view.capture.images.is_empty() {
            view.capture.validate()?;
            check_images_usable(&view.capture)?;
        }
    }
    Ok(MultiView { source: dir.to_path_buf(), mesh, bvh, domain, views, provenance: m.provenance })
}

fn read_image(dir: &Path, m: &ManifestV2, ij: &ImageV2) -> Result<CaptureImage> {
    let path = dir.join(&ij.file);
    let view = m.views.iter().find(|v| v.name == ij.view).expect("checked by the caller");
    let img = image_io::read_image(&path, ij.encoding.or(m.encoding).unwrap_or_default())?;
    if (img.width, img.height) != (view.width, view.height) {
        return Err(Error::format(
            &path,
            format!(
                "image is {}x{}, expected {}x{} (the size of view {})",
                img.width, img.height, view.width, view.height, view.name
            ),
        ));
    }
    let saturation = ij
        .saturation
        .or(m.saturation)
        .map(SaturationJson::rgb)
        .or(img.bit_depth.default_saturation().map(|s| [s; 3]));
    Ok(CaptureImage {
        name: ij.file.replace('\\', "/"),
        path,
        role: ij.role,
        light: Light { kind: ij.light.kind(), intensity: ij.intensity },
        pixels: img.pixels,
        saturation,
        cross_polarized: None,
    })
}

/// Write a multi-view capture: `mesh_file` (already in `dir`, relative name), `capture.json`
/// with the views' cameras, and each image as f32 EXR at its name (`<view>/<file>.exr`). Image
/// names must be relative paths without `..`; the manifest is written last.
pub fn write(mv: &MultiView, dir: &Path, mesh_file: &str) -> Result<()> {
    let mut images = Vec::new();
    for view in &mv.views {
        let g = &view.capture.geometry;
        for im in &view.capture.images {
            let rel = Path::new(&im.name);
            if rel.is_absolute() || rel.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
                return Err(Error::invalid(
                    format!("image name {:?}", im.name),
                    "must be a relative path inside the capture",
                ));
            }
            let path = dir.join(rel);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
            }
            image_io::write_exr(&path, g.width, g.height, &im.pixels)?;
            images.push(ImageV2 {
                file: im.name.clone(),
                view: view.name.clone(),
                role: im.role,
                light: LightJson::of(im.light.kind),
                intensity: im.light.intensity,
                saturation: im.saturation.map(SaturationJson::Rgb),
                encoding: None,
            });
        }
    }
    let manifest = ManifestV2 {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        mesh: mesh_file.into(),
        surface: Some(mv.domain),
        views: mv
            .views
            .iter()
            .map(|v| ViewJson {
                name: v.name.clone(),
                width: v.capture.width(),
                height: v.capture.height(),
                camera: CameraV2::Pinhole(v.camera),
            })
            .collect(),
        encoding: None,
        saturation: None,
        images,
        provenance: mv.provenance.clone(),
    };
    atomic_write(&dir.join(MANIFEST_NAME), |out| {
        serde_json::to_writer_pretty(&mut *out, &manifest)?;
        std::io::Write::write_all(out, b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::scratch;
    use refshare_core::Vec3;

    fn square() -> Mesh {
        let positions = vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        let uvs = Some(positions.iter().map(|p| [(p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0]).collect());
        Mesh { source: PathBuf::new(), positions, triangles: vec![[0, 1, 2], [0, 2, 3]], normals: None, uvs }
    }

    /// A one-view capture of the square under a point light, written and read back.
    fn written(dir: &Path) -> MultiView {
        let mesh = square();
        crate::mesh::write_obj(&mesh, &dir.join("object.obj")).unwrap();
        let bvh = MeshBvh::new(&mesh);
        let cam = Pinhole::look_at(
            Vec3::new(0.0, 0.0, 4.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            40.0,
            24,
            20,
        )
        .unwrap();
        let mut view = cast_view(&mesh, &bvh, "v00", &cam, (24, 20), SurfaceDomain::Uv, dir).unwrap();
        let light = Light {
            kind: crate::LightKind::Point { position: Vec3::new(0.5, 0.5, 3.0) },
            intensity: [2.0; 3],
        };
        let pixels =
            view.capture.geometry.mask.iter().map(|&m| if m { [0.1, 0.2, 0.3] } else { [0.0; 3] }).collect();
        view.capture.images.push(CaptureImage {
            name: "v00/l00.exr".into(),
            path: PathBuf::new(),
            role: ImageRole::Input,
            light,
            pixels,
            saturation: None,
            cross_polarized: None,
        });
        let mv = MultiView {
            source: dir.to_path_buf(),
            mesh,
            bvh,
            domain: SurfaceDomain::Uv,
            views: vec![view],
            provenance: serde_json::json!({"scene": "test"}),
        };
        write(&mv, dir, "object.obj").unwrap();
        mv
    }

    #[test]
    fn a_written_multiview_capture_reads_back() {
        let dir = scratch("mv-roundtrip");
        let mv = written(&dir);
        assert!(is_version_2(&dir));
        let back = read(&dir).unwrap();
        assert_eq!(back.views.len(), 1);
        let (a, b) = (&mv.views[0], &back.views[0]);
        assert_eq!(a.camera, b.camera);
        assert_eq!(a.capture.geometry, b.capture.geometry);
        assert_eq!(a.capture.images[0].pixels, b.capture.images[0].pixels);
        assert_eq!(a.capture.images[0].light, b.capture.images[0].light);
        assert_eq!(b.capture.images[0].name, "v00/l00.exr");
        assert_eq!(back.find_image("v00/l00.exr"), Some((0, 0)));
        assert_eq!(back.provenance["scene"], "test");
        let msg = crate::load_capture(&dir).unwrap_err().to_string();
        assert!(msg.contains("multi-view"), "{msg}");
    }

    #[test]
    fn bad_multiview_manifests_are_errors_naming_the_field() {
        let dir = scratch("mv-bad");
        written(&dir);
        let good = std::fs::read_to_string(dir.join(MANIFEST_NAME)).unwrap();
        let cases = [
            ("\"view\": \"v00\"", "\"view\": \"v99\"", "v99"),
            ("\"name\": \"v00\"", "\"name\": \"v00\", \"extra\": 1", "extra"),
            ("\"object.obj\"", "\"missing.obj\"", "missing.obj"),
            ("\"fx\": ", "\"fx\": -", "fx"),
            ("\"width\": 24", "\"width\": 25", "25x20"),
            ("\"uv\"", "\"texels\"", "texels"),
        ];
        for (from, to, want) in cases {
            assert!(good.contains(from), "{from}");
            std::fs::write(dir.join(MANIFEST_NAME), good.replacen(from, to, 1)).unwrap();
            let msg = read(&dir).map(|_| ()).unwrap_err().to_string();
            assert!(msg.contains(want), "{from} -> {to}: {msg}");
        }
    }
}
