//! Measurement (ignored; needs ../shared/data/diligent-ball): where on the ball each method's ER
//! error comes from. Splits the k = 5 test error into the highlight zone (θh < 10°, where the
//! half vector is within 10° of the normal) and the rest. Run with
//! `cargo test --release -p refshare --test real_ball_measure -- --ignored --nocapture`.

use refshare::capture::{load_capture, spread_lights};
use refshare::core::Vec3;
use refshare::eval::{self, ErrorSums};
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::robust::{self, PhotoSettings};
use std::path::PathBuf;

#[test]
#[ignore = "measurement on ../shared/data/diligent-ball"]
fn ball_error_split_by_highlight_zone() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/diligent-ball");
    if !dir.exists() {
        eprintln!("skipped: {} not found", dir.display());
        return;
    }
    let cap = load_capture(&dir).unwrap();
    let all: Vec<usize> = (0..cap.images.len()).collect();
    let inputs = spread_lights(&cap, &all, 5, 0);
    let tests: Vec<usize> = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
    let levels = robust::measure_levels(&cap, &all);
    let photo =
        PhotoSettings { samples: robust::photo_sample_options(&levels), outlier_k: None, smoothing: 0.03 };
    let set = robust::photo_samples(&cap, &inputs, &photo).unwrap();
    let cos10 = 10f64.to_radians().cos();
    for kind in [ModelKind::Spatial, ModelKind::Homogeneous, ModelKind::Lafortune, ModelKind::Ward] {
        let s = FitSettings {
            smoothing: if kind.is_sharing() { photo.smoothing } else { 0.0 },
            ..FitSettings::new(kind)
        };
        let mut report = FitReport::default();
        let model =
            registry::fit_samples(&set, cap.width(), cap.height(), &s, &mut report, &mut |_| {}).unwrap();
        let predicted = eval::predict(model.as_ref(), &cap, &tests).unwrap();
        let (mut near, mut far) = (ErrorSums::default(), ErrorSums::default());
        for (&t, pred) in tests.iter().zip(&predicted) {
            let (valid, _) = eval::valid_pixels(&cap, t);
            let l = cap.images[t].light.towards(Vec3::default()).0;
            let h = (l + Vec3::Z).normalize();
            for px in (0..valid.len()).filter(|&p| valid[p]) {
                let n = Vec3::from_f32(cap.geometry.normal[px]);
                let zone = if n.dot(h) > cos10 { &mut near } else { &mut far };
                zone.add_pixel(&pred[px], &cap.images[t].pixels[px]);
            }
        }
        let mut total = near;
        total.merge(&far);
        eprintln!(
            "{kind:<12} total {:.4}; squared error share in highlight zone {:.1} % ({} px); rel. RMS outside \
             the zone {:.4}, inside {:.4}",
            total.relative_rms(),
            100.0 * near.sq_error / total.sq_error,
            near.values / 3,
            far.relative_rms(),
            near.relative_rms()
        );
    }
}
