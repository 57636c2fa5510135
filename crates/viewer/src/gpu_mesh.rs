//! The GPU form of a model on a multi-view (mesh) capture: what a fragment shader that
//! rasterises the mesh from any camera needs to reproduce [`refshare::multiview::render_view`]
//! (the viewer's view of a mesh capture, docs/viewer.md).
//!
//! Unlike the single-view [`crate::gpu_form`], nothing can be baked per pixel: the camera moves.
//! The model's per-point data therefore stays on its **texel grid** over the surface coordinates
//! and the shader looks it up with [`Grid::texel_of`]'s rule (`col = clamp(⌊x W⌋)`,
//! `row = clamp(⌊(1 − y) H⌋)`), as the CPU models do. A kind's recipe ([`refshare::gpu`]) is
//! baked term by term:
//!
//! | term | on the texel grid |
//! |---|---|
//! | an RBF, a specular RBF | — (the shader evaluates them at the rasterised point) |
//! | [`Factor::Map`] | the map as the model reads it, times its scale |
//! | [`Factor::NearestPoint`] | each fitted point (at most one a texel) and the model's value there |
//! | a lobe with one parameter set | — (the one set) |
//! | a per-point lobe | each fitted point (on the maps' grid when there are maps) and its parameters |
//! | the ambient term | the model's ambient at each texel centre, as the renderer adds it |
//!
//! Per-point models (a per-texel Lambertian, per-point lobes) answer with their **nearest**
//! fitted point (not the texel's), so the shader searches the grid in rings around the query's
//! texel as the models' own point map does.

use crate::gpu_form::{
    check_centres, checked_family, rbfs, region_forms, GpuLobe, GpuRbf, GpuRegions, Program,
};
use refshare::gpu::{Factor, GpuRecipe, LobePart, Terms};
use refshare::model_file::ModelFile;
use refshare::registry;
use refshare::sharing::albedo::AlbedoMap;
use refshare::texture::{Grid, TexelMap};
use refshare::{Reflectance, ShadingPoint};
use refshare_core::{Error, Result, Vec3};

/// Largest texel grid side (a WebGL2 texture of 4096 texels is supported everywhere).
pub const MAX_GRID_SIDE: usize = 4096;

/// A model's GPU form for a mesh seen from any camera.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshGpuModel {
    /// The formula (the single-view programs; [`Program::PerPixel`] is the nearest point's `ρ/π`).
    pub program: Program,
    /// The RBF, for the programs that have one.
    pub rbf: Option<GpuRbf>,
    /// The dichromatic model's one-channel specular RBF (its weights in the first channel).
    pub specular: Option<GpuRbf>,
    /// `P` per texel: the albedo or diffuse map, or a Lambertian's `ρ/π` at the texel's point.
    pub texels: Option<TexelMap<[f32; 3]>>,
    /// The scale `S` of the RBF term per texel of `texels`' grid
    /// ([`refshare::gpu::Terms::rbf_scale`]; `None`: 1).
    pub rbf_scale: Option<TexelMap<f32>>,
    /// Ambient radiance per unit light per texel, as the renderer adds it (`max(a, 0)`, 0 if not
    /// finite), on the grid of `texels`.
    pub ambient: Option<TexelMap<[f32; 3]>>,
    /// The parametric lobe: one parameter set (`params.len() == family.params()`), or for a
    /// per-point lobe (with `points`) one per texel of `grid` (the texel's fitted point's; zeros
    /// where none).
    pub lobe: Option<GpuLobe>,
    /// The texel grid of every per-texel look-up: the maps (`texels`, `ambient`), the fitted
    /// points and a per-point lobe's parameters, the regions. `None` without any.
    pub grid: Option<Grid>,
    /// Per-point models (Lambertian, per-point lobes): the fitted point in each texel of the grid,
    /// `None` where there is none.
    pub points: Option<FittedPoints>,
    /// A `regions` model: the region of each texel of `texels.grid` and each region's RBF (then
    /// `rbf` is `None`).
    pub regions: Option<GpuRegions>,
}

impl MeshGpuModel {
    /// The RBFs the shader picks from by region: the regions', or the one RBF.
    pub fn rbfs(&self) -> Vec<&GpuRbf> {
        GpuRegions::rbfs_or(self.regions.as_ref(), self.rbf.as_ref())
    }

