//! Photometric stereo: per-pixel normal and albedo from photos under known distant lights.
//!
//! A Lambertian pixel under light `l_i` (unit, towards the light, intensity already divided out)
//! shows `I_i = b · l_i` with `b = ρ n`; three or more lights give `b` by least squares
//! (Woodham 1980) — DiLiGenT's baseline. Real surfaces break the model in two ways that
//! photometric stereo's robust variants reject per pixel: *shadows* (attached or cast: `I_i`
//! far below `b · l_i`, often 0) and *highlights* (far above it).
//!
//! The robust method here is trimmed, iteratively re-weighted least squares in the spirit of the
//! outlier-rejecting methods DiLiGenT compares (Wu et al. 2010; Ikehata et al. 2012): at each
//! pixel, leave out clipped values; fit to the values left after trimming the darkest
//! [`StereoSettings::dark_share`] and the brightest [`StereoSettings::bright_share`]; then
//! [`StereoSettings::rounds`] times refit to the values whose residual is within
//! [`StereoSettings::reject_sigmas`] robust standard deviations (1.4826 × the median absolute
//! residual) and whose predicted shading is positive. At least 3 values (4 when 5 or more are
//! available) always stay. Settings were chosen by their error over the DiLiGenT objects
//! buddha, cow, goblet, pot1, pot2 (docs/RESULTS.md, "photometric stereo").

use rayon::prelude::*;
use refshare_capture::{Camera, Capture, CaptureImage};
use refshare_core::{Error, Result, Vec3};

/// Fewest values at which the darkest are trimmed: among few lights a dark value is as often a
/// grazing light as a shadow, and with 5 values trimming the darkest leaves no room to trim the
/// brightest (4 must stay). Measured at 5 lights on the selection objects (examples/ps_grid):
/// trimming one dark value instead of one bright one cost 27 % on cow, 24 % on goblet and 19 % on
/// pot2 and gained 3 % on buddha and 1 % on pot1.
pub const DARK_TRIM_FROM: usize = 8;

/// Which estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StereoMethod {
    /// Woodham's least squares over every value (clipped ones excepted).
    LeastSquares,
    /// Shadows and highlights rejected per pixel (module docs).
    Robust,
}

/// Settings of [`photometric_stereo`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoSettings {
    /// The estimator.
    pub method: StereoMethod,
    /// Share of each pixel's darkest values left out of the first fit.
    pub dark_share: f64,
    /// Share of each pixel's brightest values left out of the first fit.
    pub bright_share: f64,
    /// Residuals beyond this many robust standard deviations are rejected.
    pub reject_sigmas: f64,
    /// Refits after the first.
    pub rounds: usize,
}

impl Default for StereoSettings {
    fn default() -> Self {
        StereoSettings {
            method: StereoMethod::Robust,
            dark_share: 0.3,
            bright_share: 0.4,
            reject_sigmas: 1.0,
            rounds: 3,
        }
    }
}

/// Normals and albedo from photometric stereo.
#[derive(Clone, Debug)]
pub struct StereoResult {
    /// Unit normals inside the mask (zero where no estimate was possible).
    pub normal: Vec<[f32; 3]>,
    /// Grey albedo `|b|` inside the mask.
    pub albedo: Vec<f32>,
    /// Mask pixels without a normal: fewer than three usable values, or a normal facing away
    /// from the camera.
    pub unsolved: usize,
}

/// Photometric stereo on `capture`'s images `images` (indices), every mask pixel; a capture with
/// polarization pairs on their cross-polarized exposures.
pub fn photometric_stereo(
    capture: &Capture,
    images: &[usize],
    settings: &StereoSettings,
) -> Result<StereoResult> {
    // A capture with polarization pairs is solved on its cross-polarized exposures: diffuse
    // only, what photometric stereo assumes.
    let diffuse = capture.diffuse_part()?;
    let capture = diffuse.as_ref().unwrap_or(capture);
    let g = &capture.geometry;
    let chosen: Vec<&CaptureImage> = images.iter().map(|&i| &capture.images[i]).collect();
    stereo_on(&chosen, &g.mask, &g.position, capture.camera, settings)
}

