//! The screen of `auto` on one kind's fit, with the error on the test photographs: what the fit
//! report would say if that fit were one of `auto`'s candidates (docs/RESULTS.md, "auto's screen").
//!
//! ```text
//! cargo run --release -p refshare-lab --example screen_check -- DIR K KIND [KEY=JSON ...]
//! ```
//!
//! The inputs are ER's (farthest-point light picks, seed 1); every other photograph is a test
//! image. `KEY=JSON` are the kind's settings (`albedo='"global"'`, `anchor_radius=0`).

use refshare::auto::{CaptureInputs, Inputs};
use refshare::eval;
use refshare::registry::{self, FitReport, FitSettings, ModelKind};
use refshare::screen::{screen, ScreenSettings};
use refshare_capture::load_capture;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: screen_check DIR K KIND [KEY=JSON ...]");
        std::process::exit(2);
    }
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let kind = ModelKind::from_name(&args[2]).expect("a kind");
    let mut settings = FitSettings::new(kind).seeded(1);
    for pair in &args[3..] {
        let (key, value) = pair.split_once('=').expect("KEY=JSON");
        settings = settings.with(key, serde_json::from_str::<serde_json::Value>(value).expect("JSON value"));
    }
    let (inputs, tests) = refshare_lab::real_bench::split(&capture, k, 1);
    let on = CaptureInputs::new(&capture, &inputs, &mut |_| {}).expect("samples");
    let settings = FitSettings { samples: on.sample_options(), ..settings };
    let mut report = FitReport::default();
    let model = registry::fit_samples(on.samples(), &settings, &mut report, &mut |_| {}).expect("fit");
    let result = screen(model.as_ref(), on.samples(), &ScreenSettings::default());
    let test = eval::evaluate(model.as_ref(), &capture, &tests).expect("evaluate");
    println!("{} k={k} {}: {}", args[0], args[2..].join(" "), result.line());
    println!("  test rel. RMS {:.4} over {} photographs", test.relative_rms, tests.len());
}
