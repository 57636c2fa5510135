//! `auto`: choose the model for a capture by cross-validation over its input images only — never
//! the test images — among a few candidates, screen the choice, then keep its fit to every input.
//!
//! The candidates (see [`default_candidates`]) share one sample set: the inputs' samples with
//! cast-shadowed pixels left out (the capture's height field, [`crate::shadows`]). The inputs are
//! split into `min(K, 5)` folds by position (input `j` in fold `j mod folds`); each candidate is
//! fitted to every fold's complement and predicts the fold's images, with the cast shadows its
//! kind asks for. A candidate's score is the relative RMS error pooled over every held-back
//! image, its saturated channels scored as censored ([`crate::eval`]: a clipped highlight still
//! says the prediction should reach the clip level, and hybrids differ most there), and each
//! held-back image's own error is kept. A candidate that fails on some fold scores `∞` and the
//! note says why. A candidate that refines another ([`Candidate::refines`]) is validated only
//! when that one leads.
//!
//! **The rule** (a noise margin): the candidates are listed safest first, and the first one
//! in line is the reference. A variant of it ([`Candidate::stands_in_for`]: the per-pixel albedo
//! with a prior towards the albedo of its surroundings, [`ALBEDO_PRIOR`]) is the same model,
//! regularized: keeping the reference means keeping whichever of the two scores lower, with no
//! margin between them. The lowest-scoring other candidate replaces what keeping the reference
//! gives only when it beats it by more than [`NOISE_MULTIPLE`] standard errors of the candidate's
//! paired per-image differences with the plain reference (the fold noise) and by more than
//! [`RELATIVE_MARGIN`] of what keeping it gives. Five folds cannot tell a 2 % difference from
//! luck, folds of K − 1 inputs are harder on per-pixel fits than the fit to all K, and a shared
//! residual that wins by luck can be wrong everywhere away from the inputs.
//!
//! **The screen** ([`crate::screen`]): every validated candidate is fitted to every input and its
//! fit rendered at the fitted points under a dense set of directions; a fit that predicts
//! implausible radiance or directional albedo there is rejected before the rule is applied, and
//! the report says why. The chosen candidate's fit is the model returned.
//!
//! With fewer than 2 inputs there is nothing to hold back: the first candidate is fitted and
//! screened.

use crate::eval::{self, ErrorSums};
use crate::fitting::{FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use crate::registry;
use crate::samples::{self, SampleOptions, SampleSet};
use crate::screen::{self, ScreenResult, ScreenSettings};
use crate::shadows::HeightField;
use crate::sharing::diffuse_base::{DiffuseBaseKind, DiffuseBaseParams};
use refshare_capture::Capture;
use refshare_core::Result;

/// Largest number of cross-validation folds.
pub const MAX_FOLDS: usize = 5;

/// How many fold-noise standard errors a candidate must beat the reference by to replace it.
/// Chosen by leave-one-object-out over the eight DiLiGenT objects at K ∈ {3, 5, 10}
/// (docs/RESULTS.md, "auto's rule"): inside the settings that choose the best candidate on every
/// object, away from their edges.
pub const NOISE_MULTIPLE: f64 = 3.0;

/// The share of the reference's fold error a candidate must also beat it by. Folds fit K − 1
/// inputs, and a candidate that shares more across the surface can win them by luck. Over ER's
/// three seeds (docs/RESULTS.md, "auto's rule", the family's score), against the score of
/// keeping the reference family, the switches that should not be made gain at most 0.075 of it
/// (a one-albedo or hybrid kind on a textured object; aside from the cow at K = 3, where the two
/// choices are within 0.4–5.1 % of each other) and the ones that should (the ball's hybrids) at
/// least 0.309: the margin is set inside that gap, near its middle, rather than at the
/// cross-validated loss's minimum of 0.30, one grid step from the ball's edge.
pub const RELATIVE_MARGIN: f64 = 0.2;

/// The albedo prior of the per-pixel candidate's variant, in samples
/// ([`crate::sharing::diffuse_base`]'s `albedo_prior`): with few photographs a point's own
/// albedo trades off against its scale and ambient term, and the albedo of its surroundings is a
/// good guess; the folds decide per capture whether the variant stands in for the plain
/// per-pixel albedo. Chosen with [`ALBEDO_PRIOR_RADIUS`] by leave-one-object-out over the eight
/// DiLiGenT objects (docs/RESULTS.md, "The albedo prior").
pub const ALBEDO_PRIOR: f64 = 1.0;

/// The surroundings of [`ALBEDO_PRIOR`]: texels within this half-width, a fraction of the
/// grid's larger side. The whole surface's one albedo fooled the folds where a second material
/// is hardly lit by any input (`tests/real_kinds.rs`).
pub const ALBEDO_PRIOR_RADIUS: f64 = 0.03;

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
    /// A variant of the candidate with this index (its settings with one more regularizer): when
    /// the rule keeps that candidate and this one scores lower on the folds, this one is chosen
    /// instead, with no margin (module docs, the rule).
    pub stands_in_for: Option<usize>,
}

