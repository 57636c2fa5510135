//! Kinds that stay bounded away from their samples, on the real photographs where they did not
//! (docs/RESULTS.md, "Real photographs (ER)"): ER's inputs (farthest-point light picks, seed 1),
//! every other photograph a test image. Needs `../shared/data`; each test says so and returns
//! when it is absent.

use refshare::capture::{load_capture, spread_lights, Capture};
use refshare::eval;
use refshare::registry::{self, FitSettings, ModelKind};
use std::path::{Path, PathBuf};

/// Say why a test is skipped past the harness's capture of `eprintln!`, so that the skip shows in
/// the run's output instead of passing silently.
fn skip(reason: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{reason}");
}

fn shared(object: &str) -> Option<Capture> {
    let dir: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data").join(object);
    if !dir.is_dir() {
        skip(format_args!("skipping: {} not found (the DiLiGenT objects of ../shared/data)", dir.display()));
        return None;
    }
    Some(load_capture(&dir).unwrap())
}

/// The relative RMS error on the test photographs of `settings` fitted to `k` of `capture`'s.
fn test_error(capture: &Capture, k: usize, settings: &FitSettings) -> f64 {
    let all: Vec<usize> = (0..capture.images.len()).collect();
    let inputs = spread_lights(capture, &all, k, 1);
    let tests: Vec<usize> = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
    let (model, _) = registry::fit(capture, &inputs, settings, &mut |_| {}).unwrap();
    eval::evaluate(model.as_ref(), capture, &tests).unwrap().relative_rms
}

#[test]
fn lafortune_from_five_photographs_of_the_ball_conserves_energy_on_the_others() {
    let Some(ball) = shared("diligent-ball") else { return };
    // Without the energy bound a lobe of exponent ~5000 aimed at l = v = n took ρ ≈ 10¹⁷:
    // 2.5·10¹¹ on the other 43 photographs. Bounded: 0.079 (ER, 2026-12-21).
    let error = test_error(&ball, 5, &FitSettings::new(ModelKind::Lafortune).seeded(1));
    eprintln!("lafortune, ball, K = 5: {error:.4}");
    assert!(error < 0.1, "{error}");
}

#[test]
fn one_albedo_from_ten_photographs_of_the_cat_stays_bounded_on_the_others() {
    let Some(cat) = shared("diligent-cat") else { return };
    // Without the zero anchors the shared residual grew linearly outside its samples' hull:
    // 2.71 on the other 38 photographs. Anchored: 0.366 (ER, 2026-12-21); one material on a
    // textured object is poor, not unbounded.
    let settings = FitSettings::new(ModelKind::DiffuseBase).with("albedo", "global").seeded(1);
    let error = test_error(&cat, 10, &settings);
    eprintln!("diffuse-base one albedo, cat, K = 10: {error:.4}");
    assert!(error < 0.5, "{error}");
}

#[test]
fn lafortune_from_ten_photographs_of_the_cat_keeps_its_peaks_to_what_was_seen() {
    let Some(cat) = shared("diligent-cat") else { return };
    // Energy conservation alone let a lobe of exponent ~5000 aimed at l = v = n peak at 44x on
    // the other 38 photographs; with peaks at most 3x the brightest observation: 0.469.
    let error = test_error(&cat, 10, &FitSettings::new(ModelKind::Lafortune).seeded(1));
    eprintln!("lafortune, cat, K = 10: {error:.4}");
    assert!(error < 0.6, "{error}");
}
