//! Would `auto` run per material be worth choosing, and would its folds say so? On ER's inputs
//! (seed 1, or SEED): the whole object's `auto` choice and, per material found by
//! [`refshare::segment`] (2 segments), `auto` on that material's pixels alone, the two put
//! together. For both: the fold score (each input held back, pooled, censored, as `auto`
//! scores a candidate: the materials' held-back predictions put together before scoring), each
//! held-back image's error, and the error on ER's test photos. One CSV line per run:
//! `object,k,whole_fold,materials_fold,noise,whole_test,materials_test,smaller_share,choices`
//! (`noise`: one standard error of the paired per-image differences, as `auto`'s rule takes it).
//!
//! ```text
//! cargo run --release -p refshare-lab --example materials_folds -- DIR K [SEED]
//! ```

use refshare::auto::{self, Candidate, CaptureInputs, Inputs};
use refshare::eval::{self, ErrorSums};
use refshare::fitting::FitSettings;
use refshare_capture::{load_capture, Capture};
use refshare_lab::materials;
use std::path::Path;

type Images = Vec<Vec<[f32; 3]>>;

struct Run {
    /// Each input held back, predicted by the fold fitted without it.
    held: Images,
    /// The test photos.
    test: Images,
    choice: String,
}

/// `auto` on `part` (a capture cut to one material, or the whole): the chosen candidate's
/// held-back and test predictions. `on` is built once and serves `auto`, the chosen candidate's
/// folds and (for the whole) the segmentation.
fn run(part: &Capture, on: &CaptureInputs, tests: &[usize], candidates: &[Candidate]) -> Run {
    let (model, _, report) = auto::fit_on(on, candidates, &mut |_| {}).unwrap();
    let settings = FitSettings { samples: on.sample_options(), ..report.settings.clone() };
    let mut held = vec![Vec::new(); on.count()];
    auto::for_each_fold(on, &settings, on.count().min(auto::MAX_FOLDS), &mut |m, j| {
        held[j] = on.predict(m, j)?;
        Ok(())
    })
    .unwrap();
    let test = eval::predict(model.as_ref(), part, tests).unwrap();
    Run { held, test, choice: report.rows[report.chosen].label.clone() }
}

/// The pooled fold score and each held-back image's error.
fn fold_scores(capture: &Capture, inputs: &[usize], held: &Images) -> (f64, Vec<f64>) {
    let mut total = ErrorSums::default();
    let per_image = held
        .iter()
        .zip(inputs)
        .map(|(p, &i)| {
            let sums = eval::image_sums(capture, i, p).censored;
            total.merge(&sums);
            sums.relative_rms()
        })
        .collect();
    (total.relative_rms(), per_image)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let name = Path::new(&args[0]).file_name().unwrap().to_string_lossy();
    let name = name.trim_start_matches("diligent8-").trim_start_matches("diligent-");
    let seed: u64 = args.get(2).map_or(1, |s| s.parse().expect("SEED is a number"));
    let (inputs, tests) = refshare_lab::real_bench::split(&capture, k, seed);
    let candidates = auto::default_candidates(seed);
    let n = capture.geometry.len();
    let on = CaptureInputs::new(&capture, &inputs, &mut |_| {}).unwrap();
    let whole = run(&capture, &on, &tests, &candidates);
    let labels = materials::material_labels(&capture, &on, seed);
    let (mut held, mut test) = (whole.held.clone(), whole.test.clone());
    let mut choices = Vec::new();
    let mut sizes = Vec::new();
    for label in 0..=1u8 {
        let keep: Vec<bool> = labels.iter().map(|&l| l == label).collect();
        let size = keep.iter().zip(&capture.geometry.mask).filter(|(&k, &m)| k && m).count();
        sizes.push(size);
        if size == 0 {
            continue;
        }
        let cut = materials::cut_to(&capture, &keep);
        let part = run(&cut, &CaptureInputs::new(&cut, &inputs, &mut |_| {}).unwrap(), &tests, &candidates);
        for (out, from) in held.iter_mut().zip(&part.held).chain(test.iter_mut().zip(&part.test)) {
            for p in (0..n).filter(|&p| keep[p]) {
                out[p] = from[p];
            }
        }
        choices.push(part.choice);
    }
    let (wf, wi) = fold_scores(&capture, &inputs, &whole.held);
    let (mf, mi) = fold_scores(&capture, &inputs, &held);
    let score = |pred: &Images| eval::score(&capture, &tests, pred).unwrap().relative_rms;
    let share = *sizes.iter().min().unwrap() as f64 / sizes.iter().sum::<usize>().max(1) as f64;
    println!(
        "{name},{k},{wf:.4},{mf:.4},{:.4},{:.4},{:.4},{share:.3},{} | {}",
        auto::paired_standard_error(&mi, &wi),
        score(&whole.test),
        score(&test),
        whole.choice,
        choices.join(" + ")
    );
}
