//! Round trips and bad-input tests of the manifest reader and writer.

use super::*;
use crate::test_support::{scratch, sphere_capture, Scratch};

const LIGHTS: [[f64; 3]; 3] = [[0.0, 0.0, 1.0], [0.5, 0.3, 0.8], [-0.4, 0.6, 0.7]];

fn written(name: &str) -> (Scratch, Capture) {
    let dir = scratch(name);
    let cap = sphere_capture(12, 10, &LIGHTS);
    write(&cap, &dir, serde_json::json!({"scene": "test", "seed": 7})).unwrap();
    (dir, cap)
}

fn edit_manifest(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = dir.join(MANIFEST_NAME);
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

fn read_err(dir: &Path) -> String {
    read(dir).expect_err("the reader must reject this capture").to_string()
}

#[test]
fn write_then_read_gives_the_same_capture() {
    let (dir, mut cap) = written("roundtrip");
    cap.images[1].saturation = Some([0.9, 0.8, 0.7]);
    write(&cap, &dir, serde_json::Value::Null).unwrap();
    let back = read(&dir).unwrap();
    assert_eq!(back.camera, cap.camera);
    assert_eq!(back.geometry, cap.geometry, "geometry is bit-exact");
    assert_eq!(back.images.len(), cap.images.len());
    for (a, b) in back.images.iter().zip(&cap.images) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.role, b.role);
        assert_eq!(a.light, b.light, "lights are exact (JSON keeps f64/f32 round-trip digits)");
        assert_eq!(a.pixels, b.pixels, "pixels are exact (f32 EXR)");
        assert_eq!(a.saturation, b.saturation);
        assert_eq!(a.path, dir.join(&a.name));
    }
    assert!(dir.join("preview").join("img-00.png").is_file());
    assert!(dir.join("preview").join("normal.png").is_file());
}

#[test]
fn cross_polarized_exposures_round_trip_and_bad_ones_are_named() {
    let (dir, mut cap) = written("cross");
    for (i, im) in cap.images.iter_mut().enumerate() {
        im.cross_polarized = Some(im.pixels.iter().map(|p| p.map(|c| c * (0.3 + 0.1 * i as f32))).collect());
    }
    write(&cap, &dir, serde_json::Value::Null).unwrap();
    assert!(dir.join("img-01.cross.exr").is_file());
    let back = read(&dir).unwrap();
    for (a, b) in back.images.iter().zip(&cap.images) {
        assert_eq!(a.cross_polarized, b.cross_polarized, "{}", a.name);
    }
    // A cross file of another size, and one that is missing, are errors naming the file.
    let (w, h) = (cap.width(), cap.height());
    image_io::write_exr(&dir.join("img-01.cross.exr"), w + 1, h, &vec![[0.1; 3]; (w + 1) * h]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("img-01.cross.exr"), "{msg}");
    std::fs::remove_file(dir.join("img-01.cross.exr")).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("img-01.cross.exr"), "{msg}");
    // Negative light through a polariser is not a measurement.
    cap.images[2].cross_polarized.as_mut().unwrap()[0] = [-1.0, 0.0, 0.0];
    let msg = write(&cap, &dir, serde_json::Value::Null).unwrap_err().to_string();
    assert!(msg.contains("cross-polarized") && msg.contains("negative"), "{msg}");
}

#[test]
fn provenance_is_kept() {
    let (dir, _) = written("provenance");
    assert_eq!(read_provenance(&dir).unwrap(), serde_json::json!({"scene": "test", "seed": 7}));
}

#[test]
fn non_exr_names_are_stored_as_exr() {
    let dir = scratch("names");
    let mut cap = sphere_capture(6, 6, &LIGHTS[..1]);
    cap.images[0].name = "photo.png".into();
    write(&cap, &dir, serde_json::Value::Null).unwrap();
    assert_eq!(read(&dir).unwrap().images[0].name, "photo.exr");
    cap.images[0].name = "../escape.exr".into();
    let msg = write(&cap, &dir, serde_json::Value::Null).unwrap_err().to_string();
    assert!(msg.contains("escape") && msg.contains("plain file name"), "{msg}");
}

