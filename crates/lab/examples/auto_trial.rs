//! What `auto` saw and what each candidate and baseline does on the test photographs, for
//! choosing auto's constants by leave-one-object-out (docs/RESULTS.md, "auto's screen"):
//!
//! ```text
//! cargo run --release -p refshare-lab --example auto_trial -- OUT.csv K[,K...] DIR [DIR...]
//! ```
//!
//! One CSV row per (object, k, method): the fold score and noise, the screen's measurements (auto's
//! candidates only) and the relative RMS error on every photograph that is not an input. The
//! inputs are ER's (farthest-point light picks, seed 1). A line per row goes to stderr.

use refshare::auto::{self, Trial};
use refshare::eval;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::screen::ScreenSettings;
use refshare_capture::{load_capture, spread_lights};
use std::fmt::Write as _;
use std::path::PathBuf;

const SEED: u64 = 1;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: auto_trial OUT.csv K[,K...] DIR [DIR...]");
        std::process::exit(2);
    }
    let out = PathBuf::from(&args[0]);
    let ks: Vec<usize> = args[1].split(',').map(|k| k.parse().expect("K is a number")).collect();
    let mut csv = String::from(
        "object,k,method,fold_rms,noise,over_radiance,worst_ratio,over_albedo,albedo_p99,albedo_limit,rejected,chosen,test_rms,test_rms_sat,seconds\n",
    );
    for dir in &args[2..] {
        let capture = load_capture(std::path::Path::new(dir)).expect("a capture");
        let object = PathBuf::from(dir).file_name().unwrap().to_string_lossy().into_owned();
        let all: Vec<usize> = (0..capture.images.len()).collect();
        for &k in &ks {
            let inputs = spread_lights(&capture, &all, k, SEED);
            let tests: Vec<usize> = all.iter().copied().filter(|i| !inputs.contains(i)).collect();
            let t = std::time::Instant::now();
            let candidates = auto::default_candidates(SEED);
            let Trial { mut rows, fits, .. } =
                auto::trial(&capture, &inputs, &candidates, &ScreenSettings::default(), &mut |_| {})
                    .expect("auto's trial");
            let seconds = t.elapsed().as_secs_f64();
            let (chosen, reason) = auto::choose(&mut rows);
            eprintln!("{object} k={k}: {reason}");
            for (i, (row, fit)) in rows.iter().zip(&fits).enumerate() {
                let Some((model, _)) = fit else { continue };
                let ev = eval::evaluate(model.as_ref(), &capture, &tests).expect("evaluate");
                let s = row.screen.clone().unwrap_or_default();
                let line = format!(
                    "{object},{k},{},{:.5},{:.5},{:.5},{:.4},{:.5},{:.4},{:.4},{},{},{:.5},{:.5},{seconds:.1}",
                    row.label.replace(',', ";"),
                    row.held_out_rms,
                    row.noise,
                    s.over_radiance,
                    s.worst_ratio,
                    s.over_albedo,
                    s.albedo_p99,
                    s.albedo_limit,
                    s.rejected.is_some(),
                    chosen == Some(i),
                    ev.relative_rms,
                    ev.relative_rms_with_saturated
                );
                eprintln!("  {line}");
                writeln!(csv, "{line}").unwrap();
            }
            for (label, settings) in baselines() {
                let t = std::time::Instant::now();
                let row = match registry::fit(&capture, &inputs, &settings, &mut |_| {}) {
                    Ok((model, _)) => {
                        let ev = eval::evaluate(model.as_ref(), &capture, &tests).expect("evaluate");
                        (ev.relative_rms, ev.relative_rms_with_saturated)
                    }
                    Err(e) => {
                        eprintln!("  {label} failed: {e}");
                        (f64::INFINITY, f64::INFINITY)
                    }
                };
                let line = format!(
                    "{object},{k},{label},,,,,,,,,,{:.5},{:.5},{:.1}",
                    row.0,
                    row.1,
                    t.elapsed().as_secs_f64()
                );
                eprintln!("  {line}");
                writeln!(csv, "{line}").unwrap();
            }
            std::fs::write(&out, &csv).expect("write the CSV");
        }
    }
}

/// The baselines `auto` is judged against, each with its own cast-shadow default.
fn baselines() -> Vec<(&'static str, FitSettings)> {
    let s = |kind: ModelKind| {
        let mut f = FitSettings::new(kind).seeded(SEED);
        f.samples.cast_shadows = registry::predicts_cast_shadows(&f).expect("built-in settings");
        f
    };
    vec![
        ("lambertian (per point)", s(ModelKind::Lambertian)),
        ("ward", s(ModelKind::Ward)),
        ("cook-torrance", s(ModelKind::CookTorrance)),
        ("lafortune (3 lobes)", s(ModelKind::Lafortune)),
        ("no sharing", s(ModelKind::NoSharing)),
    ]
}
