//! Reflectance samples from a capture: each valid pixel of each input image becomes one sample
//! `(x, y, u, v, w) → f`, with `f = I / (E · cos θi)` per channel and weight `cos θi`.
//!
//! A pixel is left out, and counted under the *first* reason that applies, when it is
//! 1. outside the mask (`masked`);
//! 2. not finite in some channel, or its BRDF value would not be (`non_finite`);
//! 3. in attached shadow: `n·l ≤ shadow_cos`, or facing away from the camera: `n·v ≤ 0` (`shadowed`);
//!    with [`SampleOptions::cast_shadows`] set, also in cast shadow by the capture's height field
//!    (`cast_shadowed`);
//! 4. at or above the image's saturation level in any channel (`saturated`);
//! 5. below the dark-noise floor in every channel (`dark`);
//! 6. with [`SampleOptions::outlier_k`] set: darker than its point's median by more than that
//!    many robust standard deviations (`outliers`: cast shadows, which the geometry does not
//!    predict; see [`reject_low_outliers`]).
//!
//! So `kept + masked + non_finite + shadowed + cast_shadowed + saturated + dark + outliers ==
//! considered`, where
//! `considered` is every pixel of every listed image.

use crate::stats::median;
use crate::texture::Grid;
use rayon::prelude::*;
use refshare_capture::Capture;
use refshare_core::{angles, Error, Result, Vec3};

/// Why pixels were left out of a sample set, and how many were kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SampleReport {
    /// Pixels considered: `width × height ×` number of images.
    pub considered: usize,
    /// Kept as samples.
    pub kept: usize,
    /// Outside the mask (counted per image).
    pub masked: usize,
    /// Attached shadow: `n·l` at or below the threshold, or `n·v ≤ 0`.
    pub shadowed: usize,
    /// At or above the saturation level in some channel.
    pub saturated: usize,
    /// Below the dark-noise floor in every channel.
    pub dark: usize,
    /// NaN or infinite values.
    pub non_finite: usize,
    /// Excluded as outliers (cast shadows, interreflections) by a robust per-point test.
    pub outliers: usize,
    /// In cast shadow by the capture's height field ([`SampleOptions::cast_shadows`]).
    #[serde(default)]
    pub cast_shadowed: usize,
}

impl SampleReport {
    fn add(&mut self, o: &SampleReport) {
        self.considered += o.considered;
        self.kept += o.kept;
        self.masked += o.masked;
        self.shadowed += o.shadowed;
        self.saturated += o.saturated;
        self.dark += o.dark;
        self.non_finite += o.non_finite;
        self.outliers += o.outliers;
        self.cast_shadowed += o.cast_shadowed;
    }
}

impl std::fmt::Display for SampleReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} samples kept of {} pixels (masked {}, shadowed {}, cast shadow {}, saturated {}, dark {}, \
             non-finite {}, outliers {})",
            self.kept,
            self.considered,
            self.masked,
            self.shadowed,
            self.cast_shadowed,
            self.saturated,
            self.dark,
            self.non_finite,
            self.outliers
        )
    }
}

/// How pixels become samples.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SampleOptions {
    /// Attached-shadow threshold on `cos θi = n·l`: pixels with `n·l ≤ shadow_cos` are excluded.
    /// Default 0.02 (θi > 88.85°): grazing pixels have tiny radiance, so `I / cos θi` amplifies
    /// their noise and normal errors without bound, while their weight in a radiance error is tiny.
    pub shadow_cos: f64,
    /// Dark-noise floor in pixel radiance units: a pixel below it in *every* channel is excluded.
    /// `None` (default) keeps dark pixels (right for noise-free synthetic data, where a black
    /// pixel is a true zero).
    pub dark_floor: Option<f32>,
    /// Honour each image's `saturation` level (default true).
    pub use_saturation: bool,
    /// Cast-shadow rejection for real photographs ([`reject_low_outliers`]): a sample darker
    /// than its point's median by more than `outlier_k` robust standard deviations is excluded.
    /// A highlight only ever raises values, so a low test does not remove specular samples;
    /// interreflections (too bright) are not detected. `None` (default): keep everything
    /// (synthetic scenes have no cast shadows).
    pub outlier_k: Option<f32>,
    /// Leave out the pixels in cast shadow by the capture's height field ([`crate::shadows`];
    /// orthographic captures along `+z` only). A model fitted so renders with the same shadows.
    pub cast_shadows: bool,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            shadow_cos: 0.02,
            dark_floor: None,
            use_saturation: true,
            outlier_k: None,
            cast_shadows: false,
        }
    }
}

