//! The S2 experiments (spatially varying hemisphere): E5 error vs centres, E6 sharing vs no
//! sharing, E7 novel views.

use super::common::{
    fit_and_score, image_strip, plot_table, score, settings, spread, where_accepted, GreedyPath, Scene,
    StripRow,
};
use super::{ExperimentOptions, OnProgress, Steps, Table};
use refshare::eval::ErrorSums;
use refshare::registry::{self, FitReport, ModelKind};
use refshare::render::render;
use refshare::sharing::{Domain, RbfSettings};
use refshare::synth::{s2_novel_views, SynthSpec};
use refshare_capture::Light;
use refshare_core::{Result, Vec3};
use std::path::Path;
use std::time::Instant;

/// Test lights of every S2 experiment (docs/protocol.md).
const TESTS: usize = 40;

/// Image side: docs/protocol.md's 128, or 48 for `--quick`.
fn size(opts: &ExperimentOptions) -> usize {
    if opts.quick {
        48
    } else {
        128
    }
}

/// S2 with `inputs` input lights and the 40 test lights (the same for every `inputs`: the test
/// spiral depends only on its count and the seed).
fn scene(opts: &ExperimentOptions, inputs: usize) -> Result<Scene> {
    Scene::synthesize(&SynthSpec {
        size: size(opts),
        input_lights: inputs,
        test_lights: TESTS,
        seed: opts.seed,
        ..SynthSpec::s2()
    })
}

/// Centre budget of the sharing fits in E6 and E7.
fn sharing_centres(opts: &ExperimentOptions) -> usize {
    if opts.quick {
        300
    } else {
        1000
    }
}

/// The E5 centre sweep.
pub(crate) fn e5_centres(opts: &ExperimentOptions) -> Vec<usize> {
    if opts.quick {
        vec![50, 100, 200, 400, 800]
    } else {
        vec![100, 250, 500, 750, 1000, 1500, 2000, 2500, 3000]
    }
}

/// E5 (Fig. 5): S2, 10 inputs, spatial RBF error vs centres.
pub(crate) fn e5(opts: &ExperimentOptions, plot: &Path, strip: &Path, on: OnProgress<'_>) -> Result<Table> {
    let centres = e5_centres(opts);
    let mut steps = Steps::new(2 + centres.len(), on);
    steps.start("synthesizing S2");
    let scene = scene(opts, 10)?;
    let samples = scene.samples()?;
    steps.finish();
    let max = *centres.last().unwrap_or(&1000);
    steps.start(format!("greedy fit to {max} centres"));
    let rbf = RbfSettings { centres: max, seed: opts.seed, ..RbfSettings::default() };
    let path = GreedyPath::fit(Domain::Spatial, &samples, &rbf)?;
    steps.finish();
    let mut table = Table::new("centres");
    let mut shown = Vec::new();
    let picks = spread(centres.len(), 3);
    for (i, &k) in centres.iter().enumerate() {
        steps.start(format!("{k} centres"));
        let start = Instant::now();
        let model = path.model(k)?;
        let s = score(&model, &scene, start.elapsed().as_secs_f64())?;
        table.push("rbf", model.centres() as f64, s.report.relative_rms, s.report.psnr, s.fit_seconds);
        if picks.contains(&i) {
            shown.push((format!("rbf {k}"), s.predicted));
        }
        steps.finish();
    }
    plot_table(&table, "E5 (Fig. 5): S2, 10 inputs", "centres", &[], plot)?;
    let rows = test_rows(&scene, &shown);
    let methods: Vec<String> = shown.iter().map(|s| s.0.clone()).collect();
    image_strip(scene.capture.width(), scene.capture.height(), &methods, &rows, "S2, 10 inputs", strip)?;
    Ok(table)
}

/// The E6 input counts: sharing, then no sharing.
pub(crate) fn e6_inputs(opts: &ExperimentOptions) -> (Vec<usize>, Vec<usize>) {
    if opts.quick {
        (vec![2, 5], vec![5, 20, 50])
    } else {
        (vec![2, 5, 10], vec![5, 10, 20, 50, 150])
    }
}

