//! Normals refined by a fitted model: at every pixel, the normal within a few degrees of the
//! current one under which the model best predicts that pixel's input photos.
//!
//! Photometric stereo explains each pixel alone, with a Lambertian model that a highlight or a
//! shadow can fool; a shared model knows from the rest of the surface what a highlight looks
//! like, so a pixel's inputs say more about its normal through it. Each candidate normal is the
//! current one tilted by a fixed set of offsets ([`RefineSettings`]); each candidate image is
//! rendered under every input light; per pixel the candidate with the least
//! `Σ (I − Î)² / Σ I² + prior · (angle to the starting normal / 1°)²` wins (brightness = mean of the channels; clipped
//! values and values below 10 % of the pixel's brightest — cast shadows the renderer here does
//! not trace — left out). Alternate with refitting the model.

use crate::render::render;
use refshare_capture::Capture;
use refshare_core::{Frame, Reflectance, Result, Vec3};

/// Settings of [`refine_normals`].
#[derive(Clone, Debug, PartialEq)]
pub struct RefineSettings {
    /// Tilts tried, degrees (each at [`RefineSettings::azimuths`] azimuths), besides no tilt.
    pub tilts_deg: Vec<f64>,
    /// Azimuths per tilt.
    pub azimuths: usize,
    /// The prior's weight per squared degree of tilt, in units of relative squared residual.
    pub prior: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        RefineSettings { tilts_deg: vec![0.75, 1.5, 3.0, 5.0], azimuths: 8, prior: 2e-4 }
    }
}

/// What [`refine_normals`] did.
#[derive(Clone, Debug)]
pub struct Refined {
    /// The refined normals (unchanged outside the mask).
    pub normal: Vec<[f32; 3]>,
    /// Mask pixels whose normal moved.
    pub moved: usize,
    /// Mean angle to the starting normals over the mask, degrees.
    pub mean_tilt_deg: f64,
}

/// Refine `capture`'s normals with `model` against the photos `inputs`, regularised towards
/// `start` (the normals refinement began from: photometric stereo's, or a scan's).
pub fn refine_normals(
    capture: &Capture,
    inputs: &[usize],
    model: &dyn Reflectance,
    start: &[[f32; 3]],
    settings: &RefineSettings,
) -> Result<Refined> {
    let g = &capture.geometry;
    let mut offsets = vec![(0.0f64, 0.0f64)];
    for &t in &settings.tilts_deg {
        for a in 0..settings.azimuths {
            offsets.push((t, a as f64 * std::f64::consts::TAU / settings.azimuths as f64));
        }
    }
    // Each input's usable brightness per pixel, once: the same for every candidate.
    let observed: Vec<Vec<Option<f64>>> =
        inputs.iter().map(|&i| (0..g.len()).map(|p| usable(capture, inputs, i, p)).collect()).collect();
    let energy: Vec<f64> = (0..g.len())
        .map(|p| if g.mask[p] { observed.iter().filter_map(|o| o[p]).map(|v| v * v).sum() } else { 0.0 })
        .collect();
    let mut best = vec![f64::INFINITY; g.len()];
    let mut normal = g.normal.clone();
    let mut tilted = g.clone();
    for &(tilt, azimuth) in &offsets {
        for ((n, &n0), &m) in tilted.normal.iter_mut().zip(&g.normal).zip(&g.mask) {
            if m {
                *n = tilt_normal(Vec3::from_f32(n0), tilt, azimuth).to_f32();
            }
        }
        let mut cost = vec![0.0f64; g.len()];
        for (&i, seen) in inputs.iter().zip(&observed) {
            let predicted = render(model, &capture.camera, &tilted, &capture.images[i].light, None);
            for (p, value) in seen.iter().enumerate() {
                if let (true, Some(v)) = (g.mask[p], value) {
                    let q = predicted[p];
                    let d = v - (q[0] + q[1] + q[2]) as f64 / 3.0;
                    cost[p] += d * d;
                }
            }
        }
        for p in (0..g.len()).filter(|&p| g.mask[p] && energy[p] > 0.0) {
            let away = angle_deg(tilted.normal[p], start[p]);
            let total = cost[p] / energy[p] + settings.prior * away * away;
            if total < best[p] {
                best[p] = total;
                normal[p] = tilted.normal[p];
            }
        }
    }
    let (mut moved, mut tilt_sum) = (0usize, 0.0);
    for p in (0..g.len()).filter(|&p| g.mask[p]) {
        moved += usize::from(normal[p] != g.normal[p]);
        tilt_sum += angle_deg(normal[p], start[p]);
    }
    Ok(Refined { normal, moved, mean_tilt_deg: tilt_sum / g.mask_count().max(1) as f64 })
}

