//! Memory limits of a fit: estimate what a fit will hold before it starts, and refuse, naming the
//! flag to change, a fit whose dense solve cannot fit in the memory this machine has free.
//!
//! Why: the greedy RBF fit keeps the Cholesky factor of its reduced system dense. Its size grows
//! with the square of the centre count (10 000 centres: ~0.6 GB at the peak), so a `--centres`
//! typed with one zero too many would otherwise run for minutes and then be killed by the
//! operating system, or push the machine into swap. Checking first costs nothing.
//!
//! The estimate (what [`fit_memory`] adds up):
//! - the factor: `cap × cap` f64 with `cap ≥ centres`, allocated zeroed (so untouched pages are
//!   never resident) and grown by 1.5×; only its upper triangle is written, so it holds about
//!   `4 · centres²` bytes, and a little more while a grown copy is filled:
//!   [`DENSE_BYTES_PER_CENTRE_SQUARED`] = 6;
//! - the samples: [`SAMPLE_BYTES`] per sample (the capture's pixels they came from, their arrays,
//!   and the greedy's scaled copy, predictions and scores);
//! - centres never exceed the samples, so the budget is capped by the sample count.
//!
//! Available memory is `MemAvailable` of `/proc/meminfo`, lowered to the room left under a
//! cgroup v2 limit (`/sys/fs/cgroup/memory.max − memory.current`) when one is set, and to
//! [`MAX_MEMORY_ENV`] when that is set (a share of a machine others use too). Where none can be
//! read (not Linux), nothing is refused.

use refshare_core::{Error, Result};

/// Peak bytes of the growing dense factor per centre² (see the module documentation).
///
/// Measured (peak resident memory of `refshare fit --model spatial` on S2 at 160², 166 202
/// samples): 80.6 MiB at 300 centres, 148.2 MiB at 3000, 283.5 MiB at 6000 — 5.25 bytes per
/// centre² between the last two; at 80², 41 541 samples and 300 centres, 26.9 MiB. The estimate
/// (these constants) gives 73, 124 and 258 MiB: within 1.2× of each.
pub const DENSE_BYTES_PER_CENTRE_SQUARED: u64 = 6;

/// Bytes held per sample during a fit (sample arrays plus the greedy's per-sample work arrays).
///
/// 451 bytes per sample measured between the two captures above (300 centres each).
pub const SAMPLE_BYTES: u64 = 450;

/// What a fit is expected to hold at its peak.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FitMemory {
    /// Centres the dense system can reach: the budget, capped by the sample count (0: no dense
    /// system, as for the per-point and parametric baselines).
    pub centres: u64,
    /// Peak bytes of the dense system.
    pub dense_bytes: u64,
    /// Bytes of the samples and the per-sample work arrays.
    pub sample_bytes: u64,
}

impl FitMemory {
    /// Total estimated peak bytes.
    pub fn total(&self) -> u64 {
        self.dense_bytes.saturating_add(self.sample_bytes)
    }
}

/// The memory estimate of a fit with a dense system of up to `centres` centres (0 for kinds
/// without one) over `samples` samples.
pub fn fit_memory(centres: usize, samples: usize) -> FitMemory {
    let c = centres.min(samples) as u64;
    FitMemory {
        centres: c,
        dense_bytes: c.saturating_mul(c).saturating_mul(DENSE_BYTES_PER_CENTRE_SQUARED),
        sample_bytes: (samples as u64).saturating_mul(SAMPLE_BYTES),
    }
}

/// Environment variable capping the memory a fit may plan to use: bytes, or with a `K`, `M`, `G`
/// or `T` suffix (powers of 1024), e.g. `REFSHARE_MAX_MEMORY=8G`.
pub const MAX_MEMORY_ENV: &str = "REFSHARE_MAX_MEMORY";

/// Parse `8G`, `512M`, `1048576` into bytes.
pub fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim();
    let (digits, shift) = match t.chars().last()?.to_ascii_uppercase() {
        'K' => (&t[..t.len() - 1], 10),
        'M' => (&t[..t.len() - 1], 20),
        'G' => (&t[..t.len() - 1], 30),
        'T' => (&t[..t.len() - 1], 40),
        _ => (t, 0),
    };
    digits.trim().parse::<u64>().ok()?.checked_mul(1u64 << shift)
}

/// Bytes of memory available to this process now (see the module documentation), or `None`
/// where that cannot be read. An unparsable [`MAX_MEMORY_ENV`] is an error naming it.
pub fn available_memory_checked() -> Result<Option<u64>> {
    let cap = match std::env::var(MAX_MEMORY_ENV) {
        Ok(text) => Some(parse_bytes(&text).ok_or_else(|| {
            Error::invalid(
                MAX_MEMORY_ENV,
                format!("{text:?} is not a size in bytes (e.g. 8G, 512M, 1048576)"),
            )
        })?),
        Err(_) => None,
    };
    Ok(match (available_memory(), cap) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    })
}