impl Candidate {
    /// A candidate validated always, refining and standing in for no other.
    pub fn new(label: &str, settings: FitSettings) -> Self {
        Candidate { label: label.into(), settings, refines: None, stands_in_for: None }
    }
}

/// `auto`'s candidates: diffuse-base with a per-pixel albedo (textured, multi-material objects),
/// diffuse-base with one albedo (a single glossy material), per-pixel Lambertian; when the
/// one-albedo candidate leads, the hybrids (a Ward or a 3-lobe Lafortune lobe under the
/// one-albedo rest), whose lobe extrapolates highlights clipped in every input. Lafortune's lobes
/// are bounded ([`crate::baselines::lafortune`]); the folds choose between the two lobes. Last,
/// the per-pixel albedo with a prior towards the albedo of its surroundings ([`ALBEDO_PRIOR`]),
/// which stands in for the plain per-pixel candidate where it scores lower.
///
/// Regions over clustered materials ([`crate::segment`]) were a candidate refining the per-pixel
/// albedo and were taken out: on the DiLiGenT cat at K = 5 the folds preferred them (0.1520
/// against 0.1555) while the held-out photographs did not (0.1274 against 0.1153); at K = 5 a
/// 2 % difference between the folds' scores is noise.
pub fn default_candidates(seed: u64) -> Vec<Candidate> {
    let one_material = FitSettings::of::<DiffuseBaseKind>(&DiffuseBaseParams::global()).seeded(seed);
    let candidate = Candidate::new;
    vec![
        candidate("diffuse-base, per-pixel albedo", FitSettings::new(ModelKind::DiffuseBase).seeded(seed)),
        candidate("diffuse-base, one albedo", one_material),
        candidate("lambertian (per pixel)", FitSettings::new(ModelKind::Lambertian).seeded(seed)),
        Candidate {
            refines: Some(1),
            ..candidate("hybrid: ward + one albedo", FitSettings::new(ModelKind::Hybrid).seeded(seed))
        },
        Candidate {
            refines: Some(1),
            ..candidate(
                "hybrid: lafortune + one albedo",
                FitSettings::new(ModelKind::Hybrid).with("lobe", ModelKind::Lafortune).seeded(seed),
            )
        },
        Candidate {
            stands_in_for: Some(0),
            ..candidate(
                "diffuse-base, albedo prior",
                FitSettings::new(ModelKind::DiffuseBase)
                    .with("albedo_prior", ALBEDO_PRIOR)
                    .with("albedo_prior_radius", ALBEDO_PRIOR_RADIUS)
                    .seeded(seed),
            )
        },
    ]
}

/// The sample options of `auto`: the defaults with cast shadows left out.
pub fn sample_options() -> SampleOptions {
    SampleOptions { cast_shadows: true, ..SampleOptions::default() }
}

