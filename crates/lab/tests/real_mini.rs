//! End to end on real photographs without ../shared: the vendored DiLiGenT mini ball (80×80,
//! 8 images) and mini reading (109×116, 10 images; several materials, cast shadows), both in
//! tests/data. Fit from 5 spread lights, evaluate on the others.

use refshare::auto;
use refshare::capture::{load_capture, spread_lights, Capture};
use refshare::eval;
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::robust;
use refshare::samples::SampleOptions;
use refshare_lab::experiments::where_accepted;
use std::path::PathBuf;

fn mini(name: &str) -> Capture {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name);
    load_capture(&dir).unwrap_or_else(|e| panic!("the vendored {name} loads: {e}"))
}

fn mini_ball() -> Capture {
    mini("diligent-ball-mini")
}

/// Five inputs spread over the lights and the other images as tests.
fn split(cap: &Capture) -> (Vec<usize>, Vec<usize>) {
    let all: Vec<usize> = (0..cap.images.len()).collect();
    let inputs = spread_lights(cap, &all, 5, 0);
    let tests = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
    (inputs, tests)
}

/// Fit `kind` to `inputs` with these sample options (and, for RBF kinds, 400 centres and
/// smoothing 0.01) and return the test-set relative RMS error.
fn test_error(
    cap: &Capture,
    inputs: &[usize],
    tests: &[usize],
    kind: ModelKind,
    samples: &SampleOptions,
) -> f64 {
    let set = refshare::samples::extract(cap, inputs, samples).unwrap();
    let settings = where_accepted(where_accepted(FitSettings::new(kind), "centres", 400), "smoothing", 0.01);
    let mut report = FitReport::default();
    let model = registry::fit_samples(&set, &settings, &mut report, &mut |_| {}).unwrap();
    let rep = eval::evaluate(model.as_ref(), cap, tests).unwrap();
    assert!(rep.relative_rms.is_finite() && rep.relative_rms_with_saturated >= rep.relative_rms * 0.999);
    rep.relative_rms
}

#[test]
fn spatial_sharing_from_five_lights_beats_per_point_lambertian_on_the_mini_ball() {
    let cap = mini_ball();
    let (inputs, tests) = split(&cap);
    assert_eq!(tests.len(), 3);
    let all: Vec<usize> = (0..cap.images.len()).collect();

    // The measured dark floor is a few 16-bit codes above zero and far below lit pixels.
    let levels = robust::measure_levels(&cap, &all);
    assert!(levels.shadow_pixels > 0);
    assert!(levels.shadow_p99 > 0.0 && levels.shadow_p99 < 0.05, "{levels:?}");
    let photo = SampleOptions { outlier_k: Some(3.0), ..robust::photo_sample_options(&levels) };
    let sharing = test_error(&cap, &inputs, &tests, ModelKind::Spatial, &photo);
    let lambertian = test_error(&cap, &inputs, &tests, ModelKind::Lambertian, &photo);
    eprintln!("mini ball, 5 inputs / 3 tests: spatial {sharing:.4}, per-point Lambertian {lambertian:.4}");
    // Measured (seed 0, 400 centres): spatial 0.0600, per-point Lambertian 0.0916. Bounds with margin:
    // sharing at least 15 % better than Lambertian, and below 0.075.
    assert!(sharing < 0.85 * lambertian, "spatial {sharing} vs Lambertian {lambertian}");
    assert!(sharing < 0.075, "spatial {sharing}: measured 0.0600");
}

#[test]
fn auto_from_five_photos_beats_per_pixel_lambertian_on_the_mini_reading() {
    let cap = mini("diligent-reading-mini");
    let (inputs, tests) = split(&cap);
    assert_eq!(tests.len(), 5);
    let (model, _, report) = auto::fit(&cap, &inputs, &auto::default_candidates(1), &mut |_| {}).unwrap();
    eprintln!("{}", report.lines().join("\n"));
    let auto_err = eval::evaluate(model.as_ref(), &cap, &tests).unwrap().relative_rms;
    let settings = FitSettings::new(ModelKind::Lambertian).seeded(1);
    let (lambertian, _) = registry::fit(&cap, &inputs, &settings, &mut |_| {}).unwrap();
    let lambertian_err = eval::evaluate(lambertian.as_ref(), &cap, &tests).unwrap().relative_rms;
    eprintln!(
        "mini reading, 5 inputs / 5 tests: auto {auto_err:.4}, per-pixel Lambertian {lambertian_err:.4}"
    );
    // Measured (seed 1): auto chose diffuse-base per pixel, 0.2168 against 0.2376 (8.8 % better);
    // the fit is deterministic whatever the thread count, so a 5 % margin is safe and still fails
    // if the shared residual stops helping.
    assert!(auto_err < 0.95 * lambertian_err, "auto {auto_err} vs Lambertian {lambertian_err}");
    assert_eq!(model.kind(), ModelKind::DiffuseBase);
}
