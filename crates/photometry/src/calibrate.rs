//! Light directions from a mirror ball, relative intensities from a matte ball.
//!
//! **Directions.** At each pixel of a mirror-ball frame's highlight ([`crate::highlight`]) the
//! ball's normal `n` halves the angle between the camera direction `v` and a direction of the
//! lamp: the mirror reflection `r = 2 (n·v) n − v`. The light is the brightness-weighted mean of
//! `r` over the highlight's pixels, normalized. Averaging directions rather than pixel positions
//! matters: under an orthographic camera equal image areas of the ball reflect equal solid
//! angles (`dω = 4 dA / R²`), so the mean over a round lamp's pixels is its axis, where the
//! image centroid of a large highlight is biased by the ball's foreshortening. What limits the
//! precision in practice is the highlight's size in pixels: a clipped plateau of a few dozen
//! pixels locates its centre to about 0.1–0.2 px (docs/method.md §5 has measurements).
//!
//! **Intensities.** A matte (Lambertian) ball of albedo `ρ` under light `k` of intensity `E_k`
//! shows `I = E_k ρ (n·l_k)`. Per light and channel, `E_k ρ` is the least-squares fit over the
//! ball's lit pixels (`n·l > 0.2`, away from the rim, none clipped, none black), refitted once
//! without the pixels whose ratio to the fit is beyond 3 robust standard deviations (a sheen, a
//! speck). The ball is taken as neutral grey: each channel is divided by its mean over the
//! lights, so the intensities are relative, with mean 1 per channel.

use crate::highlight::{find_highlight, Highlight};
use crate::sphere::{Disc, Projection, SphereView};
use refshare_capture::image_io::{read_image, Encoding, RgbImage};
use refshare_capture::pairing::{file_name, find_mask, list_photos};
use refshare_core::{Error, Result, Vec3};
use std::path::{Path, PathBuf};

/// Frames of a calibration sphere: its photos, its mask and the disc fitted to it.
#[derive(Clone, Debug)]
pub struct SphereFrames {
    /// The folder.
    pub dir: PathBuf,
    /// The mask the disc was fitted to.
    pub mask: PathBuf,
    /// The disc.
    pub disc: Disc,
    /// The photos (path, linear RGB), sorted by the number in their names.
    pub frames: Vec<(PathBuf, RgbImage)>,
}

impl SphereFrames {
    /// Read the photos of `dir` and fit the sphere's disc to `mask` (default: the folder's file
    /// named `*mask*`).
    pub fn read(dir: &Path, mask: Option<&Path>, encoding: Encoding) -> Result<SphereFrames> {
        let mask = find_mask(dir, mask)?.ok_or_else(|| {
            Error::invalid(
                "mask",
                format!(
                    "no mask of the ball in {}: put a file named *mask* there, or name one",
                    dir.display()
                ),
            )
        })?;
        refshare_capture::image_io::check_lossless_mask(&mask)?;
        let m = read_image(&mask, Encoding::Linear)?;
        if m.pixels.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::format(&mask, "the mask has non-finite values"));
        }
        let top = m.pixels.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
        if top <= 0.0 {
            return Err(Error::format(&mask, "the mask is empty"));
        }
        let coverage: Vec<f32> =
            m.pixels.iter().map(|p| (p[0].max(p[1]).max(p[2]) / top).clamp(0.0, 1.0)).collect();
        let disc = Disc::fit(&coverage, m.width, m.height, &mask)?;
        let mut frames = Vec::new();
        for path in list_photos(dir, Some(&mask))? {
            let img = read_image(&path, encoding)?;
            if (img.width, img.height) != (m.width, m.height) {
                return Err(Error::format(
                    &path,
                    format!("photo is {}x{}, its mask {}x{}", img.width, img.height, m.width, m.height),
                ));
            }
            frames.push((path, img));
        }
        Ok(SphereFrames { dir: dir.to_path_buf(), mask, disc, frames })
    }

    /// The frames' file names.
    pub fn names(&self) -> Vec<String> {
        self.frames.iter().map(|(p, _)| file_name(p)).collect()
    }
}

/// One light found on the mirror ball.
#[derive(Clone, Debug)]
pub struct CalibratedLight {
    /// The frame's file name.
    pub file: String,
    /// Unit direction towards the light (capture frame).
    pub direction: Vec3,
    /// Where its highlight was.
    pub highlight: Highlight,
}

/// Light directions from mirror-ball frames.
pub fn calibrate_lights(ball: &SphereFrames, projection: Projection) -> Result<Vec<CalibratedLight>> {
    let view = SphereView::new(ball.disc, projection);
    ball.frames
        .iter()
        .map(|(path, img)| {
            let lum: Vec<f32> = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) / 3.0).collect();
            let clip = img.bit_depth.default_saturation();
            let highlight = find_highlight(&lum, img.width, ball.disc, clip, path)?;
            let mut sum = Vec3::new(0.0, 0.0, 0.0);
            for &(x, y, w) in &highlight.members {
                sum = sum + mean_reflection(&view, x, y) * w;
            }
            let direction = sum
                .try_normalize()
                .ok_or_else(|| Error::format(path, "the highlight lies outside the ball's disc"))?;
            Ok(CalibratedLight { file: file_name(path), direction, highlight })
        })
        .collect()
}

