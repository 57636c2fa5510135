//! `fit`, `eval`, `render` and `synth --scene s3` on multi-view captures (manifest version 2,
//! docs/multiview.md): the subcommands dispatch here when their `--capture` is one.

use super::{eval, fit, relight, render, synth};
use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::multiview::{self, MultiView};
use refshare::capture::{ImageRole, Light, Pinhole};
use refshare::model_file::{ModelFile, Provenance};
use refshare::multiview as mvfit;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare_core::Vec3;
use std::path::Path;

/// True when `--capture` names a multi-view capture: a version-2 manifest or a DiLiGenT-MV object
/// folder.
pub fn is_multiview(dir: &Path) -> bool {
    multiview::is_multiview(dir) || refshare::capture::diligent_mv::is_diligent_mv_dir(dir)
}

/// Read a multi-view capture (a folder or its manifest) and say what was read.
pub(crate) fn load(dir: &Path) -> Result<MultiView> {
    let dir = if dir.is_file() { dir.parent().unwrap_or(Path::new(".")) } else { dir };
    let start = std::time::Instant::now();
    let mv = refshare::capture::load_multiview(dir)
        .with_context(|| format!("reading the multi-view capture {}", dir.display()))?;
    mv.views.iter().flat_map(|v| &v.capture.notes).for_each(|note| util::warn(note));
    let images: usize = mv.views.iter().map(|v| v.capture.images.len()).sum();
    eprintln!(
        "read {}: {} views, {} images, mesh {} triangles ({} surface coordinates), geometry cast in {:.2} s",
        dir.display(),
        mv.views.len(),
        images,
        mv.mesh.triangles.len(),
        if mv.domain == refshare::capture::SurfaceDomain::Uv { "UV" } else { "spherical" },
        start.elapsed().as_secs_f64()
    );
    Ok(mv)
}

fn names_to_images(mv: &MultiView, names: &[String], flag: &str) -> Result<Vec<(usize, usize)>> {
    names
        .iter()
        .map(|n| {
            mv.find_image(n.trim()).with_context(|| {
                let some: Vec<String> = mv
                    .all_images()
                    .iter()
                    .take(4)
                    .map(|&(v, i)| mv.views[v].capture.images[i].name.clone())
                    .collect();
                format!("{flag}: no image called {n} (names are paths like {})", some.join(", "))
            })
        })
        .collect()
}

fn with_role(mv: &MultiView, role: ImageRole) -> Vec<(usize, usize)> {
    mv.all_images().into_iter().filter(|&(v, i)| mv.views[v].capture.images[i].role == role).collect()
}

/// `refshare fit` on a multi-view capture.
pub fn fit(args: &fit::Args) -> Result<()> {
    if args.k.is_some() {
        bail!("--k: not available for multi-view captures; mark inputs in the manifest or name them with --inputs");
    }
    let auto = args.model == fit::ModelArg::Auto;
    let settings = if auto {
        // Placeholder for the report line; auto's choice replaces it.
        FitSettings::new(ModelKind::DiffuseBase).seeded(args.seed)
    } else {
        mvfit::mesh_settings(&fit::settings_from(args)?)
    };
    util::check_output_file(&args.out, args.force, "--out")?;
    let mv = load(&args.capture)?;
    let inputs = match &args.inputs {
        Some(names) => names_to_images(&mv, names, "--inputs")?,
        None => with_role(&mv, ImageRole::Input),
    };
    if inputs.is_empty() {
        bail!("{}: no image is marked input; name them with --inputs", args.capture.display());
    }
    let names: Vec<String> =
        inputs.iter().map(|&(v, i)| mv.views[v].capture.images[i].name.clone()).collect();
    let views: std::collections::BTreeSet<&str> =
        inputs.iter().map(|&(v, _)| mv.views[v].name.as_str()).collect();
    println!(
        "fitting {} to {} input image(s) from {} view(s) of {}",
        if auto { "auto" } else { settings.kind.name() },
        inputs.len(),
        views.len(),
        args.capture.display()
    );
    let budget: usize = settings.param("centres").unwrap_or(refshare::sharing::DEFAULT_CENTRES);
    let bar = util::Progress::new(budget as u64, if auto { "auto" } else { settings.kind.name() });
    let result = if auto {
        fit_auto(&mv, &inputs, args.seed, &mut fit::on_fit_progress(&bar))
    } else {
        mvfit::fit(&mv, &inputs, &settings, &mut fit::on_fit_progress(&bar))
            .map(|(m, r)| (m, r, settings, None))
    };
    bar.finish();
    let (model, report, settings, auto_report) = result?;
    if let Some(a) = &auto_report {
        a.lines().iter().for_each(|l| println!("{l}"));
    }
    let mut provenance = Provenance::now(
        args.capture.display().to_string(),
        names,
        registry::recorded_settings(&settings, model.as_ref())?,
        settings.seed,
    );
    if let Some(a) = &auto_report {
        provenance = provenance.with_auto(a.record());
    }
    registry::save_model(model.as_ref(), &provenance, &args.out)?;
    println!("samples: {} (cast shadows found by shadow rays at the mesh)", report.samples);
    print!(
        "{}",
        fit::report_text(&report, &settings).lines().skip(1).map(|l| format!("{l}\n")).collect::<String>()
    );
    println!("wrote {} ({})", args.out.display(), model.name());
    Ok(())
}

