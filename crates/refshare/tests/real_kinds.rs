//! The kinds made for real objects — diffuse-base, hybrid and `auto` — on small hand-made
//! captures whose truth is known: a textured glossy sphere, a textured matte one, and a glossy one
//! whose highlight is clipped in every input.

mod sharing_support;

use refshare::auto;
use refshare::capture::{Capture, ImageRole};
use refshare::core::{Reflectance, ShadingPoint};
use refshare::registry::{self, FitSettings, ModelKind};
use sharing_support as support;
use std::f64::consts::PI;

/// A colour albedo that varies across the surface (stripes and a blob) under one shared white
/// Blinn–Phong lobe of scale `ks`: the multi-material case the per-pixel albedo is for.
struct TexturedGloss {
    ks: f64,
}

fn albedo(xy: [f64; 2]) -> [f64; 3] {
    let stripe = if ((xy[0] * 6.0).floor() as i64) % 2 == 0 { 1.0 } else { 0.35 };
    let blob = (-((xy[0] - 0.3).powi(2) + (xy[1] - 0.6).powi(2)) / 0.02).exp();
    [0.6 * stripe, 0.4 * stripe + 0.3 * blob, 0.2 + 0.5 * blob]
}

impl Reflectance for TexturedGloss {
    fn name(&self) -> String {
        "textured-gloss".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out) {
            if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
                *o = [0.0; 3];
                continue;
            }
            let h = (q.l + q.v).normalize();
            let spec = self.ks * 32.0 / (2.0 * PI) * q.n.dot(h).max(0.0).powf(30.0);
            *o = albedo(q.xy).map(|a| (a / PI + spec) as f32);
        }
    }
}

fn inputs(c: &Capture) -> Vec<usize> {
    c.with_role(ImageRole::Input)
}
fn tests(c: &Capture) -> Vec<usize> {
    c.with_role(ImageRole::Test)
}

fn fitted(cap: &Capture, settings: &FitSettings) -> Box<dyn registry::SavedModel> {
    registry::fit(cap, &inputs(cap), settings, &mut |_| {}).unwrap().0
}

fn test_error(model: &dyn Reflectance, cap: &Capture) -> f64 {
    support::relative_rms(model, cap, &tests(cap))
}

#[test]
fn diffuse_base_shares_the_gloss_a_per_pixel_lambertian_cannot_see() {
    let cap = support::capture(&TexturedGloss { ks: 0.5 }, 40, 5, 8);
    let base = fitted(&cap, &FitSettings::new(ModelKind::DiffuseBase).seeded(1));
    let lambertian = fitted(&cap, &FitSettings::new(ModelKind::Lambertian).seeded(1));
    let (base_err, lambertian_err) = (test_error(base.as_ref(), &cap), test_error(lambertian.as_ref(), &cap));
    eprintln!("textured gloss, K=5: diffuse-base {base_err:.4}, lambertian {lambertian_err:.4}");
    assert!(base_err < 0.08, "{base_err}");
    assert!(base_err < 0.6 * lambertian_err, "{base_err} vs {lambertian_err}");
    support::assert_round_trip(base.as_ref(), "diffuse-base");
}

#[test]
fn diffuse_base_is_no_worse_than_lambertian_on_a_lambertian_object() {
    let cap = support::capture(&support::TexturedLambertian(albedo), 40, 5, 8);
    let base = fitted(&cap, &FitSettings::new(ModelKind::DiffuseBase).seeded(1));
    let lambertian = fitted(&cap, &FitSettings::new(ModelKind::Lambertian).seeded(1));
    let (base_err, lambertian_err) = (test_error(base.as_ref(), &cap), test_error(lambertian.as_ref(), &cap));
    eprintln!("textured matte, K=5: diffuse-base {base_err:.5}, lambertian {lambertian_err:.5}");
    // Lambertian is the truth here, so both are near exact; the shared residual must not add
    // more than a small fraction of the signal.
    assert!(lambertian_err < 1e-3, "{lambertian_err}");
    assert!(base_err < 0.02, "{base_err}");
}