/// The mirror reflection of the view direction averaged over the pixel centred at `(x, y)`
/// (4 × 4 points: a pixel of a small highlight spans a good part of a degree).
fn mean_reflection(view: &SphereView, x: f64, y: f64) -> Vec3 {
    let mut sum = Vec3::new(0.0, 0.0, 0.0);
    for s in 0..16 {
        let (dx, dy) = (((s % 4) as f64 + 0.5) / 4.0 - 0.5, ((s / 4) as f64 + 0.5) / 4.0 - 0.5);
        if let Some((n, v)) = view.normal_and_view(x + dx, y + dy) {
            sum = sum + (n * (2.0 * n.dot(v)) - v);
        }
    }
    sum / 16.0
}

/// Pixels of the matte ball's rim left out (its normals are least certain there).
pub const MATTE_RIM: f64 = 3.0;
/// The smallest `n·l` a matte-ball pixel is used at (near the terminator, small normal errors
/// are large relative errors).
pub const MIN_SHADING: f64 = 0.2;
/// Fewest usable pixels, as a share of the ball, for a light's intensity.
pub const MIN_LIT_SHARE: f64 = 0.02;

/// One light's fit on the matte ball.
#[derive(Clone, Copy, Debug)]
pub struct IntensityFit {
    /// Relative intensity per channel (mean 1 per channel over the lights).
    pub intensity: [f64; 3],
    /// Pixels used.
    pub pixels: usize,
    /// RMS of the fit's relative residual (how Lambertian the ball looked).
    pub relative_rms: f64,
}

/// Relative intensities from matte-ball frames, `lights[i]` being frame `i`'s direction.
pub fn calibrate_intensities(
    ball: &SphereFrames,
    lights: &[Vec3],
    projection: Projection,
) -> Result<Vec<IntensityFit>> {
    if lights.len() != ball.frames.len() {
        return Err(Error::invalid(
            "lights",
            format!("{} directions for {} matte-ball photos", lights.len(), ball.frames.len()),
        ));
    }
    let view = SphereView::new(ball.disc, projection);
    let mut fits = ball
        .frames
        .iter()
        .zip(lights)
        .map(|((path, img), &l)| fit_one_light(&view, img, l, path))
        .collect::<Result<Vec<_>>>()?;
    for c in 0..3 {
        let mean = fits.iter().map(|f| f.intensity[c]).sum::<f64>() / fits.len() as f64;
        fits.iter_mut().for_each(|f| f.intensity[c] /= mean);
    }
    Ok(fits)
}

fn fit_one_light(view: &SphereView, img: &RgbImage, l: Vec3, path: &Path) -> Result<IntensityFit> {
    let disc = view.disc();
    let clip = img.bit_depth.default_saturation().map(|s| 0.98 * s);
    let mut samples: Vec<(f64, [f64; 3])> = Vec::new();
    let mut ball_pixels = 0usize;
    for (i, p) in img.pixels.iter().enumerate() {
        let (x, y) = ((i % img.width) as f64 + 0.5, (i / img.width) as f64 + 0.5);
        if !disc.contains(x, y, MATTE_RIM) {
            continue;
        }
        ball_pixels += 1;
        let Some((n, _)) = view.normal_and_view(x, y) else { continue };
        let s = n.dot(l);
        let clipped = clip.is_some_and(|c| p.iter().any(|&v| v >= c));
        if s >= MIN_SHADING && !clipped && p.iter().all(|&v| v > 0.0 && v.is_finite()) {
            samples.push((s, p.map(|v| v as f64)));
        }
    }
    let needed = ((MIN_LIT_SHARE * ball_pixels as f64).ceil() as usize).max(50);
    if samples.len() < needed {
        return Err(Error::format(
            path,
            format!(
                "the matte ball is in shadow or clipped under this light: {} usable pixels, {needed} needed",
                samples.len()
            ),
        ));
    }
    let mut e = least_squares(&samples);
    let lum = |p: &[f64; 3]| p[0] + p[1] + p[2];
    let ratios: Vec<f64> = samples.iter().map(|(s, p)| lum(p) / (lum(&e) * s)).collect();
    let centre = median(ratios.clone());
    let spread = 1.4826 * median(ratios.iter().map(|r| (r - centre).abs()).collect());
    let keep: Vec<(f64, [f64; 3])> = samples
        .iter()
        .zip(&ratios)
        .filter(|(_, r)| (*r - 1.0).abs() <= 3.0 * spread.max(1e-3))
        .map(|(s, _)| *s)
        .collect();
    if keep.len() >= needed {
        e = least_squares(&keep);
    }
    let used = if keep.len() >= needed { &keep } else { &samples };
    let rel: f64 =
        used.iter().map(|(s, p)| (lum(p) / (lum(&e) * s) - 1.0).powi(2)).sum::<f64>() / used.len() as f64;
    if lum(&e).is_nan() || lum(&e) <= 0.0 {
        return Err(Error::format(path, "the matte ball is black under this light"));
    }
    Ok(IntensityFit { intensity: e, pixels: used.len(), relative_rms: rel.sqrt() })
}

