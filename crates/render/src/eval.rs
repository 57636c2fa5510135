//! Error metrics: the paper's relative RMS radiance error and PSNR over a set of images, with
//! per-image rows, and the exclusion of pixels saturated in a *test* image (docs/protocol.md, "Real
//! captures": their true value is unknown, so they are left out and counted, and the error is
//! also reported with them, scored as censored).
//!
//! Every image is compared in **radiance per unit light intensity**: truth and prediction are
//! divided channel by channel by the image's light intensity first, so the numbers do not depend
//! on whether a reader divided the photographs by the intensity (DiLiGenT) or kept it in the
//! light (a manifest). A saturated pixel (some channel at or above the image's saturation level)
//! is left out of the main sums; in the "with saturated" sums each clipped channel is
//! *censored*: its true value is only known to be at least the clip level, so a prediction at or
//! above it counts as exact and one below it errs by the shortfall.
//!
//! Definitions (docs/method.md §4), all sums in `f64` over every valid pixel and every channel of
//! every image of the set:
//! - relative RMS = `sqrt(Σ (Î − I)²) / sqrt(Σ I²)`; when `Σ I² = 0` it is 0 for a perfect
//!   prediction and `+∞` otherwise (never NaN);
//! - PSNR (dB) = `10 · log10(peak² / MSE)` with `MSE = Σ (Î − I)² / (3 · valid pixels)` and
//!   `peak` = the largest true value over the whole set (valid pixels, any channel). Per-image
//!   rows use the *set's* peak too, so that their PSNRs compare. A perfect prediction gives `+∞`
//!   (written as `null` in JSON).

use crate::shadows::{HeightField, Occluder};
use refshare_capture::Capture;
use refshare_core::{Error, Reflectance, Result};

/// Running sums of squared error and squared truth: the one accumulator behind every metric.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorSums {
    /// `Σ (Î − I)²`.
    pub sq_error: f64,
    /// `Σ I²`.
    pub sq_truth: f64,
    /// Number of (pixel, channel) values summed.
    pub values: usize,
    /// Largest true value seen.
    pub peak: f64,
}

impl ErrorSums {
    /// Add the valid pixels of one image.
    pub fn add_image(&mut self, predicted: &[[f32; 3]], truth: &[[f32; 3]], valid: &[bool]) {
        for ((p, t), &ok) in predicted.iter().zip(truth).zip(valid) {
            if ok {
                self.add_pixel(p, t);
            }
        }
    }

    /// Add one pixel's three channels.
    pub fn add_pixel(&mut self, predicted: &[f32; 3], truth: &[f32; 3]) {
        for c in 0..3 {
            let (p, t) = (predicted[c] as f64, truth[c] as f64);
            self.sq_error += (p - t) * (p - t);
            self.sq_truth += t * t;
            self.peak = self.peak.max(t);
        }
        self.values += 3;
    }

    /// Merge another accumulator into this one.
    pub fn merge(&mut self, o: &ErrorSums) {
        self.sq_error += o.sq_error;
        self.sq_truth += o.sq_truth;
        self.values += o.values;
        self.peak = self.peak.max(o.peak);
    }

    /// `sqrt(Σ (Î − I)²) / sqrt(Σ I²)` (see the module documentation for the degenerate cases).
    pub fn relative_rms(&self) -> f64 {
        if self.sq_truth > 0.0 {
            (self.sq_error / self.sq_truth).sqrt()
        } else if self.sq_error == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }

    /// PSNR in dB against `peak` (`+∞` for a perfect prediction or an empty set).
    pub fn psnr(&self, peak: f64) -> f64 {
        if self.values == 0 || self.sq_error == 0.0 {
            return f64::INFINITY;
        }
        let mse = self.sq_error / self.values as f64;
        10.0 * (peak * peak / mse).log10()
    }
}

/// Relative RMS radiance error over a set of images (docs/method.md §4): `predicted[i]`, `truth[i]`
/// and `valid[i]` are the pixels of image `i`; only pixels with `valid` true count.
pub fn relative_rms(predicted: &[Vec<[f32; 3]>], truth: &[Vec<[f32; 3]>], valid: &[Vec<bool>]) -> f64 {
    sums(predicted, truth, valid).relative_rms()
}

/// PSNR (dB) over a set of images, peak = the largest true value over the set's valid pixels.
pub fn psnr(predicted: &[Vec<[f32; 3]>], truth: &[Vec<[f32; 3]>], valid: &[Vec<bool>]) -> f64 {
    let s = sums(predicted, truth, valid);
    s.psnr(s.peak)
}

