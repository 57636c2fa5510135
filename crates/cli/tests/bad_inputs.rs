//! The bad-input suite: the malformed files users really produce, fed to the
//! `refshare` binary. Every case must exit non-zero with ONE line `error: …` that names the file
//! (or flag) and the problem, and must not panic. The cases and their messages are tabled in
//! docs/errors.md; keep the two in step.
//!
//! Fixtures: one tiny synthetic capture (`refshare synth --scene s2 --size 16`) and one model
//! fitted to it, made once per test run; each case corrupts its own copy.

mod common;
use common::s;
use refshare::capture::image_io;
use refshare::model_file::ModelFile;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const SIZE: usize = 16;

fn refshare(args: &[&str]) -> Output {
    refshare_env(args, &[])
}

fn refshare_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_refshare"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .envs(env.iter().copied())
        .output()
        .expect("the refshare binary runs")
}

/// As `common::ok`, on this suite's one-thread `refshare`.
fn ok(args: &[&str]) -> String {
    common::succeeded(args, refshare(args))
}

/// Run a command that must fail cleanly: non-zero exit, no panic, exactly one stderr line
/// `error: …` that contains every one of `expect` (the file or flag, and words of the problem).
/// Returns the message.
fn fails_with(args: &[&str], expect: &[&str]) -> String {
    fails_with_env(args, &[], expect)
}

/// [`fails_with`] with extra environment variables.
fn fails_with_env(args: &[&str], env: &[(&str, &str)], expect: &[&str]) -> String {
    let out = refshare_env(args, env);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "refshare {args:?} should have failed; stderr:\n{err}");
    assert!(!err.contains("panicked"), "refshare {args:?} panicked:\n{err}");
    // Progress lines (`[spatial] extracting samples`, printed when stderr is not a terminal) aside.
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('[')).collect();
    assert_eq!(lines.len(), 1, "refshare {args:?}: expected one error line, got:\n{err}");
    assert!(lines[0].starts_with("error: "), "refshare {args:?}: {err}");
    for e in expect {
        assert!(lines[0].contains(e), "refshare {args:?}: message lacks {e:?}:\n{err}");
    }
    record_for_docs(args[0], lines[0]);
    lines[0].to_string()
}

/// With `REFSHARE_ERRORS_TABLE=FILE`, append `case <TAB> command <TAB> message` to FILE: the raw
/// material of the table in docs/errors.md (scratch paths shortened to `…/`).
fn record_for_docs(command: &str, message: &str) {
    let Ok(file) = std::env::var("REFSHARE_ERRORS_TABLE") else { return };
    let case = std::thread::current().name().unwrap_or("?").to_string();
    let scratch = std::env::temp_dir().join(format!("refshare-bad-{}-", std::process::id()));
    let message = message.replace(scratch.to_str().unwrap(), "…/");
    let line = format!("{case}\t{command}\t{message}\n");
    let mut f = std::fs::OpenOptions::new().create(true).append(true).open(file).unwrap();
    std::io::Write::write_all(&mut f, line.as_bytes()).unwrap();
}

/// A fresh folder for one case.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refshare-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// The pristine fixtures: a 16×16 S2 capture (4 inputs, 2 tests) and a spatial model of it.
struct Fixture {
    capture: PathBuf,
    model: PathBuf,
    lambertian: PathBuf,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = scratch("fixture");
        let capture = dir.join("s2");
        ok(&[
            "synth",
            "--scene",
            "s2",
            "--size",
            "16",
            "--lights",
            "4",
            "--test-lights",
            "2",
            "--out",
            s(&capture),
        ]);
        let model = dir.join("spatial.rsm");
        ok(&["fit", "--capture", s(&capture), "--model", "spatial", "--centres", "20", "--out", s(&model)]);
        let lambertian = dir.join("lambertian.rsm");
        ok(&["fit", "--capture", s(&capture), "--model", "lambertian", "--out", s(&lambertian)]);
        Fixture { capture, model, lambertian }
    })
}

/// A copy of the fixture capture for one case.
fn capture_copy(case: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(case);
    let cap = dir.join("cap");
    copy_dir(&fixture().capture, &cap);
    (dir, cap)
}

