//! `refshare eval`: render a model under the lights of a capture's test images and print the
//! relative RMS radiance error (docs/protocol.md), PSNR and a per-image table; error maps on request.

use crate::util;
use anyhow::{Context, Result};
use refshare::capture::Capture;
use refshare::eval::{self, EvalReport};
use refshare::model_file::ModelFile;
use refshare::registry;
use refshare::scene::{ImageAt, Scene};
use refshare_lab::figures::{self, colormap};
use std::path::{Path, PathBuf};

/// Arguments of `refshare eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file written by `refshare fit`.
    #[arg(long)]
    pub model: PathBuf,
    /// Capture directory holding the true images.
    #[arg(long)]
    pub capture: PathBuf,
    /// `test` (marked test images, else every image that was not an input of the model), `all`,
    /// or image names, comma-separated.
    #[arg(long, default_value = "test")]
    pub images: String,
    /// Print the report as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write one error-map PNG per image (`<image>-error.png`, one shared scale) and a picture
    /// grid (`grid.png`: true / predicted / error for up to 4 images) into this folder; on a
    /// multi-view capture into one subfolder per view.
    #[arg(long = "error-maps")]
    pub error_maps: Option<PathBuf>,
    /// Exposure of the previews in the picture grid [default: the capture's preview exposure,
    /// the 99th percentile of the brightest channel over the mask maps to 1].
    #[arg(long)]
    pub exposure: Option<f32>,
}

/// The per-image table and the totals, as printed.
pub fn report_text(report: &EvalReport) -> String {
    let w = report.images.iter().map(|r| r.name.len()).max().unwrap_or(5).max(5);
    let mut out =
        format!("{:<w$}  {:>10}  {:>9}  {:>8}  {:>9}\n", "image", "rel. RMS", "PSNR", "pixels", "saturated");
    for r in &report.images {
        out += &format!(
            "{:<w$}  {:>10.5}  {:>9}  {:>8}  {:>9}\n",
            r.name,
            r.relative_rms,
            util::db(r.psnr),
            r.pixels,
            r.saturated
        );
    }
    out += &format!(
        "relative RMS error over {} image(s): {}, PSNR {} (peak {:.4})\n",
        report.images.len(),
        util::fraction_and_percent(report.relative_rms),
        util::db(report.psnr),
        report.peak
    );
    if report.saturated > 0 {
        out += &format!(
            "{} pixel(s) saturated in their test image were left out; with them: {}, PSNR {}\n",
            report.saturated,
            util::fraction_and_percent(report.relative_rms_with_saturated),
            util::db(report.psnr_with_saturated)
        );
    }
    out
}

/// What the error maps show, under the picture grid.
const ERROR_CAPTION: &str = "|error|: RMS over R, G, B of predicted - true, in the photo radiance units.\n\
     Log colour scale: 0 at the bottom of the bar, its top value and above saturate, its middle label is 1/100 of the top.\n\
     Black: outside the mask, or saturated in the photo (left out of the error).";

/// Write error maps (one shared scale, each with its colour bar) and a picture grid of up to 4
/// images into `dir`.
pub fn write_error_maps<P: AsRef<[[f32; 3]]>>(
    dir: &Path,
    capture: &Capture,
    images: &[usize],
    predicted: &[P],
    exposure: f32,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("--error-maps: cannot create {}", dir.display()))?;
    let (w, h) = (capture.width(), capture.height());
    let valids: Vec<Vec<bool>> = images.iter().map(|&i| eval::valid_pixels(capture, i).0).collect();
    let errors: Vec<Vec<f32>> = images
        .iter()
        .zip(predicted)
        .zip(&valids)
        .map(|((&i, p), v)| colormap::error_magnitude(p.as_ref(), &capture.images[i].pixels, v))
        .collect();
    let scale = colormap::error_scale(errors.iter().zip(&valids).map(|(e, v)| (e.as_slice(), v.as_slice())));
    let mut written = Vec::new();
    for ((&i, e), v) in images.iter().zip(&errors).zip(&valids) {
        let stem = Path::new(&capture.images[i].name).file_stem().map(|s| s.to_string_lossy().into_owned());
        let path = dir.join(format!("{}-error.png", stem.unwrap_or_else(|| format!("image-{i}"))));
        colormap::error_map_with_bar(e, v, w, h, scale).save_png(&path)?;
        written.push(path);
    }
    let rows: Vec<usize> = pick_spread(images.len(), 4);
    let comparisons: Vec<figures::Comparison<'_>> = rows
        .iter()
        .map(|&r| figures::Comparison {
            valid: Some(&valids[r]),
            ..figures::Comparison::new(
                capture.images[images[r]].name.clone(),
                &capture.images[images[r]].pixels,
                predicted[r].as_ref(),
            )
        })
        .collect();
    let grid = figures::comparison_grid(w, h, &capture.geometry.mask, &comparisons, exposure, ERROR_CAPTION)?;
    let path = dir.join("grid.png");
    grid.render()?.save_png(&path)?;
    written.push(path);
    Ok(written)
}

/// Up to `k` indices spread evenly over `0..n`.
pub fn pick_spread(n: usize, k: usize) -> Vec<usize> {
    let k = k.min(n);
    let mut out: Vec<usize> = (0..k).map(|j| j * n / k.max(1)).collect();
    out.dedup();
    out
}

