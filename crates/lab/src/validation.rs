//! Validation on held-back *input* images: leave-one-out over the fitting inputs (fit on all
//! inputs but one, score on the one held back), used by ER to choose smoothing, the outlier
//! threshold and the centre budget without looking at the test lights.

use refshare::eval::{self, ErrorSums};
use refshare::registry::{self, FitReport, FitSettings};
use refshare::samples::{self, SampleOptions, SampleSet};
use refshare_capture::Capture;
use refshare_core::{Error, Result};

/// How a photograph's samples are made and fitted: sampling (dark floor, outlier threshold) and
/// the RBF kinds' smoothing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PhotoSettings {
    /// Sample options (dark floor from `robust::measure_levels`, cast-shadow threshold).
    pub samples: SampleOptions,
    /// Spline smoothing `ρ` of the RBF fits.
    pub smoothing: f64,
}

impl PhotoSettings {
    /// The samples of `images`.
    pub fn samples(&self, capture: &Capture, images: &[usize]) -> Result<SampleSet> {
        samples::extract(capture, images, &self.samples)
    }

    /// `settings` with this smoothing where the kind takes one.
    pub fn apply(&self, settings: &FitSettings) -> FitSettings {
        crate::experiments::where_accepted(settings.clone(), "smoothing", self.smoothing)
    }
}

/// Leave-one-out error over the fitting inputs: for each input, fit `settings` (with `photo`'s
/// sampling and smoothing) to the other inputs and score the held-back image (saturated pixels
/// left out). Needs at least 2 inputs.
pub fn held_back_error(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
    photo: &PhotoSettings,
) -> Result<ErrorSums> {
    if inputs.len() < 2 {
        return Err(Error::invalid("validation", "leave-one-out needs at least 2 input images"));
    }
    let settings = photo.apply(settings);
    let mut total = ErrorSums::default();
    for (j, &held) in inputs.iter().enumerate() {
        let rest: Vec<usize> = inputs.iter().enumerate().filter(|(i, _)| *i != j).map(|(_, &x)| x).collect();
        let set = photo.samples(capture, &rest)?;
        let mut report = FitReport::default();
        let model = registry::fit_samples(&set, &settings, &mut report, &mut |_| {})?;
        let predicted = eval::predict(model.as_ref(), capture, &[held])?;
        total.merge(&eval::image_sums(capture, held, &predicted[0]).counted);
    }
    Ok(total)
}

/// One candidate of [`choose_settings`] and its held-back relative RMS error.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Candidate {
    /// The candidate.
    pub photo: PhotoSettings,
    /// Its RBF centre budget.
    pub centres: usize,
    /// Leave-one-out relative RMS error over the inputs.
    pub held_back_rms: f64,
}

/// Choose smoothing (from `smoothings`) and then the outlier threshold (from `outlier_ks`, `None`
/// = off) by [`held_back_error`] of `settings` on `inputs`, one after the other (smoothing first,
/// with rejection off). Returns the best and every candidate tried, in order.
pub fn choose_settings(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
    samples: &SampleOptions,
    smoothings: &[f64],
    outlier_ks: &[Option<f32>],
) -> Result<(PhotoSettings, Vec<Candidate>)> {
    let mut tried: Vec<Candidate> = Vec::new();
    let score = |photo: PhotoSettings| -> Result<Candidate> {
        let held_back_rms = held_back_error(capture, inputs, settings, &photo)?.relative_rms();
        Ok(Candidate {
            photo,
            centres: settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES),
            held_back_rms,
        })
    };
    let best_of = |tried: &[Candidate]| {
        tried.iter().min_by(|a, b| a.held_back_rms.total_cmp(&b.held_back_rms)).map(|c| c.photo.clone())
    };
    for &s in smoothings {
        tried.push(score(PhotoSettings { samples: samples.clone(), smoothing: s })?);
    }
    let smoothing = best_of(&tried).map_or(0.0, |p| p.smoothing);
    for &k in outlier_ks.iter().filter(|k| k.is_some()) {
        tried.push(score(PhotoSettings {
            samples: SampleOptions { outlier_k: k, ..samples.clone() },
            smoothing,
        })?);
    }
    let best = best_of(&tried).unwrap_or(PhotoSettings { samples: samples.clone(), smoothing: 0.0 });
    Ok((best, tried))
}
