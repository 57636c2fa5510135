//! The GPU form of a model at a capture's fixed view: what a fragment shader needs to reproduce
//! [`refshare::render`] per pixel (the interactive viewer, docs/viewer.md).
//!
//! Each kind states its form in its own file, as a recipe of terms ([`refshare::gpu`]: the
//! program, i.e. the formula, and which tensors of the model file feed it); this module bakes a
//! recipe at a view's pixels and knows no kind by name. Everything that depends only on the
//! surface point is **baked per pixel**, in the same f32 values the CPU renderer uses: a map's
//! texel by [`refshare::texture::Grid::texel_of`], a direction-free per-point model's value
//! through the model itself, a per-point lobe's nearest point through the same [`PointMap`] the
//! model uses, the ambient term through [`Reflectance::ambient_at`]. What depends on the light —
//! an RBF, a parametric lobe — is handed over as pre-scaled f32 centres, weights and polynomial,
//! evaluated by the shader as [`refshare_rbf::Evaluator`] does (centres scaled by the metric and
//! shifted to their centroid, exact differences, `λ·‖s − c‖` summed), and as the lobe's natural
//! parameters per pixel. Kinds without a form are an error naming the ones with.
//!
//! A `regions` model takes its regions' recipe: every region's form is made by the same
//! function, each pixel takes its region's `P` and lobe parameters ([`GpuRegions::index`]), and
//! the shader its region's RBF.
//!
//! **Cast shadows.** A model that renders with the capture's cast shadows (`diffuse-base` and
//! `hybrid` fitted with them, [`Reflectance::casts_shadows`]) brings the capture's
//! [`HeightField`] as [`GpuShadows`]: the heights per pixel in f32, and the shader marches the
//! shadow ray of [`refshare::shadows`] over them — the same start, step, nearest-pixel look-up
//! (`round` as `floor(x + 0.5)`, the border at `−0.5`), margin and stops, in f32 instead of f64.
//! The two disagree only where a look-up lands within f32 rounding of a pixel boundary or a height
//! within it of the margin (the unit test counts them).

pub use refshare::gpu::{LobeFamily, Program};

use refshare::baselines::files::get_points;
use refshare::baselines::point_map::PointMap;
use refshare::gpu::{Factor, GpuRecipe, LobePart, StoredRbf, Terms};
use refshare::model_file::ModelFile;
use refshare::registry;
use refshare::shadows::HeightField;
use refshare::sharing::regions::RegionsModel;
use refshare::texture::{Grid, TexelMap};
use refshare::{Reflectance, ShadingPoint};
use refshare_capture::{Camera, Geometry};
use refshare_core::{Error, Result, Vec3};

/// Most RBF centres a GPU form takes: one texel row per centre coordinate block, and a loop the
/// shader runs per pixel (SwiftShader renders 2000 at 256² in seconds).
pub const MAX_CENTRES: usize = 16_384;
/// Largest image side (a WebGL2 texture of 4096 texels is supported everywhere).
pub const MAX_SIDE: usize = 4096;
/// Most Lafortune lobes a GPU form takes (each lobe is 6 parameters per pixel in the shader's
/// parameter texture).
pub const MAX_LOBES: usize = 8;

/// Most regions of a `regions` model a GPU form takes (the shader's uniform arrays).
pub const MAX_REGIONS: usize = 8;

/// `const int PROGRAM_… = id;` for every program: what the pages' GLSL compares `uProgram` with.
pub fn glsl_program_constants() -> String {
    Program::ALL.iter().map(|p| format!("const int {} = {};\n", p.glsl_constant(), p.id())).collect()
}

/// A parametric lobe with its natural parameters baked per pixel (the nearest fitted point's for
/// a per-point model, the one set everywhere for a homogeneous one).
#[derive(Clone, Debug, PartialEq)]
pub struct GpuLobe {
    /// The formula.
    pub family: LobeFamily,
    /// `pixels × family.params()`, zeros outside the mask.
    pub params: Vec<f32>,
}

impl GpuLobe {
    /// Pixel `i`'s parameters.
    pub fn at(&self, i: usize) -> &[f32] {
        let stride = self.family.params();
        &self.params[i * stride..(i + 1) * stride]
    }
}

/// An RBF in the evaluator's form: `f(q) = poly(q) + Σ λ_i ‖(q·m − shift) − c_i‖`.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuRbf {
    /// 3 (`u, v, w`), 4 (`x, y, u, v`: the single-image model) or 5 (`x, y, u, v, w`).
    pub dim: usize,
    /// Centres scaled by the metric and shifted, `n × dim`.
    pub centres: Vec<f32>,
    /// Weights, `n × 3`.
    pub lambda: Vec<f32>,
    /// Polynomial, `(dim + 1) × 3`: row 0 the constant, row `1 + j` coordinate `j`'s coefficient.
    pub poly: Vec<f32>,
    /// Diagonal metric.
    pub metric: Vec<f32>,
    /// Centroid of the scaled centres.
    pub shift: Vec<f32>,
}

