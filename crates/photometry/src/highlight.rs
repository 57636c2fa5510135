//! The mirror reflection of a light in a photo of a mirror ball: one bright blob, located to a
//! fraction of a pixel.
//!
//! Within the ball (less a rim of [`RIM_MARGIN`] pixels, where grazing reflections of the room
//! pile up), the brightness is thresholded halfway between the ball's 95th percentile (the
//! reflected room) and its peak; the connected blob of above-threshold pixels with the most
//! excess brightness is the highlight. Its position is the centroid of the blob grown down to
//! [`EDGE_SHARE`] of its peak, each pixel weighted by its brightness above the room around it:
//! the lamp's whole reflection, dim edge included. A clipped highlight is a plateau at the peak:
//! its centroid is the plateau's centre, which is where a round light's reflection is centred. A
//! second blob nearly as bright and as large is refused as "two highlights" (two lamps, or a
//! window), a peak not clearly above the room as "no highlight".

use crate::sphere::Disc;
use refshare_core::{Error, Result};
use std::path::Path;

/// Pixels of the ball's rim left out of the search.
pub const RIM_MARGIN: f64 = 2.0;
/// The peak must be at least this many times the ball's 95th percentile.
pub const MIN_CONTRAST: f32 = 2.0;
/// The highlight takes in the connected pixels this share of the way from the room around it to
/// its peak: the lamp's dim edge, which locates a small highlight as much as its bright core.
pub const EDGE_SHARE: f32 = 0.02;
/// The farthest, in pixels, the highlight grows beyond its half-peak blob.
pub const MAX_REACH: usize = 10;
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
    let mut members = grown(&main, luminance, width, height, &on_ball);
    let mut weight: f64 = members.iter().map(|m| m.2).sum();
    if weight <= 0.0 {
        // The room around is as bright as the blob (other blobs all round it): keep the blob.
        weight = main.weight;
        members = main.members;
    }
    let x = members.iter().map(|m| m.0 * m.2).sum::<f64>() / weight;
    let y = members.iter().map(|m| m.1 * m.2).sum::<f64>() / weight;
    Ok(Highlight { x, y, clipped, members })
}

/// The whole reflection of the lamp, its dim edge included, each pixel weighted by its
/// brightness above the room around the blob: the blob's pixels and every pixel connected to
/// them that is [`EDGE_SHARE`] of the way from that room to the peak (within [`MAX_REACH`]
/// pixels of the blob), then one pixel more. The room is a plane fitted to the pixels 3 and 4
/// pixels from the blob ([`RoomPlane`]). Weighting by the excess over the half-peak threshold
/// instead leaves the edge out, and for a highlight of a few pixels that pulls the centroid
/// towards its brightest pixel (a Mitsuba-rendered mirror ball under a lamp of 1° radius: 0.29°
/// off at most that way, 0.09° this way); the room around the blob, not the whole ball's, keeps
/// a room brighter on one side from pulling it there.
fn grown(blob: &Blob, lum: &[f32], width: usize, height: usize, allowed: &[bool]) -> Vec<(f64, f64, f64)> {
    let pixels: Vec<usize> = blob.members.iter().map(|&(x, y, _)| y as usize * width + x as usize).collect();
    let near = dilated(&pixels, width, height, 2);
    let around = dilated(&pixels, width, height, 4);
    let ring: Vec<usize> = (0..lum.len()).filter(|&j| around[j] && !near[j] && allowed[j]).collect();
    let room = RoomPlane::fit(&ring, lum, width);
    let base = room.at(blob.x, blob.y);
    let low = EDGE_SHARE * (blob.peak - base);
    let reach = dilated(&pixels, width, height, MAX_REACH);
    let mut inside = vec![false; lum.len()];
    let mut stack = pixels.clone();
    for &p in &pixels {
        inside[p] = true;
    }
    while let Some(i) = stack.pop() {
        for j in neighbours(i, width, height) {
            if !inside[j] && reach[j] && allowed[j] && lum[j] - room.at_pixel(j, width) > low {
                inside[j] = true;
                stack.push(j);
            }
        }
    }
    let filled: Vec<usize> = (0..lum.len()).filter(|&j| inside[j]).collect();
    let edge = dilated(&filled, width, height, 1);
    // Not clipped at 0: the room's noise around the lamp cancels instead of adding up.
    (0..lum.len())
        .filter(|&j| edge[j] && allowed[j])
        .map(|j| {
            ((j % width) as f64 + 0.5, (j / width) as f64 + 0.5, (lum[j] - room.at_pixel(j, width)) as f64)
        })
        .collect()
}

