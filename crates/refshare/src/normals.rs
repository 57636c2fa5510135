//! A capture's normals chosen by folds over its inputs: photometric stereo's estimators, and
//! each refined by the shared reflectance ([`crate::refine`]), are scored by how well a model
//! fitted on some inputs with those normals predicts the others.
//!
//! Which normals relight best is not which are nearest the truth. A least-squares normal absorbs
//! part of what a Lambertian model cannot explain (interreflection, a soft highlight) and can
//! relight a matte object better than the robust one; on a glossy one its highlights bend it. So
//! no estimator is best everywhere, and the choice is made per capture, as `auto` chooses a kind.
//! In each fold every candidate estimates its normals from the fold's training inputs only (the
//! held-out photo never shapes them), the scoring model ([`scoring_fit`]) is fitted to those
//! inputs under them, and it predicts the held-out photos. The candidate with the lowest pooled
//! held-out error wins (the first on ties); it then estimates the normals from every input.

use crate::eval::{self, ErrorSums};
use crate::fitting::{FitProgress, FitSettings};
use crate::refine::{refine_normals, RefineSettings};
use crate::registry;
use refshare_capture::Capture;
use refshare_core::{Error, Result};
use refshare_photometry::stereo::{photometric_stereo, StereoMethod, StereoSettings};

/// Where a candidate's normals start.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// The capture's own normals (a scan's, or given ones).
    Given,
    /// Photometric stereo on the training photos.
    Stereo(StereoSettings),
}

/// One way to get a capture's normals from some of its photos.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalsCandidate {
    /// Where the normals start.
    pub start: Start,
    /// Refined by the shared reflectance after that, when set.
    pub refine: Option<RefineSettings>,
}

impl NormalsCandidate {
    /// Photometric stereo with `method` (the default settings otherwise), unrefined.
    pub fn stereo(method: StereoMethod) -> NormalsCandidate {
        NormalsCandidate {
            start: Start::Stereo(StereoSettings { method, ..Default::default() }),
            refine: None,
        }
    }

    /// The capture's own normals, unrefined.
    pub fn given() -> NormalsCandidate {
        NormalsCandidate { start: Start::Given, refine: None }
    }

    /// This candidate, refined with the default settings.
    pub fn refined(self) -> NormalsCandidate {
        NormalsCandidate { refine: Some(RefineSettings::default()), ..self }
    }

    /// The candidate a name says: `robust`, `least-squares` or `given`, each optionally followed
    /// by ` refined` (`"robust refined"`).
    pub fn parse(name: &str) -> Result<NormalsCandidate> {
        let (start, refined) = match name.trim().strip_suffix("refined") {
            Some(rest) => (rest.trim(), true),
            None => (name.trim(), false),
        };
        let c = match start {
            "robust" => NormalsCandidate::stereo(StereoMethod::Robust),
            "least-squares" => NormalsCandidate::stereo(StereoMethod::LeastSquares),
            "given" => NormalsCandidate::given(),
            _ => {
                return Err(Error::invalid(
                    "normals",
                    format!(
                    "{name:?}: expected robust, least-squares or given, optionally followed by \" refined\""
                ),
                ))
            }
        };
        Ok(if refined { c.refined() } else { c })
    }

    /// The candidates photometric stereo offers by default: robust and least squares. Robust
    /// refined is not among them: over the eight DiLiGenT objects at K = 5 the folds chose it
    /// once (the ball), where it predicted the test photos worse (docs/RESULTS.md).
    pub fn stereo_defaults() -> Vec<NormalsCandidate> {
        vec![
            NormalsCandidate::stereo(StereoMethod::Robust),
            NormalsCandidate::stereo(StereoMethod::LeastSquares),
        ]
    }

    /// Whether photometric stereo makes this candidate's normals.
    pub fn is_stereo(&self) -> bool {
        matches!(self.start, Start::Stereo(_))
    }

    /// A label for reports.
    pub fn label(&self) -> String {
        let start = match &self.start {
            Start::Given => "given normals",
            Start::Stereo(s) if s.method == StereoMethod::Robust => "photometric stereo (robust)",
            Start::Stereo(_) => "photometric stereo (least squares)",
        };
        if self.refine.is_some() {
            format!("{start}, refined")
        } else {
            start.to_string()
        }
    }

    /// The candidate's normals for `capture` from its photos `images` (the refinement's model is
    /// fitted to them with `fit`). Pixels photometric stereo cannot solve from these photos keep
    /// the capture's normal, so that every candidate is scored on the same pixels.
    pub fn normals(&self, capture: &Capture, images: &[usize], fit: &FitSettings) -> Result<Vec<[f32; 3]>> {
        let start = match &self.start {
            Start::Given => capture.geometry.normal.clone(),
            Start::Stereo(settings) => {
                let solved = photometric_stereo(capture, images, settings)?.normal;
                let kept = capture.geometry.normal.iter();
                solved
                    .iter()
                    .zip(kept)
                    .map(|(n, &old)| if n.iter().all(|&c| c == 0.0) { old } else { *n })
                    .collect()
            }
        };
        let Some(settings) = &self.refine else { return Ok(start) };
        let under_start = with_normals(capture, start.clone());
        let (model, _) = registry::fit(&under_start, images, fit, &mut |_| {})?;
        Ok(refine_normals(&under_start, images, model.as_ref(), &start, settings)?.normal)
    }
}

