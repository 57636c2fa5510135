//! End-to-end tests of the `refshare` binary: synth → fit → info → render → eval on a small
//! synthetic capture, and the error paths a user meets first (each must exit non-zero with one
//! message naming the file or flag and the problem).

use std::path::{Path, PathBuf};

mod common;
use common::{fails, ok, s, scratch};

fn small_s2(dir: &Path) -> PathBuf {
    let cap = dir.join("s2");
    ok(&["synth", "--scene", "s2", "--size", "32", "--lights", "5", "--test-lights", "6", "--out", s(&cap)]);
    cap
}

#[test]
fn synth_fit_info_render_eval_round_trip() {
    let dir = scratch("e2e");
    let cap = small_s2(&dir);
    let model = dir.join("m.rsm");
    let fit =
        ok(&["fit", "--capture", s(&cap), "--model", "spatial", "--centres", "150", "--out", s(&model)]);
    assert!(fit.contains("samples:") && fit.contains("centres: "), "fit report:\n{fit}");
    assert!(model.is_file());

    let info = ok(&["info", s(&model)]);
    assert!(info.contains("kind:      spatial"), "{info}");
    assert!(info.contains("input-00.exr"), "provenance lists the inputs:\n{info}");

    // Render under the default (first test) light, and under a new light from a new view.
    let img = dir.join("r.exr");
    let printed = ok(&["render", "--model", s(&model), "--capture", s(&cap), "--out", s(&img)]);
    assert!(img.is_file() && dir.join("r.png").is_file());
    let rendered =
        refshare::capture::image_io::read_image(&img, refshare::capture::image_io::Encoding::Linear).unwrap();
    // It prints the peak radiance it wrote (docs/cli.md).
    let peak = rendered.pixels.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
    assert!(printed.contains(&format!("peak radiance {peak:.4}")), "{printed}");
    assert_eq!((rendered.width, rendered.height), (32, 32));
    let capture = refshare::capture::manifest::read(&cap).unwrap();
    let test0 = &capture.images[capture.find_image("test-00.exr").unwrap()];
    // The default render is the model at test image 0's light: close to that image.
    let num: f64 = rendered
        .pixels
        .iter()
        .zip(&test0.pixels)
        .map(|(a, b)| (0..3).map(|c| ((a[c] - b[c]) as f64).powi(2)).sum::<f64>())
        .sum();
    let den: f64 = test0.pixels.iter().map(|b| (0..3).map(|c| (b[c] as f64).powi(2)).sum::<f64>()).sum();
    assert!((num / den).sqrt() < 0.2, "default render far from test image 0: {}", (num / den).sqrt());
    ok(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--light",
        "0.3,0.2,1",
        "--view",
        "0.34,0,0.94",
        "--out",
        s(&dir.join("v.png")),
    ]);
    assert!(dir.join("v.exr").is_file());
    // Existing outputs are not replaced without --force.
    let err = fails(&["render", "--model", s(&model), "--capture", s(&cap), "--out", s(&img)]);
    assert!(err.contains("already exists"), "{err}");

    // eval --json: test images are the 6 marked ones; the error is a real, small number.
    let maps = dir.join("maps");
    let json = ok(&[
        "eval",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--images",
        "test",
        "--json",
        "--error-maps",
        s(&maps),
    ]);
    let doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    let report = &doc["report"];
    assert_eq!(report["images"].as_array().unwrap().len(), 6);
    let rms = report["relative_rms"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 0.2, "relative RMS {rms}");
    assert!(maps.join("grid.png").is_file() && maps.join("test-05-error.png").is_file());

    // Named images and `all`; the table's total matches the JSON.
    let table = ok(&["eval", "--model", s(&model), "--capture", s(&cap)]);
    assert!(table.contains(&format!("{rms:.4}")), "table total differs from JSON {rms}:\n{table}");
    let all = ok(&["eval", "--model", s(&model), "--capture", s(&cap), "--images", "all", "--json"]);
    let all: serde_json::Value = serde_json::from_str(&all).unwrap();
    assert_eq!(all["report"]["images"].as_array().unwrap().len(), 11);
    // The inputs are reproduced more closely than the held-out lights.
    let inputs_only = ok(&[
        "eval",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--images",
        "input-00.exr,input-01.exr",
        "--json",
    ]);
    let inputs_only: serde_json::Value = serde_json::from_str(&inputs_only).unwrap();
    assert!(inputs_only["report"]["relative_rms"].as_f64().unwrap() < rms);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fit_input_selection_by_name_and_by_k() {
    let dir = scratch("select");
    let cap = small_s2(&dir);
    let model = dir.join("h.rsm");
    let out = ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "homogeneous",
        "--centres",
        "60",
        "--inputs",
        "test-01.exr,input-02.exr",
        "--out",
        s(&model),
    ]);
    assert!(out.contains("2 input image(s)") && out.contains("test-01.exr"), "{out}");
    // eval --images test still means the marked test images, input or not.
    let info = ok(&["info", "--json", s(&model)]);
    let info: serde_json::Value = serde_json::from_str(&info).unwrap();
    assert_eq!(info["provenance"]["inputs"], serde_json::json!(["test-01.exr", "input-02.exr"]));
    let out = ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "homogeneous",
        "--centres",
        "60",
        "--k",
        "3",
        "--seed",
        "4",
        "--out",
        s(&model),
        "--force",
    ]);
    assert!(out.contains("3 input image(s)"), "{out}");
    assert!(!out.contains("test-"), "--k picks among the marked inputs: {out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn user_errors_are_one_clear_message() {
    let dir = scratch("errors");
    let cap = small_s2(&dir);
    let model = dir.join("m.rsm");
    let err = fails(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "spatial",
        "--inputs",
        "nope.png",
        "--out",
        s(&model),
    ]);
    assert!(err.contains("nope.png") && err.contains("input-00.exr"), "unknown name lists valid ones: {err}");
    let err = fails(&["fit", "--capture", s(&cap), "--model", "blinn", "--out", s(&model)]);
    assert!(err.contains("blinn") && err.contains("spatial"), "{err}");
    let err = fails(&["fit", "--capture", s(&dir.join("missing")), "--model", "spatial", "--out", s(&model)]);
    assert!(err.contains("missing"), "{err}");
    let err = fails(&["fit", "--capture", s(&cap), "--model", "spatial", "--k", "99", "--out", s(&model)]);
    assert!(err.contains("--k"), "{err}");
    let err = fails(&["fit", "--capture", s(&cap), "--model", "spatial", "--m-w", "-1", "--out", s(&model)]);
    assert!(err.contains("--m-w"), "{err}");

    // A truncated model file and a foreign file are errors naming the file.
    ok(&["fit", "--capture", s(&cap), "--model", "homogeneous", "--centres", "40", "--out", s(&model)]);
    let bytes = std::fs::read(&model).unwrap();
    let cut = dir.join("cut.rsm");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let err = fails(&["eval", "--model", s(&cut), "--capture", s(&cap)]);
    assert!(err.contains("cut.rsm"), "{err}");
    let foreign = dir.join("foreign.rsm");
    std::fs::write(&foreign, b"not a model at all").unwrap();
    let err = fails(&["info", s(&foreign)]);
    assert!(err.contains("foreign.rsm"), "{err}");
    let err = fails(&["eval", "--model", s(&model), "--capture", s(&cap), "--images", "x.exr"]);
    assert!(err.contains("x.exr") && err.contains("--images"), "{err}");
    let err = fails(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--light",
        "0,0",
        "--out",
        s(&dir.join("a.exr")),
    ]);
    assert!(err.contains("--light"), "{err}");
    let err = fails(&["render", "--model", s(&model), "--capture", s(&cap), "--out", s(&dir.join("a.jpg"))]);
    assert!(err.contains(".exr or .png"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn demo_writes_grid_model_and_capture_and_prints_the_error() {
    let dir = scratch("demo");
    let out = dir.join("demo");
    let text = ok(&["demo", "--size", "24", "--centres", "80", "--out", s(&out)]);
    assert!(text.contains("relative RMS error") && text.contains("over the 40 test lights"), "{text}");
    assert!(text.contains("rbf-homogeneous") && text.contains("lambertian"), "comparison rows:\n{text}");
    let grid = refshare::capture::image_io::read_image(
        &out.join("grid.png"),
        refshare::capture::image_io::Encoding::Srgb,
    )
    .expect("grid.png is a PNG");
    assert!(grid.width > 3 * 24 && grid.height > 4 * 24);
    // The demo's model evaluates on its capture to the error it printed.
    let json =
        ok(&["eval", "--model", s(&out.join("spatial.rsm")), "--capture", s(&out.join("capture")), "--json"]);
    let doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    let rms = doc["report"]["relative_rms"].as_f64().unwrap();
    assert_eq!(doc["report"]["images"].as_array().unwrap().len(), 40);
    assert!(text.contains(&format!("{rms:.4}")), "demo printed a different error than eval's {rms}:\n{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn synth_writes_cross_polarized_pairs_where_the_material_has_a_known_diffuse_part() {
    let dir = scratch("synth-cross");
    let out = dir.join("s1");
    #[rustfmt::skip]
    ok(&["synth", "--scene", "s1", "--material", "red-plastic", "--size", "16", "--lights", "3",
        "--test-lights", "2", "--cross-polarized", "--out", s(&out)]);
    assert!(out.join("input-00.cross.exr").is_file() && out.join("test-01.cross.exr").is_file());
    let capture = refshare::capture::load_capture(&out).unwrap();
    assert!(capture.images.iter().all(|im| im.cross_polarized.is_some()));
    // The sphere scene: S1's sphere and material under S2's spread lights.
    let sphere = dir.join("sphere");
    #[rustfmt::skip]
    ok(&["synth", "--scene", "sphere", "--material", "red-plastic", "--size", "16", "--lights", "3",
        "--test-lights", "2", "--cross-polarized", "--out", s(&sphere)]);
    let capture = refshare::capture::load_capture(&sphere).unwrap();
    assert!(capture.images.iter().all(|im| im.cross_polarized.is_some()));
    let spread = capture.images.iter().any(|im| im.light.towards(refshare::core::Vec3::Z).0.y.abs() > 0.1);
    assert!(spread, "the sphere scene's lights should leave S1's x-z plane");
    #[rustfmt::skip]
    let e = fails(&["synth", "--scene", "s1", "--material", "blue-metallic-paint", "--size", "16",
        "--cross-polarized", "--out", s(&dir.join("merl"))]);
    assert!(e.contains("blue-metallic-paint") && e.contains("diffuse part"), "{e}");
}
