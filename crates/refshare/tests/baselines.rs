//! Lambertian and no-sharing baselines, the registry's baseline arms, and model-file round trips.

mod baselines_common;

use baselines_common::{max_relative, queries, scene};
use refshare::baselines::lambertian::LambertianMap;
use refshare::baselines::no_sharing::{NoSharing, NoSharingOptions};
use refshare::core::models::{CookTorrance, Ward};
use refshare::core::Vec3;
use refshare::registry::{self, FitSettings, ModelKind, SavedModel};
use refshare::synth::{synthesize, SynthSpec};
use refshare::Reflectance;
use std::f64::consts::PI;

/// A spatially varying albedo, so that nearest-point lookups are exercised.
fn albedo_at(p: usize) -> [f64; 3] {
    let t = (p % 17) as f64 / 16.0;
    [0.2 + 0.6 * t, 0.5 - 0.3 * t, 0.35]
}

#[test]
fn lambertian_is_exact_on_a_lambertian_sphere() {
    let spec = SynthSpec { size: 32, input_lights: 4, test_lights: 5, ..SynthSpec::s1("lambertian") };
    let (capture, _) = synthesize(&spec).unwrap();
    let inputs: Vec<usize> = (0..4).collect();
    let settings = FitSettings::new(ModelKind::Lambertian);
    let (model, report) = registry::fit(&capture, &inputs, &settings, &mut |_| {}).unwrap();
    assert!(report.final_cost.unwrap() < 1e-10, "{report:?}");
    let (mut err, mut norm) = (0.0f64, 0.0f64);
    for image in &capture.images[4..] {
        let predicted =
            refshare::render::render(model.as_ref(), &capture.camera, &capture.geometry, &image.light, None);
        for (p, t) in predicted.iter().zip(&image.pixels) {
            for k in 0..3 {
                err += (p[k] as f64 - t[k] as f64).powi(2);
                norm += (t[k] as f64).powi(2);
            }
        }
    }
    assert!(norm > 0.0);
    assert!((err / norm).sqrt() < 1e-5, "relative RMS {}", (err / norm).sqrt());
}

#[test]
fn lambertian_recovers_a_textured_albedo_per_point() {
    let samples = scene(12, 6, 11, |p, l, _| if l.z > 0.0 { albedo_at(p).map(|a| a / PI) } else { [0.0; 3] });
    let m = LambertianMap::fit(&samples).unwrap();
    let q = queries(&samples);
    let mut out = vec![[0.0f32; 3]; q.len()];
    m.eval_batch(&q, &mut out);
    assert!(max_relative(&out, &samples.value, 1e-3) < 1e-6);
    // Below the horizon: 0, not the albedo.
    let mut below = q[0];
    below.l = -below.n;
    assert_eq!(m.eval(&below), [0.0; 3]);
}

#[test]
fn no_sharing_reproduces_its_own_samples_and_falls_back_where_few() {
    let truth = CookTorrance { kd: [0.4, 0.3, 0.2], ks: [0.5; 3], roughness: 0.2, f0: 0.04 };
    let samples = scene(10, 8, 12, |_, l, v| truth.eval_local(l, v));
    let m = NoSharing::fit(&samples, &NoSharingOptions::default()).unwrap();
    let q = queries(&samples);
    let mut out = vec![[0.0f32; 3]; q.len()];
    m.eval_batch(&q, &mut out);
    // Points with ≥ 5 samples interpolate them; the others are a weighted mean.
    let counts = |p: u32| samples.pixel.iter().filter(|&&x| x == p).count();
    let own: Vec<usize> = (0..q.len()).filter(|&i| counts(samples.pixel[i]) >= 5).collect();
    assert!(own.len() > samples.len() / 2, "the scene must give most points ≥ 5 samples");
    let got: Vec<[f32; 3]> = own.iter().map(|&i| out[i]).collect();
    let want: Vec<[f32; 3]> = own.iter().map(|&i| samples.value[i]).collect();
    assert!(max_relative(&got, &want, 1e-2) < 1e-4);
    let few = m.fallback().iter().filter(|f| **f).count();
    let expected_few = {
        let mut pixels: Vec<u32> = samples.pixel.clone();
        pixels.dedup();
        pixels.iter().filter(|&&p| counts(p) < 5).count()
    };
    assert_eq!(few, expected_few);
    assert!(few > 0, "the scene must exercise the fallback");
    for i in (0..q.len()).filter(|&i| counts(samples.pixel[i]) < 5) {
        assert!(out[i].iter().all(|c| c.is_finite() && *c >= 0.0));
    }
}

