//! Environment lighting beyond `render --envmap`: `refshare transfer` (precompute a view's SH
//! transfer), `refshare relight` (a map or rotation through it, a dot product per pixel) and
//! `refshare sky` (a synthetic HDR map: sky gradient + sun).

use crate::util;
use anyhow::{bail, Result};
use refshare::capture::envmap::read_envmap;
use refshare::model_file::{ModelFile, Provenance};
use refshare::registry;
use refshare::scene::{Scene, Shadows};
use refshare::synth::{sky_map, SkySpec};
use refshare::transfer::{Transfer, TransferSettings};
use std::path::PathBuf;

/// Whether the transfer holds cast shadows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ShadowsArg {
    /// As `render` does: for the kinds that predict cast shadows.
    Auto,
    /// Always: visibility by the height field integrated from the capture's normals.
    On,
    /// Never.
    Off,
}

/// Arguments of `refshare transfer`.
#[derive(clap::Args, Debug)]
pub struct TransferArgs {
    /// Model file written by `refshare fit`.
    #[arg(long)]
    pub model: PathBuf,
    /// Capture directory that provides the camera and geometry (the view).
    #[arg(long)]
    pub capture: PathBuf,
    /// Spherical-harmonic order L ((L+1)² coefficients per channel and pixel).
    #[arg(long, default_value_t = TransferSettings::default().order)]
    pub order: usize,
    /// Quadrature directions over the sphere (Fibonacci points; about half lie above a pixel's
    /// horizon, each one query of the model).
    #[arg(long, default_value_t = TransferSettings::default().directions)]
    pub directions: usize,
    /// Cast shadows (visibility) in the transfer, from the capture's height field (multi-view
    /// captures: the mesh's shadow rays, on unless `off`).
    #[arg(long, value_enum, default_value_t = ShadowsArg::Auto)]
    pub shadows: ShadowsArg,
    /// Multi-view captures: the transfer of this view [default: the first view].
    #[arg(long = "view-of", conflicts_with = "camera")]
    pub view_of: Option<String>,
    /// Multi-view captures: the transfer of a new pinhole camera (as `render --camera`), of --size.
    #[arg(long, allow_hyphen_values = true)]
    pub camera: Option<String>,
    /// With --camera: image size W,H [default: the first view's].
    #[arg(long, value_parser = super::render::parse_size, requires = "camera")]
    pub size: Option<(usize, usize)>,
    /// Output transfer file (safetensors).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing output.
    #[arg(long)]
    pub force: bool,
}

/// Run `refshare transfer`.
pub fn run_transfer(args: TransferArgs) -> Result<()> {
    util::check_output_file(&args.out, args.force, "--out")?;
    let settings = TransferSettings { order: args.order, directions: args.directions };
    settings.validate()?;
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let scene = super::multiview::load_scene(&args.capture)?;
    if let Scene::OneView(capture) = &scene {
        util::warn_if_other_capture(&file, (capture.width(), capture.height()), &args.capture);
    }
    let (view, view_from) =
        super::multiview::scene_view(&scene, args.camera.as_deref(), args.view_of.as_deref(), args.size)?;
    let shadows = match args.shadows {
        ShadowsArg::Auto => Shadows::Auto,
        ShadowsArg::On => Shadows::On,
        ShadowsArg::Off => Shadows::Off,
    };
    let bar = util::Progress::new(view.capture.geometry.mask_count() as u64, "transfer");
    let from = if view_from.is_empty() { String::new() } else { format!(", {view_from}") };
    bar.stage(&format!(
        "projecting onto SH order {} over {} directions{from}",
        settings.order, settings.directions
    ));
    let progress = |done: usize, _total: usize| bar.set_position(done as u64);
    let start = std::time::Instant::now();
    let transfer = view.transfer(model.as_ref(), &settings, shadows, Some(&progress))?;
    bar.finish();
    let seconds = start.elapsed().as_secs_f64();
    let from = if view_from.is_empty() { String::new() } else { format!(", view: {view_from}") };
    save_transfer(&args, &file, &model.name(), &transfer, seconds, &from)
}

