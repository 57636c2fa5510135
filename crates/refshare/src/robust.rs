//! Real photographs: the thresholds and robust steps that noise-free synthetic data never needs,
//! each measured on the capture itself or chosen by validation on held-back *input* images.
//!
//! - **Saturation**: the capture reader records each image's level (DiLiGenT: 16-bit code
//!   ≥ 65535·0.995, see `refshare_capture::diligent`); [`measure_levels`] counts the pixels at it.
//!   On the DiLiGenT ball the sensor clips at code 65535 (335 of the 360 pixel·image occurrences
//!   ≥ 60000 sit exactly there; the rest step by 256 below it), so the 0.995 level catches
//!   the clipped highlight and nothing else.
//! - **Dark floor**: pixels inside the mask whose normal faces away from the light
//!   (`n·l < −0.05`, attached shadow) receive no direct light, so what they read is dark level,
//!   ambient light and noise. [`measure_levels`] takes the 99th percentile of their brightest
//!   channel as the floor under which a lit pixel is not trusted ([`photo_sample_options`]).
//!   Ball, all 48 images, 16-bit codes: median 73, p90 220, p99 440, max 991 (of 65535).
//! - **Cast shadows** (and dark interreflection-free outliers): [`crate::samples::reject_low_outliers`] (`SampleOptions::outlier_k`) fits a
//!   robust per-point Lambertian (the median BRDF value of the point's samples), and drops the
//!   samples darker than it by more than `k` robust standard deviations (1.4826 × the median
//!   absolute deviation of the relative residuals over the whole set), counting them in
//!   `SampleReport::outliers`. Only the *low* side is tested: a highlight raises a value far above
//!   any Lambertian fit and must be kept; interreflections (too bright) look like highlights to a
//!   per-point test and are left in.
//! - **Noise**: spline smoothing `ρ` of the RBF fits, and the rejection threshold, are chosen by
//!   validation on held-back input images (leave-one-out), never on test lights.

use crate::samples::SampleOptions;
use crate::stats::quantile;
use refshare_capture::Capture;
use refshare_core::Vec3;

/// `n·l` below which a pixel inside the mask is in attached shadow for [`measure_levels`]
/// (a margin below 0 so that normal errors near the terminator do not let direct light in).
pub const SHADOW_COS: f64 = -0.05;

/// What [`measure_levels`] found on a capture, in pixel units (radiance per unit light).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct LevelReport {
    /// Pixels inside the mask, summed over the measured images.
    pub masked_pixels: usize,
    /// Of those, pixels at or above their image's saturation level in some channel.
    pub saturated_pixels: usize,
    /// Pixels inside the mask in attached shadow (`n·l <` [`SHADOW_COS`]).
    pub shadow_pixels: usize,
    /// Median of the brightest channel over the attached-shadow pixels.
    pub shadow_median: f32,
    /// 99th percentile of the same: the dark floor.
    pub shadow_p99: f32,
}

/// Measure saturation and the dark level of the listed images (module docs).
pub fn measure_levels(capture: &Capture, images: &[usize]) -> LevelReport {
    let g = &capture.geometry;
    let mut report = LevelReport::default();
    let mut shadow = Vec::new();
    for &i in images.iter().filter(|&&i| i < capture.images.len()) {
        let im = &capture.images[i];
        for px in (0..g.len()).filter(|&px| g.mask[px]) {
            report.masked_pixels += 1;
            let p = im.pixels[px];
            if im.saturation.is_some_and(|s| (0..3).any(|c| p[c] >= s[c])) {
                report.saturated_pixels += 1;
            }
            let (l, _) = im.light.towards(Vec3::from_f32(g.position[px]));
            if Vec3::from_f32(g.normal[px]).dot(l) < SHADOW_COS {
                let m = p[0].max(p[1]).max(p[2]);
                if m.is_finite() {
                    shadow.push(m);
                }
            }
        }
    }
    report.shadow_pixels = shadow.len();
    if !shadow.is_empty() {
        report.shadow_median = quantile(&mut shadow, 0.5);
        report.shadow_p99 = quantile(&mut shadow, 0.99);
    }
    report
}

/// Sample options for a photograph: the defaults, plus the measured dark floor (when the capture
/// has attached-shadow pixels to measure it from).
pub fn photo_sample_options(levels: &LevelReport) -> SampleOptions {
    let floor = (levels.shadow_pixels > 0 && levels.shadow_p99 > 0.0).then_some(levels.shadow_p99);
    SampleOptions { dark_floor: floor, ..SampleOptions::default() }
}