    /// Whether the lobe's parameters are per texel (a per-point lobe, found by the nearest point).
    pub fn lobe_on_grid(&self) -> bool {
        self.lobe.is_some() && self.points.is_some()
    }
}

/// The GPU form of `model` (loaded from `file`) for a mesh capture whose per-point models live on
/// `grid` (the capture's texel grid, `refshare::multiview::texel_grid`; a Lambertian's points are
/// placed on it). Kinds without a form are an error naming the ones with.
pub fn mesh_gpu_form(file: &ModelFile, model: &dyn Reflectance, grid: Grid) -> Result<MeshGpuModel> {
    let mut form = kind_form(file, model, grid)?;
    form.ambient = model.has_ambient().then(|| ambient_map(model, form.grid.unwrap_or(grid)));
    // `casts_shadows` asks for the single-view height field; on a mesh capture render (and this
    // page, by its shadow map) shades every kind with the mesh's own cast shadows instead.
    check_centres(file, &form.rbfs())?;
    check_centres(file, &form.specular.iter().collect::<Vec<_>>())?;
    if let Some(g) = form.grid {
        check_grid(file, g)?;
    }
    Ok(form)
}

/// The form of one model as its kind states it ([`refshare::gpu`]), without its ambient term.
fn kind_form(file: &ModelFile, model: &dyn Reflectance, grid: Grid) -> Result<MeshGpuModel> {
    match registry::gpu_recipe(file)? {
        Some(GpuRecipe::Terms(terms)) => terms_form(&terms, model, grid),
        Some(GpuRecipe::Regions) => regions(file, grid),
        None => Err(unsupported(file, "")),
    }
}

/// A formula's terms on the texel grid: maps as the model reads them, a per-point model's fitted
/// points (and their values, asked of the model) placed on `grid`, and a per-point lobe's points
/// on the maps' grid when there are maps (one grid for every look-up), else on `grid`.
fn terms_form(terms: &Terms, model: &dyn Reflectance, grid: Grid) -> Result<MeshGpuModel> {
    let (rbf, specular) = rbfs(terms)?;
    let (texels, points) = match &terms.factor {
        None => (None, None),
        Some(Factor::Map { file, tensor, scale }) => {
            let map = texel_map(file, tensor)?;
            let texels = map.texels.iter().map(|p| p.map(|p| p * scale)).collect();
            (Some(TexelMap { grid: map.grid, texels }), None)
        }
        Some(Factor::NearestPoint { file }) => {
            let (values, points) = nearest_point_values(file, model, grid)?;
            (Some(values), Some(points))
        }
    };
    let on = texels.as_ref().map_or(grid, |t| t.grid);
    let (lobe, lobe_grid, lobe_points) = match &terms.lobe {
        Some(part) => {
            let (lobe, g, p) = mesh_lobe(part, on)?;
            (Some(lobe), g, p)
        }
        None => (None, None, None),
    };
    if points.is_some() && lobe_points.is_some() {
        return Err(unsupported(file_of(terms), " with two per-point parts"));
    }
    let rbf_scale =
        terms.rbf_scale.as_ref().map(|m| TexelMap::<f32>::from_file(&m.file, &m.tensor)).transpose()?;
    if let Some(scale) = &rbf_scale {
        if texels.as_ref().map(|t| t.grid) != Some(scale.grid) {
            return Err(Error::format(
                &file_of(terms).path,
                "its scale map and its diffuse map differ in size",
            ));
        }
    }
    Ok(MeshGpuModel {
        program: terms.program,
        rbf,
        specular,
        grid: lobe_grid.or(texels.as_ref().map(|t| t.grid)),
        texels,
        rbf_scale,
        ambient: None,
        lobe,
        points: points.or(lobe_points),
        regions: None,
    })
}