/// Write `transfer` with its provenance and say what it is.
fn save_transfer(
    args: &TransferArgs,
    file: &ModelFile,
    model_name: &str,
    transfer: &Transfer,
    seconds: f64,
    view_from: &str,
) -> Result<()> {
    let settings = transfer.settings;
    let provenance = Provenance::now(
        args.capture.display().to_string(),
        file.provenance.inputs.clone(),
        serde_json::json!({
            "model": args.model.display().to_string(),
            "transfer": settings,
            "view_of": args.view_of,
            "camera": args.camera,
        }),
        0,
    )
    .of_size(transfer.width, transfer.height);
    transfer.save(&args.out, provenance)?;
    println!(
        "transfer of {model_name} over {}x{} ({} pixels), SH order {} ({} coefficients), {} directions, shadows {}{view_from} ({seconds:.2} s)",
        transfer.width,
        transfer.height,
        transfer.pixels.len(),
        settings.order,
        refshare::transfer::coefficients(settings.order),
        settings.directions,
        if transfer.shadows { "on" } else { "off" }
    );
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Arguments of `refshare relight`.
#[derive(clap::Args, Debug)]
pub struct RelightArgs {
    /// Transfer file written by `refshare transfer`.
    #[arg(long)]
    pub transfer: PathBuf,
    /// HDR equirectangular environment map (OpenEXR, 2:1).
    #[arg(long)]
    pub envmap: PathBuf,
    /// Rotate the map about +y by this many degrees (+z turns towards +x), as `render --rotate`.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub rotate: f64,
    /// Multiply radiance by this before the sRGB preview [default: the 99th percentile of the
    /// brightest channel over the pixels maps to 1].
    #[arg(long)]
    pub exposure: Option<f32>,
    /// Output image, `.exr` or `.png`; the other format is written next to it.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace existing outputs.
    #[arg(long)]
    pub force: bool,
}

/// Run `refshare relight`.
pub fn run_relight(args: RelightArgs) -> Result<()> {
    for p in [args.out.with_extension("exr"), args.out.with_extension("png")] {
        util::check_output_file(&p, args.force, "--out")?;
    }
    if !args.rotate.is_finite() {
        bail!("--rotate: {} must be a finite number of degrees", args.rotate);
    }
    if let Some(e) = args.exposure.filter(|e| !(e.is_finite() && *e > 0.0)) {
        bail!("--exposure: {e} must be a finite number > 0");
    }
    let transfer = Transfer::load(&args.transfer)?;
    let map = read_envmap(&args.envmap)?;
    let start = std::time::Instant::now();
    let light = transfer.project_map(&map).rotated(args.rotate);
    let projected = start.elapsed().as_secs_f64();
    let pixels = transfer.shade(&light);
    let seconds = start.elapsed().as_secs_f64();
    let exposure = args.exposure.unwrap_or_else(|| preview_exposure(&transfer, &pixels));
    let (exr, png) = util::write_image_pair(&args.out, transfer.width, transfer.height, &pixels, exposure)?;
    println!(
        "relit {}x{} by {} ({}x{}, rotated {}°) through SH order {}: {seconds:.4} s ({projected:.4} s projecting the map)",
        transfer.width,
        transfer.height,
        args.envmap.display(),
        map.width,
        map.height,
        args.rotate,
        transfer.settings.order
    );
    println!("wrote {} and {} (preview exposure {exposure:.4})", exr.display(), png.display());
    Ok(())
}

/// The preview exposure `render --envmap` gives the same image ([`super::relight::envmap_exposure`]
/// over the transfer's pixels), so a relit sky and a rendered one look alike.
fn preview_exposure(transfer: &Transfer, pixels: &[[f32; 3]]) -> f32 {
    let mut mask = vec![false; pixels.len()];
    for &i in &transfer.pixels {
        mask[i as usize] = true;
    }
    super::relight::envmap_exposure(pixels, &mask)
}

/// Arguments of `refshare sky`.
#[derive(clap::Args, Debug)]
pub struct SkyArgs {
    /// Direction towards the sun, X,Y,Z (map frame = world frame: y up, z towards the camera).
    #[arg(long, allow_hyphen_values = true)]
    pub sun: Option<String>,
    /// Angular radius of the sun's disc, degrees.
    #[arg(long, default_value_t = SkySpec::default().sun_radius_deg)]
    pub sun_radius: f64,
    /// Radiance of the sun's disc.
    #[arg(long, default_value_t = SkySpec::default().sun_radiance)]
    pub sun_radiance: f32,
    /// Map height in texels (the width is twice this).
    #[arg(long, default_value_t = SkySpec::default().height)]
    pub height: usize,
    /// Output map (.exr).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing output.
    #[arg(long)]
    pub force: bool,
}

/// Run `refshare sky`.
pub fn run_sky(args: SkyArgs) -> Result<()> {
    if !args.out.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("--out: {} must end in .exr (an environment map is HDR)", args.out.display());
    }
    util::check_output_file(&args.out, args.force, "--out")?;
    let mut spec = SkySpec {
        sun_radius_deg: args.sun_radius,
        sun_radiance: args.sun_radiance,
        height: args.height,
        ..SkySpec::default()
    };
    if let Some(text) = &args.sun {
        spec.sun = util::parse_direction("--sun", text)?;
    }
    let map = sky_map(&spec)?;
    refshare::capture::image_io::write_exr(&args.out, map.width, map.height, &map.texels)?;
    let s = spec.sun.normalize();
    println!(
        "sky {}x{}: gradient + sun towards ({:.3}, {:.3}, {:.3}), radius {}°, radiance {}",
        map.width, map.height, s.x, s.y, s.z, spec.sun_radius_deg, spec.sun_radiance
    );
    println!("wrote {}", args.out.display());
    Ok(())
}
