//! The GPU form of a model on a multi-view (mesh) capture: what a fragment shader that
//! rasterises the mesh from any camera needs to reproduce [`refshare::multiview::render_view`]
//! (the viewer's mesh page, docs/viewer.md).
//!
//! Unlike the single-view [`crate::gpu_form`], nothing can be baked per pixel: the camera moves.
//! The model's per-point data therefore stays on its **texel grid** over the surface coordinates
//! and the shader looks it up with [`Grid::texel_of`]'s rule (`col = clamp(⌊x W⌋)`,
//! `row = clamp(⌊(1 − y) H⌋)`), as the CPU models do:
//!
//! | kind | on the texel grid | in the shader |
//! |---|---|---|
//! | `homogeneous`, `spatial` | — | `max(rbf(q), 0)` |
//! | `albedo` | the albedo map | `max(A · rbf(q), 0)` |
//! | `single-image` | the albedo map divided by π | `max(a/π + max(g(x, y, u, v), 0), 0)`, `g` one channel |
//! | `dichromatic` | the albedo map | `max(max(A · d(q), 0) + max(g(q), 0), 0)`: diffuse RBF `d`, one-channel specular RBF `g` |
//! | `diffuse-base` | the diffuse map, the ambient map | `max(a + rbf(u, v, w), 0)`, ambient |
//! | `lambertian` | each fitted point (at most one a texel) and its `ρ/π` | the nearest point's `ρ/π` |
//! | `ward`, `cook-torrance`, `lafortune` (homogeneous) | — | the lobe with its one parameter set |
//! | the same fitted `--per-point` | each fitted point (at most one a texel) and its parameters | the nearest point's lobe |
//! | `hybrid` | the diffuse and ambient maps; a per-point lobe's points and parameters | `max(max(lobe, 0) + (a + rbf(u, v, w)), 0)`, ambient |
//!
//! Per-point models (a per-texel Lambertian, per-point lobes) answer with their **nearest**
//! fitted point (not the texel's), so the shader searches the grid in rings around the query's
//! texel as the models' own point map does.

use crate::gpu_form::{
    check_centres, dichromatic_rbfs, gpu_kind_names, lobe_family, rbf, rbf_of, region_forms, GpuLobe, GpuRbf,
    GpuRegions, Program,
};
use refshare::fitting::ModelKind;
use refshare::model_file::ModelFile;
use refshare::sharing::albedo::AlbedoMap;
use refshare::texture::{Grid, TexelMap};
use refshare::Reflectance;
use refshare_core::{Error, Result};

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
    let form = kind_form(file, model, grid)?;
    // `casts_shadows` asks for the single-view height field; on a mesh capture render (and this
    // page, by its shadow map) shades every kind with the mesh's own cast shadows instead.
    check_centres(file, &form.rbfs())?;
    check_centres(file, &form.specular.iter().collect::<Vec<_>>())?;
    if let Some(g) = form.grid {
        check_grid(file, g)?;
    }
    Ok(form)
}

/// The form of one kind.
fn kind_form(file: &ModelFile, model: &dyn Reflectance, grid: Grid) -> Result<MeshGpuModel> {
    let none = MeshGpuModel {
        program: Program::Rbf,
        rbf: None,
        specular: None,
        texels: None,
        ambient: None,
        lobe: None,
        grid: None,
        points: None,
        regions: None,
    };
    use ModelKind::*;
    let form = match ModelKind::from_name(&file.kind)? {
        Homogeneous | Spatial => MeshGpuModel { rbf: Some(rbf(file, "rbf.")?), ..none },
        Albedo => MeshGpuModel {
            program: Program::TimesRbf,
            rbf: Some(rbf(file, "rbf.")?),
            texels: Some(texel_map(file, "albedo")?),
            ..none
        },
        Dichromatic => {
            let (diffuse, specular) = dichromatic_rbfs(file)?;
            MeshGpuModel {
                program: Program::Dichromatic,
                rbf: Some(diffuse),
                specular: Some(specular),
                texels: Some(texel_map(file, "albedo")?),
                ..none
            }
        }
        SingleImage => {
            let map = texel_map(file, "albedo")?;
            let texels = map.texels.iter().map(|a| a.map(|a| a * std::f32::consts::FRAC_1_PI)).collect();
            MeshGpuModel {
                program: Program::PlusGloss,
                rbf: Some(rbf_of(file, "specular.", 1)?),
                texels: Some(TexelMap { grid: map.grid, texels }),
                ..none
            }
        }
        DiffuseBase => diffuse_base(file, model)?,
        Lambertian => lambertian(file, grid)?,
        Ward | CookTorrance | Lafortune => {
            let (lobe, grid, points) = mesh_lobe(file, grid)?;
            MeshGpuModel { program: Program::Lobe, lobe: Some(lobe), grid, points, ..none }
        }
        Hybrid => {
            let (lobe_file, rest) = refshare::sharing::hybrid::parts(file)?;
            let rest = diffuse_base(&rest, model)?;
            // The lobe's points go on the diffuse map's grid: one grid for every look-up.
            let on = rest.texels.as_ref().map_or(grid, |t| t.grid);
            let (lobe, _, points) = mesh_lobe(&lobe_file, on)?;
            MeshGpuModel { program: Program::LobePlusRbf, lobe: Some(lobe), points, ..rest }
        }
        Regions => regions(file, model, grid)?,
        NoSharing => return Err(unsupported(file, "")),
    };
    // The maps' grid unless the form names its own.
    Ok(MeshGpuModel { grid: form.grid.or(form.texels.as_ref().map(|t| t.grid)), ..form })
}

