//! ER, the real-photograph benchmark of docs/protocol.md: the DiLiGenT `ball` (48 images), `k` input
//! lights picked by farthest-point sampling ([`spread_lights`], seeded), every other image a test
//! image, error over the mask. Every method — the reflectance-sharing variants and every
//! baseline — is fitted to the *same* samples (robust photo handling of [`refshare::robust`]) and
//! scored on the same pixels, with and without the pixels saturated in the test image.
//!
//! The sharing models' smoothing and outlier threshold are chosen per `k` by leave-one-out on the
//! inputs ([`validation::choose_settings`] with the spatial model), never on the test lights.
//!
//! Writes `DIR/ER/`: `table.csv` (one row per `k` and method), `validation.csv` (the candidates
//! tried), `k<K>-errors.png` (true / predicted / error of one test image, one row per method, one
//! error scale) and `results.md` (the section for docs/RESULTS.md).

use crate::experiments::where_accepted;
use crate::figures::{comparison_grid, Comparison};
use crate::validation::{self, Candidate, PhotoSettings};
use refshare::eval::{self, EvalReport};
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::robust::{self, LevelReport};
use refshare::samples::SampleReport;
use refshare_capture::fsutil::atomic_write;
use refshare_capture::{load_capture, spread_lights, Capture};
use refshare_core::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The heading of ER's section in docs/RESULTS.md.
pub const SECTION: &str = "## Real photographs (ER)";

/// How to run ER.
#[derive(Clone, Debug)]
pub struct ErOptions {
    /// The DiLiGenT ball directory (`../shared/data/diligent-ball`).
    pub data: PathBuf,
    /// Numbers of inputs (docs/protocol.md: 3, 5, 10).
    pub ks: Vec<usize>,
    /// Seed of the first light pick, the greedy centres and the baselines' restarts.
    pub seed: u64,
    /// Centre budget of the RBF models.
    pub centres: usize,
    /// Smoothing candidates for the validation.
    pub smoothings: Vec<f64>,
    /// Outlier-threshold candidates for the validation (`None` = off).
    pub outlier_ks: Vec<Option<f32>>,
    /// Larger centre budgets tried by the validation after smoothing and outliers (`centres` is
    /// the first candidate).
    pub more_centres: Vec<usize>,
}

impl ErOptions {
    /// docs/protocol.md's protocol on `data`: k ∈ {3, 5, 10}, 1000 centres, seed 0.
    pub fn new(data: PathBuf) -> ErOptions {
        ErOptions {
            data,
            ks: vec![3, 5, 10],
            seed: 0,
            centres: refshare::sharing::DEFAULT_CENTRES,
            smoothings: vec![0.0, 0.003, 0.01, 0.03],
            outlier_ks: vec![None, Some(3.0)],
            more_centres: vec![3000],
        }
    }
}

/// One method of ER: a label and its fit settings (before the photo settings are applied).
#[derive(Clone, Debug)]
pub struct Method {
    /// Table label.
    pub label: &'static str,
    /// The fit.
    pub settings: FitSettings,
}

/// The methods ER compares: sharing first, then every baseline.
pub fn methods(seed: u64, centres: usize) -> Vec<Method> {
    let s = |kind: ModelKind| where_accepted(FitSettings::new(kind).seeded(seed), "centres", centres);
    vec![
        Method { label: "sharing: spatial", settings: s(ModelKind::Spatial) },
        Method { label: "sharing: homogeneous", settings: s(ModelKind::Homogeneous) },
        Method { label: "sharing: albedo", settings: s(ModelKind::Albedo) },
        Method { label: "sharing: dichromatic", settings: s(ModelKind::Dichromatic) },
        Method { label: "lambertian (per point)", settings: s(ModelKind::Lambertian) },
        Method { label: "ward", settings: s(ModelKind::Ward) },
        Method { label: "ward (per point)", settings: s(ModelKind::Ward).with("per_point", true) },
        Method { label: "cook-torrance", settings: s(ModelKind::CookTorrance) },
        Method {
            label: "cook-torrance (per point)",
            settings: s(ModelKind::CookTorrance).with("per_point", true),
        },
        Method { label: "lafortune (3 lobes)", settings: s(ModelKind::Lafortune) },
        Method { label: "no sharing", settings: s(ModelKind::NoSharing) },
    ]
}

