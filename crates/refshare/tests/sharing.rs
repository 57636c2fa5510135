//! Sample extraction, the reflectance-sharing estimators and their model files, on small
//! hand-made captures (sharing_support).

mod sharing_support;

use refshare::capture::{Capture, ImageRole};
use refshare::core::{Reflectance, Vec3};
use refshare::model_file::{ModelFile, Provenance};
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::samples::{extract, SampleOptions};
use sharing_support as support;
use std::path::PathBuf;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("refshare-sharing-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn grey_lambertian(albedo: f64) -> support::TexturedLambertian<impl Fn([f64; 2]) -> [f64; 3] + Send + Sync> {
    support::TexturedLambertian(move |_| [albedo; 3])
}

fn inputs(cap: &Capture) -> Vec<usize> {
    cap.with_role(ImageRole::Input)
}
fn tests(cap: &Capture) -> Vec<usize> {
    cap.with_role(ImageRole::Test)
}

#[test]
fn extraction_counts_every_exclusion_once() {
    let model = grey_lambertian(0.5);
    let mut cap = support::capture(&model, 16, 2, 0);
    // A low light: part of the sphere is in attached shadow.
    let l = Vec3::new(0.9, 0.0, 0.2).normalize();
    cap.images[1].light.kind = refshare::capture::LightKind::Directional { direction: l };
    cap.images[1].pixels = support::render(&model, &cap.geometry, l, [1.0; 3]);
    let g = &cap.geometry;
    let inside: Vec<usize> = (0..g.len()).filter(|&i| g.mask[i]).collect();
    let nan_pixel = inside[3];
    cap.images[0].pixels[nan_pixel] = [f32::NAN, 0.1, 0.1];
    let opts = SampleOptions::default();
    let l0 = match cap.images[0].light.kind {
        refshare::capture::LightKind::Directional { direction } => direction,
        _ => unreachable!(),
    };
    let shadowed_by = |l: Vec3| {
        inside
            .iter()
            .filter(|&&i| i != nan_pixel || l != l0)
            .filter(|&&i| Vec3::from_f32(g.normal[i]).dot(l) <= opts.shadow_cos)
            .count()
    };
    let expect_shadowed = shadowed_by(l0) + shadowed_by(l);
    let set = extract(&cap, &[0, 1], &opts).unwrap();
    let r = set.report;
    assert_eq!(r.considered, 2 * g.len());
    assert_eq!(r.masked, 2 * (g.len() - inside.len()));
    assert_eq!(r.non_finite, 1);
    assert_eq!(r.shadowed, expect_shadowed);
    assert!(expect_shadowed > 10);
    assert_eq!(r.kept, set.len());
    assert_eq!(
        r.kept + r.masked + r.non_finite + r.shadowed + r.cast_shadowed + r.saturated + r.dark + r.outliers,
        r.considered
    );
    // Every sample of a Lambertian is albedo/π, whatever the angle.
    for v in &set.value {
        for c in v {
            assert!((c - 0.5 / std::f32::consts::PI).abs() < 1e-5, "{c}");
        }
    }
    for (w, (n, l)) in set.weight.iter().zip(set.normal.iter().zip(&set.light)) {
        assert!((*w as f64 - n.dot(*l)).abs() < 1e-6);
    }
}

#[test]
fn extraction_saturation_dark_and_errors() {
    let model = grey_lambertian(0.5);
    let mut cap = support::capture(&model, 12, 1, 0);
    let brightest = cap.images[0].pixels.iter().map(|p| p[0]).fold(0.0f32, f32::max);
    cap.images[0].saturation = Some([brightest * 0.9; 3]);
    let expect_sat = cap.images[0].pixels.iter().filter(|p| p[0] >= brightest * 0.9).count();
    let set = extract(&cap, &[0], &SampleOptions::default()).unwrap();
    assert_eq!(set.report.saturated, expect_sat);
    assert!(expect_sat > 0);
    let ignoring =
        extract(&cap, &[0], &SampleOptions { use_saturation: false, ..Default::default() }).unwrap();
    assert_eq!(ignoring.report.saturated, 0);
    let floor = brightest * 0.5;
    let l0 = match cap.images[0].light.kind {
        refshare::capture::LightKind::Directional { direction } => direction,
        _ => unreachable!(),
    };
    let expect_dark = (0..cap.geometry.len())
        .filter(|&i| cap.geometry.mask[i])
        .filter(|&i| cap.images[0].pixels[i][0] < floor)
        .filter(|&i| Vec3::from_f32(cap.geometry.normal[i]).dot(l0) > 0.02)
        .count();
    let dark = extract(
        &cap,
        &[0],
        &SampleOptions { dark_floor: Some(floor), use_saturation: false, ..Default::default() },
    )
    .unwrap();
    assert_eq!(dark.report.dark, expect_dark);
    // Errors: bad index, all pixels excluded.
    let e = extract(&cap, &[5], &SampleOptions::default()).unwrap_err().to_string();
    assert!(e.contains("out of range"), "{e}");
    cap.images[0].saturation = Some([0.0; 3]);
    let e = extract(&cap, &[0], &SampleOptions::default()).unwrap_err().to_string();
    assert!(e.contains("in-memory-sphere") && e.contains("saturated"), "{e}");
}

