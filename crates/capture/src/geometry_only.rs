//! A capture without its pixels: what rendering needs (geometry, camera, the images' names, roles
//! and lights, the previews' exposure) read without opening a single image.
//!
//! A 512² synthetic capture holds ~100 MB of EXRs; `render` needs none of them, so reading them
//! dominated its run time. [`load_capture_geometry`] reads the same directories as
//! [`crate::load_capture`] with the same geometry and light checks, and skips the images (their
//! own checks — size, finite pixels, usable inputs — are the fitting commands' business).

use crate::types::CaptureGeometry;
use crate::{diligent, manifest};
use refshare_core::Result;
use std::path::Path;

/// Read the geometry of a capture directory of either kind (as [`crate::load_capture`] accepts),
/// without its images.
pub fn load_capture_geometry(dir: &Path) -> Result<CaptureGeometry> {
    if dir.is_file() && dir.file_name().is_some_and(|n| n == manifest::MANIFEST_NAME) {
        return manifest::read_geometry_only(dir.parent().unwrap_or(Path::new(".")));
    }
    if manifest::manifest_path(dir).is_file() {
        manifest::read_geometry_only(dir)
    } else if dir.is_dir() && diligent::is_diligent_dir(dir) {
        diligent::read_geometry_only(dir)
    } else {
        // Not a capture: the full reader's message says what was expected.
        crate::load_capture(dir).map(|c| CaptureGeometry::of(&c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{scratch, sphere_capture};

    #[test]
    fn geometry_only_read_agrees_with_the_full_read_and_skips_images() {
        let dir = scratch("geometry-only");
        let cap = sphere_capture(9, 7, &[[0.0, 0.0, 1.0], [0.6, 0.0, 0.8]]);
        manifest::write(&cap, &dir, serde_json::Value::Null).unwrap();
        let full = crate::load_capture(&dir).unwrap();
        let only = load_capture_geometry(&dir).unwrap();
        assert_eq!(only, CaptureGeometry::of(&full));
        // The pixels are not read: a damaged image does not matter here, and does for a full read.
        let image = dir.join(manifest::exr_file_name(&cap.images[1].name));
        std::fs::write(&image, b"not an exr").unwrap();
        assert!(crate::load_capture(&dir).is_err());
        assert_eq!(load_capture_geometry(&dir).unwrap(), only);
    }

    #[test]
    fn diligent_geometry_only_matches_the_full_read_but_for_the_exposure() {
        let mini = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/diligent-ball-mini");
        let full = CaptureGeometry::of(&crate::load_capture(&mini).unwrap());
        let only = load_capture_geometry(&mini).unwrap();
        assert_eq!(only.preview_exposure, None);
        assert_eq!(CaptureGeometry { preview_exposure: full.preview_exposure, ..only }, full);
    }

    #[test]
    fn geometry_only_read_refuses_bad_geometry_and_lights() {
        let dir = scratch("geometry-only-bad");
        let cap = sphere_capture(6, 6, &[[0.0, 0.0, 1.0]]);
        manifest::write(&cap, &dir, serde_json::Value::Null).unwrap();
        let path = dir.join(manifest::MANIFEST_NAME);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace("\"preview_exposure\"", "\"preview_exposure\": -1, \"x\""))
            .unwrap();
        let msg = load_capture_geometry(&dir).unwrap_err().to_string();
        assert!(msg.contains("capture.json"), "{msg}");
        std::fs::write(&path, text.replace("\"intensity\": [\n        1.0", "\"intensity\": [\n        0.0"))
            .unwrap();
        let msg = load_capture_geometry(&dir).unwrap_err().to_string();
        assert!(msg.contains("intensity") && msg.contains("> 0"), "{msg}");
        std::fs::remove_file(dir.join("normal.exr")).unwrap();
        let msg = load_capture_geometry(&dir).unwrap_err().to_string();
        assert!(msg.contains("normal.exr"), "{msg}");
    }
}
