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
//! - **Cast shadows** (and dark interreflection-free outliers): [`reject_low_outliers`] fits a
//!   robust per-point Lambertian (the median BRDF value of the point's samples), and drops the
//!   samples darker than it by more than `k` robust standard deviations (1.4826 × the median
//!   absolute deviation of the relative residuals over the whole set), counting them in
//!   `SampleReport::outliers`. Only the *low* side is tested: a highlight raises a value far above
//!   any Lambertian fit and must be kept; interreflections (too bright) look like highlights to a
//!   per-point test and are left in.
//! - **Noise**: spline smoothing `ρ` of the RBF fits, and the rejection threshold, are chosen by
//!   validation on held-back input images (leave-one-out), never on test lights.

use crate::samples::{self, SampleOptions, SampleSet};
use refshare_capture::Capture;
use refshare_core::{Error, Result, Vec3};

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
        shadow.sort_unstable_by(f32::total_cmp);
        let at = |q: f64| shadow[((q * (shadow.len() - 1) as f64).round() as usize).min(shadow.len() - 1)];
        report.shadow_median = at(0.5);
        report.shadow_p99 = at(0.99);
    }
    report
}

/// Sample options for a photograph: the defaults, plus the measured dark floor (when the capture
/// has attached-shadow pixels to measure it from).
pub fn photo_sample_options(levels: &LevelReport) -> SampleOptions {
    let floor = (levels.shadow_pixels > 0 && levels.shadow_p99 > 0.0).then_some(levels.shadow_p99);
    SampleOptions { dark_floor: floor, ..SampleOptions::default() }
}

fn median(v: &mut [f32]) -> f32 {
    let mid = (v.len() - 1) / 2;
    *v.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// Drop the samples darker than their point's robust Lambertian fit by more than `k` robust
/// standard deviations (module docs); points with fewer than 3 samples are left alone. Returns
/// the kept samples with `report.outliers` and `report.kept` updated.
pub fn reject_low_outliers(set: SampleSet, k: f32) -> Result<SampleSet> {
    if !(k.is_finite() && k > 0.0) {
        return Err(Error::invalid("outlier threshold", format!("{k} must be finite and > 0")));
    }
    let level = |v: &[f32; 3]| (v[0] + v[1] + v[2]) / 3.0;
    let pixels = set.pixel.iter().map(|&p| p as usize + 1).max().unwrap_or(0);
    let mut by_pixel: Vec<Vec<f32>> = vec![Vec::new(); pixels];
    for (p, v) in set.pixel.iter().zip(&set.value) {
        by_pixel[*p as usize].push(level(v));
    }
    let albedo: Vec<Option<f32>> = by_pixel
        .into_iter()
        .map(|mut v| (v.len() >= 3).then(|| median(&mut v)).filter(|m| *m > 0.0))
        .collect();
    // Relative residual of every testable sample against its point's median.
    let residual: Vec<Option<f32>> = set
        .pixel
        .iter()
        .zip(&set.value)
        .map(|(p, v)| albedo[*p as usize].map(|a| (level(v) - a) / a))
        .collect();
    let mut r: Vec<f32> = residual.iter().flatten().copied().filter(|x| x.is_finite()).collect();
    if r.is_empty() {
        return Ok(set);
    }
    let centre = median(&mut r);
    let mut dev: Vec<f32> = r.iter().map(|x| (x - centre).abs()).collect();
    let sigma = 1.4826 * median(&mut dev);
    let cut = centre - k * sigma;
    let keep: Vec<bool> = residual.iter().map(|r| r.is_none_or(|r| r >= cut)).collect();
    let dropped = keep.iter().filter(|k| !**k).count();
    let mut out = set.select(|i| keep[i]);
    out.report.outliers += dropped;
    out.report.kept -= dropped;
    Ok(out)
}

/// How a photograph's samples are made and fitted, beyond [`FitSettings`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PhotoSettings {
    /// Sample options (dark floor from [`measure_levels`]).
    pub samples: SampleOptions,
    /// [`reject_low_outliers`] threshold `k`, or `None` to keep every sample.
    pub outlier_k: Option<f32>,
    /// Spline smoothing `ρ` of the RBF fits.
    pub smoothing: f64,
}

/// Extract the samples of `images` with `photo` (dark floor, low-outlier rejection).
pub fn photo_samples(capture: &Capture, images: &[usize], photo: &PhotoSettings) -> Result<SampleSet> {
    let set = samples::extract(capture, images, &photo.samples)?;
    match photo.outlier_k {
        Some(k) => reject_low_outliers(set, k),
        None => Ok(set),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::SampleReport;

    /// Two points with five samples each; point 0's sample 4 is a cast shadow (value 0.1 of its
    /// albedo), point 1's sample 4 a highlight (5× its albedo).
    fn set() -> SampleSet {
        let mut s = SampleSet::default();
        let values = [[0.50, 0.52, 0.49, 0.51, 0.05], [0.30, 0.31, 0.29, 0.30, 1.5]];
        for (p, vals) in values.iter().enumerate() {
            for (i, &v) in vals.iter().enumerate() {
                s.xy.push([p as f32, 0.0]);
                s.uvw.push([0.0; 3]);
                s.value.push([v; 3]);
                s.weight.push(1.0);
                s.normal.push(Vec3::Z);
                s.light.push(Vec3::Z);
                s.view.push(Vec3::Z);
                s.image.push(i as u32);
                s.pixel.push(p as u32);
            }
        }
        s.report = SampleReport { considered: 10, kept: 10, ..SampleReport::default() };
        s
    }

    #[test]
    fn cast_shadow_dropped_and_counted_highlight_kept() {
        let out = reject_low_outliers(set(), 3.0).unwrap();
        assert_eq!(out.len(), 9);
        assert_eq!((out.report.outliers, out.report.kept), (1, 9));
        assert!(out.value.iter().all(|v| v[0] > 0.1), "the shadowed sample went");
        assert!(out.value.iter().any(|v| v[0] > 1.0), "the highlight stayed");
        assert!(reject_low_outliers(set(), 0.0).is_err());
        assert!(reject_low_outliers(set(), f32::NAN).is_err());
    }

    #[test]
    fn points_with_too_few_samples_are_left_alone() {
        let s = set();
        let two = s.select(|i| i % 5 >= 3); // samples 3 and 4 of each point
        let out = reject_low_outliers(two, 3.0).unwrap();
        assert_eq!(out.len(), 4);
        assert_eq!(out.report.outliers, 0);
    }
}
