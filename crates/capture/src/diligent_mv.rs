//! DiLiGenT-MV's multi-view photometric-stereo layout (Li, Zhou, Wu, Shi, Tan; IEEE TIP 2020).
//!
//! An object folder (`mvpmsData/<object>PNG/`) holds:
//! - `view_01/ … view_NN/`: each one DiLiGenT photometric-stereo folder of that view — 16-bit
//!   linear RGB PNGs `001.png …` (or the names in `filenames.txt` where one exists),
//!   `light_directions.txt`, `light_intensities.txt`, `mask.png`, `Normal_gt.mat`;
//! - `Calib_Results.mat`: `KK`, `Rc_N`, `Tc_N` ([`calib`]);
//! - `mesh_Gt.ply`: the object's mesh in the calibration's world frame and units.
//!
//! Conventions (how each was established: docs/diligent-mv.md):
//! - a view's light directions and `Normal_gt` are in that view's photometric-stereo frame: x
//!   right, y *up*, z *towards* the camera. The calibrated camera frame is x right, y *down*, z
//!   *forward*, so a direction `d` of the view is `(d.x, −d.y, −d.z)` in the camera frame and
//!   `Rᵀ · (d.x, −d.y, −d.z)` in the world frame;
//! - images are divided by their light's intensity per channel and saturate at the 16-bit level,
//!   exactly as in the single-view DiLiGenT reader ([`crate::diligent`]); lights are directional
//!   with intensity 1.

pub mod calib;

use crate::checks::check_images_usable;
use crate::mesh::read_mesh;
use crate::multiview::{cast_view, MultiView, View};
use crate::pinhole::Pinhole;
use crate::raycast::{MeshBvh, SurfaceDomain};
use crate::types::{CaptureImage, LightKind};
use refshare_core::{Error, Result, Vec3};
use std::path::{Path, PathBuf};

/// Largest accepted median angle between the mesh's normals and a view's `Normal_gt`, in degrees:
/// beyond it the mesh, the calibration and the photographs are not in the frames assumed here.
pub const NORMAL_AGREEMENT_DEG: f64 = 20.0;

/// Name of the calibration file.
pub const CALIBRATION_FILE: &str = "Calib_Results.mat";
/// Name of the mesh file.
pub const MESH_FILE: &str = "mesh_Gt.ply";

/// One view as read, every direction already in the world frame.
#[derive(Clone, Debug)]
pub struct MvView {
    /// The folder name, e.g. `view_01`.
    pub name: String,
    /// The calibrated camera.
    pub camera: Pinhole,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// `mask.png`: true inside the object.
    pub mask: Vec<bool>,
    /// `Normal_gt.mat` turned into the world frame (meaningful inside the mask).
    pub normal_gt: Vec<[f32; 3]>,
    /// The photographs, divided by their light intensities, each with a world-frame directional
    /// light of intensity 1.
    pub images: Vec<CaptureImage>,
    /// The view folder's reader notes ([`crate::Capture::notes`]): pixels of `mask.png` without a
    /// normal in `Normal_gt.mat`, left out of `mask`.
    pub notes: Vec<String>,
}

/// True when `dir` looks like a DiLiGenT-MV object folder (`Calib_Results.mat` and `view_01/`).
pub fn is_diligent_mv_dir(dir: &Path) -> bool {
    dir.join(CALIBRATION_FILE).is_file() && dir.join("view_01").is_dir()
}

/// The view folders `view_01, view_02, …` of `dir`, which must be numbered from 01 without gaps.
pub fn view_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut numbers = Vec::new();
    for entry in entries {
        let name = entry.map_err(|e| Error::io(dir, e))?.file_name().to_string_lossy().into_owned();
        if let Some(n) = name.strip_prefix("view_").and_then(|n| n.parse::<usize>().ok()) {
            numbers.push(n);
        }
    }
    numbers.sort_unstable();
    if numbers.is_empty() {
        return Err(Error::format(dir, "has no view_NN folders (expected view_01, view_02, …)"));
    }
    if let Some(missing) = (1..=numbers.len()).zip(&numbers).find(|(want, &got)| *want != got) {
        return Err(Error::format(
            dir,
            format!(
                "view folders must be view_01 … view_{:02} without gaps; view_{:02} is missing",
                numbers.len(),
                missing.0
            ),
        ));
    }
    Ok(numbers.iter().map(|n| dir.join(format!("view_{n:02}"))).collect())
}

