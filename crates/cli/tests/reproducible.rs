//! Reproducibility through the command line: `refshare fit` run twice with the
//! same capture, inputs, settings and seed writes byte-identical model files, with
//! `RAYON_NUM_THREADS=1` and `=2` alike. The library-level check over every kind (explicit rayon
//! pools) is `crates/refshare/tests/reproducible.rs`.
//!
//! The model file records the command line (so the two runs use the same one: the same relative
//! `--out` in two working folders) and no wall-clock time unless `REFSHARE_RECORD_DATE=1`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refshare-repro-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run refshare in `cwd` with `RAYON_NUM_THREADS=threads` (and optionally the date switch).
fn run(cwd: &Path, threads: usize, record_date: bool, args: &[&str]) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_refshare"));
    cmd.args(args).current_dir(cwd).env("RAYON_NUM_THREADS", threads.to_string());
    if record_date {
        cmd.env("REFSHARE_RECORD_DATE", "1");
    } else {
        cmd.env_remove("REFSHARE_RECORD_DATE");
    }
    let out = cmd.output().expect("the refshare binary runs");
    assert!(
        out.status.success(),
        "refshare {args:?} (threads {threads}) failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn fit_writes_identical_bytes_with_one_and_two_threads() {
    let dir = scratch("fit");
    let cap = dir.join("s2");
    let cap_arg = cap.to_str().unwrap();
    run(
        &dir,
        2,
        false,
        &["synth", "--scene", "s2", "--size", "24", "--lights", "5", "--test-lights", "1", "--out", cap_arg],
    );
    for (model, extra) in [("spatial", &["--centres", "60"][..]), ("ward", &[][..])] {
        let mut files = Vec::new();
        for threads in [1, 2] {
            let cwd = dir.join(format!("{model}-{threads}"));
            std::fs::create_dir_all(&cwd).unwrap();
            let mut args =
                vec!["fit", "--capture", cap_arg, "--model", model, "--seed", "5", "--out", "m.rsm"];
            args.extend_from_slice(extra);
            run(&cwd, threads, false, &args);
            files.push(std::fs::read(cwd.join("m.rsm")).unwrap());
        }
        assert!(files[0] == files[1], "{model}: model files differ between 1 and 2 threads");
        let text = String::from_utf8_lossy(&files[0]);
        assert!(text.contains(r#"\"date\":\"\""#), "{model}: the file records a date by default");
    }
}

#[test]
fn date_is_recorded_only_on_request() {
    let dir = scratch("date");
    let cap = dir.join("s2");
    let cap_arg = cap.to_str().unwrap();
    run(
        &dir,
        1,
        false,
        &["synth", "--scene", "s2", "--size", "12", "--lights", "3", "--test-lights", "1", "--out", cap_arg],
    );
    run(&dir, 1, true, &["fit", "--capture", cap_arg, "--model", "lambertian", "--out", "m.rsm"]);
    let text = String::from_utf8_lossy(&std::fs::read(dir.join("m.rsm")).unwrap()).into_owned();
    let at = text.find(r#"\"date\":\""#).expect("a date field") + r#"\"date\":\""#.len();
    let date = &text[at..at + 20];
    assert!(date.starts_with("20") && date.ends_with('Z'), "recorded date {date:?}");
}