impl GpuRbf {
    /// Number of centres.
    pub fn len(&self) -> usize {
        self.lambda.len() / 3
    }
    /// True without centres.
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }
}

/// A model's GPU form at one view of a capture.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuModel {
    /// The formula.
    pub program: Program,
    /// The RBF, for the programs that have one.
    pub rbf: Option<GpuRbf>,
    /// Per pixel `P` (zeros outside the mask), for the programs that have one.
    pub per_pixel: Option<Vec<[f32; 3]>>,
    /// Per pixel the scale `S` of the RBF term ([`refshare::gpu::Terms::rbf_scale`]; `None`: 1).
    pub rbf_scale: Option<Vec<f32>>,
    /// Per pixel ambient `max(a, 0)` (radiance per unit light), when the model has one.
    pub ambient: Option<Vec<[f32; 3]>>,
    /// The parametric lobe, for the programs that have one.
    pub lobe: Option<GpuLobe>,
    /// The height field of the cast shadows, for a model that renders with them.
    pub shadows: Option<GpuShadows>,
    /// The dichromatic model's specular RBF (one channel, handed over as the first of three).
    pub specular: Option<GpuRbf>,
    /// A `regions` model: which region answers at each pixel, and each region's RBF (then `rbf`
    /// is `None`).
    pub regions: Option<GpuRegions>,
}

/// A `regions` model's parts for the shader.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuRegions {
    /// Per pixel (single view) or per texel (mesh): the index into `rbfs` of the region whose model
    /// answers there (0 outside the mask).
    pub index: Vec<u8>,
    /// Each region's RBF, all of one dimension; empty when the regions' kind has none.
    pub rbfs: Vec<GpuRbf>,
}

impl GpuRegions {
    /// The RBFs a shader picks from by region: the regions', or else the one RBF.
    pub fn rbfs_or<'a>(regions: Option<&'a GpuRegions>, rbf: Option<&'a GpuRbf>) -> Vec<&'a GpuRbf> {
        regions.map_or_else(|| rbf.into_iter().collect(), |r| r.rbfs.iter().collect())
    }
}

impl GpuModel {
    /// The RBFs the shader picks from by region: the regions', or the one RBF.
    pub fn rbfs(&self) -> Vec<&GpuRbf> {
        GpuRegions::rbfs_or(self.regions.as_ref(), self.rbf.as_ref())
    }
}

/// A capture's height field as the shader marches it (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct GpuShadows {
    /// Height per pixel in pixel units; [`GpuShadows::OUTSIDE`] outside the mask.
    pub heights: Vec<f32>,
    /// The highest height: a ray above it is free.
    pub top: f32,
}

impl GpuShadows {
    /// The height of pixels outside the mask (finite: shaders need not keep infinities): below
    /// every ray, so it never occludes, and a pixel that has it casts no ray.
    pub const OUTSIDE: f32 = -3.0e38;

    /// The f32 heights of `field`.
    pub fn of(field: &HeightField, pixels: usize) -> GpuShadows {
        let heights = (0..pixels)
            .map(|i| {
                let z = field.at(i);
                if z.is_finite() {
                    z as f32
                } else {
                    GpuShadows::OUTSIDE
                }
            })
            .collect();
        GpuShadows { heights, top: (field.top() as f32).max(GpuShadows::OUTSIDE) }
    }
}

/// The GPU form of `model` (loaded from `file`) at `geometry` seen by `camera` (orthographic:
/// the shader uses one view direction).
pub fn gpu_form(
    file: &ModelFile,
    model: &dyn Reflectance,
    geometry: &Geometry,
    camera: &Camera,
) -> Result<GpuModel> {
    if !matches!(camera, Camera::Orthographic { .. }) {
        return Err(Error::invalid("camera", "the viewer renders orthographic captures only"));
    }
    if geometry.width > MAX_SIDE || geometry.height > MAX_SIDE {
        return Err(Error::invalid(
            "capture",
            format!(
                "{}x{} is larger than the viewer's {MAX_SIDE}x{MAX_SIDE}",
                geometry.width, geometry.height
            ),
        ));
    }
    let mut form = kind_form(file, model, geometry)?;
    form.ambient =
        model.has_ambient().then(|| per_pixel(geometry, |xy| model.ambient_at(xy).map(|a| a.max(0.0))));
    if model.casts_shadows() {
        let field = HeightField::from_geometry(geometry, camera)?;
        form.shadows = Some(GpuShadows::of(&field, geometry.len()));
    }
    check_centres(file, &form.rbfs())?;
    check_centres(file, &form.specular.iter().collect::<Vec<_>>())?;
    Ok(form)
}