/// Read the object folder `dir` as a multi-view capture: the mesh, each view's geometry cast from
/// it and kept where `mask.png` agrees, the photographs named `view_NN/NNN.png`, all unmarked.
/// Its provenance records, per view, how many pixels the mask and the mesh disagree on and the
/// median angle between the mesh's normals and `Normal_gt`.
pub fn read(dir: &Path) -> Result<MultiView> {
    let mv_views = read_views(dir)?;
    let mesh = read_mesh(&dir.join(MESH_FILE))?;
    let bvh = MeshBvh::new(&mesh);
    let domain = SurfaceDomain::default_for(&mesh);
    let mut views = Vec::with_capacity(mv_views.len());
    let mut report = Vec::with_capacity(mv_views.len());
    for mv in mv_views {
        let mut view = cast_view(&mesh, &bvh, &mv.name, &mv.camera, (mv.width, mv.height), domain, dir)?;
        report.push(keep_where_the_mask_agrees(&mut view, &mv, &dir.join(&mv.name))?);
        view.capture.images = mv.images;
        view.capture.notes = mv.notes;
        for image in &mut view.capture.images {
            image.name = format!("{}/{}", mv.name, image.name);
        }
        view.capture.validate()?;
        check_images_usable(&view.capture)?;
        views.push(view);
    }
    let provenance = serde_json::json!({"reader": "diligent-mv", "views": report});
    Ok(MultiView { source: dir.to_path_buf(), mesh, bvh, domain, views, provenance })
}

/// Background where `mask.png` says so or the mesh is missed; the agreement, as JSON.
fn keep_where_the_mask_agrees(view: &mut View, mv: &MvView, dir: &Path) -> Result<serde_json::Value> {
    let g = &mut view.capture.geometry;
    let (mut mesh_only, mut mask_only, mut angles) = (0usize, 0usize, Vec::new());
    for p in 0..g.len() {
        match (g.mask[p], mv.mask[p]) {
            (true, true) => {
                let n = Vec3::from_array(g.normal[p].map(f64::from));
                let gt = Vec3::from_array(mv.normal_gt[p].map(f64::from));
                angles.push(n.dot(gt).clamp(-1.0, 1.0).acos().to_degrees());
            }
            (true, false) => {
                mesh_only += 1;
                g.mask[p] = false;
                view.triangle[p] = u32::MAX;
            }
            (false, true) => mask_only += 1,
            (false, false) => {}
        }
    }
    if angles.is_empty() {
        return Err(Error::format(dir, "no pixel of mask.png sees the mesh: is the calibration the mesh's?"));
    }
    angles.sort_unstable_by(f64::total_cmp);
    let median = angles[angles.len() / 2];
    if median > NORMAL_AGREEMENT_DEG {
        return Err(Error::format(
            dir.join("Normal_gt.mat"),
            format!(
                "differs from the normals of {MESH_FILE} by a median {median:.1}° (more than \
                 {NORMAL_AGREEMENT_DEG}°): the mesh, Calib_Results.mat and this view are not in the \
                 frames DiLiGenT-MV uses"
            ),
        ));
    }
    Ok(serde_json::json!({
        "view": mv.name, "pixels": angles.len(), "mesh_not_mask": mesh_only, "mask_not_mesh": mask_only,
        "normal_gt_median_deg": median,
    }))
}

/// Read every view of the object folder `dir` with its calibration (module documentation).
pub fn read_views(dir: &Path) -> Result<Vec<MvView>> {
    let dirs = view_dirs(dir)?;
    let cameras = calib::read_calibration(&dir.join(CALIBRATION_FILE), dirs.len())?;
    dirs.iter().zip(cameras).map(|(view_dir, camera)| read_view(view_dir, camera)).collect()
}

