//! `auto`: choose the model for a capture by cross-validation over its input images only — never
//! the test images — among a few candidates, then fit the winner on every input.
//!
//! The candidates (see [`default_candidates`]) share one sample set: the inputs' samples with
//! cast-shadowed pixels left out (the capture's height field, [`crate::shadows`]). The inputs are
//! split into `min(K, 5)` folds by position (input `j` in fold `j mod folds`); each candidate is
//! fitted to every fold's complement and predicts the fold's images, with the cast shadows its
//! kind asks for. A candidate's score is the relative RMS error pooled over every held-back
//! image (pixels saturated in the held-back image left out); the lowest wins, ties to the first.
//! A candidate that fails on some fold scores `∞` and the note says why. A candidate that
//! refines another ([`Candidate::refines`]) is validated only when that one leads so far.
//!
//! With fewer than 2 inputs there is nothing to hold back: the first candidate is fitted.

use crate::eval::{self, ErrorSums};
use crate::fitting::{FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use crate::registry;
use crate::samples::{self, SampleOptions, SampleSet};
use crate::shadows::HeightField;
use crate::sharing::diffuse_base::{DiffuseBaseKind, DiffuseBaseParams};
use refshare_capture::Capture;
use refshare_core::Result;

/// Largest number of cross-validation folds.
pub const MAX_FOLDS: usize = 5;

/// One candidate of `auto`.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// Its label in the table.
    pub label: String,
    /// What it fits (sample options are `auto`'s own).
    pub settings: FitSettings,
    /// Validate it only when the candidate with this index leads the ones before it (a refinement
    /// of that candidate, not worth its cost otherwise).
    pub refines: Option<usize>,
}

/// `auto`'s candidates: diffuse-base with a per-pixel albedo (textured, multi-material objects),
/// diffuse-base with one albedo (a single glossy material), per-pixel Lambertian; when the
/// one-albedo candidate leads, the hybrid (a Ward lobe under the one-albedo rest), whose
/// lobe extrapolates highlights clipped in every input.
///
/// Regions over clustered materials ([`crate::segment`]) were a candidate refining the per-pixel
/// albedo and were taken out: on the DiLiGenT cat at K = 5 the folds preferred them (0.1520
/// against 0.1555) while the held-out photographs did not (0.1274 against 0.1153); at K = 5 a
/// 2 % difference between the folds' scores is noise.
pub fn default_candidates(seed: u64) -> Vec<Candidate> {
    let one_material = FitSettings::of::<DiffuseBaseKind>(&DiffuseBaseParams::global()).seeded(seed);
    let candidate = |label: &str, settings| Candidate { label: label.into(), settings, refines: None };
    vec![
        candidate("diffuse-base, per-pixel albedo", FitSettings::new(ModelKind::DiffuseBase).seeded(seed)),
        candidate("diffuse-base, one albedo", one_material),
        candidate("lambertian (per pixel)", FitSettings::new(ModelKind::Lambertian).seeded(seed)),
        Candidate {
            refines: Some(1),
            ..candidate("hybrid: ward + one albedo", FitSettings::new(ModelKind::Hybrid).seeded(seed))
        },
    ]
}

/// The sample options of `auto`: the defaults with cast shadows left out.
pub fn sample_options() -> SampleOptions {
    SampleOptions { cast_shadows: true, ..SampleOptions::default() }
}

/// One row of `auto`'s table.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Scored {
    /// The candidate's label.
    pub label: String,
    /// Cross-validated relative RMS error over the held-back input images (`∞`: a fold failed).
    pub held_out_rms: f64,
}

/// What `auto` tried and chose.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AutoReport {
    /// Number of folds (0: too few inputs to validate).
    pub folds: usize,
    /// Every candidate, in order.
    pub rows: Vec<Scored>,
    /// Index of the chosen row.
    pub chosen: usize,
    /// The chosen candidate's settings.
    #[serde(skip)]
    pub settings: FitSettings,
}

