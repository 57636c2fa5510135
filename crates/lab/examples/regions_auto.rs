//! Would `auto` run per material beat `auto` on the whole object? The materials are found by
//! [`refshare::segment`] from the inputs (2 of them), or given by a column (`SPLIT`: pixels left
//! of it are one material, as for `side_by_side` composites); each material's pixels become a
//! capture of their own, `auto` chooses and fits on it, and the predictions are put together.
//!
//! ```text
//! cargo run --release -p refshare-lab --example regions_auto -- DIR K [SPLIT]
//! ```
//!
//! `SEGMENT_ONLY=1` prints only how the found segments fall on either side of SPLIT.

use refshare::auto;
use refshare::eval;
use refshare_capture::{load_capture, Capture};
use refshare_lab::materials;
use std::path::Path;

type Images = Vec<Vec<[f32; 3]>>;

/// `auto` on `capture` with its mask cut to `keep`: the test predictions and the choice.
fn auto_on(capture: &Capture, keep: &[bool], inputs: &[usize], tests: &[usize]) -> (Images, String) {
    let part = materials::cut_to(capture, keep);
    let (model, _, report) = auto::fit(&part, inputs, &auto::default_candidates(1), &mut |_| {}).unwrap();
    (eval::predict(model.as_ref(), &part, tests).unwrap(), report.lines().last().cloned().unwrap_or_default())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let (inputs, tests) = refshare_lab::real_bench::split(&capture, k, 1);
    let (w, n) = (capture.width(), capture.geometry.len());
    if std::env::var("SEGMENT_ONLY").is_ok() {
        print_segments(&capture, &inputs, args.get(2).map(|s| s.parse().expect("SPLIT is a column")));
        return;
    }
    let everywhere = vec![true; n];
    let (whole, choice) = auto_on(&capture, &everywhere, &inputs, &tests);
    let score = |pred: &Images| eval::score(&capture, &tests, pred).unwrap().relative_rms;
    println!("whole object: {:.4} ({choice})", score(&whole));
    let labels: Vec<u8> = match args.get(2) {
        Some(split) => {
            let split: usize = split.parse().expect("SPLIT is a column");
            (0..n).map(|p| u8::from(p % w >= split)).collect()
        }
        None => materials::material_labels(
            &capture,
            &auto::CaptureInputs::new(&capture, &inputs, &mut |_| {}).unwrap(),
            1,
        ),
    };
    let mut merged = whole.clone();
    for label in 0..=1u8 {
        let keep: Vec<bool> = labels.iter().map(|&l| l == label).collect();
        let pixels = keep.iter().zip(&capture.geometry.mask).filter(|(&k, &m)| k && m).count();
        if pixels == 0 {
            continue;
        }
        let (pred, choice) = auto_on(&capture, &keep, &inputs, &tests);
        for (out, part) in merged.iter_mut().zip(&pred) {
            for p in (0..n).filter(|&p| keep[p]) {
                out[p] = part[p];
            }
        }
        println!("material {label}: {pixels} pixels ({choice})");
    }
    println!("per material: {:.4}", score(&merged));
}

/// `SEGMENT_ONLY`: the found segments' mask pixels, split by the side of `split` they lie on.
fn print_segments(capture: &Capture, inputs: &[usize], split: Option<usize>) {
    let labels = materials::material_labels(
        capture,
        &auto::CaptureInputs::new(capture, inputs, &mut |_| {}).unwrap(),
        1,
    );
    let (g, w) = (&capture.geometry, capture.width());
    let mut counts = [[0usize; 2]; 2];
    for p in (0..g.len()).filter(|&p| g.mask[p]) {
        let label = labels[p].min(1) as usize;
        counts[label][usize::from(split.is_some_and(|s| p % w >= s))] += 1;
    }
    println!(
        "segment 0: {} left, {} right; segment 1: {} left, {} right",
        counts[0][0], counts[0][1], counts[1][0], counts[1][1]
    );
}
