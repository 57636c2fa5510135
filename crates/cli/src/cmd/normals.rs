//! `refshare normals`: a capture's normals by photometric stereo, written as a normal map.

use crate::util;
use anyhow::{bail, Result};
use refshare::capture::{image_io, Capture, ImageRole};
use refshare_photometry::stereo::{angular_error, photometric_stereo, StereoMethod, StereoSettings};
use std::path::{Path, PathBuf};

/// Arguments of `refshare normals`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The capture: a refshare capture directory or a DiLiGenT folder.
    #[arg(long)]
    pub capture: PathBuf,
    /// The estimator: `robust` rejects shadows and highlights per pixel; `least-squares` is
    /// Woodham's (DiLiGenT's baseline).
    #[arg(long, value_enum, default_value = "robust")]
    pub method: MethodArg,
    /// Which photos: the capture's inputs (so that test photos never shape the geometry), or all.
    #[arg(long, value_enum, default_value = "inputs")]
    pub images: ImagesArg,
    /// The normal map to write (EXR: x, y, z in R, G, B); a PNG picture goes next to it.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// `--method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Shadows and highlights rejected per pixel.
    Robust,
    /// Least squares over every unclipped value.
    LeastSquares,
}

impl MethodArg {
    /// The library's settings for this method.
    pub fn settings(self) -> StereoSettings {
        match self {
            MethodArg::Robust => StereoSettings::default(),
            MethodArg::LeastSquares => {
                StereoSettings { method: StereoMethod::LeastSquares, ..Default::default() }
            }
        }
    }
}

/// `--images`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ImagesArg {
    /// The capture's input photos.
    Inputs,
    /// Every photo.
    All,
}

/// Run `refshare normals`.
pub fn run(args: Args) -> Result<()> {
    if args.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("exr") {
        bail!("--out: {} must end in .exr", args.out.display());
    }
    util::check_output_file(&args.out, args.force, "--out")?;
    let capture = util::load_capture(&args.capture)?;
    let images = chosen_images(&capture, args.images, &args.capture)?;
    if capture.images.iter().any(|im| im.cross_polarized.is_some()) {
        println!("solving on the cross-polarized exposures (diffuse only)");
    }
    let result = photometric_stereo(&capture, &images, &args.method.settings())?;
    let g = &capture.geometry;
    image_io::write_exr(&args.out, g.width, g.height, &result.normal)?;
    let png = args.out.with_extension("png");
    let solved: Vec<bool> = result.normal.iter().map(|n| n.iter().any(|&c| c != 0.0)).collect();
    image_io::write_normal_png(&png, g.width, g.height, &result.normal, &solved)?;
    println!(
        "photometric stereo ({:?}) from {} photos: {} pixels{}",
        args.method,
        images.len(),
        g.mask_count() - result.unsolved,
        if result.unsolved > 0 { format!(", {} without a normal", result.unsolved) } else { String::new() }
    );
    if let Some((mean, median)) = angular_error(&result.normal, &g.normal, &g.mask) {
        println!("against the capture's normals: mean {mean:.2}°, median {median:.2}°");
    }
    println!("wrote {} and {}", args.out.display(), png.display());
    Ok(())
}

/// The photos `which` names; inputs need a capture with roles.
pub fn chosen_images(capture: &Capture, which: ImagesArg, dir: &Path) -> Result<Vec<usize>> {
    let images = match which {
        ImagesArg::All => (0..capture.images.len()).collect(),
        ImagesArg::Inputs => capture.with_role(ImageRole::Input),
    };
    if images.is_empty() {
        bail!(
            "--images inputs: {} marks no input photos (make a capture with `refshare capture new --k K`, or pass --images all)",
            dir.display()
        );
    }
    Ok(images)
}
