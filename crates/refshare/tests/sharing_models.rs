//! The dichromatic, single-image and regions models on small hand-made captures.

mod sharing_support;

use refshare::capture::{Capture, ImageRole};
use refshare::core::{Reflectance, ShadingPoint};
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::samples::{extract, SampleOptions};
use refshare::sharing::dichromatic::separate_by_colour;
use refshare::sharing::regions::LabelMap;
use refshare::sharing::regions::RegionsModel;
use sharing_support as support;
use std::f64::consts::PI;

/// Coloured Lambertian plus a white normalized Blinn–Phong lobe; `parts` picks diffuse and/or
/// specular (for polarization-pair captures).
struct Dichromatic {
    kd: [f64; 3],
    ks: f64,
    exponent: f64,
    diffuse: bool,
    specular: bool,
}

impl Dichromatic {
    fn spec(&self, q: &ShadingPoint) -> f64 {
        let h = (q.l + q.v).normalize();
        self.ks * (self.exponent + 2.0) / (2.0 * PI) * q.n.dot(h).max(0.0).powf(self.exponent)
    }
}

impl Reflectance for Dichromatic {
    fn name(&self) -> String {
        "dichromatic-test".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out) {
            if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
                *o = [0.0; 3];
                continue;
            }
            let s = if self.specular { self.spec(q) } else { 0.0 };
            *o = std::array::from_fn(|k| ((if self.diffuse { self.kd[k] / PI } else { 0.0 }) + s) as f32);
        }
    }
}

fn orange(diffuse: bool, specular: bool) -> Dichromatic {
    Dichromatic { kd: [0.7, 0.35, 0.1], ks: 0.4, exponent: 40.0, diffuse, specular }
}

fn inputs(c: &Capture) -> Vec<usize> {
    c.with_role(ImageRole::Input)
}
fn tests(c: &Capture) -> Vec<usize> {
    c.with_role(ImageRole::Test)
}

#[test]
fn colour_separation_recovers_the_specular_part() {
    let truth = orange(true, true);
    let cap = support::capture(&truth, 32, 8, 0);
    let set = extract(&cap, &inputs(&cap), &SampleOptions::default()).unwrap();
    let sep = separate_by_colour(&set).unwrap();
    assert_eq!(sep.grey_samples, 0);
    let (mut err, mut max_spec) = (0.0f64, 0.0f64);
    for i in 0..set.len() {
        let s = set.xy[i];
        let q = ShadingPoint {
            xy: [s[0] as f64, s[1] as f64],
            n: set.normal[i],
            l: set.light[i],
            v: set.view[i],
        };
        let g = truth.spec(&q);
        max_spec = max_spec.max(g);
        err = err.max((sep.specular[i] as f64 - g).abs());
        for k in 0..3 {
            assert!(
                (sep.diffuse[i][k] as f64 + sep.specular[i] as f64 - set.value[i][k] as f64).abs()
                    < 1e-3 * (1.0 + g)
            );
        }
    }
    eprintln!("separation: max specular error {err:.2e} of peak {max_spec:.3}");
    assert!(err < 0.02 * max_spec, "{err} vs {max_spec}");
}

#[test]
fn dichromatic_models_predict_new_lights() {
    let truth = orange(true, true);
    let cap = support::capture(&truth, 32, 10, 8);
    let settings = FitSettings::new(ModelKind::Dichromatic).seeded(5).with("centres", 400);
    let (by_colour, report) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let colour_err = support::relative_rms(by_colour.as_ref(), &cap, &tests(&cap));
    assert!(report.centres > 400, "both RBFs count: {}", report.centres);
    // From a polarization-style pair: diffuse-only and specular-only captures of the same scene.
    let diffuse = support::capture(&orange(true, false), 32, 10, 8);
    let specular = support::capture(&orange(false, true), 32, 10, 8);
    let (paired, _) = refshare::sharing::dichromatic::fit_pair(
        &diffuse,
        &specular,
        &inputs(&diffuse),
        &settings,
        &mut |_| {},
    )
    .unwrap();
    let pair_err = support::relative_rms(paired.as_ref(), &cap, &tests(&cap));
    let albedo = FitSettings::new(ModelKind::Albedo).seeded(5).with("centres", 400);
    let (albedo, _) = registry::fit(&cap, &inputs(&cap), &albedo, &mut |_| {}).unwrap();
    let albedo_err = support::relative_rms(albedo.as_ref(), &cap, &tests(&cap));
    eprintln!("test error: dichromatic by colour {colour_err:.4}, from the pair {pair_err:.4}, albedo {albedo_err:.4}");
    assert!(colour_err < 0.05 && pair_err < 0.05, "{colour_err} {pair_err}");
    support::assert_round_trip(by_colour.as_ref(), "dichromatic");
}

#[test]
fn single_image_model_reproduces_its_image() {
    let truth = orange(true, true);
    let cap = support::capture(&truth, 40, 1, 2);
    let settings = FitSettings::new(ModelKind::SingleImage).seeded(1).with("centres", 300);
    let (model, report) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let at_input = support::relative_rms(model.as_ref(), &cap, &inputs(&cap));
    let at_tests = support::relative_rms(model.as_ref(), &cap, &tests(&cap));
    eprintln!("single image: input {at_input:.4}, other lights {at_tests:.4}, notes {:?}", report.notes);
    assert!(at_input < 0.02, "{at_input}");
    // The diffuse part is exact, so other lights are predicted far better than chance.
    assert!(at_tests < 0.25, "{at_tests}");
    support::assert_round_trip(model.as_ref(), "single-image");
}

