//! The lights of `refshare render` (one, a lights file, an orbit; directional or point, coloured),
//! its `--exposure`, and batch rendering: many lights, one image each, the geometry read once and
//! the files written on a second thread while the next image renders.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::checks::describe_light;
use refshare::capture::{Camera, CaptureGeometry, Geometry, Light, LightKind};
use refshare_core::Vec3;
use std::path::{Path, PathBuf};

/// Most lights one `render` call takes (a lights file or `--orbit`): a guard against a typo
/// writing millions of files.
pub const MAX_LIGHTS: usize = 100_000;

/// One light to render, with what to call it in messages.
#[derive(Clone, Debug)]
pub struct NamedLight {
    /// The light.
    pub light: Light,
    /// Where it came from, for messages.
    pub from: String,
}

/// `--exposure`: a number, or `auto` (the capture previews' exposure).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    /// The exposure of the capture's previews (the default).
    Auto,
    /// This factor.
    Fixed(f32),
}

/// Parse `--exposure E|auto`.
pub fn parse_exposure(text: Option<&str>) -> Result<Exposure> {
    let Some(text) = text.map(str::trim) else { return Ok(Exposure::Auto) };
    if text.eq_ignore_ascii_case("auto") {
        return Ok(Exposure::Auto);
    }
    match text.parse::<f32>() {
        Ok(e) if e.is_finite() && e > 0.0 => Ok(Exposure::Fixed(e)),
        _ => bail!("--exposure: `{text}` is neither `auto` nor a finite number > 0"),
    }
}

/// The exposure to write previews with: `auto` is the capture previews' exposure, recorded in the
/// manifest; a capture that does not record it (DiLiGenT, older manifests) is read in full for it.
pub fn resolve_exposure(exposure: Exposure, scene: &CaptureGeometry, dir: &Path) -> Result<f32> {
    match (exposure, scene.preview_exposure) {
        (Exposure::Fixed(e), _) => Ok(e),
        (Exposure::Auto, Some(e)) => Ok(e),
        (Exposure::Auto, None) => {
            eprintln!(
                "[render] reading the capture's images for the preview exposure (pass --exposure E to skip)"
            );
            Ok(util::load_capture(dir)?.preview_exposure())
        }
    }
}

/// Luminance that the 99th percentile of an environment render's object pixels maps to.
pub const ENVMAP_PREVIEW_LEVEL: f32 = 0.9;

/// The `--exposure auto` of a render under an environment map, from the rendered image itself
/// (the capture's exposure is for its point lights, and a map's total light is unrelated to
/// theirs): `0.9 / Y₉₉`, with `Y = 0.2126 R + 0.7152 G + 0.0722 B` per pixel inside `mask` and
/// `Y₉₉` its 99th percentile ([`refshare::stats::quantile`]); 1 when `Y₉₉` is 0 or not finite.
pub fn envmap_exposure(pixels: &[[f32; 3]], mask: &[bool]) -> f32 {
    let mut luminance: Vec<f32> = pixels
        .iter()
        .zip(mask)
        .filter(|(_, &m)| m)
        .map(|(p, _)| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2])
        .collect();
    let p99 = refshare::stats::quantile(&mut luminance, 0.99);
    if p99 > 0.0 && p99.is_finite() {
        ENVMAP_PREVIEW_LEVEL / p99
    } else {
        1.0
    }
}

/// Parse `--intensity R,G,B` (or one number for all channels); each channel finite and > 0.
pub fn parse_intensity(text: Option<&str>) -> Result<[f32; 3]> {
    let Some(text) = text else { return Ok([1.0; 3]) };
    let values: Vec<f32> = text
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .with_context(|| format!("--intensity: `{text}` is not one number or R,G,B"))?;
    let rgb = match values[..] {
        [v] => [v; 3],
        [r, g, b] => [r, g, b],
        _ => bail!("--intensity: `{text}` is not one number or three comma-separated numbers R,G,B"),
    };
    if !rgb.iter().all(|c| c.is_finite() && *c > 0.0) {
        bail!("--intensity: `{text}`: every channel must be a finite number > 0");
    }
    Ok(rgb)
}

/// Parse a lights file: one light per line, `#` comments, fields separated by spaces, tabs or
/// commas: `[directional] X Y Z [R G B]` (direction towards the light, normalized) or
/// `point X Y Z [R G B]` (position). Intensity 1 when no colour is given.
pub fn parse_lights_file(path: &Path) -> Result<Vec<NamedLight>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("--lights: cannot read {}", path.display()))?;
    let mut lights = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let at = || format!("--lights: {} line {}", path.display(), i + 1);
        let light = parse_light_row(line).with_context(at)?;
        lights.push(NamedLight {
            from: format!("{} (line {} of {})", describe_light(&light.kind), i + 1, path.display()),
            light,
        });
        if lights.len() > MAX_LIGHTS {
            bail!("--lights: {} has more than {MAX_LIGHTS} lights", path.display());
        }
    }
    if lights.is_empty() {
        bail!(
            "--lights: {} lists no light (one `[directional|point] X Y Z [R G B]` per line)",
            path.display()
        );
    }
    Ok(lights)
}