fn least_squares(samples: &[(f64, [f64; 3])]) -> [f64; 3] {
    let ss: f64 = samples.iter().map(|(s, _)| s * s).sum();
    let mut e = [0.0; 3];
    for (s, p) in samples {
        for c in 0..3 {
            e[c] += s * p[c] / ss;
        }
    }
    e
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare_capture::BitDepth;

    const W: usize = 240;
    const H: usize = 200;
    const BALL: Disc = Disc { cx: 121.4, cy: 97.8, r: 90.3 };

    fn lights() -> Vec<Vec3> {
        [(0.3, 0.4, 0.866), (-0.5, 0.1, 0.86), (0.05, -0.6, 0.8), (0.0, 0.0, 1.0), (0.7, -0.2, 0.68)]
            .iter()
            .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
            .collect()
    }

    /// A photo of the sphere, 6×6 supersampled; `shade(n, v)` gives a point's radiance, clipped at 1
    /// and quantized to 8 bits like a camera's output.
    fn photo(shade: impl Fn(Vec3, Vec3) -> f64) -> RgbImage {
        let view = SphereView::new(BALL, Projection::Orthographic);
        let pixels = (0..W * H)
            .map(|i| {
                let (c, r) = ((i % W) as f64, (i / W) as f64);
                let mut sum = 0.0;
                for s in 0..36 {
                    let (x, y) = (c + ((s % 6) as f64 + 0.5) / 6.0, r + ((s / 6) as f64 + 0.5) / 6.0);
                    sum += view.normal_and_view(x, y).map_or(0.02, |(n, v)| shade(n, v));
                }
                let v = ((sum / 36.0).min(1.0) * 255.0).round() as f32 / 255.0;
                [v; 3]
            })
            .collect();
        RgbImage { width: W, height: H, pixels, bit_depth: BitDepth::U8 }
    }

    fn frames(shade: impl Fn(usize, Vec3, Vec3) -> f64) -> SphereFrames {
        let frames = (0..lights().len())
            .map(|k| (PathBuf::from(format!("ball.{k}.png")), photo(|n, v| shade(k, n, v))))
            .collect();
        SphereFrames { dir: PathBuf::from("balls"), mask: PathBuf::from("mask.png"), disc: BALL, frames }
    }

    #[test]
    fn mirror_ball_lights_are_found_within_a_quarter_degree() {
        // A round lamp of 3° angular radius (a 30 cm shade at 3 m), 20× brighter than clipping,
        // over a dim room: its highlight is a few pixels across, as on a real ball.
        let lamp = (3.0f64).to_radians().cos();
        let ball = frames(|k, n, v| {
            let r = n * (2.0 * n.dot(v)) - v;
            if r.dot(lights()[k]) >= lamp {
                20.0
            } else {
                0.03 + 0.02 * r.y
            }
        });
        let found = calibrate_lights(&ball, Projection::Orthographic).unwrap();
        for (f, truth) in found.iter().zip(lights()) {
            let err = f.direction.dot(truth).clamp(-1.0, 1.0).acos().to_degrees();
            eprintln!(
                "{}: {err:.3}° off, {} px at {:.2},{:.2}",
                f.file,
                f.highlight.members.len(),
                f.highlight.x,
                f.highlight.y
            );
            assert!(f.highlight.clipped);
        }
        for (f, truth) in found.iter().zip(lights()) {
            let err = f.direction.dot(truth).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(err < 0.25, "{}: {err:.3}° off", f.file);
        }
    }

    #[test]
    fn matte_ball_intensities_are_relative_and_within_a_percent() {
        let power = [[1.0, 0.9, 0.8], [1.4, 1.4, 1.4], [0.7, 0.75, 0.8], [1.1, 1.0, 1.2], [0.9, 0.9, 1.0]];
        let ball = frames(|k, n, _| 0.45 * power[k][0] * n.dot(lights()[k]).max(0.0));
        // The test image is grey: fit channel 0 against its truth.
        let fits = calibrate_intensities(&ball, &lights(), Projection::Orthographic).unwrap();
        let mean: f64 = power.iter().map(|p| p[0]).sum::<f64>() / power.len() as f64;
        for (fit, p) in fits.iter().zip(power) {
            let rel = fit.intensity[0] / (p[0] / mean) - 1.0;
            assert!(rel.abs() < 0.01, "{fit:?} vs {}", p[0] / mean);
        }
    }

    #[test]
    fn a_matte_ball_in_shadow_is_an_error_naming_the_photo() {
        let ball = frames(|k, n, _| if k == 2 { 0.0 } else { 0.5 * n.dot(lights()[k]).max(0.0) });
        let e = calibrate_intensities(&ball, &lights(), Projection::Orthographic).unwrap_err().to_string();
        assert!(e.contains("ball.2.png") && e.contains("in shadow"), "{e}");
    }
}