/// One row of ER's table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ErRow {
    /// Number of inputs.
    pub k: usize,
    /// Method label.
    pub method: String,
    /// The test-set evaluation.
    pub eval: EvalReport,
    /// Seconds to fit.
    pub fit_seconds: f64,
    /// RBF centres (0 for baselines).
    pub centres: usize,
}

/// What the leave-one-out validation chose for one `k`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Validation {
    /// Number of inputs.
    pub k: usize,
    /// Chosen sampling, outlier threshold and smoothing.
    pub photo: PhotoSettings,
    /// Chosen centre budget of the sharing models.
    pub centres: usize,
    /// Every candidate tried, in order.
    pub tried: Vec<Candidate>,
}

/// What ER measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ErOutput {
    /// Saturation and dark level of the whole capture.
    pub levels: LevelReport,
    /// Per `k`: the input image names.
    pub inputs: Vec<(usize, Vec<String>)>,
    /// Per `k`: what the validation chose and every candidate tried.
    pub validation: Vec<Validation>,
    /// Per `k`: the sample report of the fitting samples.
    pub samples: Vec<(usize, SampleReport)>,
    /// Every `(k, method)` row.
    pub rows: Vec<ErRow>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Run ER, writing `out/ER/` (module docs). `on` hears one line per step.
pub fn run(opts: &ErOptions, out: &Path, on: &mut dyn FnMut(&str)) -> Result<ErOutput> {
    let start = Instant::now();
    let dir = out.join("ER");
    // Read first: a bad --data leaves no empty output folder behind.
    let capture = load_capture(&opts.data)?;
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let all: Vec<usize> = (0..capture.images.len()).collect();
    let levels = robust::measure_levels(&capture, &all);
    let sample_opts = robust::photo_sample_options(&levels);
    let mut result =
        ErOutput { levels, inputs: vec![], validation: vec![], samples: vec![], rows: vec![], seconds: 0.0 };
    for &k in &opts.ks {
        if k < 2 || k >= capture.images.len() {
            return Err(Error::invalid("ER", format!("k = {k}: needs 2 ≤ k < {}", capture.images.len())));
        }
        let inputs = spread_lights(&capture, &all, k, opts.seed);
        let tests: Vec<usize> = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
        result.inputs.push((k, inputs.iter().map(|&i| capture.images[i].name.clone()).collect()));
        on(&format!("k = {k}: validating smoothing and outlier threshold on the inputs"));
        let methods = methods(opts.seed, opts.centres);
        let (photo, tried) = validation::choose_settings(
            &capture,
            &inputs,
            &methods[0].settings,
            &sample_opts,
            &opts.smoothings,
            &opts.outlier_ks,
        )?;
        let (centres, tried) = choose_centres(&capture, &inputs, &methods[0].settings, &photo, tried, opts)?;
        let methods: Vec<Method> = methods
            .into_iter()
            .map(|m| Method { settings: where_accepted(m.settings.clone(), "centres", centres), ..m })
            .collect();
        let set = photo.samples(&capture, &inputs)?;
        result.samples.push((k, set.report));
        let mut predictions = Vec::new();
        for m in &methods {
            on(&format!("k = {k}: fitting {}", m.label));
            let settings = photo.apply(&m.settings);
            let t = Instant::now();
            let mut report = FitReport::default();
            let model = registry::fit_samples(&set, &settings, &mut report, &mut |_| {})?;
            let fit_seconds = t.elapsed().as_secs_f64();
            let (ev, predicted) = eval::evaluate_keeping(model.as_ref(), &capture, &tests)?;
            // Keep one test image per method for the error-map figure.
            predictions.push(predicted.into_iter().next().unwrap_or_default());
            result.rows.push(ErRow {
                k,
                method: m.label.to_string(),
                eval: ev,
                fit_seconds,
                centres: report.centres,
            });
        }
        result.validation.push(Validation { k, photo, centres, tried });
        write_error_maps(&capture, tests[0], &methods, &predictions, &dir.join(format!("k{k}-errors.png")))?;
    }
    result.seconds = start.elapsed().as_secs_f64();
    write_csv(&result, &dir)?;
    Ok(result)
}

