//! Precomputed radiance transfer: relighting a fixed view under any environment map by a dot
//! product per pixel.
//!
//! Per masked pixel `x`, the transfer projects reflectance × cosine × visibility onto real
//! spherical harmonics `Y_lm` up to order `L`:
//!
//! ```text
//! T_k,lm(x) = ∫ f_k(x, n, l, v) · max(n·l, 0) · V(x, l) · Y_lm(l) dl        (once per view)
//! I_k(x)    = Σ_lm T_k,lm(x) · L_k,lm,      L_k,lm = ∫ L_k(R⁻¹ l) Y_lm(l) dl   (per map / rotation)
//! ```
//!
//! which is exact for the band-limited part of the lighting: `I = ∫ T · P_L[L]`. The integral over
//! `l` is a quadrature on a Fibonacci sphere of `directions` points of equal weight `4π/N` (the
//! same points for every pixel, so the model is queried in whole blocks).
//!
//! **Why SH with the pole on `+y`.** The map's only rotation (`--rotate`, about `+y`) then acts on
//! each band as planar rotations of the `(m, −m)` pairs by `mθ`: exact and `O(L²)`, no Wigner
//! matrices and no re-projection of the map. A set of light directions would keep sharp
//! highlights but needs one coefficient per direction per pixel (hundreds) and a resampled map per
//! rotation. SH of low order blur glossy reflections; docs/method.md ("Environment lighting")
//! gives the measured error by order for a diffuse and a glossy model.
//!
//! `Y_lm` (index `l² + l + m`), with `cos θ = d.y` and `φ = atan2(d.x, d.z)`:
//! `Y_l0 = K_l0 P_l0(cos θ)`, `Y_lm = √2 K_lm cos(mφ) P_lm(cos θ)` (m > 0),
//! `Y_l,−m = √2 K_lm sin(mφ) P_lm(cos θ)`, `K_lm = √((2l+1)/(4π) · (l−m)!/(l+m)!)`.

use crate::render::Progress;
use crate::shadows::Occluder;
use crate::{Reflectance, ShadingPoint};
use rayon::prelude::*;
use refshare_capture::envmap::EnvMap;
use refshare_capture::{Camera, Geometry};
use refshare_core::model_file::ModelFile;
use refshare_core::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Largest SH order accepted (the Legendre recurrence is accurate far beyond; storage is not).
pub const MAX_ORDER: usize = 16;

/// How to precompute a transfer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferSettings {
    /// SH order `L` (bands `0..=L`, `(L+1)²` coefficients per channel).
    pub order: usize,
    /// Quadrature directions over the sphere (about half are above a pixel's horizon).
    pub directions: usize,
}

impl Default for TransferSettings {
    fn default() -> Self {
        TransferSettings { order: 8, directions: 4096 }
    }
}

impl TransferSettings {
    /// Check the settings; errors name the CLI flag.
    pub fn validate(&self) -> Result<()> {
        if self.order > MAX_ORDER {
            return Err(Error::invalid("order", format!("{} is more than {MAX_ORDER}", self.order)));
        }
        let need = (self.order + 1) * (self.order + 1);
        if self.directions < 2 * need || self.directions > 1 << 20 {
            return Err(Error::invalid(
                "directions",
                format!(
                    "{} is not in {}..={} (at least twice the coefficients)",
                    self.directions,
                    2 * need,
                    1 << 20
                ),
            ));
        }
        Ok(())
    }
}

/// Number of SH coefficients of order `order`.
pub fn coefficients(order: usize) -> usize {
    (order + 1) * (order + 1)
}

/// The real SH basis (module docs) at unit direction `d`, into `out` (`coefficients(order)`).
pub fn sh_basis(order: usize, d: Vec3, out: &mut [f64]) {
    let x = d.y.clamp(-1.0, 1.0);
    let phi = d.x.atan2(d.z);
    let legendre = legendre(order, x);
    for l in 0..=order {
        for m in 0..=l {
            let p = norm(l, m) * legendre[l * (l + 1) / 2 + m];
            if m == 0 {
                out[l * l + l] = p;
            } else {
                let (s, c) = (m as f64 * phi).sin_cos();
                out[l * l + l + m] = std::f64::consts::SQRT_2 * p * c;
                out[l * l + l - m] = std::f64::consts::SQRT_2 * p * s;
            }
        }
    }
}