/// A `regions` model whose regions' kind is one of the RBF kinds with per-texel maps (its
/// default, `diffuse-base`, among them): every texel takes its region's map values and the
/// shader its region's RBF. Regions of lobes or per-point models are refused.
fn regions(file: &ModelFile, grid: Grid) -> Result<MeshGpuModel> {
    let (regions, forms) = region_forms(file, |sub, m| kind_form(sub, m, grid))?;
    let bad = |what: String| Error::invalid(format!("model {}", file.path.display()), what);
    let first = &forms[0];
    if forms.iter().any(|f| f.lobe.is_some() || f.points.is_some() || f.specular.is_some() || f.rbf.is_none())
    {
        return Err(unsupported(file, " of lobes, per-point or dichromatic models"));
    }
    let labels = regions.labels.grid;
    let shape =
        |f: &MeshGpuModel| (f.program, f.rbf.as_ref().map(|r| r.dim), f.texels.as_ref().map(|t| t.grid));
    if forms.iter().any(|f| shape(f) != shape(first))
        || first.texels.as_ref().is_some_and(|t| t.grid != labels)
    {
        return Err(bad(
            "its regions' models differ in kind, dimension or texel grid from its label map".into()
        ));
    }
    let index: Vec<u8> =
        (0..labels.len()).map(|t| regions.region_at(texel_centre(labels, t)) as u8).collect();
    let texels = first.texels.as_ref().map(|_| TexelMap {
        grid: labels,
        texels: index
            .iter()
            .enumerate()
            .map(|(t, &r)| forms[r as usize].texels.as_ref().expect("one kind, one shape").texels[t])
            .collect(),
    });
    // A region without a scale map has scale 1.
    let rbf_scale = forms.iter().any(|f| f.rbf_scale.is_some()).then(|| TexelMap {
        grid: labels,
        texels: index
            .iter()
            .enumerate()
            .map(|(t, &r)| forms[r as usize].rbf_scale.as_ref().map_or(1.0, |s| s.texels[t]))
            .collect(),
    });
    let rbfs = forms.iter().filter_map(|f| f.rbf.clone()).collect();
    Ok(MeshGpuModel {
        program: first.program,
        rbf: None,
        specular: None,
        texels,
        rbf_scale,
        ambient: None,
        lobe: None,
        grid: Some(labels),
        points: None,
        regions: Some(GpuRegions { index, rbfs }),
    })
}

/// The surface coordinates of texel `t`'s centre.
fn texel_centre(grid: Grid, t: usize) -> [f64; 2] {
    let (row, col) = grid.row_col(t);
    [(col as f64 + 0.5) / grid.width as f64, 1.0 - (row as f64 + 0.5) / grid.height as f64]
}

/// The model's ambient term at each texel centre of `grid`, as the renderer adds it (`max(a, 0)`,
/// 0 if not finite).
fn ambient_map(model: &dyn Reflectance, grid: Grid) -> TexelMap<[f32; 3]> {
    let texels = (0..grid.len())
        .map(|t| {
            model.ambient_at(texel_centre(grid, t)).map(|a| if a.is_finite() { a.max(0.0) } else { 0.0 })
        })
        .collect();
    TexelMap { grid, texels }
}

fn unsupported(file: &ModelFile, why: &str) -> Error {
    Error::invalid(
        format!("model kind `{}`{why}", file.kind),
        format!("has no GPU form on mesh captures; kinds with one: {}", registry::gpu_kind_names()),
    )
}

/// A per-texel f32 `[H, W, 3]` tensor as the model reads it.
fn texel_map(file: &ModelFile, name: &str) -> Result<TexelMap<[f32; 3]>> {
    AlbedoMap::from_file(file, name)
}

fn check_grid(file: &ModelFile, grid: Grid) -> Result<()> {
    if grid.width > MAX_GRID_SIDE || grid.height > MAX_GRID_SIDE {
        return Err(Error::invalid(
            format!("model {}", file.path.display()),
            format!(
                "texel grid {}x{} is larger than the viewer's {MAX_GRID_SIDE}x{MAX_GRID_SIDE}",
                grid.width, grid.height
            ),
        ));
    }
    Ok(())
}

/// Per texel of a grid, the fitted point of a per-point model in it, if any.
pub type FittedPoints = Vec<Option<[f32; 2]>>;

/// A lobe, the grid of its per-point parameters, the fitted points on that grid.
type MeshLobe = (GpuLobe, Option<Grid>, Option<FittedPoints>);