/// After the photo settings: keep `opts.centres` unless a budget of `opts.more_centres` gives a
/// lower leave-one-out error (the candidates are appended to `tried`).
fn choose_centres(
    capture: &Capture,
    inputs: &[usize],
    settings: &FitSettings,
    photo: &PhotoSettings,
    mut tried: Vec<Candidate>,
    opts: &ErOptions,
) -> Result<(usize, Vec<Candidate>)> {
    let chosen = |t: &[Candidate]| {
        t.iter()
            .filter(|c| c.photo == *photo)
            .min_by(|a, b| a.held_back_rms.total_cmp(&b.held_back_rms))
            .cloned()
    };
    for &c in &opts.more_centres {
        let s = settings.clone().with("centres", c);
        let held_back_rms = validation::held_back_error(capture, inputs, &s, photo)?.relative_rms();
        tried.push(Candidate { photo: photo.clone(), centres: c, held_back_rms });
    }
    let centres = chosen(&tried).map_or(opts.centres, |c| c.centres);
    Ok((centres, tried))
}

/// The methods drawn in the error-map figures (all of them are in the table; the figure keeps
/// one of each family so that the PNG stays small).
const IN_FIGURE: [&str; 7] = [
    "sharing: spatial",
    "sharing: homogeneous",
    "sharing: albedo",
    "lambertian (per point)",
    "ward",
    "lafortune (3 lobes)",
    "no sharing",
];

/// The `k` whose error maps are copied into docs/figures (one figure keeps the repository small).
pub const FIGURE_K: usize = 5;

/// Why the table looks as it does: the investigation behind it (numbers from
/// `tests/real_ball_measure.rs`, k = 5, seed 0), appended to the generated section.
pub const NOTES: &str = "\
**Reading the table (seed 0, code as committed at 22:05 on 2026-12-12).** Against the goal
\"reflectance sharing beats every baseline at k = 5 and 10\": at k = 3 and k = 5 it does (k = 5:
homogeneous 0.0798, spatial 0.0835; best baseline Lafortune 0.0858, then Ward and Cook–Torrance
0.0906). At k = 10 spatial sharing (0.0765) and 3-lobe Lafortune (0.0766) tie: a 0.1 % margin is
no win. With the pixels saturated in the test image included, the parametric lobes are better
(k = 5: Lafortune 0.128, Ward 0.137 vs sharing 0.157–0.174): the clipped peak is unknown in every
input too, a lobe extrapolates a peak, and the RBF, fitted to unsaturated samples only, flattens it.

**Where the error is.** The ball is one glossy material with a small, sharp highlight.
`cargo test --release -p refshare --test real_ball_measure -- --ignored --nocapture` splits the
k = 5 test error into the highlight zone (θh < 10°: 19 506 counted test pixels, 2.9 %) and the
rest: the zone carries 68–82 % of the squared error of every method. Outside it sharing is best
(relative RMS: spatial 0.0377, homogeneous 0.0381, Lafortune 0.0394, Ward 0.0542); inside it the
homogeneous RBF is best (0.2280; Ward 0.2391, spatial 0.2417, Lafortune 0.2476). With 3–10 lights
few input half-angles fall near the peak, so every method bridges the peak from its shoulders;
which one wins over the whole set is decided there. The geometry is not the cause: the brightest
pixel of each image lies within one pixel of where n = h predicts it (checked on 7 images).

**Sensitivity.** Lafortune depends on its optimizer: before the baselines began fitting Lafortune
to a 15 000-sample seeded subset (commit 1149790), the same ER run gave Lafortune 0.0737 / 0.0759
/ 0.0742 at k = 3 / 5 / 10 — better than every sharing variant at every k (then: spatial 0.0865 /
0.0835 / 0.0819 with 1000 centres). The centre budget matters at k = 10 (145 000 samples):
leave-one-out chose 3000 centres there (1000: spatial 0.0819 on the tests).