/// Edit the copy's capture.json as JSON.
fn edit_manifest(cap: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = cap.join("capture.json");
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut doc);
    std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
}

/// `refshare fit` of the spatial model on `cap`, which must fail with a message containing `expect`.
fn fit_fails(dir: &Path, cap: &Path, expect: &[&str]) -> String {
    let out = dir.join("m.rsm");
    let msg = fails_with(
        &["fit", "--capture", s(cap), "--model", "spatial", "--centres", "20", "--out", s(&out)],
        expect,
    );
    assert!(!out.exists(), "a failed fit left {}", out.display());
    msg
}

fn ramp(value: impl Fn(usize) -> [f32; 3]) -> Vec<[f32; 3]> {
    (0..SIZE * SIZE).map(value).collect()
}

// ---------------------------------------------------------------- captures: missing, empty, truncated

#[test]
fn missing_capture_directory() {
    let dir = scratch("missing-capture");
    let nope = dir.join("no-such-capture");
    fit_fails(&dir, &nope, &["no-such-capture", "does not exist"]);
}

#[test]
fn directory_that_is_not_a_capture() {
    let dir = scratch("not-a-capture");
    fit_fails(&dir, &dir, &["refshare-bad-", "not a capture directory", "capture.json"]);
}

#[test]
fn empty_manifest() {
    let (dir, cap) = capture_copy("empty-manifest");
    std::fs::write(cap.join("capture.json"), b"").unwrap();
    fit_fails(&dir, &cap, &["capture.json", "invalid manifest"]);
}

#[test]
fn truncated_manifest() {
    let (dir, cap) = capture_copy("truncated-manifest");
    let text = std::fs::read(cap.join("capture.json")).unwrap();
    std::fs::write(cap.join("capture.json"), &text[..text.len() / 2]).unwrap();
    fit_fails(&dir, &cap, &["capture.json", "invalid manifest", "line"]);
}

#[test]
fn manifest_of_a_newer_version() {
    let (dir, cap) = capture_copy("manifest-version");
    edit_manifest(&cap, |m| m["version"] = 2.into());
    fit_fails(&dir, &cap, &["capture.json", "version", "2"]);
}

#[test]
fn manifest_field_of_the_wrong_type() {
    let (dir, cap) = capture_copy("manifest-type");
    edit_manifest(&cap, |m| m["images"][1]["intensity"] = "bright".into());
    fit_fails(&dir, &cap, &["capture.json", "invalid manifest", "bright"]);
}

#[test]
fn missing_image_file() {
    let (dir, cap) = capture_copy("missing-image");
    std::fs::remove_file(cap.join("input-02.exr")).unwrap();
    fit_fails(&dir, &cap, &["input-02.exr", "No such file"]);
}

#[test]
fn empty_image_file() {
    let (dir, cap) = capture_copy("empty-image");
    std::fs::write(cap.join("input-02.exr"), b"").unwrap();
    fit_fails(&dir, &cap, &["input-02.exr", "empty (0 bytes)"]);
}

#[test]
fn truncated_image_file() {
    let (dir, cap) = capture_copy("truncated-image");
    let bytes = std::fs::read(cap.join("input-02.exr")).unwrap();
    std::fs::write(cap.join("input-02.exr"), &bytes[..bytes.len() / 2]).unwrap();
    fit_fails(&dir, &cap, &["input-02.exr"]);
}

#[test]
fn image_that_is_not_an_image() {
    let (dir, cap) = capture_copy("text-image");
    std::fs::write(cap.join("input-02.exr"), b"these are not the pixels you are looking for\n").unwrap();
    fit_fails(&dir, &cap, &["input-02.exr"]);
}

// ---------------------------------------------------------------- images: sizes, channels, values

#[test]
fn image_of_the_wrong_size() {
    let (dir, cap) = capture_copy("image-size");
    image_io::write_exr(&cap.join("input-02.exr"), 8, 8, &vec![[0.1; 3]; 64]).unwrap();
    fit_fails(&dir, &cap, &["input-02.exr", "8x8", "expected 16x16"]);
}