fn read_view(dir: &Path, camera: Pinhole) -> Result<MvView> {
    let ps = crate::diligent::read_numbered(dir)?;
    let to_world = |d: Vec3| -> Vec3 { camera_to_world(&camera, Vec3::new(d.x, -d.y, -d.z)) };
    let mut images = ps.images;
    for image in &mut images {
        if let LightKind::Directional { direction } = image.light.kind {
            image.light.kind = LightKind::Directional { direction: to_world(direction) };
        }
    }
    let g = ps.geometry;
    let normal_gt = g
        .normal
        .iter()
        .map(|n| to_world(Vec3::new(n[0] as f64, n[1] as f64, n[2] as f64)).to_array().map(|c| c as f32))
        .collect();
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(MvView {
        name,
        camera,
        width: g.width,
        height: g.height,
        mask: g.mask,
        normal_gt,
        images,
        notes: ps.notes,
    })
}

/// A direction in `camera`'s frame (x right, y down, z forward) in the world frame: `Rᵀ · d`.
pub fn camera_to_world(camera: &Pinhole, d: Vec3) -> Vec3 {
    let r = &camera.r;
    Vec3::new(
        r[0][0] * d.x + r[1][0] * d.y + r[2][0] * d.z,
        r[0][1] * d.x + r[1][1] * d.y + r[2][1] * d.z,
        r[0][2] * d.x + r[1][2] * d.y + r[2][2] * d.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::diligent_mv as synthetic;
    use crate::test_support::scratch;

    /// The world point the ray through pixel centre `(j + 0.5, i + 0.5)` of `camera` meets on the
    /// unit sphere, computed from refshare's pixel convention (not the toolbox's).
    fn sphere_point(camera: &Pinhole, i: usize, j: usize) -> Option<[f64; 3]> {
        let d_cam = Vec3::new(
            (j as f64 + 0.5 - camera.cx) / camera.fx,
            (i as f64 + 0.5 - camera.cy) / camera.fy,
            1.0,
        );
        let d = camera_to_world(camera, d_cam).normalize();
        let eye = camera_to_world(camera, -Vec3::from_array(camera.t));
        let b = eye.dot(d);
        let disc = b * b - (eye.dot(eye) - 1.0);
        (disc >= 0.0).then(|| (eye + d * (-b - disc.sqrt())).to_array())
    }

    #[test]
    fn views_come_back_in_the_world_frame_the_fixture_was_rendered_in() {
        let dir = scratch("mv-read");
        synthetic::write(&dir, 3);
        let views = read_views(&dir).unwrap();
        assert_eq!(
            views.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
            ["view_01", "view_02", "view_03"]
        );
        for (k, view) in views.iter().enumerate() {
            assert_eq!((view.width, view.height), (synthetic::WIDTH, synthetic::HEIGHT));
            let mut inside = 0;
            for i in 0..view.height {
                for j in 0..view.width {
                    let p = i * view.width + j;
                    let Some(x) = sphere_point(&view.camera, i, j) else {
                        assert!(!view.mask[p], "view {k} pixel ({i}, {j}) in the mask but its ray misses");
                        continue;
                    };
                    if !view.mask[p] {
                        continue; // a grazing ray: the fixture's f64 test may differ at the rim
                    }
                    inside += 1;
                    check_pixel(view, k, p, x);
                }
            }
            assert!(inside > 300, "view {k}: only {inside} pixels inside");
        }
    }

    /// The normal and every image at pixel `p` of view `k` agree with the sphere point `x`.
    fn check_pixel(view: &MvView, k: usize, p: usize, x: [f64; 3]) {
        let (r, _) = synthetic::pose(k, 3);
        let n = view.normal_gt[p];
        let err = (0..3).map(|c| (n[c] as f64 - x[c]).abs()).fold(0.0, f64::max);
        assert!(err < 1e-5, "view {k} pixel {p}: normal {n:?}, sphere point {x:?}");
        for (m, image) in view.images.iter().enumerate() {
            let LightKind::Directional { direction } = image.light.kind else { panic!("a point light") };
            let want = Vec3::from_array(synthetic::light_in_world(&r, synthetic::LIGHTS_PS[m]));
            assert!((direction - want).length() < 1e-6, "view {k} image {m}: light {direction:?}");
            // Radiance per unit intensity: albedo · cos, to 16-bit rounding.
            let shade = Vec3::from_array(x).dot(direction).max(0.0);
            let albedo = synthetic::albedo(x);
            for (c, (&got, a)) in image.pixels[p].iter().zip(albedo).enumerate() {
                let tol = 1.0 / 65535.0 / synthetic::INTENSITIES[m][c] + 1e-6;
                assert!((got as f64 - a * shade).abs() < tol, "view {k} image {m} pixel {p} channel {c}");
            }
        }
    }

    #[test]
    fn an_object_folder_reads_as_a_multi_view_capture_whose_geometry_matches_its_normal_maps() {
        let dir = scratch("mv-multiview");
        synthetic::write(&dir, 3);
        assert!(is_diligent_mv_dir(&dir));
        let mv = read(&dir).unwrap();
        assert_eq!(mv.views.len(), 3);
        assert_eq!(mv.views[1].capture.images[2].name, "view_02/003.png");
        for (k, stats) in mv.provenance["views"].as_array().unwrap().iter().enumerate() {
            // The fixture's mesh is a 48 × 24 polygon sphere: its interpolated normals are within a
            // fraction of a degree of the true sphere's, and masks differ at the rim only.
            let median = stats["normal_gt_median_deg"].as_f64().unwrap();
            assert!(median < 0.5, "view {k}: median normal difference {median}°");
            let pixels = stats["pixels"].as_u64().unwrap();
            let disagree =
                stats["mesh_not_mask"].as_u64().unwrap() + stats["mask_not_mesh"].as_u64().unwrap();
            assert!(pixels > 300 && disagree * 10 < pixels, "view {k}: {stats}");
            let view = &mv.views[k];
            assert_eq!(view.capture.geometry.mask_count() as u64, pixels);
            // Every kept pixel's position is on the unit sphere and seen by its camera.
            for (p, _) in view.capture.geometry.mask.iter().enumerate().filter(|(_, &m)| m) {
                let x = Vec3::from_array(view.capture.geometry.position[p].map(f64::from));
                assert!((x.length() - 1.0).abs() < 0.01, "view {k} pixel {p} at {x:?}");
                let uv = view.camera.project(x).unwrap();
                let (i, j) = (p / synthetic::WIDTH, p % synthetic::WIDTH);
                assert!((uv[0] - (j as f64 + 0.5)).abs() < 1e-6 && (uv[1] - (i as f64 + 0.5)).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn normal_maps_in_another_frame_are_an_error_not_a_capture() {
        let dir = scratch("mv-frames");
        synthetic::write(&dir, 2);
        // Normal maps written with y up where the photographs' frame has it down (or any such
        // slip): the mesh seen through the calibration no longer has these normals.
        let path = dir.join("view_02").join("Normal_gt.mat");
        let (w, h, normals) = crate::normal_mat::read_normal_mat(&path).unwrap();
        let data = (0..3).flat_map(|k| (0..w).flat_map(move |j| (0..h).map(move |i| (i, j, k))));
        let data = data.map(|(i, j, k)| normals[i * w + j][k] as f64 * if k == 1 { -1.0 } else { 1.0 });
        let array = crate::fixtures::MatArray::new("Normal_gt", &[h, w, 3], data.collect());
        crate::fixtures::write_mat_v5(&path, &[array]);
        let Err(e) = read(&dir) else { panic!("read a capture whose frames disagree") };
        let msg = e.to_string();
        assert!(msg.contains("view_02") && msg.contains("Normal_gt.mat") && msg.contains("median"), "{msg}");
    }

    #[test]
    fn gaps_and_missing_files_are_errors_naming_them() {
        let dir = scratch("mv-bad");
        synthetic::write(&dir, 3);
        std::fs::rename(dir.join("view_02"), dir.join("view_04")).unwrap();
        let msg = read_views(&dir).unwrap_err().to_string();
        assert!(msg.contains("view_02") && msg.contains("missing"), "{msg}");
        std::fs::rename(dir.join("view_04"), dir.join("view_02")).unwrap();
        std::fs::remove_file(dir.join("view_03").join("003.png")).unwrap();
        let msg = read_views(&dir).unwrap_err().to_string();
        assert!(msg.contains("003.png"), "{msg}");
        std::fs::remove_file(dir.join(CALIBRATION_FILE)).unwrap();
        let msg = read_views(&dir).unwrap_err().to_string();
        assert!(msg.contains(CALIBRATION_FILE), "{msg}");
    }
}