fn parse_light_row(line: &str) -> Result<Light> {
    let mut fields: Vec<&str> =
        line.split(|c: char| c.is_whitespace() || c == ',').filter(|f| !f.is_empty()).collect();
    let keyword =
        fields.first().filter(|f| f.starts_with(char::is_alphabetic)).map(|f| f.to_ascii_lowercase());
    let point = match keyword.as_deref() {
        Some("point") => true,
        Some("directional") | None => false,
        Some(other) => bail!("`{other}` is not `directional` or `point`"),
    };
    if keyword.is_some() {
        fields.remove(0);
    }
    if fields.len() != 3 && fields.len() != 6 {
        bail!("`{line}`: expected X Y Z or X Y Z R G B, found {} numbers", fields.len());
    }
    let numbers: Vec<f64> = fields
        .iter()
        .map(|f| f.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .with_context(|| format!("`{line}`: not all fields are finite numbers"))?;
    let v = Vec3::new(numbers[0], numbers[1], numbers[2]);
    let intensity =
        if numbers.len() == 6 { [numbers[3] as f32, numbers[4] as f32, numbers[5] as f32] } else { [1.0; 3] };
    if !intensity.iter().all(|c| c.is_finite() && *c > 0.0) {
        bail!("`{line}`: intensities must be finite and > 0");
    }
    if point {
        return Ok(Light { kind: LightKind::Point { position: v }, intensity });
    }
    let direction =
        v.try_normalize().with_context(|| format!("`{line}`: the direction is the zero vector"))?;
    Ok(Light::directional(direction, intensity))
}

/// `n` lights turned about the camera's axis (`+z` for the canonical camera) by `360°·i/n`,
/// starting at `start`: a turntable's light path, the object and camera still.
pub fn orbit(start: &NamedLight, camera: &Camera, n: usize) -> Result<Vec<NamedLight>> {
    if n == 0 || n > MAX_LIGHTS {
        bail!("--orbit: {n} is not in 1..={MAX_LIGHTS}");
    }
    let axis = match *camera {
        Camera::Orthographic { direction } => direction,
        Camera::Perspective { position } => position.try_normalize().unwrap_or(Vec3::Z),
    };
    Ok((0..n)
        .map(|i| {
            let degrees = 360.0 * i as f64 / n as f64;
            let turn = |v: Vec3| rotate_about(v, axis, degrees);
            let kind = match start.light.kind {
                LightKind::Directional { direction } => LightKind::Directional { direction: turn(direction) },
                LightKind::Point { position } => LightKind::Point { position: turn(position) },
            };
            let light = Light { kind, intensity: start.light.intensity };
            NamedLight { from: format!("{} (orbit {i}/{n}, {degrees:.1}°)", describe_light(&kind)), light }
        })
        .collect())
}

/// `v` rotated by `degrees` about the unit `axis` (Rodrigues; right-handed).
fn rotate_about(v: Vec3, axis: Vec3, degrees: f64) -> Vec3 {
    let (sin, cos) = degrees.to_radians().sin_cos();
    v * cos + axis.cross(v) * sin + axis * (axis.dot(v) * (1.0 - cos))
}

/// Pixels inside the mask that both see the camera (`n·v > 0`) and are lit (`n·l > 0`): what a
/// render shows besides a model's ambient term.
pub fn lit_and_seen(geometry: &Geometry, camera: &Camera, light: &Light) -> usize {
    (0..geometry.len())
        .filter(|&i| {
            geometry.mask[i] && {
                let n = Vec3::from_f32(geometry.normal[i]);
                let p = Vec3::from_f32(geometry.position[i]);
                n.dot(camera.towards(p)) > 0.0 && n.dot(light.towards(p).0) > 0.0
            }
        })
        .count()
}

/// The files of frame `index` of `count`: `--out`'s stem with `-NNN` appended (one frame: `--out`
/// itself), in `--out`'s format and the other one.
pub fn frame_paths(out: &Path, index: usize, count: usize) -> (PathBuf, PathBuf) {
    let path = if count == 1 {
        out.to_path_buf()
    } else {
        let digits = (count - 1).to_string().len().max(3);
        let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let ext = out.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
        out.with_file_name(format!("{stem}-{index:0digits$}.{ext}"))
    };
    (path.with_extension("exr"), path.with_extension("png"))
}

/// Time spent per stage of a render, for the line `render` prints (and its benchmark parses).
#[derive(Clone, Copy, Debug, Default)]
pub struct Split {
    /// Reading the model and the capture's geometry.
    pub load: f64,
    /// Shading (all frames).
    pub render: f64,
    /// Encoding and writing the files (all frames; overlapped with shading for several frames).
    pub write: f64,
    /// The largest radiance of any channel in any frame.
    pub peak: f32,
}

impl Split {
    /// `load 0.012 s, render 0.050 s, write 0.020 s`.
    pub fn line(&self) -> String {
        format!("load {:.3} s, render {:.3} s, write {:.3} s", self.load, self.render, self.write)
    }
}

/// `(first light, count)` of each batch: batches of `full` lights when there are at least two
/// full ones, else one light at a time. A batch is written only once all of it is shaded, and
/// with a single batch nothing overlaps: `--orbit 30` ran at 5.8 frames/s in one batch against
/// 6.5 one by one (512², 2000 centres, this 2-core machine).
fn batches(lights: usize, full: usize) -> Vec<(usize, usize)> {
    let per = if lights >= 2 * full { full.max(1) } else { 1 };
    (0..lights).step_by(per).map(|s| (s, per.min(lights - s))).collect()
}

/// Shades a batch of lights: one image per light, in order.
pub type RenderBatch<'a> = dyn Fn(&[Light]) -> Vec<Vec<[f32; 3]>> + Sync + 'a;

/// Render the lights in batches ([`refshare::render::batch_size`]; a batch shades each pixel's
/// lights together) and write each frame (EXR + PNG) on a second thread while the next batch
/// renders. `render_some` shades a batch, one image per light. Frames that show nothing get a
/// warning.
pub fn render_frames(
    lights: &[NamedLight],
    out: &Path,
    size: (usize, usize),
    exposure: f32,
    render_some: &RenderBatch<'_>,
    shows_anything: &dyn Fn(&Light) -> bool,
) -> Result<Split> {
    let (tx, rx) = std::sync::mpsc::sync_channel::<(usize, Vec<[f32; 3]>)>(2);
    let mut split = Split::default();
    let write_all = move || -> Result<f64> {
        let mut seconds = 0.0;
        for (i, pixels) in rx {
            let start = std::time::Instant::now();
            let (exr, png) = frame_paths(out, i, lights.len());
            // The two encoders side by side: each is one thread's work.
            std::thread::scope(|s| -> Result<()> {
                let preview = s.spawn(|| {
                    refshare::capture::image_io::write_png_preview(&png, size.0, size.1, &pixels, exposure)
                });
                refshare::capture::image_io::write_exr(&exr, size.0, size.1, &pixels)?;
                preview.join().map_err(|_| anyhow::anyhow!("the PNG writer panicked"))??;
                Ok(())
            })?;
            seconds += start.elapsed().as_secs_f64();
        }
        Ok(seconds)
    };
    let bar = util::Progress::new(lights.len() as u64, "render");
    std::thread::scope(|scope| -> Result<()> {
        let writer = scope.spawn(write_all);
        let per_batch = refshare::render::batch_size(size.0 * size.1);
        'batches: for (first, batch) in batches(lights.len(), per_batch) {
            let batch = &lights[first..first + batch];
            for (i, named) in batch.iter().enumerate() {
                if !shows_anything(&named.light) {
                    util::warn(&format!(
                        "frame {}: {} lights no pixel the camera sees",
                        first + i,
                        named.from
                    ));
                }
            }
            let start = std::time::Instant::now();
            let batch_lights: Vec<Light> = batch.iter().map(|named| named.light).collect();
            let frames = render_some(&batch_lights);
            split.render += start.elapsed().as_secs_f64();
            for (i, pixels) in frames.into_iter().enumerate() {
                split.peak = pixels.iter().flatten().fold(split.peak, |a, &b| a.max(b));
                if tx.send((first + i, pixels)).is_err() {
                    break 'batches; // the writer failed: its error is reported below
                }
                bar.inc();
            }
        }
        drop(tx);
        split.write = writer.join().map_err(|_| anyhow::anyhow!("the image writer panicked"))??;
        Ok(())
    })?;
    bar.finish();
    Ok(split)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_rows_parse_kinds_colours_and_refuse_nonsense() {
        let l = parse_light_row("0 0 2").unwrap();
        assert_eq!(l, Light::directional(Vec3::Z, [1.0; 3]));
        let l = parse_light_row("point, 1, 2, 3, 0.5, 1, 2").unwrap();
        assert_eq!(
            l,
            Light {
                kind: LightKind::Point { position: Vec3::new(1.0, 2.0, 3.0) },
                intensity: [0.5, 1.0, 2.0]
            }
        );
        for (row, says) in [
            ("0 0", "found 2"),
            ("0 0 0", "zero vector"),
            ("spot 0 0 1", "spot"),
            ("0 0 1 1 1 0", "> 0"),
            ("0 x 1", "finite"),
        ] {
            let msg = format!("{:#}", parse_light_row(row).unwrap_err());
            assert!(msg.contains(says), "{row}: {msg}");
        }
    }

    #[test]
    fn envmap_exposure_maps_the_99th_percentile_luminance_of_the_object_to_0_9() {
        // 200 object pixels of grey levels 1..=200 and a far brighter background that must not count.
        let mut pixels: Vec<[f32; 3]> = (1..=200).map(|i| [i as f32; 3]).collect();
        let mut mask = vec![true; 200];
        pixels.extend([[1e6f32; 3]; 50]);
        mask.extend([false; 50]);
        // Nearest rank on (200 − 1)·0.99 = 197.01 → the 198th value, 198.
        let e = envmap_exposure(&pixels, &mask);
        assert!((e - 0.9 / 198.0).abs() < 1e-9, "{e}");
        // Luminance, not the brightest channel: pure blue of 1 has Y = 0.0722.
        let e = envmap_exposure(&[[0.0, 0.0, 1.0]], &[true]);
        assert!((e - 0.9 / 0.0722).abs() < 1e-3, "{e}");
        assert_eq!(envmap_exposure(&[[0.0; 3]; 4], &[true; 4]), 1.0, "a black render");
        assert_eq!(envmap_exposure(&[[1.0; 3]], &[false]), 1.0, "no object pixel");
    }

    #[test]
    fn an_orbit_keeps_the_elevation_and_comes_round() {
        let start =
            NamedLight { light: Light::directional(Vec3::new(0.6, 0.0, 0.8), [1.0; 3]), from: String::new() };
        let lights = orbit(&start, &Camera::CANONICAL, 4).unwrap();
        let dirs: Vec<Vec3> = lights
            .iter()
            .map(|l| match l.light.kind {
                LightKind::Directional { direction } => direction,
                LightKind::Point { .. } => unreachable!(),
            })
            .collect();
        for d in &dirs {
            assert!((d.z - 0.8).abs() < 1e-12 && (d.length() - 1.0).abs() < 1e-12);
        }
        // A quarter turn about +z takes +x to +y (right-handed).
        assert!((dirs[1] - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-12, "{:?}", dirs[1]);
        assert!(orbit(&start, &Camera::CANONICAL, 0).is_err());
    }

    #[test]
    fn batches_cover_every_light_once_in_order() {
        for (lights, full) in [(0, 32), (1, 32), (30, 32), (63, 32), (64, 32), (96, 32), (97, 32), (5, 1)] {
            let b = batches(lights, full);
            let flat: Vec<usize> = b.iter().flat_map(|&(s, n)| s..s + n).collect();
            assert_eq!(flat, (0..lights).collect::<Vec<_>>(), "{lights} lights");
        }
        assert_eq!(batches(30, 32).len(), 30);
        assert_eq!(batches(97, 32), [(0, 32), (32, 32), (64, 32), (96, 1)]);
    }

    #[test]
    fn frames_are_numbered_only_when_there_are_several() {
        let out = Path::new("d/r.png");
        assert_eq!(frame_paths(out, 0, 1), (PathBuf::from("d/r.exr"), PathBuf::from("d/r.png")));
        assert_eq!(frame_paths(out, 7, 12).1, PathBuf::from("d/r-007.png"));
        assert_eq!(frame_paths(out, 7, 1200).0, PathBuf::from("d/r-0007.exr"));
    }

    #[test]
    fn exposure_and_intensity_flags() {
        assert_eq!(parse_exposure(None).unwrap(), Exposure::Auto);
        assert_eq!(parse_exposure(Some("AUTO")).unwrap(), Exposure::Auto);
        assert_eq!(parse_exposure(Some("2.5")).unwrap(), Exposure::Fixed(2.5));
        assert!(parse_exposure(Some("-1")).is_err() && parse_exposure(Some("nan")).is_err());
        assert_eq!(parse_intensity(Some("2")).unwrap(), [2.0; 3]);
        assert_eq!(parse_intensity(Some("1,2,3")).unwrap(), [1.0, 2.0, 3.0]);
        assert!(parse_intensity(Some("1,2")).is_err() && parse_intensity(Some("0")).is_err());
    }
}
