//! DiLiGenT reader tests: the shared ball (when present), the vendored mini ball, bad inputs.

use super::*;
use crate::fixtures::{write_mat_v5, MatArray};
use crate::test_support::{scratch, Scratch};
use std::path::PathBuf;

/// Say why a test is skipped past the harness's capture of `eprintln!`, so that the skip shows in
/// the run's output instead of passing silently.
fn skip(reason: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{reason}");
}

fn shared_ball() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/diligent-ball");
    if is_diligent_dir(&dir) {
        Some(dir)
    } else {
        skip(format_args!("skipping: {} not found", dir.display()));
        None
    }
}

/// Per image, the correlation between the pixel brightness (sum of channels) and the Lambertian
/// shading `max(n · l, 0)` over unsaturated mask pixels, with the normals' y taken as `y_sign · y`.
fn shading_correlation(cap: &Capture, y_sign: f32) -> Vec<f64> {
    let g = &cap.geometry;
    cap.images
        .iter()
        .map(|im| {
            let sat = im.saturation.unwrap_or([f32::INFINITY; 3]);
            let l = match im.light.kind {
                crate::LightKind::Directional { direction } => direction,
                _ => unreachable!(),
            };
            let (mut xs, mut ys) = (Vec::new(), Vec::new());
            for p in 0..g.len() {
                let px = im.pixels[p];
                if !g.mask[p] || (0..3).any(|c| px[c] >= sat[c]) {
                    continue;
                }
                let n = g.normal[p];
                let n = Vec3::from_f32([n[0], y_sign * n[1], n[2]]);
                xs.push(n.dot(l).max(0.0));
                ys.push((px[0] + px[1] + px[2]) as f64);
            }
            let k = xs.len() as f64;
            let (mx, my) = (xs.iter().sum::<f64>() / k, ys.iter().sum::<f64>() / k);
            let cov: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
            let vx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
            let vy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
            cov / (vx * vy).sqrt()
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn check_ball(cap: &Capture) {
    cap.validate().unwrap();
    // Normals as stored (y up) explain the shading; flipping y must explain it clearly worse.
    let ours = median(shading_correlation(cap, 1.0));
    let flipped = median(shading_correlation(cap, -1.0));
    eprintln!("median correlation of brightness with n·l: y up {ours:.3}, y flipped {flipped:.3}");
    assert!(ours > 0.8, "median correlation with n·l is {ours:.3}");
    assert!(ours > flipped + 0.1, "y up {ours:.3} vs y down {flipped:.3}");
    for im in &cap.images {
        assert_eq!(im.light.intensity, [1.0; 3]);
        assert!((im.light.towards(Vec3::Z).0.length() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn shared_ball_reads_with_the_documented_conventions() {
    let Some(dir) = shared_ball() else { return };
    let cap = read(&dir).unwrap();
    assert_eq!((cap.width(), cap.height(), cap.images.len()), (160, 160, 48));
    assert_eq!(cap.images[0].name, "001.png");
    check_ball(&cap);
    // The first light row of the file, normalized.
    let d = Vec3::new(-0.0635, -0.4317, 0.8998);
    assert_eq!(cap.images[0].light.towards(Vec3::Z).0, d / d.length());
}

#[test]
fn shared_ball_pixels_are_divided_by_the_intensity() {
    let Some(dir) = shared_ball() else { return };
    let cap = read(&dir).unwrap();
    let raw = image_io::read_image(&dir.join("001.png"), Encoding::Linear).unwrap();
    let intensity = [1.2909f32, 1.5776, 2.1336];
    let p = cap.geometry.mask.iter().position(|&m| m).unwrap();
    for (c, &i) in intensity.iter().enumerate() {
        assert_eq!(cap.images[0].pixels[p][c], raw.pixels[p][c] / i);
        assert_eq!(cap.images[0].saturation.unwrap()[c], SATURATION_CODE / 65535.0 / i);
    }
}

fn mini_ball() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/diligent-ball-mini")
}

#[test]
fn vendored_mini_ball_reads_with_the_documented_conventions() {
    let dir = mini_ball();
    let cap = read(&dir).unwrap();
    assert_eq!((cap.width(), cap.height()), (80, 80));
    assert_eq!(cap.images.len(), 8);
    check_ball(&cap);
}

/// A copy of the mini ball in a scratch folder, to break.
fn mini_copy(name: &str) -> Scratch {
    let dst = scratch(name);
    for entry in std::fs::read_dir(mini_ball()).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dst.join(entry.file_name())).unwrap();
    }
    dst
}

fn err(dir: &Path) -> String {
    read(dir).expect_err("the reader must reject this directory").to_string()
}

#[test]
fn wrong_count_of_light_rows_is_reported() {
    let dir = mini_copy("rows");
    let text = std::fs::read_to_string(dir.join("light_directions.txt")).unwrap();
    let fewer: Vec<&str> = text.lines().skip(1).collect();
    std::fs::write(dir.join("light_directions.txt"), fewer.join("\n")).unwrap();
    let msg = err(&dir);
    assert!(
        msg.contains("light_directions.txt") && msg.contains("7 light rows") && msg.contains("8 images"),
        "{msg}"
    );
}

#[test]
fn unparsable_row_names_file_and_line() {
    let dir = mini_copy("parse");
    let text = std::fs::read_to_string(dir.join("light_intensities.txt")).unwrap();
    let mut rows: Vec<String> = text.lines().map(String::from).collect();
    rows[2] = "1.0 abc 1.0".into();
    std::fs::write(dir.join("light_intensities.txt"), rows.join("\n")).unwrap();
    let msg = err(&dir);
    assert!(msg.contains("light_intensities.txt") && msg.contains("line 3") && msg.contains("abc"), "{msg}");
}

#[test]
fn non_unit_light_is_reported() {
    let dir = mini_copy("nonunit");
    let text = std::fs::read_to_string(dir.join("light_directions.txt")).unwrap();
    let mut rows: Vec<String> = text.lines().map(String::from).collect();
    rows[1] = "0 0 0.5".into();
    std::fs::write(dir.join("light_directions.txt"), rows.join("\n")).unwrap();
    let msg = err(&dir);
    assert!(msg.contains("light_directions.txt") && msg.contains("row 2") && msg.contains("0.5000"), "{msg}");
}

#[test]
fn mask_size_mismatch_is_reported() {
    let dir = mini_copy("mask");
    image_io::write_mask_png(&dir.join("mask.png"), 10, 10, &[true; 100]).unwrap();
    let msg = err(&dir);
    assert!(msg.contains("mask.png") && msg.contains("10x10") && msg.contains("80x80"), "{msg}");
}

#[test]
fn missing_image_is_named() {
    let dir = mini_copy("missing");
    let first =
        std::fs::read_to_string(dir.join("filenames.txt")).unwrap().lines().next().unwrap().to_string();
    std::fs::remove_file(dir.join(&first)).unwrap();
    let msg = err(&dir);
    assert!(msg.contains(&first), "{msg}");
}

#[test]
fn wrong_image_size_is_named() {
    let dir = mini_copy("size");
    let first =
        std::fs::read_to_string(dir.join("filenames.txt")).unwrap().lines().next().unwrap().to_string();
    image_io::write_png16_linear(&dir.join(&first), 4, 4, &[[0.5; 3]; 16]).unwrap();
    let msg = err(&dir);
    assert!(msg.contains(&first) && msg.contains("4x4"), "{msg}");
}

#[test]
fn non_unit_normals_are_reported() {
    let dir = mini_copy("normals");
    // Overwrite the .mat with normals of length 2 (written by the test's own minimal v5 writer).
    let (w, h, normals) = read_normal_mat(&dir.join("Normal_gt.mat")).unwrap();
    let doubled: Vec<[f32; 3]> = normals.iter().map(|n| n.map(|c| 2.0 * c)).collect();
    write_normal_mat(&dir.join("Normal_gt.mat"), w, h, &doubled);
    let msg = err(&dir);
    assert!(msg.contains("Normal_gt.mat") && msg.contains("unit length"), "{msg}");
}

/// `Normal_gt` as MATLAB stores it (column-major `rows × cols × 3`).
fn write_normal_mat(path: &Path, w: usize, h: usize, normals: &[[f32; 3]]) {
    let data =
        (0..3).flat_map(|k| (0..w).flat_map(move |j| (0..h).map(move |i| normals[i * w + j][k] as f64)));
    write_mat_v5(path, &[MatArray::new("Normal_gt", &[h, w, 3], data.collect())]);
}

#[test]
fn mat_writer_and_reader_agree_on_column_major_order() {
    let dir = scratch("mat");
    let (w, h) = (3, 2);
    let normals: Vec<[f32; 3]> = (0..w * h).map(|p| [p as f32, 10.0 + p as f32, 20.0 + p as f32]).collect();
    write_normal_mat(&dir.join("n.mat"), w, h, &normals);
    assert_eq!(read_normal_mat(&dir.join("n.mat")).unwrap(), (w, h, normals));
}

#[test]
fn absent_intensities_mean_unit_light_and_bad_ones_are_rejected() {
    let dir = mini_copy("intensities");
    let with = read(&dir).unwrap();
    let rows = read_rows3(&dir.join("light_intensities.txt")).unwrap();
    std::fs::remove_file(dir.join("light_intensities.txt")).unwrap();
    let without = read(&dir).unwrap();
    let p = with.geometry.mask.iter().position(|&m| m).unwrap();
    for (i, (a, b)) in with.images.iter().zip(&without.images).enumerate() {
        for (c, &intensity) in rows[i].iter().enumerate() {
            // Dividing by the intensity is the only difference.
            assert_eq!(a.pixels[p][c], b.pixels[p][c] / intensity as f32);
        }
    }
    let text: String =
        rows.iter().enumerate().map(|(i, _)| if i == 4 { "1 0 1\n" } else { "1 1 1\n" }).collect();
    std::fs::write(dir.join("light_intensities.txt"), text).unwrap();
    let msg = err(&dir);
    assert!(msg.contains("light_intensities.txt") && msg.contains("row 5") && msg.contains("> 0"), "{msg}");
}

#[test]
fn empty_filenames_is_reported() {
    let dir = mini_copy("nofiles");
    std::fs::write(dir.join("filenames.txt"), "\n\n").unwrap();
    let msg = err(&dir);
    assert!(msg.contains("filenames.txt") && msg.contains("no images"), "{msg}");
}

#[test]
fn pixels_without_a_normal_are_left_out_of_the_mask_and_counted() {
    let dir = mini_copy("holes");
    let (w, h, mut normals) = read_normal_mat(&dir.join("Normal_gt.mat")).unwrap();
    let before = read(&dir).unwrap();
    assert!(before.notes.is_empty(), "{:?}", before.notes);
    let inside: Vec<usize> = (0..w * h).filter(|&p| before.geometry.mask[p]).collect();
    // Holes spread over the mask: zero vectors, as DiLiGenT's pot2 has, and one NaN normal.
    let holes: Vec<usize> = inside.iter().copied().step_by(97).collect();
    assert!(holes.len() > 3);
    for &p in &holes {
        normals[p] = [0.0; 3];
    }
    normals[holes[0]] = [f32::NAN, 0.0, 1.0];
    write_normal_mat(&dir.join("Normal_gt.mat"), w, h, &normals);

    let cap = read(&dir).unwrap();
    let expected: Vec<bool> = (0..w * h).map(|p| before.geometry.mask[p] && !holes.contains(&p)).collect();
    assert_eq!(cap.geometry.mask, expected);
    assert_eq!(cap.notes.len(), 1, "{:?}", cap.notes);
    let note = &cap.notes[0];
    let counts = format!("{} of the {} pixels", holes.len(), inside.len());
    assert!(note.contains("Normal_gt.mat") && note.contains(&counts) && note.contains("left out"), "{note}");
    // The pixels kept are read as before, and rendering's geometry-only read agrees.
    let kept = inside.iter().find(|p| !holes.contains(p)).copied().unwrap();
    assert_eq!(cap.images[0].pixels[kept], before.images[0].pixels[kept]);
    let only = read_geometry_only(&dir).unwrap();
    // (The NaN normal stays in the plane, outside the mask, so the geometries cannot be `==`.)
    assert_eq!((&only.geometry.mask, &only.notes), (&cap.geometry.mask, &cap.notes));
}

#[test]
fn a_mask_with_no_normal_at_all_is_an_error_naming_the_normals() {
    let dir = mini_copy("allholes");
    let (w, h, _) = read_normal_mat(&dir.join("Normal_gt.mat")).unwrap();
    write_normal_mat(&dir.join("Normal_gt.mat"), w, h, &vec![[0.0; 3]; w * h]);
    let msg = err(&dir);
    assert!(msg.contains("Normal_gt.mat") && msg.contains("no pixel with a normal is left"), "{msg}");
}

/// DiLiGenT's pot2 (when `../shared` holds it) has 73 zero normals inside its mask of 35,278
/// pixels: it reads, without them.
#[test]
fn shared_pot2_reads_without_its_zero_normals() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/diligent8-pot2");
    if !is_diligent_dir(&dir) {
        skip(format_args!("skipping: {} not found", dir.display()));
        return;
    }
    let cap = read(&dir).unwrap();
    let inside = cap.geometry.mask.iter().filter(|&&m| m).count();
    assert_eq!(inside, 35_278 - 73);
    assert_eq!(cap.notes.len(), 1);
    assert!(cap.notes[0].contains("73 of the 35278 pixels"), "{}", cap.notes[0]);
    eprintln!("{}: {} images; {}", dir.display(), cap.images.len(), cap.notes[0]);
}