/// The textured albedo under one lobe whose strength differs between the sphere's halves:
/// `ks` 0.8 on the left (`n.x < 0`), 0.2 on the right (a glazed part and a satin one).
struct TwoGlossStrengths;

impl Reflectance for TwoGlossStrengths {
    fn name(&self) -> String {
        "two-gloss-strengths".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out) {
            let ks = if q.n.x < 0.0 { 0.8 } else { 0.2 };
            TexturedGloss { ks }.eval_batch(std::slice::from_ref(q), std::slice::from_mut(o));
        }
    }
}

#[test]
fn the_residual_scale_follows_a_highlight_whose_strength_varies_over_the_surface() {
    use refshare::sharing::diffuse_base::DiffuseBaseModel;
    let cap = support::capture(&TwoGlossStrengths, 40, 8, 12);
    let scaled = fitted(&cap, &FitSettings::new(ModelKind::DiffuseBase).seeded(1));
    let shared =
        fitted(&cap, &FitSettings::new(ModelKind::DiffuseBase).with("residual_scale", false).seeded(1));
    let (scaled_err, shared_err) = (test_error(scaled.as_ref(), &cap), test_error(shared.as_ref(), &cap));
    eprintln!("two gloss strengths, K=8: scaled {scaled_err:.4}, one shared residual {shared_err:.4}");
    assert!(scaled_err < 0.7 * shared_err, "{scaled_err} vs {shared_err}");
    // The scale of the glazed half against the satin half's, at texels with samples: the truth is 4.
    let model = DiffuseBaseModel::from_file(&scaled.to_file()).unwrap();
    let scale = model.residual_scale.as_ref().expect("fitted with the scale");
    let g = &cap.geometry;
    let mut halves = [Vec::new(), Vec::new()];
    for i in (0..g.len()).filter(|&i| g.mask[i] && g.normal[i][0].abs() > 0.2 && g.normal[i][2] > 0.3) {
        let xy = g.surface[i];
        halves[usize::from(g.normal[i][0] > 0.0)].push(scale.lookup([xy[0] as f64, xy[1] as f64]));
    }
    let [left, right] = halves.map(|mut h| refshare::stats::median(&mut h));
    eprintln!("median scale: glazed half {left:.3}, satin half {right:.3}");
    assert!(left / right > 2.5 && left / right < 6.0, "{left} / {right}");
    support::assert_round_trip(scaled.as_ref(), "diffuse-base");
    assert!(DiffuseBaseModel::from_file(&shared.to_file()).unwrap().residual_scale.is_none());
}

/// A homogeneous glossy sphere whose inputs are clipped at 40 % of their dimmest highlight: no
/// input sample shows how bright the peak is. Test images are not clipped.
fn clipped_highlight_capture() -> Capture {
    let truth = support::VaryingGloss { kd: 0.3, ks: 0.5, exponent: [40.0, 40.0] };
    let mut cap = support::capture(&truth, 40, 8, 8);
    let peak = |p: &[[f32; 3]]| p.iter().map(|p| p[0]).fold(0.0f32, f32::max);
    let ins = inputs(&cap);
    let level = 0.4 * ins.iter().map(|&i| peak(&cap.images[i].pixels)).fold(f32::INFINITY, f32::min);
    for &i in &ins {
        let im = &mut cap.images[i];
        im.saturation = Some([level; 3]);
        for p in im.pixels.iter_mut() {
            *p = p.map(|c| c.min(level));
        }
    }
    cap
}

