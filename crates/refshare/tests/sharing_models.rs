//! The dichromatic, single-image and regions models on small hand-made captures.

mod sharing_support;

use refshare::capture::{Capture, ImageRole};
use refshare::core::{Reflectance, ShadingPoint, Vec3};
use refshare::model_file::Provenance;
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

fn queries(n: usize) -> Vec<ShadingPoint> {
    let ls = support::spiral_lights(n, 10.0, 0.3);
    let ns = support::spiral_lights(n, 40.0, 0.6);
    (0..n)
        .map(|i| ShadingPoint {
            xy: [(i as f64 * 0.31) % 1.0, (i as f64 * 0.71) % 1.0],
            n: ns[i],
            l: ls[(i * 5) % n],
            v: Vec3::Z,
        })
        .collect()
}

fn assert_round_trip(model: &dyn registry::SavedModel, tag: &str) {
    let dir = std::env::temp_dir().join(format!("refshare-sharing-models-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m.rsm");
    registry::save_model(model, &Provenance::default(), &path).unwrap();
    let loaded = registry::load_model(&path).unwrap();
    assert_eq!(loaded.kind(), model.kind());
    let q = queries(199);
    let (mut a, mut b) = (vec![[0.0f32; 3]; q.len()], vec![[0.0f32; 3]; q.len()]);
    model.eval_batch(&q, &mut a);
    loaded.eval_batch(&q, &mut b);
    assert_eq!(a, b, "{tag}: the loaded model evaluates differently");
    assert!(a.iter().flatten().all(|x| x.is_finite() && *x >= 0.0), "{tag}: NaN or negative");
    std::fs::remove_dir_all(&dir).ok();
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
    let (paired, _) =
        registry::fit_dichromatic_pair(&diffuse, &specular, &inputs(&diffuse), &settings, &mut |_| {})
            .unwrap();
    let pair_err = support::relative_rms(paired.as_ref(), &cap, &tests(&cap));
    let albedo = FitSettings::new(ModelKind::Albedo).seeded(5).with("centres", 400);
    let (albedo, _) = registry::fit(&cap, &inputs(&cap), &albedo, &mut |_| {}).unwrap();
    let albedo_err = support::relative_rms(albedo.as_ref(), &cap, &tests(&cap));
    eprintln!("test error: dichromatic by colour {colour_err:.4}, from the pair {pair_err:.4}, albedo {albedo_err:.4}");
    assert!(colour_err < 0.05 && pair_err < 0.05, "{colour_err} {pair_err}");
    assert_round_trip(by_colour.as_ref(), "dichromatic");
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
    assert_round_trip(model.as_ref(), "single-image");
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
    assert_round_trip(&regions, "regions");
}