/// One row of `auto`'s table.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scored {
    /// The candidate's label.
    pub label: String,
    /// Cross-validated relative RMS error over the held-back input images (`∞`: a fold failed;
    /// NaN: not validated).
    pub held_out_rms: f64,
    /// Each held-back image's relative RMS error, in input order (empty when not validated).
    pub per_image: Vec<f64>,
    /// One standard error of the mean per-image difference to the reference (the first row that
    /// passed): the fold noise the rule compares improvements with (NaN for the reference).
    pub noise: f64,
    /// The screen of its fit to every input (`None`: not screened, it was never in line to be chosen).
    pub screen: Option<ScreenResult>,
    /// The row it stands in for where the rule keeps that row and it scores lower
    /// ([`Candidate::stands_in_for`]).
    #[serde(default)]
    pub stands_in_for: Option<usize>,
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
    /// Why it was chosen, in words (the rule and its numbers).
    pub reason: String,
    /// The screen's constants.
    pub screen: ScreenSettings,
    /// The chosen candidate's settings.
    #[serde(skip)]
    pub settings: FitSettings,
}

impl AutoReport {
    /// The record a model file keeps ([`crate::model_file::Provenance::auto`]): this report as
    /// JSON with the printed table under `lines`.
    pub fn record(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        v["lines"] = self.lines().into();
        v
    }

    /// The table as text lines.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "auto: {}-fold cross-validation over the input images, screen, noise-margin rule",
            self.folds
        )];
        for (i, r) in self.rows.iter().enumerate() {
            let mark = if i == self.chosen { "  <- chosen" } else { "" };
            if self.folds == 0 {
                out.push(format!("  {:<36} not validated (one input: nothing to hold back){mark}", r.label));
            } else if r.held_out_rms.is_nan() {
                out.push(format!(
                    "  {:<36} not validated (refines a candidate that did not lead){mark}",
                    r.label
                ));
            } else {
                let noise = if r.noise.is_nan() { String::new() } else { format!(" ± {:.4}", r.noise) };
                out.push(format!("  {:<36} held-out rel. RMS {:.4}{noise}{mark}", r.label, r.held_out_rms));
            }
            if let Some(s) = &r.screen {
                out.push(format!("      {}", s.line()));
            }
        }
        out.push(format!("  {}", self.reason));
        out
    }
}

/// Every candidate validated, fitted to every input and screened: what the rule chooses from.
pub struct Trial {
    /// One row per candidate.
    pub rows: Vec<Scored>,
    /// Each row's fit to every input and its report (`None`: not validated, or it failed).
    pub fits: Vec<Option<(Box<dyn SavedModel>, FitReport)>>,
    /// Number of folds.
    pub folds: usize,
    /// Failures worth telling.
    pub notes: Vec<String>,
}

/// What `auto` validates on: the input images' samples, and each input predicted where it was
/// taken. A single-view capture ([`CaptureInputs`]) and a multi-view one
/// (the multi-view module's `ViewInputs`) differ only here.
pub trait Inputs: Sync {
    /// Number of input images.
    fn count(&self) -> usize;
    /// Every input's samples.
    fn samples(&self) -> &SampleSet;
    /// The value of [`SampleSet::image`] for the samples of input `j`.
    fn sample_image(&self, j: usize) -> u32;
    /// The sample options the samples were extracted with (recorded in the chosen settings).
    fn sample_options(&self) -> SampleOptions;
    /// The error of `model` on input `j`, predicted at its view under its light with the cast
    /// shadows the model asks for.
    fn held_out_sums(&self, model: &dyn SavedModel, j: usize) -> Result<ErrorSums>;
}

/// The inputs of a single-view capture: cast-shadowed pixels left out of the samples by its
/// height field, and predicted with it for the kinds that cast shadows.
pub struct CaptureInputs<'a> {
    capture: &'a Capture,
    inputs: Vec<usize>,
    heights: HeightField,
    samples: SampleSet,
}

