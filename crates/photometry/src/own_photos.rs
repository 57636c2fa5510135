//! From one's own photos to a capture's lights and normals: the lights table from a mirror ball
//! (and a matte ball), and a capture's normals replaced by photometric stereo.

use crate::calibrate::{calibrate_intensities, calibrate_lights, SphereFrames};
use crate::sphere::Projection;
use crate::stereo::{photometric_stereo, StereoResult, StereoSettings};
use refshare_capture::pairing::pair;
use refshare_capture::photos::LightRow;
use refshare_capture::Capture;
use refshare_core::{Error, Result, Vec3};

/// A lights table from a mirror ball's frames, with intensities from a matte ball's when given
/// (paired with the mirror frames by number or order). Rows are named after the mirror frames.
pub fn lights_from_balls(
    mirror: &SphereFrames,
    matte: Option<&SphereFrames>,
    projection: Projection,
) -> Result<Vec<LightRow>> {
    let lights = calibrate_lights(mirror, projection)?;
    let mut rows: Vec<LightRow> = lights
        .iter()
        .map(|l| LightRow { file: l.file.clone(), direction: l.direction, intensity: [1.0; 3] })
        .collect();
    let Some(matte) = matte else { return Ok(rows) };
    let (pairs, _) = pair(&matte.names(), &mirror.names(), &matte.dir.display().to_string())?;
    let directions: Vec<Vec3> = pairs.iter().map(|&j| rows[j].direction).collect();
    let fits = calibrate_intensities(matte, &directions, projection)?;
    for (fit, &j) in fits.iter().zip(&pairs) {
        rows[j].intensity = fit.intensity.map(|c| c as f32);
    }
    Ok(rows)
}

/// Write a lights table (`file x y z r g b` per row), atomically.
pub fn write_lights_table(path: &std::path::Path, rows: &[LightRow], header: &str) -> Result<()> {
    let mut text = String::new();
    for line in header.lines() {
        text.push_str(&format!("# {line}\n"));
    }
    text.push_str("# file x y z r g b  (direction towards the light: x right, y up, z towards the camera)\n");
    for r in rows {
        let d = r.direction;
        let i = r.intensity;
        text.push_str(&format!(
            "{} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6}\n",
            r.file, d.x, d.y, d.z, i[0], i[1], i[2]
        ));
    }
    refshare_capture::fsutil::atomic_write(path, |out| std::io::Write::write_all(out, text.as_bytes()))
}

/// A capture of `photos` (unmarked, lit) whose normals come from photometric stereo: `choose`
/// picks the photos that shape the normals (given a capture whose normals are not known yet —
/// it may read only the images and their lights), `settings` says how.
pub fn stereo_capture(
    source: &std::path::Path,
    photos: Vec<refshare_capture::CaptureImage>,
    (width, height): (usize, usize),
    mask: Vec<bool>,
    choose: impl FnOnce(&Capture) -> Result<Vec<usize>>,
    settings: &StereoSettings,
) -> Result<(Capture, Vec<usize>, StereoResult)> {
    // Facing the camera until photometric stereo says otherwise: only `choose` sees these.
    let unknown: Vec<[f32; 3]> = mask.iter().map(|&m| if m { [0.0, 0.0, 1.0] } else { [0.0; 3] }).collect();
    let geometry = refshare_capture::Geometry::image_plane(width, height, mask, unknown);
    let capture = refshare_capture::photos::orthographic_capture(source, geometry, photos)?;
    let used = choose(&capture)?;
    let (capture, result) = with_stereo_normals(capture, &used, settings)?;
    Ok((capture, used, result))
}

/// `capture` with its normals replaced by photometric stereo over `images`; pixels without an
/// estimate leave the mask, counted in the capture's notes.
pub fn with_stereo_normals(
    mut capture: Capture,
    images: &[usize],
    settings: &StereoSettings,
) -> Result<(Capture, StereoResult)> {
    let result = photometric_stereo(&capture, images, settings)?;
    let g = &mut capture.geometry;
    for (p, n) in result.normal.iter().enumerate() {
        if g.mask[p] {
            if n.iter().all(|&c| c == 0.0) {
                g.mask[p] = false;
                g.normal[p] = [0.0; 3];
            } else {
                g.normal[p] = *n;
            }
        }
    }
    if result.unsolved > 0 {
        capture.notes.push(format!(
            "photometric stereo found no normal at {} pixels (fewer than 3 usable photos, or facing away): left out of the mask",
            result.unsolved
        ));
    }
    if g.mask_count() == 0 {
        return Err(Error::invalid("photometric stereo", "no pixel of the mask got a normal"));
    }
    capture.validate()?;
    Ok((capture, result))
}