/// `--model auto` on a multi-view capture: cross-validation over the input images of every view
/// among [`refshare::auto::multiview_candidates`], screened.
type AutoFit = (
    Box<dyn refshare::registry::SavedModel>,
    refshare::registry::FitReport,
    FitSettings,
    Option<refshare::auto::AutoReport>,
);

fn fit_auto(
    mv: &MultiView,
    inputs: &[(usize, usize)],
    seed: u64,
    progress: &mut dyn FnMut(&refshare::registry::FitProgress),
) -> refshare_core::Result<AutoFit> {
    let on = mvfit::ViewInputs::new(mv, inputs)?;
    let (model, report, auto) =
        refshare::auto::fit_on(&on, &refshare::auto::multiview_candidates(seed), progress)?;
    Ok((model, report, auto.settings.clone(), Some(auto)))
}

fn select(mv: &MultiView, spec: &str, model_inputs: &[String]) -> Result<Vec<(usize, usize)>> {
    let chosen = match spec.trim() {
        "all" => mv.all_images(),
        "test" => {
            let marked = with_role(mv, ImageRole::Test);
            if marked.is_empty() {
                let name = |&(v, i): &(usize, usize)| &mv.views[v].capture.images[i].name;
                mv.all_images().into_iter().filter(|p| !model_inputs.contains(name(p))).collect()
            } else {
                marked
            }
        }
        list => names_to_images(mv, &list.split(',').map(str::to_string).collect::<Vec<_>>(), "--images")?,
    };
    if chosen.is_empty() {
        bail!("--images {spec}: no image left to evaluate on");
    }
    Ok(chosen)
}

