//! The S1 experiments (homogeneous sphere): E2 error vs centres on the measured metallic blue,
//! E3 and E4 error vs number of inputs on the metallic blue and on Oren–Nayar.

use super::common::{
    fit_and_score, image_strip, plot_table, score, settings, spread, where_accepted, GreedyPath, Scene,
    Scored, StripRow,
};
use super::{ExperimentOptions, OnProgress, Steps, Table};
use crate::figures::LinePlot;
use refshare::registry::ModelKind;
use refshare::sharing::{Domain, RbfSettings};
use refshare::synth::{SynthSpec, S1_DEFAULT_MATERIAL};
use refshare_core::Result;
use std::path::Path;
use std::time::Instant;

/// Test lights of every S1 experiment (docs/protocol.md).
const TESTS: usize = 21;

/// S1 Oren–Nayar material name (σ = 0.35, albedo 0.8).
const OREN_NAYAR: &str = "oren-nayar";

/// Lobes of the Lafortune baseline in E3 and E4 (the paper's Fig. 3).
pub const LAFORTUNE_LOBES: usize = 6;

fn scene(opts: &ExperimentOptions, material: &str, inputs: usize) -> Result<Scene> {
    Scene::synthesize(&SynthSpec {
        size: if opts.quick { 48 } else { 100 },
        input_lights: inputs,
        test_lights: TESTS,
        seed: opts.seed,
        ..SynthSpec::s1(material)
    })
}

/// The E2 centre sweep and Lafortune lobe counts.
pub(crate) fn e2_sweep(opts: &ExperimentOptions) -> (Vec<usize>, Vec<usize>) {
    if opts.quick {
        (vec![50, 100, 200, 400], vec![1, 2, 3])
    } else {
        (vec![50, 100, 200, 300, 500, 750, 1000, 1500, 2000], vec![1, 2, 3, 4, 6, 8, 10])
    }
}

/// The E3/E4 input counts.
pub(crate) fn input_counts(opts: &ExperimentOptions) -> Vec<usize> {
    if opts.quick {
        vec![2, 6, 12]
    } else {
        vec![2, 4, 6, 8, 10, 12]
    }
}

/// Centre budget of the RBF in E3 and E4 (docs/protocol.md: 1000).
fn rbf_centres(opts: &ExperimentOptions) -> usize {
    if opts.quick {
        300
    } else {
        1000
    }
}

/// E2 (Fig. 2): S1 metallic blue, 10 inputs: RBF error vs centres, Lafortune with 1…N lobes.
pub(crate) fn e2(opts: &ExperimentOptions, plot: &Path, strip: &Path, on: OnProgress<'_>) -> Result<Table> {
    let (centres, lobes) = e2_sweep(opts);
    let mut steps = Steps::new(2 + centres.len() + lobes.len(), on);
    steps.start("synthesizing S1 metallic blue");
    let scene = scene(opts, S1_DEFAULT_MATERIAL, 10)?;
    let samples = scene.samples()?;
    steps.finish();
    let max = *centres.last().unwrap_or(&1000);
    steps.start(format!("greedy fit to {max} centres"));
    let rbf = RbfSettings { centres: max, seed: opts.seed, ..RbfSettings::default() };
    let path = GreedyPath::fit(Domain::Homogeneous, &samples, &rbf)?;
    steps.finish();
    let mut table = Table::new("centres");
    let mut best_rbf: Option<Scored> = None;
    for &k in &centres {
        steps.start(format!("rbf, {k} centres"));
        let start = Instant::now();
        let model = path.model(k)?;
        let s = score(&model, &scene, start.elapsed().as_secs_f64())?;
        table.push("rbf", model.centres() as f64, s.report.relative_rms, s.report.psnr, s.fit_seconds);
        best_rbf = Some(s);
        steps.finish();
    }
    let mut best_laf: Option<(usize, Scored)> = None;
    for &n in &lobes {
        steps.start(format!("lafortune, {n} lobes"));
        let s = settings(ModelKind::Lafortune, opts.seed).with("lobes", n);
        let scored = fit_and_score(&scene, &samples, &s, opts.quick)?;
        table.push(
            &lafortune_name(n),
            n as f64,
            scored.report.relative_rms,
            scored.report.psnr,
            scored.fit_seconds,
        );
        if best_laf.as_ref().is_none_or(|b| scored.report.relative_rms < b.1.report.relative_rms) {
            best_laf = Some((n, scored));
        }
        steps.finish();
    }
    // The plot: the RBF curve, and the one-lobe and best Lafortune fits as horizontal lines.
    let rbf_pts = table.series("rbf");
    let (x0, x1) = (rbf_pts.first().map_or(0.0, |p| p.0), rbf_pts.last().map_or(1.0, |p| p.0));
    let flat = |e: f64| vec![(x0, e), (x1, e)];
    let mut fig = LinePlot::new("E2 (Fig. 2): S1 metallic blue, 10 inputs", "centres", "relative RMS error")
        .series("rbf", rbf_pts);
    fig.y_from_zero = true;
    if let Some(e) = table.error(&lafortune_name(1), 1.0) {
        fig = fig.series("lafortune 1 lobe", flat(e));
    }
    if let Some((n, b)) = &best_laf {
        fig = fig.series(&format!("lafortune best ({n} lobes)"), flat(b.report.relative_rms));
    }
    fig.save_png(plot)?;
    if let (Some(r), Some((n, l))) = (&best_rbf, &best_laf) {
        let methods = vec![format!("rbf {max}"), lafortune_name(*n)];
        strip_of(&scene, &methods, &[&r.predicted, &l.predicted], "S1 metallic blue, 10 inputs", strip)?;
    }
    Ok(table)
}

