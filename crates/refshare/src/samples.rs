//! Reflectance samples from a capture: each valid pixel of each input image becomes one sample
//! `(x, y, u, v, w) → f`, with `f = I / (E · cos θi)` per channel and weight `cos θi`.

use refshare_core::Vec3;

/// Why pixels were left out of a sample set, and how many were kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SampleReport {
    /// Pixels considered (mask size × images).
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
    /// Index of the source pixel (`row · width + column`).
    pub pixel: Vec<u32>,
    /// Counts of what was excluded.
    pub report: SampleReport,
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
}
