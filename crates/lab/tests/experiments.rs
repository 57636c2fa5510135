//! The paper's claims at quick sizes: sharing from 5 images beats no sharing
//! from 5 images on S2, and on S1 metallic blue with 12 inputs the RBF model beats Ward and the
//! 6-lobe Lafortune. Each runs a whole experiment through `refshare_lab::experiments::run`, so the
//! CSV, plot and strip it writes are checked too.

use refshare_lab::experiments::{self, results, ExperimentId, ExperimentOptions, Table};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refshare-exp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

const QUICK: ExperimentOptions = ExperimentOptions { quick: true, seed: 0 };

/// Run one quick experiment; check its files exist and the CSV reads back as the table.
fn run(id: ExperimentId, dir: &std::path::Path) -> Table {
    let out = experiments::run(id, &QUICK, dir, &mut |_| {}).unwrap();
    for p in [&out.csv, &out.plot, &out.strip] {
        assert!(std::fs::metadata(p).map(|m| m.len() > 0).unwrap_or(false), "{} missing", p.display());
    }
    assert_eq!(Table::load(&out.csv).unwrap(), out.table, "the CSV is the table");
    out.table
}

#[test]
fn e6_sharing_from_5_images_beats_no_sharing_from_5() {
    let dir = scratch("e6");
    let t = run(ExperimentId::E6, &dir);
    let sharing = t.error("sharing", 5.0).unwrap();
    let no_sharing = t.error("no-sharing", 5.0).unwrap();
    assert!(sharing.is_finite() && sharing > 0.0);
    assert!(sharing < 0.5 * no_sharing, "sharing(5) {sharing} vs no sharing(5) {no_sharing}");
    // More images help no sharing: its error falls from 5 to the largest count.
    let ns = t.series("no-sharing");
    assert!(ns.last().unwrap().1 < ns.first().unwrap().1, "{ns:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn e3_rbf_beats_ward_and_lafortune_on_metallic_blue_from_12_inputs() {
    let dir = scratch("e3");
    let t = run(ExperimentId::E3, &dir);
    let rbf = t.error("rbf", 12.0).unwrap();
    let ward = t.error("ward", 12.0).unwrap();
    let lafortune = t.error("lafortune-6", 12.0).unwrap();
    assert!(rbf < ward && rbf < lafortune, "rbf {rbf}, ward {ward}, lafortune-6 {lafortune}");
    assert_eq!(results::verdict(ExperimentId::E3, &t, true).held, results::Held::Yes);
    // The section written from this folder names the measured numbers and keeps other text.
    let file = dir.join("RESULTS.md");
    std::fs::write(&file, "# Results\n\n## Other\nkept\n").unwrap();
    results::write_results(&dir, &file, "refshare experiment E3 --quick", true).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("## Other\nkept") && text.contains("<!-- BEGIN GENERATED paper"), "{text}");
    assert!(text.contains(&format!("{:.2} %", 100.0 * rbf)), "{text}");
    assert!(dir.join("figures").join("paper-E3.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