/// Associated Legendre functions `P_lm(x)`, `0 ≤ m ≤ l ≤ order`, at index `l(l+1)/2 + m`.
fn legendre(order: usize, x: f64) -> Vec<f64> {
    let mut p = vec![0.0; (order + 1) * (order + 2) / 2];
    let at = |l: usize, m: usize| l * (l + 1) / 2 + m;
    let s = (1.0 - x * x).max(0.0).sqrt();
    let mut pmm = 1.0;
    for m in 0..=order {
        if m > 0 {
            pmm *= -((2 * m - 1) as f64) * s;
        }
        p[at(m, m)] = pmm;
        if m < order {
            p[at(m + 1, m)] = x * (2 * m + 1) as f64 * pmm;
        }
        for l in m + 2..=order {
            p[at(l, m)] = ((2 * l - 1) as f64 * x * p[at(l - 1, m)] - (l + m - 1) as f64 * p[at(l - 2, m)])
                / (l - m) as f64;
        }
    }
    p
}

/// `K_lm` (module docs).
fn norm(l: usize, m: usize) -> f64 {
    let ratio: f64 = (l - m + 1..=l + m).map(|k| 1.0 / k as f64).product();
    ((2 * l + 1) as f64 / (4.0 * PI) * ratio).sqrt()
}

/// `n` points of a Fibonacci sphere (equal areas `4π/n`).
pub fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - y * y).max(0.0).sqrt();
            let phi = golden * i as f64;
            Vec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}

/// An environment's SH coefficients, RGB per coefficient, in the world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ShLight {
    /// SH order.
    pub order: usize,
    /// `coefficients(order)` RGB coefficients.
    pub coeffs: Vec<[f64; 3]>,
}

impl ShLight {
    /// Project `map` (radiance of direction `d` is the map's at `d`): texels as constant patches,
    /// integrated at their centres with their exact solid angles. Rows and columns separate
    /// (`P_lm` depends on the row only, `cos mφ` / `sin mφ` on the column only), so a map costs
    /// `W·H·(L+1)` multiply-adds per channel.
    pub fn project(map: &EnvMap, order: usize) -> ShLight {
        let (w, h) = (map.width, map.height);
        let trig: Vec<[f64; 2]> = (0..w)
            .flat_map(|c| {
                let phi = PI - 2.0 * PI * (c as f64 + 0.5) / w as f64;
                (0..=order).map(move |m| {
                    let (s, co) = (m as f64 * phi).sin_cos();
                    [co, s]
                })
            })
            .collect();
        let rows: Vec<Vec<[f64; 3]>> = (0..h)
            .into_par_iter()
            .map(|r| {
                let (t0, t1) = (PI * r as f64 / h as f64, PI * (r + 1) as f64 / h as f64);
                let omega = 2.0 * PI / w as f64 * (t0.cos() - t1.cos());
                let legendre = legendre(order, (PI * (r as f64 + 0.5) / h as f64).cos());
                // Per m: Σ_c L(r, c) cos mφ_c and Σ_c L(r, c) sin mφ_c.
                let mut sums = vec![[[0.0f64; 3]; 2]; order + 1];
                for c in 0..w {
                    let t = map.texels[r * w + c];
                    for (m, s) in sums.iter_mut().enumerate() {
                        let [co, si] = trig[c * (order + 1) + m];
                        for k in 0..3 {
                            s[0][k] += t[k] as f64 * co;
                            s[1][k] += t[k] as f64 * si;
                        }
                    }
                }
                let mut out = vec![[0.0f64; 3]; coefficients(order)];
                for l in 0..=order {
                    for m in 0..=l {
                        let p = omega * norm(l, m) * legendre[l * (l + 1) / 2 + m];
                        for k in 0..3 {
                            if m == 0 {
                                out[l * l + l][k] = p * sums[0][0][k];
                            } else {
                                out[l * l + l + m][k] = std::f64::consts::SQRT_2 * p * sums[m][0][k];
                                out[l * l + l - m][k] = std::f64::consts::SQRT_2 * p * sums[m][1][k];
                            }
                        }
                    }
                }
                out
            })
            .collect();
        let mut coeffs = vec![[0.0f64; 3]; coefficients(order)];
        for row in &rows {
            for (c, r) in coeffs.iter_mut().zip(row) {
                (0..3).for_each(|k| c[k] += r[k]);
            }
        }
        ShLight { order, coeffs }
    }

