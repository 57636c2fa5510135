//! Accuracy at small sizes, through the library the CLI calls:
//! - on S2 (64×64, 10 inputs, 40 test lights) the spatial model beats the homogeneous model and
//!   the per-pixel Lambertian baseline;
//! - on a homogeneous S1 sphere (Oren–Nayar, 64×64) the homogeneous model is within a bound
//!   measured on this machine (value in the comment), with margin;
//! - predicted images at the *input* lights reproduce the inputs closely.

use refshare::capture::{Capture, ImageRole};
use refshare::eval;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::synth::{synthesize, SynthSpec};

fn fit_and_eval(capture: &Capture, kind: ModelKind, centres: usize) -> (f64, f64) {
    let inputs = capture.with_role(ImageRole::Input);
    let tests = capture.with_role(ImageRole::Test);
    let mut settings = FitSettings::new(kind);
    if centres > 0 {
        settings = settings.with("centres", centres);
    }
    let (model, _) = registry::fit(capture, &inputs, &settings, &mut |_| {}).expect("fit");
    let on_tests = eval::evaluate(model.as_ref(), capture, &tests).expect("eval tests").relative_rms;
    let on_inputs = eval::evaluate(model.as_ref(), capture, &inputs).expect("eval inputs").relative_rms;
    eprintln!("{kind}: {centres} centres: test {on_tests:.5}, inputs {on_inputs:.5}");
    (on_tests, on_inputs)
}

#[test]
fn s2_spatial_beats_homogeneous_and_lambertian_and_reproduces_its_inputs() {
    let (capture, _) = synthesize(&SynthSpec { size: 64, ..SynthSpec::s2() }).unwrap();
    let (spatial, spatial_inputs) = fit_and_eval(&capture, ModelKind::Spatial, 400);
    let (homogeneous, _) = fit_and_eval(&capture, ModelKind::Homogeneous, 400);
    let (lambertian, _) = fit_and_eval(&capture, ModelKind::Lambertian, 0);
    assert!(spatial < homogeneous, "spatial {spatial} vs homogeneous {homogeneous}");
    assert!(spatial < lambertian, "spatial {spatial} vs Lambertian {lambertian}");
    // Measured 2026-12-12 (test profile, seed 0): spatial 0.0047 on the tests, 0.0038 on the
    // inputs; homogeneous 0.024; Lambertian 0.057.
    assert!(spatial_inputs < 0.01, "inputs reproduced to {spatial_inputs}");
}

#[test]
fn s1_homogeneous_oren_nayar_within_measured_bound() {
    let (capture, _) = synthesize(&SynthSpec { size: 64, ..SynthSpec::s1("oren-nayar") }).unwrap();
    let (on_tests, on_inputs) = fit_and_eval(&capture, ModelKind::Homogeneous, 300);
    // Measured 2026-12-12 (seed 0, 300 centres, default m_w): 0.0407 on the 21 test lights,
    // 0.0217 on the 10 inputs. Bounds leave 1.5x margin.
    assert!(on_tests < 0.061, "test error {on_tests}");
    assert!(on_inputs < 0.033, "input error {on_inputs}");
    assert!(
        on_inputs < on_tests,
        "inputs ({on_inputs}) should be reproduced better than held-out lights ({on_tests})"
    );
}