impl<'a> CaptureInputs<'a> {
    /// Check the inputs, integrate the height field and extract the samples.
    pub fn new(
        capture: &'a Capture,
        inputs: &[usize],
        progress: &mut dyn FnMut(&FitProgress),
    ) -> Result<CaptureInputs<'a>> {
        for &i in inputs.iter().filter(|&&i| i < capture.images.len()) {
            refshare_capture::checks::check_input_usable(capture, i)?;
        }
        progress(&FitProgress::Stage("integrating the height field".into()));
        let heights = HeightField::from_geometry(&capture.geometry, &capture.camera)?;
        progress(&FitProgress::Stage("extracting samples".into()));
        let samples = samples::extract_with(capture, inputs, &sample_options(), Some(&heights))?;
        Ok(CaptureInputs { capture, inputs: inputs.to_vec(), heights, samples })
    }
}

impl Inputs for CaptureInputs<'_> {
    fn count(&self) -> usize {
        self.inputs.len()
    }
    fn samples(&self) -> &SampleSet {
        &self.samples
    }
    fn sample_image(&self, j: usize) -> u32 {
        self.inputs[j] as u32
    }
    fn sample_options(&self) -> SampleOptions {
        sample_options()
    }
    fn held_out_sums(&self, model: &dyn SavedModel, j: usize) -> Result<ErrorSums> {
        let predicted = self.predict(model, j)?;
        Ok(eval::image_sums(self.capture, self.inputs[j], &predicted).censored)
    }
}

impl CaptureInputs<'_> {
    /// Input `j` as `model` predicts it, with the cast shadows the model asks for.
    pub fn predict(&self, model: &dyn SavedModel, j: usize) -> Result<Vec<[f32; 3]>> {
        let shadows = model.casts_shadows().then_some(&self.heights);
        Ok(eval::predict_with(model, self.capture, &[self.inputs[j]], shadows)?.remove(0))
    }
}

/// Validate, fit and screen every candidate (module docs) without choosing.
pub fn trial(
    inputs: &dyn Inputs,
    candidates: &[Candidate],
    screen_settings: &ScreenSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<Trial> {
    if candidates.is_empty() {
        return Err(refshare_core::Error::invalid("model", "auto was given no candidates"));
    }
    let folds = inputs.count().min(MAX_FOLDS);
    let mut notes = Vec::new();
    let mut rows = validate_all(candidates, folds, progress, &mut notes, &mut |settings| {
        cross_validate(inputs, &FitSettings { samples: inputs.sample_options(), ..settings.clone() }, folds)
    });
    let mut fits = Vec::with_capacity(rows.len());
    for (row, c) in rows.iter_mut().zip(candidates) {
        let settings = FitSettings { samples: inputs.sample_options(), ..c.settings.clone() };
        fits.push(fit_and_screen(row, &settings, inputs.samples(), screen_settings, progress, &mut notes));
    }
    Ok(Trial { rows, fits, folds, notes })
}

/// Fit `auto` to the listed inputs of `capture` (module docs).
pub fn fit(
    capture: &Capture,
    inputs: &[usize],
    candidates: &[Candidate],
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport, AutoReport)> {
    let start = std::time::Instant::now();
    let on = CaptureInputs::new(capture, inputs, progress)?;
    let (model, mut report, auto) = fit_on(&on, candidates, progress)?;
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report, auto))
}

