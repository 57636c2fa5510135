//! `refshare eval`: render a model under the lights of a capture's test images and print the
//! relative RMS radiance error (docs/protocol.md), PSNR and a per-image table; error maps on request.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::Capture;
use refshare::eval::{self, EvalReport};
use refshare::model_file::ModelFile;
use refshare::registry;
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
    /// grid (`grid.png`: true / predicted / error for up to 4 images) into this folder.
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
pub fn write_error_maps(
    dir: &Path,
    capture: &Capture,
    images: &[usize],
    predicted: &[Vec<[f32; 3]>],
    exposure: f32,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("--error-maps: cannot create {}", dir.display()))?;
    let (w, h) = (capture.width(), capture.height());
    let valids: Vec<Vec<bool>> = images.iter().map(|&i| eval::valid_pixels(capture, i).0).collect();
    let errors: Vec<Vec<f32>> = images
        .iter()
        .zip(predicted)
        .zip(&valids)
        .map(|((&i, p), v)| colormap::error_magnitude(p, &capture.images[i].pixels, v))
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
                &predicted[r],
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

/// Run `refshare eval`.
pub fn run(args: Args) -> Result<()> {
    if super::multiview::is_multiview(&args.capture) {
        return run_multiview(&args);
    }
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let capture = util::load_capture(&args.capture)?;
    let choice = refshare::policy::ImageChoice::parse(&args.images);
    let images = refshare::policy::choose_images(&capture, &choice, &file.provenance.inputs)?;
    util::warn_if_other_capture(&file, (capture.width(), capture.height()), &args.capture);
    let inputs_named: Vec<&str> = images
        .iter()
        .map(|&i| capture.images[i].name.as_str())
        .filter(|n| file.provenance.inputs.iter().any(|m| m == n))
        .collect();
    if !inputs_named.is_empty() {
        util::warn(&format!(
            "--images includes {} of the model's own inputs ({}): their error is how well the fit \
             reproduces its data, not a prediction",
            inputs_named.len(),
            inputs_named.join(", ")
        ));
    }
    let bar = util::Progress::new(images.len() as u64, "rendering");
    bar.stage(&format!("{} images", images.len()));
    let heights = eval::shadows_for(model.as_ref(), &capture)?;
    let mut predicted = Vec::with_capacity(images.len());
    for &i in &images {
        predicted.extend(eval::predict_with(model.as_ref(), &capture, &[i], heights.as_ref())?);
        bar.inc();
    }
    bar.finish();
    let report = eval::score(&capture, &images, &predicted)?;
    if args.json {
        let doc = serde_json::json!({
            "model": args.model.display().to_string(),
            "kind": file.kind,
            "capture": args.capture.display().to_string(),
            "inputs": file.provenance.inputs,
            "report": report,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("{} on {} ({} images)", model.name(), args.capture.display(), images.len());
        print!("{}", report_text(&report));
    }
    if let Some(dir) = &args.error_maps {
        let written = write_error_maps(
            dir,
            &capture,
            &images,
            &predicted,
            args.exposure.unwrap_or_else(|| capture.preview_exposure()),
        )?;
        eprintln!("wrote {} error map(s) and grid.png into {}", written.len() - 1, dir.display());
    }
    Ok(())
}

/// `refshare eval` on a multi-view capture: every image predicted at its view with mesh cast
/// shadows; the table, a line per view, and the pooled error.
fn run_multiview(args: &Args) -> Result<()> {
    if args.error_maps.is_some() {
        bail!("--error-maps: not available for multi-view captures yet");
    }
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let mv = super::multiview::load(&args.capture)?;
    let images = super::multiview::select(&mv, &args.images, &file.provenance.inputs)?;
    let input_views: std::collections::BTreeSet<String> = file
        .provenance
        .inputs
        .iter()
        .filter_map(|n| mv.find_image(n).map(|(v, _)| mv.views[v].name.clone()))
        .collect();
    let bar = util::Progress::new(images.len() as u64, "rendering");
    let report = refshare::multiview::evaluate(model.as_ref(), &mv, &images)?;
    bar.finish();
    let mut per_view = Vec::new();
    for (v, view) in mv.views.iter().enumerate() {
        let mine: Vec<(usize, usize)> = images.iter().copied().filter(|&(w, _)| w == v).collect();
        if !mine.is_empty() {
            let r = refshare::multiview::evaluate(model.as_ref(), &mv, &mine)?;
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
    print!("{}", report_text(&report));
    for (name, seen, k, e) in &per_view {
        println!("view {name} ({seen}, {k} images): relative RMS {}", util::fraction_and_percent(*e));
    }
    Ok(())
}
