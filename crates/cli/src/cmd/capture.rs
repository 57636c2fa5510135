//! `refshare capture new`: make a refshare capture directory, with input and test roles, from a
//! DiLiGenT folder, another capture, or a folder of one's own photos plus a lights table.

use crate::cmd::calibrate::{read_ball, CameraArgs, EncodingArg};
use crate::cmd::normals::{ImagesArg, MethodArg};
use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::photos::{self, PhotoFolder};
use refshare::capture::{manifest, Capture, ImageRole};
use refshare_photometry::Projection;
use std::path::PathBuf;

/// `refshare capture …`.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Write a capture directory with input/test roles (EXR radiance, PNG previews, capture.json).
    New(NewArgs),
}

/// Arguments of `refshare capture new`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input_choice").required(true).args(["k", "inputs"])))]
pub struct NewArgs {
    /// An existing capture to re-role: a DiLiGenT folder or a refshare capture directory.
    /// (With `--normals ps` its normals are replaced by photometric stereo's.)
    #[arg(long, conflicts_with_all = ["photos", "lights", "mask", "mirror_ball"])]
    pub from: Option<PathBuf>,
    /// A folder of photographs (with --lights or --mirror-ball, and --normals).
    #[arg(long, requires = "normals")]
    pub photos: Option<PathBuf>,
    /// The lights table of --photos: one row `file x y z [r g b]` per photo (rows naming other
    /// files, e.g. mirror-ball frames, pair with the photos by the numbers in the names).
    #[arg(long, conflicts_with = "mirror_ball")]
    pub lights: Option<PathBuf>,
    /// Calibrate the lights from this folder of mirror-ball photos, one per photo of --photos.
    #[arg(long)]
    pub mirror_ball: Option<PathBuf>,
    /// The mirror ball's mask (default: its folder's file named *mask*).
    #[arg(long, requires = "mirror_ball")]
    pub mirror_mask: Option<PathBuf>,
    /// Calibrate the lights' intensities from this folder of matte-ball photos.
    #[arg(long, requires = "mirror_ball")]
    pub matte_ball: Option<PathBuf>,
    /// The matte ball's mask (default: its folder's file named *mask*).
    #[arg(long, requires = "matte_ball")]
    pub matte_mask: Option<PathBuf>,
    /// The normal map of --photos (EXR, 16-bit PNG, .npy or .mat), or `ps`: photometric stereo.
    #[arg(long)]
    pub normals: Option<PathBuf>,
    /// With `--normals ps`: which photos shape the normals (inputs only, by default, so that test
    /// photos never shape the geometry).
    #[arg(long, value_enum, default_value = "inputs")]
    pub normals_from: crate::cmd::normals::ImagesArg,
    /// With `--normals ps`: the estimator; `auto` chooses between them by folds over the inputs
    /// (docs/method.md, "Choosing the normals").
    #[arg(long, value_enum, default_value = "auto")]
    pub normals_method: StereoChoiceArg,
    /// A folder of cross-polarized photos, one per photo of --photos (same view and light, the
    /// camera's polariser crossed with the light's: diffuse only), paired with them like the
    /// mirror-ball frames; the `dichromatic` kind then separates by the pairs
    /// (docs/capture-format.md, "Polarization pairs").
    #[arg(long, requires = "photos")]
    pub cross_polarized: Option<PathBuf>,
    /// The mask of --photos (default: the folder's file named *mask*; with a normal map, where
    /// the normals are non-zero).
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
    /// Refine the normals by the shared reflectance (docs/method.md, "Choosing the normals"):
    /// `auto` offers the refined normals to the folds as one more candidate, `on` refines
    /// whatever is chosen, `off` never refines (the default: on the eight DiLiGenT objects the
    /// folds chose a refinement once, where it lost; docs/RESULTS.md).
    #[arg(long, value_enum, default_value = "off")]
    pub refine_normals: RefineArg,
}

