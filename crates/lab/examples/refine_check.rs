//! One round of normal refinement (refshare::refine) on a capture with input roles, by a fitted
//! model: writes the capture with refined normals, for `refshare fit` and `eval` to compare.
//!
//! `cargo run --release -p refshare-lab --example refine_check -- START CAPTURE MODEL.rsm OUT [PRIOR [MAX_TILT]]`
//!
//! START: the capture whose normals refinement began from (the prior pulls towards them).

use refshare::capture::{load_capture, manifest, ImageRole};
use refshare::refine::{refine_normals, RefineSettings};
use refshare::registry;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let start = load_capture(Path::new(&args[0])).expect("the starting capture").geometry.normal;
    let mut capture = load_capture(Path::new(&args[1])).expect("a capture");
    let model = registry::load_model(Path::new(&args[2])).expect("a model");
    let mut settings = RefineSettings::default();
    if let Some(p) = args.get(4) {
        settings.prior = p.parse().expect("PRIOR");
    }
    if let Some(t) = args.get(5) {
        settings.max_tilt_deg = t.parse().expect("MAX_TILT (degrees)");
    }
    let inputs = capture.with_role(ImageRole::Input);
    let t = std::time::Instant::now();
    let r = refine_normals(&capture, &inputs, model.as_ref(), &start, &settings).expect("refine");
    eprintln!(
        "moved {} of {} pixels, mean tilt {:.2}° ({:.1} s)",
        r.moved,
        capture.geometry.mask_count(),
        r.mean_tilt_deg,
        t.elapsed().as_secs_f64()
    );
    capture.geometry.normal = r.normal;
    std::fs::create_dir_all(&args[3]).unwrap();
    manifest::write(&capture, Path::new(&args[3]), serde_json::json!({"made_by": "refine_check"}))
        .expect("write");
}
