//! Test fixtures shared by this crate's unit tests: a small Lambertian sphere capture and scratch
//! folders.

use crate::types::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light};
use refshare_core::Vec3;
use std::path::{Path, PathBuf};

/// A scratch folder that is removed when the test that made it passes (kept after a failure, for
/// a look at what was written).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh, empty scratch folder unique to this process and `name`.
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("refshare-capture-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// A `w × h` orthographic view of a unit sphere (radius 0.45 of the image) with Lambertian
/// albedo varying over x, lit by the given directional lights; images are named `img-NN.exr`.
pub fn sphere_capture(w: usize, h: usize, lights: &[[f64; 3]]) -> Capture {
    let n = w * h;
    let (mut mask, mut normal) = (vec![false; n], vec![[0.0f32, 0.0, 1.0]; n]);
    for r in 0..h {
        for c in 0..w {
            let x = ((c as f64 + 0.5) / w as f64 - 0.5) / 0.45;
            let y = (0.5 - (r as f64 + 0.5) / h as f64) / 0.45;
            let d2 = x * x + y * y;
            if d2 < 1.0 {
                mask[r * w + c] = true;
                normal[r * w + c] = Vec3::new(x, y, (1.0 - d2).sqrt()).normalize().to_f32();
            }
        }
    }
    let geometry = Geometry::image_plane(w, h, mask, normal);
    let images = lights
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            let l = Vec3::from_array(l).normalize();
            let pixels = (0..n)
                .map(|p| {
                    let cos = Vec3::from_f32(geometry.normal[p]).dot(l).max(0.0) as f32;
                    let a = 0.3 + 0.5 * geometry.surface[p][0];
                    if geometry.mask[p] {
                        [a * cos, 0.8 * a * cos, 0.5 * cos]
                    } else {
                        [0.0; 3]
                    }
                })
                .collect();
            CaptureImage {
                name: format!("img-{i:02}.exr"),
                path: PathBuf::new(),
                role: if i % 2 == 0 { ImageRole::Input } else { ImageRole::Test },
                light: Light::directional(l, [1.0, 0.9, 1.1]),
                pixels,
                saturation: None,
                cross_polarized: None,
            }
        })
        .collect();
    Capture {
        source: PathBuf::from("in-memory"),
        camera: Camera::CANONICAL,
        geometry,
        images,
        notes: Vec::new(),
    }
}
