//! Could a 50/50 blend of two of `auto`'s candidates predict new lights better than either, and
//! would `auto`'s folds see it? Per candidate: fold score (censored, pooled) and test error; per
//! pair: the blend's fold score and test error.
//!
//! ```text
//! cargo run --release -p refshare-lab --example blend_check -- DIR K
//! ```

use refshare::auto;
use refshare::eval::{self, ErrorSums};
use refshare::registry::{self, FitReport};
use refshare_capture::load_capture;
use std::path::Path;

type Images = Vec<Vec<[f32; 3]>>;

fn blend(a: &Images, b: &Images) -> Images {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| [0, 1, 2].map(|c| 0.5 * p[c] + 0.5 * q[c])).collect())
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let candidates = auto::default_candidates(1);
    let (inputs, tests) = refshare_lab::real_bench::split(&capture, k, 1);
    let on = auto::CaptureInputs::new(&capture, &inputs, &mut |_| {}).unwrap();
    let folds = inputs.len().min(auto::MAX_FOLDS);
    let name = Path::new(&args[0]).file_name().unwrap().to_string_lossy().to_string();
    // Per candidate: held-out predictions of every input (input order), test predictions.
    let mut kept: Vec<(String, Images, Images)> = Vec::new();
    for c in &candidates {
        let settings = registry::FitSettings { samples: auto::sample_options(), ..c.settings.clone() };
        let mut held_pred = vec![Vec::new(); inputs.len()];
        let folded = auto::for_each_fold(&on, &settings, folds, &mut |model, j| {
            held_pred[j] = on.predict(model, j)?;
            Ok(())
        });
        if folded.is_err() {
            println!("{name},{k},{},fold failed", c.label);
            continue;
        }
        let model = registry::fit_samples(
            auto::Inputs::samples(&on),
            &settings,
            &mut FitReport::default(),
            &mut |_| {},
        )
        .unwrap();
        let test_pred = eval::predict(model.as_ref(), &capture, &tests).unwrap();
        kept.push((c.label.clone(), held_pred, test_pred));
    }
    let fold_score = |pred: &Images| {
        let mut total = ErrorSums::default();
        for (j, p) in pred.iter().enumerate() {
            total.merge(&eval::image_sums(&capture, inputs[j], p).censored);
        }
        total.relative_rms()
    };
    let test_score = |pred: &Images| {
        let r = eval::score(&capture, &tests, pred).unwrap();
        (r.relative_rms, r.relative_rms_with_saturated)
    };
    for (label, held, test) in &kept {
        let (t, s) = test_score(test);
        println!("{name},{k},{label},,{:.4},{t:.4},{s:.4}", fold_score(held));
    }
    for a in 0..kept.len() {
        for b in a + 1..kept.len() {
            let (t, s) = test_score(&blend(&kept[a].2, &kept[b].2));
            let f = fold_score(&blend(&kept[a].1, &kept[b].1));
            println!("{name},{k},{},{},{f:.4},{t:.4},{s:.4}", kept[a].0, kept[b].0);
        }
    }
}