#[test]
fn generic_route_png_images_png16_normals_defaults() {
    // A user's capture: 16-bit PNG photographs, a 16-bit PNG normal map, no position/surface files.
    let (dir, cap) = written("generic");
    let (w, h) = (cap.width(), cap.height());
    let encoded: Vec<[f32; 3]> = cap.geometry.normal.iter().map(|n| n.map(|c| (c + 1.0) / 2.0)).collect();
    image_io::write_png16_linear(&dir.join("normals.png"), w, h, &encoded).unwrap();
    image_io::write_png16_linear(&dir.join("p0.png"), w, h, &cap.images[0].pixels).unwrap();
    edit_manifest(&dir, |v| {
        v["geometry"] = serde_json::json!({"normal": "normals.png", "mask": "mask.png"});
        v.as_object_mut().unwrap().remove("width");
        v["images"] = serde_json::json!([{
            "file": "p0.png", "light": {"type": "directional", "direction": [0.0, 0.0, 1.0]},
            "intensity": [1.0, 1.0, 1.0]
        }]);
    });
    let back = read(&dir).unwrap();
    assert_eq!(back.geometry.surface, Geometry::image_plane_surface(w, h));
    assert_eq!(back.geometry.position, Geometry::image_plane_position(w, h));
    assert_eq!(back.images[0].role, ImageRole::Unmarked);
    assert_eq!(back.images[0].saturation, Some([0.995; 3]), "16-bit images clip at 99.5 % of full scale");
    for (a, b) in back.geometry.normal.iter().flatten().zip(cap.geometry.normal.iter().flatten()) {
        assert!((a - b).abs() <= 1.0 / 65535.0 + 1e-6);
    }
    for (a, b) in back.images[0].pixels.iter().flatten().zip(cap.images[0].pixels.iter().flatten()) {
        assert!((a - b).abs() <= 0.5 / 65535.0 + 1e-7);
    }
}

#[test]
fn srgb_encoding_is_applied_to_png_inputs() {
    let (dir, cap) = written("srgb");
    let (w, h) = (cap.width(), cap.height());
    let enc: Vec<[f32; 3]> = cap.images[0].pixels.iter().map(|p| p.map(image_io::linear_to_srgb)).collect();
    image_io::write_png16_linear(&dir.join("s.png"), w, h, &enc).unwrap();
    edit_manifest(&dir, |v| {
        v["encoding"] = "srgb".into();
        v["images"][0]["file"] = "s.png".into();
    });
    let back = read(&dir).unwrap();
    for (a, b) in back.images[0].pixels.iter().flatten().zip(cap.images[0].pixels.iter().flatten()) {
        assert!((a - b).abs() < 1e-3, "{a} vs {b}");
    }
}

#[test]
fn missing_image_file_is_named() {
    let (dir, _) = written("missing");
    std::fs::remove_file(dir.join("img-01.exr")).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("img-01.exr"), "{msg}");
}

#[test]
fn missing_manifest_is_named() {
    let dir = scratch("nomanifest");
    let msg = read_err(&dir);
    assert!(msg.contains("capture.json"), "{msg}");
}

#[test]
fn unreadable_json_reports_line_and_column() {
    let (dir, _) = written("badjson");
    std::fs::write(dir.join(MANIFEST_NAME), "{\n  \"format\": \"refshare-capture\",\n  oops\n}").unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("capture.json") && msg.contains("line 3"), "{msg}");
}

#[test]
fn misspelt_field_is_reported() {
    let (dir, _) = written("typo");
    edit_manifest(&dir, |v| v["images"][0]["intensty"] = serde_json::json!([1, 1, 1]));
    let msg = read_err(&dir);
    assert!(msg.contains("capture.json") && msg.contains("intensty"), "{msg}");
}

#[test]
fn wrong_format_or_version_is_rejected() {
    let (dir, _) = written("version");
    edit_manifest(&dir, |v| v["version"] = 2.into());
    let msg = read_err(&dir);
    assert!(msg.contains("version") && msg.contains('2'), "{msg}");
    edit_manifest(&dir, |v| {
        v["version"] = 1.into();
        v["format"] = "something-else".into();
    });
    assert!(read_err(&dir).contains("something-else"));
}

#[test]
fn wrong_image_size_names_the_image() {
    let (dir, _) = written("size");
    image_io::write_exr(&dir.join("img-02.exr"), 5, 5, &[[0.1; 3]; 25]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("img-02.exr") && msg.contains("5x5") && msg.contains("12x10"), "{msg}");
}