    /// The lighting after rotating the map about `+y` by `degrees` (the convention of
    /// [`crate::render_env`]: radiance from `d` is the map's at `R(−θ) d`). `φ` of `R(−θ) d` is
    /// `φ − θ`, so the pair `(a, b)` of `cos mφ`, `sin mφ` becomes
    /// `(a cos mθ − b sin mθ, a sin mθ + b cos mθ)`.
    pub fn rotated(&self, degrees: f64) -> ShLight {
        let theta = degrees.to_radians();
        let mut coeffs = self.coeffs.clone();
        for l in 1..=self.order {
            for m in 1..=l {
                let (s, c) = (m as f64 * theta).sin_cos();
                let (a, b) = (self.coeffs[l * l + l + m], self.coeffs[l * l + l - m]);
                for k in 0..3 {
                    coeffs[l * l + l + m][k] = a[k] * c - b[k] * s;
                    coeffs[l * l + l - m][k] = a[k] * s + b[k] * c;
                }
            }
        }
        ShLight { order: self.order, coeffs }
    }
}

/// A view's precomputed transfer (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Transfer {
    /// Image width and height of the view.
    pub width: usize,
    /// See `width`.
    pub height: usize,
    /// How it was computed.
    pub settings: TransferSettings,
    /// Whether visibility (cast shadows) is in it.
    pub shadows: bool,
    /// The masked pixels (row-major index), in order.
    pub pixels: Vec<u32>,
    /// Per masked pixel, per channel, `coefficients(order)` values: `[pixel][channel][coef]`.
    pub coeffs: Vec<f32>,
}

/// A tile of pixels' queries and where their values go.
#[derive(Default)]
struct Tile {
    queries: Vec<ShadingPoint>,
    /// Per query: the pixel's slot in the tile, the direction's index, `cos θi · 4π/N`.
    terms: Vec<(u32, u32, f32)>,
    brdf: Vec<[f32; 3]>,
}

/// Masked pixels per model call: with ~N/2 directions each, a few thousand queries per call.
const TILE: usize = 4;

impl Transfer {
    /// Precompute the transfer of `model` seen by `camera` over `geometry`, with cast shadows from
    /// `shadows` when given (a height field, or any other [`Occluder`]). `progress(done, total)`
    /// counts masked pixels.
    pub fn compute(
        model: &dyn Reflectance,
        camera: &Camera,
        geometry: &Geometry,
        settings: &TransferSettings,
        shadows: Option<&dyn Occluder>,
        progress: Option<Progress<'_>>,
    ) -> Result<Transfer> {
        settings.validate()?;
        let nc = coefficients(settings.order);
        let dirs = fibonacci_sphere(settings.directions);
        let mut basis = vec![0.0f64; dirs.len() * nc];
        for (d, row) in dirs.iter().zip(basis.chunks_exact_mut(nc)) {
            sh_basis(settings.order, *d, row);
        }
        let basis: Vec<f32> = basis.iter().map(|&x| x as f32).collect();
        let weight = 4.0 * PI / dirs.len() as f64;
        let pixels: Vec<u32> = (0..geometry.len()).filter(|&i| geometry.mask[i]).map(|i| i as u32).collect();
        let mut coeffs = vec![0.0f32; pixels.len() * 3 * nc];
        let done = AtomicUsize::new(0);
        coeffs.par_chunks_mut(TILE * 3 * nc).zip(pixels.par_chunks(TILE)).for_each_init(
            Tile::default,
            |tile, (out, px)| {
                tile.queries.clear();
                tile.terms.clear();
                for (slot, &i) in px.iter().enumerate() {
                    let i = i as usize;
                    let Some(n) = Vec3::from_f32(geometry.normal[i]).try_normalize() else { continue };
                    let p = Vec3::from_f32(geometry.position[i]);
                    let (v, xy) = (camera.towards(p), geometry.surface[i].map(|c| c as f64));
                    for (j, &l) in dirs.iter().enumerate() {
                        let cos_i = n.dot(l);
                        if cos_i <= 0.0 || shadows.is_some_and(|s| s.occluded(i, l)) {
                            continue;
                        }
                        tile.queries.push(ShadingPoint { xy, n, l, v });
                        tile.terms.push((slot as u32, j as u32, (cos_i * weight) as f32));
                    }
                }
                tile.brdf.clear();
                tile.brdf.resize(tile.queries.len(), [0.0; 3]);
                if !tile.queries.is_empty() {
                    model.eval_batch(&tile.queries, &mut tile.brdf);
                }
                accumulate(tile, &basis, nc, out);
                if let Some(report) = progress {
                    report(done.fetch_add(px.len(), Ordering::Relaxed) + px.len(), pixels.len());
                }
            },
        );
        Ok(Transfer {
            width: geometry.width,
            height: geometry.height,
            settings: *settings,
            shadows: shadows.is_some(),
            pixels,
            coeffs,
        })
    }

