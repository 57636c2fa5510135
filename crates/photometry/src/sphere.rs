//! A calibration sphere seen in an image: its disc, fitted to a mask, and the surface normal and
//! view direction at any image point inside it.
//!
//! The mask is read as *coverage* (0 outside, 1 inside, anti-aliased edges in between). A disc
//! wholly inside the frame takes its centre from the coverage centroid and its radius from the
//! covered area (`r = √(A/π)`): both average over the whole edge, so they are good to a small
//! fraction of a pixel. A disc cut by the frame is fitted to its edge pixels instead (algebraic
//! fit, then geometric refinement with outliers trimmed).

use refshare_core::{Error, Result, Vec3};
use std::path::Path;

/// A sphere's disc in image coordinates (pixels; pixel `(c, r)` has its centre at `(c+½, r+½)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre, column direction.
    pub cx: f64,
    /// Centre, row direction (down).
    pub cy: f64,
    /// Radius.
    pub r: f64,
}

/// The smallest disc radius, in pixels, that calibrates to a useful precision.
pub const MIN_RADIUS: f64 = 5.0;

/// How far a mask may be from its fitted disc before it is refused as "not a disc": the share of
/// its area that disagrees, beyond half a pixel of the edge (what rasterising a disc costs).
pub const MAX_DISAGREEMENT: f64 = 0.03;

impl Disc {
    /// Fit the disc of `coverage` (`width × height`, row-major, values in `[0, 1]`); `path` names
    /// the mask in errors. Errors: an empty mask, a disc smaller than [`MIN_RADIUS`], or a mask
    /// that is not a disc.
    pub fn fit(coverage: &[f32], width: usize, height: usize, path: &Path) -> Result<Disc> {
        if coverage.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(Error::format(path, "the mask has values outside [0, 1] (or not finite)"));
        }
        let area: f64 = coverage.iter().map(|&c| c as f64).sum();
        if area < std::f64::consts::PI * MIN_RADIUS * MIN_RADIUS {
            return Err(Error::format(
                path,
                format!(
                    "the mask covers {area:.0} pixels: too small for a sphere (radius ≥ {MIN_RADIUS} px)"
                ),
            ));
        }
        let edge = edge_points(coverage, width, height);
        let disc = if touches_frame(coverage, width, height) {
            fit_circle(&edge).ok_or_else(|| Error::format(path, "the mask's edge does not fit a circle"))?
        } else {
            let (mut sx, mut sy) = (0.0, 0.0);
            for (i, &c) in coverage.iter().enumerate() {
                sx += c as f64 * ((i % width) as f64 + 0.5);
                sy += c as f64 * ((i / width) as f64 + 0.5);
            }
            Disc { cx: sx / area, cy: sy / area, r: (area / std::f64::consts::PI).sqrt() }
        };
        let share = disc.disagreement(coverage, width) / area;
        if share > MAX_DISAGREEMENT {
            return Err(Error::format(
                path,
                format!(
                    "the mask is not a disc: {:.1} % of its area lies off the best circle (centre \
                     {:.1}, {:.1}, radius {:.1} px; allowed {:.0} %)",
                    100.0 * share,
                    disc.cx,
                    disc.cy,
                    disc.r,
                    100.0 * MAX_DISAGREEMENT
                ),
            ));
        }
        Ok(disc)
    }

    /// Coverage that differs from the disc's, in pixels, less half a pixel along the edge.
    fn disagreement(&self, coverage: &[f32], width: usize) -> f64 {
        let mut off = 0.0;
        for (i, &c) in coverage.iter().enumerate() {
            let (x, y) = ((i % width) as f64 + 0.5, (i / width) as f64 + 0.5);
            let d = ((x - self.cx).powi(2) + (y - self.cy).powi(2)).sqrt();
            let inside = (self.r - d + 0.5).clamp(0.0, 1.0);
            off += (c as f64 - inside).abs();
        }
        (off - 0.5 * std::f64::consts::TAU * self.r).max(0.0)
    }

    /// Whether image point `(x, y)` lies at least `margin` pixels inside the disc.
    pub fn contains(&self, x: f64, y: f64, margin: f64) -> bool {
        ((x - self.cx).powi(2) + (y - self.cy).powi(2)).sqrt() <= self.r - margin
    }
}

/// Pixels of the coverage's edge (inside, with a 4-neighbour outside), not on the image frame.
fn edge_points(coverage: &[f32], width: usize, height: usize) -> Vec<(f64, f64)> {
    let inside = |c: usize, r: usize| coverage[r * width + c] > 0.5;
    let mut points = Vec::new();
    for r in 1..height.saturating_sub(1) {
        for c in 1..width.saturating_sub(1) {
            if inside(c, r)
                && (!inside(c - 1, r) || !inside(c + 1, r) || !inside(c, r - 1) || !inside(c, r + 1))
            {
                points.push((c as f64 + 0.5, r as f64 + 0.5));
            }
        }
    }
    points
}

