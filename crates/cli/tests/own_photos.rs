//! One's own photographs end to end, through the binary: lights calibrated from a mirror ball,
//! intensities from a matte ball, normals by photometric stereo, a capture that fits. The photos
//! are rendered here (16-bit linear PNG, supersampled spheres) from lights the commands are not
//! told.

mod common;
use common::{fails, ok, s, scratch};
use refshare::capture::image_io::{write_mask_png, write_png16_linear};
use refshare::capture::load_capture;
use refshare_core::Vec3;
use std::path::Path;

const W: usize = 200;
const H: usize = 160;

fn lights() -> Vec<(Vec3, f64)> {
    [
        ((0.3, 0.4, 0.87), 1.0),
        ((-0.5, 0.1, 0.86), 0.8),
        ((0.05, -0.6, 0.8), 1.3),
        ((0.1, 0.1, 1.0), 0.9),
        ((0.6, -0.3, 0.74), 1.1),
    ]
    .iter()
    .map(|&((x, y, z), e)| (Vec3::new(x, y, z).normalize(), e))
    .collect()
}

/// Render a sphere of radius `r` px centred at `(cx, cy)`, 4×4 supersampled; `shade(n)` is the
/// radiance at normal `n` (orthographic camera on +z); the background is `background`.
fn sphere(cx: f64, cy: f64, r: f64, background: f32, shade: impl Fn(Vec3) -> f64) -> Vec<[f32; 3]> {
    (0..W * H)
        .map(|i| {
            let (c, row) = ((i % W) as f64, (i / W) as f64);
            let mut sum = 0.0;
            for k in 0..16 {
                let (x, y) = (c + ((k % 4) as f64 + 0.5) / 4.0, row + ((k / 4) as f64 + 0.5) / 4.0);
                let (nx, ny) = ((x - cx) / r, -(y - cy) / r);
                let nz2 = 1.0 - nx * nx - ny * ny;
                sum += if nz2 > 0.0 { shade(Vec3::new(nx, ny, nz2.sqrt())) } else { background as f64 };
            }
            [(sum / 16.0).min(1.0) as f32; 3]
        })
        .collect()
}

fn disc_mask(cx: f64, cy: f64, r: f64) -> Vec<bool> {
    (0..W * H)
        .map(|i| ((i % W) as f64 + 0.5 - cx).powi(2) + ((i / W) as f64 + 0.5 - cy).powi(2) <= r * r)
        .collect()
}

/// The true normals of the object sphere of [`photograph`].
fn object_normals() -> Vec<[f32; 3]> {
    (0..W * H)
        .map(|i| {
            let (nx, ny) = (((i % W) as f64 + 0.5 - 99.0) / 60.0, -((i / W) as f64 + 0.5 - 80.0) / 60.0);
            let nz = (1.0 - nx * nx - ny * ny).max(0.0).sqrt();
            [nx as f32, ny as f32, nz as f32]
        })
        .collect()
}

/// `capture new` on the object's photos of [`photograph`], lights from both balls, normals by
/// robust photometric stereo on 4 inputs (no choice by folds), with `extra` flags, into `out`.
fn from_balls(dir: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let (obj, chrome, gray) = (dir.join("obj"), dir.join("chrome"), dir.join("gray"));
    let mut args: Vec<String> = ["capture", "new", "--photos", s(&obj), "--mirror-ball", s(&chrome)]
        .into_iter()
        .chain(["--matte-ball", s(&gray), "--normals", "ps", "--k", "4", "--out", s(out)])
        .chain(ROBUST_ONLY)
        .map(String::from)
        .collect();
    args.extend(extra.iter().map(|a| a.to_string()));
    args
}

/// Robust photometric stereo, no choice of normals by folds.
const ROBUST_ONLY: [&str; 4] = ["--normals-method", "robust", "--refine-normals", "off"];

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