/// Fit `auto` on any [`Inputs`] (module docs).
pub fn fit_on(
    inputs: &dyn Inputs,
    candidates: &[Candidate],
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport, AutoReport)> {
    let start = std::time::Instant::now();
    let screen_settings = ScreenSettings::default();
    let Trial { mut rows, mut fits, folds, mut notes } =
        trial(inputs, candidates, &screen_settings, progress)?;
    let (chosen, mut reason) = choose(&mut rows);
    if folds < 2 && chosen == Some(0) {
        reason =
            format!("one input: nothing to hold back, so the first candidate ({}) is fitted", rows[0].label);
    }
    let all = inputs.samples();
    let (model, mut report) = match chosen.and_then(|i| fits[i].take()) {
        Some(fit) => fit,
        None => {
            // Nothing passed: the first candidate, said loudly.
            notes.push(format!("auto: no candidate passed the screen; fitted {} anyway", rows[0].label));
            let settings = FitSettings { samples: inputs.sample_options(), ..candidates[0].settings.clone() };
            let mut report = FitReport::default();
            (registry::fit_samples(all, &settings, &mut report, progress)?, report)
        }
    };
    let chosen = chosen.unwrap_or(0);
    let settings = FitSettings { samples: inputs.sample_options(), ..candidates[chosen].settings.clone() };
    report.samples = all.report;
    let auto = AutoReport {
        folds: if folds < 2 { 0 } else { folds },
        rows,
        chosen,
        reason,
        screen: screen_settings,
        settings,
    };
    report.notes.extend(notes);
    report.notes.extend(auto.rows.iter().filter_map(|r| {
        let s = r.screen.as_ref()?;
        s.rejected.as_ref().map(|why| format!("auto: screen rejected {}: {why}", r.label))
    }));
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report, auto))
}

/// Fit a validated candidate to every input and screen the fit (`None`: not in line, or the fit
/// failed, which the row's score then says).
fn fit_and_screen(
    row: &mut Scored,
    settings: &FitSettings,
    all: &SampleSet,
    screen_settings: &ScreenSettings,
    progress: &mut dyn FnMut(&FitProgress),
    notes: &mut Vec<String>,
) -> Option<(Box<dyn SavedModel>, FitReport)> {
    if !row.held_out_rms.is_finite() {
        return None;
    }
    progress(&FitProgress::Stage(format!("fitting {} to every input", row.label)));
    let mut report = FitReport { samples: all.report, ..FitReport::default() };
    match registry::fit_samples(all, settings, &mut report, progress) {
        Ok(model) => {
            progress(&FitProgress::Stage(format!("screening {}", row.label)));
            row.screen = Some(screen::screen(model.as_ref(), all, screen_settings));
            Some((model, report))
        }
        Err(e) => {
            notes.push(format!("auto: {} failed on every input: {e}", row.label));
            row.held_out_rms = f64::INFINITY;
            None
        }
    }
}

/// Per-image held-back errors of one candidate (`Err`: a fold failed).
type Validation = Result<(f64, Vec<f64>)>;

/// Validate every candidate in order (a refinement only when what it refines leads).
fn validate_all(
    candidates: &[Candidate],
    folds: usize,
    progress: &mut dyn FnMut(&FitProgress),
    notes: &mut Vec<String>,
    validate: &mut dyn FnMut(&FitSettings) -> Validation,
) -> Vec<Scored> {
    let mut rows: Vec<Scored> = Vec::with_capacity(candidates.len());
    for c in candidates {
        let mut row = Scored {
            label: c.label.clone(),
            held_out_rms: f64::NAN,
            per_image: vec![],
            noise: f64::NAN,
            screen: None,
            stands_in_for: c.stands_in_for,
        };
        if folds < 2 {
            // Nothing to hold back: only the first candidate is in line.
            if rows.is_empty() {
                row.held_out_rms = 0.0;
            }
            rows.push(row);
            continue;
        }
        if c.refines.is_some_and(|i| !leads(i, &rows, candidates)) {
            rows.push(row);
            continue;
        }
        progress(&FitProgress::Stage(format!("validating {}", c.label)));
        match validate(&c.settings) {
            Ok((pooled, per_image)) => {
                row.held_out_rms = pooled;
                row.per_image = per_image;
            }
            Err(e) => {
                notes.push(format!("auto: {} failed in validation: {e}", c.label));
                row.held_out_rms = f64::INFINITY;
            }
        }
        rows.push(row);
    }
    rows
}