#[test]
fn mask_size_mismatch_names_the_mask() {
    let (dir, _) = written("masksize");
    image_io::write_mask_png(&dir.join("mask.png"), 3, 3, &[true; 9]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("mask.png") && msg.contains("3x3"), "{msg}");
}

#[test]
fn nan_pixel_names_the_image_and_pixel() {
    let (dir, mut cap) = written("nan");
    cap.images[1].pixels[13] = [0.1, f32::NAN, 0.1];
    image_io::write_exr(&dir.join("img-01.exr"), 12, 10, &cap.images[1].pixels).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("img-01.exr") && msg.contains("non-finite") && msg.contains("row 1"), "{msg}");
    cap.images[1].pixels[13] = [f32::INFINITY, 0.1, 0.1];
    image_io::write_exr(&dir.join("img-01.exr"), 12, 10, &cap.images[1].pixels).unwrap();
    assert!(read_err(&dir).contains("non-finite"));
}

#[test]
fn zero_length_normal_names_the_normal_map() {
    let (dir, mut cap) = written("zeronormal");
    let inside = cap.geometry.mask.iter().position(|&m| m).unwrap();
    cap.geometry.normal[inside] = [0.0; 3];
    image_io::write_exr(&dir.join("normal.exr"), 12, 10, &cap.geometry.normal).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("normal.exr") && msg.contains("length 0.0000"), "{msg}");
}

#[test]
fn empty_mask_names_the_mask() {
    let (dir, _) = written("emptymask");
    image_io::write_mask_png(&dir.join("mask.png"), 12, 10, &[false; 120]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("mask.png") && msg.contains("empty"), "{msg}");
}

#[test]
fn zero_and_non_unit_lights_are_rejected() {
    let (dir, _) = written("lights");
    edit_manifest(&dir, |v| v["images"][1]["light"]["direction"] = serde_json::json!([0.0, 0.0, 0.0]));
    let msg = read_err(&dir);
    assert!(msg.contains("img-01.exr") && msg.contains("length 0.0000"), "{msg}");
    edit_manifest(&dir, |v| v["images"][1]["light"]["direction"] = serde_json::json!([0.0, 0.0, 1.01]));
    let msg = read_err(&dir);
    assert!(msg.contains("img-01.exr") && msg.contains("unit length"), "{msg}");
}

#[test]
fn non_positive_intensity_is_rejected() {
    let (dir, _) = written("intensity");
    edit_manifest(&dir, |v| v["images"][2]["intensity"] = serde_json::json!([1.0, 0.0, 1.0]));
    let msg = read_err(&dir);
    assert!(msg.contains("img-02.exr") && msg.contains("intensity"), "{msg}");
    edit_manifest(&dir, |v| v["images"][2]["intensity"] = serde_json::json!([1.0, -1.0, 1.0]));
    assert!(read_err(&dir).contains("intensity"));
}

#[test]
fn all_dark_image_is_rejected() {
    let (dir, _) = written("dark");
    image_io::write_exr(&dir.join("img-00.exr"), 12, 10, &[[0.0; 3]; 120]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("img-00.exr") && msg.contains("all dark"), "{msg}");
}

#[test]
fn all_dark_test_image_is_a_valid_measurement() {
    let (dir, cap) = written("dark-test");
    assert_eq!(cap.images[1].role, crate::ImageRole::Test);
    image_io::write_exr(&dir.join("img-01.exr"), 12, 10, &[[0.0; 3]; 120]).unwrap();
    let back = read(&dir).expect("a dark test image is accepted");
    assert!(back.images[1].pixels.iter().all(|p| *p == [0.0; 3]));
    let e = crate::checks::check_input_usable(&back, 1).unwrap_err().to_string();
    assert!(e.contains("img-01.exr") && e.contains("all dark"), "{e}");
}

#[test]
fn all_saturated_image_is_rejected() {
    let (dir, _) = written("saturated");
    edit_manifest(&dir, |v| v["images"][0]["saturation"] = 0.0.into());
    let msg = read_err(&dir);
    assert!(msg.contains("img-00.exr") && msg.contains("saturated"), "{msg}");
    // The same level on a bright image leaves unsaturated pixels: accepted.
    edit_manifest(&dir, |v| v["images"][0]["saturation"] = 0.5.into());
    assert_eq!(read(&dir).unwrap().images[0].saturation, Some([0.5; 3]));
}

