//! ER, the real-photograph benchmark (docs/protocol.md, "Real captures"): DiLiGenT objects (ball,
//! cat, reading: the 48 odd-numbered photographs each), `k` input lights picked by farthest-point
//! sampling on the light directions ([`spread_lights`], seeded), every other photograph a test
//! image, error over the mask — for every method, fitted from the same inputs and scored on the
//! same pixels, with and without the pixels saturated in the test image (censored, see
//! `refshare::eval`).
//!
//! `auto` chooses its model by cross-validation over the inputs ([`refshare::auto`]); every
//! other method runs with its defaults, as `refshare fit --model KIND` would. The **dense
//! anchors** are the per-pixel fits from many photographs: [`ANCHOR_FOLDS`]-fold over all 48
//! (fit on 40, score the other 8, pooled), the ceiling sharing from a few should approach.
//!
//! Writes `DIR/ER/`: `table.csv` (object, k, method), `anchors.csv`, `auto.csv` (what `auto`
//! tried), `<object>-k<K>-errors.png` (true / predicted / error of one test image per method, error
//! on a log scale) and the markdown block for docs/RESULTS.md ([`markdown`]).

use crate::figures::{comparison_grid, Comparison};
use crate::markdown::replace_block;
use refshare::auto::{self, AutoReport};
use refshare::eval::{self, EvalReport};
use refshare::registry::{self, FitReport, FitSettings, ModelKind, SavedModel};
use refshare_capture::fsutil::atomic_write;
use refshare_capture::{load_capture, spread_lights, Capture};
use refshare_core::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Folds of the dense anchors.
pub const ANCHOR_FOLDS: usize = 6;
/// The `k` whose error maps are copied into docs/figures.
pub const FIGURE_K: usize = 5;
/// The name of ER's block in docs/RESULTS.md.
pub const BLOCK: &str = "er";

/// How to run ER.
#[derive(Clone, Debug)]
pub struct ErOptions {
    /// The DiLiGenT object folders.
    pub data: Vec<PathBuf>,
    /// Numbers of inputs.
    pub ks: Vec<usize>,
    /// Seed of the light picks, `auto`, the greedy centres and the baselines' restarts.
    pub seed: u64,
    /// Run the dense anchors.
    pub anchors: bool,
}

impl ErOptions {
    /// The protocol on `data`: k ∈ {3, 5, 10}, seed 1, anchors on.
    pub fn new(data: Vec<PathBuf>) -> ErOptions {
        ErOptions { data, ks: vec![3, 5, 10], seed: 1, anchors: true }
    }
}

/// How a method is fitted.
#[derive(Clone, Debug)]
pub enum Fit {
    /// `refshare::auto` with its default candidates.
    Auto,
    /// One kind with these settings.
    Kind(FitSettings),
}

/// One method of ER.
#[derive(Clone, Debug)]
pub struct Method {
    /// Table label.
    pub label: &'static str,
    /// What is fitted.
    pub fit: Fit,
}