/// The form of one model as its kind states it ([`refshare::gpu`]), without its ambient term and
/// cast shadows.
fn kind_form(file: &ModelFile, model: &dyn Reflectance, geometry: &Geometry) -> Result<GpuModel> {
    match registry::gpu_recipe(file)? {
        Some(GpuRecipe::Terms(terms)) => terms_form(&terms, model, geometry),
        Some(GpuRecipe::Regions) => regions_form(file, geometry),
        None => Err(Error::invalid(
            format!("model kind `{}`", file.kind),
            format!("has no GPU form in the viewer; kinds with one: {}", registry::gpu_kind_names()),
        )),
    }
}

/// A formula's terms baked at the pixels of `geometry`.
fn terms_form(terms: &Terms, model: &dyn Reflectance, geometry: &Geometry) -> Result<GpuModel> {
    let (rbf, specular) = rbfs(terms)?;
    let factor = match &terms.factor {
        None => None,
        Some(Factor::Map { file, tensor, scale }) => {
            Some(texel_map(file, tensor, geometry)?.into_iter().map(|p| p.map(|p| p * scale)).collect())
        }
        // Direction-free: its value with light and view along the normal is its value everywhere.
        Some(Factor::NearestPoint { .. }) => Some(per_pixel_brdf(model, geometry)),
    };
    let rbf_scale = match &terms.rbf_scale {
        None => None,
        Some(m) => {
            let map = TexelMap::<f32>::from_file(&m.file, &m.tensor)?;
            Some(per_pixel(geometry, |xy| map.lookup(xy)))
        }
    };
    let lobe = terms.lobe.as_ref().map(|part| lobe(part, geometry)).transpose()?;
    Ok(GpuModel {
        program: terms.program,
        rbf,
        per_pixel: factor,
        rbf_scale,
        ambient: None,
        lobe,
        shadows: None,
        specular,
        regions: None,
    })
}

/// A recipe's RBF and specular RBF in the evaluator's form, of one dimension.
pub(crate) fn rbfs(terms: &Terms) -> Result<(Option<GpuRbf>, Option<GpuRbf>)> {
    let of =
        |part: &Option<StoredRbf>| part.as_ref().map(|r| rbf_of(&r.file, &r.prefix, r.channels)).transpose();
    let (rbf, specular) = (of(&terms.rbf)?, of(&terms.specular)?);
    if let (Some(r), Some(g), Some(part)) = (&rbf, &specular, &terms.specular) {
        if r.dim != g.dim {
            return Err(Error::format(&part.file.path, "the model's two RBFs have different dimensions"));
        }
    }
    Ok((rbf, specular))
}

/// A `regions` model: every region's own form, each pixel taking its region's per-pixel values
/// and lobe parameters, and the shader its region's RBF. The regions share one kind (the fit
/// makes them so), hence one program.
fn regions_form(file: &ModelFile, geometry: &Geometry) -> Result<GpuModel> {
    let (model, forms) = region_forms(file, |sub, m| kind_form(sub, m, geometry))?;
    let bad = |what: String| Error::invalid(format!("model {}", file.path.display()), what);
    let first = &forms[0];
    let shape = |f: &GpuModel| (f.program, f.lobe.as_ref().map(|l| l.family), f.rbf.as_ref().map(|r| r.dim));
    if forms.iter().any(|f| shape(f) != shape(first)) {
        return Err(bad("its regions' models differ in kind, lobe or dimension".into()));
    }
    if first.specular.is_some() {
        return Err(bad("regions of `dichromatic` models have no GPU form".into()));
    }
    let index: Vec<u8> = (0..geometry.len())
        .map(|i| {
            let xy = geometry.surface[i];
            if geometry.mask[i] {
                model.region_at([xy[0] as f64, xy[1] as f64]) as u8
            } else {
                0
            }
        })
        .collect();
    let per_pixel = first.per_pixel.as_ref().map(|_| {
        index.iter().enumerate().map(|(i, &r)| forms[r as usize].per_pixel.as_ref().unwrap()[i]).collect()
    });
    // A region without a scale map has scale 1.
    let rbf_scale = forms.iter().any(|f| f.rbf_scale.is_some()).then(|| {
        index
            .iter()
            .enumerate()
            .map(|(i, &r)| forms[r as usize].rbf_scale.as_ref().map_or(1.0, |s| s[i]))
            .collect()
    });
    let lobe = first.lobe.as_ref().map(|l| GpuLobe {
        family: l.family,
        params: index
            .iter()
            .enumerate()
            .flat_map(|(i, &r)| forms[r as usize].lobe.as_ref().unwrap().at(i))
            .copied()
            .collect(),
    });
    let rbfs: Option<Vec<GpuRbf>> = forms.iter().map(|f| f.rbf.clone()).collect();
    Ok(GpuModel {
        program: first.program,
        rbf: None,
        per_pixel,
        rbf_scale,
        ambient: None,
        lobe,
        shadows: None,
        specular: None,
        regions: Some(GpuRegions { index, rbfs: rbfs.unwrap_or_default() }),
    })
}