fn sums(predicted: &[Vec<[f32; 3]>], truth: &[Vec<[f32; 3]>], valid: &[Vec<bool>]) -> ErrorSums {
    let mut s = ErrorSums::default();
    for ((p, t), v) in predicted.iter().zip(truth).zip(valid) {
        s.add_image(p, t, v);
    }
    s
}

/// One row of the per-image table.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ImageScore {
    /// Index of the image in the capture.
    pub index: usize,
    /// The image's name.
    pub name: String,
    /// Pixels that counted (inside the mask, not saturated in this image).
    pub pixels: usize,
    /// Pixels inside the mask left out because this (true) image is saturated there.
    pub saturated: usize,
    /// Relative RMS error over the pixels that counted.
    pub relative_rms: f64,
    /// PSNR (dB) against the set's peak.
    pub psnr: f64,
    /// Relative RMS error with the saturated pixels included (equal to `relative_rms` when none).
    pub relative_rms_with_saturated: f64,
}

/// The evaluation of a model on a set of images.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EvalReport {
    /// Per-image rows, in the order the images were given.
    pub images: Vec<ImageScore>,
    /// Relative RMS error over the whole set, saturated test pixels excluded.
    pub relative_rms: f64,
    /// PSNR (dB) over the whole set, saturated test pixels excluded.
    pub psnr: f64,
    /// The PSNR peak: the largest true value over the set's counted pixels.
    pub peak: f64,
    /// Pixels counted over the set.
    pub pixels: usize,
    /// Pixels left out because saturated in their test image.
    pub saturated: usize,
    /// Relative RMS error over the set with the saturated pixels included.
    pub relative_rms_with_saturated: f64,
    /// PSNR with the saturated pixels included (same peak).
    pub psnr_with_saturated: f64,
}

/// Which pixels of image `index` count: inside the mask and not saturated in that image.
/// Returns the mask of counted pixels and the number of masked pixels left out as saturated.
pub fn valid_pixels(capture: &Capture, index: usize) -> (Vec<bool>, usize) {
    let im = &capture.images[index];
    let mask = &capture.geometry.mask;
    let mut saturated = 0;
    let valid = mask
        .iter()
        .zip(&im.pixels)
        .map(|(&m, p)| {
            if !m {
                return false;
            }
            let sat = im.saturation.is_some_and(|s| (0..3).any(|c| p[c] >= s[c]));
            saturated += sat as usize;
            !sat
        })
        .collect();
    (valid, saturated)
}

/// The error sums of one predicted image against image `index` of the capture.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageSums {
    /// Over the pixels inside the mask and not saturated in the image.
    pub counted: ErrorSums,
    /// Over every pixel inside the mask, saturated channels scored as censored (module docs).
    pub censored: ErrorSums,
    /// Pixels inside the mask saturated (in some channel) in the image.
    pub saturated: usize,
}

/// [`ImageSums`] of `predicted` against image `index`, both divided channel by channel by the
/// image's light intensity (module docs).
pub fn image_sums(capture: &Capture, index: usize, predicted: &[[f32; 3]]) -> ImageSums {
    let im = &capture.images[index];
    let per_unit = im.light.intensity.map(|c| if c > 0.0 { 1.0 / c } else { 1.0 });
    let scale = |p: &[f32; 3]| std::array::from_fn::<f32, 3, _>(|k| p[k] * per_unit[k]);
    let mut out = ImageSums::default();
    for ((&inside, t), p) in capture.geometry.mask.iter().zip(&im.pixels).zip(predicted) {
        if !inside {
            continue;
        }
        let (t, p) = (scale(t), scale(p));
        let level = im.saturation.map(|s| scale(&s));
        let clipped: [bool; 3] = std::array::from_fn(|k| level.is_some_and(|l| t[k] >= l[k]));
        if clipped.iter().any(|&c| c) {
            out.saturated += 1;
            // Censored: the true value is only known to be at least the clip level, so a
            // prediction above it is no error and one below it errs by the shortfall.
            let p_censored: [f32; 3] =
                std::array::from_fn(|k| if clipped[k] { p[k].min(t[k]) } else { p[k] });
            out.censored.add_pixel(&p_censored, &t);
        } else {
            out.counted.add_pixel(&p, &t);
            out.censored.add_pixel(&p, &t);
        }
    }
    out
}