/// The methods ER compares: `auto`, the sharing kinds, then every baseline.
pub fn methods(seed: u64) -> Vec<Method> {
    let s = |kind: ModelKind| FitSettings::new(kind).seeded(seed);
    // The candidates of `auto`, each also scored on its own.
    let candidates = auto::default_candidates(seed);
    let candidate = |prefix: &str| {
        let c = candidates.iter().find(|c| c.label.starts_with(prefix));
        c.expect("auto has this candidate").settings.clone()
    };
    // Each kind with its own cast-shadow default, as `refshare fit` fits it.
    let kind = |label, mut f: FitSettings| {
        f.samples.cast_shadows = registry::predicts_cast_shadows(&f).expect("built-in settings resolve");
        Method { label, fit: Fit::Kind(f) }
    };
    vec![
        Method { label: "auto", fit: Fit::Auto },
        kind("diffuse-base (per-pixel albedo)", candidate("diffuse-base, per-pixel")),
        kind("diffuse-base (one albedo)", candidate("diffuse-base, one albedo")),
        kind("diffuse-base (albedo prior)", candidate("diffuse-base, albedo prior")),
        kind("hybrid (ward + one albedo)", candidate("hybrid: ward")),
        kind("hybrid (lafortune + one albedo)", candidate("hybrid: lafortune")),
        kind("regions (2 materials, diffuse-base)", s(ModelKind::Regions)),
        kind("spatial", s(ModelKind::Spatial)),
        kind("homogeneous", s(ModelKind::Homogeneous)),
        kind("lambertian (per point)", s(ModelKind::Lambertian)),
        kind("ward", s(ModelKind::Ward)),
        kind("ward (per point)", s(ModelKind::Ward).with("per_point", true)),
        kind("cook-torrance", s(ModelKind::CookTorrance)),
        kind("cook-torrance (per point)", s(ModelKind::CookTorrance).with("per_point", true)),
        kind("lafortune (3 lobes)", s(ModelKind::Lafortune)),
        kind("no sharing", s(ModelKind::NoSharing)),
    ]
}

/// A cross-validation score as written in the markdown (NaN: the candidate was not validated).
fn held_out(rms: f64) -> String {
    if rms.is_nan() {
        "not validated".into()
    } else {
        format!("{rms:.4}")
    }
}

/// One `(object, k, method)` row.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ErRow {
    /// Object (the data folder's name).
    pub object: String,
    /// Number of inputs.
    pub k: usize,
    /// Method label.
    pub method: String,
    /// The test-set evaluation.
    pub eval: EvalReport,
    /// Seconds to fit.
    pub fit_seconds: f64,
}

/// One dense-anchor row.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AnchorRow {
    /// Object.
    pub object: String,
    /// Method label.
    pub method: String,
    /// Pooled evaluation over the folds.
    pub eval: EvalReport,
}

/// What ER measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ErOutput {
    /// Per `(object, k)`: the input image names.
    pub inputs: Vec<(String, usize, Vec<String>)>,
    /// Per `(object, k)`: what `auto` tried and chose.
    pub auto: Vec<(String, usize, AutoReport)>,
    /// Every `(object, k, method)` row.
    pub rows: Vec<ErRow>,
    /// The dense anchors.
    pub anchors: Vec<AnchorRow>,
    /// `(object, k, method, error)` of every method that could not be fitted.
    pub failures: Vec<(String, usize, String, String)>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The object's name: its folder's name without a `diligent-` or `diligent8-` prefix.
fn object_name(dir: &Path) -> String {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "capture".into());
    let name = name.strip_prefix("diligent-").unwrap_or(&name);
    name.strip_prefix("diligent8-").unwrap_or(name).to_string()
}

/// ER's inputs of `capture` at `k` (farthest-point sampling on the light directions, `seed`), in
/// the order they were picked, and its tests: every other image, in image order.
pub fn split(capture: &Capture, k: usize, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let all: Vec<usize> = (0..capture.images.len()).collect();
    let inputs = spread_lights(capture, &all, k, seed);
    let tests = all.into_iter().filter(|i| !inputs.contains(i)).collect();
    (inputs, tests)
}

/// One candidate's fold score on ER's inputs and its error on ER's tests ([`fold_probe`]).
pub struct Probe {
    /// The candidate's label.
    pub label: String,
    /// Its held-out rel. RMS over `auto`'s folds.
    pub fold: f64,
    /// Its test rel. RMS, without and with the saturated pixels.
    pub test: (f64, f64),
}

