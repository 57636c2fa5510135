//! The hybrids' fold scores and test errors at several one-albedo ridges: could `auto`'s folds
//! choose the ridge per capture? (docs/RESULTS.md, "The one-albedo ridge": chosen by the folds instead).
//!
//! ```text
//! cargo run --release -p refshare-lab --example ridge_folds -- DIR K RIDGE...
//! ```
//!
//! The inputs are ER's (farthest-point light picks, seed 1); every other photograph is a test
//! image. Prints one CSV row per (lobe, ridge): fold score, test rel. RMS, test censored.

use refshare::auto::{self, Candidate, CaptureInputs};
use refshare::eval;
use refshare::registry::{FitSettings, ModelKind};
use refshare::screen::ScreenSettings;
use refshare_capture::load_capture;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: ridge_folds DIR K RIDGE...");
        std::process::exit(2);
    }
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let mut candidates = Vec::new();
    for ridge in &args[2..] {
        let ridge: f64 = ridge.parse().expect("a ridge");
        let base = serde_json::json!({"albedo": "global", "ridge": ridge});
        for lobe in [ModelKind::Ward, ModelKind::Lafortune] {
            let settings =
                FitSettings::new(ModelKind::Hybrid).with("lobe", lobe).with("base", base.clone()).seeded(1);
            candidates.push(Candidate {
                label: format!("{},{ridge:e}", lobe.name()),
                settings,
                refines: None,
            });
        }
    }
    let (inputs, tests) = refshare_lab::real_bench::split(&capture, k, 1);
    let on = CaptureInputs::new(&capture, &inputs, &mut |_| {}).expect("samples");
    let trial = auto::trial(&on, &candidates, &ScreenSettings::default(), &mut |_| {}).expect("trial");
    let name = Path::new(&args[0]).file_name().unwrap().to_string_lossy().to_string();
    for (row, fit) in trial.rows.iter().zip(&trial.fits) {
        let Some((model, _)) = fit else { continue };
        let test = eval::evaluate(model.as_ref(), &capture, &tests).expect("evaluate");
        println!(
            "{name},{k},{},{:.6},{:.6},{:.6}",
            row.label, row.held_out_rms, test.relative_rms, test.relative_rms_with_saturated
        );
    }
}
