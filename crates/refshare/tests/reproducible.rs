//! Reproducibility: the same capture, inputs, settings and seed give a bit-identical model file
//! whatever the number of threads.
//!
//! Every parallel loop in the fit must split its work independent of the thread count (fixed
//! chunks, partial sums added in a fixed order); a `par_iter().sum()` over floats, or a dense
//! solver whose blocking follows the thread count, would break these tests. The fits run inside
//! explicit rayon pools of 1, 2 and 3 threads (the CLI honours `RAYON_NUM_THREADS` the same way;
//! `crates/cli/tests/reproducible.rs` checks that route end to end).

use refshare::capture::{Capture, ImageRole};
use refshare::model_file::Provenance;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::synth::{synthesize, SynthSpec};

/// A small S2 capture (spatially varying, so every model kind has something to fit).
fn capture() -> Capture {
    let spec = SynthSpec { size: 20, input_lights: 6, test_lights: 2, ..SynthSpec::s2() };
    synthesize(&spec).expect("S2 synthesizes").0
}

/// The model file bytes of one fit of `kind` run on a pool of `threads` threads.
fn fit_bytes(capture: &Capture, kind: ModelKind, seed: u64, threads: usize) -> Vec<u8> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    let inputs = capture.with_role(ImageRole::Input);
    let mut settings = FitSettings::new(kind).seeded(seed);
    if registry::accepts(kind, "centres") {
        settings = settings.with("centres", 40);
    }
    // One Lafortune lobe: the same code paths as three, a tenth of the test time.
    if kind == ModelKind::Lafortune {
        settings = settings.with("lobes", 1);
    }
    let (model, _) = pool
        .install(|| registry::fit(capture, &inputs, &settings, &mut |_| {}))
        .unwrap_or_else(|e| panic!("{kind} fit: {e}"));
    let mut file = model.to_file();
    file.provenance = Provenance {
        capture: "capture".into(),
        inputs: inputs.iter().map(|&i| capture.images[i].name.clone()).collect(),
        settings: serde_json::to_value(&settings).unwrap(),
        seed,
        refshare_version: "test".into(),
        ..Provenance::default()
    };
    file.to_bytes().expect("model file serializes")
}

fn assert_thread_count_does_not_matter(kinds: &[ModelKind]) {
    let capture = capture();
    for &kind in kinds {
        let one = fit_bytes(&capture, kind, 7, 1);
        for threads in [2, 3] {
            let many = fit_bytes(&capture, kind, 7, threads);
            assert_eq!(one.len(), many.len(), "{kind}: file size differs with {threads} threads");
            let first_difference = one.iter().zip(&many).position(|(a, b)| a != b);
            assert!(
                first_difference.is_none(),
                "{kind}: model file differs between 1 and {threads} threads (first at byte {first_difference:?})"
            );
        }
    }
}

#[test]
fn rbf_models_are_bit_identical_for_any_thread_count() {
    assert_thread_count_does_not_matter(&[
        ModelKind::Homogeneous,
        ModelKind::Spatial,
        ModelKind::Albedo,
        ModelKind::Dichromatic,
        ModelKind::SingleImage,
    ]);
}

#[test]
fn baselines_are_bit_identical_for_any_thread_count() {
    assert_thread_count_does_not_matter(&[
        ModelKind::Lambertian,
        ModelKind::Ward,
        ModelKind::CookTorrance,
        ModelKind::Lafortune,
        ModelKind::NoSharing,
    ]);
}

#[test]
fn default_provenance_has_no_wall_clock_time() {
    // A timestamp would make two otherwise identical fits differ; it is recorded only on request.
    let p = Provenance::now("c", vec!["a".into()], serde_json::Value::Null, 3);
    assert!(p.date.is_empty(), "Provenance::now recorded a date: {}", p.date);
    assert_eq!(p.refshare_version, env!("CARGO_PKG_VERSION"));
}