    /// The SH coefficients of `map` at this transfer's order.
    pub fn project_map(&self, map: &EnvMap) -> ShLight {
        ShLight::project(map, self.settings.order)
    }

    /// The image under `light` (`width × height`, unmasked pixels 0): a dot product per pixel
    /// and channel.
    pub fn shade(&self, light: &ShLight) -> Vec<[f32; 3]> {
        let nc = coefficients(self.settings.order);
        let per_channel: Vec<Vec<f32>> =
            (0..3).map(|k| light.coeffs.iter().take(nc).map(|c| c[k] as f32).collect()).collect();
        let mut image = vec![[0.0f32; 3]; self.width * self.height];
        let values: Vec<[f32; 3]> = self
            .coeffs
            .par_chunks_exact(3 * nc)
            .map(|t| std::array::from_fn(|k| dot(&t[k * nc..(k + 1) * nc], &per_channel[k]).max(0.0)))
            .collect();
        for (&i, v) in self.pixels.iter().zip(values) {
            image[i as usize] = v;
        }
        image
    }
}

/// `Σ a_i b_i` in 8 independent partial sums, so the compiler can keep them in SIMD lanes (a
/// single running f32 sum must be added in order and does not vectorize).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// Add each query's `f · cos · w · Y(l)` into its pixel's coefficients.
fn accumulate(tile: &Tile, basis: &[f32], nc: usize, out: &mut [f32]) {
    out.fill(0.0);
    for (f, &(slot, j, w)) in tile.brdf.iter().zip(&tile.terms) {
        let y = &basis[j as usize * nc..(j as usize + 1) * nc];
        for k in 0..3 {
            let g = if f[k].is_finite() { f[k].max(0.0) * w } else { 0.0 };
            if g == 0.0 {
                continue;
            }
            let dst = &mut out[(slot as usize * 3 + k) * nc..(slot as usize * 3 + k + 1) * nc];
            dst.iter_mut().zip(y).for_each(|(d, &b)| *d += g * b);
        }
    }
}

/// A transfer's file metadata.
#[derive(Serialize, Deserialize)]
struct TransferMeta {
    width: usize,
    height: usize,
    settings: TransferSettings,
    shadows: bool,
    basis: String,
}

/// The `kind` of a transfer file.
pub const FILE_KIND: &str = "transfer";

impl Transfer {
    /// Write as a refshare tensor file (safetensors + JSON metadata, atomically): kind
    /// `transfer`, tensors `pixels [P]` (u32) and `transfer [P, 3, (L+1)²]` (f32).
    pub fn save(&self, path: &Path, provenance: refshare_core::model_file::Provenance) -> Result<()> {
        let meta = TransferMeta {
            width: self.width,
            height: self.height,
            settings: self.settings,
            shadows: self.shadows,
            basis: "real SH, pole +y, phi = atan2(x, z), index l*l + l + m (docs/method.md)".into(),
        };
        let mut file = ModelFile::with_meta(FILE_KIND, &meta);
        file.provenance = provenance;
        let nc = coefficients(self.settings.order);
        file.put_u32("pixels", &[self.pixels.len()], self.pixels.clone(), "masked pixels, row-major index");
        file.put_f32(
            "transfer",
            &[self.pixels.len(), 3, nc],
            self.coeffs.clone(),
            "per pixel and channel: SH coefficients of f * cos * visibility",
        );
        file.save(path)
    }

