//! Cast shadows of a surface seen as a height field: the normal map of an orthographic capture
//! integrated into depths, and shadow rays marched over them towards a light.
//!
//! **Integration.** With the camera looking down `−z` and image row 0 at the top, a normal
//! `n = (nx, ny, nz)` gives the slopes of the height `z` (in pixel units) as
//! `∂z/∂col = −nx / nz'` and `∂z/∂row = +ny / nz'`, with `nz' = max(nz, 0.1)` and both clamped
//! to ±10 (grazing normals at the silhouette would otherwise give unbounded slopes). Every pair
//! of 4-neighbours inside the mask gives one equation `z_b − z_a = (slope_a + slope_b)/2`; the
//! heights solve the weighted least-squares problem `(AᵀWA + 10⁻⁶ I) z = AᵀW g` by conjugate
//! gradients, then 3 rounds of iteratively reweighted least squares with Cauchy weights
//! `1 / (1 + (residual / 1 px)²)`, which let depth discontinuities (a paw in front of a body)
//! form instead of being smoothed over. Heights are shifted so that their median is 0.
//!
//! **Shadow rays.** From pixel `x` towards a light with direction `l` the ray moves in the image
//! along `(lx, −ly) / |l_xy|` (columns, rows) and rises `l_z / |l_xy|` pixels per pixel. It is
//! marched in steps of 0.5 px from 1 px on, the height looked up at the nearest pixel; the pixel
//! is in cast shadow when some pixel inside the mask is more than 1 px above the ray. Pixels
//! outside the mask never occlude; the march stops at the image border or once the ray is above
//! the highest point. A light within 10⁻⁶ of the view axis shadows nothing.
//!
//! The constants were fixed on the DiLiGenT cat and reading photographs (the input images of the
//! benchmark only; see docs/protocol.md) and are used for every capture.

use rayon::prelude::*;
use refshare_capture::{Camera, Geometry, Light};
use refshare_core::{Error, Result, Vec3};

/// Smallest `nz` used for the slopes.
const MIN_NZ: f32 = 0.1;
/// Largest slope magnitude, pixels per pixel.
const MAX_SLOPE: f32 = 10.0;
/// IRLS rounds after the first solve.
const IRLS_ROUNDS: usize = 3;
/// Scale of the Cauchy weights, pixels.
const CAUCHY_SCALE: f64 = 1.0;
/// Tikhonov term that pins the free constant of each connected region.
const PIN: f64 = 1e-6;
/// Relative residual at which conjugate gradients stop: heights to well under a pixel (the cat's
/// cast-shadow samples are the same at 1e-4, 1e-5 and 1e-6).
const TOLERANCE: f64 = 1e-4;
/// March step, pixels (public, like the other march constants, for the viewer's shader).
pub const STEP: f64 = 0.5;
/// Where the march starts, pixels from the pixel.
pub const START: f64 = 1.0;
/// How far above the ray an occluder must be, pixels.
pub const MARGIN: f64 = 1.0;
/// Lights whose horizontal part is shorter than this shadow nothing (they come from the view axis).
pub const MIN_HORIZONTAL: f64 = 1e-6;

/// The height field's slopes `(∂z/∂col, ∂z/∂row)` under normal `n`, in pixels per pixel (module
/// docs: `nz` floored at [`MIN_NZ`], both clamped to ±[`MAX_SLOPE`]).
pub fn slopes(n: [f32; 3]) -> (f64, f64) {
    let nz = n[2].max(MIN_NZ);
    let clamp = |s: f32| s.clamp(-MAX_SLOPE, MAX_SLOPE) as f64;
    (clamp(-n[0] / nz), clamp(n[1] / nz))
}

/// Something that can tell whether the light is blocked on the way from a pixel's surface point
/// (the renderer's cast-shadow test).
pub trait Occluder: Sync {
    /// True when the surface point of pixel `pixel` does not see the light along `towards_light`.
    fn occluded(&self, pixel: usize, towards_light: Vec3) -> bool;
}

/// Heights of an orthographic capture's surface, one per pixel (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    width: usize,
    height: usize,
    /// Height per pixel in pixel units; `-∞` outside the mask.
    z: Vec<f64>,
    top: f64,
}

/// The equations of the integration: one per 4-neighbour pair inside the mask, over the mask's
/// pixels numbered `0..unknowns`.
struct Edges {
    /// `(a, b, g)`: `z[b] − z[a] ≈ g`, unknown indices.
    list: Vec<(u32, u32, f64)>,
    /// Per unknown, its pixel.
    pixel: Vec<usize>,
    /// Per unknown: up to 4 `(neighbour, edge)` pairs (`u32::MAX` when absent).
    around: Vec<[(u32, u32); 4]>,
}

