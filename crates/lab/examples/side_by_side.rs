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

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a = load_capture(Path::new(&args[0])).expect("capture A");
    let b = load_capture(Path::new(&args[1])).expect("capture B");
    assert_eq!(a.images.len(), b.images.len(), "the same number of photos");
    let (wa, wb) = (a.width(), b.width());
    let (w, h) = (wa + wb, a.height().max(b.height()));
    let place = |c: &Capture,
                 left: usize,
                 pick: &dyn Fn(usize) -> [f32; 3],
                 empty: [f32; 3],
                 out: &mut Vec<[f32; 3]>| {
        for r in 0..h {
            for x in 0..c.width() {
                out[r * w + left + x] = if r < c.height() { pick(r * c.width() + x) } else { empty };
            }
        }
    };
    let mut normal = vec![[0.0; 3]; w * h];
    place(&a, 0, &|p| a.geometry.normal[p], [0.0; 3], &mut normal);
    place(&b, wa, &|p| b.geometry.normal[p], [0.0; 3], &mut normal);
    let mut mask = vec![false; w * h];
    for (c, left) in [(&a, 0), (&b, wa)] {
        for r in 0..c.height() {
            for x in 0..c.width() {
                mask[r * w + left + x] = c.geometry.mask[r * c.width() + x];
            }
        }
    }
    let mut images = Vec::with_capacity(a.images.len());
    for (ia, ib) in a.images.iter().zip(&b.images) {
        let (la, _) = ia.light.towards(refshare_core::Vec3::from_array([0.0; 3]));
        let (lb, _) = ib.light.towards(refshare_core::Vec3::from_array([0.0; 3]));
        assert!(la.dot(lb) > 0.5f64.to_radians().cos(), "{}: lights differ by more than 0.5°", ia.name);
        let mut pixels = vec![[0.0; 3]; w * h];
        place(&a, 0, &|p| ia.pixels[p], [0.0; 3], &mut pixels);
        place(&b, wa, &|p| ib.pixels[p], [0.0; 3], &mut pixels);
        let saturation = match (ia.saturation, ib.saturation) {
            (Some(s), Some(t)) => Some([0, 1, 2].map(|c| s[c].min(t[c]))),
            (s, t) => s.or(t),
        };
        images.push(refshare_capture::CaptureImage { pixels, saturation, ..ia.clone() });
    }
    let composite = Capture {
        source: Path::new(&args[2]).to_path_buf(),
        camera: a.camera,
        geometry: Geometry::image_plane(w, h, mask, normal),
        images,
        notes: Vec::new(),
    };
    let provenance = serde_json::json!({ "side_by_side": [args[0], args[1]] });
    manifest::write(&composite, Path::new(&args[2]), provenance).expect("written");
    println!("{}: {w}×{h}, {} photos", args[2], composite.images.len());
}
