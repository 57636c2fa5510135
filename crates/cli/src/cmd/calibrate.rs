//! `refshare calibrate lights|intensities`: a lights table from photos of a mirror ball, then
//! relative intensities from photos of a matte ball under the same lights.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::pairing::{pair, PairedBy};
use refshare::capture::photos::{read_lights_table, LightRow};
use refshare::capture::Encoding;
use refshare_core::Vec3;
use refshare_photometry::calibrate::{calibrate_intensities, calibrate_lights, SphereFrames};
use refshare_photometry::own_photos::write_lights_table;
use refshare_photometry::Projection;
use std::path::{Path, PathBuf};

/// `refshare calibrate …`.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Light directions from photos of a mirror ball (one light per photo): a lights table.
    Lights(LightsArgs),
    /// Relative light intensities (per channel) from photos of a matte ball, into a lights table.
    Intensities(IntensitiesArgs),
}

/// How the photos were taken.
#[derive(clap::Args, Debug, Clone)]
pub struct CameraArgs {
    /// How the photos' code values map to radiance: say `srgb` for camera JPEG/PNG output. Use the
    /// same as `capture new` will.
    #[arg(long, value_enum, default_value = "linear")]
    pub encoding: EncodingArg,
    /// A perspective camera's focal length in pixels (default: orthographic along −z).
    #[arg(long)]
    pub focal: Option<f64>,
    /// A perspective camera's principal point `COLUMN,ROW` in pixels (default: the image centre).
    #[arg(long, requires = "focal")]
    pub principal: Option<String>,
}

/// Arguments of `refshare calibrate lights`.
#[derive(clap::Args, Debug)]
pub struct LightsArgs {
    /// The folder of mirror-ball photos (PNG, JPEG, TIFF, TGA, EXR; files named *mask* are not photos).
    #[arg(long)]
    pub mirror_ball: PathBuf,
    /// The ball's mask (default: the folder's file named *mask*).
    #[arg(long)]
    pub mask: Option<PathBuf>,
    #[command(flatten)]
    pub camera: CameraArgs,
    /// A lights table to compare with: rows `file x y z [r g b]`, or a count then `x y z` rows.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// The lights table to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `refshare calibrate intensities`.
#[derive(clap::Args, Debug)]
pub struct IntensitiesArgs {
    /// The folder of matte-ball photos, one per light of --lights.
    #[arg(long)]
    pub matte_ball: PathBuf,
    /// The lights table (from `calibrate lights`).
    #[arg(long)]
    pub lights: PathBuf,
    /// The ball's mask (default: the folder's file named *mask*).
    #[arg(long)]
    pub mask: Option<PathBuf>,
    #[command(flatten)]
    pub camera: CameraArgs,
    /// The lights table to write (may be --lights itself, with --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Run `refshare calibrate …`.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Lights(a) => lights(a),
        Command::Intensities(a) => intensities(a),
    }
}

fn lights(args: LightsArgs) -> Result<()> {
    util::check_output_file(&args.out, args.force, "--out")?;
    let ball = read_ball(&args.mirror_ball, args.mask.as_deref(), &args.camera, "--mirror-ball", "--mask")?;
    let projection = projection(&args.camera, &ball)?;
    let lights = calibrate_lights(&ball, projection)?;
    let reference = match &args.reference {
        Some(path) => Some(reference_directions(path, &ball.names())?),
        None => None,
    };
    println!(
        "{:<20} {:>9} {:>9} {:>9}  {:>16}{}",
        "photo",
        "x",
        "y",
        "z",
        "highlight (px)",
        if reference.is_some() { "  error vs reference" } else { "" }
    );
    let mut errors = Vec::new();
    for (i, l) in lights.iter().enumerate() {
        let d = l.direction;
        let h = &l.highlight;
        let mut line = format!(
            "{:<20} {:>9.5} {:>9.5} {:>9.5}  {:>7.2},{:>7.2}{}",
            l.file,
            d.x,
            d.y,
            d.z,
            h.x,
            h.y,
            if h.clipped { " clipped" } else { "        " }
        );
        if let Some(r) = &reference {
            let e = d.dot(r[i]).clamp(-1.0, 1.0).acos().to_degrees();
            errors.push(e);
            line.push_str(&format!("  {e:>6.2}°"));
        }
        println!("{line}");
    }
    if !errors.is_empty() {
        errors.sort_by(f64::total_cmp);
        println!(
            "against {}: median {:.2}°, max {:.2}°",
            args.reference.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
            errors[errors.len() / 2],
            errors[errors.len() - 1]
        );
    }
    let rows: Vec<LightRow> = lights
        .iter()
        .map(|l| LightRow { file: l.file.clone(), direction: l.direction, intensity: [1.0; 3] })
        .collect();
    let header = format!(
        "refshare calibrate lights --mirror-ball {} (ball centre {:.2},{:.2}, radius {:.2} px; {})",
        args.mirror_ball.display(),
        ball.disc.cx,
        ball.disc.cy,
        ball.disc.r,
        describe(projection)
    );
    write_lights_table(&args.out, &rows, &header)?;
    println!(
        "wrote {} ({} lights; intensities 1 until `refshare calibrate intensities`)",
        args.out.display(),
        rows.len()
    );
    Ok(())
}

