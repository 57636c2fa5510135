//! Benchmark of the RBF engine: evaluation throughput per SIMD path, direct fit time, greedy fit
//! time and peak memory, and scipy's `RBFInterpolator` on the same points (when available).
//!
//! `cargo bench -p refshare-rbf -- [--json] [--quick] [--only eval,fit,greedy,scipy] [--setup-scipy]`
//! `--setup-scipy` (or `REFSHARE_SETUP_SCIPY=1`) creates `.venv` with scipy if it is missing.
//! Prints a table (or one JSON object with `--json`). Medians of several runs.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use refshare_rbf::{fit_greedy, GreedyOptions, Interpolant, SimdPath, SplitMix64};

fn smooth5(q: &[f64]) -> f64 {
    let s: f64 = q.iter().enumerate().map(|(j, x)| (1.0 + 0.5 * j as f64) * x).sum();
    (2.0 * s).sin() + 0.5 * (q[0] - q[q.len() - 1]).powi(2)
}

fn random(rng: &mut SplitMix64, len: usize) -> Vec<f64> {
    (0..len).map(|_| rng.unit_f64()).collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Peak resident memory (VmHWM) in MiB, and a reset of it (Linux: `5 > /proc/self/clear_refs`).
fn peak_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
/// CPU seconds (user + system) this process has used, from /proc/self/stat (100 ticks/s).
/// The machine is shared: `pairs / cpu_seconds × threads` estimates the rate on idle cores.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    let Some(after) = s.rfind(')').map(|i| &s[i + 2..]) else { return f64::NAN };
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(11) + ticks(12)) / 100.0
}

fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

struct Args {
    json: bool,
    quick: bool,
    only: Vec<String>,
    setup_scipy: bool,
}

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut args = Args {
        json: argv.iter().any(|a| a == "--json"),
        quick: argv.iter().any(|a| a == "--quick"),
        only: vec!["eval".into(), "grouped".into(), "fit".into(), "greedy".into(), "scipy".into()],
        setup_scipy: argv.iter().any(|a| a == "--setup-scipy")
            || std::env::var("REFSHARE_SETUP_SCIPY").is_ok_and(|v| v == "1"),
    };
    if let Some(i) = argv.iter().position(|a| a == "--only") {
        if let Some(list) = argv.get(i + 1) {
            args.only = list.split(',').map(String::from).collect();
        }
    }
    let mut json = Vec::new();
    println!("threads: {}, SIMD paths available: {:?}", rayon::current_num_threads(), SimdPath::available());
    let mut best_5d = None;
    if args.only.iter().any(|s| s == "eval") {
        best_5d = bench_eval(&args, &mut json);
    }
    if args.only.iter().any(|s| s == "grouped") {
        bench_grouped(&args, &mut json);
    }
    if args.only.iter().any(|s| s == "fit") {
        bench_fit(&args, &mut json);
    }
    if args.only.iter().any(|s| s == "greedy") {
        bench_greedy(&args, &mut json);
    }
    if args.only.iter().any(|s| s == "scipy") {
        bench_scipy(&args, best_5d, &mut json);
    }
    if args.json {
        println!("{{{}}}", json.join(","));
    }
}