#[test]
fn mask_of_the_wrong_size() {
    let (dir, cap) = capture_copy("mask-size");
    image_io::write_mask_png(&cap.join("mask.png"), 8, 16, &[true; 128]).unwrap();
    fit_fails(&dir, &cap, &["mask.png", "8x16", "expected 16x16"]);
}

#[test]
fn normal_map_with_two_channels() {
    // A .npy normal map of shape H×W×2 (the z component forgotten).
    let (dir, cap) = capture_copy("normal-channels");
    let header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({SIZE}, {SIZE}, 2), }}");
    let pad = (64 - (10 + header.len() + 1) % 64) % 64;
    let header = format!("{header}{}\n", " ".repeat(pad));
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend_from_slice(&(header.len() as u16).to_le_bytes());
    npy.extend_from_slice(header.as_bytes());
    for _ in 0..SIZE * SIZE * 2 {
        npy.extend_from_slice(&0.5f32.to_le_bytes());
    }
    std::fs::write(cap.join("normal.npy"), npy).unwrap();
    edit_manifest(&cap, |m| m["geometry"]["normal"] = "normal.npy".into());
    fit_fails(&dir, &cap, &["normal.npy", "shape [16, 16, 2]", "expected [height, width, 3]"]);
}

#[test]
fn grey_normal_map() {
    // A grey 16-bit PNG (R = G = B, as a one-channel map saved as RGB): (g, g, g) is never unit length.
    let (dir, cap) = capture_copy("normal-grey");
    image_io::write_png16_linear(&cap.join("normal.png"), SIZE, SIZE, &ramp(|_| [0.8; 3])).unwrap();
    edit_manifest(&cap, |m| m["geometry"]["normal"] = "normal.png".into());
    fit_fails(&dir, &cap, &["normal.png", "length", "expected unit length"]);
}

#[test]
fn eight_bit_normal_map() {
    let (dir, cap) = capture_copy("normal-8bit");
    image_io::write_png_rgb8(&cap.join("normal.png"), SIZE, SIZE, &vec![[128, 128, 255]; SIZE * SIZE])
        .unwrap();
    edit_manifest(&cap, |m| m["geometry"]["normal"] = "normal.png".into());
    fit_fails(&dir, &cap, &["normal.png", "8-bit normal map"]);
}

#[test]
fn nan_pixel() {
    let (dir, cap) = capture_copy("nan-pixel");
    let pixels = ramp(|i| if i == 5 * SIZE + 9 { [0.1, f32::NAN, 0.1] } else { [0.1; 3] });
    image_io::write_exr(&cap.join("input-01.exr"), SIZE, SIZE, &pixels).unwrap();
    fit_fails(&dir, &cap, &["input-01.exr", "non-finite pixel", "row 5, column 9"]);
}

#[test]
fn infinite_pixel() {
    let (dir, cap) = capture_copy("inf-pixel");
    let pixels = ramp(|i| if i == 3 { [f32::INFINITY; 3] } else { [0.1; 3] });
    image_io::write_exr(&cap.join("input-01.exr"), SIZE, SIZE, &pixels).unwrap();
    fit_fails(&dir, &cap, &["input-01.exr", "non-finite pixel", "row 0, column 3"]);
}

#[test]
fn all_dark_image() {
    let (dir, cap) = capture_copy("dark-image");
    image_io::write_exr(&cap.join("input-01.exr"), SIZE, SIZE, &ramp(|_| [0.0; 3])).unwrap();
    fit_fails(&dir, &cap, &["input-01.exr", "all dark"]);
}

#[test]
fn all_saturated_image() {
    // An over-exposed photograph: every pixel at the clip level, shadows included.
    let (dir, cap) = capture_copy("saturated-image");
    image_io::write_exr(&cap.join("input-01.exr"), SIZE, SIZE, &ramp(|_| [1.0; 3])).unwrap();
    edit_manifest(&cap, |m| m["images"][1]["saturation"] = 1.0.into());
    fit_fails(&dir, &cap, &["input-01.exr", "saturated at every pixel"]);
}

// ---------------------------------------------------------------- lights

#[test]
fn negative_light_intensity() {
    let (dir, cap) = capture_copy("negative-intensity");
    edit_manifest(&cap, |m| m["images"][2]["intensity"] = serde_json::json!([1.0, -0.5, 1.0]));
    fit_fails(&dir, &cap, &["input-02.exr", "light intensity", "> 0"]);
}

