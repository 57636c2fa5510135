//! `refshare render`: render a model under a new light and/or view at a capture's geometry, as an
//! EXR radiance image plus a PNG preview.

use super::relight;
use super::render_target::{Target, ViewFlags};
use crate::util;
use anyhow::{bail, Result};
use refshare::capture::{CaptureGeometry, Light};
use refshare::env_method::Pilot;
use refshare::model_file::ModelFile;
use refshare::multiview::MeshShadows;
use refshare::registry;
use refshare::render_env::EnvStats;
use refshare::shadows::Occluder;
use refshare::transfer::TransferSettings;
use refshare::Reflectance;
use std::path::{Path, PathBuf};

/// Arguments of `refshare render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file written by `refshare fit`.
    #[arg(long)]
    pub model: PathBuf,
    /// Capture directory that provides camera and geometry (and the default light).
    #[arg(long)]
    pub capture: PathBuf,
    /// Direction towards a directional light of irradiance 1, X,Y,Z or dir:X,Y,Z (normalized), or
    /// point:X,Y,Z for a point light there (as --point-light). Default: the light of the
    /// capture's first test image (as `eval --images test` chooses them).
    #[arg(long, allow_hyphen_values = true)]
    pub light: Option<String>,
    /// Direction towards an orthographic camera, X,Y,Z (normalized). A synthetic capture's object
    /// is re-ray-cast from the new view; otherwise the same pixels are shaded with the new `v`.
    #[arg(long, allow_hyphen_values = true)]
    pub view: Option<String>,
    /// Multi-view captures: a new pinhole camera, `look-at:EX,EY,EZ,TX,TY,TZ,UX,UY,UZ,FOV`
    /// (vertical field of view, degrees) or `krt:FX,FY,CX,CY,R11,...,R33,T1,T2,T3`
    /// (docs/multiview.md); the image size is --size.
    #[arg(long, conflicts_with_all = ["view", "view_of"], allow_hyphen_values = true)]
    pub camera: Option<String>,
    /// Multi-view captures: render from the camera of this view.
    #[arg(long = "view-of", conflicts_with = "view")]
    pub view_of: Option<String>,
    /// With --camera: image size W,H [default: the first view's].
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(usize, usize)>,
    /// Light by an HDR equirectangular environment map (OpenEXR, 2:1; docs/method.md,
    /// "Environment lighting") instead of one light.
    #[arg(long, conflicts_with = "light")]
    pub envmap: Option<PathBuf>,
    /// With --envmap: rotate the map about +y by this many degrees (+z turns towards +x).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, requires = "envmap")]
    pub rotate: f64,
    /// With --envmap: the most samples per pixel (from the map × cosine, from the model's lobe
    /// where it is sharp, 1 in 32 cosine-weighted); with --noise 0, exactly this many.
    #[arg(long, default_value_t = 1024, requires = "envmap")]
    pub samples: usize,
    /// With --envmap: sample each tile until its estimated relative noise is at most this (0: a
    /// fixed --samples per pixel).
    #[arg(long, default_value_t = 0.01, requires = "envmap")]
    pub noise: f64,
    /// With --envmap: how to integrate: `sampled` (Monte Carlo to --noise), `transfer` (the SH
    /// transfer of order 8 over 4096 directions, relit: noise-free, band-limited), or `auto`: a
    /// pilot on 512 pixels takes the transfer only where it is as accurate as --noise and cheaper.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto, requires = "envmap")]
    pub method: MethodArg,
    /// With --envmap: seed of the sampling.
    #[arg(long, default_value_t = 0, requires = "envmap")]
    pub seed: u64,
    /// A point light at X,Y,Z (world units) instead of a directional one; irradiance falls as 1/d².
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["light", "envmap"])]
    pub point_light: Option<String>,
    /// RGB intensity of --light, --point-light or --orbit: R,G,B or one number [default: 1]
    #[arg(long, conflicts_with = "envmap")]
    pub intensity: Option<String>,
    /// Many lights, one image each (`--out`'s name + `-NNN`): a text file with one light per line,
    /// `[directional] X Y Z [R G B]` or `point X Y Z [R G B]`, `#` comments.
    #[arg(long, conflicts_with_all = ["light", "point_light", "envmap", "orbit", "intensity"])]
    pub lights: Option<PathBuf>,
    /// N images with the light turned about the camera's axis by 360°/N each, starting at the
    /// light given (or the default one): a turntable's light path.
    #[arg(long, conflicts_with = "envmap")]
    pub orbit: Option<usize>,
    /// With --envmap: Russian roulette threshold, a fraction of each pixel's mean sample weight
    /// (0 evaluates the model at every sample).
    #[arg(long, default_value_t = refshare::render_env::DEFAULT_ROULETTE, requires = "envmap")]
    pub roulette: f64,
    /// Multiply radiance by this before the sRGB preview, or `auto`: the capture previews'
    /// exposure (the 99th percentile of the brightest channel over the mask maps to 1); under
    /// --envmap, the rendered image's own (its object pixels' 99th-percentile luminance maps to 0.9) [default: auto]
    #[arg(long)]
    pub exposure: Option<String>,
    /// Output image, `.exr` or `.png`; the other format is written next to it.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace existing outputs.
    #[arg(long)]
    pub force: bool,
}