/// `capture new --normals-method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StereoChoiceArg {
    /// Robust or least squares, whichever predicts held-out inputs better.
    Auto,
    /// Shadows and highlights rejected per pixel.
    Robust,
    /// Least squares over every unclipped value.
    LeastSquares,
}

impl StereoChoiceArg {
    /// The estimator `read_source` starts from (`auto`: robust, which the folds may replace).
    fn settings(self) -> refshare_photometry::StereoSettings {
        let method = match self {
            StereoChoiceArg::LeastSquares => MethodArg::LeastSquares,
            _ => MethodArg::Robust,
        };
        method.settings()
    }
}

/// When `capture new` refines the normals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RefineArg {
    /// Where the folds over the inputs say it helps.
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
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
    let (mut capture, inputs, normals_note) = read_source(&args)?;
    for note in &capture.notes {
        util::warn(note);
    }
    for (i, im) in capture.images.iter_mut().enumerate() {
        im.role = if inputs.contains(&i) { ImageRole::Input } else { ImageRole::Test };
    }
    let normals_choice = choose_normals(&mut capture, &inputs, &args)?;
    // The names the written capture gives its images (its files are EXR).
    let names: Vec<String> =
        inputs.iter().map(|&i| manifest::exr_file_name(&capture.images[i].name)).collect();
    let provenance = serde_json::json!({
        "made_by": "refshare capture new",
        "from": capture.source.display().to_string(),
        "inputs": names,
        "seed": args.seed,
        "lights": lights_note(&args),
        "normals": normals_note,
        "normals_choice": normals_choice,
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

/// Choose the capture's normals by folds over the inputs where `--normals-method auto` or
/// `--refine-normals` offer more than one candidate (refshare::normals); what was done, for the
/// provenance.
fn choose_normals(capture: &mut Capture, inputs: &[usize], args: &NewArgs) -> Result<Vec<String>> {
    use refshare::normals::{self, NormalsCandidate};
    let ps = args.normals.as_deref().is_some_and(|p| p.as_os_str() == "ps");
    let starts = match (ps, args.normals_method) {
        (false, _) => vec![NormalsCandidate::given()],
        (true, StereoChoiceArg::Auto) => NormalsCandidate::stereo_defaults(),
        (true, method) => vec![NormalsCandidate::stereo(method.settings().method)],
    };
    let mut candidates = match args.refine_normals {
        RefineArg::Off => starts,
        RefineArg::On => starts.into_iter().map(NormalsCandidate::refined).collect(),
        RefineArg::Auto => {
            let refined = starts[0].clone().refined();
            starts.into_iter().chain([refined]).collect()
        }
    };
    let mut images = inputs.to_vec();
    let mut lines = Vec::new();
    if ps && args.normals_from == ImagesArg::All {
        images = (0..capture.images.len()).collect();
    }
    if images.len() > inputs.len() && candidates.len() > 1 {
        // The test photos shaped the normals: folds over the inputs cannot judge them.
        candidates.truncate(1);
        let line = format!(
            "--normals-from all: no choice by folds (test photos shaped the normals); {}",
            candidates[0].label()
        );
        println!("{line}");
        lines.push(line);
    }
    if candidates.len() == 1 && candidates[0].refine.is_none() {
        return Ok(lines); // read_source made these normals already
    }
    let bar = util::Progress::new(0, "choosing normals");
    let choice = normals::choose_normals(
        capture,
        &images,
        &candidates,
        &normals::scoring_fit(args.seed),
        &mut crate::cmd::fit::on_fit_progress(&bar),
    )?;
    bar.finish();
    for line in choice.lines() {
        println!("{line}");
        lines.push(line);
    }
    capture.geometry.normal = choice.normal;
    Ok(lines)
}

/// The inputs `--k`/`--inputs` choose.
fn choose_inputs(capture: &Capture, args: &NewArgs) -> Result<Vec<usize>> {
    match (&args.inputs, args.k) {
        (Some(names), _) => Ok(refshare::policy::images_by_name(capture, names, "inputs")?),
        (None, Some(k)) => {
            let all: Vec<usize> = (0..capture.images.len()).collect();
            if k == 0 || k >= all.len() {
                bail!("--k: {k} must be in 1..{} (some images must stay for testing)", all.len());
            }
            Ok(refshare::capture::spread_lights(capture, &all, k, args.seed))
        }
        (None, None) => bail!("choose the inputs: --k K (spread-out lights) or --inputs NAME,NAME,…"),
    }
}

/// The capture, its inputs, and where its normals came from.
fn read_source(args: &NewArgs) -> Result<(Capture, Vec<usize>, String)> {
    if let Some(dir) = &args.from {
        let capture = util::load_capture(dir)?;
        let inputs = choose_inputs(&capture, args)?;
        return match args.normals.as_deref().map(|p| p.as_os_str() == "ps") {
            None => Ok((capture, inputs, "the source capture's".into())),
            Some(false) => {
                bail!("--normals: with --from, only `ps` (photometric stereo) replaces the capture's normals")
            }
            Some(true) => {
                let used = match args.normals_from {
                    ImagesArg::Inputs => inputs.clone(),
                    ImagesArg::All => (0..capture.images.len()).collect(),
                };
                let settings = args.normals_method.settings();
                let (capture, result) =
                    refshare_photometry::own_photos::with_stereo_normals(capture, &used, &settings)?;
                let note = stereo_note(args, &capture, used.len(), result.unsolved);
                println!("normals: {note}");
                Ok((capture, inputs, note))
            }
        };
    }
    let Some(dir) = &args.photos else {
        bail!("say where the images are: --from DIR (DiLiGenT or capture) or --photos DIR (--lights FILE | --mirror-ball DIR) --normals FILE|ps");
    };
    let (rows, table) = lights_rows(args)?;
    let normals = args.normals.clone().unwrap_or_default();
    if normals.as_os_str() != "ps" {
        let folder = PhotoFolder {
            dir: dir.clone(),
            lights: table,
            normals: normals.clone(),
            mask: refshare::capture::pairing::find_mask(dir, args.mask.as_deref())?,
            encoding: args.encoding.into(),
        };
        let mut capture = photos::read_with_lights(&folder, &rows)?;
        let size = (capture.width(), capture.height());
        add_cross_polarized(&mut capture.images, &rows, size, args)?;
        let inputs = choose_inputs(&capture, args)?;
        return Ok((capture, inputs, normals.display().to_string()));
    }
    let mut listed =
        photos::read_listed_photos(dir, &rows, &table, args.encoding.into(), Some(args.mask.as_deref()))?;
    add_cross_polarized(&mut listed.images, &rows, listed.size, args)?;
    let names: Vec<String> = listed.images.iter().map(|im| im.name.clone()).collect();
    let row_names: Vec<String> = listed.pairs.iter().map(|(r, _)| r.clone()).collect();
    let order: Vec<usize> = (0..names.len()).collect();
    crate::cmd::calibrate::print_pairing(&names, &row_names, &order, listed.paired_by, "photos", "lights");
    let Some(mask_path) = refshare::capture::pairing::find_mask(dir, args.mask.as_deref())? else {
        bail!("--normals ps: {} has no mask (a file named *mask*): pass --mask FILE", dir.display());
    };
    let first = listed.images[0].path.clone();
    let mask = photos::read_mask_sized(&mask_path, listed.size, &first)?;
    let method = args.normals_method;
    let from = args.normals_from;
    let (capture, inputs, result) = refshare_photometry::own_photos::stereo_capture(
        dir,
        listed.images,
        listed.size,
        mask,
        |c| {
            let inputs =
                choose_inputs(c, args).map_err(|e| refshare::Error::invalid("inputs", e.to_string()))?;
            Ok(match from {
                ImagesArg::Inputs => inputs,
                ImagesArg::All => (0..c.images.len()).collect(),
            })
        },
        &method.settings(),
    )?;
    let inputs = match from {
        ImagesArg::Inputs => inputs,
        ImagesArg::All => choose_inputs(&capture, args)?,
    };
    let used = if from == ImagesArg::Inputs { inputs.len() } else { capture.images.len() };
    let note = stereo_note(args, &capture, used, result.unsolved);
    println!("normals: {note}");
    Ok((capture, inputs, note))
}

/// With --cross-polarized: each photo's cross-polarized exposure (`images` in the order of
/// `rows`), the pairing printed as the lights' is.
fn add_cross_polarized(
    images: &mut [refshare::capture::CaptureImage],
    rows: &[photos::LightRow],
    size: (usize, usize),
    args: &NewArgs,
) -> Result<()> {
    let Some(dir) = &args.cross_polarized else { return Ok(()) };
    let paired = photos::add_cross_polarized(images, rows, size, dir, args.encoding.into())?;
    let names: Vec<String> = images.iter().map(|im| im.name.clone()).collect();
    crate::cmd::calibrate::print_pairing(
        &names,
        &paired.names,
        &paired.pairs,
        paired.paired_by,
        "photos",
        "cross-polarized photos",
    );
    println!("cross-polarized: {} photos from {}", images.len(), dir.display());
    Ok(())
}

/// The lights table's rows (from --lights, or calibrated from the balls) and what to name as
/// their source.
fn lights_rows(args: &NewArgs) -> Result<(Vec<photos::LightRow>, PathBuf)> {
    if let Some(table) = &args.lights {
        return Ok((photos::read_lights_table(table)?, table.clone()));
    }
    let Some(mirror) = &args.mirror_ball else {
        bail!("--photos needs its lights: --lights TABLE or --mirror-ball DIR [--matte-ball DIR]");
    };
    let camera = CameraArgs { encoding: args.encoding, focal: None, principal: None };
    let ball = read_ball(mirror, args.mirror_mask.as_deref(), &camera, "--mirror-ball", "--mirror-mask")?;
    let matte = match &args.matte_ball {
        Some(dir) => {
            Some(read_ball(dir, args.matte_mask.as_deref(), &camera, "--matte-ball", "--matte-mask")?)
        }
        None => None,
    };
    let rows =
        refshare_photometry::own_photos::lights_from_balls(&ball, matte.as_ref(), Projection::Orthographic)?;
    for r in &rows {
        let (d, i) = (r.direction, r.intensity);
        println!(
            "light {:<18} {:>8.5} {:>8.5} {:>8.5}   intensity {:.4} {:.4} {:.4}",
            r.file, d.x, d.y, d.z, i[0], i[1], i[2]
        );
    }
    if matte.is_none() {
        util::warn("no --matte-ball: every light's intensity is taken as 1");
    }
    Ok((rows, mirror.clone()))
}

fn stereo_note(args: &NewArgs, capture: &Capture, used: usize, unsolved: usize) -> String {
    let pixels = capture.geometry.mask_count();
    let cross = capture.images.iter().any(|im| im.cross_polarized.is_some());
    format!(
        "photometric stereo ({:?}{}) from {used} {} ({:?}): {pixels} pixels, {unsolved} without a normal",
        args.normals_method.settings().method,
        if args.normals_method == StereoChoiceArg::Auto {
            ", the folds may choose otherwise below"
        } else {
            ""
        },
        if cross { "cross-polarized exposures (diffuse only)" } else { "photos" },
        args.normals_from
    )
}

fn lights_note(args: &NewArgs) -> serde_json::Value {
    match (&args.lights, &args.mirror_ball) {
        (Some(t), _) => serde_json::json!({ "table": t.display().to_string() }),
        (None, Some(m)) => serde_json::json!({
            "mirror_ball": m.display().to_string(),
            "matte_ball": args.matte_ball.as_ref().map(|d| d.display().to_string()),
        }),
        _ => serde_json::Value::Null,
    }
}
