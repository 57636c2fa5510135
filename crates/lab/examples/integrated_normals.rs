//! Photometric-stereo normals made integrable: the normal map integrated into a height field
//! ([`refshare::shadows::HeightField`]) and differentiated again. Prints the mean angular error
//! against the capture's normals before and after, from ER's K inputs.
//!
//! ```text
//! cargo run --release -p refshare-lab --example integrated_normals -- K DIR...
//! ```

use refshare::shadows::{self, HeightField};
use refshare_capture::{load_capture, spread_lights, Geometry};
use refshare_photometry::stereo::{angular_error, photometric_stereo, StereoMethod, StereoSettings};
use std::path::Path;

/// Normals from the heights' differences; a difference that disagrees with the original slopes
/// by more than `jump` pixels (a depth discontinuity) is not used.
fn differentiated(g: &Geometry, hf: &HeightField, jump: f64) -> Vec<[f32; 3]> {
    let (w, h) = (g.width, g.height);
    let slope = |i: usize| shadows::slopes(g.normal[i]);
    let mut out = g.normal.clone();
    for (i, slot) in out.iter_mut().enumerate() {
        if !g.mask[i] || g.normal[i] == [0.0; 3] {
            continue;
        }
        let (r, c) = (i / w, i % w);
        let (s0, s1) = slope(i);
        let one = |nb: Option<usize>, forward: bool, axis: usize| -> Option<f64> {
            let j = nb?;
            if !g.mask[j] {
                return None;
            }
            let d = if forward { hf.at(j) - hf.at(i) } else { hf.at(i) - hf.at(j) };
            let sj = if axis == 0 { slope(j).0 } else { slope(j).1 };
            let si = if axis == 0 { s0 } else { s1 };
            ((d - (si + sj) / 2.0).abs() <= jump).then_some(d)
        };
        let avg = |a: Option<f64>, b: Option<f64>, fallback: f64| match (a, b) {
            (Some(x), Some(y)) => (x + y) / 2.0,
            (Some(x), None) | (None, Some(x)) => x,
            _ => fallback,
        };
        let p = avg(one((c + 1 < w).then(|| i + 1), true, 0), one((c > 0).then(|| i - 1), false, 0), s0);
        let q = avg(one((r + 1 < h).then(|| i + w), true, 1), one((r > 0).then(|| i - w), false, 1), s1);
        let n = [-p, q, 1.0];
        let len = (n[0] * n[0] + n[1] * n[1] + 1.0).sqrt();
        *slot = [(n[0] / len) as f32, (n[1] / len) as f32, (1.0 / len) as f32];
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let k: usize = args[0].parse().expect("K");
    for dir in &args[1..] {
        let capture = load_capture(Path::new(dir)).expect("a capture");
        let all: Vec<usize> = (0..capture.images.len()).collect();
        let inputs = if k == 0 { all.clone() } else { spread_lights(&capture, &all, k, 1) };
        let truth = &capture.geometry.normal;
        let mask = &capture.geometry.mask;
        let mut line = dir.to_string();
        for method in [StereoMethod::Robust, StereoMethod::LeastSquares] {
            let ps = photometric_stereo(&capture, &inputs, &StereoSettings { method, ..Default::default() })
                .expect("stereo");
            let mut g = capture.geometry.clone();
            g.normal = ps.normal.clone();
            let hf = HeightField::from_geometry(&g, &capture.camera).expect("heights");
            let before = angular_error(&ps.normal, truth, mask).unwrap().0;
            line += &format!(" {method:?} {before:.2}");
            for jump in [0.5, 1.0, 3.0] {
                let after = angular_error(&differentiated(&g, &hf, jump), truth, mask).unwrap().0;
                line += &format!(" j{jump}:{after:.2}");
            }
        }
        println!("{line}");
    }
}
