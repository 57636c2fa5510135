//! Polarization pairs (docs/capture-format.md, "Polarization pairs"): the dichromatic kind fitted
//! from each image's cross-polarized exposure against the same kind separating by colour.

use refshare::capture::{Capture, ImageRole};
use refshare::eval::evaluate;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::synth::{add_cross_polarized, synthesize, SynthSpec};

/// A coloured glossy sphere (`red-plastic`: red diffuse under a broad white Cook–Torrance
/// highlight), 10 inputs, 21 tests, every image with its cross-polarized exposure.
fn red_plastic() -> Capture {
    let spec = SynthSpec { size: 48, ..SynthSpec::s1("red-plastic") };
    let (mut capture, _) = synthesize(&spec).expect("synthesize");
    add_cross_polarized(&spec, &mut capture).expect("cross-polarized");
    capture
}

fn fit_and_score(capture: &Capture) -> (f64, Vec<String>) {
    let inputs = capture.with_role(ImageRole::Input);
    let tests = capture.with_role(ImageRole::Test);
    let settings = FitSettings::new(ModelKind::Dichromatic);
    let (model, report) = registry::fit(capture, &inputs, &settings, &mut |_| {}).expect("fit");
    let score = evaluate(model.as_ref(), capture, &tests).expect("evaluate");
    (score.relative_rms, report.notes)
}

/// `capture` with its pairs, and the same without them.
fn with_and_without_pairs(capture: Capture) -> (Capture, Capture) {
    let mut unpaired = capture.clone();
    unpaired.images.iter_mut().for_each(|im| im.cross_polarized = None);
    (capture, unpaired)
}

#[test]
fn the_pair_fit_beats_colour_separation_where_colour_cannot_separate() {
    // S2's diffuse albedo is grey: colour separation keeps every sample wholly diffuse.
    let spec = SynthSpec { size: 48, ..SynthSpec::s2() };
    let (mut capture, _) = synthesize(&spec).expect("synthesize");
    add_cross_polarized(&spec, &mut capture).expect("cross-polarized");
    let (paired, unpaired) = with_and_without_pairs(capture);
    let (by_pairs, notes) = fit_and_score(&paired);
    let (by_colour, colour_notes) = fit_and_score(&unpaired);
    eprintln!("S2, test rel. RMS: by the pairs {by_pairs:.4}, by colour {by_colour:.4}");
    assert!(notes.iter().any(|n| n.contains("cross-polarized pairs")), "{notes:?}");
    assert!(colour_notes.iter().any(|n| n.contains("grey points")), "{colour_notes:?}");
    assert!(by_pairs < 0.8 * by_colour, "pairs {by_pairs}, colour {by_colour}");
}

#[test]
fn on_a_coloured_glossy_material_the_pair_fit_is_as_good_as_colour_separation() {
    // Red diffuse under a white highlight is what colour separation is made for: there the
    // pairs are not better (measured: 0.3466 against 0.3459), and must not be worse.
    let (paired, unpaired) = with_and_without_pairs(red_plastic());
    let (by_pairs, notes) = fit_and_score(&paired);
    let (by_colour, _) = fit_and_score(&unpaired);
    eprintln!("red plastic, test rel. RMS: by the pairs {by_pairs:.4}, by colour {by_colour:.4}");
    assert!(notes.iter().any(|n| n.contains("cross-polarized pairs")), "{notes:?}");
    assert!(by_pairs < 1.01 * by_colour, "pairs {by_pairs}, colour {by_colour}");
}

#[test]
fn the_cross_polarized_exposure_is_the_diffuse_part_and_pairs_must_be_complete() {
    let capture = red_plastic();
    let (diffuse, specular) = capture.polarization_pair().expect("pair").expect("has pairs");
    for ((im, d), s) in capture.images.iter().zip(&diffuse.images).zip(&specular.images) {
        for ((p, dp), sp) in im.pixels.iter().zip(&d.pixels).zip(&s.pixels) {
            for k in 0..3 {
                // diffuse + specular = the image (the specular part is never negative here).
                assert!((dp[k] + sp[k] - p[k]).abs() <= 1e-5 * p[k].max(1.0), "{dp:?} + {sp:?} vs {p:?}");
            }
        }
        // The diffuse part of a red material is red; its white highlight is in the rest.
        let sum = |px: &[[f32; 3]], k: usize| px.iter().map(|p| p[k] as f64).sum::<f64>();
        assert!(sum(&d.pixels, 0) > 2.0 * sum(&d.pixels, 2), "{}", im.name);
    }
    let mut partial = capture.clone();
    partial.images[3].cross_polarized = None;
    let e = partial.polarization_pair().expect_err("half-paired capture");
    assert!(e.to_string().contains(&partial.images[3].name), "{e}");
    let none = Capture {
        images: partial
            .images
            .iter()
            .map(|im| refshare::capture::CaptureImage { cross_polarized: None, ..im.clone() })
            .collect(),
        ..partial
    };
    assert!(none.polarization_pair().expect("no pairs").is_none());
}

/// `red-plastic` on the sphere scene (S1's sphere under S2's lights, spread over the upper
/// hemisphere) at 48², every image with its cross-polarized exposure.
fn red_plastic_under_spread_lights() -> Capture {
    let spec = SynthSpec { size: 48, ..SynthSpec::sphere("red-plastic") };
    let (mut capture, _) = synthesize(&spec).expect("synthesize");
    add_cross_polarized(&spec, &mut capture).expect("cross-polarized");
    capture
}

#[test]
fn the_pair_fit_beats_colour_separation_on_a_coloured_glossy_sphere_under_spread_lights() {
    // Under S1's lights (one plane) both fits are dominated by the extrapolation to new lights
    // and tie (the test above); under lights over the hemisphere that error is small and the
    // separation shows (measured: 0.0011 by the pairs against 0.0019 by colour). Not because
    // highlights hide the diffuse level: at 98 % of the points the least specular input is less
    // than 1 % specular.
    let (paired, unpaired) = with_and_without_pairs(red_plastic_under_spread_lights());
    let (by_pairs, notes) = fit_and_score(&paired);
    let (by_colour, _) = fit_and_score(&unpaired);
    eprintln!(
        "red plastic, spread lights, test rel. RMS: by the pairs {by_pairs:.4}, by colour {by_colour:.4}"
    );
    assert!(notes.iter().any(|n| n.contains("cross-polarized pairs")), "{notes:?}");
    assert!(by_pairs < 0.8 * by_colour, "pairs {by_pairs}, colour {by_colour}");
}