impl HeightField {
    /// Integrate the normal map of `geometry` (module docs). Errors: a camera that is not
    /// orthographic along `+z` (the slopes are only image-plane slopes there).
    pub fn from_geometry(geometry: &Geometry, camera: &Camera) -> Result<HeightField> {
        match camera {
            Camera::Orthographic { direction } if (direction.z - 1.0).abs() < 1e-6 => {}
            _ => {
                return Err(Error::invalid(
                    "cast shadows",
                    "a height field needs an orthographic camera looking down -z (the canonical view)",
                ))
            }
        }
        let (w, h) = (geometry.width, geometry.height);
        let edges = Edges::of(geometry);
        let mut u = vec![0.0f64; edges.pixel.len()];
        let mut weights = vec![1.0f64; edges.list.len()];
        solve(&edges, &weights, &mut u);
        for _ in 0..IRLS_ROUNDS {
            for (wt, &(a, b, g)) in weights.iter_mut().zip(&edges.list) {
                let r = (u[b as usize] - u[a as usize] - g) / CAUCHY_SCALE;
                *wt = 1.0 / (1.0 + r * r);
            }
            solve(&edges, &weights, &mut u);
        }
        let median = if u.is_empty() {
            0.0
        } else {
            let mut sorted = u.clone();
            let mid = (sorted.len() - 1) / 2;
            *sorted.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let mut z = vec![f64::NEG_INFINITY; w * h];
        let mut top = f64::NEG_INFINITY;
        for (&px, &ui) in edges.pixel.iter().zip(&u) {
            z[px] = ui - median;
            top = top.max(z[px]);
        }
        Ok(HeightField { width: w, height: h, z, top })
    }

    /// The height of pixel `i` (`-∞` outside the mask).
    pub fn at(&self, i: usize) -> f64 {
        self.z[i]
    }

    /// The highest height (`-∞` without pixels): a shadow ray above it is free.
    pub fn top(&self) -> f64 {
        self.top
    }

    /// Per pixel: in cast shadow under `light` (pixels outside the mask: `false`).
    pub fn shadow_mask(&self, geometry: &Geometry, light: &Light) -> Vec<bool> {
        (0..self.z.len())
            .into_par_iter()
            .map(|i| {
                geometry.mask[i] && {
                    let (l, _) = light.towards(Vec3::from_f32(geometry.position[i]));
                    self.occluded(i, l)
                }
            })
            .collect()
    }
}

impl Occluder for HeightField {
    fn occluded(&self, pixel: usize, l: Vec3) -> bool {
        let start = self.z[pixel];
        let horizontal = (l.x * l.x + l.y * l.y).sqrt();
        if !start.is_finite() || horizontal < MIN_HORIZONTAL {
            return false;
        }
        let (dc, dr, rise) = (l.x / horizontal, -l.y / horizontal, l.z / horizontal);
        let (row0, col0) = ((pixel / self.width) as f64, (pixel % self.width) as f64);
        let mut t = START;
        loop {
            let ray = start + t * rise;
            if ray > self.top {
                return false;
            }
            let (c, r) = ((col0 + t * dc).round(), (row0 + t * dr).round());
            if c < 0.0 || r < 0.0 || c >= self.width as f64 || r >= self.height as f64 {
                return false;
            }
            if self.z[r as usize * self.width + c as usize] > ray + MARGIN {
                return true;
            }
            t += STEP;
        }
    }
}

impl Edges {
    fn of(g: &Geometry) -> Edges {
        let (w, h) = (g.width, g.height);
        let pixel: Vec<usize> = (0..w * h).filter(|&i| g.mask[i]).collect();
        let mut unknown = vec![u32::MAX; w * h];
        for (k, &px) in pixel.iter().enumerate() {
            unknown[px] = k as u32;
        }
        let slope = |i: usize| slopes(g.normal[i]);
        let mut list = Vec::new();
        for &a in &pixel {
            let (r, c) = (a / w, a % w);
            if c + 1 < w && g.mask[a + 1] {
                list.push((unknown[a], unknown[a + 1], (slope(a).0 + slope(a + 1).0) / 2.0));
            }
            if r + 1 < h && g.mask[a + w] {
                list.push((unknown[a], unknown[a + w], (slope(a).1 + slope(a + w).1) / 2.0));
            }
        }
        let mut around = vec![[(u32::MAX, u32::MAX); 4]; pixel.len()];
        let mut count = vec![0usize; pixel.len()];
        for (e, &(a, b, _)) in list.iter().enumerate() {
            for (me, other) in [(a, b), (b, a)] {
                around[me as usize][count[me as usize]] = (other, e as u32);
                count[me as usize] += 1;
            }
        }
        Edges { list, pixel, around }
    }