/// A `regions` model whose regions' kind is one of the RBF kinds with per-texel maps (its
/// default, `diffuse-base`, among them): every texel takes its region's map values and the
/// shader its region's RBF. Regions of lobes or per-point models are refused.
fn regions(file: &ModelFile, model: &dyn Reflectance, grid: Grid) -> Result<MeshGpuModel> {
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
    let ambient = model.has_ambient().then(|| ambient_map(model, labels));
    let rbfs = forms.iter().filter_map(|f| f.rbf.clone()).collect();
    Ok(MeshGpuModel {
        program: first.program,
        rbf: None,
        specular: None,
        texels,
        ambient,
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
        format!("has no GPU form on mesh captures; kinds with one: {}", gpu_kind_names()),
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

/// `diffuse-base`: the diffuse map plus the residual RBF over `(u, v, w)`, and the ambient map
/// baked as the renderer adds it.
fn diffuse_base(file: &ModelFile, model: &dyn Reflectance) -> Result<MeshGpuModel> {
    let texels = texel_map(file, "diffuse")?;
    let ambient = model.has_ambient().then(|| ambient_map(model, texels.grid));
    Ok(MeshGpuModel {
        program: Program::PlusRbf,
        rbf: Some(rbf(file, "residual.")?),
        specular: None,
        texels: Some(texels),
        ambient,
        lobe: None,
        grid: None,
        points: None,
        regions: None,
    })
}

/// Per texel of a grid, the fitted point of a per-point model in it, if any.
pub type FittedPoints = Vec<Option<[f32; 2]>>;

/// A lobe, the grid of its per-point parameters, the fitted points on that grid.
type MeshLobe = (GpuLobe, Option<Grid>, Option<FittedPoints>);

/// A parametric model's lobe: its one parameter set, or (fitted per point) each fitted point on
/// its texel of `grid` with its parameters, for the shader's nearest-point search.
fn mesh_lobe(file: &ModelFile, grid: Grid) -> Result<MeshLobe> {
    let (meta, family) = lobe_family(file)?;
    let stride = family.params();
    if !meta.per_point {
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

/// A per-texel Lambertian: each fitted point on its texel of `grid` with `ρ/π` (as the model
/// divides), so that the shader can search the nearest one in rings of texels.
fn lambertian(file: &ModelFile, grid: Grid) -> Result<MeshGpuModel> {
    check_grid(file, grid)?;
    let (points, texel) = place_points(file, grid)?;
    let (_, albedo) = file.get_f32("albedo", &[Some(texel.len()), Some(3)])?;
    let mut values = vec![[0.0f32; 3]; grid.len()];
    for (i, &t) in texel.iter().enumerate() {
        values[t] = std::array::from_fn(|k| albedo[3 * i + k] / std::f32::consts::PI);
    }
    Ok(MeshGpuModel {
        program: Program::PerPixel,
        rbf: None,
        specular: None,
        texels: Some(TexelMap { grid, texels: values }),
        ambient: None,
        lobe: None,
        grid: None,
        points: Some(points),
        regions: None,
    })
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
        assert!(err.contains(&gpu_kind_names()), "{err}");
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
