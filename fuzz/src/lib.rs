//! Fuzz harnesses for the readers of files refshare gets from other people.
//!
//! Each harness takes arbitrary bytes, feeds them to one reader, and panics only on a real bug:
//! a reader must answer every input with `Ok` or a `refshare_core::Error`, never a panic, an
//! overflow or an endless loop. The same functions back the libFuzzer targets in
//! `fuzz_targets/` (`cargo fuzz run <name>`) and the deterministic fallback driver
//! `src/bin/mutate.rs`, so a crash found by one reproduces in the other.
//!
//! - [`model_file`]: `ModelFile::from_bytes`, then the registry's rebuild of the model, an
//!   evaluation at fixed shading points, and a write/read round trip that must be stable.
//! - [`manifest`]: `capture.json` of a capture directory whose other files are a fixed, valid
//!   4×4 capture; the whole `manifest::read` (parsing, geometry, images, validation, checks).
//! - [`normal_mat`]: `diligent::read_normal_mat` on a MATLAB file.
//! - [`image`]: `image_io::read_image` / `read_normal_map` on an EXR, PNG, JPEG, TIFF, TGA or `.npy` file
//!   (the first byte picks the format, the rest is the file).
//! - [`mesh_obj`], [`mesh_ply`]: the mesh parsers and `Mesh::validate`, then a BVH and one ray.
//! - [`lights_table`]: the lights-table parser and the pairing of its rows with photos.
//! - [`calibration_ball`]: a ball's disc from a mask, its highlight, the light and its intensity.

use refshare::model_file::ModelFile;
use refshare::registry;
use refshare::{Reflectance, ShadingPoint};
use refshare_capture::types::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light};
use refshare_capture::{image_io, manifest, Encoding};
use refshare_core::Vec3;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A folder private to this process for the files the harnesses must write (readers take paths).
fn scratch_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("refshare-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder for the fuzz harness");
        dir
    })
}

/// Shading points that exercise every region of the models' domains: head-on, grazing, below
/// the horizon, and surface coordinates at and beyond the corners.
fn probe_points() -> Vec<ShadingPoint> {
    let dirs = [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.6, 0.0, 0.8),
        Vec3::new(-0.28, 0.96, 0.0),
        Vec3::new(0.0, 0.6, -0.8),
    ];
    let xys = [[0.0, 0.0], [0.5, 0.25], [1.0, 1.0], [-3.0, 7.0]];
    let mut out = Vec::new();
    for (i, &l) in dirs.iter().enumerate() {
        for (j, &v) in dirs.iter().enumerate() {
            out.push(ShadingPoint { xy: xys[(i + j) % xys.len()], n: Vec3::Z, l, v });
        }
    }
    out
}

/// Model files: parse, rebuild, evaluate, and check that write → read → write is stable.
pub fn model_file(data: &[u8]) {
    let path = Path::new("fuzz-input.rsm");
    let Ok(file) = ModelFile::from_bytes(data, path) else { return };
    // A file we accepted must write back, and its bytes must read as the same file again.
    let bytes = file.to_bytes().expect("a parsed model file serializes");
    let again = ModelFile::from_bytes(&bytes, path).expect("our own bytes parse");
    assert_eq!(again.to_bytes().expect("serializes twice"), bytes, "model file round trip is not stable");
    let Ok(model) = registry::model_from_file(&file) else { return };
    let points = probe_points();
    let mut out = vec![[0.0f32; 3]; points.len()];
    model.eval_batch(&points, &mut out);
    let _ = model.name();
    // The rebuilt model writes a file that loads again.
    let rewritten = model.to_file().to_bytes().expect("a loaded model serializes");
    let reread = ModelFile::from_bytes(&rewritten, path).expect("a rebuilt model's file parses");
    registry::model_from_file(&reread).expect("a rebuilt model's file rebuilds");
}

