//! `refshare experiment E2|E3|E4|E5|E6|E7|all --out DIR [--quick] [--seed S] [--write-results FILE]`:
//! run the paper's experiments (docs/protocol.md E2–E7), one progress bar each; every experiment writes
//! `DIR/<id>/series.csv`, `plot.png` and `strip.png`. `--write-results` then judges every claim
//! from the CSVs found in DIR and rewrites its generated block in FILE (other
//! sections are kept), copying the plots next to it under `figures/`.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare_lab::experiments::{self, results, ExperimentOptions, Target};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `refshare experiment`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which experiment.
    #[arg(value_enum, ignore_case = true)]
    pub id: Target,
    /// Output folder (one subfolder per experiment).
    #[arg(long)]
    pub out: PathBuf,
    /// Reduced sizes (48-px images, short sweeps) for CI: `all` in about a minute. ER: K = 5
    /// only, no dense anchors.
    #[arg(long)]
    pub quick: bool,
    /// Seed of every random choice [default: 0; ER: 1, the seed of the published ER table].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Rewrite the generated block (`paper` or `er`) of this markdown file (e.g. docs/RESULTS.md)
    /// from the CSVs in --out; plots are copied to `figures/` beside it.
    #[arg(long = "write-results")]
    pub write_results: Option<PathBuf>,
    /// ER only: a DiLiGenT object's folder (repeatable) [default: ../shared/data/diligent-ball,
    /// -cat and -reading].
    #[arg(long)]
    pub data: Vec<PathBuf>,
    /// ER only: numbers of input images, comma-separated [default: 3,5,10].
    #[arg(long = "k", value_delimiter = ',')]
    pub ks: Option<Vec<usize>>,
    /// ER only: skip the dense anchors (6 fits per object and anchor).
    #[arg(long = "no-anchors")]
    pub no_anchors: bool,
    /// Run nothing: only rewrite --write-results from the CSVs already in --out (E2-E7).
    #[arg(long = "report-only", requires = "write_results")]
    pub report_only: bool,
}

/// Run `refshare experiment`.
pub fn run(args: Args) -> Result<()> {
    if args.id == Target::Er {
        return run_er(&args);
    }
    let ids = args.id.experiments();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out: cannot create {}", args.out.display()))?;
    let opts = ExperimentOptions { quick: args.quick, seed: args.seed.unwrap_or(0) };
    let start = Instant::now();
    for id in ids.into_iter().filter(|_| !args.report_only) {
        let bar = util::Progress::new(1, id.name());
        let mut on = |p: &experiments::Progress| {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
            if !p.message.is_empty() {
                bar.stage(&p.message);
            }
        };
        let out = experiments::run(id, &opts, &args.out, &mut on)?;
        bar.finish();
        let verdict = results::verdict(id, &out.table, opts.quick);
        println!(
            "{id} {:<52} {:>7.1} s  {}  -> {}",
            id.title(),
            out.seconds,
            verdict.held.label(),
            out.csv.parent().unwrap_or(&args.out).display()
        );
        println!("   {}", verdict.ours);
    }
    println!("done in {:.1} s", start.elapsed().as_secs_f64());
    if let Some(file) = &args.write_results {
        let command = format!(
            "cargo run --release -p refshare-cli -- experiment {} --out {}{} --seed {} --write-results {}",
            clap::ValueEnum::to_possible_value(&args.id).map_or(String::new(), |v| v.get_name().to_string()),
            args.out.display(),
            if args.quick { " --quick" } else { "" },
            opts.seed,
            file.display()
        );
        results::write_results(&args.out, file, &command, opts.quick)?;
        println!("wrote the paper block of {}", file.display());
    }
    Ok(())
}

/// `refshare experiment ER --out DIR [--data DIR] [--seed S] [--write-results FILE]`: the
/// real-photograph benchmark (refshare_lab::real_bench) on the DiLiGenT ball.
/// `../shared/data` beside the working directory, else beside the repository this binary was
/// built from (so that `experiment ER` runs from any folder of the checkout).
fn default_shared_data() -> PathBuf {
    let here = PathBuf::from("../shared/data");
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if here.is_dir() || !repo.is_dir() {
        here
    } else {
        repo
    }
}

fn run_er(args: &Args) -> Result<()> {
    use refshare_lab::real_bench::{self, ErOptions};
    let data: Vec<PathBuf> = if args.data.is_empty() {
        let shared = default_shared_data();
        ["ball", "cat", "reading"].iter().map(|o| shared.join(format!("diligent-{o}"))).collect()
    } else {
        args.data.clone()
    };
    if let Some(missing) = data.iter().find(|d| !d.is_dir()) {
        bail!(
            "--data: {} is not a folder: ER needs DiLiGenT objects' photographs (pass --data DIR, repeatable)",
            missing.display()
        );
    }
    let seed = args.seed.unwrap_or(1);
    let defaults = ErOptions::new(data.clone());
    // --quick: one K (5) and no dense anchors, a few minutes instead of a quarter of an hour.
    let quick_ks = args.quick.then(|| vec![5]);
    let opts = ErOptions {
        seed,
        ks: args.ks.clone().or(quick_ks).unwrap_or(defaults.ks.clone()),
        anchors: !args.no_anchors && !args.quick,
        ..defaults
    };
    if args.quick {
        eprintln!("ER --quick: K = {:?}, no dense anchors", opts.ks);
    }
    let bar = util::Progress::new(0, "ER");
    let out = real_bench::run(&opts, &args.out, &mut |line| bar.stage(line))?;
    bar.finish();
    for row in &out.rows {
        println!(
            "ER {:<8} k={:<2} {:<32} rel. RMS {:.4}  PSNR {:.2} dB  (with saturated, censored: {:.4})  fit {:.2} s",
            row.object, row.k, row.method, row.eval.relative_rms, row.eval.psnr, row.eval.relative_rms_with_saturated, row.fit_seconds
        );
    }
    for a in &out.anchors {
        println!("ER {:<8} dense anchor {:<20} rel. RMS {:.4}", a.object, a.method, a.eval.relative_rms);
    }
    println!("ER done in {:.1} s -> {}", out.seconds, args.out.join("ER").display());
    if let Some(file) = &args.write_results {
        let data_flags: Vec<String> = data.iter().map(|d| format!("--data {}", d.display())).collect();
        let ks: Vec<String> = opts.ks.iter().map(|k| k.to_string()).collect();
        let command = format!(
            "refshare experiment ER {} --k {} --seed {seed}{} --out {} --write-results {}",
            data_flags.join(" "),
            ks.join(","),
            if opts.anchors { "" } else { " --no-anchors" },
            args.out.display(),
            file.display()
        );
        real_bench::write_results(&out, &args.out, file, &command)?;
        println!("wrote the ER block of {}", file.display());
    }
    Ok(())
}