/// `lafortune-N`.
pub(crate) fn lafortune_name(lobes: usize) -> String {
    format!("lafortune-{lobes}")
}

/// E3 (Fig. 3): S1 metallic blue, RBF vs Ward and Lafortune (6 lobes) for 2–12 inputs.
pub(crate) fn e3(opts: &ExperimentOptions, plot: &Path, strip: &Path, on: OnProgress<'_>) -> Result<Table> {
    let baselines = [("ward", ModelKind::Ward)];
    vs_inputs(opts, S1_DEFAULT_MATERIAL, &baselines, "E3 (Fig. 3): S1 metallic blue", plot, strip, on)
}

/// E4 (Fig. 4): S1 Oren–Nayar, RBF vs Lambertian and Lafortune (6 lobes) for 2–12 inputs.
pub(crate) fn e4(opts: &ExperimentOptions, plot: &Path, strip: &Path, on: OnProgress<'_>) -> Result<Table> {
    let baselines = [("lambertian", ModelKind::Lambertian)];
    vs_inputs(opts, OREN_NAYAR, &baselines, "E4 (Fig. 4): S1 Oren-Nayar", plot, strip, on)
}

/// The homogeneous RBF, the given baselines and Lafortune (6 lobes), each fitted from `n` inputs
/// for every `n` of [`input_counts`]; the strip shows the largest `n`.
fn vs_inputs(
    opts: &ExperimentOptions,
    material: &str,
    baselines: &[(&str, ModelKind)],
    title: &str,
    plot: &Path,
    strip: &Path,
    on: OnProgress<'_>,
) -> Result<Table> {
    let counts = input_counts(opts);
    let laf = lafortune_name(LAFORTUNE_LOBES);
    let mut methods: Vec<(String, ModelKind)> = vec![("rbf".into(), ModelKind::Homogeneous)];
    methods.extend(baselines.iter().map(|(m, k)| (m.to_string(), *k)));
    methods.push((laf, ModelKind::Lafortune));
    let mut steps = Steps::new(counts.len() * methods.len(), on);
    let mut table = Table::new("inputs");
    let mut last: Option<(Scene, Vec<Scored>)> = None;
    for &n in &counts {
        let scene = scene(opts, material, n)?;
        let samples = scene.samples()?;
        let mut scored = Vec::new();
        for (name, kind) in &methods {
            steps.start(format!("{name} from {n} inputs"));
            let s = settings(*kind, opts.seed);
            let s = where_accepted(where_accepted(s, "centres", rbf_centres(opts)), "lobes", LAFORTUNE_LOBES);
            let r = fit_and_score(&scene, &samples, &s, opts.quick)?;
            table.push(name, n as f64, r.report.relative_rms, r.report.psnr, r.fit_seconds);
            scored.push(r);
            steps.finish();
        }
        last = Some((scene, scored));
    }
    plot_table(&table, title, "input images", &[], plot)?;
    if let Some((scene, scored)) = &last {
        let names: Vec<String> = methods.iter().map(|m| m.0.clone()).collect();
        let preds: Vec<&Vec<Vec<[f32; 3]>>> = scored.iter().map(|s| &s.predicted).collect();
        let caption = format!("{} inputs", scene.inputs.len());
        strip_of(scene, &names, &preds, &caption, strip)?;
    }
    Ok(table)
}

/// Strip of three test lights spread over the scene's tests.
fn strip_of(
    scene: &Scene,
    methods: &[String],
    predicted: &[&Vec<Vec<[f32; 3]>>],
    caption: &str,
    path: &Path,
) -> Result<()> {
    let rows: Vec<StripRow<'_>> = spread(scene.tests.len(), 3)
        .into_iter()
        .map(|t| {
            let image = &scene.capture.images[scene.tests[t]];
            let preds = predicted.iter().map(|p| p[t].as_slice()).collect();
            StripRow {
                label: image.name.trim_end_matches(".exr").to_string(),
                truth: image.pixels.as_slice(),
                predicted: preds,
            }
        })
        .collect();
    image_strip(scene.capture.width(), scene.capture.height(), methods, &rows, caption, path)
}
