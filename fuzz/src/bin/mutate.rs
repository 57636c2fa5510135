//! Deterministic, libFuzzer-free driver for the harnesses in `refshare_fuzz` (the fallback when
//! cargo-fuzz / a nightly-capable toolchain is unavailable, and a cheap replay tool).
//!
//! ```text
//! cargo run --release --no-default-features --bin mutate -- TARGET [SECONDS] [SEED]
//! cargo run --release --no-default-features --bin mutate -- TARGET --replay FILE...
//! ```
//!
//! It reads the seeds in `corpus/TARGET/`, applies stacks of 1–8 random byte-level mutations
//! (bit flips, interesting values, ASCII digits, deletions, duplications, insertions,
//! truncation, splicing two seeds) with a seeded xorshift generator, and calls the harness under
//! `catch_unwind`. Every input that panics is written to `artifacts/TARGET/crash-<hash>` and
//! counted; the exit status is 1 when any did. Without coverage feedback it finds only shallow
//! bugs, which is what it is for: a reproducible smoke run, not a replacement for libFuzzer.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// xorshift64*: small, fast, and the same sequence on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const INTERESTING: [&[u8]; 14] = [
    b"0",
    b"-1",
    b"1e308",
    b"-1e308",
    b"NaN",
    b"4294967296",
    b"18446744073709551615",
    b"null",
    b"[]",
    b"{}",
    b"\"\"",
    &[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x7f],
    &[0, 0, 0, 0],
    &[0x80, 0, 0, 0],
];

fn mutate(rng: &mut Rng, input: &mut Vec<u8>, other: &[u8]) {
    let len = input.len();
    match rng.below(9) {
        0 if len > 0 => {
            let i = rng.below(len);
            input[i] ^= 1 << rng.below(8);
        }
        1 if len > 0 => {
            let i = rng.below(len);
            input[i] = rng.next() as u8;
        }
        2 => {
            let v = INTERESTING[rng.below(INTERESTING.len())];
            let at = rng.below(len + 1);
            let end = (at + rng.below(v.len() + 1)).min(len);
            input.splice(at..end, v.iter().copied());
        }
        3 if len > 0 => {
            let at = rng.below(len);
            let end = (at + 1 + rng.below(16)).min(len);
            input.drain(at..end);
        }
        4 if len > 0 => {
            let at = rng.below(len);
            let end = (at + 1 + rng.below(64)).min(len);
            let copy: Vec<u8> = input[at..end].to_vec();
            let to = rng.below(len + 1);
            input.splice(to..to, copy);
        }
        5 => {
            let at = rng.below(len + 1);
            let n = 1 + rng.below(8);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            input.splice(at..at, bytes);
        }
        6 if len > 0 => input.truncate(rng.below(len)),
        7 if !other.is_empty() => {
            let cut = rng.below(len + 1);
            let from = rng.below(other.len());
            input.truncate(cut);
            input.extend_from_slice(&other[from..]);
        }
        _ if len > 0 => {
            // A digit where a digit was: moves numbers (sizes, offsets, versions) around.
            if let Some(i) = (0..8).map(|_| rng.below(len)).find(|&i| input[i].is_ascii_digit()) {
                input[i] = b'0' + rng.below(10) as u8;
            }
        }
        _ => input.push(rng.next() as u8),
    }
}

fn read_corpus(dir: &Path) -> Vec<Vec<u8>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    files.sort();
    files.iter().filter_map(|p| std::fs::read(p).ok()).collect()
}

fn run_one(harness: refshare_fuzz::Harness, data: &[u8]) -> bool {
    catch_unwind(AssertUnwindSafe(|| harness(data))).is_err()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = args.first() else {
        eprintln!("usage: mutate TARGET [SECONDS] [SEED] | mutate TARGET --replay FILE...");
        std::process::exit(2);
    };
    let Some(&(_, harness)) = refshare_fuzz::TARGETS.iter().find(|(n, _)| n == name) else {
        let names: Vec<&str> = refshare_fuzz::TARGETS.iter().map(|(n, _)| *n).collect();
        eprintln!("unknown target {name}; targets: {}", names.join(", "));
        std::process::exit(2);
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if args.get(1).map(String::as_str) == Some("--replay") {
        let mut failed = 0;
        for file in &args[2..] {
            let data = std::fs::read(file).unwrap_or_else(|e| panic!("{file}: {e}"));
            let crashed = run_one(harness, &data);
            println!("{file}: {}", if crashed { "PANIC" } else { "ok" });
            failed += usize::from(crashed);
        }
        std::process::exit(i32::from(failed > 0));
    }
    let seconds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut corpus = read_corpus(&root.join("corpus").join(name));
    if *name == "manifest" {
        corpus.push(refshare_fuzz::manifest_seed());
    }
    if corpus.is_empty() {
        corpus.push(Vec::new());
    }
    let artifacts = root.join("artifacts").join(name);
    // One line per crash instead of a backtrace per input.
    std::panic::set_hook(Box::new(|info| eprintln!("panic: {info}")));
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let (mut runs, mut crashes) = (0u64, 0u64);
    for seed_input in &corpus {
        crashes += u64::from(run_one(harness, seed_input));
    }
    while Instant::now() < deadline {
        let base = &corpus[rng.below(corpus.len())];
        let other = &corpus[rng.below(corpus.len())];
        let mut input = base.clone();
        for _ in 0..1 + rng.below(8) {
            mutate(&mut rng, &mut input, other);
        }
        runs += 1;
        if run_one(harness, &input) {
            crashes += 1;
            let mut h = DefaultHasher::new();
            input.hash(&mut h);
            let _ = std::fs::create_dir_all(&artifacts);
            let path = artifacts.join(format!("crash-{:016x}", h.finish()));
            let _ = std::fs::write(&path, &input);
            eprintln!("saved {}", path.display());
        }
    }
    println!("{name}: {runs} mutated inputs in {seconds} s (seed {seed}), {crashes} panicking");
    std::process::exit(i32::from(crashes > 0));
}