**Other findings.** At k = 3 and 5 every point has fewer than 6 samples (one per input image),
so the per-point Ward and Cook–Torrance fits fall back to the homogeneous parameters and score the
same. At k = 10 the per-point fits are pulled toward the homogeneous solution by a prior (before
that fix they diverged to relative errors of 10^16–10^17) and still lose to the homogeneous fits:
about 10 samples per point overfit a ball made of one material. Homogeneous Ward and Cook–Torrance agree to four digits at every k, which also deserves a
look. The dichromatic model loses to the plain spatial one: after dividing by the light intensity
the ball's diffuse colour is near the light's, so colour-space separation has little to work with.
At k = 3, leave-one-out fits from 2 images and its error (0.54–0.58) mostly measures
extrapolation. Low-outlier rejection never won the validation on the ball (it is convex: no cast
shadows), so it is off there; it stays available for captures with cast shadows.
";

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
    let caption = format!("test image {}; saturated pixels black", capture.images[test].name);
    let grid =
        comparison_grid(capture.width(), capture.height(), &capture.geometry.mask, &rows, 2.0, &caption)?;
    grid.render()?.save_png(path)
}

fn write_csv(r: &ErOutput, dir: &Path) -> Result<()> {
    let header = [
        "k",
        "method",
        "relative_rms",
        "psnr_db",
        "relative_rms_with_saturated",
        "psnr_with_saturated_db",
        "pixels",
        "saturated",
        "fit_seconds",
        "centres",
    ];
    let rows = r.rows.iter().map(|row| {
        let e = &row.eval;
        vec![
            row.k.to_string(),
            row.method.clone(),
            format!("{:.6}", e.relative_rms),
            format!("{:.3}", e.psnr),
            format!("{:.6}", e.relative_rms_with_saturated),
            format!("{:.3}", e.psnr_with_saturated),
            e.pixels.to_string(),
            e.saturated.to_string(),
            format!("{:.3}", row.fit_seconds),
            row.centres.to_string(),
        ]
    });
    crate::csv_file::write(&dir.join("table.csv"), &header, rows)?;
    let header = ["k", "smoothing", "outlier_k", "centres", "held_back_relative_rms", "chosen"];
    let rows = r.validation.iter().flat_map(|val| {
        val.tried.iter().map(move |c| {
            vec![
                val.k.to_string(),
                c.photo.smoothing.to_string(),
                c.photo.samples.outlier_k.map_or("off".to_string(), |x| x.to_string()),
                c.centres.to_string(),
                format!("{:.6}", c.held_back_rms),
                (c.photo == val.photo && c.centres == val.centres).to_string(),
            ]
        })
    });
    crate::csv_file::write(&dir.join("validation.csv"), &header, rows)
}