/// Mirror ball, matte ball and a glossy object sphere under [`lights`], in three folders.
fn photograph(dir: &Path) {
    let lamp = 3.0f64.to_radians().cos();
    for (folder, (cx, cy, r)) in
        [("chrome", (97.3, 81.2, 70.4)), ("gray", (103.0, 77.5, 66.0)), ("obj", (99.0, 80.0, 60.0))]
    {
        let d = dir.join(folder);
        std::fs::create_dir_all(&d).unwrap();
        write_mask_png(&d.join(format!("{folder}.mask.png")), W, H, &disc_mask(cx, cy, r)).unwrap();
        for (k, &(l, e)) in lights().iter().enumerate() {
            let px = match folder {
                "chrome" => sphere(cx, cy, r, 0.01, |n| {
                    let refl = n * (2.0 * n.z) - Vec3::Z;
                    if refl.dot(l) >= lamp {
                        50.0
                    } else {
                        0.02
                    }
                }),
                "gray" => sphere(cx, cy, r, 0.0, |n| 0.5 * e * n.dot(l).max(0.0)),
                _ => sphere(cx, cy, r, 0.0, |n| {
                    let half = (l + Vec3::Z).normalize();
                    e * (0.4 * n.dot(l).max(0.0)
                        + 0.5 * n.dot(half).max(0.0).powi(40) * f64::from(n.dot(l) > 0.0))
                }),
            };
            write_png16_linear(&d.join(format!("{folder}.{k}.png")), W, H, &px).unwrap();
        }
    }
}

#[test]
fn photos_with_two_balls_become_a_capture_with_calibrated_lights_and_normals() {
    let dir = scratch("own-photos");
    photograph(&dir);
    let table = dir.join("lights.txt");
    let o = ok(&["calibrate", "lights", "--mirror-ball", s(&dir.join("chrome")), "--out", s(&table)]);
    assert!(o.contains("wrote") && o.contains("5 lights"), "{o}");
    let o = ok(&[
        "calibrate",
        "intensities",
        "--matte-ball",
        s(&dir.join("gray")),
        "--lights",
        s(&table),
        "--out",
        s(&table),
        "--force",
    ]);
    assert!(o.contains("5 lights"), "{o}");
    let rows = refshare::capture::photos::read_lights_table(&table).unwrap();
    let mean_e = lights().iter().map(|l| l.1).sum::<f64>() / 5.0;
    for (row, (l, e)) in rows.iter().zip(lights()) {
        let angle = row.direction.dot(l).clamp(-1.0, 1.0).acos().to_degrees();
        eprintln!("{}: {angle:.3}° off, intensity {:.4} vs {:.4}", row.file, row.intensity[0], e / mean_e);
        assert!(angle < 0.3, "{}: {angle:.3}° off", row.file);
        let rel = row.intensity[0] as f64 / (e / mean_e) - 1.0;
        assert!(rel.abs() < 0.01, "{}: intensity {:?} vs {}", row.file, row.intensity, e / mean_e);
    }
    // The table names the mirror frames; `capture new` pairs its rows with the object's photos by
    // number, and photometric stereo on the 4 inputs gives the normals.
    let cap = dir.join("capture");
    let o = ok(&[
        "capture",
        "new",
        "--photos",
        s(&dir.join("obj")),
        "--lights",
        s(&table),
        "--normals",
        "ps",
        "--k",
        "4",
        "--out",
        s(&cap),
        ROBUST_ONLY[0],
        ROBUST_ONLY[1],
        ROBUST_ONLY[2],
        ROBUST_ONLY[3],
    ]);
    assert!(o.contains("4 input, 1 test"), "{o}");
    let c = load_capture(&cap).unwrap();
    let truth = object_normals();
    use refshare_photometry::stereo::{angular_error, photometric_stereo, StereoMethod, StereoSettings};
    let (mean, _) = angular_error(&c.geometry.normal, &truth, &c.geometry.mask).unwrap();
    let inputs = c.with_role(refshare::capture::ImageRole::Input);
    let ls = StereoSettings { method: StereoMethod::LeastSquares, ..Default::default() };
    let ls = photometric_stereo(&c, &inputs, &ls).unwrap();
    let (ls_mean, _) = angular_error(&ls.normal, &truth, &c.geometry.mask).unwrap();
    // Four lights leave the rim's shadowed pixels with three values: a few degrees there.
    eprintln!("normals from 4 inputs: robust {mean:.2}°, least squares {ls_mean:.2}°");
    assert!(mean < 4.0 && mean < 0.5 * ls_mean, "robust normals {mean:.2}° off, least squares {ls_mean:.2}°");
    // The same in one command, straight from the balls.
    let o = ok(&strs(&from_balls(&dir, &dir.join("capture2"), &[])));
    assert!(o.contains("4 input, 1 test"), "{o}");
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&dir.join("m.rsm"))]);
    // `refshare normals` on the capture, against its own (photometric-stereo) normals: zero.
    let o = ok(&["normals", "--capture", s(&cap), "--out", s(&dir.join("n.exr"))]);
    assert!(o.contains("mean 0.00°"), "{o}");
    assert!(dir.join("n.png").is_file());
}