impl AutoReport {
    /// The table as text lines.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!("auto: {}-fold cross-validation over the input images", self.folds)];
        for (i, r) in self.rows.iter().enumerate() {
            let mark = if i == self.chosen { "  <- chosen" } else { "" };
            if r.held_out_rms.is_nan() {
                out.push(format!(
                    "  {:<36} not validated (refines a candidate that did not lead){mark}",
                    r.label
                ));
            } else {
                out.push(format!("  {:<36} held-out rel. RMS {:.4}{mark}", r.label, r.held_out_rms));
            }
        }
        out
    }
}

/// Fit `auto` to the listed inputs of `capture` (module docs).
pub fn fit(
    capture: &Capture,
    inputs: &[usize],
    candidates: &[Candidate],
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport, AutoReport)> {
    let start = std::time::Instant::now();
    if candidates.is_empty() {
        return Err(refshare_core::Error::invalid("--model auto", "no candidates"));
    }
    for &i in inputs.iter().filter(|&&i| i < capture.images.len()) {
        refshare_capture::checks::check_input_usable(capture, i)?;
    }
    progress(&FitProgress::Stage("integrating the height field".into()));
    let heights = HeightField::from_geometry(&capture.geometry, &capture.camera)?;
    progress(&FitProgress::Stage("extracting samples".into()));
    let all = samples::extract_with(capture, inputs, &sample_options(), Some(&heights))?;
    let folds = inputs.len().min(MAX_FOLDS);
    let mut rows = Vec::with_capacity(candidates.len());
    let mut notes = Vec::new();
    for c in candidates {
        if c.refines.is_some_and(|i| !leads(i, &rows)) || (folds < 2 && !rows.is_empty()) {
            rows.push(Scored { label: c.label.clone(), held_out_rms: f64::NAN });
            continue;
        }
        progress(&FitProgress::Stage(format!("validating {}", c.label)));
        let score = if folds < 2 {
            Ok(f64::NAN)
        } else {
            cross_validate(capture, inputs, &all, &c.settings, folds, &heights)
        };
        let held_out_rms = score.unwrap_or_else(|e| {
            notes.push(format!("auto: {} failed in validation: {e}", c.label));
            f64::INFINITY
        });
        rows.push(Scored { label: c.label.clone(), held_out_rms });
    }
    let chosen = (0..rows.len())
        .filter(|&i| rows[i].held_out_rms.is_finite())
        .min_by(|&a, &b| rows[a].held_out_rms.total_cmp(&rows[b].held_out_rms).then(a.cmp(&b)))
        .unwrap_or(0);
    progress(&FitProgress::Stage(format!("fitting {} to every input", rows[chosen].label)));
    let settings = FitSettings { samples: sample_options(), ..candidates[chosen].settings.clone() };
    let mut report = FitReport { samples: all.report, ..FitReport::default() };
    let model = registry::fit_samples(&all, &settings, &mut report, progress)?;
    let auto = AutoReport { folds: if folds < 2 { 0 } else { folds }, rows, chosen, settings };
    report.notes.extend(notes);
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report, auto))
}

/// Whether row `i` has the lowest score among the rows validated so far (NaN: not validated).
fn leads(i: usize, rows: &[Scored]) -> bool {
    let lowest =
        |r: &Scored| rows.iter().all(|o| o.held_out_rms.is_nan() || r.held_out_rms <= o.held_out_rms);
    rows.get(i).is_some_and(lowest)
}

/// The pooled held-back relative RMS error of `settings` over `folds` folds of the inputs.
fn cross_validate(
    capture: &Capture,
    inputs: &[usize],
    all: &SampleSet,
    settings: &FitSettings,
    folds: usize,
    heights: &HeightField,
) -> Result<f64> {
    let mut total = ErrorSums::default();
    for fold in 0..folds {
        let held: Vec<usize> =
            inputs.iter().enumerate().filter(|(j, _)| j % folds == fold).map(|(_, &i)| i).collect();
        let train = all.select(|s| !held.contains(&(all.image[s] as usize)));
        let mut report = FitReport::default();
        let model = registry::fit_samples(&train, settings, &mut report, &mut |_| {})?;
        let shadows = model.casts_shadows().then_some(heights);
        let predicted = eval::predict_with(model.as_ref(), capture, &held, shadows)?;
        for (&i, p) in held.iter().zip(&predicted) {
            total.merge(&eval::image_sums(capture, i, p).counted);
        }
    }
    Ok(total.relative_rms())
}