/// The rule over the rows not rejected by the screen: the reference is the first such row
/// (candidates are listed simplest and safest first), and what keeping it gives is the lower of
/// it and its variants ([`Candidate::stands_in_for`]). The lowest-scoring row replaces that only
/// when it beats it by more than [`NOISE_MULTIPLE`] standard errors of their paired per-image
/// differences with the plain reference and by more than [`RELATIVE_MARGIN`] of its score. Sets
/// each row's `noise`; `None` when no row is left.
pub fn choose(rows: &mut [Scored]) -> (Option<usize>, String) {
    let open = |r: &Scored| r.held_out_rms.is_finite() && r.screen.as_ref().is_none_or(|s| s.passed());
    // The reference is the first open row that is no other's variant (a variant only where
    // nothing else is open).
    let plain = |r: &Scored| open(r) && r.stands_in_for.is_none();
    let Some(reference) = rows.iter().position(plain).or_else(|| rows.iter().position(open)) else {
        return (None, "no candidate left: every one failed validation or the screen".into());
    };
    let kept = lowest_of_family(rows, reference, &open);
    // The noise stays paired with the plain reference, the yardstick NOISE_MULTIPLE was chosen
    // on. Paired with its variant it is smaller, and on the textured-gloss capture of
    // tests/real_kinds.rs (0.024 against 0.112) it let through a hybrid 15 % worse on new lights.
    let base = rows[reference].per_image.clone();
    for (i, r) in rows.iter_mut().enumerate() {
        r.noise = if i == reference { f64::NAN } else { paired_standard_error(&r.per_image, &base) };
    }
    let best = (0..rows.len())
        .filter(|&i| plain(&rows[i]))
        .min_by(|&a, &b| rows[a].held_out_rms.total_cmp(&rows[b].held_out_rms).then(a.cmp(&b)))
        .unwrap_or(reference);
    let (chosen, reason) = if best == reference {
        (reference, format!("{} has the lowest held-out error", rows[reference].label))
    } else {
        let (switch, reason) = rule(&rows[kept], &rows[best]);
        (if switch { best } else { reference }, reason)
    };
    let stand_in = if chosen == reference { kept } else { lowest_of_family(rows, chosen, &open) };
    if stand_in == chosen {
        return (Some(chosen), format!("rule: {reason}"));
    }
    let (v, c) = (&rows[stand_in], &rows[chosen]);
    let why =
        format!("{} stands in for {} ({:.4} < {:.4})", v.label, c.label, v.held_out_rms, c.held_out_rms);
    (Some(stand_in), format!("rule: {reason}; {why}"))
}

/// Row `i`, or the lowest-scoring open row standing in for it where that scores lower (a variant
/// is the same candidate, regularized: it needs no margin, and the rule weighs what keeping `i`
/// gives, not its plain form: at K = 3 the folds fit two photographs, where the plain per-pixel
/// albedo fits their noise and its variant does not).
fn lowest_of_family(rows: &[Scored], i: usize, open: &dyn Fn(&Scored) -> bool) -> usize {
    (0..rows.len())
        .filter(|&j| open(&rows[j]) && rows[j].stands_in_for == Some(i))
        .filter(|&j| rows[j].held_out_rms < rows[i].held_out_rms)
        .min_by(|&a, &b| rows[a].held_out_rms.total_cmp(&rows[b].held_out_rms))
        .unwrap_or(i)
}

/// The noise-margin rule between `r`, what keeping the reference gives, and the best other row
/// `b`: whether `b` replaces it, and why.
fn rule(r: &Scored, b: &Scored) -> (bool, String) {
    let gain = r.held_out_rms - b.held_out_rms;
    // Too few held-back images for a noise estimate: nothing can show the gain is real.
    let margin = if b.noise.is_nan() {
        f64::INFINITY
    } else {
        (NOISE_MULTIPLE * b.noise).max(RELATIVE_MARGIN * r.held_out_rms)
    };
    let terms = format!(
        "max({NOISE_MULTIPLE} x fold noise {:.4}, {RELATIVE_MARGIN} x {:.4}) = {margin:.4}",
        b.noise, r.held_out_rms
    );
    if gain > margin {
        (true, format!("{} beats {} by {gain:.4} > {terms}", b.label, r.label))
    } else {
        (false, format!("{} kept: the best, {}, gains {gain:.4} ≤ {terms}", r.label, b.label))
    }
}

