//! Measured MERL materials (Matusik et al. 2003) through small neural fits (Sztrajman et al. 2021,
//! "Neural BRDF representation and importance sampling"): a 6-21-21-3 multilayer perceptron per
//! material, read from JSON (`"format": "nbrdf-mlp-v1"`, see `data/nbrdf/SOURCE.md`).
//!
//! The network's input for unit `l`, `v` is `[sin θh, 0, cos θh, dx, dy, dz]` with
//! `d = (sin θd cos φd, sin θd sin φd, cos θd)` (Rusinkiewicz angles, `φh = 0`); its output is
//! linear RGB (1/sr).
//!
//! Reciprocity. Swapping `l` and `v` maps `φd` to `φd + π`, and the fit respects that only
//! approximately: the data README says a few percent, but on a grid over the hemisphere (both
//! cosines > 0.2, blue channel > 10⁻³) the raw fits differ by up to 10–100 % between `(l, v)` and
//! `(v, l)` (blue-metallic-paint 31 %, in its low tails), and far more at grazing angles. [`Nbrdf::eval_local`] therefore returns the average of the network at `φd` and
//! `φd + π`: exactly reciprocal (the RBF method's `(u, v, w)` domain assumes it, so a
//! non-reciprocal ground truth would count the fit's asymmetry as the method's error), and equal
//! to the measured table up to the fit's own error. [`Nbrdf::eval_network_local`] is the raw fit.
//! At `θh ≈ 0` the isotropic convention `φd = 0` of [`crate::angles::IsoAngles`] is used, so the
//! value does not depend on the choice of tangent.
//!
//! The fits extrapolate at grazing angles: e.g. white-paint reaches f ≈ 1.7·10³ at
//! `cos θi = cos θo ≈ 0.008`. Values are returned as the network gives them (clamped at 0 by
//! its last activation), not capped.

use super::{above_horizon, reflectance_via_local, LocalBrdf};
use crate::angles::halfway_difference_local;
use crate::error::{Error, Result};
use crate::math::Vec3;
use std::path::Path;

/// The widest layer the stack-allocated evaluation supports.
const MAX_WIDTH: usize = 64;

/// The format tag this reader understands.
pub const NBRDF_FORMAT: &str = "nbrdf-mlp-v1";

/// The vendored fits: `(name, JSON text)`, available through [`Nbrdf::builtin`].
pub const NBRDF_MATERIALS: [(&str, &str); 7] = [
    ("blue-metallic-paint", include_str!("../../data/nbrdf/blue-metallic-paint.json")),
    ("chrome-steel", include_str!("../../data/nbrdf/chrome-steel.json")),
    ("gold-metallic-paint", include_str!("../../data/nbrdf/gold-metallic-paint.json")),
    ("nickel", include_str!("../../data/nbrdf/nickel.json")),
    ("pink-fabric", include_str!("../../data/nbrdf/pink-fabric.json")),
    ("red-plastic", include_str!("../../data/nbrdf/red-plastic.json")),
    ("white-paint", include_str!("../../data/nbrdf/white-paint.json")),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Activation {
    Relu,
    ExpMinusOneRelu,
}

/// One dense layer `y = act(x · W + b)`, `W` stored row-major as `inputs × outputs`.
#[derive(Clone, Debug, PartialEq)]
struct Dense {
    inputs: usize,
    outputs: usize,
    weights: Vec<f64>,
    bias: Vec<f64>,
    activation: Activation,
}

impl Dense {
    #[inline]
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        let y = &mut y[..self.outputs];
        y.copy_from_slice(&self.bias);
        for (xi, row) in x[..self.inputs].iter().zip(self.weights.chunks_exact(self.outputs)) {
            for (yj, w) in y.iter_mut().zip(row) {
                *yj += xi * w;
            }
        }
        for yj in y.iter_mut() {
            *yj = self.activation.apply(*yj);
        }
    }
}