/// Run `refshare eval`: one path for a capture of one view or many ([`Scene`]).
pub fn run(args: Args) -> Result<()> {
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let scene = super::multiview::load_scene(&args.capture)?;
    let choice = refshare::policy::ImageChoice::parse(&args.images);
    let images = scene.choose_images(&choice, &file.provenance.inputs)?;
    if let Scene::OneView(capture) = &scene {
        util::warn_if_other_capture(&file, (capture.width(), capture.height()), &args.capture);
    }
    warn_if_inputs_among(&scene, &images, &file.provenance.inputs);
    let bar = util::Progress::new(images.len() as u64, "rendering");
    bar.stage(&format!("{} images", images.len()));
    let predicted = scene.predict(model.as_ref(), &images, &mut || bar.inc())?;
    bar.finish();
    let report = scene.score(&images, &predicted)?;
    let shares = by_view(&scene, &images, &predicted);
    let several = scene.views().len() > 1;
    let per_view = per_view_scores(&scene, &shares, &file.provenance.inputs)?;
    if args.json {
        let mut doc = serde_json::json!({
            "model": args.model.display().to_string(),
            "kind": file.kind,
            "capture": args.capture.display().to_string(),
            "inputs": file.provenance.inputs,
            "report": report,
        });
        if several {
            let views: Vec<serde_json::Value> = per_view
                .iter()
                .map(|v| serde_json::json!({"view": v.name, "kind": v.seen, "images": v.images, "relative_rms": v.error}))
                .collect();
            doc["views"] = serde_json::Value::Array(views);
        }
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let views = if several { format!(", {} views", per_view.len()) } else { String::new() };
        println!("{} on {} ({} images{views})", model.name(), args.capture.display(), images.len());
        print!("{}", report_text(&report));
        if several {
            for v in &per_view {
                let error = util::fraction_and_percent(v.error);
                println!("view {} ({}, {} images): relative RMS {error}", v.name, v.seen, v.images);
            }
        }
    }
    if let Some(dir) = &args.error_maps {
        let written = write_scene_error_maps(dir, several, &shares, args.exposure)?;
        eprintln!("wrote {written} error map(s) and their picture grids into {}", dir.display());
    }
    Ok(())
}

/// Say when the images scored include the model's own inputs: their error is a fit, not a
/// prediction.
fn warn_if_inputs_among(scene: &Scene, images: &[ImageAt], inputs: &[String]) {
    let named: Vec<&str> = images
        .iter()
        .map(|&at| scene.capture(at).images[at.1].name.as_str())
        .filter(|n| inputs.iter().any(|m| m == n))
        .collect();
    if !named.is_empty() {
        util::warn(&format!(
            "--images includes {} of the model's own inputs ({}): their error is how well the fit \
             reproduces its data, not a prediction",
            named.len(),
            named.join(", ")
        ));
    }
}

/// The scored images of one view, with their predictions (borrowed from the whole evaluation).
struct ViewShare<'a> {
    name: &'a str,
    capture: &'a Capture,
    images: Vec<ImageAt>,
    predicted: Vec<&'a [[f32; 3]]>,
}

/// The scored images grouped by view, in view order; views without one are left out.
fn by_view<'a>(scene: &'a Scene, images: &[ImageAt], predicted: &'a [Vec<[f32; 3]>]) -> Vec<ViewShare<'a>> {
    let mut shares: Vec<ViewShare<'a>> = scene
        .views()
        .into_iter()
        .map(|(name, capture)| ViewShare { name, capture, images: Vec::new(), predicted: Vec::new() })
        .collect();
    for (&at, p) in images.iter().zip(predicted) {
        shares[at.0].images.push(at);
        shares[at.0].predicted.push(p);
    }
    shares.retain(|s| !s.images.is_empty());
    shares
}

/// One view's share of an evaluation, as printed.
struct ViewScore {
    name: String,
    /// "input view" (some of the model's inputs are its images) or "held-out view".
    seen: &'static str,
    images: usize,
    error: f64,
}

/// The score of each view that has scored images, from the predictions already made.
fn per_view_scores(scene: &Scene, shares: &[ViewShare<'_>], inputs: &[String]) -> Result<Vec<ViewScore>> {
    shares
        .iter()
        .map(|share| {
            let input_view = inputs.iter().any(|n| share.capture.find_image(n).is_some());
            Ok(ViewScore {
                name: share.name.to_string(),
                seen: if input_view { "input view" } else { "held-out view" },
                images: share.images.len(),
                error: scene.score(&share.images, &share.predicted)?.relative_rms,
            })
        })
        .collect()
}

/// [`write_error_maps`] for each view with scored images: into `dir` for a single view, into
/// `dir/VIEW/` for each of several. Returns the number of error maps written.
fn write_scene_error_maps(
    dir: &Path,
    several: bool,
    shares: &[ViewShare<'_>],
    exposure: Option<f32>,
) -> Result<usize> {
    let mut written = 0;
    for share in shares {
        let out = if several { dir.join(share.name) } else { dir.to_path_buf() };
        let exposure = exposure.unwrap_or_else(|| share.capture.preview_exposure());
        let indices: Vec<usize> = share.images.iter().map(|&(_, i)| i).collect();
        written += write_error_maps(&out, share.capture, &indices, &share.predicted, exposure)?.len() - 1;
    }
    Ok(written)
}