/// Score predicted images against the capture's images `images` (same order as `predicted`).
pub fn score<P: AsRef<[[f32; 3]]>>(
    capture: &Capture,
    images: &[usize],
    predicted: &[P],
) -> Result<EvalReport> {
    check_images(capture, images)?;
    check_prediction_count(predicted.len(), images.len())?;
    let mut sums = Vec::with_capacity(images.len());
    for (&i, pred) in images.iter().zip(predicted) {
        sums.push((i, capture.images[i].name.clone(), checked_sums(capture, i, pred.as_ref())?));
    }
    Ok(score_sums(sums))
}

/// One prediction per image to score (an error naming the evaluation otherwise).
pub fn check_prediction_count(predictions: usize, images: usize) -> Result<()> {
    if predictions != images {
        return Err(Error::invalid(
            "evaluation",
            format!("{predictions} predicted images for {images} test images"),
        ));
    }
    Ok(())
}

/// [`image_sums`] of a prediction checked to have the capture's pixel count.
pub fn checked_sums(capture: &Capture, index: usize, predicted: &[[f32; 3]]) -> Result<ImageSums> {
    let n = capture.geometry.len();
    if predicted.len() != n {
        return Err(Error::invalid(
            "evaluation",
            format!(
                "prediction for {} has {} pixels, expected {n}",
                capture.images[index].name,
                predicted.len()
            ),
        ));
    }
    Ok(image_sums(capture, index, predicted))
}

/// The report of images already summed: `(index, name, sums)` per image, in table order (the
/// multi-view evaluation pools images of several views this way).
pub fn score_sums(images: Vec<(usize, String, ImageSums)>) -> EvalReport {
    let mut rows = Vec::with_capacity(images.len());
    let mut per_image = Vec::with_capacity(images.len());
    let (mut total, mut total_all) = (ErrorSums::default(), ErrorSums::default());
    for (index, name, ImageSums { counted: s, censored: s_all, saturated }) in images {
        total.merge(&s);
        total_all.merge(&s_all);
        per_image.push(s);
        rows.push(ImageScore {
            index,
            name,
            pixels: s.values / 3,
            saturated,
            relative_rms: s.relative_rms(),
            psnr: 0.0,
            relative_rms_with_saturated: s_all.relative_rms(),
        });
    }
    let peak = total.peak;
    for (row, s) in rows.iter_mut().zip(&per_image) {
        row.psnr = s.psnr(peak);
    }
    EvalReport {
        relative_rms: total.relative_rms(),
        psnr: total.psnr(peak),
        peak,
        pixels: total.values / 3,
        saturated: rows.iter().map(|r| r.saturated).sum(),
        relative_rms_with_saturated: total_all.relative_rms(),
        psnr_with_saturated: total_all.psnr(peak),
        images: rows,
    }
}

fn check_images(capture: &Capture, images: &[usize]) -> Result<()> {
    if images.is_empty() {
        return Err(Error::invalid("images", "no images to evaluate on"));
    }
    if let Some(&bad) = images.iter().find(|&&i| i >= capture.images.len()) {
        return Err(Error::invalid(
            "images",
            format!("image index {bad} out of range: the capture has {} images", capture.images.len()),
        ));
    }
    Ok(())
}

/// Render `model` under the light of each listed image, at the capture's camera and geometry,
/// with the capture's cast shadows when the model asks for them ([`Reflectance::casts_shadows`]).
pub fn predict(model: &dyn Reflectance, capture: &Capture, images: &[usize]) -> Result<Vec<Vec<[f32; 3]>>> {
    let heights = shadows_for(model, capture)?;
    predict_with(model, capture, images, heights.as_ref())
}

/// The height field `model` is rendered with on `capture` (`None` when it casts no shadows).
pub fn shadows_for(model: &dyn Reflectance, capture: &Capture) -> Result<Option<HeightField>> {
    model.casts_shadows().then(|| HeightField::from_geometry(&capture.geometry, &capture.camera)).transpose()
}

/// [`predict`] with a given height field for the cast shadows (computed once by the caller).
pub fn predict_with(
    model: &dyn Reflectance,
    capture: &Capture,
    images: &[usize],
    heights: Option<&HeightField>,
) -> Result<Vec<Vec<[f32; 3]>>> {
    check_images(capture, images)?;
    let occluder = heights.map(|h| h as &dyn Occluder);
    let settings = crate::render::RenderSettings::default();
    Ok(images
        .iter()
        .map(|&i| {
            let (camera, geometry, light) = (&capture.camera, &capture.geometry, &capture.images[i].light);
            crate::render::render_with(model, camera, geometry, light, &settings, occluder, None)
        })
        .collect())
}

/// Render the model under each listed image's light and score it against that image.
pub fn evaluate(model: &dyn Reflectance, capture: &Capture, images: &[usize]) -> Result<EvalReport> {
    Ok(evaluate_keeping(model, capture, images)?.0)
}

