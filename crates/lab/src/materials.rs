//! A capture cut to one material's pixels, and the materials `segment` finds: what the lab's
//! measurements of `auto` per material share (examples regions_auto and materials_folds;
//! docs/RESULTS.md, "Two objects side by side").

use refshare::auto::{CaptureInputs, Inputs};
use refshare_capture::Capture;

/// `capture` with its mask cut to the pixels where `keep` holds. Its height field is then that
/// material's alone (no shadows cast by the others).
pub fn cut_to(capture: &Capture, keep: &[bool]) -> Capture {
    let mut part = capture.clone();
    for (m, &k) in part.geometry.mask.iter_mut().zip(keep) {
        *m &= k;
    }
    part
}

/// The label `segment` gives each pixel of the capture behind `on` (2 materials, `seed`).
pub fn material_labels(capture: &Capture, on: &CaptureInputs, seed: u64) -> Vec<u8> {
    let map = refshare::segment::segment(on.samples(), 2, seed);
    capture.geometry.surface.iter().map(|s| map.lookup([s[0] as f64, s[1] as f64])).collect()
}