/// A set of reflectance samples, stored as parallel arrays (structure of arrays).
#[derive(Clone, Debug, Default)]
pub struct SampleSet {
    /// Surface coordinates `(x, y)`.
    pub xy: Vec<[f32; 2]>,
    /// The paper's angular coordinates `(u, v, w)`.
    pub uvw: Vec<[f32; 3]>,
    /// BRDF value per channel (1/sr): radiance / (light intensity · cos θi).
    pub value: Vec<[f32; 3]>,
    /// `cos θi = n·l`: converts a BRDF residual into a radiance residual.
    pub weight: Vec<f32>,
    /// Unit normal (world), for the parametric baselines.
    pub normal: Vec<Vec3>,
    /// Unit direction to the light (world).
    pub light: Vec<Vec3>,
    /// Unit direction to the camera (world).
    pub view: Vec<Vec3>,
    /// Index of the source image in the capture.
    pub image: Vec<u32>,
    /// Index of the source pixel in [`SampleSet::grid`] (`row · width + column`).
    pub pixel: Vec<u32>,
    /// The pixel grid of the capture the samples came from (the size of per-point maps).
    pub grid: Grid,
    /// Counts of what was excluded.
    pub report: SampleReport,
    /// True when cast-shadowed pixels were left out ([`SampleOptions::cast_shadows`]).
    pub without_cast_shadows: bool,
}

impl SampleSet {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.value.len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.value.is_empty()
    }

    /// The largest BRDF value of any sample and channel (0 when empty).
    pub fn largest_value(&self) -> f64 {
        self.value.iter().flatten().fold(0f64, |m, &v| m.max(v as f64))
    }

    fn push(&mut self, s: &OneSample) {
        self.xy.push(s.xy);
        self.uvw.push(s.uvw);
        self.value.push(s.value);
        self.weight.push(s.weight);
        self.normal.push(s.normal);
        self.light.push(s.light);
        self.view.push(s.view);
        self.image.push(s.image);
        self.pixel.push(s.pixel);
    }

    /// Append `o`'s samples and add its report (grids are not compared: the caller's is kept).
    pub fn append(&mut self, mut o: SampleSet) {
        self.xy.append(&mut o.xy);
        self.uvw.append(&mut o.uvw);
        self.value.append(&mut o.value);
        self.weight.append(&mut o.weight);
        self.normal.append(&mut o.normal);
        self.light.append(&mut o.light);
        self.view.append(&mut o.view);
        self.image.append(&mut o.image);
        self.pixel.append(&mut o.pixel);
        self.report.add(&o.report);
    }

    /// The shading point of every sample (what a model is evaluated at to predict it).
    pub fn shading_points(&self) -> Vec<refshare_core::ShadingPoint> {
        (0..self.len())
            .map(|i| refshare_core::ShadingPoint {
                xy: self.xy[i].map(|c| c as f64),
                n: self.normal[i],
                l: self.light[i],
                v: self.view[i],
            })
            .collect()
    }

    /// The samples whose index satisfies `keep`, in order (the report is copied unchanged).
    pub fn select(&self, keep: impl Fn(usize) -> bool) -> SampleSet {
        let mut out = SampleSet {
            report: self.report,
            grid: self.grid,
            without_cast_shadows: self.without_cast_shadows,
            ..SampleSet::default()
        };
        for i in (0..self.len()).filter(|&i| keep(i)) {
            out.xy.push(self.xy[i]);
            out.uvw.push(self.uvw[i]);
            out.value.push(self.value[i]);
            out.weight.push(self.weight[i]);
            out.normal.push(self.normal[i]);
            out.light.push(self.light[i]);
            out.view.push(self.view[i]);
            out.image.push(self.image[i]);
            out.pixel.push(self.pixel[i]);
        }
        out
    }
}

struct OneSample {
    xy: [f32; 2],
    uvw: [f32; 3],
    value: [f32; 3],
    weight: f32,
    normal: Vec3,
    light: Vec3,
    view: Vec3,
    image: u32,
    pixel: u32,
}

/// Extract the samples of the listed images of `capture` (indices into `capture.images`).
///
/// Errors: an image index out of range or an invalid option → [`Error::invalid`]; no sample left
/// → [`Error::numerical`] naming the capture and the exclusion counts.
pub fn extract(capture: &Capture, images: &[usize], opts: &SampleOptions) -> Result<SampleSet> {
    let heights = opts
        .cast_shadows
        .then(|| crate::shadows::HeightField::from_geometry(&capture.geometry, &capture.camera))
        .transpose()?;
    extract_with(capture, images, opts, heights.as_ref())
}

/// [`extract`] with the capture's height field given (computed once by a caller that extracts
/// many times); it is used when [`SampleOptions::cast_shadows`] is set.
pub fn extract_with(
    capture: &Capture,
    images: &[usize],
    opts: &SampleOptions,
    heights: Option<&crate::shadows::HeightField>,
) -> Result<SampleSet> {
    let heights = heights.filter(|_| opts.cast_shadows);
    if !(opts.shadow_cos.is_finite() && (0.0..1.0).contains(&opts.shadow_cos)) {
        return Err(Error::invalid("shadow threshold", format!("{} must be in [0, 1)", opts.shadow_cos)));
    }
    if let Some(&bad) = images.iter().find(|&&i| i >= capture.images.len()) {
        return Err(Error::invalid(
            "input images",
            format!(
                "image index {bad} out of range: {} has {} images",
                capture.source.display(),
                capture.images.len()
            ),
        ));
    }
    if images.is_empty() {
        return Err(Error::invalid(
            "input images",
            format!("no input images chosen from {}", capture.source.display()),
        ));
    }
    let occluder = heights.map(|h| h as &dyn crate::shadows::Occluder);
    let parts: Vec<SampleSet> =
        images.par_iter().map(|&i| extract_image(capture, i, opts, occluder)).collect();
    let mut set = SampleSet {
        grid: Grid { width: capture.width(), height: capture.height() },
        without_cast_shadows: heights.is_some(),
        ..SampleSet::default()
    };
    for p in parts {
        set.append(p);
    }
    if let Some(k) = opts.outlier_k {
        set = reject_low_outliers(set, k)?;
    }
    if set.is_empty() {
        return Err(Error::numerical(
            format!("samples from {}", capture.source.display()),
            format!("no usable pixel in {} image(s): {}", images.len(), set.report),
        ));
    }
    Ok(set)
}

