//! `refshare demo`: the main job on the built-in default scene. Synthesize S2 (the spatially
//! varying hemisphere of docs/protocol.md) with 5 input and 40 test lights, fit the spatial
//! reflectance-sharing model from the 5 inputs, predict the 40 test images, print the error
//! (with homogeneous and Lambertian fits for comparison), and write the picture grid, the model
//! file and the capture into one folder.

use crate::util;
use anyhow::{Context, Result};
use refshare::capture::{Capture, ImageRole};
use refshare::eval;
use refshare::model_file::Provenance;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::synth::{self, SynthSpec};
use refshare_lab::figures;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `refshare demo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output folder (created; the demo's own files in it are replaced).
    #[arg(long, default_value = "refshare-demo")]
    pub out: PathBuf,
    /// Image side of the synthetic hemisphere.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    /// Centre budget of the spatial model.
    #[arg(long, default_value_t = 1000)]
    pub centres: usize,
    /// Seed of the scene's light spiral and of the fit.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Skip the homogeneous and Lambertian comparison fits.
    #[arg(long = "no-compare")]
    pub no_compare: bool,
}

/// Number of input lights the demo fits from (the paper's sparse regime).
pub const DEMO_INPUTS: usize = 5;
/// Number of held-out test lights.
pub const DEMO_TESTS: usize = 40;

/// A fitted model scored on the test images.
struct Scored {
    model: Box<dyn registry::SavedModel>,
    report: eval::EvalReport,
    predicted: Vec<Vec<[f32; 3]>>,
    fit_seconds: f64,
}

/// Fit `settings` to `inputs` and score the model on `tests`.
fn fit_and_score(
    capture: &Capture,
    inputs: &[usize],
    tests: &[usize],
    settings: &FitSettings,
) -> Result<Scored> {
    let start = Instant::now();
    let (model, _report) = super::fit::fit_with_progress(capture, inputs, settings)?;
    let fit_seconds = start.elapsed().as_secs_f64();
    let (report, predicted) = eval::evaluate_keeping(model.as_ref(), capture, tests)?;
    Ok(Scored { model, report, predicted, fit_seconds })
}

/// Run `refshare demo`.
pub fn run(args: Args) -> Result<()> {
    let start = Instant::now();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out: cannot create {}", args.out.display()))?;
    let spec = SynthSpec {
        size: args.size,
        input_lights: DEMO_INPUTS,
        test_lights: DEMO_TESTS,
        seed: args.seed,
        ..SynthSpec::s2()
    };
    println!(
        "refshare demo: scene S2 (spatially varying Cook-Torrance hemisphere), {0}x{0}, {DEMO_INPUTS} input lights, \
         {DEMO_TESTS} test lights",
        spec.size
    );
    let capture_dir = args.out.join("capture");
    let capture = write_scene(&spec, &capture_dir)?;
    let inputs = capture.with_role(ImageRole::Input);
    let tests = capture.with_role(ImageRole::Test);

    let settings = FitSettings::new(ModelKind::Spatial).seeded(args.seed).with("centres", args.centres);
    let Scored { model, report, predicted, fit_seconds } =
        fit_and_score(&capture, &inputs, &tests, &settings)?;
    let names: Vec<String> = inputs.iter().map(|&i| capture.images[i].name.clone()).collect();
    let provenance = Provenance::now(
        capture_dir.display().to_string(),
        names,
        registry::recorded_settings(&settings, model.as_ref())?,
        settings.seed,
    )
    .of_size(capture.width(), capture.height());
    let model_path = args.out.join("spatial.rsm");
    registry::save_model(model.as_ref(), &provenance, &model_path)?;

    println!("\n{:<28} {:>12} {:>10} {:>8}", "model", "rel. RMS", "PSNR", "fit (s)");
    let row = |name: &str, r: &eval::EvalReport, s: f64| {
        println!(
            "{name:<28} {:>12} {:>10} {s:>8.2}",
            format!("{:.2} %", 100.0 * r.relative_rms),
            util::db(r.psnr)
        )
    };
    row(&model.name(), &report, fit_seconds);
    if !args.no_compare {
        for (kind, centres) in [(ModelKind::Homogeneous, 300), (ModelKind::Lambertian, 0)] {
            let mut s = FitSettings::new(kind).seeded(args.seed);
            if centres > 0 {
                s = s.with("centres", centres);
            }
            match fit_and_score(&capture, &inputs, &tests, &s) {
                Ok(sc) => row(&sc.model.name(), &sc.report, sc.fit_seconds),
                Err(e) => println!("{:<28} skipped: {e:#}", kind.name()),
            }
        }
    }
    let grid_path = args.out.join("grid.png");
    write_grid(&capture, &tests, &predicted, report.relative_rms, &grid_path)?;

    println!(
        "\nspatial model: relative RMS error {} over the {DEMO_TESTS} test lights, PSNR {}",
        util::fraction_and_percent(report.relative_rms),
        util::db(report.psnr)
    );
    println!("picture grid (true / predicted / error): {}", grid_path.display());
    println!("model file: {}", model_path.display());
    println!("capture:    {}", capture_dir.display());
    println!(
        "next: refshare eval --model {} --capture {} --images test",
        model_path.display(),
        capture_dir.display()
    );
    println!("done in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

/// Synthesize the scene and write it as a capture directory; the capture, sourced there.
fn write_scene(spec: &SynthSpec, dir: &std::path::Path) -> Result<refshare::capture::Capture> {
    let (mut capture, truth_model) = synth::synthesize(spec)?;
    refshare::capture::manifest::write(&capture, dir, synth::provenance(spec, truth_model.as_ref()))?;
    capture.source = dir.to_path_buf();
    Ok(capture)
}

/// The picture grid (true / predicted / error) of 4 test lights spread over the tests.
fn write_grid(
    capture: &refshare::capture::Capture,
    tests: &[usize],
    predicted: &[Vec<[f32; 3]>],
    relative_rms: f64,
    path: &std::path::Path,
) -> Result<()> {
    let rows = super::eval::pick_spread(tests.len(), 4);
    let comparisons: Vec<figures::Comparison<'_>> = rows
        .iter()
        .map(|&r| {
            figures::Comparison::new(
                capture.images[tests[r]].name.trim_end_matches(".exr"),
                &capture.images[tests[r]].pixels,
                &predicted[r],
            )
        })
        .collect();
    let caption = format!(
        "S2, spatial RBF from {DEMO_INPUTS} images: relative RMS {:.2} % over {DEMO_TESTS} test lights",
        100.0 * relative_rms
    );
    // Expose so that the brightest true pixel shown is white: the highlights are the point.
    let peak = comparisons.iter().flat_map(|c| c.truth.iter().flatten()).copied().fold(0.0f32, f32::max);
    let exposure = if peak > 0.0 { 1.0 / peak } else { 1.0 };
    let grid = figures::comparison_grid(
        capture.width(),
        capture.height(),
        &capture.geometry.mask,
        &comparisons,
        exposure,
        &caption,
    )?;
    grid.render()?.save_png(path)?;
    Ok(())
}