/// A `regions` model of at most [`MAX_REGIONS`] regions and each region's form by `form_of` (an
/// error names the region).
pub(crate) fn region_forms<F>(
    file: &ModelFile,
    form_of: impl Fn(&ModelFile, &dyn Reflectance) -> Result<F>,
) -> Result<(RegionsModel, Vec<F>)> {
    let model = RegionsModel::from_file(file, &|f| refshare::registry::model_from_file(f))?;
    let bad = |what: String| Error::invalid(format!("model {}", file.path.display()), what);
    if model.regions.len() > MAX_REGIONS {
        return Err(bad(format!("{} regions is more than the viewer's {MAX_REGIONS}", model.regions.len())));
    }
    let forms = model
        .regions
        .iter()
        .map(|(label, sub, _)| {
            let mut sub_file = sub.to_file();
            sub_file.path = file.path.clone();
            form_of(&sub_file, sub.as_ref()).map_err(|e| bad(format!("region {label}: {e}")))
        })
        .collect::<Result<Vec<F>>>()?;
    Ok((model, forms))
}

/// At most [`MAX_CENTRES`] centres in the shader's texture of `rbfs` (one, or a regions model's).
pub(crate) fn check_centres(file: &ModelFile, rbfs: &[&GpuRbf]) -> Result<()> {
    let total: usize = rbfs.iter().map(|r| r.len()).sum();
    if total > MAX_CENTRES {
        return Err(Error::invalid(
            format!("model {}", file.path.display()),
            format!("{total} centres is more than the viewer's {MAX_CENTRES}"),
        ));
    }
    Ok(())
}

/// The RBF of `channels` (1 or 3) stored under `prefix`, in the evaluator's pre-scaled form; a
/// one-channel RBF is handed over as three channels, the second and third zero (the shader
/// evaluates three, and the first is the same sum).
pub(crate) fn rbf_of(file: &ModelFile, prefix: &str, channels: usize) -> Result<GpuRbf> {
    let (shape, centres) = file.get_f64(&format!("{prefix}centres"), &[None, None])?;
    let (n, dim) = (shape[0], shape[1]);
    if !(3..=5).contains(&dim) {
        return Err(Error::format(
            &file.path,
            format!("tensor `{prefix}centres` has {dim} columns, expected 3, 4 or 5"),
        ));
    }
    let (_, lambda) = file.get_f64(&format!("{prefix}lambda"), &[Some(n), Some(channels)])?;
    let (_, poly) = file.get_f64(&format!("{prefix}poly"), &[Some(dim + 1), Some(channels)])?;
    let (_, metric) = file.get_f64(&format!("{prefix}metric"), &[Some(dim)])?;
    let f32s = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let rgb = |v: &[f64]| -> Vec<f32> {
        v.chunks_exact(channels)
            .flat_map(|row| (0..3).map(|k| row.get(k).map_or(0.0, |&x| x as f32)))
            .collect()
    };
    let (lambda32, poly32, metric32) = (rgb(&lambda), rgb(&poly), f32s(&metric));
    // The evaluator's own scaling and shift, so that the shader computes exactly what it does.
    let interp = refshare_rbf::Interpolant::from_parts(dim, channels, metric, centres, lambda, poly)
        .map_err(|e| Error::format(&file.path, format!("RBF `{prefix}`: {e}")))?;
    let evaluator = interp.evaluator();
    Ok(GpuRbf {
        dim,
        centres: evaluator.scaled_centres(),
        lambda: lambda32,
        poly: poly32,
        metric: metric32,
        shift: f32s(evaluator.shift()),
    })
}

/// A parametric lobe with its parameters per pixel.
fn lobe(part: &LobePart, geometry: &Geometry) -> Result<GpuLobe> {
    let (file, stride) = (&part.file, checked_family(part)?.params());
    let params = if part.per_point {
        let points = get_points(file)?;
        let (_, p) = file.get_f64("params", &[Some(points.len()), Some(stride)])?;
        let map = PointMap::new(points);
        pixel_params(geometry, stride, |xy| map.nearest(xy).map(|i| &p[i * stride..(i + 1) * stride]))
    } else {
        let (_, p) = file.get_f64("params", &[Some(stride)])?;
        pixel_params(geometry, stride, |_| Some(&p[..]))
    };
    Ok(GpuLobe { family: part.family, params })
}