/// One standard error of the mean of `a − b` (paired; NaN with fewer than 2 pairs): the fold
/// noise of the rule.
pub fn paired_standard_error(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    if d.len() < 2 || a.len() != b.len() {
        return f64::NAN;
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var / n).sqrt()
}

/// Whether row `i` has the lowest score among the rows validated so far (NaN: not validated),
/// refinements left out (two refinements of one candidate are both validated when it leads).
fn leads(i: usize, rows: &[Scored], candidates: &[Candidate]) -> bool {
    let compared = |j: &usize| candidates[*j].refines.is_none() && !rows[*j].held_out_rms.is_nan();
    let lowest =
        |r: &Scored| (0..rows.len()).filter(compared).all(|j| r.held_out_rms <= rows[j].held_out_rms);
    rows.get(i).is_some_and(lowest)
}

/// The pooled held-back relative RMS error of `settings` over `folds` folds of the inputs.
fn cross_validate(inputs: &dyn Inputs, settings: &FitSettings, folds: usize) -> Validation {
    let mut total = ErrorSums::default();
    let mut per_image = vec![f64::NAN; inputs.count()];
    for_each_fold(inputs, settings, folds, &mut |model, j| {
        let sums = inputs.held_out_sums(model, j)?;
        total.merge(&sums);
        per_image[j] = sums.relative_rms();
        Ok(())
    })?;
    Ok((total.relative_rms(), per_image))
}

