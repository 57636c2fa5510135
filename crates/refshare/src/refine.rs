//! Normals refined by a fitted model: at every pixel, the normal near the current one under which
//! the model best predicts that pixel's input photos.
//!
//! Photometric stereo explains each pixel alone, with a Lambertian model that a highlight or a
//! shadow can fool; a shared model knows from the rest of the surface what a highlight looks
//! like, so a pixel's inputs say more about its normal through it. The search is local and coarse
//! to fine: at each step size ([`RefineSettings::steps_deg`]) every pixel's best normal so far is
//! tilted towards [`RefineSettings::azimuths`] directions, each tilted image is rendered under
//! every input light, and a pixel keeps a tilt that lowers its cost
//! `min_s Σ (I − s Î)² / Σ I² + prior · (angle to the starting normal / 1°)²`. The free scale `s`
//! stands in for the pixel's albedo, which the refit that follows re-estimates: without it a tilt
//! that changes the shading's overall level is judged against an albedo fitted to the old normal.
//! Brightness is the mean of the channels; clipped values and values below 10 % of the pixel's
//! brightest (cast shadows the renderer here does not trace) are left out. Alternate with
//! refitting the model.

use crate::render::render;
use refshare_capture::{Capture, Geometry};
use refshare_core::{Frame, Reflectance, Result, Vec3};

