//! The mirror reflection of a light in a photo of a mirror ball: one bright blob, located to a
//! fraction of a pixel.
//!
//! Within the ball (less a rim of [`RIM_MARGIN`] pixels, where grazing reflections of the room
//! pile up), the brightness is thresholded halfway between the ball's 95th percentile (the
//! reflected room) and its peak; the connected blob of above-threshold pixels with the most
//! excess brightness is the highlight, and its excess-weighted centroid its position. A clipped
//! highlight is a plateau at the peak: its centroid is the plateau's centre, which is where a
//! round light's reflection is centred. A second blob nearly as bright and as large is refused
//! as "two highlights" (two lamps, or a window), a peak not clearly above the room as "no
//! highlight".

use crate::sphere::Disc;
use refshare_core::{Error, Result};
use std::path::Path;

/// Pixels of the ball's rim left out of the search.
pub const RIM_MARGIN: f64 = 2.0;
/// The peak must be at least this many times the ball's 95th percentile.
pub const MIN_CONTRAST: f32 = 2.0;
/// A second blob with this share of the main blob's excess brightness makes two highlights.
pub const SECOND_BLOB_SHARE: f64 = 0.2;

/// A located highlight.
#[derive(Clone, Debug, PartialEq)]
pub struct Highlight {
    /// Centroid, column direction (pixels).
    pub x: f64,
    /// Centroid, row direction (pixels, down).
    pub y: f64,
    /// Whether the blob reaches the image's clipping level.
    pub clipped: bool,
    /// The blob's pixels: centre `(x, y)` and excess brightness (the centroid's weights).
    pub members: Vec<(f64, f64, f64)>,
}

/// Find the highlight in `luminance` (`width × height`) on the ball `disc`; `clip` is the
/// photo's clipping level (`None`: never clipped); `path` names the photo in errors.
pub fn find_highlight(
    luminance: &[f32],
    width: usize,
    disc: Disc,
    clip: Option<f32>,
    path: &Path,
) -> Result<Highlight> {
    let height = luminance.len() / width.max(1);
    let on_ball: Vec<bool> = (0..luminance.len())
        .map(|i| disc.contains((i % width) as f64 + 0.5, (i / width) as f64 + 0.5, RIM_MARGIN))
        .collect();
    let mut values: Vec<f32> = luminance.iter().zip(&on_ball).filter(|(_, &b)| b).map(|(&v, _)| v).collect();
    if values.is_empty() {
        return Err(Error::format(path, "the ball's disc lies outside the photo"));
    }
    values.sort_by(f32::total_cmp);
    let room = values[values.len() * 95 / 100];
    let peak = *values.last().unwrap_or(&0.0);
    if !peak.is_finite() || !room.is_finite() {
        return Err(Error::format(path, "the photo has non-finite values on the mirror ball"));
    }
    if peak <= 0.0 || peak < MIN_CONTRAST * room {
        return Err(Error::format(
            path,
            format!(
                "no highlight on the mirror ball: its brightest pixel ({peak:.4}) is not {MIN_CONTRAST}× \
                 the reflected room (95th percentile {room:.4})"
            ),
        ));
    }
    let threshold = 0.5 * (room + peak);
    let mut blobs = blobs_above(luminance, width, height, &on_ball, threshold);
    blobs.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    if blobs.is_empty() {
        return Err(Error::format(path, "no highlight on the mirror ball"));
    }
    let main = blobs.remove(0);
    if let Some(second) = blobs.iter().find(|b| b.weight > SECOND_BLOB_SHARE * main.weight) {
        return Err(Error::format(
            path,
            format!(
                "two highlights on the mirror ball, at ({:.1}, {:.1}) and ({:.1}, {:.1}) (pixels): one \
                 light per photo is needed",
                main.x, main.y, second.x, second.y
            ),
        ));
    }
    let clipped = clip.is_some_and(|c| main.peak >= 0.99 * c);
    Ok(Highlight { x: main.x, y: main.y, clipped, members: main.members })
}

struct Blob {
    x: f64,
    y: f64,
    weight: f64,
    peak: f32,
    members: Vec<(f64, f64, f64)>,
}

/// 8-connected blobs of `allowed` pixels above `threshold`, with excess-weighted centroids.
fn blobs_above(lum: &[f32], width: usize, height: usize, allowed: &[bool], threshold: f32) -> Vec<Blob> {
    let above = |i: usize| allowed[i] && lum[i] > threshold;
    let mut seen = vec![false; lum.len()];
    let mut blobs = Vec::new();
    for start in 0..lum.len() {
        if seen[start] || !above(start) {
            continue;
        }
        let mut stack = vec![start];
        seen[start] = true;
        let mut b = Blob { x: 0.0, y: 0.0, weight: 0.0, peak: 0.0, members: Vec::new() };
        while let Some(i) = stack.pop() {
            let (c, r) = (i % width, i / width);
            let w = (lum[i] - threshold) as f64;
            b.x += w * (c as f64 + 0.5);
            b.y += w * (r as f64 + 0.5);
            b.weight += w;
            b.peak = b.peak.max(lum[i]);
            b.members.push((c as f64 + 0.5, r as f64 + 0.5, w));
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                    if nc < 0 || nr < 0 || nc >= width as i64 || nr >= height as i64 {
                        continue;
                    }
                    let j = nr as usize * width + nc as usize;
                    if !seen[j] && above(j) {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        b.x /= b.weight;
        b.y /= b.weight;
        blobs.push(b);
    }
    blobs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball_with_spots(spots: &[(f64, f64, f32)]) -> Vec<f32> {
        let (w, h) = (80, 80);
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                let room = 0.05 + 0.02 * ((x * 0.3).sin() as f32);
                spots.iter().fold(room, |acc, &(sx, sy, a)| {
                    let d2 = (x - sx).powi(2) + (y - sy).powi(2);
                    acc + a * (-d2 / 4.0).exp() as f32
                })
            })
            .map(|v| v.min(1.0))
            .collect()
    }

    const DISC: Disc = Disc { cx: 40.0, cy: 40.0, r: 35.0 };

    #[test]
    fn a_clipped_highlight_is_centred() {
        let lum = ball_with_spots(&[(45.3, 30.7, 5.0)]);
        let h = find_highlight(&lum, 80, DISC, Some(1.0), Path::new("m.png")).unwrap();
        assert!((h.x - 45.3).abs() < 0.05 && (h.y - 30.7).abs() < 0.05, "{h:?}");
        assert!(h.clipped);
    }

    #[test]
    fn non_finite_photos_are_errors_not_panics() {
        let mut lum = ball_with_spots(&[(45.3, 30.7, 5.0)]);
        lum[40 * 80 + 40] = f32::INFINITY;
        let e = find_highlight(&lum, 80, DISC, None, Path::new("hdr.exr")).unwrap_err().to_string();
        assert!(e.contains("hdr.exr") && e.contains("non-finite"), "{e}");
    }

    #[test]
    fn no_highlight_and_two_highlights_are_errors() {
        let p = Path::new("frame.7.png");
        let e = find_highlight(&ball_with_spots(&[]), 80, DISC, None, p).unwrap_err().to_string();
        assert!(e.contains("frame.7.png") && e.contains("no highlight"), "{e}");
        let two = ball_with_spots(&[(30.0, 30.0, 0.9), (55.0, 50.0, 0.85)]);
        let e = find_highlight(&two, 80, DISC, None, p).unwrap_err().to_string();
        assert!(e.contains("two highlights"), "{e}");
    }
}