/// A parametric model's lobe: its one parameter set, or (fitted per point) each fitted point on
/// its texel of `grid` with its parameters, for the shader's nearest-point search.
fn mesh_lobe(part: &LobePart, grid: Grid) -> Result<MeshLobe> {
    let (file, family) = (&part.file, checked_family(part)?);
    let stride = family.params();
    if !part.per_point {
        let (_, p) = file.get_f64("params", &[Some(stride)])?;
        return Ok((GpuLobe { family, params: p.iter().map(|&v| v as f32).collect() }, None, None));
    }
    check_grid(file, grid)?;
    let (points, texel) = place_points(file, grid)?;
    let (_, p) = file.get_f64("params", &[Some(texel.len()), Some(stride)])?;
    let mut params = vec![0.0f32; grid.len() * stride];
    for (i, &t) in texel.iter().enumerate() {
        for j in 0..stride {
            params[t * stride + j] = p[i * stride + j] as f32;
        }
    }
    Ok((GpuLobe { family, params }, Some(grid), Some(points)))
}

/// The fitted points of a per-point model, each on its texel of `grid` (at most one a texel, as
/// when the model was fitted on this capture), and the texel of each.
fn place_points(file: &ModelFile, grid: Grid) -> Result<(FittedPoints, Vec<usize>)> {
    let (_, xy) = file.get_f32("points", &[None, Some(2)])?;
    let mut points = vec![None; grid.len()];
    let mut texel = Vec::with_capacity(xy.len() / 2);
    for p in xy.chunks_exact(2) {
        let t = grid.texel_of([p[0] as f64, p[1] as f64]);
        if points[t].is_some() {
            return Err(Error::invalid(
                format!("model {}", file.path.display()),
                format!(
                    "two fitted points in texel {t} of the capture's {}x{} texel grid: was the model fitted on this capture?",
                    grid.width, grid.height
                ),
            ));
        }
        points[t] = Some([p[0], p[1]]);
        texel.push(t);
    }
    Ok((points, texel))
}

/// A direction-free per-point model (a per-texel Lambertian): each fitted point on its texel of
/// `grid` with the model's own value there (light and view along the normal), so that the shader
/// can search the nearest one in rings of texels.
fn nearest_point_values(
    file: &ModelFile,
    model: &dyn Reflectance,
    grid: Grid,
) -> Result<(TexelMap<[f32; 3]>, FittedPoints)> {
    check_grid(file, grid)?;
    let (points, texel) = place_points(file, grid)?;
    let at =
        |p: [f32; 2]| ShadingPoint { xy: [p[0] as f64, p[1] as f64], n: Vec3::Z, l: Vec3::Z, v: Vec3::Z };
    let queries: Vec<ShadingPoint> = texel.iter().map(|&t| at(points[t].expect("placed"))).collect();
    let mut values = vec![[0.0f32; 3]; queries.len()];
    model.eval_batch(&queries, &mut values);
    let mut texels = vec![[0.0f32; 3]; grid.len()];
    for (&t, v) in texel.iter().zip(values) {
        texels[t] = v;
    }
    Ok((TexelMap { grid, texels }, points))
}

