//! Helpers shared by the integration tests that run the `refshare` binary.
#![allow(dead_code)] // each test file uses some of them

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn refshare(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_refshare")).args(args).output().expect("the refshare binary runs")
}

pub fn ok(args: &[&str]) -> String {
    succeeded(args, refshare(args))
}

/// The stdout of a run of `refshare args` that must have succeeded (else its output, in a panic).
pub fn succeeded(args: &[&str], out: Output) -> String {
    assert!(
        out.status.success(),
        "refshare {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// Runs a command that must succeed; returns its stdout and stderr (progress and notes) together.
pub fn ok_with_stderr(args: &[&str]) -> String {
    let out = refshare(args);
    let text = format!("{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "refshare {args:?} failed:\n{text}");
    text
}

/// Runs a command that must fail; returns its stderr.
pub fn fails(args: &[&str]) -> String {
    let out = refshare(args);
    assert!(!out.status.success(), "refshare {args:?} should have failed");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "refshare {args:?} panicked: {err}");
    err
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refshare-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