/// The fixed 4×4 capture around the fuzzed manifest: geometry and two images, valid as written.
fn manifest_fixture() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch_dir().join("capture");
        let (w, h) = (4, 4);
        let normal: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let x = (i % w) as f64 / w as f64 - 0.4;
                Vec3::new(x, 0.0, 1.0).normalize().to_f32()
            })
            .collect();
        let geometry = Geometry {
            width: w,
            height: h,
            mask: (0..w * h).map(|i| i != 0).collect(),
            normal,
            position: Geometry::image_plane_position(w, h),
            surface: Geometry::image_plane_surface(w, h),
        };
        let image = |name: &str, role, d: Vec3| CaptureImage {
            name: name.to_string(),
            path: PathBuf::new(),
            role,
            light: Light::directional(d.normalize(), [1.0, 0.9, 0.8]),
            pixels: (0..w * h).map(|i| [0.1 + 0.02 * i as f32, 0.2, 0.3]).collect(),
            saturation: None,
            cross_polarized: None,
        };
        let capture = Capture {
            source: dir.clone(),
            camera: Camera::CANONICAL,
            geometry,
            images: vec![
                image("a.exr", ImageRole::Input, Vec3::new(0.0, 0.0, 1.0)),
                image("b.exr", ImageRole::Test, Vec3::new(0.5, 0.2, 0.8)),
            ],
            notes: Vec::new(),
        };
        manifest::write(&capture, &dir, serde_json::json!({"scene": "fuzz"})).expect("fixture capture");
        dir
    })
}

/// The `capture.json` that [`manifest_fixture`] writes (a seed for the manifest corpus).
pub fn manifest_seed() -> Vec<u8> {
    std::fs::read(manifest_fixture().join(manifest::MANIFEST_NAME)).expect("fixture manifest")
}

/// Capture manifests: the fuzzed bytes become `capture.json` beside a valid set of images.
pub fn manifest(data: &[u8]) {
    // Keep the reader inside the fixture folder: a manifest may name any path, and a device such
    // as /dev/zero would make the harness read forever (a property of the input, not a bug).
    if data.iter().any(|&b| b == b'/' || b == b'\\') {
        return;
    }
    let dir = manifest_fixture();
    std::fs::write(dir.join(manifest::MANIFEST_NAME), data).expect("write the fuzzed manifest");
    let _ = manifest::read(dir);
}

/// MATLAB files as DiLiGenT's `Normal_gt.mat`.
pub fn normal_mat(data: &[u8]) {
    let path = scratch_dir().join("Normal_gt.mat");
    std::fs::write(&path, data).expect("write the fuzzed .mat");
    if let Ok((w, h, normals)) = refshare_capture::diligent::read_normal_mat(&path) {
        assert_eq!(normals.len(), w * h, "normal count matches the reported size");
    }
}

/// A mesh the parsers accepted and validation passed must have every index in range and finite
/// vertices; building its BVH and casting a ray must not panic.
fn check_mesh(parsed: refshare_core::Result<refshare_capture::Mesh>) {
    let Ok(mut mesh) = parsed else { return };
    if mesh.validate().is_err() {
        return;
    }
    let n = mesh.positions.len();
    assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < n), "indices in range");
    assert!(mesh.positions.iter().all(|p| p.is_finite()), "finite vertices");
    if mesh.triangles.len() <= 10_000 {
        let bvh = refshare_capture::MeshBvh::new(&mesh);
        let (lo, hi) = mesh.bounds();
        let centre = (lo + hi) * 0.5;
        let _ = bvh.intersect(&mesh, centre + Vec3::Z * 10.0, -Vec3::Z, f64::INFINITY);
    }
}

/// OBJ text: `mesh::parse_obj` (tobj) and `Mesh::validate`.
pub fn mesh_obj(data: &[u8]) {
    check_mesh(refshare_capture::mesh::parse_obj(data, Path::new("fuzz.obj")));
}

/// PLY, ASCII or binary: `mesh::parse_ply` (ply-rs-bw) and `Mesh::validate`.
pub fn mesh_ply(data: &[u8]) {
    check_mesh(refshare_capture::mesh::parse_ply(data, Path::new("fuzz.ply")));
}