/// Smallest robust spread (relative residual) [`reject_low_outliers`] assumes: 2 %.
pub const OUTLIER_SIGMA_FLOOR: f32 = 0.02;

/// Drop the samples darker than their point's robust Lambertian fit by more than `k` robust
/// standard deviations (module docs, item 6); points with fewer than 3 samples are left alone. Returns
/// the kept samples with `report.outliers` and `report.kept` updated.
pub fn reject_low_outliers(set: SampleSet, k: f32) -> Result<SampleSet> {
    if !(k.is_finite() && k > 0.0) {
        return Err(Error::invalid("outlier threshold", format!("{k} must be finite and > 0")));
    }
    let level = |v: &[f32; 3]| (v[0] + v[1] + v[2]) / 3.0;
    let pixels = set.grid.len().max(set.pixel.iter().map(|&p| p as usize + 1).max().unwrap_or(0));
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
    // Floored: on noise-free data the spread is 0 and rounding alone would make outliers.
    let sigma = (1.4826 * median(&mut dev)).max(OUTLIER_SIGMA_FLOOR);
    let cut = centre - k * sigma;
    let keep: Vec<bool> = residual.iter().map(|r| r.is_none_or(|r| r >= cut)).collect();
    let dropped = keep.iter().filter(|k| !**k).count();
    let mut out = set.select(|i| keep[i]);
    out.report.outliers += dropped;
    out.report.kept -= dropped;
    Ok(out)
}

/// The samples of image `index` alone (in range: the caller checks), pixels that `occluder`
/// says do not see the light counted as `cast_shadowed`; the set may be empty and its grid is
/// unset. The multi-view extraction uses it with a mesh's shadow rays.
pub fn extract_image(
    capture: &Capture,
    index: usize,
    opts: &SampleOptions,
    occluder: Option<&dyn crate::shadows::Occluder>,
) -> SampleSet {
    let heights = occluder;
    let g = &capture.geometry;
    let im = &capture.images[index];
    let mut set = SampleSet::default();
    let r = &mut set.report;
    r.considered = g.len();
    let saturation = if opts.use_saturation { im.saturation } else { None };
    let mut kept = Vec::new();
    for px in 0..g.len() {
        if !g.mask[px] {
            r.masked += 1;
            continue;
        }
        let pixel = im.pixels[px];
        let n = Vec3::from_f32(g.normal[px]);
        let p = Vec3::from_f32(g.position[px]);
        if !pixel.iter().all(|c| c.is_finite()) || !n.is_finite() || !p.is_finite() {
            r.non_finite += 1;
            continue;
        }
        let v = capture.camera.towards(p);
        let (l, scale) = im.light.towards(p);
        let cos_i = n.dot(l);
        let lit = cos_i > opts.shadow_cos && n.dot(v) > 0.0;
        if !lit {
            r.shadowed += 1;
            continue;
        }
        if heights.is_some_and(|h| h.occluded(px, l)) {
            r.cast_shadowed += 1;
            continue;
        }
        if saturation.is_some_and(|s| (0..3).any(|k| pixel[k] >= s[k])) {
            r.saturated += 1;
            continue;
        }
        if opts.dark_floor.is_some_and(|floor| pixel.iter().all(|&c| c < floor)) {
            r.dark += 1;
            continue;
        }
        let Ok(uvw) = angles::uvw_from_directions(n, l, v) else {
            // Only reachable for directions within rounding of the horizon.
            r.shadowed += 1;
            continue;
        };
        let value: [f32; 3] = std::array::from_fn(|k| {
            (pixel[k] as f64 / (im.light.intensity[k] as f64 * scale * cos_i)) as f32
        });
        if !value.iter().all(|c| c.is_finite()) || !uvw.iter().all(|c| c.is_finite()) {
            r.non_finite += 1;
            continue;
        }
        kept.push(OneSample {
            xy: g.surface[px],
            uvw: [uvw[0] as f32, uvw[1] as f32, uvw[2] as f32],
            value,
            weight: cos_i as f32,
            normal: n,
            light: l,
            view: v,
            image: index as u32,
            pixel: px as u32,
        });
    }
    set.report.kept = kept.len();
    for s in &kept {
        set.push(s);
    }
    set
}

#[cfg(test)]
mod tests {
    use super::*;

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
