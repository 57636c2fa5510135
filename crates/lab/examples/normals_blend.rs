//! Would blending the predictions of two models fitted on the same photos under different
//! normals (least squares and robust photometric stereo) predict new lights better than either?
//! Prints the test error of `w · A + (1 − w) · B` for a few weights.
//!
//! ```text
//! cargo run --release -p refshare-lab --example normals_blend -- CAPTURE_A MODEL_A CAPTURE_B MODEL_B
//! ```

use refshare::eval;
use refshare::policy::{self, ImageChoice};
use refshare::registry;
use refshare_capture::load_capture;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ca = load_capture(Path::new(&args[0])).expect("capture A");
    let ma = registry::load_model(Path::new(&args[1])).expect("model A");
    let cb = load_capture(Path::new(&args[2])).expect("capture B");
    let mb = registry::load_model(Path::new(&args[3])).expect("model B");
    let tests = policy::choose_images(&ca, &ImageChoice::Test, &[]).unwrap();
    let pa = eval::predict(ma.as_ref(), &ca, &tests).unwrap();
    let pb = eval::predict(mb.as_ref(), &cb, &tests).unwrap();
    for w in [0.0f32, 0.25, 0.5, 0.75, 1.0] {
        let blend: Vec<Vec<[f32; 3]>> = pa
            .iter()
            .zip(&pb)
            .map(|(x, y)| {
                x.iter().zip(y).map(|(p, q)| [0, 1, 2].map(|c| w * p[c] + (1.0 - w) * q[c])).collect()
            })
            .collect();
        let r = eval::score(&ca, &tests, &blend).unwrap();
        println!("w_A {w:.2}: {:.4} ({:.4} with saturated)", r.relative_rms, r.relative_rms_with_saturated);
    }
}