#[test]
fn the_hybrid_extrapolates_a_highlight_clipped_in_every_input() {
    let cap = clipped_highlight_capture();
    let one_albedo = auto::default_candidates(1)[1].settings.clone();
    assert_eq!(one_albedo.kind, ModelKind::DiffuseBase);
    let base = fitted(&cap, &one_albedo);
    let hybrid = fitted(&cap, &FitSettings::new(ModelKind::Hybrid).seeded(1));
    let (base_err, hybrid_err) = (test_error(base.as_ref(), &cap), test_error(hybrid.as_ref(), &cap));
    eprintln!("clipped highlight: one albedo {base_err:.4}, hybrid {hybrid_err:.4}");
    assert!(hybrid_err < 0.7 * base_err, "{hybrid_err} vs {base_err}");
    support::assert_round_trip(hybrid.as_ref(), "hybrid");
}

/// `auto`'s folds score a held-back image's clipped channels as censored: every masked pixel
/// counts, and a prediction short of the clip level there errs by the shortfall (with the
/// clipped pixels left out, as before, the folds could not see a hybrid's brighter peak).
#[test]
fn auto_folds_score_clipped_pixels_as_censored() {
    use refshare::auto::Inputs;
    let cap = clipped_highlight_capture();
    let ins = inputs(&cap);
    let on = auto::CaptureInputs::new(&cap, &ins, &mut |_| {}).unwrap();
    let lambertian = fitted(&cap, &FitSettings::new(ModelKind::Lambertian));
    let fold = on.held_out_sums(lambertian.as_ref(), 0).unwrap();
    let predicted = refshare::eval::predict_with(lambertian.as_ref(), &cap, &[ins[0]], None).unwrap();
    let sums = refshare::eval::image_sums(&cap, ins[0], &predicted[0]);
    assert!(sums.saturated > 0, "the held-back input has clipped pixels");
    assert_eq!(fold.values, sums.censored.values, "every masked pixel is scored");
    assert!(fold.values > sums.counted.values);
    // The Lambertian fit cannot reach the clipped highlight: the shortfall is an error.
    assert!(fold.sq_error > sums.counted.sq_error, "{} vs {}", fold.sq_error, sums.counted.sq_error);
}

#[test]
fn auto_chooses_by_the_inputs_alone() {
    let cap = support::capture(&TexturedGloss { ks: 0.5 }, 32, 5, 4);
    let candidates = auto::default_candidates(1);
    let (model, _, report) = auto::fit(&cap, &inputs(&cap), &candidates, &mut |_| {}).unwrap();
    eprintln!("{}", report.lines().join("\n"));
    assert_eq!(report.folds, 5);
    let chosen = report.chosen;
    assert!(
        chosen == 0 || candidates[chosen].stands_in_for == Some(0),
        "a textured object wants the per-pixel albedo (plain or with its prior), not {}",
        candidates[chosen].label
    );
    assert_eq!(model.kind(), ModelKind::DiffuseBase);
    // The test images play no part: replace them by noise and the choice and scores are the same.
    let mut scrambled = cap.clone();
    for &t in &tests(&cap) {
        for (i, p) in scrambled.images[t].pixels.iter_mut().enumerate() {
            *p = [(i % 7) as f32, 0.0, 3.0];
        }
    }
    let (_, _, again) = auto::fit(&scrambled, &inputs(&cap), &candidates, &mut |_| {}).unwrap();
    assert_eq!(again.lines(), report.lines(), "scores (NaN for a candidate not validated) differ");
}

#[test]
fn auto_on_one_input_fits_the_first_candidate_and_says_it_validated_nothing() {
    let cap = support::capture(&TexturedGloss { ks: 0.5 }, 16, 5, 4);
    let candidates = auto::default_candidates(1);
    let one = vec![inputs(&cap)[0]];
    let (model, _, report) = auto::fit(&cap, &one, &candidates, &mut |_| {}).unwrap();
    let lines = report.lines();
    assert_eq!((report.folds, report.chosen, model.kind()), (0, 0, ModelKind::DiffuseBase));
    // No row may claim a held-out score: nothing was held out.
    assert!(lines.iter().all(|l| !l.contains("held-out rel. RMS")), "{lines:#?}");
    assert!(report.reason.starts_with("one input: nothing to hold back"), "{}", report.reason);
}