#[test]
fn no_sharing_with_one_sample_per_point_is_constant() {
    let samples = scene(6, 1, 13, |p, _, _| albedo_at(p).map(|a| a / PI));
    let m = NoSharing::fit(&samples, &NoSharingOptions::default()).unwrap();
    assert!(m.fallback().iter().all(|f| *f));
    let q = queries(&samples);
    let mut out = vec![[0.0f32; 3]; q.len()];
    m.eval_batch(&q, &mut out);
    assert!(max_relative(&out, &samples.value, 1e-3) < 1e-6);
}

/// Every baseline kind through the registry: fit, save, load, and the loaded model evaluates
/// bit-identically; its reported cost matches a recomputation through the loaded model.
#[test]
fn every_baseline_round_trips_through_its_model_file() {
    let truth = Ward { kd: [0.4, 0.3, 0.2], ks: [0.05, 0.06, 0.07], alpha: 0.2 };
    let samples = scene(8, 8, 14, |_, l, v| truth.eval_local(l, v));
    let dir = std::env::temp_dir().join(format!("refshare-baselines-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (ModelKind::Lambertian, false),
        (ModelKind::Ward, false),
        (ModelKind::Ward, true),
        (ModelKind::CookTorrance, false),
        (ModelKind::CookTorrance, true),
        (ModelKind::Lafortune, false),
        (ModelKind::NoSharing, false),
    ];
    let q = queries(&samples);
    // Queries off the samples too: other lights, other points.
    let mut extra = q.clone();
    for s in extra.iter_mut() {
        s.l = (s.l + Vec3::new(0.1, -0.05, 0.0)).normalize();
        s.xy = [s.xy[0] * 0.9 + 0.03, s.xy[1]];
    }
    let all: Vec<_> = q.iter().chain(&extra).copied().collect();
    for (kind, per_point) in cases {
        let mut settings = FitSettings::new(kind).seeded(5);
        if per_point {
            settings = settings.with("per_point", true);
        }
        if kind == ModelKind::Lafortune {
            settings = settings.with("lobes", 2);
        }
        let mut report = registry::FitReport::default();
        let model = registry::fit_samples(&samples, &settings, &mut report, &mut |_| {}).unwrap();
        assert_eq!(model.kind(), kind);
        let path = dir.join(format!("{}-{per_point}.safetensors", kind.name()));
        registry::save_model(model.as_ref(), &Default::default(), &path).unwrap();
        let loaded = registry::load_model(&path).unwrap();
        assert_eq!(loaded.kind(), kind);
        let (mut a, mut b) = (vec![[0.0f32; 3]; all.len()], vec![[0.0f32; 3]; all.len()]);
        model.eval_batch(&all, &mut a);
        loaded.eval_batch(&all, &mut b);
        assert_eq!(a, b, "{kind} per_point={per_point}");
        assert!(a.iter().flatten().all(|c| c.is_finite() && *c >= 0.0));
        let cost = refshare::baselines::model_cost(loaded.as_ref(), &samples);
        let reported = report.final_cost.unwrap();
        // f32 predictions: allow their rounding on top of a relative tolerance.
        let norm: f64 = (0..samples.len())
            .map(|i| {
                samples.value[i].iter().map(|v| (*v as f64 * samples.weight[i] as f64).powi(2)).sum::<f64>()
            })
            .sum();
        let tol = 1e-3 * reported + 1e-10 * norm;
        assert!((cost - reported).abs() <= tol, "{kind}: {cost} vs reported {reported}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_baseline_files_and_settings_are_clear_errors() {
    let samples = scene(4, 3, 15, |p, _, _| albedo_at(p).map(|a| a / PI));
    let m = LambertianMap::fit(&samples).unwrap();
    let mut file = m.to_file();
    file.put_f32("albedo", &[2, 3], vec![0.5; 6], "wrong number of points");
    let err = registry::model_from_file(&file).err().unwrap().to_string();
    assert!(err.contains("albedo"), "{err}");
    let no_lobes = FitSettings::new(ModelKind::Lafortune).with("lobes", 0);
    let fit = |set: &refshare::samples::SampleSet, s: &FitSettings| {
        registry::fit_samples(set, s, &mut registry::FitReport::default(), &mut |_| {})
    };
    let err = fit(&samples, &no_lobes).err().unwrap().to_string();
    assert!(err.contains("lobe"), "{err}");
    let empty = refshare::samples::SampleSet::default();
    assert!(fit(&empty, &FitSettings::new(ModelKind::Ward)).is_err());
}
