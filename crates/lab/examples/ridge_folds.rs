//! The hybrids' fold scores and test errors at several one-albedo ridges: could `auto`'s folds
//! choose the ridge per capture? (docs/RESULTS.md, "The one-albedo ridge": chosen by the folds instead).
//!
//! ```text
//! cargo run --release -p refshare-lab --example ridge_folds -- DIR K RIDGE...
//! ```
//!
//! The inputs are ER's (farthest-point light picks, seed 1); every other photograph is a test
//! image. Prints one CSV row per (lobe, ridge): fold score, test rel. RMS, test censored.

use refshare::auto::Candidate;
use refshare::registry::{FitSettings, ModelKind};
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
            candidates.push(Candidate::new(&format!("{},{ridge:e}", lobe.name()), settings));
        }
    }
    let probes = refshare_lab::real_bench::fold_probe(&capture, k, &candidates).expect("the probe");
    let name = Path::new(&args[0]).file_name().unwrap().to_string_lossy().to_string();
    for p in probes {
        println!("{name},{k},{},{:.6},{:.6},{:.6}", p.label, p.fold, p.test.0, p.test.1);
    }
}