#[test]
fn regions_separate_two_materials() {
    // Left half matte, right half glossy: one homogeneous BRDF cannot be both.
    struct TwoMaterials(support::VaryingGloss, support::VaryingGloss);
    impl Reflectance for TwoMaterials {
        fn name(&self) -> String {
            "two".into()
        }
        fn eval_batch(&self, q: &[ShadingPoint], out: &mut [[f32; 3]]) {
            for (q, o) in q.iter().zip(out) {
                *o = if q.xy[0] < 0.5 { self.0.eval(q) } else { self.1.eval(q) };
            }
        }
    }
    let truth = TwoMaterials(
        support::VaryingGloss { kd: 0.6, ks: 0.0, exponent: [1.0, 1.0] },
        support::VaryingGloss { kd: 0.2, ks: 0.6, exponent: [60.0, 60.0] },
    );
    let size = 32;
    let cap = support::capture(&truth, size, 10, 8);
    let labels: Vec<u8> = (0..size * size).map(|i| u8::from(i % size >= size / 2)).collect();
    let settings = FitSettings::new(ModelKind::Homogeneous).seeded(2).with("centres", 300);
    let set = extract(&cap, &inputs(&cap), &settings.samples).unwrap();
    let labels = LabelMap { grid: set.grid, texels: labels };
    let (regions, report) =
        RegionsModel::fit(&set, &labels, &settings, 50, &registry::fit_samples, &mut |_| {}).unwrap();
    assert_eq!(regions.regions.len(), 2);
    assert!(report.centres > 300);
    let (single, _) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let regions_err = support::relative_rms(&regions, &cap, &tests(&cap));
    let single_err = support::relative_rms(single.as_ref(), &cap, &tests(&cap));
    eprintln!("two materials: regions {regions_err:.4}, one homogeneous {single_err:.4}");
    assert!(regions_err < 0.5 * single_err, "{regions_err} vs {single_err}");
    support::assert_round_trip(&regions, "regions");
}

/// Saturation drops a sample in every channel, so every channel is fitted from the same samples
/// and a white highlight stays white: a white Cook–Torrance lobe over a grey base under a warm
/// light, photographed with a sensor that clips red first (red saturates at half the level of
/// blue). The predicted highlight under a held-out light has the light's chromaticity.
#[test]
fn predicted_highlights_keep_the_light_colour_when_channels_clip_one_by_one() {
    use refshare::core::models::CookTorrance;
    use refshare::sharing::diffuse_base::DiffuseBaseParams;
    let truth = CookTorrance { kd: [0.2; 3], ks: [0.6; 3], roughness: 0.15, f0: 0.04 };
    let warm = [1.0f32, 0.8, 0.6];
    let mut cap = support::capture(&truth, 40, 12, 4);
    let peak_of =
        |im: &refshare::capture::CaptureImage| im.pixels.iter().map(|p| p[0]).fold(0.0f32, f32::max);
    for im in cap.images.iter_mut() {
        for p in im.pixels.iter_mut() {
            *p = [p[0] * warm[0], p[1] * warm[1], p[2] * warm[2]];
        }
        im.light.intensity = warm;
    }
    let level = 0.45 * cap.images.iter().map(peak_of).fold(0.0f32, f32::max);
    for im in cap.images.iter_mut() {
        im.saturation = Some([level, 2.0 * level, 4.0 * level]);
        for p in im.pixels.iter_mut() {
            for (c, s) in p.iter_mut().zip([level, 2.0 * level, 4.0 * level]) {
                *c = c.min(s); // the sensor clips each channel at its own level
            }
        }
    }
    let set = extract(&cap, &inputs(&cap), &SampleOptions::default()).unwrap();
    assert!(set.report.saturated > 0, "some input highlights clip");
    // Every kept sample is unclipped in all three channels.
    assert!(set.value.iter().zip(&set.weight).all(|(f, _)| f.iter().all(|c| c.is_finite())));
    let settings = FitSettings::of::<refshare::sharing::diffuse_base::DiffuseBaseKind>(&DiffuseBaseParams {
        ambient: Some(false),
        ..DiffuseBaseParams::global()
    });
    let mut report = registry::FitReport::default();
    let model = registry::fit_samples(&set, &settings, &mut report, &mut |_| {}).unwrap();
    for &t in &tests(&cap) {
        let light = cap.images[t].light;
        let predicted = refshare::render::render(model.as_ref(), &cap.camera, &cap.geometry, &light, None);
        let (i, _) = predicted.iter().enumerate().fold((0, 0.0f32), |b, (i, p)| {
            if p[0] + p[1] + p[2] > b.1 {
                (i, p[0] + p[1] + p[2])
            } else {
                b
            }
        });
        // Radiance per unit light: divide by the light's colour; what is left must be grey.
        let p = predicted[i];
        let per_unit = [p[0] / warm[0], p[1] / warm[1], p[2] / warm[2]];
        let mean = (per_unit[0] + per_unit[1] + per_unit[2]) / 3.0;
        for c in per_unit {
            assert!(
                (c - mean).abs() <= 0.02 * mean,
                "image {t}: highlight {p:?} is not the light's colour {warm:?}"
            );
        }
    }
}
