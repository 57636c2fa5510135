//! `render --envmap` on a version-2 (multi-view) capture through the binary: a capture view and a
//! new camera under a sky, the preview exposure chosen from the render, a view's SH transfer
//! against the converged render, and bad maps refused with errors naming the file.

mod common;

use common::{fails, ok, s, scratch};
use refshare::capture::{image_io, Encoding};

fn read(path: &std::path::Path) -> Vec<[f32; 3]> {
    image_io::read_image(path, Encoding::Linear).unwrap().pixels
}

#[test]
fn render_envmap_on_a_mesh_capture_renders_any_view_exposes_from_the_image_and_refuses_bad_maps() {
    let dir = scratch("mv-envmap");
    let cap = dir.join("s3");
    ok(&[
        "synth",
        "--scene",
        "s3",
        "--out",
        s(&cap),
        "--size",
        "32",
        "--views",
        "1",
        "--heldout-views",
        "1",
        "--lights",
        "4",
        "--test-lights",
        "1",
    ]);
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&model)]);
    let sky = dir.join("sky.exr");
    ok(&["sky", "--height", "32", "--out", s(&sky)]);
    let base = ["render", "--model", s(&model), "--capture", s(&cap), "--envmap", s(&sky), "--samples", "16"];

    let out = dir.join("v01.exr");
    let o = ok(&[&base[..], &["--view-of", "v01", "--out", s(&out)]].concat());
    assert!(o.contains("under the environment") && o.contains("view v01, mesh shadow rays"), "{o}");
    assert!(dir.join("v01.png").is_file(), "{o}");
    // --exposure auto under a map: the object's 99th-percentile luminance maps to 0.9.
    let exposure: f32 = o
        .split("preview exposure ")
        .nth(1)
        .and_then(|t| t.trim_end_matches([')', '\n']).parse().ok())
        .unwrap_or_else(|| panic!("{o}"));
    let exr = image_io::read_image(&out, Encoding::Linear).unwrap();
    let mut lum: Vec<f32> = exr
        .pixels
        .iter()
        .filter(|p| p.iter().any(|&c| c > 0.0))
        .map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2])
        .collect();
    assert!(lum.len() > 200, "the object is lit: {} pixels", lum.len());
    let p99 = refshare::stats::quantile(&mut lum, 0.99);
    assert!((exposure * p99 - 0.9).abs() < 0.03, "exposure {exposure} × p99 luminance {p99}");
    let png = image_io::read_image(&dir.join("v01.png"), Encoding::Srgb).unwrap();
    let lit: Vec<&[f32; 3]> = png.pixels.iter().filter(|p| p.iter().any(|&c| c > 0.0)).collect();
    let clipped = lit.iter().filter(|p| p.iter().any(|&c| c >= 1.0)).count();
    assert!(clipped * 20 <= lit.len(), "{clipped} of {} preview pixels clip", lit.len());
    // A fixed exposure is used as given.
    let fixed = dir.join("fixed.exr");
    let o = ok(&[&base[..], &["--view-of", "v01", "--exposure", "0.5", "--out", s(&fixed)]].concat());
    assert!(o.contains("preview exposure 0.5000"), "{o}");

    // A new pinhole at its own size.
    let new = dir.join("new.exr");
    let o =
        ok(&[&base[..], &["--camera", "look-at:0,-3,3,0,0,0,0,0,1,36", "--size", "24,16", "--out", s(&new)]]
            .concat());
    assert!(o.contains("24x16") && o.contains("a new pinhole camera"), "{o}");
    let img = image_io::read_image(&new, Encoding::Linear).unwrap();
    assert_eq!((img.width, img.height), (24, 16));
    assert!(img.pixels.iter().any(|p| p[0] > 0.0), "the object is lit");

    // A view's transfer relit by a soft sky against the converged sampled render of that view.
    let soft = dir.join("soft.exr");
    ok(&["sky", "--height", "32", "--sun-radius", "12", "--sun-radiance", "8", "--out", s(&soft)]);
    let transfer = dir.join("v01.rst");
    let t =
        ["transfer", "--model", s(&model), "--capture", s(&cap), "--view-of", "v01", "--out", s(&transfer)];
    let o = ok(&t);
    assert!(o.contains("shadows on") && o.contains("view v01"), "{o}");
    let relit = dir.join("relit.exr");
    let rotate = ["--rotate", "25"];
    ok(&[&["relight", "--transfer", s(&transfer), "--envmap", s(&soft), "--out", s(&relit)], &rotate[..]]
        .concat());
    let sampled = dir.join("sampled.exr");
    let render =
        ["render", "--model", s(&model), "--capture", s(&cap), "--envmap", s(&soft), "--view-of", "v01"];
    ok(&[&render[..], &rotate[..], &["--noise", "0.004", "--samples", "16384", "--out", s(&sampled)]]
        .concat());
    let (a, b) = (read(&relit), read(&sampled));
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(&b) {
        for k in 0..3 {
            num += ((p[k] - q[k]) as f64).powi(2);
            den += (q[k] as f64).powi(2);
        }
    }
    let err = (num / den).sqrt();
    eprintln!("relit transfer vs converged render of view v01: {err:.4}");
    // The library's test holds this to 2 % at 0.3 % noise and 8192 directions; here the
    // default 4096 directions and 0.4 % noise, on a coarser view.
    assert!(err < 0.03, "relit transfer vs converged render of the view: {err}");
    let e = fails(&[&t[..5], &["--view-of", "v09", "--out", s(&dir.join("t9.rst"))]].concat());
    assert!(e.contains("v09") && e.contains("no such view"), "{e}");

    // Bad maps: errors name the file.
    let x = dir.join("x.exr");
    let bad = ["render", "--model", s(&model), "--capture", s(&cap), "--view-of", "v01", "--out", s(&x)];
    let garbage = dir.join("garbage.exr");
    std::fs::write(&garbage, b"not an OpenEXR file").unwrap();
    let e = fails(&[&bad[..], &["--envmap", s(&garbage)]].concat());
    assert!(e.contains("garbage.exr"), "{e}");
    let square = dir.join("square.exr");
    image_io::write_exr(&square, 8, 8, &vec![[1.0; 3]; 64]).unwrap();
    let e = fails(&[&bad[..], &["--envmap", s(&square)]].concat());
    assert!(e.contains("square.exr") && e.contains("2:1"), "{e}");
    let e = fails(&[&bad[..], &["--envmap", s(&dir.join("missing.exr"))]].concat());
    assert!(e.contains("missing.exr"), "{e}");
    let e = fails(&[&bad[..], &["--envmap", s(&sky), "--samples", "0"]].concat());
    assert!(e.contains("--samples"), "{e}");
    assert!(!x.exists(), "nothing written on an error");
    std::fs::remove_dir_all(&dir).unwrap();
}