/// The ER section for docs/RESULTS.md (heading [`SECTION`]), from a run's output; `command`
/// regenerates it, `figures` is the relative folder of the copied error-map PNGs.
pub fn markdown(r: &ErOutput, command: &str, figures: &str) -> String {
    let mut s = format!("{SECTION}\n\n");
    let _ = writeln!(
        s,
        "DiLiGenT `ball`, 48 images (160×160 crop), inputs by farthest-point sampling on the light \
         directions (seed in the command), test on all other images, error over the mask. Relative RMS \
         radiance error (docs/method.md §4) and PSNR (peak: brightest counted true value), first without the \
         pixels saturated in their test image (their true value is unknown), then with them. Every method \
         is fitted to the same samples and scored on the same pixels. Regenerate with:\n\n    {command}\n"
    );
    let lv = &r.levels;
    let _ = writeln!(
        s,
        "Measured levels (all 48 images, pixel units after dividing by the light intensity): {} of {} \
         masked pixels saturated; attached-shadow pixels (n·l < {}): {}, brightest channel median {:.2e}, \
         99th percentile {:.2e} = the dark floor used.\n",
        lv.saturated_pixels,
        lv.masked_pixels,
        robust::SHADOW_COS,
        lv.shadow_pixels,
        lv.shadow_median,
        lv.shadow_p99
    );
    for (k, names) in &r.inputs {
        let val = r.validation.iter().find(|v| v.k == *k).expect("validated k");
        let (photo, tried) = (&val.photo, &val.tried);
        let report = r.samples.iter().find(|(kk, _)| kk == k).map(|(_, s)| *s).unwrap_or_default();
        let _ = writeln!(s, "### k = {k}: inputs {}\n", names.join(", "));
        let tried: Vec<String> = tried
            .iter()
            .map(|c| {
                format!(
                    "ρ {} / outliers {} / {} centres → {:.4}",
                    c.photo.smoothing,
                    c.photo.samples.outlier_k.map_or("off".to_string(), |x| format!("{x}σ")),
                    c.centres,
                    c.held_back_rms
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "Leave-one-out on the inputs (spatial model): {}. Chosen for every sharing \
             model: smoothing ρ = {}, outlier rejection {}, {} centres. Samples: {}.\n",
            tried.join("; "),
            photo.smoothing,
            photo.samples.outlier_k.map_or("off".to_string(), |x| format!("{x}σ")),
            val.centres,
            report
        );
        let _ = writeln!(
            s,
            "| method | rel. RMS | PSNR (dB) | rel. RMS with sat. | PSNR with sat. | fit (s) |\n|---|---|---|---|---|---|"
        );
        let rows: Vec<&ErRow> = r.rows.iter().filter(|row| row.k == *k).collect();
        let best_baseline = rows
            .iter()
            .filter(|row| !row.method.starts_with("sharing"))
            .map(|row| row.eval.relative_rms)
            .fold(f64::INFINITY, f64::min);
        for row in &rows {
            let e = &row.eval;
            let mark =
                if row.method.starts_with("sharing") && e.relative_rms < best_baseline { " **" } else { "" };
            let _ = writeln!(
                s,
                "| {}{mark} | {:.4} | {:.2} | {:.4} | {:.2} | {:.2} |",
                row.method,
                e.relative_rms,
                e.psnr,
                e.relative_rms_with_saturated,
                e.psnr_with_saturated,
                row.fit_seconds
            );
        }
        if let Some(first) = rows.first() {
            let maps = if *k == FIGURE_K {
                format!("Error maps: ![ER k = {k}]({figures}/er-k{k}-errors.png)")
            } else {
                format!("Error maps: `ER/k{k}-errors.png` in the output folder")
            };
            let _ = writeln!(
                s,
                "\n{} test pixels counted, {} left out as saturated in their test image (** = beats every \
                 baseline). {maps}.\n",
                first.eval.pixels, first.eval.saturated
            );
        }
    }
    s.push_str(NOTES);
    s
}

/// Replace (or append) the [`SECTION`] of the markdown `text` with `section`, keeping every other
/// section as it is.
pub fn replace_section(text: &str, section: &str) -> String {
    crate::experiments::results::replace_markdown_section(text, SECTION, section)
}

/// Write ER's section into `file` (other sections kept) and copy the error maps from `out/ER/`
/// to `figures/er-k<K>-errors.png` beside it.
pub fn write_results(r: &ErOutput, out: &Path, file: &Path, command: &str) -> Result<()> {
    let figures = file.parent().unwrap_or(Path::new(".")).join("figures");
    std::fs::create_dir_all(&figures).map_err(|e| Error::io(&figures, e))?;
    for (k, _) in r.inputs.iter().filter(|(k, _)| *k == FIGURE_K) {
        let from = out.join("ER").join(format!("k{k}-errors.png"));
        let to = figures.join(format!("er-k{k}-errors.png"));
        let bytes = std::fs::read(&from).map_err(|e| Error::io(&from, e))?;
        atomic_write(&to, |out| std::io::Write::write_all(out, &bytes))?;
    }
    let text = if file.exists() {
        std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?
    } else {
        String::new()
    };
    let updated = replace_section(&text, &markdown(r, command, "figures"));
    atomic_write(file, |out| std::io::Write::write_all(out, updated.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replace_section_keeps_the_other_sections() {
        let text = "# T\n\n## A\na\n\n## Real photographs (ER)\nold\n\n## B\nb\n";
        let out = replace_section(text, "## Real photographs (ER)\n\nnew\n");
        assert!(out.contains("## A\na") && out.contains("## B\nb") && out.contains("new"));
        assert!(!out.contains("old"));
        let appended = replace_section("# T\n", "## Real photographs (ER)\nx\n");
        assert!(appended.starts_with("# T\n\n## Real photographs (ER)\nx"));
    }
}