/// `--method` of `render --envmap`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// A pilot decides.
    Auto,
    /// Monte Carlo to the noise target.
    Sampled,
    /// The precomputed SH transfer, relit.
    Transfer,
}

impl MethodArg {
    fn method(self) -> refshare::env_method::EnvMethod {
        match self {
            MethodArg::Auto => refshare::env_method::EnvMethod::Auto,
            MethodArg::Sampled => refshare::env_method::EnvMethod::Sampled,
            MethodArg::Transfer => refshare::env_method::EnvMethod::Transfer,
        }
    }
}

pub fn parse_size(text: &str) -> std::result::Result<(usize, usize), String> {
    let (w, h) = text.split_once(',').ok_or_else(|| format!("{text}: expected W,H"))?;
    let n = |s: &str| {
        s.trim().parse::<usize>().ok().filter(|&v| v > 0).ok_or_else(|| format!("{s}: not a size ≥ 1"))
    };
    Ok((n(w)?, n(h)?))
}

/// The flags that choose the view.
fn view_flags(args: &Args) -> ViewFlags<'_> {
    ViewFlags {
        capture: &args.capture,
        view: args.view.as_deref(),
        camera: args.camera.as_deref(),
        view_of: args.view_of.as_deref(),
        size: args.size,
    }
}

/// Run `refshare render`: one path for a capture of one view or many, once its view is read
/// ([`Target`]).
pub fn run(args: Args) -> Result<()> {
    let ext = args.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("exr") | Some("png")) {
        bail!("--out: {} must end in .exr or .png", args.out.display());
    }
    let exposure = relight::parse_exposure(args.exposure.as_deref())?;
    if let Some(path) = &args.envmap {
        for p in [args.out.with_extension("exr"), args.out.with_extension("png")] {
            util::check_output_file(&p, args.force, "--out")?;
        }
        env_settings(&args)?; // the flags first
                              // The map before the capture: a bad map is reported without reading (or casting) it.
        let map = refshare::capture::envmap::read_envmap(path)?;
        let file = ModelFile::load(&args.model)?;
        let model = registry::model_from_file(&file)?;
        let target = Target::load(&view_flags(&args), &file)?;
        return render_under_envmap(&args, path, &map, model.as_ref(), &target, exposure);
    }
    let start = std::time::Instant::now();
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let target = Target::load(&view_flags(&args), &file)?;
    let scene = &target.scene;
    let lights = lights_of(&args, scene, &file.provenance.inputs)?;
    for i in 0..lights.len() {
        let (exr, png) = relight::frame_paths(&args.out, i, lights.len());
        util::check_output_file(&exr, args.force, "--out")?;
        util::check_output_file(&png, args.force, "--out")?;
    }
    let exposure = relight::resolve_exposure(exposure, scene, &args.capture)?;
    let heights = target.height_field(model.as_ref())?;
    let (camera, geometry, view_from) = (&scene.camera, &scene.geometry, &target.view_from);
    if lights.len() == 1 && relight::lit_and_seen(geometry, camera, &lights[0].light) == 0 {
        let flags = match (args.point_light.is_some(), args.view.is_some()) {
            (false, false) => "--light",
            (true, false) => "--point-light",
            (false, true) => "--light/--view",
            (true, true) => "--point-light/--view",
        };
        bail!(
            "{flags}: {} is below the horizon of every normal the camera sees (no pixel in view has n·l > 0 and n·v > 0): the image would be black",
            lights[0].from
        );
    }
    let shadowed = target.shadowed(&lights[0].light);
    if lights.len() == 1 && shadowed.is_some_and(|f| f >= 1.0) {
        util::warn("every lit pixel of the view is in cast shadow: the image is black");
    }
    let load = start.elapsed().as_secs_f64();
    let render_some = |lights: &[Light]| target.render(model.as_ref(), lights, heights.as_ref());
    let seen = |light: &Light| relight::lit_and_seen(geometry, camera, light) > 0;
    let size = (geometry.width, geometry.height);
    let split = relight::render_frames(&lights, &args.out, size, exposure, &render_some, &seen)?;
    let split = relight::Split { load, ..split };
    let (w, h) = size;
    if let [one] = lights.as_slice() {
        let shadow =
            shadowed.map_or(String::new(), |f| format!(", {:.1} % of lit pixels in cast shadow", 100.0 * f));
        println!(
            "rendered {} {w}x{h} under {}, view: {view_from}{shadow} ({}); peak radiance {:.4}",
            model.name(),
            one.from,
            split.line(),
            split.peak
        );
        let (exr, png) = relight::frame_paths(&args.out, 0, 1);
        println!("wrote {} and {}", exr.display(), png.display());
    } else {
        let fps = lights.len() as f64 / (split.render.max(split.write)).max(1e-9);
        println!(
            "rendered {} {w}x{h} under {} lights, view: {view_from} ({}; {fps:.1} frames/s); peak radiance {:.4}",
            model.name(),
            lights.len(),
            split.line(),
            split.peak
        );
        let (first, last) = (
            relight::frame_paths(&args.out, 0, lights.len()),
            relight::frame_paths(&args.out, lights.len() - 1, lights.len()),
        );
        println!("wrote {} .. {} (and .exr)", first.1.display(), last.1.display());
    }
    Ok(())
}