fn intensities(args: IntensitiesArgs) -> Result<()> {
    if args.out != args.lights {
        util::check_output_file(&args.out, args.force, "--out")?;
    } else if !args.force {
        bail!("--out: {} is --lights; pass --force to replace it", args.out.display());
    }
    let mut rows = read_lights_table(&args.lights)?;
    let ball = read_ball(&args.matte_ball, args.mask.as_deref(), &args.camera, "--matte-ball", "--mask")?;
    let names: Vec<String> =
        rows.iter().map(|r| refshare::capture::pairing::file_name(Path::new(&r.file))).collect();
    let (pairs, by) = pair(&ball.names(), &names, &args.lights.display().to_string())?;
    print_pairing(&ball.names(), &names, &pairs, by, "matte ball", "lights table");
    let directions: Vec<Vec3> = pairs.iter().map(|&j| rows[j].direction).collect();
    let projection = projection(&args.camera, &ball)?;
    let fits = calibrate_intensities(&ball, &directions, projection)?;
    println!("{:<20} {:>8} {:>8} {:>8} {:>8} {:>10}", "light", "r", "g", "b", "pixels", "rel. RMS");
    for (fit, &j) in fits.iter().zip(&pairs) {
        rows[j].intensity = fit.intensity.map(|c| c as f32);
        let i = fit.intensity;
        println!(
            "{:<20} {:>8.4} {:>8.4} {:>8.4} {:>8} {:>9.2} %",
            rows[j].file,
            i[0],
            i[1],
            i[2],
            fit.pixels,
            100.0 * fit.relative_rms
        );
    }
    let header = format!(
        "refshare calibrate intensities --matte-ball {} --lights {} (relative: mean 1 per channel; the ball taken as neutral grey)",
        args.matte_ball.display(),
        args.lights.display()
    );
    write_lights_table(&args.out, &rows, &header)?;
    println!("wrote {} ({} lights)", args.out.display(), rows.len());
    Ok(())
}

/// Read a calibration ball's folder (given by `flag`, its mask by `mask_flag`), saying how its
/// photos are read.
pub fn read_ball(
    dir: &Path,
    mask: Option<&Path>,
    camera: &CameraArgs,
    flag: &str,
    mask_flag: &str,
) -> Result<SphereFrames> {
    let ball = SphereFrames::read(dir, mask, camera.encoding.into()).map_err(|e| match e {
        // The library names its `mask` setting; this command sets it with `mask_flag`.
        refshare::Error::Invalid { what, problem } if what == "mask" => {
            anyhow::anyhow!("{mask_flag}: {problem}")
        }
        e => anyhow::Error::from(e).context(format!("{flag}: {}", dir.display())),
    })?;
    eprintln!(
        "{flag}: {} photos read as {}, mask {}: disc centre {:.2},{:.2}, radius {:.2} px",
        ball.frames.len(),
        match camera.encoding {
            EncodingArg::Linear => "linear (--encoding)",
            EncodingArg::Srgb => "sRGB (--encoding)",
        },
        ball.mask.display(),
        ball.disc.cx,
        ball.disc.cy,
        ball.disc.r
    );
    Ok(ball)
}