impl Activation {
    #[inline]
    fn apply(self, x: f64) -> f64 {
        match self {
            Activation::Relu => x.max(0.0),
            Activation::ExpMinusOneRelu => (x.exp() - 1.0).max(0.0),
        }
    }
}

/// A measured material as a neural fit. Build with [`Nbrdf::builtin`], [`Nbrdf::from_file`] or
/// [`Nbrdf::from_json_str`].
#[derive(Clone, Debug, PartialEq)]
pub struct Nbrdf {
    /// The material's name (from the file's `"name"`, else the file stem).
    pub name: String,
    layers: Vec<Dense>,
}

#[derive(serde::Deserialize)]
struct FileJson {
    name: Option<String>,
    format: Option<String>,
    layers: Option<Vec<LayerJson>>,
}

#[derive(serde::Deserialize)]
struct LayerJson {
    weights: Vec<Vec<f64>>,
    bias: Vec<f64>,
    activation: String,
}

impl Nbrdf {
    /// One of the seven vendored materials (see [`NBRDF_MATERIALS`]), or `None`.
    pub fn builtin(name: &str) -> Option<Nbrdf> {
        let (_, text) = NBRDF_MATERIALS.iter().find(|(n, _)| *n == name)?;
        // The vendored files are checked by the tests; a failure here is a packaging bug.
        Some(
            Nbrdf::parse(text, Path::new(&format!("builtin nbrdf {name}")), name)
                .expect("vendored nbrdf parses"),
        )
    }