/// Evaluation pairs/s for d = 3, 5 and N = 1000, 2000, 5000 on 262,144 queries, every path.
fn bench_eval(args: &Args, json: &mut Vec<String>) -> Option<f64> {
    let m = 262_144;
    let runs = if args.quick { 3 } else { 7 };
    println!("\n== evaluation, {m} queries, f32, median of {runs} ==");
    println!("{:>3} {:>6} {:>10} {:>14} {:>10} {:>16}", "d", "N", "path", "pairs/s", "ms", "pairs/cpu-s×thr");
    let mut rows = Vec::new();
    let mut best_5d = None;
    for dim in [3, 5] {
        for n in [1000, 2000, 5000] {
            let mut rng = SplitMix64::new(dim as u64 * 1000 + n as u64);
            let pts = random(&mut rng, n * dim);
            let vals: Vec<f64> = pts.chunks(dim).map(smooth5).collect();
            let f = Interpolant::fit(&pts, dim, &vals, 1, &vec![1.0; dim], 0.0).expect("fit");
            let ev = f.evaluator();
            let q: Vec<f32> = random(&mut rng, m * dim).iter().map(|&x| x as f32).collect();
            let mut out = vec![0.0f32; m];
            for path in SimdPath::available() {
                ev.eval_with(path, &q, &mut out); // warm-up
                let cpu0 = cpu_seconds();
                let times: Vec<f64> = (0..runs)
                    .map(|_| {
                        let t = Instant::now();
                        ev.eval_with(path, &q, &mut out);
                        t.elapsed().as_secs_f64()
                    })
                    .collect();
                let cpu = cpu_seconds() - cpu0;
                let cpu_rate = (n * m * runs) as f64 / cpu * rayon::current_num_threads() as f64;
                let t = median(times);
                let rate = (n * m) as f64 / t;
                if dim == 5 && n == 5000 && path == SimdPath::available()[0] {
                    best_5d = Some(rate);
                }
                println!(
                    "{dim:>3} {n:>6} {:>10} {rate:>14.3e} {:>10.2} {cpu_rate:>16.3e}",
                    format!("{path:?}"),
                    t * 1e3
                );
                rows.push(format!(
                    "{{\"dim\":{dim},\"centres\":{n},\"path\":\"{path:?}\",\"pairs_per_s\":{rate},\"seconds\":{t},\"pairs_per_cpu_s_times_threads\":{cpu_rate}}}"
                ));
            }
        }
    }
    json.push(format!("\"eval\":[{}]", rows.join(",")));
    best_5d
}

/// Queries in runs sharing their first 2 of 5 coordinates (a surface point's many directions):
/// the plain evaluation against `eval_grouped`, 2000 centres, 3 channels, same queries.
fn bench_grouped(args: &Args, json: &mut Vec<String>) {
    let (m, n, dim, ch, shared) = (262_144, 2000, 5, 3, 2);
    let runs = if args.quick { 3 } else { 7 };
    let mut rng = SplitMix64::new(77);
    let pts = random(&mut rng, n * dim);
    let vals: Vec<f64> = pts.chunks(dim).flat_map(|q| [smooth5(q), q[0], q[4]]).collect();
    let f = Interpolant::fit(&pts, dim, &vals, ch, &vec![1.0; dim], 0.0).expect("fit");
    let ev = f.evaluator();
    println!("\n== grouped evaluation: d = {dim}, N = {n}, {ch} channels, {m} queries, first {shared} coordinates shared, median of {runs} ==");
    println!("{:>8} {:>14} {:>14} {:>10} {:>14}", "run", "plain pairs/s", "grouped", "ratio", "max |diff|");
    let mut rows = Vec::new();
    for run in [32, 256, 1024] {
        let q: Vec<f32> = (0..m / run)
            .flat_map(|_| {
                let xy = [rng.unit_f64() as f32, rng.unit_f64() as f32];
                (0..run).flat_map(|_| [xy[0], xy[1], 0.0, 0.0, 0.0]).collect::<Vec<f32>>()
            })
            .collect();
        let mut q = q;
        for i in 0..m {
            for j in shared..dim {
                q[i * dim + j] = rng.unit_f64() as f32;
            }
        }
        let (mut plain, mut grouped) = (vec![0.0f32; m * ch], vec![0.0f32; m * ch]);
        let time = |f: &mut dyn FnMut()| {
            f();
            median(
                (0..runs)
                    .map(|_| {
                        let t = Instant::now();
                        f();
                        t.elapsed().as_secs_f64()
                    })
                    .collect(),
            )
        };
        let t_plain = time(&mut || ev.eval(&q, &mut plain));
        let t_grouped = time(&mut || ev.eval_grouped(shared, &q, &mut grouped));
        let diff = plain.iter().zip(&grouped).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        let pairs = (n * m) as f64;
        println!(
            "{run:>8} {:>14.3e} {:>14.3e} {:>10.2} {diff:>14.1e}",
            pairs / t_plain,
            pairs / t_grouped,
            t_plain / t_grouped
        );
        rows.push(format!("{{\"run\":{run},\"plain_s\":{t_plain},\"grouped_s\":{t_grouped}}}"));
    }
    json.push(format!("\"grouped\":[{}]", rows.join(",")));
}