/// Two materials split down the middle of the sphere: a bright, mildly glossy one on the left
/// (`n.x < 0`) and a dark one with a broad lobe on the right.
struct TwoMaterials;

impl Reflectance for TwoMaterials {
    fn name(&self) -> String {
        "two-materials".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out) {
            if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
                *o = [0.0; 3];
                continue;
            }
            let h = (q.l + q.v).normalize();
            let (albedo, ks, e) =
                if q.n.x < 0.0 { ([0.7, 0.6, 0.5], 0.3, 10.0) } else { ([0.15, 0.12, 0.1], 0.3, 8.0) };
            let spec = ks * (e + 2.0) / (2.0 * PI) * q.n.dot(h).max(0.0).powf(e);
            *o = albedo.map(|a: f64| (a / PI + spec) as f32);
        }
    }
}

/// The two-material sphere under 5 input lights all on the left (`l.x < −0.15`: the right
/// material's highlight, at half-vectors with `h.x > 0`, is never seen), with 2 % noise; 12 test
/// lights from everywhere, noise-free.
fn leave_one_out_fooling_capture() -> Capture {
    let mut cap = support::capture(&TwoMaterials, 40, 0, 12);
    let left: Vec<_> = support::spiral_lights(400, 20.0, 0.0).into_iter().filter(|l| l.x < -0.15).collect();
    let lights: Vec<_> = left.iter().copied().step_by(left.len() / 5).take(5).collect();
    // A small LCG: uniform noise of standard deviation 2 % of 0.2 (about the diffuse peak).
    let mut state = 7u64;
    let mut uniform = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f32 / (1u64 << 53) as f32
    };
    let mut images: Vec<_> = lights
        .into_iter()
        .enumerate()
        .map(|(j, l)| {
            let mut pixels = support::render(&TwoMaterials, &cap.geometry, l, [1.0; 3]);
            for p in pixels.iter_mut() {
                *p = p.map(|c| (c + 0.02 * 0.2 * (uniform() - 0.5) * 3.46).max(0.0));
            }
            refshare::capture::CaptureImage {
                name: format!("input-{j:02}.exr"),
                path: Default::default(),
                role: ImageRole::Input,
                light: refshare::capture::Light::directional(l, [1.0; 3]),
                pixels,
                saturation: None,
                cross_polarized: None,
            }
        })
        .collect();
    images.append(&mut cap.images);
    cap.images = images;
    cap
}

/// Whether a candidate shares one albedo over the whole object.
fn one_albedo(label: &str) -> bool {
    label.contains("one albedo")
}

#[test]
fn auto_is_not_fooled_into_one_material_on_a_two_material_object() {
    let cap = leave_one_out_fooling_capture();
    let candidates = auto::default_candidates(1);
    let (model, _, report) = auto::fit(&cap, &inputs(&cap), &candidates, &mut |_| {}).unwrap();
    eprintln!("{}", report.lines().join("\n"));
    // The capture does fool leave-one-out: among the kinds (the per-pixel albedo's regularized
    // variant aside), the lowest held-out error, the rule before the screen and the noise-margin
    // rule, is a one-albedo kind's ...
    let lowest = (0..report.rows.len())
        .filter(|&i| report.rows[i].held_out_rms.is_finite() && report.rows[i].stands_in_for.is_none())
        .min_by(|&a, &b| report.rows[a].held_out_rms.total_cmp(&report.rows[b].held_out_rms))
        .unwrap();
    let lowest_label = &report.rows[lowest].label;
    assert!(
        one_albedo(lowest_label),
        "the folds' lowest is {lowest_label}: this capture no longer fools them"
    );
    // ... which predicts the new lights worse than what auto chose.
    let (lowest_test, chosen_test) = (
        test_error(fitted(&cap, &candidates[lowest].settings).as_ref(), &cap),
        test_error(model.as_ref(), &cap),
    );
    eprintln!("lowest on the folds ({lowest_label}): test {lowest_test:.4}; chosen: test {chosen_test:.4}");
    assert!(chosen_test < 0.9 * lowest_test, "chosen {chosen_test:.4}, lowest on the folds {lowest_test:.4}");
    let label = &report.rows[report.chosen].label;
    assert!(!one_albedo(label), "auto chose {label}");
}