/// The model the folds score normals with: `auto`'s first candidate (the per-pixel diffuse base),
/// which every object of the benchmark can carry, with `auto`'s sample options.
pub fn scoring_fit(seed: u64) -> FitSettings {
    let first = crate::auto::default_candidates(seed).swap_remove(0);
    FitSettings { samples: crate::auto::sample_options(), ..first.settings }
}

/// What [`choose_normals`] measured and chose.
#[derive(Clone, Debug)]
pub struct NormalsChoice {
    /// Folds over the inputs; 0 when there was nothing to choose or too few inputs to fold.
    pub folds: usize,
    /// Per candidate: its label and pooled held-out relative RMS over the folds (NaN unscored).
    pub scores: Vec<(String, f64)>,
    /// The candidate chosen.
    pub chosen: usize,
    /// Its normals from every input.
    pub normal: Vec<[f32; 3]>,
    /// The candidates that failed in a fold, and why (their score is infinite).
    pub failures: Vec<String>,
}

impl NormalsChoice {
    /// The report's lines: one per candidate, the chosen one marked.
    pub fn lines(&self) -> Vec<String> {
        let mut lines = vec![if self.folds == 0 {
            "normals not scored: one candidate, or too few inputs to fold (each fold needs 3 training \
             photos); the first candidate is used"
                .to_string()
        } else {
            format!(
                "normals chosen over {} folds (held-out rel. RMS of the per-pixel diffuse base):",
                self.folds
            )
        }];
        for (i, (label, rms)) in self.scores.iter().enumerate() {
            let mark = if i == self.chosen { "  <- chosen" } else { "" };
            let score = match rms {
                r if r.is_nan() => "not scored".to_string(),
                r if r.is_infinite() => "failed".to_string(),
                r => format!("{r:.4}"),
            };
            lines.push(format!("  {label:<44} {score}{mark}"));
        }
        lines.extend(self.failures.iter().map(|f| format!("  ({f})")));
        lines
    }
}