/// `refshare eval` on a multi-view capture: every image predicted at its view with mesh cast
/// shadows; the table, a line per view, and the pooled error.
pub fn eval(args: &eval::Args) -> Result<()> {
    if args.error_maps.is_some() {
        bail!("--error-maps: not available for multi-view captures yet");
    }
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let mv = load(&args.capture)?;
    let images = select(&mv, &args.images, &file.provenance.inputs)?;
    let input_views: std::collections::BTreeSet<String> = file
        .provenance
        .inputs
        .iter()
        .filter_map(|n| mv.find_image(n).map(|(v, _)| mv.views[v].name.clone()))
        .collect();
    let bar = util::Progress::new(images.len() as u64, "rendering");
    let report = mvfit::evaluate(model.as_ref(), &mv, &images)?;
    bar.finish();
    let mut per_view = Vec::new();
    for (v, view) in mv.views.iter().enumerate() {
        let mine: Vec<(usize, usize)> = images.iter().copied().filter(|&(w, _)| w == v).collect();
        if !mine.is_empty() {
            let r = mvfit::evaluate(model.as_ref(), &mv, &mine)?;
            let seen = if input_views.contains(&view.name) { "input view" } else { "held-out view" };
            per_view.push((view.name.clone(), seen, mine.len(), r.relative_rms));
        }
    }
    if args.json {
        let views: Vec<serde_json::Value> = per_view
            .iter()
            .map(|(n, s, k, e)| serde_json::json!({"view": n, "kind": s, "images": k, "relative_rms": e}))
            .collect();
        let doc = serde_json::json!({
            "model": args.model.display().to_string(), "kind": file.kind,
            "capture": args.capture.display().to_string(), "inputs": file.provenance.inputs,
            "views": views, "report": report,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!(
        "{} on {} ({} images, {} views)",
        model.name(),
        args.capture.display(),
        images.len(),
        per_view.len()
    );
    print!("{}", eval::report_text(&report));
    for (name, seen, k, e) in &per_view {
        println!("view {name} ({seen}, {k} images): relative RMS {}", util::fraction_and_percent(*e));
    }
    Ok(())
}

/// The camera of `render --camera`: `look-at:EX,EY,EZ,TX,TY,TZ,UX,UY,UZ,FOV` (vertical field of
/// view in degrees) or `krt:FX,FY,CX,CY,R11,…,R33,T1,T2,T3`, with `--size W,H`.
pub fn parse_camera(text: &str, size: (usize, usize)) -> Result<Pinhole> {
    let (kind, rest) =
        text.split_once(':').with_context(|| format!("--camera {text}: expected look-at:… or krt:…"))?;
    let v: Vec<f64> = rest
        .split(',')
        .map(|s| s.trim().parse::<f64>().with_context(|| format!("--camera: {s:?} is not a number")))
        .collect::<Result<_>>()?;
    let camera = match (kind, v.len()) {
        ("look-at", 10) => Pinhole::look_at(
            Vec3::new(v[0], v[1], v[2]),
            Vec3::new(v[3], v[4], v[5]),
            Vec3::new(v[6], v[7], v[8]),
            v[9],
            size.0,
            size.1,
        )?,
        ("krt", 16) => Pinhole {
            fx: v[0],
            fy: v[1],
            cx: v[2],
            cy: v[3],
            r: [[v[4], v[5], v[6]], [v[7], v[8], v[9]], [v[10], v[11], v[12]]],
            t: [v[13], v[14], v[15]],
        },
        ("look-at", n) => bail!("--camera look-at: {n} numbers, expected 10 (eye, target, up, fov)"),
        ("krt", n) => bail!("--camera krt: {n} numbers, expected 16 (fx, fy, cx, cy, R row by row, t)"),
        _ => bail!("--camera {kind}: expected look-at or krt"),
    };
    camera.validate("--camera")?;
    Ok(camera)
}

/// The view `render` renders on a multi-view capture: `--camera` (cast from the mesh at `--size`),
/// `--view-of`, or the first view; with how it was chosen, for the output line.
fn chosen_view(args: &render::Args, mv: &MultiView) -> Result<(multiview::View, String)> {
    choose_view(mv, args.camera.as_deref(), args.view_of.as_deref(), args.size)
}

/// The view `--camera` (a new pinhole of `--size`) or `--view-of` names, else the first view; and
/// how to say which.
pub fn choose_view(
    mv: &MultiView,
    camera: Option<&str>,
    view_of: Option<&str>,
    size: Option<(usize, usize)>,
) -> Result<(multiview::View, String)> {
    Ok(match (camera, view_of) {
        (Some(text), _) => {
            let size = size.unwrap_or((mv.views[0].capture.width(), mv.views[0].capture.height()));
            let camera = parse_camera(text, size)?;
            let view =
                multiview::cast_view(&mv.mesh, &mv.bvh, "--camera", &camera, size, mv.domain, &mv.source)?;
            (view, format!("a new pinhole camera at {:?}", camera.centre().to_array()))
        }
        (None, Some(name)) => {
            let view = mv.view(name).cloned().with_context(|| {
                let names: Vec<&str> = mv.views.iter().map(|v| v.name.as_str()).collect();
                format!("--view-of {name}: no such view (the capture has {})", names.join(", "))
            })?;
            (view, format!("the camera of view {name}"))
        }
        (None, None) => (mv.views[0].clone(), format!("the camera of view {}", mv.views[0].name)),
    })
}

/// The light a render (or the viewer) uses when none is given: the first test image's.
pub(crate) fn default_light(mv: &MultiView, file: &ModelFile) -> Result<Light> {
    let (v, i) = select(mv, "test", &file.provenance.inputs)?[0];
    Ok(mv.views[v].capture.images[i].light)
}

/// `refshare render --camera/--view-of` on a multi-view capture.
pub fn render(args: &render::Args, exposure: relight::Exposure) -> Result<()> {
    for p in [args.out.with_extension("exr"), args.out.with_extension("png")] {
        util::check_output_file(&p, args.force, "--out")?;
    }
    if args.lights.is_some() || args.orbit.is_some() || args.view.is_some() {
        bail!("--lights, --orbit and --view are not available on a multi-view capture yet: use --light, --point-light or --envmap with --camera or --view-of");
    }
    if let Some(path) = &args.envmap {
        return render_envmap(args, path, exposure);
    }
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let mv = load(&args.capture)?;
    let (view, view_from) = chosen_view(args, &mv)?;
    let intensity = relight::parse_intensity(args.intensity.as_deref())?;
    let light = match (&args.light, &args.point_light) {
        (None, Some(p)) => util::parse_point_light("--point-light", p, intensity)?,
        (Some(text), _) => util::parse_light("--light", text, intensity)?,
        (None, None) => default_light(&mv, &file)?,
    };
    if args.intensity.is_none() && (args.light.is_some() || args.point_light.is_some()) {
        let own = mv.views.iter().flat_map(|v| v.capture.images.iter().map(|im| &im.light));
        util::warn_if_weak_light(&light, own, if args.light.is_some() { "--light" } else { "--point-light" });
    }
    if !refshare::capture::checks::lights_any_pixel(&view.capture.geometry, &light) {
        bail!(
            "--light: {} lights no pixel of the view (n·l ≤ 0 everywhere)",
            refshare::capture::checks::describe_light(&light.kind)
        );
    }
    let shadowed = mvfit::shadowed_fraction(&mv, &view, &light);
    if shadowed >= 1.0 {
        util::warn("every lit pixel of the view is in cast shadow: the image is black");
    }
    let start = std::time::Instant::now();
    let pixels = mvfit::render_view(model.as_ref(), &mv, &view, &light);
    let seconds = start.elapsed().as_secs_f64();
    let g = &view.capture.geometry;
    let exposure = match exposure {
        relight::Exposure::Fixed(e) => e,
        relight::Exposure::Auto => mv.views[0].capture.preview_exposure(),
    };
    let (exr, png) = util::write_image_pair(&args.out, g.width, g.height, &pixels, exposure)?;
    println!(
        "rendered {} {}x{} under {}, view: {view_from}, {:.1} % of lit pixels in cast shadow ({seconds:.3} s)",
        model.name(),
        g.width,
        g.height,
        refshare::capture::checks::describe_light(&light.kind),
        100.0 * shadowed
    );
    println!("wrote {} and {}", exr.display(), png.display());
    Ok(())
}

/// `render --envmap` on a multi-view capture: the chosen view under the map, a mesh shadow ray
/// towards every sampled direction (`refshare::multiview::render_view_env`).
fn render_envmap(args: &render::Args, path: &Path, exposure: relight::Exposure) -> Result<()> {
    render::env_settings(args)?; // the flags first
                                 // The map before the capture: a bad map is reported without casting every view first.
    let map = refshare::capture::envmap::read_envmap(path)?;
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let mv = load(&args.capture)?;
    let (view, view_from) = chosen_view(args, &mv)?;
    let c = &view.capture;
    let shadows = mvfit::MeshShadows::towards_directions(&mv.bvh, &c.geometry);
    let scene = refshare::env_method::EnvScene {
        model: model.as_ref(),
        camera: &c.camera,
        geometry: &c.geometry,
        shadows: Some(&shadows),
        map: &map,
    };
    let view_from = format!("{view_from}, mesh shadow rays per sample");
    render::write_env_render(args, path, &scene, exposure, &view_from)
}

/// `refshare synth --scene s3`: write the multi-view scene (mesh `object.obj`, views, images).
pub fn synth_s3(args: &synth::Args) -> Result<()> {
    let d = refshare::synth::s3::S3Spec::default();
    let spec = refshare::synth::s3::S3Spec {
        size: args.size.unwrap_or(d.size),
        input_views: args.views.unwrap_or(d.input_views),
        heldout_views: args.heldout_views.unwrap_or(d.heldout_views),
        input_lights: args.lights.unwrap_or(d.input_lights),
        test_lights: args.test_lights.unwrap_or(d.test_lights),
        cells: d.cells,
        seed: args.seed,
        shape: match args.scene {
            synth::SceneArg::S4 => refshare::synth::s3::S3Shape::Bowl,
            _ => refshare::synth::s3::S3Shape::Crater,
        },
    };
    let start = std::time::Instant::now();
    let (mut mv, model) = refshare::synth::s3::synthesize_s3(&spec)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    refshare::capture::write_obj(&mv.mesh, &args.out.join("object.obj"))?;
    mv.source = args.out.clone();
    multiview::write(&mv, &args.out, "object.obj")?;
    let images: usize = mv.views.iter().map(|v| v.capture.images.len()).sum();
    println!(
        "{}: {} input + {} held-out views of {}x{}, {images} images ({} input lights, {} test lights), mesh {} triangles, model {} -> {} ({:.1} s)",
        if spec.shape == refshare::synth::s3::S3Shape::Bowl { "s4" } else { "s3" },
        spec.input_views,
        spec.heldout_views,
        spec.size,
        spec.size,
        spec.input_lights,
        spec.test_lights,
        mv.mesh.triangles.len(),
        model.name(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
