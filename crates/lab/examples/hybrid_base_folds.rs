//! The hybrids over a per-pixel albedo (with `auto`'s albedo prior) against the one-albedo hybrids
//! and the per-pixel diffuse base: fold score and test error at ER's split, one CSV line each.
//! A negative result (docs/RESULTS.md, "The albedo prior"): the folds pick them where they predict
//! worse, so they are not among `auto`'s candidates.
//!
//! ```text
//! cargo run --release -p refshare-lab --example hybrid_base_folds -- DIR K
//! ```

use refshare::auto::{self, Candidate, ALBEDO_PRIOR, ALBEDO_PRIOR_RADIUS};
use refshare::registry::{FitSettings, ModelKind};
use refshare::sharing::diffuse_base::DiffuseBaseParams;
use refshare_capture::load_capture;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 2 {
        eprintln!("usage: hybrid_base_folds DIR K");
        std::process::exit(2);
    }
    let capture = load_capture(Path::new(&args[0])).expect("a capture");
    let k: usize = args[1].parse().expect("K is a number");
    let prior_base = DiffuseBaseParams {
        albedo_prior: Some(ALBEDO_PRIOR),
        albedo_prior_radius: Some(ALBEDO_PRIOR_RADIUS),
        ..Default::default()
    };
    let hybrid = |lobe: ModelKind, base: &DiffuseBaseParams| {
        FitSettings::new(ModelKind::Hybrid).with("lobe", lobe).with("base", base).seeded(1)
    };
    // auto's own per-pixel candidate and its variant, then the hybrids over the one-albedo and
    // over the prior's base (every one validated: none refines another here).
    let ours = auto::default_candidates(1);
    let by = |pick: &dyn Fn(&Candidate) -> bool, label: &str| {
        let c = ours.iter().find(|c| pick(c)).expect("auto has it");
        Candidate::new(label, c.settings.clone())
    };
    let candidates = vec![
        by(&|c| c.refines.is_none() && c.stands_in_for.is_none(), "per-pixel"),
        by(&|c| c.stands_in_for.is_some(), "prior"),
        Candidate::new("ward+one", hybrid(ModelKind::Ward, &DiffuseBaseParams::global())),
        Candidate::new("lafortune+one", hybrid(ModelKind::Lafortune, &DiffuseBaseParams::global())),
        Candidate::new("ward+prior", hybrid(ModelKind::Ward, &prior_base)),
        Candidate::new("lafortune+prior", hybrid(ModelKind::Lafortune, &prior_base)),
    ];
    let probes = refshare_lab::real_bench::fold_probe(&capture, k, &candidates).expect("the probe");
    let name = Path::new(&args[0]).file_name().unwrap().to_string_lossy().to_string();
    for p in probes {
        println!("{name},{k},{},{:.4},{:.4},{:.4}", p.label, p.fold, p.test.0, p.test.1);
    }
}