/// Settings of [`refine_normals`].
#[derive(Clone, Debug, PartialEq)]
pub struct RefineSettings {
    /// Step sizes of the local search, degrees, coarse to fine.
    pub steps_deg: Vec<f64>,
    /// Tilt directions tried per step.
    pub azimuths: usize,
    /// Sweeps over the directions per step (a sweep that moves no pixel ends the step).
    pub sweeps: usize,
    /// No normal moves further than this from the starting one, degrees.
    pub max_tilt_deg: f64,
    /// The prior's weight per squared degree of tilt, in units of relative squared residual
    /// (the default chosen by leave-one-object-out over DiLiGenT buddha, cow, goblet, pot1 and
    /// pot2, docs/RESULTS.md "Choosing the normals").
    pub prior: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        RefineSettings {
            steps_deg: vec![4.0, 2.0, 1.0, 0.5],
            azimuths: 8,
            sweeps: 2,
            max_tilt_deg: 20.0,
            prior: 1e-5,
        }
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
    // Each input's usable brightness per pixel, once: the same for every candidate.
    let observed: Vec<Vec<Option<f64>>> =
        inputs.iter().map(|&i| (0..g.len()).map(|p| usable(capture, inputs, i, p)).collect()).collect();
    let energy: Vec<f64> = (0..g.len())
        .map(|p| if g.mask[p] { observed.iter().filter_map(|o| o[p]).map(|v| v * v).sum() } else { 0.0 })
        .collect();
    let search = Search { capture, inputs, model, observed: &observed, energy: &energy, start, settings };
    let mut normal = g.normal.clone();
    let mut best = search.costs(g);
    let mut tilted = g.clone();
    for &step in &settings.steps_deg {
        for _ in 0..settings.sweeps {
            let mut moved = 0;
            for a in 0..settings.azimuths {
                let azimuth = a as f64 * std::f64::consts::TAU / settings.azimuths as f64;
                for ((t, &n), &m) in tilted.normal.iter_mut().zip(&normal).zip(&g.mask) {
                    if m {
                        *t = tilt_normal(Vec3::from_f32(n), step, azimuth).to_f32();
                    }
                }
                for (p, cost) in search.costs(&tilted).into_iter().enumerate() {
                    if cost < best[p] {
                        best[p] = cost;
                        normal[p] = tilted.normal[p];
                        moved += 1;
                    }
                }
            }
            if moved == 0 {
                break;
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

/// What one candidate normal map is scored against.
struct Search<'a> {
    capture: &'a Capture,
    inputs: &'a [usize],
    model: &'a dyn Reflectance,
    observed: &'a [Vec<Option<f64>>],
    energy: &'a [f64],
    start: &'a [[f32; 3]],
    settings: &'a RefineSettings,
}

impl Search<'_> {
    /// Every pixel's cost under the normals of `geometry` (infinite where the pixel has no usable
    /// value or the normal strays beyond the largest tilt).
    fn costs(&self, geometry: &Geometry) -> Vec<f64> {
        let n = geometry.len();
        // Per pixel Σ v², Σ v q, Σ q² over the usable inputs.
        let mut sums = vec![[0.0f64; 3]; n];
        for (&i, seen) in self.inputs.iter().zip(self.observed) {
            let light = &self.capture.images[i].light;
            let predicted = render(self.model, &self.capture.camera, geometry, light, None);
            for (p, value) in seen.iter().enumerate() {
                if let (true, Some(v)) = (geometry.mask[p], value) {
                    let q = predicted[p];
                    let q = (q[0] + q[1] + q[2]) as f64 / 3.0;
                    let s = &mut sums[p];
                    s[0] += v * v;
                    s[1] += v * q;
                    s[2] += q * q;
                }
            }
        }
        (0..n)
            .map(|p| {
                let away = angle_deg(geometry.normal[p], self.start[p]);
                if !geometry.mask[p] || self.energy[p] <= 0.0 || away > self.settings.max_tilt_deg {
                    return f64::INFINITY;
                }
                let [vv, vq, qq] = sums[p];
                let residual = if qq > 0.0 && vq > 0.0 { vv - vq * vq / qq } else { vv };
                residual.max(0.0) / self.energy[p] + self.settings.prior * away * away
            })
            .collect()
    }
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
pub(crate) mod tests {
    use super::*;
    use crate::synth::geometry::sphere_geometry;
    use refshare_capture::{Camera, CaptureImage, ImageRole, Light};
    use refshare_core::models::Ward;

    /// A Ward sphere photographed under `lights`, every image an input, its normals set to the
    /// true ones tilted `tilt` degrees (towards +x in each pixel's frame); also the true normals.
    pub(crate) fn tilted_sphere(
        size: usize,
        lights: &[(f64, f64, f64)],
        tilt: f64,
    ) -> (Capture, Vec<[f32; 3]>) {
        let geometry = sphere_geometry(size).unwrap();
        let model = Ward { kd: [0.5; 3], ks: [0.3; 3], alpha: 0.15 };
        let images = lights
            .iter()
            .enumerate()
            .map(|(k, &(x, y, z))| {
                let light = Light::directional(Vec3::new(x, y, z).normalize(), [1.0; 3]);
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
        for (n, &m) in capture.geometry.normal.iter_mut().zip(&capture.geometry.mask) {
            if m {
                *n = tilt_normal(Vec3::from_f32(*n), tilt, 0.0).to_f32();
            }
        }
        (capture, truth)
    }

    pub(crate) fn mean_angle(normals: &[[f32; 3]], truth: &[[f32; 3]], mask: &[bool]) -> f64 {
        let angles: Vec<f64> =
            (0..mask.len()).filter(|&p| mask[p]).map(|p| angle_deg(normals[p], truth[p])).collect();
        angles.iter().sum::<f64>() / angles.len() as f64
    }

    pub(crate) const FIVE_LIGHTS: [(f64, f64, f64); 5] =
        [(0.5, 0.3, 0.8), (-0.4, 0.4, 0.8), (0.1, -0.5, 0.85), (0.0, 0.1, 1.0), (-0.3, -0.3, 0.9)];

    #[test]
    fn normals_tilted_off_a_glossy_sphere_come_back_under_its_true_brdf() {
        let model = Ward { kd: [0.5; 3], ks: [0.3; 3], alpha: 0.15 };
        let (capture, truth) = tilted_sphere(48, &FIVE_LIGHTS, 3.0);
        let start = capture.geometry.normal.clone();
        let mask = &capture.geometry.mask;
        let settings = RefineSettings { prior: 1e-6, ..Default::default() };
        let r = refine_normals(&capture, &[0, 1, 2, 3, 4], &model, &start, &settings).unwrap();
        let (before, after) = (mean_angle(&start, &truth, mask), mean_angle(&r.normal, &truth, mask));
        eprintln!("Ward sphere, 5 lights: mean normal error {before:.3}° → {after:.3}°");
        assert!(after < 0.35 * before, "mean error {before:.2}° → {after:.2}°");
        // A strong prior keeps the starting normals.
        let stiff = RefineSettings { prior: 1.0, ..Default::default() };
        let r = refine_normals(&capture, &[0, 1, 2, 3, 4], &model, &start, &stiff).unwrap();
        assert_eq!(r.moved, 0);
    }
}