/// Choose among `candidates` by folds over `inputs` (module docs) and estimate the chosen one's
/// normals from every input.
pub fn choose_normals(
    capture: &Capture,
    inputs: &[usize],
    candidates: &[NormalsCandidate],
    fit: &FitSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<NormalsChoice> {
    if candidates.is_empty() {
        return Err(Error::invalid("normals", "no candidate normals to choose from"));
    }
    let folds = inputs.len().min(crate::auto::MAX_FOLDS);
    let fold = |f: usize, held: bool| -> Vec<usize> {
        inputs.iter().enumerate().filter(|(j, _)| (j % folds == f) == held).map(|(_, &i)| i).collect()
    };
    let foldable = candidates.len() > 1 && folds >= 2 && (0..folds).all(|f| fold(f, false).len() >= 3);
    // Per candidate its pooled sums, or why it failed in a fold (photometric stereo or the fit
    // refused): such a candidate is out.
    let mut outcome: Vec<std::result::Result<ErrorSums, String>> =
        vec![Ok(ErrorSums::default()); candidates.len()];
    // One copy of the capture, its normals replaced per candidate (the images are not copied again).
    let mut under = capture.clone();
    for f in (0..folds).filter(|_| foldable) {
        let (held, train) = (fold(f, true), fold(f, false));
        for (c, result) in candidates.iter().zip(&mut outcome) {
            let Ok(total) = result else { continue };
            progress(&FitProgress::Stage(format!("normals: fold {} of {folds}, {}", f + 1, c.label())));
            let mut scored = || -> Result<ErrorSums> {
                under.geometry.normal = c.normals(capture, &train, fit)?;
                let (model, _) = registry::fit(&under, &train, fit, &mut |_| {})?;
                held_out(model.as_ref(), &under, &held)
            };
            match scored() {
                Ok(sums) => total.merge(&sums),
                Err(e) => *result = Err(format!("{} failed in fold {}: {e}", c.label(), f + 1)),
            }
        }
    }
    let failures: Vec<String> = outcome.iter().filter_map(|r| r.as_ref().err().cloned()).collect();
    if foldable && failures.len() == candidates.len() {
        return Err(Error::invalid("normals", format!("every candidate failed: {}", failures.join("; "))));
    }
    let scores: Vec<(String, f64)> = candidates
        .iter()
        .zip(&outcome)
        .map(|(c, result)| {
            let rms = match (foldable, result) {
                (false, _) => f64::NAN,
                (true, Err(_)) => f64::INFINITY,
                (true, Ok(sums)) => sums.relative_rms(),
            };
            (c.label(), rms)
        })
        .collect();
    let mut chosen = 0;
    for (i, (_, rms)) in scores.iter().enumerate() {
        if *rms < scores[chosen].1 {
            chosen = i;
        }
    }
    progress(&FitProgress::Stage(format!("normals: {} from every input", candidates[chosen].label())));
    let normal = candidates[chosen].normals(capture, inputs, fit)?;
    Ok(NormalsChoice { folds: if foldable { folds } else { 0 }, scores, chosen, normal, failures })
}

/// `capture` under other normals (the mask and everything else kept).
fn with_normals(capture: &Capture, normal: Vec<[f32; 3]>) -> Capture {
    let mut c = capture.clone();
    c.geometry.normal = normal;
    c
}

/// The counted error sums of `model` over the photos `held` (rendered with its cast shadows).
fn held_out(model: &dyn refshare_core::Reflectance, capture: &Capture, held: &[usize]) -> Result<ErrorSums> {
    let predicted = eval::predict(model, capture, held)?;
    let mut sums = ErrorSums::default();
    for (&i, image) in held.iter().zip(&predicted) {
        sums.merge(&eval::image_sums(capture, i, image).counted);
    }
    Ok(sums)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::refine::tests::{mean_angle, tilted_sphere, FIVE_LIGHTS};

    #[test]
    fn the_folds_keep_a_refinement_that_undoes_a_tilt() {
        // Eight lights, so that each fold's model is fitted to six or seven photos.
        let mut lights = FIVE_LIGHTS.to_vec();
        lights.extend([(0.6, -0.2, 0.75), (-0.6, 0.0, 0.8), (0.2, 0.6, 0.75)]);
        let (capture, truth) = tilted_sphere(40, &lights, 6.0);
        let inputs: Vec<usize> = (0..lights.len()).collect();
        let candidates = [NormalsCandidate::given(), NormalsCandidate::given().refined()];
        let choice = choose_normals(&capture, &inputs, &candidates, &scoring_fit(1), &mut |_| {}).unwrap();
        eprintln!("{}", choice.lines().join("\n"));
        assert_eq!((choice.folds, choice.chosen), (5, 1));
        let mask = &capture.geometry.mask;
        let (before, after) =
            (mean_angle(&capture.geometry.normal, &truth, mask), mean_angle(&choice.normal, &truth, mask));
        // The model was fitted to the tilted normals, so one round undoes only part of the tilt
        // (6.00° → 2.99° at the default prior when written).
        eprintln!("mean normal error {before:.2}° → {after:.2}°");
        assert!(after < 0.75 * before, "mean error {before:.2}° → {after:.2}°");
    }

    #[test]
    fn candidates_parse_from_their_names() {
        let robust = NormalsCandidate::stereo_defaults().swap_remove(0);
        assert_eq!(NormalsCandidate::parse("robust refined").unwrap(), robust.refined());
        assert_eq!(
            NormalsCandidate::parse(" least-squares ").unwrap(),
            NormalsCandidate::stereo(StereoMethod::LeastSquares)
        );
        assert!(NormalsCandidate::parse("given refined").unwrap().refine.is_some());
        let e = NormalsCandidate::parse("lsq").unwrap_err().to_string();
        assert!(e.contains("\"lsq\"") && e.contains("least-squares"), "{e}");
    }

    #[test]
    fn candidates_that_all_fail_are_a_clear_error() {
        let (capture, _) = tilted_sphere(24, &FIVE_LIGHTS, 3.0);
        let candidates = NormalsCandidate::stereo_defaults();
        // More centres than samples: every fold's fit is refused.
        let fit = scoring_fit(1).with("centres", 1_000_000usize);
        let e = choose_normals(&capture, &[0, 1, 2, 3, 4], &candidates, &fit, &mut |_| {}).unwrap_err();
        let e = e.to_string();
        eprintln!("{e}");
        assert!(e.contains("every candidate failed") && e.contains("(robust) failed in fold 1"), "{e}");
    }

    #[test]
    fn too_few_inputs_to_fold_keep_the_first_candidate() {
        let (capture, _) = tilted_sphere(24, &FIVE_LIGHTS[..3], 3.0);
        let candidates = [
            NormalsCandidate::stereo(StereoMethod::Robust),
            NormalsCandidate::stereo(StereoMethod::LeastSquares),
        ];
        let choice = choose_normals(&capture, &[0, 1, 2], &candidates, &scoring_fit(1), &mut |_| {}).unwrap();
        assert_eq!((choice.folds, choice.chosen), (0, 0));
        assert!(choice.scores.iter().all(|(_, r)| r.is_nan()));
    }
}