#[test]
fn zero_light_intensity() {
    let (dir, cap) = capture_copy("zero-intensity");
    edit_manifest(&cap, |m| m["images"][2]["intensity"] = serde_json::json!([0.0, 0.0, 0.0]));
    fit_fails(&dir, &cap, &["input-02.exr", "light intensity", "> 0"]);
}

#[test]
fn non_unit_light_direction() {
    let (dir, cap) = capture_copy("long-light");
    edit_manifest(&cap, |m| m["images"][0]["light"]["direction"] = serde_json::json!([0.0, 0.0, 2.0]));
    fit_fails(&dir, &cap, &["input-00.exr", "light direction has length 2.0000", "unit length"]);
}

#[test]
fn zero_light_direction() {
    let (dir, cap) = capture_copy("zero-light");
    edit_manifest(&cap, |m| m["images"][0]["light"]["direction"] = serde_json::json!([0.0, 0.0, 0.0]));
    fit_fails(&dir, &cap, &["input-00.exr", "light direction has length 0.0000"]);
}

#[test]
fn light_below_the_horizon() {
    let (dir, cap) = capture_copy("light-below");
    edit_manifest(&cap, |m| m["images"][3]["light"]["direction"] = serde_json::json!([0.0, 0.0, -1.0]));
    fit_fails(&dir, &cap, &["input-03.exr", "directional light towards (0, 0, -1) is below the horizon"]);
}

#[test]
fn non_unit_camera_direction() {
    let (dir, cap) = capture_copy("camera");
    edit_manifest(&cap, |m| m["camera"]["direction"] = serde_json::json!([0.0, 0.0, 0.0]));
    fit_fails(&dir, &cap, &["capture.json", "camera.direction", "unit length"]);
}

// ---------------------------------------------------------------- geometry

#[test]
fn empty_mask() {
    let (dir, cap) = capture_copy("empty-mask");
    image_io::write_mask_png(&cap.join("mask.png"), SIZE, SIZE, &[false; SIZE * SIZE]).unwrap();
    fit_fails(&dir, &cap, &["mask.png", "mask is empty"]);
}

#[test]
fn zero_length_normals() {
    let (dir, cap) = capture_copy("zero-normals");
    image_io::write_exr(&cap.join("normal.exr"), SIZE, SIZE, &ramp(|_| [0.0; 3])).unwrap();
    fit_fails(&dir, &cap, &["normal.exr", "length 0.0000", "unit length"]);
}

#[test]
fn nan_normals() {
    let (dir, cap) = capture_copy("nan-normals");
    image_io::write_exr(&cap.join("normal.exr"), SIZE, SIZE, &ramp(|_| [f32::NAN, 0.0, 1.0])).unwrap();
    fit_fails(&dir, &cap, &["normal.exr", "length NaN", "unit length"]);
}

// ---------------------------------------------------------------- samples and the requested model

#[test]
fn too_few_samples_for_the_model() {
    // Three pixels inside the mask and two inputs: 6 samples, fewer than a 5-D spatial RBF needs.
    let (dir, cap) = capture_copy("few-samples");
    let mut mask = [false; SIZE * SIZE];
    for i in [7 * SIZE + 7, 7 * SIZE + 8, 8 * SIZE + 7] {
        mask[i] = true;
    }
    image_io::write_mask_png(&cap.join("mask.png"), SIZE, SIZE, &mask).unwrap();
    let out = dir.join("m.rsm");
    fails_with(
        &[
            "fit",
            "--capture",
            s(&cap),
            "--inputs",
            "input-00.exr,input-01.exr",
            "--model",
            "spatial",
            "--out",
            s(&out),
        ],
        &["spatial", "6 samples are too few", "need at least 7"],
    );
    assert!(!out.exists());
}