/// Image files: the first byte picks the reader and extension, the rest is the file.
pub fn image(data: &[u8]) {
    let Some((&selector, body)) = data.split_first() else { return };
    // Bit 0x40 picks the camera formats, so the older seeds keep their extensions.
    let ext = if selector & 0x40 != 0 {
        ["jpg", "tiff"][selector as usize % 2]
    } else {
        ["exr", "png", "tga", "npy"][selector as usize % 4]
    };
    let path = scratch_dir().join(format!("image.{ext}"));
    std::fs::write(&path, body).expect("write the fuzzed image");
    if ext == "npy" || selector & 0x80 != 0 {
        if let Ok((w, h, normals)) = image_io::read_normal_map(&path) {
            assert_eq!(normals.len(), w * h, "normal count matches the reported size");
        }
    } else if let Ok(img) = image_io::read_image(&path, Encoding::Srgb) {
        assert_eq!(img.pixels.len(), img.width * img.height, "pixel count matches the reported size");
    }
}

/// Lights tables (`capture new --photos`, `calibrate`): `photos::parse_lights_table`, then the
/// pairing of its rows with a fixed folder listing by number or order.
pub fn lights_table(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(rows) = refshare_capture::photos::parse_lights_table(text, Path::new("lights.txt")) else { return };
    for r in &rows {
        assert!((r.direction.length() - 1.0).abs() < 1e-9, "directions come back unit length");
        assert!(r.intensity.iter().all(|&c| c > 0.0 && c.is_finite()), "intensities positive");
    }
    let names: Vec<String> = rows.iter().map(|r| r.file.clone()).collect();
    let photos: Vec<String> = (0..rows.len()).map(|k| format!("obj.{k}.png")).collect();
    if let Ok((pairs, _)) = refshare_capture::pairing::pair(&names, &photos, "lights.txt") {
        let mut seen = pairs.clone();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), pairs.len(), "pairing is one to one");
    }
}

/// A calibration ball: the bytes become a small grey mask and photo (first two bytes: width and
/// height, at most 48); `Disc::fit`, then the highlight and the light.
pub fn calibration_ball(data: &[u8]) {
    use refshare_photometry::calibrate::{calibrate_intensities, calibrate_lights, SphereFrames};
    let [w, h, rest @ ..] = data else { return };
    let (w, h) = (1 + *w as usize % 48, 1 + *h as usize % 48);
    let n = w * h;
    if rest.len() < 2 * n {
        return;
    }
    let coverage: Vec<f32> = rest[..n].iter().map(|&b| b as f32 / 255.0).collect();
    let Ok(disc) = refshare_photometry::Disc::fit(&coverage, w, h, Path::new("mask.png")) else { return };
    let pixels: Vec<[f32; 3]> = rest[n..2 * n].iter().map(|&b| [b as f32 / 255.0; 3]).collect();
    let photo = image_io::RgbImage { width: w, height: h, pixels, bit_depth: refshare_capture::BitDepth::U8 };
    let ball = SphereFrames {
        dir: PathBuf::from("ball"),
        mask: PathBuf::from("mask.png"),
        disc,
        frames: vec![(PathBuf::from("ball.0.png"), photo)],
    };
    let projection = refshare_photometry::Projection::Orthographic;
    if let Ok(lights) = calibrate_lights(&ball, projection) {
        assert!((lights[0].direction.length() - 1.0).abs() < 1e-6, "a unit light");
        if let Ok(fits) = calibrate_intensities(&ball, &[lights[0].direction], projection) {
            assert!(fits[0].intensity.iter().all(|c| c.is_finite()), "finite intensities");
        }
    }
}

/// A harness: feeds one input to one reader, panics only on a bug.
pub type Harness = fn(&[u8]);

/// The harnesses by name, for drivers.
pub const TARGETS: [(&str, Harness); 8] = [
    ("model_file", model_file),
    ("manifest", manifest),
    ("normal_mat", normal_mat),
    ("image", image),
    ("mesh_obj", mesh_obj),
    ("mesh_ply", mesh_ply),
    ("lights_table", lights_table),
    ("calibration_ball", calibration_ball),
];
