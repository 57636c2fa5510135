//! `refshare capture new`: make a refshare capture directory, with input and test roles, from a
//! DiLiGenT folder, another capture, or a folder of one's own photos plus a lights table.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::photos::{self, PhotoFolder};
use refshare::capture::{manifest, Capture, Encoding, ImageRole};
use std::path::PathBuf;

/// `refshare capture …`.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Write a capture directory with input/test roles (EXR radiance, PNG previews, capture.json).
    New(NewArgs),
}

/// Arguments of `refshare capture new`.
#[derive(clap::Args, Debug)]
pub struct NewArgs {
    /// An existing capture to re-role: a DiLiGenT folder or a refshare capture directory.
    #[arg(long, conflicts_with_all = ["photos", "lights", "normals", "mask"])]
    pub from: Option<PathBuf>,
    /// A folder of photographs (with --lights and --normals).
    #[arg(long, requires_all = ["lights", "normals"])]
    pub photos: Option<PathBuf>,
    /// The lights table of --photos: one row `file x y z [r g b]` per photo.
    #[arg(long)]
    pub lights: Option<PathBuf>,
    /// The normal map of --photos (EXR, 16-bit PNG, .npy or .mat).
    #[arg(long)]
    pub normals: Option<PathBuf>,
    /// The mask of --photos (default: where the normals are non-zero).
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// How the photos' code values map to radiance (--photos).
    #[arg(long, value_enum, default_value = "linear")]
    pub encoding: EncodingArg,
    /// Mark K spread-out lights (farthest-point on the light directions) as inputs, the rest test.
    #[arg(long, conflicts_with = "inputs")]
    pub k: Option<usize>,
    /// Mark these images (by name, comma-separated) as inputs, the rest test.
    #[arg(long, value_delimiter = ',')]
    pub inputs: Option<Vec<String>>,
    /// Seed of the first light of --k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The capture directory to write (must not exist, or be empty).
    #[arg(long)]
    pub out: PathBuf,
    /// Write into --out even if it holds files.
    #[arg(long)]
    pub force: bool,
}

/// Code values of the photos.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EncodingArg {
    /// Linear (raw-developed, 16-bit scientific photographs).
    Linear,
    /// sRGB-encoded (typical 8-bit camera JPEG/PNG output).
    Srgb,
}

/// Run `refshare capture …`.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::New(args) => new(args),
    }
}

fn new(args: NewArgs) -> Result<()> {
    if args.out.exists() && !args.force && std::fs::read_dir(&args.out).is_ok_and(|mut d| d.next().is_some())
    {
        bail!("--out: {} already holds files (pass --force to write into it)", args.out.display());
    }
    let mut capture = read_source(&args)?;
    let inputs = match (&args.inputs, args.k) {
        (Some(names), _) => util::images_by_name(&capture, names, "--inputs")?,
        (None, Some(k)) => {
            let all: Vec<usize> = (0..capture.images.len()).collect();
            if k == 0 || k >= all.len() {
                bail!("--k: {k} must be in 1..{} (some images must stay for testing)", all.len());
            }
            refshare::capture::spread_lights(&capture, &all, k, args.seed)
        }
        (None, None) => bail!("choose the inputs: --k K (spread-out lights) or --inputs NAME,NAME,…"),
    };
    for (i, im) in capture.images.iter_mut().enumerate() {
        im.role = if inputs.contains(&i) { ImageRole::Input } else { ImageRole::Test };
    }
    // The names the written capture gives its images (its files are EXR).
    let names: Vec<String> =
        inputs.iter().map(|&i| manifest::exr_file_name(&capture.images[i].name)).collect();
    let provenance = serde_json::json!({
        "made_by": "refshare capture new",
        "from": capture.source.display().to_string(),
        "inputs": names,
        "seed": args.seed,
    });
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out: cannot create {}", args.out.display()))?;
    manifest::write(&capture, &args.out, provenance)?;
    println!(
        "wrote {} ({} images: {} input, {} test; {}x{})",
        args.out.display(),
        capture.images.len(),
        inputs.len(),
        capture.images.len() - inputs.len(),
        capture.width(),
        capture.height()
    );
    println!("inputs: {}", names.join(", "));
    Ok(())
}

fn read_source(args: &NewArgs) -> Result<Capture> {
    if let Some(dir) = &args.from {
        return util::load_capture(dir);
    }
    let Some(dir) = &args.photos else {
        bail!("say where the images are: --from DIR (DiLiGenT or capture) or --photos DIR --lights FILE --normals FILE");
    };
    let folder = PhotoFolder {
        dir: dir.clone(),
        lights: args.lights.clone().unwrap_or_default(),
        normals: args.normals.clone().unwrap_or_default(),
        mask: args.mask.clone(),
        encoding: match args.encoding {
            EncodingArg::Linear => Encoding::Linear,
            EncodingArg::Srgb => Encoding::Srgb,
        },
    };
    Ok(photos::read(&folder)?)
}
