//! The saddle-point system of the linear-kernel RBF, reduced to a symmetric positive definite one
//! that can grow as centres join.
//!
//! With `ψ(r) = r` and a degree-1 polynomial the system is `[Ψ − ρI  P; Pᵀ 0] [λ; c] = [f; 0]`.
//! It is indefinite, but `ψ` is conditionally negative definite: on the null space of `Pᵀ` the
//! matrix `Ψ` is negative definite. We use the null-space basis that is *local* to each centre:
//! the first `d + 1` centres are anchors `a₀…a_d`; every other centre `xⱼ` contributes the vector
//! `zⱼ = eⱼ − Σₖ Lₖ(xⱼ) e_{aₖ}`, with `L` the barycentric coordinates about the anchors. Then
//! `Pᵀ zⱼ = 0` because `L` reproduces degree-1 polynomials, and
//!
//! `G = −Zᵀ(Ψ − ρI)Z`,  `Gⱼₗ = −K̃(xⱼ, xₗ) + ρ (δⱼₗ + L(xⱼ)·L(xₗ))`,
//! `K̃(x, y) = ψ(x, y) − L(x)·g(y) − L(y)·g(x) + L(x)ᵀ A L(y)`,  `g(y)ₖ = ψ(aₖ, y)`, `Aₖₗ = ψ(aₖ, aₗ)`,
//!
//! is symmetric positive definite. Because `zⱼ` depends only on `xⱼ`, a new centre adds one row and
//! column to `G` and leaves the old entries alone, so the Cholesky factor `G = RᵀR` grows by a
//! triangular solve and a small factorization instead of being recomputed: a greedy run to `N`
//! centres costs about one factorization of size `N`.
//!
//! After `G μ = −Zᵀ f`, the weights are `λⱼ = μⱼ` and `λ_{aₖ} = −Σⱼ Lₖ(xⱼ) μⱼ`, and the polynomial
//! is the one that takes the values `f − (Ψ − ρI)λ` at the anchors.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor as llt;
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve as tri;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::geometry::Affine;
use crate::RbfError;

/// Euclidean distance between two coordinate rows.
#[inline]
pub(crate) fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// The growing reduced system: anchors, the non-anchor centres with their per-centre terms, and
/// the upper Cholesky factor `R` of `G` (column-major, leading dimension `cap`).
pub(crate) struct Saddle {
    dim: usize,
    channels: usize,
    smoothing: f64,
    affine: Affine,
    anchors: Vec<f64>,
    anchor_values: Vec<f64>,
    /// `ψ(aₖ, aₗ)`, `(d+1) × (d+1)`.
    anchor_kernel: Vec<f64>,
    /// Non-anchor centres (scaled), `n × d`.
    coords: Vec<f64>,
    values: Vec<f64>,
    /// `L(xⱼ)`, `g(xⱼ)` and `h(xⱼ) = A L(xⱼ)`, each `n × (d+1)`.
    lag: Vec<f64>,
    g: Vec<f64>,
    h: Vec<f64>,
    factor: Vec<f64>,
    cap: usize,
    par: Par,
}

impl Saddle {
    /// Starts a system from `dim + 1` anchors (scaled coordinates `(d+1) × d`, values `(d+1) × channels`).
    /// Fails with `None` if the anchors are affinely dependent.
    pub(crate) fn new(
        dim: usize,
        channels: usize,
        smoothing: f64,
        anchors: Vec<f64>,
        anchor_values: Vec<f64>,
        par: Par,
    ) -> Option<Self> {
        let affine = Affine::new(&anchors, dim)?;
        let m = dim + 1;
        let mut anchor_kernel = vec![0.0; m * m];
        for k in 0..m {
            for l in 0..m {
                anchor_kernel[k * m + l] =
                    dist(&anchors[k * dim..(k + 1) * dim], &anchors[l * dim..(l + 1) * dim]);
            }
        }
        Some(Self {
            dim,
            channels,
            smoothing,
            affine,
            anchors,
            anchor_values,
            anchor_kernel,
            coords: Vec::new(),
            values: Vec::new(),
            lag: Vec::new(),
            g: Vec::new(),
            h: Vec::new(),
            factor: Vec::new(),
            cap: 0,
            par,
        })
    }