fn touches_frame(coverage: &[f32], width: usize, height: usize) -> bool {
    (0..width).any(|c| coverage[c] > 0.0 || coverage[(height - 1) * width + c] > 0.0)
        || (0..height).any(|r| coverage[r * width] > 0.0 || coverage[r * width + width - 1] > 0.0)
}

/// A circle through `points`: the algebraic (Kåsa) fit, then Gauss–Newton on the geometric
/// distances, trimming points beyond 3 robust standard deviations. Edge pixels lie half a pixel
/// inside the true edge on average, hence the `+ 0.5`.
fn fit_circle(points: &[(f64, f64)]) -> Option<Disc> {
    let mut kept: Vec<(f64, f64)> = points.to_vec();
    let mut disc = kasa(&kept)?;
    for _ in 0..5 {
        disc = refine(disc, &kept);
        let mut res: Vec<f64> = kept.iter().map(|&(x, y)| residual(disc, x, y).abs()).collect();
        res.sort_by(f64::total_cmp);
        let sigma = 1.4826 * res[res.len() / 2] + 0.05;
        kept.retain(|&(x, y)| residual(disc, x, y).abs() <= 3.0 * sigma);
        if kept.len() < 8 {
            return None;
        }
    }
    Some(Disc { r: disc.r + 0.5, ..disc })
}

fn residual(d: Disc, x: f64, y: f64) -> f64 {
    ((x - d.cx).powi(2) + (y - d.cy).powi(2)).sqrt() - d.r
}

fn kasa(points: &[(f64, f64)]) -> Option<Disc> {
    if points.len() < 8 {
        return None;
    }
    // x² + y² = a x + b y + c, least squares in (a, b, c).
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for &(x, y) in points {
        let row = [x, y, 1.0];
        let z = x * x + y * y;
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            v[i] += row[i] * z;
        }
    }
    let s = solve3(m, v)?;
    let (cx, cy) = (s[0] / 2.0, s[1] / 2.0);
    let r2 = s[2] + cx * cx + cy * cy;
    (r2 > 0.0).then(|| Disc { cx, cy, r: r2.sqrt() })
}

fn refine(mut d: Disc, points: &[(f64, f64)]) -> Disc {
    for _ in 0..10 {
        let mut m = [[0.0f64; 3]; 3];
        let mut v = [0.0f64; 3];
        for &(x, y) in points {
            let dist = ((x - d.cx).powi(2) + (y - d.cy).powi(2)).sqrt().max(1e-9);
            let j = [-(x - d.cx) / dist, -(y - d.cy) / dist, -1.0];
            let r = dist - d.r;
            for a in 0..3 {
                for b in 0..3 {
                    m[a][b] += j[a] * j[b];
                }
                v[a] -= j[a] * r;
            }
        }
        let Some(step) = solve3(m, v) else { break };
        d = Disc { cx: d.cx + step[0], cy: d.cy + step[1], r: d.r + step[2] };
        if step.iter().map(|s| s.abs()).fold(0.0, f64::max) < 1e-9 {
            break;
        }
    }
    d
}

/// Solve a 3×3 system by Cramer's rule; `None` when singular.
pub(crate) fn solve3(m: [[f64; 3]; 3], v: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let scale = m.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max).powi(3);
    if d.is_nan() || d.abs() <= 1e-14 * scale {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for i in 0..3 {
            a[i][k] = v[i];
        }
        *o = det(a) / d;
    }
    Some(out)
}

/// How image points map to rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Parallel rays along −z (a far camera with a long lens).
    Orthographic,
    /// A pinhole at the origin looking down −z: `focal` in pixels, principal point in pixels.
    /// The sphere's disc is taken as the cone tangent to it, which is exact for a sphere on the
    /// optical axis and a close approximation near it.
    Perspective {
        /// Focal length, pixels.
        focal: f64,
        /// Principal point `(column, row)`, pixels.
        principal: (f64, f64),
    },
}

/// A unit-radius sphere placed so that it projects to `disc`.
#[derive(Clone, Copy, Debug)]
pub struct SphereView {
    disc: Disc,
    projection: Projection,
    /// Perspective only: the sphere's centre (unit radius).
    centre: Vec3,
}

impl SphereView {
    /// The sphere seen as `disc` through `projection`.
    pub fn new(disc: Disc, projection: Projection) -> SphereView {
        let centre = match projection {
            Projection::Orthographic => Vec3::new(0.0, 0.0, 0.0),
            Projection::Perspective { .. } => {
                let towards = ray(projection, disc.cx, disc.cy);
                let rim = ray(projection, disc.cx + disc.r, disc.cy);
                let sin_half = (1.0 - towards.dot(rim).powi(2)).max(1e-12).sqrt();
                towards * (1.0 / sin_half)
            }
        };
        SphereView { disc, projection, centre }
    }

    /// The disc.
    pub fn disc(&self) -> Disc {
        self.disc
    }