/// E6 (Fig. 6): S2, spatial sharing from few images vs no sharing from many.
pub(crate) fn e6(opts: &ExperimentOptions, plot: &Path, strip: &Path, on: OnProgress<'_>) -> Result<Table> {
    let (sharing, no_sharing) = e6_inputs(opts);
    let mut steps = Steps::new(sharing.len() + no_sharing.len(), on);
    let mut table = Table::new("inputs");
    let mut shown = Vec::new();
    let mut reference: Option<Scene> = None;
    let runs = sharing
        .iter()
        .map(|&n| ("sharing", ModelKind::Spatial, n))
        .chain(no_sharing.iter().map(|&n| ("no-sharing", ModelKind::NoSharing, n)));
    for (method, kind, n) in runs {
        steps.start(format!("{method} from {n} images"));
        let scene = scene(opts, n)?;
        let samples = scene.samples()?;
        let s = where_accepted(settings(kind, opts.seed), "centres", sharing_centres(opts));
        let scored = fit_and_score(&scene, &samples, &s, opts.quick)?;
        table.push(method, n as f64, scored.report.relative_rms, scored.report.psnr, scored.fit_seconds);
        shown.push((format!("{method} {n}"), scored.predicted));
        reference.get_or_insert(scene);
        steps.finish();
    }
    plot_table(&table, "E6 (Fig. 6): S2, sharing vs no sharing", "input images", &[], plot)?;
    if let Some(scene) = reference {
        let rows = test_rows(&scene, &shown);
        let methods: Vec<String> = shown.iter().map(|s| s.0.clone()).collect();
        image_strip(scene.capture.width(), scene.capture.height(), &methods, &rows, "S2 test lights", strip)?;
    }
    Ok(table)
}

/// The E7 view angles (degrees about `y`); 0 is the input view.
pub const E7_VIEWS: [f64; 5] = [-40.0, -20.0, 0.0, 20.0, 40.0];

/// The one light of E7 (world frame): above, towards `+x` and `+y`, lighting every view.
pub fn e7_light() -> Light {
    Light::directional(Vec3::new(0.3, 0.25, 1.0).normalize(), [1.0; 3])
}

/// E7 (Fig. 7): S2 from 5 single-view inputs, rendered from cameras rotated about `y`.
pub(crate) fn e7(opts: &ExperimentOptions, plot: &Path, strip: &Path, on: OnProgress<'_>) -> Result<Table> {
    let methods = [
        ("sharing", ModelKind::Spatial),
        ("no-sharing", ModelKind::NoSharing),
        ("lambertian", ModelKind::Lambertian),
    ];
    let mut steps = Steps::new(2 + methods.len(), on);
    steps.start("synthesizing S2 and its novel views");
    let scene = scene(opts, 5)?;
    let samples = scene.samples()?;
    let light = e7_light();
    let views = s2_novel_views(size(opts), &light, &E7_VIEWS)?;
    steps.finish();
    let mut table = Table::new("view_deg");
    let mut rendered: Vec<Vec<Vec<[f32; 3]>>> = Vec::new();
    for (method, kind) in methods {
        steps.start(format!("fitting {method}"));
        let start = Instant::now();
        let s = where_accepted(settings(kind, opts.seed), "centres", sharing_centres(opts));
        let mut report = FitReport::default();
        let model = registry::fit_samples(&samples, &s, &mut report, &mut |_| {})?;
        let fit_seconds = start.elapsed().as_secs_f64();
        let mut images = Vec::new();
        for view in &views {
            let predicted = render(model.as_ref(), &view.camera, &view.geometry, &light, None);
            let mut sums = ErrorSums::default();
            sums.add_image(&predicted, &view.pixels, &view.geometry.mask);
            table.push(method, view.angle_deg, sums.relative_rms(), sums.psnr(sums.peak), fit_seconds);
            images.push(predicted);
        }
        rendered.push(images);
        steps.finish();
    }
    steps.start("drawing");
    plot_table(&table, "E7 (Fig. 7): S2 novel views, 5 inputs", "view rotation about y (deg)", &[], plot)?;
    let names: Vec<String> = methods.iter().map(|m| m.0.to_string()).collect();
    let rows: Vec<StripRow<'_>> = views
        .iter()
        .enumerate()
        .map(|(v, view)| {
            let preds = rendered.iter().map(|m| m[v].as_slice()).collect();
            StripRow {
                label: format!("{:+} deg", view.angle_deg),
                truth: view.pixels.as_slice(),
                predicted: preds,
            }
        })
        .collect();
    let n = size(opts);
    image_strip(n, n, &names, &rows, "S2 novel views under one light", strip)?;
    steps.finish();
    Ok(table)
}

/// Three test lights spread over the scene's tests, with each shown method's prediction there.
fn test_rows<'a>(scene: &'a Scene, shown: &'a [(String, Vec<Vec<[f32; 3]>>)]) -> Vec<StripRow<'a>> {
    spread(scene.tests.len(), 3)
        .into_iter()
        .map(|t| {
            let image = &scene.capture.images[scene.tests[t]];
            let preds = shown.iter().map(|s| s.1[t].as_slice()).collect();
            StripRow {
                label: image.name.trim_end_matches(".exr").to_string(),
                truth: image.pixels.as_slice(),
                predicted: preds,
            }
        })
        .collect()
}