/// Photometric stereo on `images` at the `mask` pixels; `position` places each pixel for point
/// lights and a perspective `camera`; a normal facing away from the camera is no estimate.
pub fn stereo_on(
    images: &[&CaptureImage],
    mask: &[bool],
    position: &[[f32; 3]],
    camera: Camera,
    settings: &StereoSettings,
) -> Result<StereoResult> {
    if images.len() < 3 {
        return Err(Error::invalid(
            "photometric stereo",
            format!("needs at least 3 photos under different lights, was given {}", images.len()),
        ));
    }
    let centre = position.get(mask.iter().position(|&m| m).unwrap_or(0)).copied().unwrap_or([0.0; 3]);
    let typical: Vec<Vec3> = images.iter().map(|im| im.light.towards(Vec3::from_f32(centre)).0).collect();
    check_lights_span(&typical)?;
    let per_pixel: Vec<Option<([f32; 3], f32)>> = (0..mask.len())
        .into_par_iter()
        .map(|p| {
            if !mask[p] {
                return Some(([0.0; 3], 0.0));
            }
            let at = Vec3::from_f32(position[p]);
            let mut values: Vec<(Vec3, f64)> = Vec::with_capacity(images.len());
            for im in images {
                let px = im.pixels[p];
                let clipped = im.saturation.is_some_and(|s| (0..3).any(|c| px[c] >= s[c]));
                if !clipped && px.iter().all(|v| v.is_finite()) {
                    let (l, scale) = im.light.towards(at);
                    values.push((l, (px[0] + px[1] + px[2]) as f64 / (3.0 * scale)));
                }
            }
            let b = match settings.method {
                StereoMethod::LeastSquares => fit(&values),
                StereoMethod::Robust => robust_fit(values, settings),
            }?;
            let rho = b.length();
            (rho > 0.0 && b.dot(camera.towards(at)) > 0.0).then(|| ((b / rho).to_f32(), rho as f32))
        })
        .collect();
    let unsolved = per_pixel.iter().zip(mask).filter(|(v, &m)| m && v.is_none()).count();
    let (normal, albedo) = per_pixel.into_iter().map(|v| v.unwrap_or(([0.0; 3], 0.0))).unzip();
    Ok(StereoResult { normal, albedo, unsolved })
}

/// Three lights in one plane (or fewer distinct ones) cannot give a normal anywhere.
fn check_lights_span(lights: &[Vec3]) -> Result<()> {
    let mut m = [[0.0f64; 3]; 3];
    for l in lights {
        let a = l.to_array();
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += a[i] * a[j];
            }
        }
    }
    if crate::sphere::solve3(m, [1.0, 0.0, 0.0]).is_none() {
        return Err(Error::invalid(
            "photometric stereo",
            "the lights' directions lie in one plane: no normal can be found",
        ));
    }
    Ok(())
}

/// Least squares `b` through `(l, I)` pairs; `None` below three or when singular.
fn fit(values: &[(Vec3, f64)]) -> Option<Vec3> {
    if values.len() < 3 {
        return None;
    }
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for (l, i) in values {
        let a = l.to_array();
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] += a[r] * a[c];
            }
            v[r] += a[r] * i;
        }
    }
    crate::sphere::solve3(m, v).map(Vec3::from_array)
}

fn robust_fit(mut values: Vec<(Vec3, f64)>, s: &StereoSettings) -> Option<Vec3> {
    let n = values.len();
    if n < 3 {
        return None;
    }
    let keep_at_least = if n >= 5 { 4 } else { 3 };
    values.sort_by(|a, b| a.1.total_cmp(&b.1));
    let share = if n >= DARK_TRIM_FROM { s.dark_share } else { 0.0 };
    let dark = ((share * n as f64) as usize).min(n - keep_at_least);
    let bright = ((s.bright_share * n as f64) as usize).min(n - keep_at_least - dark);
    let mut b = fit(&values[dark..n - bright]).or_else(|| fit(&values))?;
    for _ in 0..s.rounds {
        let scale = b.length().max(1e-12);
        let mut residuals: Vec<(f64, usize)> = values
            .iter()
            .enumerate()
            .filter(|(_, (l, _))| b.dot(*l) > 0.02 * scale)
            .map(|(k, (l, i))| ((i - b.dot(*l)).abs(), k))
            .collect();
        if residuals.len() < keep_at_least {
            break;
        }
        residuals.sort_by(|a, b| a.0.total_cmp(&b.0));
        let sigma = (1.4826 * residuals[residuals.len() / 2].0).max(1e-3 * scale);
        let within = residuals.iter().filter(|r| r.0 <= s.reject_sigmas * sigma).count().max(keep_at_least);
        let kept: Vec<(Vec3, f64)> = residuals[..within].iter().map(|&(_, k)| values[k]).collect();
        match fit(&kept) {
            Some(next) => b = next,
            None => break,
        }
    }
    Some(b)
}