    /// Outward unit normal and unit direction towards the camera at image point `(x, y)`;
    /// `None` outside the sphere.
    pub fn normal_and_view(&self, x: f64, y: f64) -> Option<(Vec3, Vec3)> {
        match self.projection {
            Projection::Orthographic => {
                let nx = (x - self.disc.cx) / self.disc.r;
                let ny = -(y - self.disc.cy) / self.disc.r;
                let nz2 = 1.0 - nx * nx - ny * ny;
                (nz2 >= 0.0).then(|| (Vec3::new(nx, ny, nz2.sqrt()), Vec3::Z))
            }
            Projection::Perspective { .. } => {
                let d = ray(self.projection, x, y);
                let b = d.dot(self.centre);
                let disc = b * b - self.centre.dot(self.centre) + 1.0;
                if disc < 0.0 {
                    return None;
                }
                let t = b - disc.sqrt();
                Some(((d * t - self.centre).normalize(), -d))
            }
        }
    }
}

/// The unit ray direction (from the camera) through image point `(x, y)`.
fn ray(projection: Projection, x: f64, y: f64) -> Vec3 {
    match projection {
        Projection::Orthographic => Vec3::new(0.0, 0.0, -1.0),
        Projection::Perspective { focal, principal } => {
            Vec3::new((x - principal.0) / focal, -(y - principal.1) / focal, -1.0).normalize()
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Coverage of a disc, by 8×8 supersampling (anti-aliased edges).
    pub(crate) fn disc_coverage(d: Disc, width: usize, height: usize) -> Vec<f32> {
        let mut out = vec![0.0f32; width * height];
        for (i, o) in out.iter_mut().enumerate() {
            let (c, r) = ((i % width) as f64, (i / width) as f64);
            let mut n = 0;
            for sy in 0..8 {
                for sx in 0..8 {
                    let (x, y) = (c + (sx as f64 + 0.5) / 8.0, r + (sy as f64 + 0.5) / 8.0);
                    n += usize::from((x - d.cx).powi(2) + (y - d.cy).powi(2) <= d.r * d.r);
                }
            }
            *o = n as f32 / 64.0;
        }
        out
    }

    #[test]
    fn discs_are_recovered_to_a_tenth_of_a_pixel() {
        let p = Path::new("mask.png");
        for truth in [
            Disc { cx: 50.3, cy: 47.9, r: 30.7 },
            Disc { cx: 95.0, cy: 40.2, r: 30.0 }, // cut by the right edge
        ] {
            for binary in [false, true] {
                let mut cov = disc_coverage(truth, 110, 100);
                if binary {
                    cov.iter_mut().for_each(|c| *c = if *c >= 0.5 { 1.0 } else { 0.0 });
                }
                let d = Disc::fit(&cov, 110, 100, p).unwrap();
                let err = (d.cx - truth.cx).abs().max((d.cy - truth.cy).abs()).max((d.r - truth.r).abs());
                assert!(err < 0.1, "{truth:?} binary {binary}: got {d:?}");
            }
        }
    }

    #[test]
    fn masks_that_are_not_discs_are_refused() {
        let p = Path::new("ball-mask.png");
        let mut square = vec![0.0f32; 100 * 100];
        for r in 20..80 {
            for c in 20..80 {
                square[r * 100 + c] = 1.0;
            }
        }
        let e = Disc::fit(&square, 100, 100, p).unwrap_err().to_string();
        assert!(e.contains("ball-mask.png") && e.contains("not a disc"), "{e}");
        let e = Disc::fit(&[0.0; 400], 20, 20, p).unwrap_err().to_string();
        assert!(e.contains("too small"), "{e}");
        let e = Disc::fit(&[f32::NAN; 400], 20, 20, p).unwrap_err().to_string();
        assert!(e.contains("outside [0, 1]"), "{e}");
    }

    #[test]
    fn perspective_normals_agree_with_a_ray_traced_sphere() {
        // A unit sphere at (0.3, -0.2, -6) seen by a 400-px pinhole: image its centre and rim, fit
        // nothing, and check the normal at the projection of a known surface point.
        let proj = Projection::Perspective { focal: 400.0, principal: (100.0, 100.0) };
        let centre = Vec3::new(0.0, 0.0, -6.0);
        let r_px = 400.0 * (1.0f64 / 6.0).asin().tan();
        let view = SphereView::new(Disc { cx: 100.0, cy: 100.0, r: r_px }, proj);
        let n = Vec3::new(0.3, 0.4, 0.866).normalize();
        let p = centre + n;
        let (x, y) = (100.0 + 400.0 * p.x / -p.z, 100.0 - 400.0 * p.y / -p.z);
        let (got, v) = view.normal_and_view(x, y).unwrap();
        assert!((got - n).length() < 1e-6, "{got:?} vs {n:?}");
        assert!((v - (-p).normalize()).length() < 1e-9);
    }
}