/// A lobe's family, its lobe count within the shader's limit.
pub(crate) fn checked_family(part: &LobePart) -> Result<LobeFamily> {
    if let LobeFamily::Lafortune { lobes } = part.family {
        if lobes > MAX_LOBES {
            return Err(Error::invalid(
                format!("model {}", part.file.path.display()),
                format!("{lobes} Lafortune lobes is more than the viewer's {MAX_LOBES}"),
            ));
        }
    }
    Ok(part.family)
}

/// `stride` parameters at every pixel inside the mask (zeros outside, and where `at` has none).
fn pixel_params<'a>(
    geometry: &Geometry,
    stride: usize,
    at: impl Fn([f64; 2]) -> Option<&'a [f64]>,
) -> Vec<f32> {
    let mut out = vec![0.0f32; geometry.len() * stride];
    for (i, row) in out.chunks_exact_mut(stride).enumerate() {
        let xy = geometry.surface[i];
        if let Some(p) = geometry.mask[i].then(|| at([xy[0] as f64, xy[1] as f64])).flatten() {
            row.iter_mut().zip(p).for_each(|(o, &v)| *o = v as f32);
        }
    }
    out
}

/// A per-point f32 `[H, W, 3]` tensor looked up at every pixel's surface coordinates.
fn texel_map(file: &ModelFile, name: &str, geometry: &Geometry) -> Result<Vec<[f32; 3]>> {
    let (shape, texels) = file.get_f32(name, &[None, None, Some(3)])?;
    let grid = Grid::new(shape[1], shape[0], name)?;
    Ok(per_pixel(geometry, |xy| {
        let t = grid.texel_of(xy);
        [texels[3 * t], texels[3 * t + 1], texels[3 * t + 2]]
    }))
}

/// `value(xy)` at every pixel inside the mask, zeros outside; `xy` as the renderer widens it.
fn per_pixel<T: Default>(geometry: &Geometry, value: impl Fn([f64; 2]) -> T) -> Vec<T> {
    (0..geometry.len())
        .map(|i| {
            let xy = geometry.surface[i];
            if geometry.mask[i] {
                value([xy[0] as f64, xy[1] as f64])
            } else {
                T::default()
            }
        })
        .collect()
}