/// Mean and median angle (degrees) between `estimate` and `truth` over `mask` pixels where
/// both are non-zero; `None` when there is no such pixel.
pub fn angular_error(estimate: &[[f32; 3]], truth: &[[f32; 3]], mask: &[bool]) -> Option<(f64, f64)> {
    let mut angles: Vec<f64> = Vec::new();
    for ((e, t), &m) in estimate.iter().zip(truth).zip(mask) {
        let (e, t) = (Vec3::from_f32(*e), Vec3::from_f32(*t));
        if m && e.length() > 0.0 && t.length() > 0.0 {
            angles.push(e.normalize().dot(t.normalize()).clamp(-1.0, 1.0).acos().to_degrees());
        }
    }
    if angles.is_empty() {
        return None;
    }
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    angles.sort_by(f64::total_cmp);
    Some((mean, angles[angles.len() / 2]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare_capture::{Geometry, ImageRole, Light};

    /// A sphere of albedo 0.6 with a Blinn–Phong highlight (exponent 60, strength 2) under
    /// `lights`: attached shadows where `n·l < 0`, clipped at 1.
    fn glossy_sphere(lights: &[Vec3]) -> Capture {
        let (w, h) = (64, 64);
        let mut mask = vec![false; w * h];
        let mut normal = vec![[0.0f32; 3]; w * h];
        for i in 0..w * h {
            let (x, y) = (((i % w) as f64 + 0.5) / 32.0 - 1.0, 1.0 - ((i / w) as f64 + 0.5) / 32.0);
            let z2 = 1.0 - x * x - y * y;
            if z2 > 0.01 {
                mask[i] = true;
                normal[i] = [x as f32, y as f32, z2.sqrt() as f32];
            }
        }
        let images = lights
            .iter()
            .enumerate()
            .map(|(k, &l)| {
                let pixels = normal
                    .iter()
                    .map(|n| {
                        let n = Vec3::from_f32(*n);
                        let half = (l + Vec3::Z).normalize();
                        let lit = n.dot(l).max(0.0);
                        let v = 0.6 * lit + if lit > 0.0 { 2.0 * n.dot(half).max(0.0).powi(60) } else { 0.0 };
                        [v.min(1.0) as f32; 3]
                    })
                    .collect();
                CaptureImage {
                    name: format!("{k}.png"),
                    path: format!("{k}.png").into(),
                    role: ImageRole::Input,
                    light: Light::directional(l, [1.0; 3]),
                    pixels,
                    saturation: Some([1.0; 3]),
                    cross_polarized: None,
                }
            })
            .collect();
        Capture {
            source: "sphere".into(),
            camera: Camera::CANONICAL,
            geometry: Geometry::image_plane(w, h, mask, normal),
            images,
            notes: Vec::new(),
        }
    }

    fn ring_of_lights(count: usize, elevation_deg: f64) -> Vec<Vec3> {
        let z = elevation_deg.to_radians().sin();
        (0..count)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / count as f64;
                let r = (1.0 - z * z).sqrt();
                Vec3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    }

    #[test]
    fn robust_rejects_shadows_and_highlights_where_least_squares_cannot() {
        let mut lights = ring_of_lights(12, 40.0);
        lights.extend(ring_of_lights(6, 70.0));
        let c = glossy_sphere(&lights);
        let all: Vec<usize> = (0..c.images.len()).collect();
        let error = |method| {
            let s = StereoSettings { method, ..Default::default() };
            let r = photometric_stereo(&c, &all, &s).unwrap();
            angular_error(&r.normal, &c.geometry.normal, &c.geometry.mask).unwrap().0
        };
        let (ls, robust) = (error(StereoMethod::LeastSquares), error(StereoMethod::Robust));
        eprintln!("glossy sphere, 18 lights: robust {robust:.3}°, least squares {ls:.3}°");
        assert!(robust < 1.0 && robust < 0.25 * ls, "robust {robust:.2}°, least squares {ls:.2}°");
    }

    #[test]
    fn lambertian_pixels_are_exact_for_both() {
        let lights = ring_of_lights(5, 50.0);
        let mut c = glossy_sphere(&lights);
        // Lambertian and unshadowed: only the pixels every light reaches.
        for (p, n) in c.geometry.normal.clone().iter().enumerate() {
            let n = Vec3::from_f32(*n);
            c.geometry.mask[p] &= lights.iter().all(|l| n.dot(*l) > 0.05);
            for (im, l) in c.images.iter_mut().zip(&lights) {
                im.pixels[p] = [(0.6 * n.dot(*l).max(0.0)) as f32; 3];
            }
        }
        let all: Vec<usize> = (0..5).collect();
        for method in [StereoMethod::LeastSquares, StereoMethod::Robust] {
            let r = photometric_stereo(&c, &all, &StereoSettings { method, ..Default::default() }).unwrap();
            let (mean, _) = angular_error(&r.normal, &c.geometry.normal, &c.geometry.mask).unwrap();
            assert!(mean < 0.01, "{method:?}: {mean}°");
        }
    }

    #[test]
    fn coplanar_or_too_few_lights_are_errors() {
        let c = glossy_sphere(&ring_of_lights(4, 0.0));
        let e = photometric_stereo(&c, &[0, 1, 2, 3], &StereoSettings::default()).unwrap_err().to_string();
        assert!(e.contains("one plane"), "{e}");
        let e = photometric_stereo(&c, &[0, 1], &StereoSettings::default()).unwrap_err().to_string();
        assert!(e.contains("at least 3"), "{e}");
    }
}