/// `auto`'s folds (input `j` in fold `j mod folds`): fit `settings` to each fold's complement
/// and hand `held` every input of the fold with the model fitted without it.
pub fn for_each_fold(
    inputs: &dyn Inputs,
    settings: &FitSettings,
    folds: usize,
    held: &mut dyn FnMut(&dyn SavedModel, usize) -> Result<()>,
) -> Result<()> {
    let all = inputs.samples();
    for fold in 0..folds {
        let held_out: Vec<usize> = (0..inputs.count()).filter(|j| j % folds == fold).collect();
        let held_ids: Vec<u32> = held_out.iter().map(|&j| inputs.sample_image(j)).collect();
        let train = all.select(|s| !held_ids.contains(&all.image[s]));
        let model = registry::fit_samples(&train, settings, &mut FitReport::default(), &mut |_| {})?;
        for j in held_out {
            held(model.as_ref(), j)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(label: &str, per_image: &[f64], rejected: bool) -> Scored {
        let pooled = per_image.iter().sum::<f64>() / per_image.len() as f64;
        let screen = ScreenResult { rejected: rejected.then(|| "test".to_string()), ..Default::default() };
        Scored {
            label: label.into(),
            held_out_rms: pooled,
            per_image: per_image.to_vec(),
            noise: f64::NAN,
            screen: Some(screen),
            stands_in_for: None,
        }
    }

    /// Per-image fold errors `k` times one fixed pattern: a gain the same on every image.
    fn steady(k: f64) -> Vec<f64> {
        [1.0, 1.1, 0.9, 1.0, 1.0].map(|x| k * x).to_vec()
    }

    /// An open variant of row 0.
    fn variant(per_image: &[f64]) -> Scored {
        Scored { stands_in_for: Some(0), ..row("variant", per_image, false) }
    }

    #[test]
    fn a_variant_of_the_kept_row_that_scores_lower_stands_in_for_it_without_a_margin() {
        // `other` is 10 % better than the reference: too little for the margin, the reference is
        // kept, and its variant, 5 % better, stands in for it.
        let mut rows = vec![
            row("ref", &steady(1.0), false),
            row("other", &steady(0.9), false),
            variant(&[0.95, 1.04, 0.86, 0.95, 0.95]),
        ];
        let (chosen, reason) = choose(&mut rows);
        assert_eq!(chosen, Some(2), "{reason}");
        assert!(reason.contains("variant kept") && reason.contains("variant stands in for ref"), "{reason}");
        // Scoring higher, it does not stand in.
        rows[2] = variant(&[1.1, 1.2, 1.0, 1.1, 1.1]);
        assert_eq!(choose(&mut rows).0, Some(0));
        // Rejected by the screen, it does not either.
        rows[2] = Scored { stands_in_for: Some(0), ..row("variant", &[0.95, 1.04, 0.86, 0.95, 0.95], true) };
        assert_eq!(choose(&mut rows).0, Some(0));
        // Alone open, it is chosen.
        let mut alone = vec![row("ref", &[1.0; 5], true), variant(&[0.9; 5])];
        assert_eq!(choose(&mut alone).0, Some(1));
        // Lower than `other`, it is what keeping the reference gives: `other`, 35 % better than
        // the reference, is not better than it.
        rows[1] = row("other", &[0.65, 0.7, 0.6, 0.65, 0.65], false);
        rows[2] = variant(&steady(0.6));
        assert_eq!(choose(&mut rows).0, Some(2));
    }

    #[test]
    fn a_candidate_must_beat_the_reference_s_lower_scoring_variant_by_the_margin() {
        // `other` beats the plain reference by 35 %, more than the margin, and its variant by
        // 18.75 %, less: the variant is kept. (The rule before stop 42 weighed the plain form
        // alone and switched.)
        let mut rows =
            vec![row("ref", &steady(1.0), false), row("other", &steady(0.65), false), variant(&steady(0.8))];
        let (chosen, reason) = choose(&mut rows);
        assert_eq!(chosen, Some(2), "{reason}");
        assert!(reason.contains("variant stands in for ref"), "{reason}");
        // The noise stays paired with the plain reference.
        assert!(rows[0].noise.is_nan() && rows[1].noise.is_finite() && rows[2].noise.is_finite());
        // Beating the variant by 37.5 %, it replaces it.
        rows[1] = row("other", &steady(0.5), false);
        assert_eq!(choose(&mut rows).0, Some(1));
    }

    #[test]
    fn a_steady_gain_below_the_relative_margin_keeps_the_reference() {
        // 15 % better on every image (noise tiny), but the margin asks for 20 %.
        let mut rows = vec![row("ref", &steady(1.0), false), row("b", &steady(0.85), false)];
        assert_eq!(choose(&mut rows).0, Some(0));
        assert!(rows[1].noise < 0.05, "{}", rows[1].noise);
    }

    #[test]
    fn a_large_steady_gain_replaces_the_reference_and_a_noisy_one_does_not() {
        let mut steady = vec![row("ref", &steady(1.0), false), row("b", &steady(0.6), false)];
        assert_eq!(choose(&mut steady).0, Some(1));
        // 40 % better on average, all of it from one image: within 3 standard errors.
        let mut noisy =
            vec![row("ref", &[1.0, 1.0, 1.0, 1.0, 3.0], false), row("b", &[1.0, 1.0, 1.0, 1.0, 0.1], false)];
        assert_eq!(choose(&mut noisy).0, Some(0));
    }

    #[test]
    fn a_screened_out_reference_passes_the_reference_role_on_and_none_left_is_none() {
        let mut rows =
            vec![row("ref", &[0.5; 5], true), row("b", &[1.0; 5], false), row("c", &[0.95; 5], false)];
        let (chosen, reason) = choose(&mut rows);
        assert_eq!(chosen, Some(1), "{reason}");
        let mut none = vec![row("ref", &[0.5; 5], true)];
        assert_eq!(choose(&mut none).0, None);
    }
}