/// The room's brightness around a highlight as a plane `a + b x + c y` (pixel centres), fitted
/// by least squares to a ring of pixels round it: a room brighter on one side would otherwise
/// pull the lamp's centroid there.
struct RoomPlane([f64; 3]);

impl RoomPlane {
    fn fit(ring: &[usize], lum: &[f32], width: usize) -> RoomPlane {
        let mut m = [[0.0f64; 3]; 3];
        let mut v = [0.0f64; 3];
        for &j in ring {
            let a = [1.0, (j % width) as f64 + 0.5, (j / width) as f64 + 0.5];
            for r in 0..3 {
                for c in 0..3 {
                    m[r][c] += a[r] * a[c];
                }
                v[r] += a[r] * lum[j] as f64;
            }
        }
        let flat = if ring.is_empty() { 0.0 } else { v[0] / m[0][0] };
        RoomPlane(crate::sphere::solve3(m, v).unwrap_or([flat, 0.0, 0.0]))
    }

    fn at(&self, x: f64, y: f64) -> f32 {
        (self.0[0] + self.0[1] * x + self.0[2] * y) as f32
    }

    fn at_pixel(&self, j: usize, width: usize) -> f32 {
        self.at((j % width) as f64 + 0.5, (j / width) as f64 + 0.5)
    }
}

/// The 8 neighbours of pixel `i` inside the image.
fn neighbours(i: usize, width: usize, height: usize) -> impl Iterator<Item = usize> {
    let (c, r) = ((i % width) as i64, (i / width) as i64);
    (-1i64..=1).flat_map(move |dr| (-1i64..=1).map(move |dc| (c + dc, r + dr))).filter_map(move |(nc, nr)| {
        let inside = nc >= 0 && nr >= 0 && nc < width as i64 && nr < height as i64 && (nc, nr) != (c, r);
        inside.then(|| nr as usize * width + nc as usize)
    })
}

/// The pixels within `by` pixels (Chebyshev) of `pixels`.
fn dilated(pixels: &[usize], width: usize, height: usize, by: usize) -> Vec<bool> {
    let mut out = vec![false; width * height];
    let g = by as i64;
    for &p in pixels {
        let (c, r) = ((p % width) as i64, (p / width) as i64);
        for nr in (r - g).max(0)..=(r + g).min(height as i64 - 1) {
            for nc in (c - g).max(0)..=(c + g).min(width as i64 - 1) {
                out[nr as usize * width + nc as usize] = true;
            }
        }
    }
    out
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

    /// A small round lamp's reflection: a disc of `radius` px at `(sx, sy)`, 8 × 8 supersampled
    /// (a camera's pixel integrates it), unclipped, over a room brighter to the right.
    fn ball_with_disc(sx: f64, sy: f64, radius: f64, amplitude: f32) -> Vec<f32> {
        let w = 80;
        (0..w * w)
            .map(|i| {
                let (c, r) = ((i % w) as f64, (i / w) as f64);
                let room = 0.05 + 0.02 * (((c + 0.5) * 0.3).sin() as f32);
                let covered = (0..64)
                    .filter(|s| {
                        let (x, y) = (c + ((s % 8) as f64 + 0.5) / 8.0, r + ((s / 8) as f64 + 0.5) / 8.0);
                        (x - sx).powi(2) + (y - sy).powi(2) <= radius * radius
                    })
                    .count();
                room + amplitude * covered as f32 / 64.0
            })
            .collect()
    }

    #[test]
    fn a_small_unclipped_highlight_is_located_from_its_dim_edge_too() {
        // Weighting only the excess over the half-peak threshold drops the pixels the lamp
        // barely covers, which say where its edge is (measured: 0.20 px off at most that way, 0.04
        // px this way).
        let mut worst = 0.0f64;
        for &(sx, sy) in &[(45.3, 30.7), (20.5, 50.2), (38.8, 41.4), (52.15, 44.6), (30.35, 33.9)] {
            let lum = ball_with_disc(sx, sy, 1.3, 0.8);
            let h = find_highlight(&lum, 80, DISC, Some(1.0), Path::new("m.exr")).unwrap();
            eprintln!("lamp at ({sx}, {sy}): found ({:.3}, {:.3})", h.x, h.y);
            assert!(!h.clipped);
            worst = worst.max((h.x - sx).abs()).max((h.y - sy).abs());
        }
        assert!(worst < 0.04, "{worst:.3} px off");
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