/// The file a recipe's terms come from (for error messages).
fn file_of(terms: &Terms) -> &ModelFile {
    let factor = terms.factor.as_ref().map(|f| match f {
        Factor::Map { file, .. } | Factor::NearestPoint { file } => file,
    });
    factor.or(terms.lobe.as_ref().map(|l| &l.file)).expect("a recipe with two per-point parts has both")
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare::fitting::{FitSettings, ModelKind};
    use refshare::sharing::regions::RegionsModel;
    use refshare::synth::s3::{synthesize_s3, S3Spec};
    use refshare_capture::multiview::MultiView;
    use serde_json::json;

    fn capture() -> MultiView {
        let spec = S3Spec {
            size: 24,
            cells: 24,
            input_views: 2,
            heldout_views: 0,
            input_lights: 4,
            test_lights: 1,
            seed: 0,
            shape: Default::default(),
        };
        synthesize_s3(&spec).unwrap().0
    }

    fn fitted(mv: &MultiView, settings: FitSettings) -> (ModelFile, Box<dyn Reflectance>) {
        let inputs: Vec<(usize, usize)> = mv
            .all_images()
            .into_iter()
            .filter(|&(v, i)| mv.views[v].capture.images[i].role == refshare_capture::ImageRole::Input)
            .collect();
        let (model, _) = refshare::multiview::fit(mv, &inputs, &settings, &mut |_| {}).unwrap();
        let file = model.to_file();
        let loaded = refshare::registry::model_from_file(&file).unwrap();
        (file, loaded)
    }

    #[test]
    fn per_point_data_stays_on_the_texel_grid_the_model_looks_up() {
        let mv = capture();
        let grid = refshare::multiview::texel_grid(&mv);
        let (file, model) = fitted(&mv, FitSettings::new(ModelKind::Albedo).with("centres", json!(40)));
        let form = mesh_gpu_form(&file, model.as_ref(), grid).unwrap();
        assert_eq!(form.program, Program::TimesRbf);
        let map = AlbedoMap::from_file(&file, "albedo").unwrap();
        assert_eq!(form.texels.as_ref(), Some(&map), "the albedo map as the model reads it");

        // A per-texel Lambertian: every fitted point on its own texel, with ρ/π as the model gives.
        let (file, model) = fitted(&mv, FitSettings::new(ModelKind::Lambertian));
        let form = mesh_gpu_form(&file, model.as_ref(), grid).unwrap();
        let (points, values) = (form.points.unwrap(), form.texels.unwrap());
        assert!(points.iter().flatten().count() > 0, "no fitted point");
        for (t, p) in points.iter().enumerate() {
            let Some(p) = p else { continue };
            let q = refshare_core::ShadingPoint {
                xy: [p[0] as f64, p[1] as f64],
                n: refshare_core::Vec3::Z,
                l: refshare_core::Vec3::Z,
                v: refshare_core::Vec3::Z,
            };
            let mut f = [[0.0f32; 3]];
            model.eval_batch(&[q], &mut f);
            assert_eq!(values.texels[t], f[0], "texel {t}");
        }
        // On a coarser grid two points share a texel: refused, naming the model.
        let coarse = Grid { width: grid.width / 3, height: grid.height / 3 };
        let err = mesh_gpu_form(&file, model.as_ref(), coarse).unwrap_err().to_string();
        assert!(err.contains("two fitted points") && err.contains("fitted on this capture"), "{err}");
    }

    #[test]
    fn per_point_lobes_put_each_fitted_points_parameters_on_its_texel() {
        let mv = capture();
        let grid = refshare::multiview::texel_grid(&mv);
        let lobe = json!({"per_point": true});
        let kinds = [
            FitSettings::new(ModelKind::CookTorrance).with("per_point", json!(true)),
            FitSettings::new(ModelKind::Hybrid)
                .with("lobe", json!("cook-torrance"))
                .with("lobe_settings", lobe)
                .with("base", json!({"centres": 40})),
        ];
        for settings in kinds {
            let (file, model) = fitted(&mv, settings);
            let form = mesh_gpu_form(&file, model.as_ref(), grid).unwrap();
            let lobe_file = if file.kind == "hybrid" {
                refshare::sharing::hybrid::parts(&file).unwrap().0
            } else {
                file.clone()
            };
            let (_, xy) = lobe_file.get_f32("points", &[None, Some(2)]).unwrap();
            let (_, params) = lobe_file.get_f64("params", &[Some(xy.len() / 2), Some(8)]).unwrap();
            let (lobe, points) = (form.lobe.unwrap(), form.points.unwrap());
            assert_eq!(form.grid, Some(grid), "{}", file.kind);
            assert_eq!(points.iter().flatten().count(), xy.len() / 2, "every fitted point placed");
            for (i, p) in xy.chunks_exact(2).enumerate() {
                let t = grid.texel_of([p[0] as f64, p[1] as f64]);
                assert_eq!(points[t], Some([p[0], p[1]]));
                let want: Vec<f32> = params[8 * i..8 * (i + 1)].iter().map(|&v| v as f32).collect();
                assert_eq!(lobe.at(t), &want[..], "{} point {i}", file.kind);
            }
            if file.kind == "hybrid" {
                assert_eq!(form.program, Program::LobePlusRbf);
                let diffuse =
                    AlbedoMap::from_file(&refshare::sharing::hybrid::parts(&file).unwrap().1, "diffuse")
                        .unwrap();
                assert_eq!(form.texels.as_ref(), Some(&diffuse), "the rest's diffuse map");
                assert_eq!(form.rbf.as_ref().map(|r| r.dim), Some(3), "the residual over (u, v, w)");
            } else {
                assert_eq!(form.program, Program::Lobe);
            }
        }
    }

    #[test]
    fn kinds_without_a_mesh_form_are_refused_naming_the_ones_with() {
        let mv = capture();
        let grid = refshare::multiview::texel_grid(&mv);
        let (_, model) = fitted(&mv, FitSettings::new(ModelKind::Lambertian));
        let file = ModelFile::new("no-sharing", json!({}));
        let err = mesh_gpu_form(&file, model.as_ref(), grid).unwrap_err().to_string();
        assert!(err.contains("`no-sharing`") && err.contains("mesh captures"), "{err}");
        assert!(err.contains(&registry::gpu_kind_names()), "{err}");
    }

    #[test]
    fn a_regions_model_gives_each_texel_its_regions_map_value_and_rbf() {
        let mv = capture();
        let grid = refshare::multiview::texel_grid(&mv);
        let settings = FitSettings::new(ModelKind::Regions).with("region_settings", json!({"centres": 30}));
        let (file, model) = fitted(&mv, settings);
        let form = mesh_gpu_form(&file, model.as_ref(), grid).unwrap();
        let loaded = RegionsModel::from_file(&file, &|f| refshare::registry::model_from_file(f)).unwrap();
        let regions = form.regions.as_ref().unwrap();
        assert_eq!(regions.rbfs.len(), loaded.regions.len());
        assert!(regions.rbfs.len() >= 2, "S3's stripes are two materials");
        assert_eq!(form.program, Program::PlusRbf, "diffuse-base regions");
        let texels = form.texels.as_ref().unwrap();
        for t in 0..texels.grid.len() {
            let r = loaded.region_at(texel_centre(texels.grid, t));
            assert_eq!(regions.index[t] as usize, r, "texel {t}");
            let diffuse = AlbedoMap::from_file(&loaded.regions[r].1.to_file(), "diffuse").unwrap();
            assert_eq!(texels.texels[t], diffuse.texels[t], "texel {t}: its region's diffuse map");
        }
        // Regions of a kind without maps still carry the label grid the page looks regions up on.
        let settings = FitSettings::new(ModelKind::Regions)
            .with("region_model", json!("spatial"))
            .with("region_settings", json!({"centres": 30}));
        let (file, model) = fitted(&mv, settings);
        let form = mesh_gpu_form(&file, model.as_ref(), grid).unwrap();
        assert_eq!((form.program, form.grid), (Program::Rbf, Some(texels.grid)));
        // Regions of per-point models would need a nearest-point search per region: refused.
        let settings = FitSettings::new(ModelKind::Regions).with("region_model", json!("lambertian"));
        let (file, model) = fitted(&mv, settings);
        let err = mesh_gpu_form(&file, model.as_ref(), grid).unwrap_err().to_string();
        assert!(err.contains("`regions` of lobes, per-point") && err.contains("mesh captures"), "{err}");
    }

    #[test]
    fn the_dichromatic_form_keeps_its_albedo_map_and_both_rbfs() {
        let mv = capture();
        let grid = refshare::multiview::texel_grid(&mv);
        let (file, model) = fitted(&mv, FitSettings::new(ModelKind::Dichromatic));
        let form = mesh_gpu_form(&file, model.as_ref(), grid).unwrap();
        assert_eq!(form.program, Program::Dichromatic);
        assert_eq!(form.texels, Some(AlbedoMap::from_file(&file, "albedo").unwrap()));
        let (d, g) = (form.rbf.unwrap(), form.specular.unwrap());
        assert_eq!((d.dim, g.dim), (5, 5));
        assert!(g.lambda.chunks_exact(3).all(|l| l[1] == 0.0 && l[2] == 0.0), "one channel");
    }
}
