//! Where on the DiLiGenT ball each method's ER error comes from: splits the k = 5 test error into
//! the highlight zone (θh < 10°, where the half vector is within 10° of the normal) and the rest.
//! `cargo run --release -p refshare-lab --example ball_zones [DIR]` (default
//! `../shared/data/diligent-ball`).

use refshare::capture::{load_capture, spread_lights};
use refshare::core::Vec3;
use refshare::eval::{self, ErrorSums};
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::robust;
use refshare::samples::extract;
use std::path::PathBuf;

fn main() {
    let dir = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/diligent-ball")
    });
    if !dir.exists() {
        eprintln!("skipped: {} not found", dir.display());
        return;
    }
    let cap = load_capture(&dir).unwrap();
    let all: Vec<usize> = (0..cap.images.len()).collect();
    let inputs = spread_lights(&cap, &all, 5, 0);
    let tests: Vec<usize> = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
    let levels = robust::measure_levels(&cap, &all);
    let set = extract(&cap, &inputs, &robust::photo_sample_options(&levels)).unwrap();
    let cos10 = 10f64.to_radians().cos();
    for kind in [ModelKind::Spatial, ModelKind::Homogeneous, ModelKind::Lafortune, ModelKind::Ward] {
        let s = refshare_lab::experiments::where_accepted(FitSettings::new(kind), "smoothing", 0.03);
        let mut report = FitReport::default();
        let model = registry::fit_samples(&set, &s, &mut report, &mut |_| {}).unwrap();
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
