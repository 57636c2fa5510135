//! The per-pixel diffuse base's fold score and test error at several albedo priors (pseudo-samples
//! towards the surface's one albedo): would `auto`'s folds see what the prior does on new lights?
//!
//! ```text
//! cargo run --release -p refshare-lab --example prior_folds -- DIR K PRIOR[@RADIUS]...
//! ```

use refshare::auto::Candidate;
use refshare::registry::{FitSettings, ModelKind};
use refshare_capture::load_capture;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: prior_folds DIR K PRIOR[@RADIUS]...");
        std::process::exit(2);
    }
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let mut candidates = Vec::new();
    for setting in &args[2..] {
        // PRIOR or PRIOR@RADIUS (the window's half-width; none: the whole surface).
        let (prior, radius) = setting.split_once('@').unwrap_or((setting, "1"));
        let number = |v: &str| v.parse::<f64>().unwrap_or_else(|_| panic!("{setting}: not PRIOR[@RADIUS]"));
        let settings = FitSettings::new(ModelKind::DiffuseBase)
            .with("albedo_prior", number(prior))
            .with("albedo_prior_radius", number(radius))
            .seeded(1);
        candidates.push(Candidate::new(setting, settings));
    }
    let probes = refshare_lab::real_bench::fold_probe(&capture, k, &candidates).expect("the probe");
    let name = Path::new(&args[0]).file_name().unwrap().to_string_lossy().to_string();
    for p in probes {
        println!("{name},{k},{},{:.4},{:.4},{:.4}", p.label, p.fold, p.test.0, p.test.1);
    }
}