/// The lights to render: `--lights FILE`, else `--light`/`--point-light` (or the light of the
/// capture's first test image, as `eval --images test` chooses them) with `--intensity`, turned
/// by `--orbit N`.
fn lights_of(args: &Args, scene: &CaptureGeometry, inputs: &[String]) -> Result<Vec<relight::NamedLight>> {
    if let Some(path) = &args.lights {
        return relight::parse_lights_file(path);
    }
    let intensity = relight::parse_intensity(args.intensity.as_deref())?;
    let describe = refshare::capture::checks::describe_light;
    let own = || scene.images.iter().map(|im| &im.light);
    let one = if let Some(text) = &args.light {
        let light = util::parse_light("--light", text, intensity)?;
        if args.intensity.is_none() {
            util::warn_if_weak_light(&light, own(), "--light");
        }
        relight::NamedLight { from: describe(&light.kind), light }
    } else if let Some(text) = &args.point_light {
        let light = util::parse_point_light("--point-light", text, intensity)?;
        if args.intensity.is_none() {
            util::warn_if_weak_light(&light, own(), "--point-light");
        }
        relight::NamedLight { from: describe(&light.kind), light }
    } else {
        let tests =
            refshare::policy::test_images(scene.images.iter().map(|im| (im.name.as_str(), im.role)), inputs);
        let Some(im) = tests.first().map(|&i| &scene.images[i]) else {
            bail!("the capture has no test image to take the light from: give one with --light X,Y,Z");
        };
        let mut light = im.light;
        if args.intensity.is_some() {
            light.intensity = intensity;
        }
        relight::NamedLight {
            from: format!("{} (the light of test image {})", describe(&light.kind), im.name),
            light,
        }
    };
    match args.orbit {
        Some(n) => relight::orbit(&one, &scene.camera, n),
        None => Ok(vec![one]),
    }
}

/// `render --envmap`: the target's view under an environment map, a shadow ray towards every
/// sampled direction on a mesh, the height field on a single view's own camera.
fn render_under_envmap(
    args: &Args,
    path: &Path,
    map: &refshare::capture::envmap::EnvMap,
    model: &dyn registry::SavedModel,
    target: &Target,
    exposure: relight::Exposure,
) -> Result<()> {
    let (camera, geometry) = (&target.scene.camera, &target.scene.geometry);
    let heights = target.height_field(model)?;
    let mesh = target.mesh.as_ref().map(|mv| MeshShadows::towards_directions(&mv.bvh, geometry));
    let shadows = match (&mesh, &heights) {
        (Some(m), _) => Some(m as &dyn Occluder),
        (None, h) => h.as_ref().map(|h| h as &dyn Occluder),
    };
    let scene = refshare::env_method::EnvScene { model, camera, geometry, shadows, map };
    let view_from = match target.mesh {
        Some(_) => format!("{}, mesh shadow rays per sample", target.view_from),
        None => target.view_from.clone(),
    };
    write_env_render(args, path, &scene, exposure, &view_from)
}