    /// Number of non-anchor centres.
    pub(crate) fn len(&self) -> usize {
        self.coords.len() / self.dim
    }

    /// Entry `G[j][l]` of the reduced matrix (non-anchor indices).
    #[inline]
    fn entry(&self, j: usize, l: usize) -> f64 {
        let (d, m) = (self.dim, self.dim + 1);
        let xj = &self.coords[j * d..(j + 1) * d];
        let xl = &self.coords[l * d..(l + 1) * d];
        let (lj, ll) = (&self.lag[j * m..(j + 1) * m], &self.lag[l * m..(l + 1) * m]);
        let (gj, gl) = (&self.g[j * m..(j + 1) * m], &self.g[l * m..(l + 1) * m]);
        let hl = &self.h[l * m..(l + 1) * m];
        let mut k_tilde = dist(xj, xl);
        let mut ll_dot = 0.0;
        for k in 0..m {
            k_tilde += -lj[k] * gl[k] - ll[k] * gj[k] + lj[k] * hl[k];
            ll_dot += lj[k] * ll[k];
        }
        let delta = if j == l { 1.0 } else { 0.0 };
        -k_tilde + self.smoothing * (delta + ll_dot)
    }

    /// Adds centres (scaled coordinates `k × d`, values `k × channels`) and extends the factor.
    /// Fails if the grown matrix is not positive definite (coincident or nearly coincident centres).
    pub(crate) fn add(&mut self, coords: &[f64], values: &[f64]) -> Result<(), RbfError> {
        let (d, m) = (self.dim, self.dim + 1);
        let old = self.len();
        let k = coords.len() / d;
        if k == 0 {
            return Ok(());
        }
        self.coords.extend_from_slice(coords);
        self.values.extend_from_slice(values);
        let mut l = vec![0.0; m];
        for x in coords.chunks_exact(d) {
            self.affine.lagrange(x, &mut l);
            self.lag.extend_from_slice(&l);
            for a in self.anchors.chunks_exact(d) {
                self.g.push(dist(a, x));
            }
            for r in 0..m {
                self.h.push((0..m).map(|c| self.anchor_kernel[r * m + c] * l[c]).sum());
            }
        }
        let n = old + k;
        self.reserve(old, n);
        let cap = self.cap;
        // Fill the new columns (upper triangle incl. diagonal) of G.
        let mut factor = std::mem::take(&mut self.factor);
        factor[old * cap..n * cap].par_chunks_mut(cap).enumerate().for_each(|(c, col)| {
            let l = old + c;
            for (j, slot) in col[..=l].iter_mut().enumerate() {
                *slot = self.entry(j, l);
            }
        });
        let result = self.extend_factor(&mut factor, old, k);
        self.factor = factor;
        if let Err(e) = result {
            // Leave the system as it was, so that a caller may retry without these centres.
            self.coords.truncate(old * d);
            self.values.truncate(old * self.channels);
            self.lag.truncate(old * m);
            self.g.truncate(old * m);
            self.h.truncate(old * m);
            return Err(e);
        }
        Ok(())
    }

    /// Ensures the factor storage holds at least `n` columns, growing geometrically.
    fn reserve(&mut self, old: usize, n: usize) {
        if n <= self.cap {
            return;
        }
        let new_cap = n.max(self.cap + self.cap / 2);
        let mut new = vec![0.0; new_cap * new_cap];
        for c in 0..old {
            new[c * new_cap..c * new_cap + c + 1]
                .copy_from_slice(&self.factor[c * self.cap..c * self.cap + c + 1]);
        }
        self.factor = new;
        self.cap = new_cap;
    }

