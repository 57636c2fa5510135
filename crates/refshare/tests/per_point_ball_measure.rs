//! Measurement (ignored; needs ../shared/data/diligent-ball): the per-point Ward and
//! Cook–Torrance baselines against their homogeneous fits on ER's k = 10 inputs (about 10
//! samples per surface point, where unregularized per-point fits used to explode at the test
//! lights). Run with
//! `cargo test --release -p refshare --test per_point_ball_measure -- --ignored --nocapture`.

use refshare::capture::{load_capture, spread_lights};
use refshare::eval;
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::robust::{self, PhotoSettings};
use std::path::PathBuf;

#[test]
#[ignore = "measurement on ../shared/data/diligent-ball"]
fn per_point_fits_on_the_ball_at_k10() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/diligent-ball");
    if !dir.exists() {
        eprintln!("skipped: {} not found", dir.display());
        return;
    }
    let cap = load_capture(&dir).unwrap();
    let all: Vec<usize> = (0..cap.images.len()).collect();
    let inputs = spread_lights(&cap, &all, 10, 0);
    let tests: Vec<usize> = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
    let levels = robust::measure_levels(&cap, &all);
    let photo =
        PhotoSettings { samples: robust::photo_sample_options(&levels), outlier_k: None, smoothing: 0.0 };
    let set = robust::photo_samples(&cap, &inputs, &photo).unwrap();
    for (kind, per_point) in [
        (ModelKind::Ward, false),
        (ModelKind::Ward, true),
        (ModelKind::CookTorrance, false),
        (ModelKind::CookTorrance, true),
    ] {
        let s = FitSettings { per_point, ..FitSettings::new(kind) };
        let mut report = FitReport::default();
        let t = std::time::Instant::now();
        let model =
            registry::fit_samples(&set, cap.width(), cap.height(), &s, &mut report, &mut |_| {}).unwrap();
        let seconds = t.elapsed().as_secs_f64();
        let predicted = eval::predict(model.as_ref(), &cap, &tests).unwrap();
        let ev = eval::score(&cap, &tests, &predicted).unwrap();
        eprintln!(
            "{kind:<14} per_point {per_point:<5}: rel. RMS {:.4e}, with sat. {:.4e}, fit {seconds:.1} s; notes {:?}",
            ev.relative_rms, ev.relative_rms_with_saturated, report.notes
        );
        assert!(ev.relative_rms.is_finite());
    }
}