/// The camera of `args`, the principal point defaulting to the centre of `ball`'s photos.
pub fn projection(args: &CameraArgs, ball: &SphereFrames) -> Result<Projection> {
    let Some(focal) = args.focal else { return Ok(Projection::Orthographic) };
    if !(focal.is_finite() && focal > 0.0) {
        bail!("--focal: {focal} must be a positive number of pixels");
    }
    let principal = match &args.principal {
        Some(text) => {
            let v: Vec<f64> = text
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .ok()
                .filter(|v: &Vec<f64>| v.len() == 2 && v.iter().all(|x| x.is_finite()))
                .with_context(|| format!("--principal: expected COLUMN,ROW in pixels, found {text:?}"))?;
            (v[0], v[1])
        }
        None => {
            let img = &ball.frames[0].1;
            (img.width as f64 / 2.0, img.height as f64 / 2.0)
        }
    };
    Ok(Projection::Perspective { focal, principal })
}

fn describe(p: Projection) -> String {
    match p {
        Projection::Orthographic => "orthographic".into(),
        Projection::Perspective { focal, principal } => {
            format!("perspective, focal {focal} px, principal point {},{}", principal.0, principal.1)
        }
    }
}

/// Print how two lists of photos were paired.
pub fn print_pairing(a: &[String], b: &[String], pairs: &[usize], by: PairedBy, a_what: &str, b_what: &str) {
    if by == PairedBy::Name {
        return;
    }
    let how = if by == PairedBy::Number { "by the numbers in their names" } else { "by sorted order" };
    let shown: Vec<String> = a.iter().zip(pairs).map(|(x, &j)| format!("{x} ↔ {}", b[j])).collect();
    eprintln!("paired {a_what} with {b_what} {how}: {}", shown.join(", "));
}

/// Directions of a reference table for the frames `names`: a lights table (rows paired by name
/// or number), or a count followed by `x y z` rows (paired by order).
fn reference_directions(path: &Path, names: &[String]) -> Result<Vec<Vec3>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--reference: cannot read {}", path.display()))?;
    let lines: Vec<&str> =
        text.lines().map(|l| l.split('#').next().unwrap_or("").trim()).filter(|l| !l.is_empty()).collect();
    if let Some(count) = lines.first().and_then(|l| l.parse::<usize>().ok()) {
        let mut dirs = Vec::new();
        for (i, line) in lines[1..].iter().enumerate() {
            let v: Vec<f64> = line.split_whitespace().filter_map(|s| s.parse().ok()).collect();
            let d = (v.len() == 3).then(|| Vec3::new(v[0], v[1], v[2])).and_then(|d| d.try_normalize());
            dirs.push(d.with_context(|| {
                format!("--reference: {} row {}: expected `x y z`", path.display(), i + 1)
            })?);
        }
        if dirs.len() != count || count != names.len() {
            bail!(
                "--reference: {} lists {} directions (header says {count}) for {} photos",
                path.display(),
                dirs.len(),
                names.len()
            );
        }
        return Ok(dirs);
    }
    let rows = read_lights_table(path)?;
    let row_names: Vec<String> =
        rows.iter().map(|r| refshare::capture::pairing::file_name(Path::new(&r.file))).collect();
    let (pairs, _) = pair(names, &row_names, &path.display().to_string())?;
    Ok(pairs.iter().map(|&j| rows[j].direction).collect())
}

/// Code values of the photos.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EncodingArg {
    /// Linear (raw-developed, 16-bit scientific photographs).
    Linear,
    /// sRGB-encoded (typical 8-bit camera JPEG/PNG output).
    Srgb,
}

impl From<EncodingArg> for Encoding {
    fn from(e: EncodingArg) -> Encoding {
        match e {
            EncodingArg::Linear => Encoding::Linear,
            EncodingArg::Srgb => Encoding::Srgb,
        }
    }
}
