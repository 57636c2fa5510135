//! Environment maps: an HDR equirectangular (latitude–longitude) image of the radiance arriving
//! from every direction, read from OpenEXR.
//!
//! **Mapping** (the one of Mitsuba 3's `envmap` emitter with an identity `to_world`, in
//! refshare's world frame: x right, y up, z towards the canonical camera). A unit direction `d`
//! pointing *towards* the environment falls on
//!
//! ```text
//! u = atan2(d.x, −d.z) / 2π  (mod 1),      v = acos(d.y) / π,
//! column = ⌊u · W⌋,  row = ⌊v · H⌋          (row 0 at the top: d = +y)
//! ```
//!
//! so `+y` is the top row, `−y` the bottom row, `−z` (behind the object, away from the camera) the
//! left and right edges, and `+z` (towards the camera) the centre column; `+x` is at `u = 1/4`.
//! Texels are looked up by nearest texel (Mitsuba filters bilinearly; the two agree on texel
//! centres). The map must be 2:1 (`W = 2H`), finite and non-negative.

use crate::image_io::{read_image, BitDepth, Encoding};
use refshare_core::{Error, Result, Vec3};
use std::f64::consts::PI;
use std::path::Path;

/// An equirectangular environment map (module docs), radiance per texel, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMap {
    /// Width in texels (`2 × height`).
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// Linear RGB radiance per texel, row 0 at the top.
    pub texels: Vec<[f32; 3]>,
}

impl EnvMap {
    /// A map from texels, checked: 2:1, finite, non-negative. `what` names it in errors.
    pub fn new(width: usize, height: usize, texels: Vec<[f32; 3]>, what: &Path) -> Result<EnvMap> {
        if height == 0 || width != 2 * height {
            return Err(Error::format(
                what,
                format!("an environment map must be latitude-longitude, 2:1; this one is {width}x{height}"),
            ));
        }
        if texels.len() != width * height {
            return Err(Error::format(what, format!("{} texels for {width}x{height}", texels.len())));
        }
        if let Some(i) = texels.iter().position(|t| t.iter().any(|c| !(c.is_finite() && *c >= 0.0))) {
            return Err(Error::format(
                what,
                format!(
                    "texel (row {}, column {}) is {:?}: radiance must be finite and ≥ 0",
                    i / width,
                    i % width,
                    texels[i]
                ),
            ));
        }
        Ok(EnvMap { width, height, texels })
    }

    /// `(u, v)` of a direction towards the environment (module docs).
    pub fn uv_of(d: Vec3) -> (f64, f64) {
        let u = (d.x.atan2(-d.z) / (2.0 * PI)).rem_euclid(1.0);
        let v = d.y.clamp(-1.0, 1.0).acos() / PI;
        (u, v)
    }

    /// The unit direction at `(u, v)`: the inverse of [`EnvMap::uv_of`].
    pub fn direction_at(u: f64, v: f64) -> Vec3 {
        let (sin_t, cos_t) = (PI * v).sin_cos();
        let (sin_p, cos_p) = (2.0 * PI * u).sin_cos();
        Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p)
    }

    /// The texel index (`row · W + column`) that direction `d` falls on.
    pub fn texel_of(&self, d: Vec3) -> usize {
        let (u, v) = Self::uv_of(d);
        self.texel_at(u, v)
    }

    /// The texel index at map coordinates `(u, v)` (clamped into the map).
    pub fn texel_at(&self, u: f64, v: f64) -> usize {
        let col = ((u * self.width as f64) as usize).min(self.width - 1);
        let row = ((v * self.height as f64) as usize).min(self.height - 1);
        row * self.width + col
    }

    /// The radiance arriving from direction `d` (nearest texel).
    pub fn radiance(&self, d: Vec3) -> [f32; 3] {
        self.texels[self.texel_of(d)]
    }
}

/// Read an environment map from an OpenEXR file (HDR; 8- and 16-bit integer images are refused:
/// they cannot hold the sun's or a lamp's radiance).
pub fn read_envmap(path: &Path) -> Result<EnvMap> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext != "exr" {
        return Err(Error::format(path, "an environment map must be an HDR OpenEXR file (.exr)"));
    }
    let img = read_image(path, Encoding::Linear)?;
    if !matches!(img.bit_depth, BitDepth::F16 | BitDepth::F32) {
        return Err(Error::format(path, "an environment map must hold floating-point (HDR) radiance"));
    }
    EnvMap::new(img.width, img.height, img.pixels, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mapping_puts_the_axes_where_the_docs_say_and_inverts() {
        let at = |d: Vec3| EnvMap::uv_of(d);
        let close = |(a, b): (f64, f64), (c, d): (f64, f64)| (a - c).abs() < 1e-12 && (b - d).abs() < 1e-12;
        assert!(close(at(Vec3::new(0.0, 0.0, 1.0)), (0.5, 0.5)), "+z: centre column");
        assert!(close(at(Vec3::new(1.0, 0.0, 0.0)), (0.25, 0.5)), "+x: u = 1/4");
        assert!(close(at(Vec3::new(-1.0, 0.0, 0.0)), (0.75, 0.5)), "-x: u = 3/4");
        assert_eq!(at(Vec3::new(0.0, 1.0, 0.0)).1, 0.0, "+y: top row");
        assert_eq!(at(Vec3::new(0.0, -1.0, 0.0)).1, 1.0, "-y: bottom row");
        assert!(close(at(Vec3::new(0.0, 0.0, -1.0)), (0.0, 0.5)), "-z: the edge");
        for (u, v) in [(0.1, 0.2), (0.6, 0.7), (0.9, 0.45), (0.3, 0.99)] {
            let d = EnvMap::direction_at(u, v);
            assert!((d.length() - 1.0).abs() < 1e-12);
            assert!(close(EnvMap::uv_of(d), (u, v)), "({u}, {v})");
        }
    }

    #[test]
    fn bad_maps_are_errors_naming_the_problem() {
        let p = Path::new("sky.exr");
        let e = EnvMap::new(4, 4, vec![[1.0; 3]; 16], p).unwrap_err().to_string();
        assert!(e.contains("sky.exr") && e.contains("2:1"), "{e}");
        let mut t = vec![[1.0f32; 3]; 8];
        t[5] = [f32::NAN, 0.0, 0.0];
        let e = EnvMap::new(4, 2, t.clone(), p).unwrap_err().to_string();
        assert!(e.contains("row 1, column 1") && e.contains("finite"), "{e}");
        t[5] = [-1.0, 0.0, 0.0];
        assert!(EnvMap::new(4, 2, t, p).is_err());
        let e = read_envmap(Path::new("sky.png")).unwrap_err().to_string();
        assert!(e.contains("OpenEXR"), "{e}");
    }
}