#[test]
fn one_input_image_for_an_angular_model() {
    // One directional light and a fixed camera: every sample has the same θd, so the 5-D samples
    // lie in a hyperplane. The message must say what to change.
    let dir = scratch("one-input");
    let out = dir.join("m.rsm");
    let cap = fixture().capture.clone();
    fails_with(
        &["fit", "--capture", s(&cap), "--inputs", "input-00.exr", "--model", "spatial", "--out", s(&out)],
        &["spatial", "hyperplane", "use more input images, or the single-image model"],
    );
    assert!(!out.exists());
}

// ---------------------------------------------------------------- model files

fn model_case(case: &str, bytes: &[u8]) -> (PathBuf, PathBuf) {
    let dir = scratch(case);
    let model = dir.join("model.rsm");
    std::fs::write(&model, bytes).unwrap();
    (dir, model)
}

/// `info`, `render` and `eval` must all refuse `model` with the same message.
fn model_fails(dir: &Path, model: &Path, expect: &[&str]) {
    let name = model.file_name().unwrap().to_str().unwrap();
    let mut want = vec![name];
    want.extend_from_slice(expect);
    fails_with(&["info", s(model)], &want);
    let img = dir.join("r.exr");
    fails_with(&["render", "--model", s(model), "--capture", s(&fixture().capture), "--out", s(&img)], &want);
    assert!(!img.exists() && !dir.join("r.png").exists(), "a failed render left an image");
    fails_with(&["eval", "--model", s(model), "--capture", s(&fixture().capture)], &want);
}

#[test]
fn missing_model_file() {
    let dir = scratch("missing-model");
    model_fails(&dir, &dir.join("nope.rsm"), &["No such file"]);
}

#[test]
fn empty_model_file() {
    let (dir, model) = model_case("empty-model", b"");
    model_fails(&dir, &model, &["truncated or damaged model file (0 bytes)"]);
}

#[test]
fn truncated_model_file() {
    let bytes = std::fs::read(&fixture().model).unwrap();
    let (dir, model) = model_case("truncated-model", &bytes[..bytes.len() / 2]);
    model_fails(&dir, &model, &["truncated or damaged model file"]);
}

