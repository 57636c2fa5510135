//! Helpers shared by the subcommands: loading captures, choosing images by name or rule, parsing
//! vectors, refusing to overwrite, writing images, progress bars, formatting.

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use refshare::capture::Capture;
use refshare_core::Vec3;
use std::io::IsTerminal;
use std::path::Path;

/// Load a capture directory (refshare manifest or DiLiGenT layout), with the path in the error;
/// the reader's notes are printed as warnings.
pub fn load_capture(dir: &Path) -> Result<Capture> {
    let capture = refshare::capture::load_capture(dir).context("cannot load capture")?;
    capture.notes.iter().for_each(|note| warn(note));
    Ok(capture)
}

/// Load a capture directory's geometry, camera and lights without its images; the reader's notes
/// are printed as warnings.
pub fn load_capture_geometry(dir: &Path) -> Result<refshare::capture::CaptureGeometry> {
    let scene = refshare::capture::load_capture_geometry(dir).context("cannot load capture")?;
    scene.notes.iter().for_each(|note| warn(note));
    Ok(scene)
}

/// Parse `X,Y,Z` into a vector.
pub fn parse_vec3(flag: &str, text: &str) -> Result<Vec3> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("{flag}: `{text}` is not three comma-separated numbers X,Y,Z");
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p.parse::<f64>().with_context(|| format!("{flag}: `{p}` in `{text}` is not a number"))?;
        if !o.is_finite() {
            bail!("{flag}: `{text}` has a non-finite component");
        }
    }
    Ok(Vec3::from_array(v))
}

/// Parse `X,Y,Z` into a unit direction (normalized; zero vectors are an error).
pub fn parse_direction(flag: &str, text: &str) -> Result<Vec3> {
    parse_vec3(flag, text)?.try_normalize().with_context(|| format!("{flag}: `{text}` is the zero vector"))
}

/// Parse a light of `intensity`: `point:X,Y,Z` (a point light there), `dir:X,Y,Z` or `X,Y,Z` (a
/// directional light towards that direction, normalized) — the syntax the viewer pages share.
pub fn parse_light(flag: &str, text: &str, intensity: [f32; 3]) -> Result<refshare::capture::Light> {
    use refshare::capture::Light;
    Ok(match text.strip_prefix("point:") {
        Some(p) => parse_point_light(flag, p, intensity)?,
        None => {
            Light::directional(parse_direction(flag, text.strip_prefix("dir:").unwrap_or(text))?, intensity)
        }
    })
}

/// Parse a point light of `intensity` at `X,Y,Z` (world units).
pub fn parse_point_light(flag: &str, text: &str, intensity: [f32; 3]) -> Result<refshare::capture::Light> {
    let position = parse_vec3(flag, text)?;
    Ok(refshare::capture::Light { kind: refshare::capture::LightKind::Point { position }, intensity })
}

/// Refuse to replace an existing file unless `force`; check that its folder exists.
pub fn check_output_file(path: &Path, force: bool, flag: &str) -> Result<()> {
    if path.is_dir() {
        bail!("{flag}: {} is a directory, expected a file path", path.display());
    }
    if path.exists() && !force {
        bail!("{flag}: {} already exists (pass --force to replace it)", path.display());
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !parent.is_dir() {
            bail!("{flag}: folder {} does not exist", parent.display());
        }
    }
    Ok(())
}

/// Write a radiance image as EXR (f32) and as an 8-bit sRGB PNG preview at `exposure`: the
/// requested path gets its own format, the other one goes next to it with the other extension.
/// Returns the two paths written (EXR, PNG).
pub fn write_image_pair(
    out: &Path,
    width: usize,
    height: usize,
    pixels: &[[f32; 3]],
    exposure: f32,
) -> Result<(std::path::PathBuf, std::path::PathBuf)> {
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (exr, png) = match ext.as_deref() {
        Some("exr") => (out.to_path_buf(), out.with_extension("png")),
        Some("png") => (out.with_extension("exr"), out.to_path_buf()),
        _ => bail!("--out: {} must end in .exr or .png", out.display()),
    };
    refshare::capture::image_io::write_exr(&exr, width, height, pixels)?;
    refshare::capture::image_io::write_png_preview(&png, width, height, pixels, exposure)?;
    Ok((exr, png))
}

/// Progress on stderr: a bar on a terminal; otherwise (logs, pipes, CI) one line per stage.
pub struct Progress {
    bar: ProgressBar,
    prefix: String,
    lines: bool,
}