/// The lab's question about an `auto` setting: would the folds see what it does on new lights?
/// Each candidate is validated on ER's inputs of `capture` at `k` (seed 1), as `auto` would, and
/// its fit to all of them evaluated on ER's tests. Candidates that fail are left out.
pub fn fold_probe(capture: &Capture, k: usize, candidates: &[auto::Candidate]) -> Result<Vec<Probe>> {
    let (inputs, tests) = split(capture, k, 1);
    let on = auto::CaptureInputs::new(capture, &inputs, &mut |_| {})?;
    let trial = auto::trial(&on, candidates, &refshare::screen::ScreenSettings::default(), &mut |_| {})?;
    let mut probes = Vec::new();
    for (row, fit) in trial.rows.iter().zip(&trial.fits) {
        let Some((model, _)) = fit else { continue };
        let test = eval::evaluate(model.as_ref(), capture, &tests)?;
        probes.push(Probe {
            label: row.label.clone(),
            fold: row.held_out_rms,
            test: (test.relative_rms, test.relative_rms_with_saturated),
        });
    }
    Ok(probes)
}

/// Run ER, writing `out/ER/` (module docs). `on` hears one line per step.
pub fn run(opts: &ErOptions, out: &Path, on: &mut dyn FnMut(&str)) -> Result<ErOutput> {
    let start = Instant::now();
    // Read every capture first: a bad --data leaves no output folder behind.
    let captures: Vec<(String, Capture)> =
        opts.data.iter().map(|d| Ok((object_name(d), load_capture(d)?))).collect::<Result<_>>()?;
    for (object, capture) in &captures {
        capture.notes.iter().for_each(|note| on(&format!("{object}: {note}")));
    }
    let dir = out.join("ER");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut result = ErOutput {
        inputs: vec![],
        auto: vec![],
        rows: vec![],
        anchors: vec![],
        failures: vec![],
        seconds: 0.0,
    };
    let methods = methods(opts.seed);
    for (object, capture) in &captures {
        let all: Vec<usize> = (0..capture.images.len()).collect();
        for &k in &opts.ks {
            if k < 2 || k >= all.len() {
                return Err(Error::invalid("ER", format!("k = {k}: needs 2 ≤ k < {}", all.len())));
            }
            let (inputs, tests) = split(capture, k, opts.seed);
            result.inputs.push((
                object.clone(),
                k,
                inputs.iter().map(|&i| capture.images[i].name.clone()).collect(),
            ));
            let mut shown = Vec::new();
            for m in &methods {
                on(&format!("{object}, k = {k}: {}", m.label));
                let t = Instant::now();
                let fitted = match &m.fit {
                    Fit::Auto => {
                        let (model, _, report) =
                            auto::fit(capture, &inputs, &auto::default_candidates(opts.seed), &mut |_| {})?;
                        result.auto.push((object.clone(), k, report));
                        Ok(model)
                    }
                    Fit::Kind(settings) => {
                        registry::fit(capture, &inputs, settings, &mut |_| {}).map(|f| f.0)
                    }
                };
                // A method that cannot fit these inputs is a result, not the end of the run.
                let model = match fitted {
                    Ok(model) => model,
                    Err(e) => {
                        on(&format!("{object}, k = {k}: {} failed: {e}", m.label));
                        result.failures.push((object.clone(), k, m.label.to_string(), e.to_string()));
                        shown.push(vec![[0.0; 3]; capture.geometry.len()]);
                        continue;
                    }
                };
                let fit_seconds = t.elapsed().as_secs_f64();
                let (ev, predicted) = eval::evaluate_keeping(model.as_ref(), capture, &tests)?;
                shown.push(predicted.into_iter().next().unwrap_or_default());
                result.rows.push(ErRow {
                    object: object.clone(),
                    k,
                    method: m.label.to_string(),
                    eval: ev,
                    fit_seconds,
                });
            }
            let path = dir.join(format!("{object}-k{k}-errors.png"));
            write_error_maps(capture, tests[0], &methods, &shown, &path)?;
        }
        if opts.anchors {
            for kind in [ModelKind::Lambertian, ModelKind::NoSharing] {
                on(&format!("{object}: dense anchor {kind}"));
                let eval = dense_anchor(capture, &FitSettings::new(kind).seeded(opts.seed))?;
                result.anchors.push(AnchorRow { object: object.clone(), method: kind.to_string(), eval });
            }
        }
    }
    result.seconds = start.elapsed().as_secs_f64();
    write_csv(&result, &dir)?;
    Ok(result)
}