/// [`evaluate`], also returning the predicted images (in the order of `images`).
pub fn evaluate_keeping(
    model: &dyn Reflectance,
    capture: &Capture,
    images: &[usize],
) -> Result<(EvalReport, Vec<Vec<[f32; 3]>>)> {
    let predicted = predict(model, capture, images)?;
    Ok((score(capture, images, &predicted)?, predicted))
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare_capture::{Camera, CaptureImage, Geometry, ImageRole, Light};
    use refshare_core::Vec3;

    fn ramp(n: usize, k: f32) -> Vec<[f32; 3]> {
        (0..n).map(|i| [k * (i + 1) as f32, 0.5 * k, k * (i % 3) as f32]).collect()
    }

    #[test]
    fn scaled_prediction_has_exactly_the_scale_error() {
        let truth = vec![ramp(10, 1.0), ramp(10, 0.3)];
        let pred: Vec<Vec<[f32; 3]>> =
            truth.iter().map(|im| im.iter().map(|p| p.map(|c| c * 1.1)).collect()).collect();
        let valid = vec![vec![true; 10]; 2];
        let e = relative_rms(&pred, &truth, &valid);
        assert!((e - 0.1).abs() < 1e-6, "{e}");
        assert_eq!(relative_rms(&truth, &truth, &valid), 0.0);
        assert_eq!(psnr(&truth, &truth, &valid), f64::INFINITY);
    }

    #[test]
    fn invalid_pixels_do_not_count() {
        let truth = vec![vec![[1.0f32; 3]; 4]];
        let mut pred = truth.clone();
        pred[0][3] = [100.0; 3];
        let valid = vec![vec![true, true, true, false]];
        assert_eq!(relative_rms(&pred, &truth, &valid), 0.0);
        pred[0][0] = [2.0; 3];
        // One of three valid pixels off by 1 in each channel: sqrt(3 / 9).
        assert!((relative_rms(&pred, &truth, &valid) - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn psnr_matches_its_closed_form() {
        // Truth peak 2, every value off by 0.1 → MSE 0.01 → PSNR = 10 log10(4 / 0.01).
        let truth = vec![vec![[2.0f32, 1.0, 0.5]; 5]];
        let pred = vec![vec![[2.1f32, 1.1, 0.6]; 5]];
        let valid = vec![vec![true; 5]];
        let want = 10.0 * (4.0f64 / 0.01).log10();
        assert!((psnr(&pred, &truth, &valid) - want).abs() < 1e-4);
    }

    #[test]
    fn degenerate_black_truth_gives_no_nan() {
        let truth = vec![vec![[0.0f32; 3]; 3]];
        let valid = vec![vec![true; 3]];
        assert_eq!(relative_rms(&truth, &truth, &valid), 0.0);
        let pred = vec![vec![[1.0f32; 3]; 3]];
        assert_eq!(relative_rms(&pred, &truth, &valid), f64::INFINITY);
        assert!(!psnr(&pred, &truth, &valid).is_nan());
    }

    fn capture_with_saturation() -> Capture {
        let (w, h) = (4, 1);
        let geometry = Geometry {
            width: w,
            height: h,
            mask: vec![true, true, true, false],
            normal: vec![[0.0, 0.0, 1.0]; 4],
            position: vec![[0.0; 3]; 4],
            surface: Geometry::image_plane_surface(w, h),
        };
        let light = Light::directional(Vec3::Z, [1.0; 3]);
        let image = |name: &str, px: Vec<[f32; 3]>, sat| CaptureImage {
            name: name.into(),
            path: Default::default(),
            role: ImageRole::Test,
            light,
            pixels: px,
            saturation: sat,
            cross_polarized: None,
        };
        Capture {
            source: "mem".into(),
            camera: Camera::CANONICAL,
            geometry,
            images: vec![
                // Pixel 1 reads 1.0 in red: at the saturation level 1.0, so unknown.
                image("a", vec![[0.5; 3], [1.0, 0.2, 0.2], [0.5; 3], [9.0; 3]], Some([1.0; 3])),
                image("b", vec![[0.5; 3]; 4], None),
            ],
            notes: Vec::new(),
        }
    }

    #[test]
    fn saturated_test_pixels_are_excluded_counted_and_reported_separately() {
        let cap = capture_with_saturation();
        let (valid, sat) = valid_pixels(&cap, 0);
        assert_eq!((valid, sat), (vec![true, false, true, false], 1));
        // Predict exactly except at the saturated pixel (where the model says 3.0).
        let mut pa = cap.images[0].pixels.clone();
        pa[1] = [3.0, 0.2, 0.2];
        pa[3] = [0.0; 3]; // outside the mask: must not count either way
        let pb = cap.images[1].pixels.clone();
        let rep = score(&cap, &[0, 1], &[pa, pb]).unwrap();
        assert_eq!(rep.relative_rms, 0.0);
        assert_eq!(rep.saturated, 1);
        assert_eq!(rep.pixels, 2 + 3);
        assert_eq!(rep.images[0].saturated, 1);
        assert_eq!(rep.images[0].pixels, 2);
        // With it, censored: 3.0 is above the clip level 1.0, so no error.
        assert_eq!(rep.relative_rms_with_saturated, 0.0);
        assert_eq!(rep.images[1].relative_rms_with_saturated, 0.0);
        assert_eq!(rep.peak, 0.5);
        // Below the clip level it errs by the shortfall: 1.0 − 0.4 in red; truth² over the set =
        // 0.75·2 + (1 + 0.08) + 0.75·3.
        let mut low = cap.images[0].pixels.clone();
        low[1] = [0.4, 0.2, 0.2];
        let rep = score(&cap, &[0, 1], &[low, cap.images[1].pixels.clone()]).unwrap();
        let want = (0.36f64 / (0.75 * 2.0 + 1.08 + 0.75 * 3.0)).sqrt();
        assert!((rep.relative_rms_with_saturated - want).abs() < 1e-6, "{}", rep.relative_rms_with_saturated);
    }

    #[test]
    fn scores_are_per_unit_light_intensity() {
        let cap = capture_with_saturation();
        let mut brighter = cap.clone();
        for im in &mut brighter.images {
            im.light.intensity = [2.0, 4.0, 8.0];
            im.pixels = im.pixels.iter().map(|p| [2.0 * p[0], 4.0 * p[1], 8.0 * p[2]]).collect();
            im.saturation = im.saturation.map(|s| [2.0 * s[0], 4.0 * s[1], 8.0 * s[2]]);
        }
        let pred = |c: &Capture| {
            c.images
                .iter()
                .map(|im| im.pixels.iter().map(|p| p.map(|x| 0.9 * x)).collect())
                .collect::<Vec<Vec<_>>>()
        };
        let a = score(&cap, &[0, 1], &pred(&cap)).unwrap();
        let b = score(&brighter, &[0, 1], &pred(&brighter)).unwrap();
        assert!(
            (a.relative_rms - b.relative_rms).abs() < 1e-6 && (a.psnr - b.psnr).abs() < 1e-4,
            "{a:?} {b:?}"
        );
    }

    #[test]
    fn bad_image_lists_are_errors() {
        let cap = capture_with_saturation();
        assert!(score::<Vec<[f32; 3]>>(&cap, &[], &[]).is_err());
        assert!(score(&cap, &[5], &[vec![]]).unwrap_err().to_string().contains("out of range"));
        assert!(score(&cap, &[0], &[vec![[0.0; 3]; 2]]).unwrap_err().to_string().contains("pixels"));
    }

    #[test]
    fn evaluate_renders_at_the_capture_lights() {
        use refshare_core::models::Lambertian;
        let geometry = crate::synth::sphere_geometry(16).unwrap();
        let truth = Lambertian { albedo: [0.5, 0.4, 0.3] };
        let lights = [Vec3::Z, Vec3::new(0.6, 0.0, 0.8)];
        let images = lights
            .iter()
            .enumerate()
            .map(|(i, &d)| {
                let light = Light::directional(d, [1.0, 2.0, 0.5]);
                CaptureImage {
                    name: format!("im{i}"),
                    path: Default::default(),
                    role: ImageRole::Test,
                    light,
                    pixels: crate::render::render(&truth, &Camera::CANONICAL, &geometry, &light, None),
                    saturation: None,
                    cross_polarized: None,
                }
            })
            .collect();
        let cap =
            Capture { source: "mem".into(), camera: Camera::CANONICAL, geometry, images, notes: Vec::new() };
        assert_eq!(evaluate(&truth, &cap, &[0, 1]).unwrap().relative_rms, 0.0);
        // A model 10 % too bright everywhere: exactly 0.1 (up to f32 rounding of the pixels).
        let bright = Lambertian { albedo: [0.55, 0.44, 0.33] };
        let rep = evaluate(&bright, &cap, &[0, 1]).unwrap();
        assert!((rep.relative_rms - 0.1).abs() < 1e-5, "{}", rep.relative_rms);
        assert_eq!(rep.pixels, 2 * cap.geometry.mask_count());
    }
}