#[test]
fn light_below_every_normal_is_rejected() {
    let (dir, _) = written("horizon");
    let below = serde_json::json!([0.0, 0.0, -1.0]);
    // A test image under such a light is a valid (black) measurement; an input is not.
    edit_manifest(&dir, |v| v["images"][1]["light"]["direction"] = below.clone());
    read(&dir).expect("an unlit test image is accepted");
    edit_manifest(&dir, |v| v["images"][0]["light"]["direction"] = below.clone());
    let msg = read_err(&dir);
    assert!(msg.contains("img-00.exr") && msg.contains("below the horizon"), "{msg}");
}

#[test]
fn point_lights_need_a_position_map() {
    let (dir, _) = written("point");
    edit_manifest(&dir, |v| {
        v["geometry"].as_object_mut().unwrap().remove("position");
        v["images"][0]["light"] = serde_json::json!({"type": "point", "position": [0.0, 0.0, 5.0]});
    });
    let msg = read_err(&dir);
    assert!(msg.contains("geometry.position"), "{msg}");
}

#[test]
fn position_and_surface_maps_of_the_wrong_size_are_named() {
    let (dir, _) = written("geomsize");
    image_io::write_exr(&dir.join("surface.exr"), 4, 4, &[[0.5; 3]; 16]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("surface.exr") && msg.contains("4x4"), "{msg}");
    image_io::write_exr(&dir.join("position.exr"), 4, 4, &[[0.5; 3]; 16]).unwrap();
    let msg = read_err(&dir);
    assert!(msg.contains("position.exr") && msg.contains("4x4"), "{msg}");
}

#[test]
fn declared_size_must_match_the_normal_map() {
    let (dir, _) = written("declared");
    edit_manifest(&dir, |v| v["height"] = 11.into());
    let msg = read_err(&dir);
    assert!(msg.contains("capture.json") && msg.contains("height") && msg.contains("11"), "{msg}");
}

/// A `.npy` file of `shape` holding `values` (f4) in the given order.
fn npy_bytes(shape: (usize, usize, usize), fortran: bool, values: &[f32]) -> Vec<u8> {
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    let (h, w, c) = shape;
    let order = if fortran { "True" } else { "False" };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': {order}, 'shape': ({h}, {w}, {c}), }}");
    let pad = (64 - (10 + header.len() + 1) % 64) % 64; // magic + version + length + '\n'
    header.push_str(&" ".repeat(pad));
    header.push('\n');
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    for v in values {
        bytes.extend(v.to_le_bytes());
    }
    bytes
}

#[test]
fn npy_normal_map_is_accepted_through_the_manifest_in_either_order() {
    let (dir, cap) = written("npy");
    let (h, w) = (10, 12);
    let c_order: Vec<f32> = cap.geometry.normal.iter().flatten().copied().collect();
    std::fs::write(dir.join("normals.npy"), npy_bytes((h, w, 3), false, &c_order)).unwrap();
    edit_manifest(&dir, |v| v["geometry"]["normal"] = "normals.npy".into());
    assert_eq!(read(&dir).unwrap().geometry.normal, cap.geometry.normal);
    // Fortran order (numpy's `np.asfortranarray`, MATLAB exports): (i, j, k) at i + H·(j + W·k).
    let mut f_order = vec![0.0f32; h * w * 3];
    for (p, n) in cap.geometry.normal.iter().enumerate() {
        for (k, &c) in n.iter().enumerate() {
            f_order[p / w + h * (p % w + w * k)] = c;
        }
    }
    std::fs::write(dir.join("normals.npy"), npy_bytes((h, w, 3), true, &f_order)).unwrap();
    assert_eq!(read(&dir).unwrap().geometry.normal, cap.geometry.normal);
}

#[test]
fn mat_normal_map_is_accepted_through_the_manifest() {
    // The vendored mini ball, rewritten as a manifest whose normal map is its own Normal_gt.mat.
    let mini = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/diligent-ball-mini");
    let ball = crate::diligent::read(&mini).unwrap();
    let dir = scratch("mat");
    write(&ball, &dir, serde_json::Value::Null).unwrap();
    std::fs::copy(mini.join("Normal_gt.mat"), dir.join("normals.mat")).unwrap();
    edit_manifest(&dir, |v| v["geometry"]["normal"] = "normals.mat".into());
    let back = read(&dir).unwrap();
    assert_eq!(back.geometry.normal, ball.geometry.normal);
}