/// The model's BRDF at every pixel with light and view along the normal (for direction-free
/// models: the value it has at every light).
fn per_pixel_brdf(model: &dyn Reflectance, geometry: &Geometry) -> Vec<[f32; 3]> {
    let queries: Vec<ShadingPoint> = (0..geometry.len())
        .map(|i| {
            let n = Vec3::from_f32(geometry.normal[i]).try_normalize().unwrap_or(Vec3::Z);
            let xy = geometry.surface[i];
            ShadingPoint { xy: [xy[0] as f64, xy[1] as f64], n, l: n, v: n }
        })
        .collect();
    let mut out = vec![[0.0f32; 3]; queries.len()];
    model.eval_batch(&queries, &mut out);
    for (o, &m) in out.iter_mut().zip(&geometry.mask) {
        if !m {
            *o = [0.0; 3];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare::synth::{synthesize, Scene, SynthSpec};
    use serde_json::json;

    /// The GPU form evaluated on the CPU in f32, as the shader does it, against the renderer.
    fn shade(form: &GpuModel, geometry: &Geometry, l: Vec3) -> Vec<[f32; 3]> {
        (0..geometry.len())
            .map(|i| {
                if !geometry.mask[i] {
                    return [0.0; 3];
                }
                let n = Vec3::from_f32(geometry.normal[i]).normalize();
                let cos = n.dot(l);
                let amb = form.ambient.as_ref().map_or([0.0; 3], |a| a[i]);
                let l32 = l.to_array().map(|c| c as f32);
                let shadowed = form
                    .shadows
                    .as_ref()
                    .is_some_and(|s| occluded_f32(s, geometry.width, geometry.height, i, l32));
                if cos <= 0.0 || shadowed {
                    return amb;
                }
                let uvw = refshare_core::angles::uvw_from_directions(n, l, Vec3::Z).unwrap();
                let xy = geometry.surface[i];
                // A `regions` model's pixel takes its region's RBF.
                let rbf =
                    form.regions.as_ref().map_or(form.rbf.as_ref(), |r| r.rbfs.get(r.index[i] as usize));
                let q: Vec<f32> = match rbf.map(|r| r.dim) {
                    Some(5) => vec![xy[0], xy[1], uvw[0] as f32, uvw[1] as f32, uvw[2] as f32],
                    Some(4) => vec![xy[0], xy[1], uvw[0] as f32, uvw[1] as f32],
                    _ => vec![uvw[0] as f32, uvw[1] as f32, uvw[2] as f32],
                };
                let value = |k: usize| rbf.map_or(0.0, |r| rbf_value(r, &q, k));
                let n32 = n.to_array().map(|c| c as f32);
                let lobe = form
                    .lobe
                    .as_ref()
                    .map_or([0.0; 3], |b| lobe_f32(b.family, b.at(i), n32, l32, [0.0, 0.0, 1.0]));
                let sc = form.rbf_scale.as_ref().map_or(1.0, |s| s[i]);
                std::array::from_fn(|k| {
                    let p = form.per_pixel.as_ref().map_or(0.0, |p| p[i][k]);
                    let f = match form.program {
                        Program::Rbf => value(k).max(0.0),
                        Program::TimesRbf => (p * value(k)).max(0.0),
                        Program::PlusRbf => (p + sc * value(k)).max(0.0),
                        Program::PerPixel => p,
                        Program::Lobe => lobe[k].max(0.0),
                        Program::LobePlusRbf => (lobe[k].max(0.0) + (p + sc * value(k))).max(0.0),
                        Program::Dichromatic => {
                            let g = form.specular.as_ref().map_or(0.0, |r| rbf_value(r, &q, 0));
                            ((p * value(k)).max(0.0) + g.max(0.0)).max(0.0)
                        }
                        Program::PlusGloss => (p + value(0).max(0.0)).max(0.0),
                    };
                    f * cos as f32 + amb[k]
                })
            })
            .collect()
    }

    /// Channel `k` of the RBF at `q`, in f32 as the shader sums it.
    fn rbf_value(r: &GpuRbf, q: &[f32], k: usize) -> f32 {
        let s: Vec<f32> = (0..r.dim).map(|j| q[j] * r.metric[j] - r.shift[j]).collect();
        let mut v = r.poly[k];
        for (j, qj) in q.iter().enumerate().take(r.dim) {
            v += r.poly[(1 + j) * 3 + k] * qj;
        }
        for c in 0..r.len() {
            let d2: f32 = (0..r.dim).map(|j| (s[j] - r.centres[c * r.dim + j]).powi(2)).sum();
            v += r.lambda[c * 3 + k] * d2.sqrt();
        }
        v
    }

    /// The shader's `occluded()` (assets/glsl/capture.frag), in f32, line by line.
    fn occluded_f32(s: &GpuShadows, w: usize, h: usize, pixel: usize, l: [f32; 3]) -> bool {
        use refshare::shadows::{MARGIN, MIN_HORIZONTAL, START, STEP};
        let start = s.heights[pixel];
        let horizontal = (l[0] * l[0] + l[1] * l[1]).sqrt();
        if start <= GpuShadows::OUTSIDE || horizontal < MIN_HORIZONTAL as f32 {
            return false;
        }
        let (dc, dr, rise) = (l[0] / horizontal, -l[1] / horizontal, l[2] / horizontal);
        let (col0, row0) = ((pixel % w) as f32, (pixel / w) as f32);
        let mut t = START as f32;
        for _ in 0..2 * (w + h) + 4 {
            let ray = start + t * rise;
            let (x, y) = (col0 + t * dc, row0 + t * dr);
            if ray > s.top || x <= -0.5 || y <= -0.5 {
                return false;
            }
            let (c, r) = ((x + 0.5).floor(), (y + 0.5).floor());
            if c >= w as f32 || r >= h as f32 {
                return false;
            }
            if s.heights[r as usize * w + c as usize] > ray + MARGIN as f32 {
                return true;
            }
            t += STEP as f32;
        }
        false
    }

    fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    }
    fn axpy(a: f32, x: [f32; 3], y: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|k| a * x[k] + y[k])
    }

    /// The shader's `lobe()` (assets/glsl/brdf.glsl), in f32, line by line.
    fn lobe_f32(family: LobeFamily, p: &[f32], n: [f32; 3], l: [f32; 3], v: [f32; 3]) -> [f32; 3] {
        use std::f32::consts::{FRAC_1_PI, PI};
        let (lz, vz) = (dot(n, l), dot(n, v));
        let mut f: [f32; 3] = std::array::from_fn(|k| p[k] * FRAC_1_PI);
        let mut add = |scale: [f32; 3], s: f32| (0..3).for_each(|k| f[k] += scale[k] * s);
        match family {
            LobeFamily::Ward => {
                let h = axpy(1.0, l, v);
                let a2 = (p[6] * p[6]).max(1e-12);
                let hz = dot(n, h);
                let hz2 = (hz * hz).max(1e-30);
                let c = cross(n, h);
                let t = dot(c, c) / hz2;
                let s = if t > 700.0 * a2 { 0.0 } else { (1.0 + t) / (PI * a2 * hz2) * (-t / a2).exp() };
                add([p[3], p[4], p[5]], s);
            }
            LobeFamily::CookTorrance => {
                let h = axpy(1.0, l, v);
                let h = h.map(|c| c / dot(h, h).sqrt());
                let (nh, vh) = (dot(n, h), dot(v, h));
                let m2 = (p[6] * p[6]).max(1e-12);
                let c = cross(n, h);
                let nh2 = nh * nh;
                let e = -dot(c, c) / (nh2 * m2);
                let s = if e < -700.0 {
                    0.0
                } else {
                    let d = e.exp() / (PI * m2 * nh2 * nh2);
                    let g = (1.0 / (lz * vz)).min(2.0 * nh / (vh * lz)).min(2.0 * nh / (vh * vz));
                    let x = (1.0 - vh).max(0.0);
                    let fresnel = p[7] + (1.0 - p[7]) * (x * x * x * x * x);
                    d * fresnel * g / 4.0
                };
                add([p[3], p[4], p[5]], s);
            }
            LobeFamily::Lafortune { lobes } => {
                let txy = dot(axpy(-lz, n, l), axpy(-vz, n, v));
                for j in 0..lobes {
                    let q = &p[3 + 6 * j..9 + 6 * j];
                    let base = q[0] * txy + q[1] * lz * vz;
                    let s = if base > 0.0 { (q[2] * base.log2()).exp2() } else { 0.0 };
                    add([q[3], q[4], q[5]], s);
                }
            }
        }
        f
    }

    /// Fit `kind` with `params` on `capture`'s inputs; the model file and the model.
    fn fitted(
        capture: &refshare_capture::Capture,
        kind: &str,
        params: &[(&str, serde_json::Value)],
    ) -> (ModelFile, Box<dyn Reflectance>) {
        let inputs: Vec<usize> = capture.with_role(refshare_capture::ImageRole::Input);
        let kind_id = refshare::fitting::ModelKind::from_name(kind).unwrap();
        let mut settings = refshare::fitting::FitSettings::new(kind_id);
        for (key, value) in params.iter() {
            settings = settings.with(key, value.clone());
        }
        // As `refshare fit` does: the kinds that predict cast shadows leave them out of the fit.
        settings.samples.cast_shadows = refshare::registry::predicts_cast_shadows(&settings).unwrap();
        let (fitted, _) = refshare::registry::fit(capture, &inputs, &settings, &mut |_| {}).unwrap();
        let file = fitted.to_file();
        let model = refshare::registry::model_from_file(&file).unwrap();
        (file, model)
    }

    #[test]
    fn cast_shadows_marched_in_f32_match_the_renderers_height_field() {
        use refshare::shadows::{HeightField, Occluder};
        let spec = SynthSpec { scene: Scene::Bump, size: 48, input_lights: 10, test_lights: 1, seed: 0 };
        let (capture, _) = synthesize(&spec).unwrap();
        let g = &capture.geometry;
        let field = HeightField::from_geometry(g, &capture.camera).unwrap();
        let kinds: &[(&str, &[(&str, serde_json::Value)])] =
            &[("diffuse-base", &[("centres", json!(60))]), ("hybrid", &[("base", json!({"centres": 60}))])];
        for (kind, params) in kinds {
            let (file, model) = fitted(&capture, kind, params);
            assert!(model.casts_shadows(), "{kind} casts shadows by default");
            let form = gpu_form(&file, model.as_ref(), g, &capture.camera).unwrap();
            let shadows = form.shadows.as_ref().expect("the form has the height field");
            // Low lights from three sides (the bump's shadow falls on the plate), and a high one.
            for l in [[0.8, 0.3, 0.5], [-0.7, 0.5, 0.5], [0.1, -0.9, 0.45], [0.3, 0.4, 0.866]] {
                let l = Vec3::new(l[0], l[1], l[2]).normalize();
                let light = refshare_capture::Light::directional(l, [1.0; 3]);
                let want = refshare::render::render_with(
                    model.as_ref(),
                    &capture.camera,
                    g,
                    &light,
                    &refshare::render::RenderSettings::default(),
                    Some(&field),
                    None,
                );
                let got = shade(&form, g, l);
                let peak = want.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
                let l32 = l.to_array().map(|c| c as f32);
                let (mut in_shadow, mut differ) = (0, 0);
                for i in 0..g.len() {
                    let (cpu, gpu) = (field.occluded(i, l), occluded_f32(shadows, g.width, g.height, i, l32));
                    in_shadow += usize::from(cpu && Vec3::from_f32(g.normal[i]).dot(l) > 0.0);
                    if cpu != gpu {
                        differ += 1;
                        continue;
                    }
                    for k in 0..3 {
                        assert!((got[i][k] - want[i][k]).abs() <= 1e-4 * peak, "{kind} {l:?} pixel {i}");
                    }
                }
                assert!(
                    l.z > 0.6 || in_shadow >= 20,
                    "{kind} {l:?}: only {in_shadow} lit pixels in cast shadow"
                );
                assert!(differ * 1000 <= g.len(), "{kind} {l:?}: {differ} pixels marched differently");
            }
        }
    }

    #[test]
    fn the_gpu_form_in_f32_reproduces_the_renderer() {
        let spec = SynthSpec { scene: Scene::S2, size: 24, input_lights: 8, test_lights: 1, seed: 0 };
        let (capture, _) = synthesize(&spec).unwrap();
        let l = Vec3::new(0.3, 0.4, 0.866).normalize();
        let kinds: &[(&str, &[(&str, serde_json::Value)])] = &[
            ("spatial", &[("centres", json!(60))]),
            ("homogeneous", &[("centres", json!(60))]),
            ("albedo", &[("centres", json!(60))]),
            ("diffuse-base", &[("centres", json!(60))]),
            ("lambertian", &[]),
            ("ward", &[]),
            ("ward", &[("per_point", json!(true))]),
            ("cook-torrance", &[]),
            ("cook-torrance", &[("per_point", json!(true))]),
            ("lafortune", &[("lobes", json!(2))]),
            ("single-image", &[]),
            ("regions", &[("region_settings", json!({"centres": 60}))]),
            ("regions", &[("region_model", json!("ward"))]),
            ("hybrid", &[("base", json!({"centres": 60}))]),
            (
                "hybrid",
                &[
                    ("lobe", json!("cook-torrance")),
                    ("lobe_settings", json!({"per_point": true})),
                    ("base", json!({"centres": 60})),
                ],
            ),
        ];
        for (kind, params) in kinds {
            let (file, model) = fitted(&capture, kind, params);
            let form = gpu_form(&file, model.as_ref(), &capture.geometry, &capture.camera).unwrap();
            assert_shades_as_render(&form, model.as_ref(), &capture, l, &format!("{kind} {params:?}"));
        }
    }

    /// `form` shaded in f32 as the shader does is `render`'s image within 10⁻⁴ of its peak.
    fn assert_shades_as_render(
        form: &GpuModel,
        model: &dyn Reflectance,
        capture: &refshare_capture::Capture,
        l: Vec3,
        what: &str,
    ) {
        let light = refshare_capture::Light::directional(l, [1.0; 3]);
        let want = refshare::render::render(model, &capture.camera, &capture.geometry, &light, None);
        let got = shade(form, &capture.geometry, l);
        let peak = want.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
        for (g, w) in got.iter().zip(&want) {
            for k in 0..3 {
                assert!((g[k] - w[k]).abs() <= 1e-4 * peak, "{what}: {g:?} vs {w:?}");
            }
        }
    }

    /// The dichromatic model's two RBFs. Fitted from a diffuse and a specular capture (here S2
    /// for both), its specular RBF is as large as the diffuse one (S2 is grey: separated by colour
    /// the specular part would be zero and test nothing).
    #[test]
    fn the_dichromatic_gpu_form_in_f32_reproduces_the_renderer() {
        let spec = SynthSpec { scene: Scene::S2, size: 24, input_lights: 8, test_lights: 1, seed: 0 };
        let (capture, _) = synthesize(&spec).unwrap();
        let inputs: Vec<usize> = capture.with_role(refshare_capture::ImageRole::Input);
        let kind = refshare::fitting::ModelKind::from_name("dichromatic").unwrap();
        let settings = refshare::fitting::FitSettings::new(kind).with("centres", json!(60));
        let (fitted, _) =
            refshare::sharing::dichromatic::fit_pair(&capture, &capture, &inputs, &settings, &mut |_| {})
                .unwrap();
        let file = fitted.to_file();
        let model = refshare::registry::model_from_file(&file).unwrap();
        let form = gpu_form(&file, model.as_ref(), &capture.geometry, &capture.camera).unwrap();
        let specular = form.specular.as_ref().expect("a specular RBF");
        let l = Vec3::new(0.3, 0.4, 0.866).normalize();
        // Without its specular part the image is visibly another (the comparison below sees it).
        let alone = shade(&GpuModel { specular: None, ..form.clone() }, &capture.geometry, l);
        let full = shade(&form, &capture.geometry, l);
        let peak = full.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
        let gap =
            alone.iter().flatten().zip(full.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(gap > 0.05 * peak, "the specular part changes the image by at most {gap} of {peak}");
        assert!(specular.lambda.chunks_exact(3).all(|c| c[1] == 0.0 && c[2] == 0.0));
        assert_shades_as_render(&form, model.as_ref(), &capture, l, "dichromatic");
    }
}