/// [`ANCHOR_FOLDS`]-fold over all images: fit on the others, score each fold (pooled).
fn dense_anchor(capture: &Capture, settings: &FitSettings) -> Result<EvalReport> {
    let n = capture.images.len();
    let mut images = Vec::with_capacity(n);
    let mut predicted = Vec::with_capacity(n);
    for fold in 0..ANCHOR_FOLDS.min(n) {
        let held: Vec<usize> = (0..n).filter(|i| i % ANCHOR_FOLDS == fold).collect();
        let train: Vec<usize> = (0..n).filter(|i| i % ANCHOR_FOLDS != fold).collect();
        let (model, _): (Box<dyn SavedModel>, FitReport) =
            registry::fit(capture, &train, settings, &mut |_| {})?;
        predicted.extend(eval::predict(model.as_ref(), capture, &held)?);
        images.extend(held);
    }
    eval::score(capture, &images, &predicted)
}

/// The methods drawn in the error-map figures (all are in the table).
const IN_FIGURE: [&str; 7] = [
    "auto",
    "diffuse-base (one albedo)",
    "spatial",
    "lambertian (per point)",
    "ward",
    "lafortune (3 lobes)",
    "no sharing",
];

fn write_error_maps(
    capture: &Capture,
    test: usize,
    methods: &[Method],
    predictions: &[Vec<[f32; 3]>],
    path: &Path,
) -> Result<()> {
    let truth = &capture.images[test].pixels;
    let (valid, _) = eval::valid_pixels(capture, test);
    let rows: Vec<Comparison<'_>> = methods
        .iter()
        .zip(predictions)
        .filter(|(m, _)| IN_FIGURE.contains(&m.label))
        .map(|(m, p)| Comparison { label: m.label.to_string(), truth, predicted: p, valid: Some(&valid) })
        .collect();
    let exposure = capture.preview_exposure();
    let caption =
        format!("test image {}; saturated pixels black; error on a log scale", capture.images[test].name);
    let grid = comparison_grid(
        capture.width(),
        capture.height(),
        &capture.geometry.mask,
        &rows,
        exposure,
        &caption,
    )?;
    grid.render()?.save_png(path)
}

fn write_csv(r: &ErOutput, dir: &Path) -> Result<()> {
    let header = [
        "object",
        "k",
        "method",
        "relative_rms",
        "psnr_db",
        "relative_rms_with_saturated_censored",
        "psnr_with_saturated_db",
        "pixels",
        "saturated",
        "fit_seconds",
    ];
    let rows = r.rows.iter().map(|row| {
        let e = &row.eval;
        vec![
            row.object.clone(),
            row.k.to_string(),
            row.method.clone(),
            format!("{:.6}", e.relative_rms),
            format!("{:.3}", e.psnr),
            format!("{:.6}", e.relative_rms_with_saturated),
            format!("{:.3}", e.psnr_with_saturated),
            e.pixels.to_string(),
            e.saturated.to_string(),
            format!("{:.3}", row.fit_seconds),
        ]
    });
    crate::csv_file::write(&dir.join("table.csv"), &header, rows)?;
    let header = ["object", "method", "relative_rms", "relative_rms_with_saturated_censored", "folds"];
    let rows = r.anchors.iter().map(|a| {
        vec![
            a.object.clone(),
            a.method.clone(),
            format!("{:.6}", a.eval.relative_rms),
            format!("{:.6}", a.eval.relative_rms_with_saturated),
            ANCHOR_FOLDS.to_string(),
        ]
    });
    crate::csv_file::write(&dir.join("anchors.csv"), &header, rows)?;
    let header = [
        "object",
        "k",
        "candidate",
        "held_out_relative_rms",
        "fold_noise",
        "screen_over_radiance",
        "screen_over_albedo",
        "screen_rejected",
        "chosen",
        "folds",
        "stands_in_for",
    ];
    let rows = r.auto.iter().flat_map(|(object, k, a)| {
        a.rows.iter().enumerate().map(move |(i, row)| {
            let screen = row.screen.clone().unwrap_or_default();
            vec![
                object.clone(),
                k.to_string(),
                row.label.clone(),
                format!("{:.6}", row.held_out_rms),
                format!("{:.6}", row.noise),
                format!("{:.5}", screen.over_radiance),
                format!("{:.5}", screen.over_albedo),
                row.screen.as_ref().map_or("not screened".into(), |s| s.rejected.clone().unwrap_or_default()),
                (i == a.chosen).to_string(),
                a.folds.to_string(),
                row.stands_in_for.map_or(String::new(), |j| a.rows[j].label.clone()),
            ]
        })
    });
    crate::csv_file::write(&dir.join("auto.csv"), &header, rows)
}