/// Bytes of memory the system has available now (`/proc/meminfo`, cgroup v2), or `None` where
/// that cannot be read. Does not apply [`MAX_MEMORY_ENV`]: see [`available_memory_checked`].
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo.as_deref().and_then(|m| meminfo_field(m, "MemAvailable:"));
    let read_u64 = |p: &str| std::fs::read_to_string(p).ok().and_then(|s| s.trim().parse::<u64>().ok());
    // "max" (no limit) does not parse and leaves the cgroup out.
    let cgroup = match (read_u64("/sys/fs/cgroup/memory.max"), read_u64("/sys/fs/cgroup/memory.current")) {
        (Some(max), Some(current)) => Some(max.saturating_sub(current)),
        _ => None,
    };
    match (available, cgroup) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    }
}

/// A `kB` field of `/proc/meminfo`, in bytes.
fn meminfo_field(meminfo: &str, name: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with(name))?;
    let kib: u64 = line[name.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// The largest centre budget whose estimate fits in `available` bytes with `samples` samples.
pub fn max_centres(samples: usize, available: u64) -> u64 {
    let room = available.saturating_sub(fit_memory(0, samples).sample_bytes);
    ((room / DENSE_BYTES_PER_CENTRE_SQUARED) as f64).sqrt().floor() as u64
}

/// Refuse a fit whose estimate exceeds `available` bytes: an [`Error::invalid`] on `--centres`
/// that gives the estimate, the memory available and the largest budget that would fit.
pub fn check_fit_memory(memory: &FitMemory, samples: usize, available: u64) -> Result<()> {
    if memory.total() <= available {
        return Ok(());
    }
    Err(Error::invalid(
        "centres",
        format!(
            "{} centres over {samples} samples need about {} (dense system {} + samples {}), more than \
             the {} of memory available: at most {} centres fit, or use fewer input images",
            memory.centres,
            human_bytes(memory.total()),
            human_bytes(memory.dense_bytes),
            human_bytes(memory.sample_bytes),
            human_bytes(available),
            max_centres(samples, available)
        ),
    ))
}

/// Refuse a fit that would not fit in this machine's available memory now (nothing is refused
/// where the available memory cannot be read).
pub fn check_fit_memory_now(centres: usize, samples: usize) -> Result<()> {
    match available_memory_checked()? {
        Some(available) => check_fit_memory(&fit_memory(centres, samples), samples, available),
        None => Ok(()),
    }
}

/// Bytes in a human unit (`1.5 GiB`), for messages.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = n as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{n} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_estimate_is_within_1_5x_of_the_resident_factor() {
        // The factor grows cap -> max(n, 1.5 cap) and is allocated zeroed; what is resident is
        // the written upper triangle (8 bytes × c(c+1)/2 for c columns), twice at a growth.
        for n in [100usize, 1000, 4321, 10_000] {
            let mut cap = 0usize;
            let mut peak = 0u64;
            let triangle = |c: usize| 4 * (c * (c + 1)) as u64;
            for k in 1..=n {
                if k > cap {
                    peak = peak.max(2 * triangle(cap));
                    cap = k.max(cap + cap / 2);
                }
            }
            peak = peak.max(triangle(n));
            let est = fit_memory(n, usize::MAX).dense_bytes;
            let ratio = est as f64 / peak as f64;
            assert!((1.0 / 1.5..=1.5).contains(&ratio), "n = {n}: estimate {est} vs resident peak {peak}");
        }
    }

    #[test]
    fn centres_are_capped_by_samples() {
        assert_eq!(fit_memory(1000, 10).centres, 10);
        assert_eq!(fit_memory(0, 10).dense_bytes, 0);
    }

    #[test]
    fn refusal_names_the_flag_and_a_budget_that_fits() {
        let samples = 100_000;
        let available = 1 << 30;
        let m = fit_memory(50_000, samples);
        let msg = check_fit_memory(&m, samples, available).unwrap_err().to_string();
        assert!(
            msg.starts_with("centres: ") && msg.contains("centres fit, or use fewer input images"),
            "{msg}"
        );
        let max = max_centres(samples, available) as usize;
        assert!(check_fit_memory(&fit_memory(max, samples), samples, available).is_ok());
        assert!(check_fit_memory(&fit_memory(max + 1, samples), samples, available).is_err());
    }

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_bytes("1048576"), Some(1 << 20));
        assert_eq!(parse_bytes("8G"), Some(8 << 30));
        assert_eq!(parse_bytes(" 512m "), Some(512 << 20));
        assert_eq!(parse_bytes("2K"), Some(2048));
        assert_eq!(parse_bytes("lots"), None);
        assert_eq!(parse_bytes(""), None);
        assert_eq!(parse_bytes("99999999999T"), None);
    }

    #[test]
    fn meminfo_is_parsed_in_bytes() {
        let text = "MemTotal:       16000000 kB\nMemAvailable:    8000000 kB\n";
        assert_eq!(meminfo_field(text, "MemAvailable:"), Some(8_000_000 * 1024));
        assert_eq!(meminfo_field(text, "SwapFree:"), None);
        if std::path::Path::new("/proc/meminfo").exists() {
            assert!(available_memory().is_some_and(|a| a > 0));
        }
    }
}