    /// Read a transfer file; errors name the file and the problem.
    pub fn load(path: &Path) -> Result<Transfer> {
        Transfer::from_file(&ModelFile::load(path)?, path)
    }

    /// The transfer in a tensor file read from `path` (which errors name).
    pub fn from_file(file: &ModelFile, path: &Path) -> Result<Transfer> {
        if file.kind != FILE_KIND {
            return Err(Error::format(
                path,
                format!(
                    "this is a `{}` file, not a transfer (write one with `refshare transfer`)",
                    file.kind
                ),
            ));
        }
        let meta: TransferMeta = file.meta_as()?;
        meta.settings.validate().map_err(|e| Error::format(path, e.to_string()))?;
        let nc = coefficients(meta.settings.order);
        let (_, pixels) = file.get_u32("pixels", &[None])?;
        let (_, coeffs) = file.get_f32("transfer", &[Some(pixels.len()), Some(3), Some(nc)])?;
        if let Some(&p) = pixels.iter().find(|&&p| p as usize >= meta.width * meta.height) {
            return Err(Error::format(path, format!("pixel {p} is outside {}x{}", meta.width, meta.height)));
        }
        Ok(Transfer {
            width: meta.width,
            height: meta.height,
            settings: meta.settings,
            shadows: meta.shadows,
            pixels,
            coeffs,
        })
    }
}

/// Relight: the image of `transfer` under `map` rotated by `rotate` degrees about `+y`.
pub fn relight(transfer: &Transfer, map: &EnvMap, rotate: f64) -> Vec<[f32; 3]> {
    transfer.shade(&transfer.project_map(map).rotated(rotate))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_is_orthonormal_on_the_sphere() {
        let order = 6;
        let nc = coefficients(order);
        let dirs = fibonacci_sphere(20_000);
        let mut gram = vec![0.0f64; nc * nc];
        let mut y = vec![0.0; nc];
        for d in &dirs {
            sh_basis(order, *d, &mut y);
            for a in 0..nc {
                for b in 0..nc {
                    gram[a * nc + b] += y[a] * y[b] * 4.0 * PI / dirs.len() as f64;
                }
            }
        }
        for a in 0..nc {
            for b in 0..nc {
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((gram[a * nc + b] - want).abs() < 2e-3, "<Y{a}, Y{b}> = {}", gram[a * nc + b]);
            }
        }
    }

    #[test]
    fn projecting_a_rotated_map_equals_rotating_the_coefficients() {
        // A smooth map (a band-limited function plus a constant), rotated by a whole number of
        // columns so that both routes see the same texels.
        let (w, h) = (64, 32);
        let field = |d: Vec3| [1.0 + 0.5 * d.x + 0.3 * d.y * d.z, 1.0 + 0.2 * d.z, 1.0 - 0.4 * d.x * d.y];
        let make = |deg: f64| {
            let texels = (0..w * h)
                .map(|i| {
                    let d = EnvMap::direction_at(
                        ((i % w) as f64 + 0.5) / w as f64,
                        ((i / w) as f64 + 0.5) / h as f64,
                    );
                    let c = field(crate::render::rotate_about_y(d, -deg));
                    c.map(|x| x as f32)
                })
                .collect();
            EnvMap::new(w, h, texels, Path::new("smooth")).unwrap()
        };
        let deg = 360.0 * 5.0 / w as f64;
        let a = ShLight::project(&make(deg), 4);
        let b = ShLight::project(&make(0.0), 4).rotated(deg);
        for (x, y) in a.coeffs.iter().zip(&b.coeffs) {
            for k in 0..3 {
                assert!((x[k] - y[k]).abs() < 1e-9, "{x:?} vs {y:?}");
            }
        }
        // The constant term of a map is its mean radiance × √(4π).
        let c = ShLight::project(&make(0.0), 0).coeffs[0];
        assert!((c[1] / (4.0 * PI).sqrt() - 1.0).abs() < 1e-3, "{c:?}");
    }
}
