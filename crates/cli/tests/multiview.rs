//! A version-2 (multi-view) capture through the binary: synth s3 → fit → eval → render from a
//! held-out view, a new camera, and the errors of a bad mesh, a bad camera and a view that sees
//! nothing.

mod common;

use common::{fails, ok_with_stderr as ok, s, scratch};

fn relative_rms(eval_json: &str) -> f64 {
    let start = eval_json.find('{').unwrap();
    // The JSON document is stdout; stderr (progress lines) follows it.
    let v: serde_json::Value =
        serde_json::Deserializer::from_str(&eval_json[start..]).into_iter().next().unwrap().unwrap();
    v["report"]["relative_rms"].as_f64().unwrap()
}

#[test]
fn a_version_2_capture_loads_fits_renders_and_evaluates() {
    let dir = scratch("e2e");
    let cap = dir.join("s3");
    let small =
        ["--size", "40", "--views", "2", "--heldout-views", "1", "--lights", "10", "--test-lights", "2"];
    ok(&[&["synth", "--scene", "s3", "--out", s(&cap)][..], &small[..]].concat());
    assert!(cap.join("object.obj").is_file() && cap.join("v02/test-00.exr").is_file());
    let model = dir.join("m.rsm");
    let fit = ok(&["fit", "--capture", s(&cap), "--model", "albedo", "--out", s(&model)]);
    assert!(fit.contains("cast shadow") && fit.contains("2 view(s)"), "{fit}");
    let table = ok(&["eval", "--model", s(&model), "--capture", s(&cap)]);
    assert!(table.contains("view v02 (held-out view") && table.contains("v02/test-01.exr"), "{table}");
    let heldout = relative_rms(&ok(&[
        "eval",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--images",
        "v02/test-00.exr,v02/test-01.exr",
        "--json",
    ]));
    assert!(heldout < 0.15, "held-out view error {heldout}");

    let out = dir.join("v02.exr");
    let r = ok(&["render", "--model", s(&model), "--capture", s(&cap), "--view-of", "v02", "--out", s(&out)]);
    assert!(out.is_file() && dir.join("v02.png").is_file() && r.contains("cast shadow"), "{r}");
    // A turntable of the light at a view, as on a single view: one frame a light.
    let turn = dir.join("turn.exr");
    let r = ok(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--view-of",
        "v01",
        "--orbit",
        "3",
        "--out",
        s(&turn),
    ]);
    assert!(r.contains("under 3 lights") && r.contains("view v01"), "{r}");
    assert!((0..3).all(|i| dir.join(format!("turn-{i:03}.png")).is_file()), "{r}");
    let e =
        fails(&["render", "--model", s(&model), "--capture", s(&cap), "--view", "0,0,1", "--out", s(&turn)]);
    assert!(e.contains("--view") && e.contains("--camera or --view-of"), "{e}");
    let e = fails(&["fit", "--capture", s(&cap), "--k", "3", "--out", s(&dir.join("k.rsm"))]);
    assert!(e.contains("--k: not available for multi-view captures"), "{e}");
    // A new camera straight above, under a low light from +x: the crater's walls cast shadows.
    let new = dir.join("above.exr");
    let r = ok(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--camera",
        "look-at:0,0,4,0,0,0,0,1,0,36",
        "--size",
        "32,24",
        "--light",
        "point:5,0,1.5",
        "--out",
        s(&new),
    ]);
    assert!(r.contains("32x24") && !r.contains(" 0.0 % of lit pixels"), "{r}");
    // S3's lights have intensity 25; --light's default is 1, and it says so.
    assert!(r.contains("weaker than the capture's own lights") && r.contains("--intensity 25"), "{r}");

    let e = fails(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--camera",
        "look-at:0,0,4,0,0,8,0,1,0,36",
        "--out",
        s(&dir.join("x.exr")),
    ]);
    assert!(e.contains("no pixel"), "{e}");
    let e = fails(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--view-of",
        "v99",
        "--out",
        s(&dir.join("y.exr")),
    ]);
    assert!(e.contains("v99") && e.contains("v00"), "{e}");
    let e = fails(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--camera",
        "krt:1,1,0,0,1,0,0,0,1,0,0,0,2,0,0,4",
        "--out",
        s(&dir.join("z.exr")),
    ]);
    assert!(e.contains("not a rotation"), "{e}");
}

#[test]
fn bad_meshes_and_manifests_of_version_2_are_errors() {
    let dir = scratch("bad");
    let cap = dir.join("s3");
    ok(&[
        "synth",
        "--scene",
        "s3",
        "--size",
        "16",
        "--views",
        "1",
        "--heldout-views",
        "0",
        "--lights",
        "2",
        "--test-lights",
        "1",
        "--out",
        s(&cap),
    ]);
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&model)]);
    let obj = std::fs::read_to_string(cap.join("object.obj")).unwrap();
    for (bad, want) in [
        (obj.lines().filter(|l| !l.starts_with("f ")).collect::<Vec<_>>().join("\n"), "no triangles"),
        (obj.replacen("v ", "v nan ", 1), "object.obj"),
        (format!("{obj}f 1/1/1 2/2/2 999999/1/1\n"), "out of bounds"),
    ] {
        std::fs::write(cap.join("object.obj"), &bad).unwrap();
        let e = fails(&["eval", "--model", s(&model), "--capture", s(&cap)]);
        assert!(e.contains(want) && e.contains("object.obj"), "{want}: {e}");
    }
    std::fs::write(cap.join("object.obj"), &obj).unwrap();
    let manifest = std::fs::read_to_string(cap.join("capture.json")).unwrap();
    std::fs::write(cap.join("capture.json"), manifest.replacen("\"fx\": ", "\"fx\": -", 1)).unwrap();
    let e = fails(&["eval", "--model", s(&model), "--capture", s(&cap)]);
    assert!(e.contains("fx") && e.contains("capture.json"), "{e}");
}

#[test]
fn auto_on_a_version_2_capture_validates_over_its_views_and_info_shows_the_table() {
    let dir = scratch("auto");
    let cap = dir.join("s3");
    let small =
        ["--size", "32", "--views", "2", "--heldout-views", "1", "--lights", "6", "--test-lights", "1"];
    ok(&[&["synth", "--scene", "s3", "--out", s(&cap)][..], &small[..]].concat());
    let model = dir.join("m.rsm");
    let fit = ok(&["fit", "--capture", s(&cap), "--out", s(&model)]);
    assert!(fit.contains("5-fold cross-validation") && fit.contains("albedo (per texel)"), "{fit}");
    assert!(fit.contains("screen") && fit.contains("rule:"), "{fit}");
    let info = ok(&["info", s(&model)]);
    assert!(info.contains("rule:") && info.contains("held-out rel. RMS"), "{info}");
    // A mesh's samples always leave out its shadows: asking for them is refused, not ignored.
    let other = dir.join("l.rsm");
    let e = fails(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "lambertian",
        "--cast-shadows",
        "on",
        "--out",
        s(&other),
    ]);
    assert!(e.contains("--cast-shadows: not for a multi-view capture"), "{e}");
    let e = fails(&["fit", "--capture", s(&cap), "--cast-shadows", "off", "--out", s(&other)]);
    assert!(e.contains("--cast-shadows: --model auto chooses its own settings"), "{e}");
}