/// The albedo prior's target (docs/RESULTS.md, "The albedo prior"): towards the whole surface's
/// one albedo, the folds prefer it by half and it predicts new lights worse than the plain
/// per-pixel albedo, for that albedo is right for neither material and the held-back images, lit
/// from the inputs' side, cannot show it; towards the albedo of its surroundings, `auto`'s
/// variant, the folds prefer it and so do the new lights.
#[test]
fn the_albedo_prior_towards_the_whole_surface_fools_the_folds_and_towards_the_surroundings_not() {
    let cap = leave_one_out_fooling_capture();
    let plain = FitSettings::new(ModelKind::DiffuseBase).seeded(1);
    let prior = |radius: f64| plain.clone().with("albedo_prior", 1.0).with("albedo_prior_radius", radius);
    let candidates = [
        auto::Candidate::new("plain", plain.clone()),
        auto::Candidate::new("whole surface", prior(1.0)),
        auto::Candidate::new("surroundings", prior(auto::ALBEDO_PRIOR_RADIUS)),
    ];
    let (_, _, report) = auto::fit(&cap, &inputs(&cap), &candidates, &mut |_| {}).unwrap();
    let tests: Vec<f64> =
        candidates.iter().map(|c| test_error(fitted(&cap, &c.settings).as_ref(), &cap)).collect();
    let folds: Vec<f64> = report.rows.iter().map(|r| r.held_out_rms).collect();
    eprintln!("folds (plain, whole surface, surroundings) {folds:.4?}; tests {tests:.4?}");
    assert!(folds[1] < 0.75 * folds[0] && tests[1] > 1.25 * tests[0], "{folds:?} {tests:?}");
    assert!(folds[2] < folds[0] && tests[2] < 0.9 * tests[0], "{folds:?} {tests:?}");
}

#[test]
fn the_diffuse_base_on_too_few_samples_for_its_default_centres_takes_fewer_and_says_so() {
    // A 12² sphere under 3 inputs: fewer samples than the default 300 centres (a small region of
    // a `regions` fit meets the same: buddha at K = 10 had one of 284 samples).
    let cap = support::capture(&TexturedGloss { ks: 0.5 }, 12, 3, 4);
    let settings = FitSettings::new(ModelKind::DiffuseBase).seeded(1);
    let (model, report) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let samples = report.samples.kept;
    assert!(samples < 300, "{samples} samples");
    assert_eq!(report.centres, samples / 2, "{report:?}");
    assert!(
        report.notes.iter().any(|n| n.contains("too few for the default 300 centres")),
        "{:?}",
        report.notes
    );
    let err = test_error(model.as_ref(), &cap);
    let lambertian = test_error(fitted(&cap, &FitSettings::new(ModelKind::Lambertian)).as_ref(), &cap);
    eprintln!("{samples} samples: diffuse-base {err:.4}, lambertian {lambertian:.4}");
    assert!(err.is_finite() && err < lambertian, "{err} vs per-pixel Lambertian {lambertian}");
    // Centres asked for are not second-guessed.
    let asked = FitSettings::new(ModelKind::DiffuseBase).with("centres", 300).seeded(1);
    let e =
        registry::fit(&cap, &inputs(&cap), &asked, &mut |_| {}).err().expect("too few samples").to_string();
    assert!(e.contains("too few for 300 centres"), "{e}");
}