    /// Reads a fit from a JSON file; errors name the file and what is wrong.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Nbrdf> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Nbrdf::parse(&text, path, &stem)
    }

    /// Parses a fit from JSON text (errors name the source as `<nbrdf JSON string>`).
    pub fn from_json_str(json: &str) -> Result<Nbrdf> {
        Nbrdf::parse(json, Path::new("<nbrdf JSON string>"), "nbrdf")
    }

    fn parse(text: &str, path: &Path, default_name: &str) -> Result<Nbrdf> {
        let file: FileJson = serde_json::from_str(text)
            .map_err(|e| Error::format(path, format!("not valid nbrdf JSON: {e}")))?;
        match file.format.as_deref() {
            Some(NBRDF_FORMAT) => {}
            Some(other) => {
                return Err(Error::format(
                    path,
                    format!("\"format\" is {other:?}, expected {NBRDF_FORMAT:?}"),
                ))
            }
            None => {
                return Err(Error::format(path, format!("missing \"format\" (expected {NBRDF_FORMAT:?})")))
            }
        }
        let layers = file.layers.ok_or_else(|| Error::format(path, "missing \"layers\""))?;
        if layers.is_empty() {
            return Err(Error::format(path, "\"layers\" is empty"));
        }
        let mut dense = Vec::with_capacity(layers.len());
        let mut width = 6;
        for (i, layer) in layers.into_iter().enumerate() {
            let bad = |problem: String| Error::format(path, format!("layer {i}: {problem}"));
            let outputs = layer.bias.len();
            if layer.weights.len() != width {
                return Err(bad(format!(
                    "weights have {} rows, expected {width} inputs",
                    layer.weights.len()
                )));
            }
            if outputs == 0 || outputs > MAX_WIDTH {
                return Err(bad(format!("{outputs} outputs (bias length), expected 1..={MAX_WIDTH}")));
            }
            if let Some((r, row)) = layer.weights.iter().enumerate().find(|(_, row)| row.len() != outputs) {
                return Err(bad(format!("weights row {r} has {} columns, bias has {outputs}", row.len())));
            }
            let weights: Vec<f64> = layer.weights.into_iter().flatten().collect();
            if weights.iter().chain(&layer.bias).any(|w| !w.is_finite()) {
                return Err(bad("non-finite weight or bias".into()));
            }
            let activation = match layer.activation.as_str() {
                "relu" => Activation::Relu,
                "exp_minus_one_relu" => Activation::ExpMinusOneRelu,
                other => {
                    return Err(bad(format!(
                        "unknown activation {other:?} (known: relu, exp_minus_one_relu)"
                    )))
                }
            };
            dense.push(Dense { inputs: width, outputs, weights, bias: layer.bias, activation });
            width = outputs;
        }
        if width != 3 {
            return Err(Error::format(path, format!("last layer has {width} outputs, expected 3 (RGB)")));
        }
        Ok(Nbrdf { name: file.name.unwrap_or_else(|| default_name.to_string()), layers: dense })
    }

    /// The network on its raw input `[sin θh, 0, cos θh, dx, dy, dz]`.
    #[inline]
    pub fn eval_network(&self, input: [f64; 6]) -> [f64; 3] {
        let mut a = [0.0; MAX_WIDTH];
        let mut b = [0.0; MAX_WIDTH];
        a[..6].copy_from_slice(&input);
        for layer in &self.layers {
            layer.apply(&a, &mut b);
            std::mem::swap(&mut a, &mut b);
        }
        [a[0], a[1], a[2]]
    }

    /// The raw (not symmetrized) fit for local unit directions; 0 below the horizon.
    #[inline]
    pub fn eval_network_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        if !above_horizon(l, v) {
            return [0.0; 3];
        }
        let (sh, ch, d) = halfway_difference_local(l, v);
        self.eval_network([sh, 0.0, ch, d.x, d.y, d.z])
    }

    /// The network at `d` and at its reciprocal partner `(−dx, −dy, dz)` in one pass: the
    /// first layer's shared part is computed once and every weight is loaded once for both.
    #[inline]
    fn eval_network_pair(&self, sh: f64, ch: f64, d: Vec3) -> ([f64; 3], [f64; 3]) {
        let mut a = [0.0; MAX_WIDTH];
        let mut b = [0.0; MAX_WIDTH];
        let first = &self.layers[0];
        let n = first.outputs;
        let w = &first.weights;
        let (w0, w2, w3, w4, w5) =
            (&w[..n], &w[2 * n..3 * n], &w[3 * n..4 * n], &w[4 * n..5 * n], &w[5 * n..6 * n]);
        for j in 0..n {
            let shared = first.bias[j] + sh * w0[j] + ch * w2[j] + d.z * w5[j];
            let odd = d.x * w3[j] + d.y * w4[j];
            a[j] = first.activation.apply(shared + odd);
            b[j] = first.activation.apply(shared - odd);
        }
        let (mut ya, mut yb) = ([0.0; MAX_WIDTH], [0.0; MAX_WIDTH]);
        for layer in &self.layers[1..] {
            let m = layer.outputs;
            let (ya, yb) = (&mut ya[..m], &mut yb[..m]);
            ya.copy_from_slice(&layer.bias);
            yb.copy_from_slice(&layer.bias);
            for ((xa, xb), w) in a.iter().zip(&b).zip(layer.weights.chunks_exact(m)) {
                for ((pa, pb), wj) in ya.iter_mut().zip(yb.iter_mut()).zip(w) {
                    *pa += xa * wj;
                    *pb += xb * wj;
                }
            }
            for j in 0..m {
                a[j] = layer.activation.apply(ya[j]);
                b[j] = layer.activation.apply(yb[j]);
            }
        }
        ([a[0], a[1], a[2]], [b[0], b[1], b[2]])
    }

    /// RGB BRDF value for local unit directions (`n = +z`), made exactly reciprocal by averaging
    /// the fit at `φd` and `φd + π`; 0 below the horizon.
    #[inline]
    pub fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        if !above_horizon(l, v) {
            return [0.0; 3];
        }
        let (sh, ch, d) = halfway_difference_local(l, v);
        let (a, b) = self.eval_network_pair(sh, ch, d);
        std::array::from_fn(|c| 0.5 * (a[c] + b[c]))
    }
}

impl LocalBrdf for Nbrdf {
    fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        Nbrdf::eval_local(self, l, v)
    }
    fn name(&self) -> String {
        format!("nbrdf({})", self.name)
    }
}

reflectance_via_local!(Nbrdf);