    /// Given `R₁₁` in columns `0..old` and `G₁₂`, `G₂₂` in columns `old..old+k`, computes
    /// `R₁₂ = R₁₁⁻ᵀ G₁₂` and `R₂₂ = chol(G₂₂ − R₁₂ᵀ R₁₂)` in place.
    fn extend_factor(&self, factor: &mut [f64], old: usize, k: usize) -> Result<(), RbfError> {
        let cap = self.cap;
        let n = old + k;
        let (left, right) = factor[..n * cap].split_at_mut(old * cap);
        let r11 = MatRef::from_column_major_slice_with_stride(&left[..], old, old, cap);
        let block = MatMut::from_column_major_slice_with_stride_mut(right, n, k, cap);
        let (mut top, mut bottom) = block.split_at_row_mut(old);
        if old > 0 {
            tri::solve_lower_triangular_in_place(r11.transpose(), top.rb_mut(), self.par);
            // Only the upper triangle of `bottom` is meaningful; update it in full (cheap: k × k × old).
            matmul(bottom.rb_mut(), Accum::Add, top.rb().transpose(), top.rb(), -1.0, self.par);
        }
        let req = llt::cholesky_in_place_scratch::<f64>(k, self.par, Default::default());
        let mut mem = MemBuffer::new(req);
        llt::cholesky_in_place(
            bottom.transpose_mut(),
            Default::default(),
            self.par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| {
            let index = match e {
                llt::LltError::NonPositivePivot { index } => index,
            };
            RbfError::Numerical(format!(
                "reduced system not positive definite at centre {} of {}: centres nearly coincide or \
                 the system is too ill-conditioned",
                old + index + self.dim + 1,
                n + self.dim + 1
            ))
        })?;
        Ok(())
    }

    /// Solves the system: returns `(λ, c)` with `λ` for all centres, anchors first
    /// (`(d + 1 + len) × channels`), and polynomial coefficients in scaled coordinates
    /// (`(d + 1) × channels`, row 0 the constant).
    pub(crate) fn solve(&self) -> (Vec<f64>, Vec<f64>) {
        let (d, m, ch) = (self.dim, self.dim + 1, self.channels);
        let n = self.len();
        // rhs = −Zᵀ f, column-major n × ch.
        let mut rhs = vec![0.0; n * ch];
        for j in 0..n {
            let lj = &self.lag[j * m..(j + 1) * m];
            for c in 0..ch {
                let anchor_part: f64 = (0..m).map(|k| lj[k] * self.anchor_values[k * ch + c]).sum();
                rhs[c * n + j] = -(self.values[j * ch + c] - anchor_part);
            }
        }
        if n > 0 {
            let r = MatRef::from_column_major_slice_with_stride(&self.factor[..], n, n, self.cap);
            let mut b = MatMut::from_column_major_slice_mut(&mut rhs, n, ch);
            tri::solve_lower_triangular_in_place(r.transpose(), b.rb_mut(), self.par);
            tri::solve_upper_triangular_in_place(r, b.rb_mut(), self.par);
        }
        let mut lambda = vec![0.0; (m + n) * ch];
        for j in 0..n {
            let lj = &self.lag[j * m..(j + 1) * m];
            for c in 0..ch {
                let mu = rhs[c * n + j];
                lambda[(m + j) * ch + c] = mu;
                for k in 0..m {
                    lambda[k * ch + c] -= lj[k] * mu;
                }
            }
        }
        // Polynomial values at the anchors: f − (Ψ − ρI) λ.
        let mut at_anchors = self.anchor_values.clone();
        for k in 0..m {
            let a = &self.anchors[k * d..(k + 1) * d];
            for c in 0..ch {
                at_anchors[k * ch + c] += self.smoothing * lambda[k * ch + c];
            }
            for i in 0..m + n {
                let x = if i < m {
                    &self.anchors[i * d..(i + 1) * d]
                } else {
                    &self.coords[(i - m) * d..(i - m + 1) * d]
                };
                let r = dist(a, x);
                for c in 0..ch {
                    at_anchors[k * ch + c] -= lambda[i * ch + c] * r;
                }
            }
        }
        let poly = self.affine.coefficients(&at_anchors, ch);
        (lambda, poly)
    }
}