#[test]
fn random_bytes_as_a_model_file() {
    let noise: Vec<u8> = (0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    let (dir, model) = model_case("random-model", &noise);
    model_fails(&dir, &model, &["model file"]);
}

#[test]
fn png_given_as_a_model_file() {
    let bytes = std::fs::read(fixture().capture.join("mask.png")).unwrap();
    let (dir, model) = model_case("png-model", &bytes);
    model_fails(&dir, &model, &["model file"]);
}

/// A safetensors file as another program writes it: one tensor, no refshare metadata.
fn plain_safetensors(metadata: Option<&str>) -> Vec<u8> {
    let meta = metadata.map(|m| format!(",\"__metadata__\":{{\"refshare\":{m:?}}}")).unwrap_or_default();
    let mut header =
        format!("{{\"weight\":{{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,8]}}{meta}}}");
    while header.len() % 8 != 0 {
        header.push(' ');
    }
    let mut bytes = (header.len() as u64).to_le_bytes().to_vec();
    bytes.extend_from_slice(header.as_bytes());
    bytes.extend_from_slice(&1.0f32.to_le_bytes());
    bytes.extend_from_slice(&2.0f32.to_le_bytes());
    bytes
}

#[test]
fn safetensors_file_from_another_program() {
    let (dir, model) = model_case("plain-safetensors", &plain_safetensors(None));
    model_fails(&dir, &model, &["not a refshare model file", "without `refshare` metadata"]);
}

#[test]
fn safetensors_file_with_foreign_metadata() {
    let (dir, model) = model_case("foreign-metadata", &plain_safetensors(Some("{\"format\":\"other\"}")));
    model_fails(&dir, &model, &["not a refshare model file", "format"]);
}

#[test]
fn model_file_from_a_newer_version() {
    let bytes = std::fs::read(&fixture().model).unwrap();
    // The metadata is a JSON string inside the safetensors header, so its quotes are escaped.
    let from = br#"\"version\":1"#;
    let at = bytes.windows(from.len()).position(|w| w == from).expect("version field in the header");
    let mut newer = bytes.clone();
    newer[at + from.len() - 1] = b'7';
    let (dir, model) = model_case("newer-model", &newer);
    model_fails(&dir, &model, &["format version 7 is newer", "upgrade refshare"]);
}

#[test]
fn model_file_missing_a_tensor() {
    let mut file = ModelFile::load(&fixture().model).unwrap();
    file.tensors.remove("rbf.lambda");
    let (dir, model) = model_case("missing-tensor", &file.to_bytes().unwrap());
    model_fails(&dir, &model, &["no tensor `rbf.lambda`"]);
}

#[test]
fn model_file_with_a_misshapen_tensor() {
    let mut file = ModelFile::load(&fixture().model).unwrap();
    let centres = file.tensors.get("rbf.centres").unwrap().clone();
    let rows = centres.shape[0];
    let (_, data) = file.get_f64("rbf.centres", &[None, None]).unwrap();
    file.put_f64("rbf.centres", &[rows * 5 / 4, 4], data, "centres with a coordinate lost");
    let (dir, model) = model_case("misshapen-tensor", &file.to_bytes().unwrap());
    model_fails(&dir, &model, &["rbf.centres", "shape"]);
}

#[test]
fn model_file_with_non_finite_weights() {
    let mut file = ModelFile::load(&fixture().model).unwrap();
    let (shape, mut data) = file.get_f64("rbf.lambda", &[None, None]).unwrap();
    data[3] = f64::NAN;
    file.put_f64("rbf.lambda", &shape, data, "weights, one of them NaN");
    let (dir, model) = model_case("nan-model", &file.to_bytes().unwrap());
    model_fails(&dir, &model, &["non-finite value in lambda", "row 1, column 0"]);
}

#[test]
fn baseline_model_file_with_non_finite_parameters() {
    let mut file = ModelFile::load(&fixture().lambertian).unwrap();
    let (shape, mut data) = file.get_f32("albedo", &[None, None]).unwrap();
    data[4] = f32::INFINITY;
    file.put_f32("albedo", &shape, data, "albedo, one of them infinite");
    let (dir, model) = model_case("inf-baseline", &file.to_bytes().unwrap());
    model_fails(&dir, &model, &["albedo of point 1", "inf"]);
}

#[test]
fn model_file_of_an_unknown_kind() {
    let mut file = ModelFile::load(&fixture().model).unwrap();
    file.kind = "neural-radiance".into();
    let (dir, model) = model_case("unknown-kind", &file.to_bytes().unwrap());
    model_fails(&dir, &model, &["unknown model kind `neural-radiance`"]);
}

// ---------------------------------------------------------------- DiLiGenT layout

fn diligent_copy(case: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(case);
    let cap = dir.join("ball");
    copy_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/diligent-ball-mini"), &cap);
    (dir, cap)
}

fn diligent_fit_fails(dir: &Path, cap: &Path, expect: &[&str]) {
    let out = dir.join("m.rsm");
    fails_with(&["fit", "--capture", s(cap), "--k", "3", "--model", "lambertian", "--out", s(&out)], expect);
    assert!(!out.exists());
}

#[test]
fn diligent_truncated_normal_mat() {
    let (dir, cap) = diligent_copy("dl-mat");
    let bytes = std::fs::read(cap.join("Normal_gt.mat")).unwrap();
    std::fs::write(cap.join("Normal_gt.mat"), &bytes[..bytes.len() / 3]).unwrap();
    diligent_fit_fails(&dir, &cap, &["Normal_gt.mat", "truncated"]);
}

#[test]
fn diligent_random_normal_mat() {
    let (dir, cap) = diligent_copy("dl-mat-random");
    std::fs::write(cap.join("Normal_gt.mat"), b"MATLAB 7.3 MAT-file, but really HDF5 and not even that")
        .unwrap();
    diligent_fit_fails(&dir, &cap, &["Normal_gt.mat", "MATLAB"]);
}

/// A MATLAB v5 file with one double array `Normal_gt` of the given dimensions and values.
fn mat_file(dims: &[i32], values: &[f64]) -> Vec<u8> {
    fn element(kind: u32, payload: &[u8]) -> Vec<u8> {
        let mut out = kind.to_le_bytes().to_vec();
        out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        out.extend_from_slice(payload);
        out.resize(out.len() + (8 - payload.len() % 8) % 8, 0);
        out
    }
    let mut header = b"MATLAB 5.0 MAT-file, refshare test".to_vec();
    header.resize(116, b' ');
    header.extend_from_slice(&[0; 8]);
    header.extend_from_slice(&0x0100u16.to_le_bytes());
    header.extend_from_slice(b"IM");
    let dims: Vec<u8> = dims.iter().flat_map(|d| d.to_le_bytes()).collect();
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut body = element(6, &[6, 0, 0, 0, 0, 0, 0, 0]); // array flags: double class
    body.extend(element(5, &dims));
    body.extend(element(1, b"Normal_gt"));
    body.extend(element(9, &data));
    header.extend(element(14, &body));
    header
}

#[test]
fn diligent_mat_with_overflowing_dimensions() {
    // Found by the normal_mat fuzz target: matfile multiplies the declared dimensions in i32
    // unchecked, which panicked in dev and test builds.
    let (dir, cap) = diligent_copy("dl-mat-dims");
    std::fs::write(cap.join("Normal_gt.mat"), mat_file(&[65_536, 65_536, 3], &[0.0; 12])).unwrap();
    diligent_fit_fails(&dir, &cap, &["Normal_gt.mat", "not a readable MATLAB v5 file"]);
}

#[test]
fn diligent_mat_of_the_wrong_size() {
    let (dir, cap) = diligent_copy("dl-mat-size");
    let normals: Vec<f64> = (0..2 * 2 * 3).map(|i| if i >= 8 { 1.0 } else { 0.0 }).collect();
    std::fs::write(cap.join("Normal_gt.mat"), mat_file(&[2, 2, 3], &normals)).unwrap();
    diligent_fit_fails(&dir, &cap, &["mask.png", "80x80", "Normal_gt.mat is 2x2"]);
}

#[test]
fn diligent_bad_light_row() {
    let (dir, cap) = diligent_copy("dl-light-row");
    let text = std::fs::read_to_string(cap.join("light_directions.txt")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[2] = "0.1 0.2".into();
    std::fs::write(cap.join("light_directions.txt"), lines.join("\n")).unwrap();
    diligent_fit_fails(&dir, &cap, &["light_directions.txt", "line 3", "three finite numbers"]);
}

#[test]
fn diligent_light_count_mismatch() {
    let (dir, cap) = diligent_copy("dl-light-count");
    let text = std::fs::read_to_string(cap.join("light_directions.txt")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(cap.join("light_directions.txt"), lines[..lines.len() - 1].join("\n")).unwrap();
    diligent_fit_fails(&dir, &cap, &["light_directions.txt", "light rows", "filenames.txt lists"]);
}

#[test]
fn diligent_non_unit_light() {
    let (dir, cap) = diligent_copy("dl-light-length");
    let text = std::fs::read_to_string(cap.join("light_directions.txt")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[1] = "0 0 0".into();
    std::fs::write(cap.join("light_directions.txt"), lines.join("\n")).unwrap();
    diligent_fit_fails(&dir, &cap, &["light_directions.txt", "row 2", "length 0.0000"]);
}

#[test]
fn diligent_negative_intensity() {
    let (dir, cap) = diligent_copy("dl-intensity");
    let text = std::fs::read_to_string(cap.join("light_intensities.txt")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[0] = "1 -1 1".into();
    std::fs::write(cap.join("light_intensities.txt"), lines.join("\n")).unwrap();
    diligent_fit_fails(&dir, &cap, &["light_intensities.txt", "row 1", "> 0"]);
}

#[test]
fn diligent_missing_image() {
    let (dir, cap) = diligent_copy("dl-missing-image");
    std::fs::remove_file(cap.join("041.png")).unwrap();
    diligent_fit_fails(&dir, &cap, &["041.png", "No such file"]);
}

#[test]
fn diligent_empty_filenames() {
    let (dir, cap) = diligent_copy("dl-empty-names");
    std::fs::write(cap.join("filenames.txt"), b"\n\n").unwrap();
    diligent_fit_fails(&dir, &cap, &["filenames.txt", "lists no images"]);
}

// ---------------------------------------------------------------- nothing lost

/// Names in `dir` that look like a writer's temporary file (`*.tmp-<pid>`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

#[test]
fn fit_refuses_to_replace_a_model_without_force() {
    let dir = scratch("keep-model");
    let out = dir.join("m.rsm");
    std::fs::write(&out, b"precious").unwrap();
    let cap = fixture().capture.clone();
    let args = ["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&out)];
    fails_with(&args, &["--out", "m.rsm", "already exists", "--force"]);
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    // With --force the file is replaced whole, and no temporary file is left beside it.
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&out), "--force"]);
    ModelFile::load(&out).expect("the replaced model loads");
    assert!(temporaries(&dir).is_empty(), "left {:?}", temporaries(&dir));
}

#[test]
fn render_refuses_to_replace_either_image_without_force() {
    let dir = scratch("keep-render");
    std::fs::write(dir.join("r.png"), b"precious").unwrap();
    let (model, cap) = (&fixture().model, &fixture().capture);
    let out = dir.join("r.exr");
    fails_with(
        &["render", "--model", s(model), "--capture", s(cap), "--out", s(&out)],
        &["--out", "r.png", "already exists", "--force"],
    );
    assert!(!out.exists(), "render wrote the EXR though it refused the PNG");
    assert_eq!(std::fs::read(dir.join("r.png")).unwrap(), b"precious");
}

#[test]
fn synth_refuses_a_non_empty_folder_without_force() {
    let dir = scratch("keep-synth");
    std::fs::write(dir.join("notes.txt"), b"precious").unwrap();
    fails_with(
        &["synth", "--scene", "s2", "--size", "8", "--out", s(&dir)],
        &["refshare-bad-", "not empty", "--force"],
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

#[test]
fn output_folder_must_exist() {
    let dir = scratch("no-out-folder");
    let out = dir.join("missing").join("m.rsm");
    let cap = fixture().capture.clone();
    fails_with(
        &["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&out)],
        &["--out", "missing", "does not exist"],
    );
}

#[test]
fn killed_fit_leaves_no_model_file() {
    // A fit stopped half-way (Ctrl-C, out of time, the machine going down) must leave nothing
    // where the model should be: the file appears only by the final rename.
    let dir = scratch("killed-fit");
    let cap = dir.join("s2");
    ok(&["synth", "--scene", "s2", "--size", "48", "--lights", "8", "--test-lights", "1", "--out", s(&cap)]);
    let out = dir.join("m.rsm");
    let mut child = Command::new(env!("CARGO_BIN_EXE_refshare"))
        .args(["fit", "--capture", s(&cap), "--model", "spatial", "--centres", "4000", "--out", s(&out)])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    let finished_early = child.try_wait().unwrap().is_some();
    let _ = child.kill();
    let _ = child.wait();
    assert!(!finished_early, "the fit finished in 0.4 s: make it larger so that it can be interrupted");
    assert!(!out.exists(), "an interrupted fit left {}", out.display());
    assert!(temporaries(&dir).is_empty(), "left {:?}", temporaries(&dir));
}

// ---------------------------------------------------------------- limits

#[test]
fn fit_too_large_for_memory_is_refused_naming_centres() {
    // REFSHARE_MAX_MEMORY stands in for a small machine: 1 MiB cannot hold the dense system of
    // the fixture's ~600 samples as centres (6 bytes per centre², ~2 MB).
    let dir = scratch("memory");
    let out = dir.join("m.rsm");
    let cap = fixture().capture.clone();
    let args = ["fit", "--capture", s(&cap), "--model", "spatial", "--centres", "5000", "--out", s(&out)];
    fails_with_env(
        &args,
        &[("REFSHARE_MAX_MEMORY", "1M")],
        &["--centres", "need about", "1.0 MiB of memory available", "centres fit, or use fewer input images"],
    );
    assert!(!out.exists());
    fails_with_env(&args, &[("REFSHARE_MAX_MEMORY", "lots")], &["REFSHARE_MAX_MEMORY", "\"lots\""]);
    // The same fit within its means runs, and its report gives the memory estimate.
    let report =
        ok(&["fit", "--capture", s(&cap), "--model", "spatial", "--centres", "30", "--out", s(&out)]);
    assert!(report.contains("memory estimate"), "{report}");
}