#[test]
fn by_default_the_folds_choose_the_normals_from_the_inputs() {
    let dir = scratch("own-photos-choice");
    photograph(&dir);
    let out = dir.join("cap");
    let mut args = from_balls(&dir, &out, &[]);
    args.truncate(args.len() - ROBUST_ONLY.len());
    // By default two candidates (robust, least squares); `--refine-normals auto` adds robust
    // refined. Each scored over 4 folds of 3 training photos; one chosen, and its normals are
    // the capture's.
    let o = ok(&strs(&args));
    assert!(o.contains("normals chosen over 4 folds") && !o.contains("refined"), "{o}");
    args.extend(["--refine-normals".to_string(), "auto".to_string(), "--force".to_string()]);
    let o = ok(&strs(&args));
    assert!(o.contains("normals chosen over 4 folds"), "{o}");
    for label in [
        "photometric stereo (robust)",
        "photometric stereo (least squares)",
        "photometric stereo (robust), refined",
    ] {
        assert!(o.lines().any(|l| l.trim_start().starts_with(label)), "{label} missing:\n{o}");
    }
    assert_eq!(o.matches("<- chosen").count(), 1, "{o}");
    let c = load_capture(&out).unwrap();
    let provenance = std::fs::read_to_string(out.join("capture.json")).unwrap();
    assert!(provenance.contains("normals_choice") && provenance.contains("<- chosen"), "{provenance}");
    use refshare_photometry::stereo::angular_error;
    let (mean, _) = angular_error(&c.geometry.normal, &object_normals(), &c.geometry.mask).unwrap();
    eprintln!("{o}\nchosen normals: mean {mean:.2}° off");
    assert!(mean < 6.0, "chosen normals {mean:.2}° off");
}

#[test]
fn bad_calibration_photos_are_clear_errors() {
    let dir = scratch("bad-balls");
    photograph(&dir);
    // A frame with no highlight: the mirror ball in the dark.
    let dark = sphere(97.3, 81.2, 70.4, 0.01, |_| 0.02);
    write_png16_linear(&dir.join("chrome/chrome.2.png"), W, H, &dark).unwrap();
    let e = fails(&[
        "calibrate",
        "lights",
        "--mirror-ball",
        s(&dir.join("chrome")),
        "--out",
        s(&dir.join("l.txt")),
    ]);
    assert!(e.contains("chrome.2.png") && e.contains("no highlight"), "{e}");
    assert!(!dir.join("l.txt").exists());
    // A mask that is not a disc.
    let square: Vec<bool> =
        (0..W * H).map(|i| (40..140).contains(&(i % W)) && (30..130).contains(&(i / W))).collect();
    write_mask_png(&dir.join("gray/gray.mask.png"), W, H, &square).unwrap();
    std::fs::write(dir.join("l.txt"), "gray.0.png 0 0 1\n").unwrap();
    let e = fails(&[
        "calibrate",
        "intensities",
        "--matte-ball",
        s(&dir.join("gray")),
        "--lights",
        s(&dir.join("l.txt")),
        "--out",
        s(&dir.join("m.txt")),
    ]);
    assert!(e.contains("gray.mask.png") && e.contains("not a disc"), "{e}");
    // No mask at all.
    std::fs::remove_file(dir.join("obj/obj.mask.png")).unwrap();
    let e = fails(&[
        "calibrate",
        "lights",
        "--mirror-ball",
        s(&dir.join("obj")),
        "--out",
        s(&dir.join("l2.txt")),
    ]);
    assert!(e.contains("no mask") && e.contains("--mask"), "{e}");
    // Two masks in the mirror ball's folder: each command names the flag that picks one.
    let chrome = dir.join("chrome");
    std::fs::copy(chrome.join("chrome.mask.png"), chrome.join("other-mask.png")).unwrap();
    let e = fails(&["calibrate", "lights", "--mirror-ball", s(&chrome), "--out", s(&dir.join("l3.txt"))]);
    assert!(e.contains("--mask:") && e.contains("2 files named *mask*"), "{e}");
    let e = fails(&strs(&from_balls(&dir, &dir.join("cap"), &[])));
    assert!(e.contains("--mirror-mask:") && e.contains("2 files named *mask*"), "{e}");
}