#[test]
fn model_files_round_trip_to_identical_evaluation() {
    let model = support::VaryingGloss { kd: 0.4, ks: 0.5, exponent: [10.0, 60.0] };
    let cap = support::capture(&model, 24, 4, 0);
    let dir = temp_dir("roundtrip");
    let queries = support::queries(257);
    for kind in [ModelKind::Homogeneous, ModelKind::Spatial, ModelKind::Albedo] {
        let settings = FitSettings::new(kind).seeded(3).with("centres", 60);
        let (fitted, report) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
        assert_eq!(fitted.kind(), kind);
        assert!(report.centres > 0 && report.centres <= 60, "{kind}: {} centres", report.centres);
        let path = dir.join(format!("{kind}.rsm"));
        let prov = Provenance::now("in-memory", vec!["input-00.exr".into()], serde_json::json!({"k": 1}), 3);
        registry::save_model(fitted.as_ref(), &prov, &path).unwrap();
        let loaded = registry::load_model(&path).unwrap();
        assert_eq!(loaded.kind(), kind);
        let (mut a, mut b) = (vec![[0.0f32; 3]; queries.len()], vec![[0.0f32; 3]; queries.len()]);
        fitted.eval_batch(&queries, &mut a);
        loaded.eval_batch(&queries, &mut b);
        assert_eq!(a, b, "{kind}: loaded model evaluates differently");
        assert!(a.iter().flatten().all(|x| x.is_finite() && *x >= 0.0));
        let file = ModelFile::load(&path).unwrap();
        assert_eq!(file.provenance.inputs, vec!["input-00.exr".to_string()]);
        assert_eq!(file.kind, kind.name());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn damaged_foreign_and_newer_files_are_clear_errors() {
    let model = grey_lambertian(0.6);
    let cap = support::capture(&model, 16, 3, 0);
    let dir = temp_dir("damaged");
    let (fitted, _) = registry::fit(
        &cap,
        &inputs(&cap),
        &FitSettings::new(ModelKind::Homogeneous).with("centres", 20),
        &mut |_| {},
    )
    .unwrap();
    let good = dir.join("good.rsm");
    registry::save_model(fitted.as_ref(), &Provenance::default(), &good).unwrap();
    let bytes = std::fs::read(&good).unwrap();

    let truncated = dir.join("truncated.rsm");
    std::fs::write(&truncated, &bytes[..bytes.len() - 9]).unwrap();
    let e = registry::load_model(&truncated).err().unwrap().to_string();
    assert!(e.contains("truncated.rsm") && e.contains("truncated"), "{e}");

    let foreign = dir.join("foreign.rsm");
    std::fs::write(&foreign, b"P6\n4 4\n255\n0123456789").unwrap();
    let e = registry::load_model(&foreign).err().unwrap().to_string();
    assert!(e.contains("foreign.rsm") && e.contains("not a refshare model file"), "{e}");

    // A valid safetensors file without our metadata.
    let plain = dir.join("plain.safetensors");
    let data = [1u8, 2, 3, 4];
    let view = safetensors::tensor::TensorView::new(safetensors::Dtype::U8, vec![4], &data).unwrap();
    std::fs::write(&plain, safetensors::serialize([("x", view)], None).unwrap()).unwrap();
    let e = registry::load_model(&plain).err().unwrap().to_string();
    assert!(e.contains("plain.safetensors") && e.contains("refshare"), "{e}");

    // A newer format version.
    let needle = br#"\"version\":1"#;
    let at =
        bytes.windows(needle.len()).position(|w| w == needle).expect("the version field is in the header");
    let mut newer_bytes = bytes.clone();
    newer_bytes[at + needle.len() - 1] = b'7';
    let newer = dir.join("newer.rsm");
    std::fs::write(&newer, &newer_bytes).unwrap();
    let e = registry::load_model(&newer).err().unwrap().to_string();
    assert!(e.contains("newer.rsm") && e.contains("version 7") && e.contains("newer"), "{e}");

    // A missing tensor is named.
    let mut file = ModelFile::load(&good).unwrap();
    file.tensors.remove("rbf.lambda");
    let e = registry::model_from_file(&file).err().unwrap().to_string();
    assert!(e.contains("rbf.lambda"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn homogeneous_fit_reproduces_a_homogeneous_sphere() {
    let model = support::VaryingGloss { kd: 0.5, ks: 0.3, exponent: [20.0, 20.0] };
    let cap = support::capture(&model, 32, 8, 6);
    let settings = FitSettings::new(ModelKind::Homogeneous).seeded(1).with("centres", 300);
    let (fitted, report) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let at_inputs = support::relative_rms(fitted.as_ref(), &cap, &inputs(&cap));
    let at_tests = support::relative_rms(fitted.as_ref(), &cap, &tests(&cap));
    eprintln!(
        "homogeneous: {} centres, input error {at_inputs:.4}, test error {at_tests:.4}",
        report.centres
    );
    assert!(at_inputs < 0.02, "inputs reproduced to {at_inputs}");
    assert!(at_tests < 0.05, "test lights predicted to {at_tests}");
}

#[test]
fn spatial_beats_homogeneous_on_varying_gloss() {
    let model = support::VaryingGloss { kd: 0.4, ks: 0.5, exponent: [8.0, 120.0] };
    let cap = support::capture(&model, 40, 10, 10);
    let fit = |kind| {
        let settings = FitSettings::new(kind).seeded(2).with("centres", 500);
        registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap().0
    };
    let homogeneous = support::relative_rms(fit(ModelKind::Homogeneous).as_ref(), &cap, &tests(&cap));
    let spatial = support::relative_rms(fit(ModelKind::Spatial).as_ref(), &cap, &tests(&cap));
    eprintln!("test error: homogeneous {homogeneous:.4}, spatial {spatial:.4}");
    assert!(spatial < homogeneous * 0.9, "spatial {spatial} vs homogeneous {homogeneous}");
}

#[test]
fn albedo_model_is_nearly_exact_on_a_textured_lambertian() {
    let texture = |xy: [f64; 2]| {
        let checker = ((xy[0] * 6.0).floor() + (xy[1] * 6.0).floor()) as i64 % 2 == 0;
        let base = if checker { 0.8 } else { 0.2 };
        [base, base * 0.7, 0.1 + 0.5 * xy[0]]
    };
    let model = support::TexturedLambertian(texture);
    let cap = support::capture(&model, 32, 5, 5);
    let settings = FitSettings::new(ModelKind::Albedo).seeded(4).with("centres", 50);
    let (fitted, _) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let err = support::relative_rms(fitted.as_ref(), &cap, &tests(&cap));
    eprintln!("albedo model on a textured Lambertian: test error {err:.2e}");
    assert!(err < 1e-3, "{err}");
    // The plain spatial model with the same budget cannot follow the texture.
    let settings = FitSettings::new(ModelKind::Spatial).seeded(4).with("centres", 50);
    let (spatial, _) = registry::fit(&cap, &inputs(&cap), &settings, &mut |_| {}).unwrap();
    let spatial_err = support::relative_rms(spatial.as_ref(), &cap, &tests(&cap));
    assert!(spatial_err > 10.0 * err, "spatial {spatial_err} vs albedo {err}");
}

#[test]
fn kinds_parse_and_settings_are_checked() {
    for &k in ModelKind::all() {
        assert_eq!(ModelKind::from_name(k.name()).unwrap(), k);
    }
    let e = ModelKind::from_name("phong").unwrap_err().to_string();
    assert!(e.contains("phong") && e.contains("spatial"), "{e}");
    let model = grey_lambertian(0.5);
    let cap = support::capture(&model, 12, 2, 0);
    let bad = FitSettings::new(ModelKind::Homogeneous).with("m_w", -1.0);
    let e = registry::fit(&cap, &[0, 1], &bad, &mut |_| {}).err().unwrap().to_string();
    assert!(e.contains("m_w: "), "the library names the setting: {e}");
}

#[test]
fn cast_shadows_are_rejected_as_outliers_when_asked() {
    let model = grey_lambertian(0.5);
    let mut cap = support::capture(&model, 16, 5, 0);
    // A cast shadow in image 2: a block of pixels at 5 % of their true radiance.
    let g = cap.geometry.clone();
    let shadowed: Vec<usize> = (0..g.len())
        .filter(|&i| g.mask[i] && (i % 16) < 8 && i / 16 < 8)
        .filter(|&i| cap.images[2].pixels[i][0] > 0.0)
        .collect();
    for &i in &shadowed {
        cap.images[2].pixels[i] = cap.images[2].pixels[i].map(|c| c * 0.05);
    }
    let plain = extract(&cap, &inputs(&cap), &SampleOptions::default()).unwrap();
    assert_eq!(plain.report.outliers, 0);
    let robust =
        extract(&cap, &inputs(&cap), &SampleOptions { outlier_k: Some(3.0), ..Default::default() }).unwrap();
    let r = robust.report;
    assert_eq!(r.outliers, shadowed.len(), "exactly the cast-shadow pixels go");
    assert_eq!(
        r.kept + r.masked + r.non_finite + r.shadowed + r.cast_shadowed + r.saturated + r.dark + r.outliers,
        r.considered
    );
    assert!(robust.value.iter().flatten().all(|c| (c - 0.5 / std::f32::consts::PI).abs() < 1e-5));
    let e = extract(&cap, &[0], &SampleOptions { outlier_k: Some(-1.0), ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("outlier"), "{e}");
}
