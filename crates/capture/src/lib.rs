//! Captures: photographs (or synthetic images) of an object with known geometry under known lights.
//!
//! This crate knows files and pixels, and nothing of how reflectance is modelled.
//!
//! - [`types`]: [`Capture`], [`CaptureImage`], [`Light`], [`Camera`], [`Geometry`].
//! - [`image_io`]: reading PNG (8/16-bit, linear or sRGB), OpenEXR (half/f32), TGA; writing EXR
//!   radiance and PNG previews.
//! - [`fsutil`]: atomic file writes (re-exported from `refshare-core`, where the model file uses them).
//! - [`manifest`]: refshare's own capture directory (`capture.json` + images).
//! - [`diligent`]: DiLiGenT's photometric-stereo layout.
//! - [`checks`]: the usability checks every reader runs (dark, saturated, unlit images).
//! - [`select`]: choosing spread-out input lights.
//! - [`pairing`]: which photo of one folder belongs to which of another (by number or order).
//!
//! [`load_capture`] reads either kind of directory; [`load_capture_geometry`] reads it without
//! its images (what rendering needs, [`geometry_only`]).

pub mod checks;
pub mod diligent;
pub mod diligent_mv;
pub mod envmap;
#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;
pub use refshare_core::fsutil;
pub mod geometry_only;
pub mod image_io;
pub mod manifest;
pub mod mesh;
pub mod multiview;
pub mod normal_mat;
pub mod pairing;
pub mod photos;
pub mod pinhole;
pub mod raycast;
pub mod select;
pub mod types;

#[cfg(test)]
mod test_support;

pub use geometry_only::load_capture_geometry;
pub use image_io::{BitDepth, Encoding, RgbImage};
pub use mesh::{read_mesh, write_obj, Mesh};
pub use multiview::{MultiView, View};
pub use pinhole::Pinhole;
pub use raycast::{view_geometry, MeshBvh, SurfaceDomain, ViewGeometry};
pub use select::spread_lights;
pub use types::{
    Camera, Capture, CaptureGeometry, CaptureImage, Geometry, ImageInfo, ImageRole, Light, LightKind,
};

use refshare_core::{Error, Result};
use std::path::Path;

/// Read a capture directory of either supported kind: a refshare manifest directory (has
/// `capture.json`) or a DiLiGenT directory (has `filenames.txt` and `light_directions.txt`).
/// A path to a `capture.json` file is taken as its directory. Anything else is an error that says
/// what was expected.
pub fn load_capture(dir: &Path) -> Result<Capture> {
    if dir.is_file() && dir.file_name().is_some_and(|n| n == manifest::MANIFEST_NAME) {
        return manifest::read(dir.parent().unwrap_or(Path::new(".")));
    }
    if !dir.is_dir() {
        let why = if dir.exists() { "is not a directory" } else { "does not exist" };
        return Err(Error::format(dir, format!("capture directory {why}")));
    }
    if manifest::manifest_path(dir).is_file() {
        manifest::read(dir)
    } else if diligent_mv::is_diligent_mv_dir(dir) {
        Err(Error::format(dir, "is a DiLiGenT-MV multi-view capture, and this needs a single-view one"))
    } else if diligent::is_diligent_dir(dir) {
        diligent::read(dir)
    } else {
        Err(Error::format(
            dir,
            "not a capture directory: expected capture.json (a refshare capture) or filenames.txt and \
             light_directions.txt (a DiLiGenT capture)",
        ))
    }
}

/// How many views a capture folder (or its manifest) holds, by its files alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaptureKind {
    /// A single view: a version-1 manifest, a DiLiGenT object, or anything else (whose reading
    /// then says what is wrong).
    OneView,
    /// Several views of a mesh: a version-2 manifest or a DiLiGenT-MV object folder.
    Views,
}

/// Which kind of capture `path` (a folder or its `capture.json`) is ([`CaptureKind`]).
pub fn capture_kind(path: &Path) -> CaptureKind {
    let folder = if path.is_file() { path.parent().unwrap_or(Path::new(".")) } else { path };
    if multiview::is_version_2(path) || diligent_mv::is_diligent_mv_dir(folder) {
        CaptureKind::Views
    } else {
        CaptureKind::OneView
    }
}

/// Read a multi-view capture directory of either supported kind: a version-2 refshare manifest
/// ([`multiview::read`]) or a DiLiGenT-MV object folder ([`diligent_mv::read`]).
pub fn load_multiview(dir: &Path) -> Result<MultiView> {
    let dir = if dir.is_file() { dir.parent().unwrap_or(Path::new(".")) } else { dir };
    if diligent_mv::is_diligent_mv_dir(dir) {
        return diligent_mv::read(dir);
    }
    let single = manifest::manifest_path(dir).is_file() || diligent::is_diligent_dir(dir);
    if single && !multiview::is_version_2(dir) {
        return Err(Error::format(
            dir,
            "is a single-view capture, and this needs a multi-view one (a version-2 capture.json or a \
             DiLiGenT-MV object folder)",
        ));
    }
    multiview::read(dir)
}

#[cfg(test)]
mod load_tests {
    use super::*;
    use crate::test_support::{scratch, sphere_capture};

    #[test]
    fn load_capture_detects_each_kind_and_explains_failures() {
        let dir = scratch("load");
        let cap = sphere_capture(8, 8, &[[0.0, 0.0, 1.0]]);
        manifest::write(&cap, &dir, serde_json::Value::Null).unwrap();
        assert_eq!(load_capture(&dir).unwrap().images[0].pixels, cap.images[0].pixels);
        let via_file = load_capture(&dir.join(manifest::MANIFEST_NAME)).unwrap();
        assert_eq!(via_file.geometry, cap.geometry);
        let mini = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/diligent-ball-mini");
        assert_eq!(load_capture(&mini).unwrap().images.len(), 8);
        let empty = scratch("load-empty");
        let msg = load_capture(&empty).unwrap_err().to_string();
        assert!(msg.contains("capture.json") && msg.contains("filenames.txt"), "{msg}");
        let msg = load_capture(&empty.join("nope")).unwrap_err().to_string();
        assert!(msg.contains("nope") && msg.contains("does not exist"), "{msg}");
        // Each reader refuses the other's captures, saying which kind it found.
        for single in [dir.as_ref(), mini.as_path()] {
            let msg = load_multiview(single).err().expect("a single-view capture is refused").to_string();
            assert!(msg.contains("is a single-view capture") && msg.contains("multi-view"), "{msg}");
        }
    }
}