#[test]
fn cross_polarized_photos_pair_with_the_photos_and_fit_the_dichromatic_kind() {
    let dir = scratch("own-photos-cross");
    photograph(&dir);
    // The object's diffuse part alone, numbered like the photos but named otherwise.
    let cross = dir.join("obj-cross");
    std::fs::create_dir_all(&cross).unwrap();
    for (k, &(l, e)) in lights().iter().enumerate() {
        let px = sphere(99.0, 80.0, 60.0, 0.0, |n| e * 0.4 * n.dot(l).max(0.0));
        write_png16_linear(&cross.join(format!("diffuse_{k}.png")), W, H, &px).unwrap();
    }
    let out = dir.join("cap");
    let o = ok(&strs(&from_balls(&dir, &out, &["--cross-polarized", s(&cross)])));
    assert!(o.contains("cross-polarized: 5 photos"), "{o}");
    assert!(o.contains("photometric stereo") && o.contains("from 4 cross-polarized exposures"), "{o}");
    let capture = load_capture(&out).unwrap();
    // Photometric stereo on the diffuse-only exposures, against the same on the glossy photos.
    let plain = dir.join("cap-plain");
    ok(&strs(&from_balls(&dir, &plain, &[])));
    use refshare_photometry::stereo::angular_error;
    let error = |c: &refshare::capture::Capture| {
        angular_error(&c.geometry.normal, &object_normals(), &c.geometry.mask).unwrap().0
    };
    let (with_cross, without) = (error(&capture), error(&load_capture(&plain).unwrap()));
    eprintln!("mean normal error: {with_cross:.2}° from the cross exposures, {without:.2}° from the photos");
    assert!(with_cross < without, "{with_cross}° against {without}°");
    let g = &capture.geometry;
    for im in &capture.images {
        let c = im.cross_polarized.as_ref().expect("every image is paired");
        // Divided by the same light intensity as its photo: where the highlight is absent
        // (far from the half vector) the pair agrees; nowhere is the cross brighter.
        let inside = (0..g.len()).filter(|&i| g.mask[i]);
        let (mut agree, mut count) = (0usize, 0usize);
        for i in inside {
            assert!(c[i][0] <= im.pixels[i][0] * 1.001 + 1e-4, "{} pixel {i}", im.name);
            count += 1;
            agree += ((c[i][0] - im.pixels[i][0]).abs() <= 2e-3 * im.pixels[i][0].max(0.05)) as usize;
        }
        assert!(agree * 2 > count, "{}: {agree} of {count} pixels agree", im.name);
    }
    let model = dir.join("m.rsm");
    let o = ok(&["fit", "--capture", s(&out), "--model", "dichromatic", "--out", s(&model)]);
    assert!(o.contains("cross-polarized pairs"), "{o}");
    let nowhere = dir.join("nowhere");
    let e = fails(&strs(&from_balls(&dir, &dir.join("cap2"), &["--cross-polarized", s(&nowhere)])));
    assert!(e.contains("nowhere"), "{e}");
}

#[test]
fn camera_jpegs_read_as_srgb_calibrate_and_give_normals_like_linear_pngs() {
    // The same scene as 8-bit sRGB JPEGs (what a camera writes), masks kept as PNG.
    let dir = scratch("own-photos-jpeg");
    photograph(&dir);
    for folder in ["chrome", "gray", "obj"] {
        for k in 0..lights().len() {
            let png = dir.join(folder).join(format!("{folder}.{k}.png"));
            let img = refshare::capture::image_io::read_image(&png, Default::default()).unwrap();
            let bytes: Vec<u8> = img
                .pixels
                .iter()
                .flat_map(|p| {
                    p.map(|v| (refshare::capture::image_io::linear_to_srgb(v.min(1.0)) * 255.0).round() as u8)
                })
                .collect();
            let jpeg = image::RgbImage::from_raw(W as u32, H as u32, bytes).unwrap();
            jpeg.save(dir.join(folder).join(format!("{folder}.{k}.jpg"))).unwrap();
            std::fs::remove_file(&png).unwrap();
        }
    }
    let out = dir.join("cap");
    ok(&strs(&from_balls(&dir, &out, &["--encoding", "srgb"])));
    let c = load_capture(&out).unwrap();
    assert_eq!(c.images.len(), lights().len());
    use refshare_photometry::stereo::angular_error;
    let (mean, _) = angular_error(&c.geometry.normal, &object_normals(), &c.geometry.mask).unwrap();
    let worst = c
        .images
        .iter()
        .zip(lights())
        .map(|(im, (l, _))| im.light.towards(Vec3::Z).0.dot(l).clamp(-1.0, 1.0).acos().to_degrees())
        .fold(0.0f64, f64::max);
    eprintln!("from JPEGs: lights within {worst:.3}°, normals {mean:.2}° off");
    assert!(worst < 0.5 && mean < 5.0, "lights {worst:.3}°, normals {mean:.2}°");
}