/// The pixel's brightness in photo `i`, unless clipped or below 10 % of its brightest input.
fn usable(capture: &Capture, inputs: &[usize], i: usize, p: usize) -> Option<f64> {
    let im = &capture.images[i];
    let px = im.pixels[p];
    if im.saturation.is_some_and(|s| (0..3).any(|c| px[c] >= s[c])) {
        return None;
    }
    let grey = |q: [f32; 3]| (q[0] + q[1] + q[2]) as f64 / 3.0;
    let brightest = inputs.iter().map(|&j| grey(capture.images[j].pixels[p])).fold(0.0, f64::max);
    let v = grey(px);
    (v >= 0.1 * brightest).then_some(v)
}

fn angle_deg(a: [f32; 3], b: [f32; 3]) -> f64 {
    Vec3::from_f32(a).dot(Vec3::from_f32(b)).clamp(-1.0, 1.0).acos().to_degrees()
}

fn tilt_normal(n: Vec3, tilt_deg: f64, azimuth: f64) -> Vec3 {
    if tilt_deg == 0.0 {
        return n;
    }
    let f = Frame::from_normal(n);
    let (s, c) = tilt_deg.to_radians().sin_cos();
    f.to_world(Vec3::new(s * azimuth.cos(), s * azimuth.sin(), c)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::geometry::sphere_geometry;
    use refshare_capture::{Camera, CaptureImage, ImageRole, Light};
    use refshare_core::models::Ward;

    #[test]
    fn normals_tilted_off_a_glossy_sphere_come_back_under_its_true_brdf() {
        let geometry = sphere_geometry(48).unwrap();
        let model = Ward { kd: [0.5; 3], ks: [0.3; 3], alpha: 0.15 };
        let lights: Vec<Vec3> =
            [(0.5, 0.3, 0.8), (-0.4, 0.4, 0.8), (0.1, -0.5, 0.85), (0.0, 0.1, 1.0), (-0.3, -0.3, 0.9)]
                .iter()
                .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
                .collect();
        let images = lights
            .iter()
            .enumerate()
            .map(|(k, &l)| {
                let light = Light::directional(l, [1.0; 3]);
                CaptureImage {
                    name: format!("{k}"),
                    path: format!("{k}.exr").into(),
                    role: ImageRole::Input,
                    light,
                    pixels: render(&model, &Camera::CANONICAL, &geometry, &light, None),
                    saturation: None,
                    cross_polarized: None,
                }
            })
            .collect();
        let truth = geometry.normal.clone();
        let mut capture = Capture {
            source: "sphere".into(),
            camera: Camera::CANONICAL,
            geometry,
            images,
            notes: Vec::new(),
        };
        // Start 3° off everywhere, towards +x in each pixel's frame.
        let start: Vec<[f32; 3]> =
            truth.iter().map(|n| tilt_normal(Vec3::from_f32(*n), 3.0, 0.0).to_f32()).collect();
        capture.geometry.normal = start.clone();
        let mask = capture.geometry.mask.clone();
        let error = |normals: &[[f32; 3]]| {
            let angles: Vec<f64> =
                (0..mask.len()).filter(|&p| mask[p]).map(|p| angle_deg(normals[p], truth[p])).collect();
            angles.iter().sum::<f64>() / angles.len() as f64
        };
        let settings = RefineSettings { prior: 1e-6, ..Default::default() };
        let r = refine_normals(&capture, &[0, 1, 2, 3, 4], &model, &start, &settings).unwrap();
        let (before, after) = (error(&start), error(&r.normal));
        eprintln!("Ward sphere, 5 lights: mean normal error {before:.3}° → {after:.3}°");
        assert!(after < 0.35 * before, "mean error {before:.2}° → {after:.2}°");
        // A strong prior keeps the starting normals.
        let stiff = RefineSettings { prior: 1.0, ..Default::default() };
        let r = refine_normals(&capture, &[0, 1, 2, 3, 4], &model, &start, &stiff).unwrap();
        assert_eq!(r.moved, 0);
    }
}
