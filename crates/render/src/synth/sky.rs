//! A synthetic HDR environment: a sky gradient, a dim ground and a small bright sun, so that
//! environment lighting can be tested and benchmarked without downloading a map.
//!
//! Radiance (linear RGB) of a direction `d` (map frame, `+y` up), `e = d.y`:
//!
//! ```text
//! sky (e ≥ 0):    horizon · (1 − e)^2 + zenith · (1 − (1 − e)^2)     horizon (1.0, 0.95, 0.9), zenith (0.25, 0.45, 0.9)
//! ground (e < 0): (0.25, 0.2, 0.15) · (1 + e/2)
//! sun:            + sun_radiance on the disc of angular radius `sun_radius_deg` about `sun`
//! ```
//!
//! The defaults put a sun of radius 2.5° at elevation 45° whose irradiance (≈ 3.0 at normal
//! incidence) is comparable to the sky's (π·≈0.6): both the highlight and the soft light matter.

use refshare_capture::envmap::EnvMap;
use refshare_core::{Error, Result, Vec3};
use std::path::Path;

/// What the sky looks like.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkySpec {
    /// Map height in texels (width is twice this).
    pub height: usize,
    /// Direction towards the sun (map frame), normalized when used.
    pub sun: Vec3,
    /// Angular radius of the sun's disc, degrees (> 0).
    pub sun_radius_deg: f64,
    /// Radiance of the sun's disc (added to the sky), all channels.
    pub sun_radiance: f32,
}

impl Default for SkySpec {
    fn default() -> Self {
        SkySpec { height: 256, sun: Vec3::new(0.5, 1.0, 0.5), sun_radius_deg: 2.5, sun_radiance: 500.0 }
    }
}

/// The sky of `spec` (module docs) as an equirectangular map.
pub fn sky_map(spec: &SkySpec) -> Result<EnvMap> {
    let sun = spec.sun.try_normalize().ok_or_else(|| Error::invalid("sun", "the sun direction is zero"))?;
    if !(spec.sun_radius_deg > 0.0 && spec.sun_radius_deg < 90.0) {
        return Err(Error::invalid(
            "sun_radius",
            format!("{} is not in (0, 90) degrees", spec.sun_radius_deg),
        ));
    }
    if !(spec.sun_radiance.is_finite() && spec.sun_radiance >= 0.0) {
        return Err(Error::invalid("sun_radiance", format!("{} is not finite and ≥ 0", spec.sun_radiance)));
    }
    if spec.height == 0 || spec.height > 8192 {
        return Err(Error::invalid("height", format!("{} is not in 1..=8192", spec.height)));
    }
    let (w, h) = (2 * spec.height, spec.height);
    let cos_sun = spec.sun_radius_deg.to_radians().cos();
    let texels = (0..w * h)
        .map(|i| {
            let d =
                EnvMap::direction_at(((i % w) as f64 + 0.5) / w as f64, ((i / w) as f64 + 0.5) / h as f64);
            let mut c = background(d.y);
            if d.dot(sun) >= cos_sun {
                c.iter_mut().for_each(|x| *x += spec.sun_radiance);
            }
            c
        })
        .collect();
    EnvMap::new(w, h, texels, Path::new("<synthetic sky>"))
}

/// Sky gradient above the horizon, dim ground below (module docs).
fn background(e: f64) -> [f32; 3] {
    const HORIZON: [f64; 3] = [1.0, 0.95, 0.9];
    const ZENITH: [f64; 3] = [0.25, 0.45, 0.9];
    const GROUND: [f64; 3] = [0.25, 0.2, 0.15];
    if e >= 0.0 {
        let t = (1.0 - e) * (1.0 - e);
        std::array::from_fn(|k| (HORIZON[k] * t + ZENITH[k] * (1.0 - t)) as f32)
    } else {
        std::array::from_fn(|k| (GROUND[k] * (1.0 + e / 2.0)) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sun_is_where_the_spec_says_and_the_map_is_valid() {
        let spec = SkySpec { height: 64, ..SkySpec::default() };
        let map = sky_map(&spec).unwrap();
        assert_eq!((map.width, map.height), (128, 64));
        let sun = spec.sun.normalize();
        assert!(map.radiance(sun)[0] > 400.0, "{:?}", map.radiance(sun));
        assert!(map.radiance(Vec3::new(0.0, -1.0, 0.0))[0] < 0.3);
        let zenith = map.radiance(Vec3::new(0.0, 1.0, 0.0));
        assert!(zenith[2] > zenith[0], "blue zenith {zenith:?}");
        assert!(sky_map(&SkySpec { sun: Vec3::new(0.0, 0.0, 0.0), ..spec }).is_err());
    }
}