impl Progress {
    /// Progress over `len` steps of the job called `what`.
    pub fn new(len: u64, what: &str) -> Progress {
        let lines = !std::io::stderr().is_terminal();
        let bar = if lines { ProgressBar::hidden() } else { ProgressBar::new(len) };
        let style = ProgressStyle::with_template("{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_prefix(what.to_string());
        Progress { bar, prefix: what.to_string(), lines }
    }

    /// A new stage: the bar's message, or a line of its own.
    pub fn stage(&self, message: &str) {
        if self.lines {
            eprintln!("[{}] {message}", self.prefix);
        }
        self.bar.set_message(message.to_string());
    }

    /// Detail within a stage (the bar's message only: too frequent for lines).
    pub fn detail(&self, message: String) {
        self.bar.set_message(message);
    }

    /// Steps done.
    pub fn set_position(&self, done: u64) {
        self.bar.set_position(done);
    }

    /// Steps in all.
    pub fn set_length(&self, len: u64) {
        self.bar.set_length(len);
    }

    /// One more step done.
    pub fn inc(&self) {
        self.bar.inc(1);
    }

    /// Clear the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Warn when a model is used with a capture other than the one it was fitted to: of another
/// size (its per-pixel maps would be stretched over the new pixels), or another directory.
pub fn warn_if_other_capture(file: &refshare::model_file::ModelFile, size: (usize, usize), dir: &Path) {
    let p = &file.provenance;
    if let Some([w, h]) = p.capture_size {
        if (w, h) != size {
            warn(&format!(
                "the model was fitted on a {w}x{h} capture ({}); {} is {}x{}: its per-point maps do not \
                 match these pixels",
                p.capture,
                dir.display(),
                size.0,
                size.1
            ));
            return;
        }
    }
    // Only when both paths exist from here: the recorded one may be relative to another folder.
    let differ = match (Path::new(&p.capture).canonicalize(), dir.canonicalize()) {
        (Ok(a), Ok(b)) => a != b,
        _ => false,
    };
    if !p.capture.is_empty() && differ {
        warn(&format!("the model was fitted on capture {}, not {}", p.capture, dir.display()));
    }
}

/// Warn when `light` (given on the command line, `flag`) is far weaker than the capture's own
/// lights of its type: an image rendered under it looks black at the capture's exposure (S3's
/// point lights have intensity 25, `--light`'s default 1).
pub fn warn_if_weak_light<'a>(
    light: &refshare::capture::Light,
    own: impl Iterator<Item = &'a refshare::capture::Light>,
    flag: &str,
) {
    let same_type =
        |l: &refshare::capture::Light| std::mem::discriminant(&l.kind) == std::mem::discriminant(&light.kind);
    let mut levels: Vec<f32> =
        own.filter(|l| same_type(l)).map(|l| l.intensity.iter().fold(0.0f32, |a, &b| a.max(b))).collect();
    if levels.is_empty() {
        return;
    }
    levels.sort_by(f32::total_cmp);
    let typical = levels[levels.len() / 2];
    let this = light.intensity.iter().fold(0.0f32, |a, &b| a.max(b));
    if this < 0.1 * typical {
        warn(&format!(
            "{flag}: intensity {this} is {:.0}× weaker than the capture's own lights (median {typical}): the image will look dark; pass --intensity {typical}",
            typical / this.max(f32::MIN_POSITIVE)
        ));
    }
}

/// The command-line flag of a settings field: `m_xy` → `--m-xy` (the library names settings by
/// their field; flags are this front end's vocabulary).
pub fn flag_of(field: &str) -> String {
    format!("--{}", field.replace('_', "-"))
}

/// `warning: …` on stderr: something a user should know that does not stop the command.
pub fn warn(message: &str) {
    eprintln!("warning: {message}");
}

/// `0.0471` → `0.0471 (4.71 %)`.
pub fn fraction_and_percent(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4} ({:.2} %)", 100.0 * v)
    } else {
        format!("{v}")
    }
}

/// PSNR for display (`inf` for a perfect prediction).
pub fn db(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2} dB")
    } else {
        "inf dB".into()
    }
}

pub use refshare::limits::human_bytes;

/// This process's peak resident memory so far (Linux `VmHWM`), or `None` where unavailable.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.trim_start_matches("VmHWM:").trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib * 1024)
}