/// Direct fit time in 5-D.
fn bench_fit(args: &Args, json: &mut Vec<String>) {
    let sizes: &[usize] = if args.quick { &[500, 1000, 2000] } else { &[500, 1000, 2000, 5000, 10_000] };
    println!("\n== direct fit, 5-D, null-space Cholesky (faer) ==");
    println!("{:>6} {:>10}", "N", "seconds");
    let mut rows = Vec::new();
    for &n in sizes {
        let mut rng = SplitMix64::new(n as u64);
        let pts = random(&mut rng, n * 5);
        let vals: Vec<f64> = pts.chunks(5).map(smooth5).collect();
        let reps = if n <= 2000 { 3 } else { 1 };
        let times: Vec<f64> = (0..reps)
            .map(|_| {
                let t = Instant::now();
                let f = Interpolant::fit(&pts, 5, &vals, 1, &[1.0; 5], 0.0).expect("fit");
                std::hint::black_box(f);
                t.elapsed().as_secs_f64()
            })
            .collect();
        let t = median(times);
        println!("{n:>6} {t:>10.3}");
        rows.push(format!("{{\"centres\":{n},\"seconds\":{t}}}"));
    }
    json.push(format!("\"fit\":[{}]", rows.join(",")));
}

/// Greedy fit of ~500k samples of a smooth 5-D function to 2000 and 5000 centres.
fn bench_greedy(args: &Args, json: &mut Vec<String>) {
    let n = if args.quick { 100_000 } else { 500_000 };
    let mut rng = SplitMix64::new(42);
    let pts = random(&mut rng, n * 5);
    let vals: Vec<f64> = pts.chunks(5).map(smooth5).collect();
    let w: Vec<f64> = (0..n).map(|_| 0.3 + 0.7 * rng.unit_f64()).collect();
    println!("\n== greedy fit, {n} samples, 5-D ==");
    println!(
        "{:>8} {:>7} {:>10} {:>12} {:>12} {:>10}",
        "centres", "rounds", "seconds", "w. RMS", "max", "peak MiB"
    );
    let mut rows = Vec::new();
    for target in [2000, 5000] {
        reset_peak();
        let opts = GreedyOptions { max_centres: target, ..GreedyOptions::default() };
        let t = Instant::now();
        let fit = fit_greedy(&pts, 5, &vals, 1, &w, &[1.0; 5], &opts, &mut |_| {}).expect("greedy");
        let secs = t.elapsed().as_secs_f64();
        let peak = peak_mib().unwrap_or(f64::NAN);
        let last = fit.rounds.last().unwrap();
        println!(
            "{:>8} {:>7} {secs:>10.2} {:>12.3e} {:>12.3e} {peak:>10.0}",
            last.centres,
            fit.rounds.len(),
            last.weighted_rms,
            last.max_abs
        );
        rows.push(format!(
            "{{\"samples\":{n},\"centres\":{},\"rounds\":{},\"seconds\":{secs},\"weighted_rms\":{},\"max_abs\":{},\"peak_mib\":{peak}}}",
            last.centres,
            fit.rounds.len(),
            last.weighted_rms,
            last.max_abs
        ));
    }
    json.push(format!("\"greedy\":[{}]", rows.join(",")));
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// scipy `RBFInterpolator(kernel='linear', degree=1)` on the same 5-D, 5000-centre problem.
fn bench_scipy(args: &Args, best_5d: Option<f64>, json: &mut Vec<String>) {
    let root = repo_root();
    let venv_python = root.join(".venv/bin/python");
    let has = |py: &Path| {
        Command::new(py).args(["-c", "import scipy, numpy"]).output().is_ok_and(|o| o.status.success())
    };
    if args.setup_scipy && !(venv_python.exists() && has(&venv_python)) {
        println!("\nsetting up .venv with scipy (asked by --setup-scipy / REFSHARE_SETUP_SCIPY=1)...");
        let venv_ok = venv_python.exists()
            || Command::new("python3")
                .args(["-m", "venv"])
                .arg(root.join(".venv"))
                .status()
                .is_ok_and(|s| s.success());
        let pip_ok = venv_ok
            && Command::new(root.join(".venv/bin/pip"))
                .args(["install", "-q", "scipy", "numpy"])
                .status()
                .is_ok_and(|s| s.success());
        if !pip_ok {
            println!("venv setup failed");
        }
    }
    let python = if venv_python.exists() { venv_python } else { PathBuf::from("python3") };
    let has_scipy = has(&python);
    println!("\n== scipy RBFInterpolator(kernel='linear', degree=1), 5-D, 5000 centres ==");
    if !has_scipy {
        println!("skipped: no python3 with scipy (run with --setup-scipy to create .venv)");
        json.push("\"scipy\":null".into());
        return;
    }
    let (dim, n, m) = (5, 5000, if args.quick { 4096 } else { 16_384 });
    let mut rng = SplitMix64::new(5005);
    let pts = random(&mut rng, n * dim);
    let vals: Vec<f64> = pts.chunks(dim).map(smooth5).collect();
    let q = random(&mut rng, m * dim);
    let dir = std::env::temp_dir().join(format!("refshare-scipy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let write = |name: &str, data: &[u8]| std::fs::write(dir.join(name), data).expect("write");
    let f64s = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    write("centres.f64", &f64s(&pts));
    write("values.f64", &f64s(&vals));
    write("queries.f64", &f64s(&q));
    write("meta.json", format!("{{\"dim\":{dim},\"n\":{n},\"queries\":{m}}}").as_bytes());
    let t = Instant::now();
    let f = Interpolant::fit(&pts, dim, &vals, 1, &[1.0; 5], 0.0).expect("fit");
    let rust_fit = t.elapsed().as_secs_f64();
    let qf: Vec<f32> = q.iter().map(|&x| x as f32).collect();
    let mut out = vec![0.0f32; m];
    f.evaluator().eval(&qf, &mut out);
    write("rust.f32", &out.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>());
    let script = root.join("scripts/scipy_bench.py");
    let output = Command::new(&python).arg(script).arg(&dir).output().expect("run scipy_bench.py");
    let _ = std::fs::remove_dir_all(&dir);
    let text = String::from_utf8_lossy(&output.stdout).trim().to_string();
    if !output.status.success() {
        println!("scipy_bench.py failed: {}", String::from_utf8_lossy(&output.stderr));
        return;
    }
    let field = |name: &str| -> Option<f64> {
        let key = format!("\"{name}\": ");
        let start = text.find(&key)? + key.len();
        let rest = &text[start..];
        rest[..rest.find([',', '}'])?].trim().parse().ok()
    };
    let (sfit, srate) = (field("fit_s").unwrap_or(f64::NAN), field("pairs_per_s").unwrap_or(f64::NAN));
    println!(
        "scipy: fit {sfit:.3} s, eval {srate:.3e} pairs/s; max |scipy − rust f32| = {:.2e}",
        field("max_abs_diff_vs_rust").unwrap_or(f64::NAN)
    );
    println!("rust : fit {rust_fit:.3} s (ratio {:.1}×)", sfit / rust_fit);
    if let Some(rate) = best_5d {
        println!("rust : eval {rate:.3e} pairs/s (5-D, N = 5000): {:.0}× scipy", rate / srate);
    }
    json.push(format!(
        "\"scipy\":{{\"raw\":{text},\"rust_fit_s\":{rust_fit},\"rust_pairs_per_s\":{}}}",
        best_5d.unwrap_or(f64::NAN)
    ));
}