    /// `out = (AᵀWA + PIN·I) x`, row by row (parallel and deterministic).
    fn apply(&self, weights: &[f64], x: &[f64], out: &mut [f64]) {
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let mut v = PIN * x[i];
            for &(j, e) in self.around[i].iter().take_while(|(j, _)| *j != u32::MAX) {
                v += weights[e as usize] * (x[i] - x[j as usize]);
            }
            *o = v;
        });
    }
}

/// Solve `(AᵀWA + PIN·I) z = AᵀW g` by Jacobi-preconditioned conjugate gradients from `z`.
fn solve(edges: &Edges, weights: &[f64], z: &mut [f64]) {
    let n = z.len();
    let mut rhs = vec![0.0; n];
    let mut diag = vec![PIN; n];
    for (&(a, b, g), &w) in edges.list.iter().zip(weights) {
        rhs[b as usize] += w * g;
        rhs[a as usize] -= w * g;
        diag[a as usize] += w;
        diag[b as usize] += w;
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut r = vec![0.0; n];
    edges.apply(weights, z, &mut r);
    for (ri, bi) in r.iter_mut().zip(&rhs) {
        *ri = bi - *ri;
    }
    let norm_b = dot(&rhs, &rhs).sqrt().max(1e-300);
    let mut s: Vec<f64> = r.iter().zip(&diag).map(|(ri, d)| ri / d).collect();
    let mut p = s.clone();
    let mut rs = dot(&r, &s);
    let mut ap = vec![0.0; n];
    for _ in 0..4 * n.max(1) {
        if dot(&r, &r).sqrt() <= TOLERANCE * norm_b {
            break;
        }
        edges.apply(weights, &p, &mut ap);
        let alpha = rs / dot(&p, &ap);
        for i in 0..n {
            z[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
            s[i] = r[i] / diag[i];
        }
        let next = dot(&r, &s);
        let beta = next / rs;
        rs = next;
        for i in 0..n {
            p[i] = s[i] + beta * p[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `size × size` image-plane geometry whose heights are `f(col, row)` in pixel units.
    fn geometry_of(size: usize, f: impl Fn(f64, f64) -> f64) -> Geometry {
        let mut normal = Vec::with_capacity(size * size);
        for r in 0..size {
            for c in 0..size {
                let (x, y) = (c as f64, r as f64);
                let e = 1e-4;
                let dzdc = (f(x + e, y) - f(x - e, y)) / (2.0 * e);
                let dzdr = (f(x, y + e) - f(x, y - e)) / (2.0 * e);
                let n = Vec3::new(-dzdc, dzdr, 1.0).normalize();
                normal.push([n.x as f32, n.y as f32, n.z as f32]);
            }
        }
        Geometry::image_plane(size, size, vec![true; size * size], normal)
    }

    #[test]
    fn a_tilted_plane_integrates_to_itself_and_casts_no_shadow() {
        let g = geometry_of(24, |c, r| 0.3 * c - 0.2 * r);
        let hf = HeightField::from_geometry(&g, &Camera::CANONICAL).unwrap();
        // Up to the constant (the median): differences to pixel 0.
        for i in 0..g.len() {
            let (r, c) = ((i / 24) as f64, (i % 24) as f64);
            let want = 0.3 * c - 0.2 * r;
            assert!(
                (hf.at(i) - hf.at(0) - want).abs() < 0.05,
                "pixel {i}: {} vs {want}",
                hf.at(i) - hf.at(0)
            );
        }
        let light = Light::directional(Vec3::new(0.5, 0.3, 0.81).normalize(), [1.0; 3]);
        assert!(hf.shadow_mask(&g, &light).iter().all(|s| !s));
    }

    #[test]
    fn a_wall_shadows_the_floor_behind_it_from_a_grazing_light_only() {
        // A 6-px-high ridge across columns 10..12 of a flat floor.
        let ridge = |c: f64, _r: f64| 6.0 * (-((c - 11.0) / 1.2).powi(2)).exp();
        let g = geometry_of(32, ridge);
        let hf = HeightField::from_geometry(&g, &Camera::CANONICAL).unwrap();
        // Light low from +x: the floor just left of the ridge (smaller columns) is in shadow.
        let low = Light::directional(Vec3::new(0.9, 0.0, 0.3).normalize(), [1.0; 3]);
        let mask = hf.shadow_mask(&g, &low);
        let px = |r: usize, c: usize| r * 32 + c;
        assert!(mask[px(16, 6)], "floor before the ridge is shadowed");
        assert!(!mask[px(16, 20)], "floor on the lit side is not");
        // From overhead nothing is in shadow.
        let high = Light::directional(Vec3::new(0.1, 0.0, 0.99).normalize(), [1.0; 3]);
        assert!(hf.shadow_mask(&g, &high).iter().all(|s| !s));
        assert!(HeightField::from_geometry(&g, &Camera::Perspective { position: Vec3::Z * 5.0 }).is_err());
    }
}
