//! Two objects photographed on the same rig (the same lights, e.g. two DiLiGenT objects) put side
//! by side in one capture: a multi-material object that no default was chosen on, to see whether
//! `auto` is fooled when one half rewards a kind that the other half punishes.
//!
//! ```text
//! cargo run --release -p refshare-lab --example side_by_side -- DIR_A DIR_B OUT
//! ```
//!
//! The lights are A's (B's must be within 0.5° of them, image by image); each reader has already
//! divided its photos by its own light intensities, so the halves are in the same units. The
//! composite's saturation level is the lower of the two: a clipped pixel of either half stays
//! clipped (an unclipped one of the other half may be counted clipped too).

use refshare_capture::{load_capture, manifest, Capture, Geometry};
use std::path::Path;

/// `a` (`wa` wide) and `b` (`wb` wide) side by side in rows of `wa + wb`, `h` rows; rows past
/// either's height are `T::default()`.
fn juxtapose<T: Copy + Default>(a: &[T], wa: usize, b: &[T], wb: usize, h: usize) -> Vec<T> {
    let mut out = vec![T::default(); (wa + wb) * h];
    for (left, width, values) in [(0, wa, a), (wa, wb, b)] {
        for (r, row) in values.chunks(width).enumerate() {
            out[r * (wa + wb) + left..][..width].copy_from_slice(row);
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a = load_capture(Path::new(&args[0])).expect("capture A");
    let b = load_capture(Path::new(&args[1])).expect("capture B");
    assert_eq!(a.images.len(), b.images.len(), "the same number of photos");
    let (wa, wb, h) = (a.width(), b.width(), a.height().max(b.height()));
    let (ga, gb) = (&a.geometry, &b.geometry);
    let normal = juxtapose(&ga.normal, wa, &gb.normal, wb, h);
    let mask = juxtapose(&ga.mask, wa, &gb.mask, wb, h);
    let mut images = Vec::with_capacity(a.images.len());
    for (ia, ib) in a.images.iter().zip(&b.images) {
        let (la, _) = ia.light.towards(refshare_core::Vec3::from_array([0.0; 3]));
        let (lb, _) = ib.light.towards(refshare_core::Vec3::from_array([0.0; 3]));
        assert!(la.dot(lb) > 0.5f64.to_radians().cos(), "{}: lights differ by more than 0.5°", ia.name);
        let pixels = juxtapose(&ia.pixels, wa, &ib.pixels, wb, h);
        let saturation = match (ia.saturation, ib.saturation) {
            (Some(s), Some(t)) => Some([0, 1, 2].map(|c| s[c].min(t[c]))),
            (s, t) => s.or(t),
        };
        images.push(refshare_capture::CaptureImage { pixels, saturation, ..ia.clone() });
    }
    let composite = Capture {
        source: Path::new(&args[2]).to_path_buf(),
        camera: a.camera,
        geometry: Geometry::image_plane(wa + wb, h, mask, normal),
        images,
        notes: Vec::new(),
    };
    let provenance = serde_json::json!({ "side_by_side": [args[0], args[1]] });
    manifest::write(&composite, Path::new(&args[2]), provenance).expect("written");
    println!("{}: {}×{h}, {} photos", args[2], wa + wb, composite.images.len());
}