/// The error of `(object, k, method)`, if measured.
fn error_of(r: &ErOutput, object: &str, k: usize, method: &str, censored: bool) -> Option<f64> {
    r.rows.iter().find(|row| row.object == object && row.k == k && row.method == method).map(|row| {
        if censored {
            row.eval.relative_rms_with_saturated
        } else {
            row.eval.relative_rms
        }
    })
}

/// The baselines `auto` is held against (issue 22's target: `auto` ≤ 0.97× the best of them and
/// never above per-pixel Lambertian).
pub const BASELINES: [&str; 5] =
    ["lambertian (per point)", "ward", "cook-torrance", "lafortune (3 lobes)", "no sharing"];

/// One line per (object, k): `auto`, the best baseline, and the two ratios.
fn summary(r: &ErOutput, objects: &[String], ks: &[usize], s: &mut String) {
    let _ = writeln!(s, "### auto against the baselines\n");
    let _ = writeln!(
        s,
        "| object | k | auto | best baseline | auto / best | auto / lambertian | chosen |\n|---|---|---|---|---|---|---|"
    );
    for object in objects {
        for &k in ks {
            let Some(auto) = error_of(r, object, k, "auto", false) else { continue };
            let best = BASELINES
                .iter()
                .filter_map(|m| error_of(r, object, k, m, false).map(|e| (e, *m)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let lambertian = error_of(r, object, k, BASELINES[0], false);
            let chosen = r
                .auto
                .iter()
                .find(|(o, kk, _)| o == object && *kk == k)
                .map_or(String::new(), |(_, _, a)| a.rows[a.chosen].label.clone());
            let (best_cell, ratio) = best.map_or(("–".into(), "–".into()), |(e, m)| {
                (format!("{e:.4} ({m})"), format!("{:.3}", auto / e))
            });
            let lam = lambertian.map_or("–".into(), |e| format!("{:.3}", auto / e));
            let _ = writeln!(s, "| {object} | {k} | {auto:.4} | {best_cell} | {ratio} | {lam} | {chosen} |");
        }
    }
    let _ = writeln!(s);
}

/// The markdown of ER's block in docs/RESULTS.md; `figures` is the folder of the copied maps.
pub fn markdown(r: &ErOutput, figures: &str) -> String {
    let mut s = String::new();
    let objects: Vec<String> = r.inputs.iter().fold(Vec::new(), |mut v, (o, _, _)| {
        if !v.contains(o) {
            v.push(o.clone());
        }
        v
    });
    let ks: Vec<usize> = r.inputs.iter().fold(Vec::new(), |mut v, (_, k, _)| {
        if !v.contains(k) {
            v.push(*k);
        }
        v
    });
    let methods: Vec<String> = r.rows.iter().fold(Vec::new(), |mut v, row| {
        if !v.contains(&row.method) {
            v.push(row.method.clone());
        }
        v
    });
    summary(r, &objects, &ks, &mut s);
    for object in &objects {
        let _ = writeln!(s, "### {object}\n");
        let mut head = "| method |".to_string();
        let mut rule = "|---|".to_string();
        for k in &ks {
            let _ = write!(head, " k = {k} | k = {k}, with sat. |");
            rule.push_str("---|---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for m in &methods {
            let mut line = format!("| {m} |");
            for &k in &ks {
                let best = methods
                    .iter()
                    .filter_map(|mm| error_of(r, object, k, mm, false))
                    .fold(f64::INFINITY, f64::min);
                let cell = |censored| {
                    error_of(r, object, k, m, censored).map_or("–".to_string(), |e| format!("{e:.4}"))
                };
                let bold = error_of(r, object, k, m, false).is_some_and(|e| e == best);
                let main = if bold { format!("**{}**", cell(false)) } else { cell(false) };
                let _ = write!(line, " {main} | {} |", cell(true));
            }
            let _ = writeln!(s, "{line}");
        }
        for a in r.anchors.iter().filter(|a| &a.object == object) {
            let _ = writeln!(
                s,
                "| dense anchor: {} ({}-fold over all photos) | {:.4} | {:.4} |{}",
                a.method,
                ANCHOR_FOLDS,
                a.eval.relative_rms,
                a.eval.relative_rms_with_saturated,
                " |".repeat(2 * ks.len().saturating_sub(1))
            );
        }
        let _ = writeln!(s);
        for (o, k, a) in r.auto.iter().filter(|(o, _, _)| o == object) {
            let tried: Vec<String> =
                a.rows.iter().map(|row| format!("{} {}", row.label, held_out(row.held_out_rms))).collect();
            let _ = writeln!(
                s,
                "- `auto`, {o} k = {k} ({}-fold): {} → **{}** ({})",
                a.folds,
                tried.join("; "),
                a.rows[a.chosen].label,
                a.reason
            );
            for row in &a.rows {
                if let Some(why) = row.screen.as_ref().and_then(|x| x.rejected.as_ref()) {
                    let _ = writeln!(s, "  - screen rejected {}: {why}", row.label);
                }
            }
        }
        for (_, k, method, why) in r.failures.iter().filter(|(o, ..)| o == object) {
            let _ = writeln!(s, "- {method} at k = {k} failed: {why}");
        }
        for (o, k, names) in r.inputs.iter().filter(|(o, _, _)| o == object) {
            let _ = writeln!(s, "- inputs, {o} k = {k}: {}", names.join(", "));
        }
        if ks.contains(&FIGURE_K) {
            let _ = writeln!(s, "\n![{object}, k = {FIGURE_K}: true / predicted / error]({figures}/er-{object}-k{FIGURE_K}-errors.png)");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "ER ran in {:.0} s.", r.seconds);
    s
}

/// Write ER's block into `file` (everything else kept) and copy the `k = FIGURE_K` error maps to
/// `figures/er-<object>-k<K>-errors.png` beside it.
pub fn write_results(r: &ErOutput, out: &Path, file: &Path, command: &str) -> Result<()> {
    let figures = file.parent().unwrap_or(Path::new(".")).join("figures");
    std::fs::create_dir_all(&figures).map_err(|e| Error::io(&figures, e))?;
    for (object, k, _) in r.inputs.iter().filter(|(_, k, _)| *k == FIGURE_K) {
        let from = out.join("ER").join(format!("{object}-k{k}-errors.png"));
        let to = figures.join(format!("er-{object}-k{k}-errors.png"));
        let bytes = std::fs::read(&from).map_err(|e| Error::io(&from, e))?;
        atomic_write(&to, |out| std::io::Write::write_all(out, &bytes))?;
    }
    let text = if file.exists() {
        std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?
    } else {
        String::new()
    };
    let updated = replace_block(&text, BLOCK, command, &markdown(r, "figures"));
    atomic_write(file, |out| std::io::Write::write_all(out, updated.as_bytes()))
}