/// How the image was made, in words: the samples drawn and the noise reached, or the transfer;
/// and `auto`'s pilot.
fn method_line(args: &Args, stats: Option<&EnvStats>, pilot: Option<&Pilot>) -> String {
    let t = TransferSettings::default();
    let made = match stats {
        Some(stats) => sampling_line(args, stats),
        None => format!("SH transfer of order {} over {} directions, relit", t.order, t.directions),
    };
    match pilot {
        None => made,
        Some(p) => format!(
            "{made}; --method auto chose {} (pilot of {} pixels: sampled {:.0} samples per pixel to {:.2} %, {:.0} needed for the target; the transfer {:.0} queries per pixel, {:.2} % from it, about {:.2} % of its own)",
            if p.chose_transfer { "the transfer" } else { "sampling" },
            p.pixels,
            p.sampled_samples,
            100.0 * p.sampled_noise,
            p.sampled_needed,
            p.transfer_queries,
            100.0 * p.difference,
            100.0 * p.transfer_error
        ),
    }
}

/// What the sampling did, in words: the samples drawn and the noise reached.
fn sampling_line(args: &Args, stats: &EnvStats) -> String {
    if args.noise > 0.0 {
        format!(
            "{:.0} samples per pixel on average (at most {}), estimated noise {:.2} % (target {} %)",
            stats.mean_samples,
            stats.max_samples,
            100.0 * stats.noise,
            100.0 * args.noise
        )
    } else {
        format!("{} samples per pixel", args.samples)
    }
}

/// The sampling settings of `--envmap`, checked.
pub fn env_settings(args: &Args) -> Result<refshare::render_env::EnvSettings> {
    if args.samples == 0 {
        bail!("--samples: must be at least 1");
    }
    if !(args.roulette.is_finite() && args.roulette >= 0.0) {
        bail!("--roulette: {} must be a finite number ≥ 0", args.roulette);
    }
    if !args.rotate.is_finite() {
        bail!("--rotate: {} must be a finite number of degrees", args.rotate);
    }
    if !(args.noise.is_finite() && args.noise >= 0.0) {
        bail!("--noise: {} must be a finite number ≥ 0 (0: exactly --samples per pixel)", args.noise);
    }
    Ok(refshare::render_env::EnvSettings {
        samples: args.samples,
        rotate: args.rotate,
        seed: args.seed,
        roulette: args.roulette,
        noise: (args.noise > 0.0).then_some(args.noise),
        ..refshare::render_env::EnvSettings::new(args.samples)
    })
}

/// Render `scene` under its environment map by `--method` over its geometry's pixels, write the
/// EXR and the preview (`--exposure auto`: [`relight::envmap_exposure`] of the rendered image)
/// and print what was done.
pub fn write_env_render(
    args: &Args,
    path: &Path,
    scene: &refshare::env_method::EnvScene<'_>,
    exposure: relight::Exposure,
    view_from: &str,
) -> Result<()> {
    let settings = env_settings(args)?;
    let (geometry, map) = (scene.geometry, scene.map);
    let bar = util::Progress::new(geometry.len() as u64, "rendering");
    let progress = |done: usize, _total: usize| bar.set_position(done as u64);
    let start = std::time::Instant::now();
    let refshare::env_method::EnvRender { image: pixels, stats, pilot } = refshare::env_method::render(
        scene,
        args.method.method(),
        &settings,
        &TransferSettings::default(),
        Some(&progress),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish();
    let exposure = match exposure {
        relight::Exposure::Fixed(e) => e,
        relight::Exposure::Auto => relight::envmap_exposure(&pixels, &geometry.mask),
    };
    let (exr, png) = util::write_image_pair(&args.out, geometry.width, geometry.height, &pixels, exposure)?;
    println!(
        "rendered {} {}x{} under the environment {} ({}x{}, rotated {}°, {}, seed {}), view: {view_from} ({seconds:.3} s)",
        scene.model.name(),
        geometry.width,
        geometry.height,
        path.display(),
        map.width,
        map.height,
        args.rotate,
        method_line(args, stats.as_ref(), pilot.as_ref()),
        args.seed
    );
    if let Some(stats) = stats.filter(|s| s.capped > 0.0) {
        util::warn(&format!(
            "{:.0} % of the tiles reached --samples {} before --noise {}: the render is noisier than asked (raise --samples)",
            100.0 * stats.capped,
            args.samples,
            args.noise
        ));
    }
    println!("wrote {} and {} (preview exposure {exposure:.4})", exr.display(), png.display());
    Ok(())
}
