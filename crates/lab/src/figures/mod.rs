//! Figures people look at, drawn without fonts or plotting libraries so that they work on a bare
//! machine: picture grids (true / predicted / error map), viridis error maps with a colour bar,
//! and line plots of error curves. Text uses an embedded 5×7 bitmap font.
//!
//! - [`canvas`]: an 8-bit RGB raster with lines, rectangles, text and PNG output.
//! - [`colormap`]: sRGB previews, viridis, error maps and colour bars.
//! - [`grid`]: [`PictureGrid`] and the standard [`comparison_grid`].
//! - [`plot`]: [`LinePlot`] for error curves.

pub mod canvas;
pub mod colormap;
pub mod font;
pub mod grid;
pub mod plot;

pub use canvas::{Canvas, Rgb8};
pub use grid::{comparison_grid, Comparison, GridRow, PictureGrid};
pub use plot::{LinePlot, Series};

use refshare_core::Result;
use std::path::Path;

/// A short, readable label for a tick or colour-bar value: up to 3 significant digits, plain
/// notation between 1e-3 and 1e5, `1e-4`-style exponents outside.
pub fn format_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_nan() {
            "nan".into()
        } else if v == 0.0 {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        let ms = trim_zeros(&format!("{m:.2}"));
        return format!("{ms}e{e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{v:.digits$}"))
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Write `bytes` to `path` atomically (refshare_capture's temporary-file-then-rename helper).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    refshare_capture::fsutil::atomic_write(path, |out| std::io::Write::write_all(out, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(0.25), "0.25");
        assert_eq!(format_number(0.6000000000000001), "0.6");
        assert_eq!(format_number(1000.0), "1000");
        assert_eq!(format_number(0.0471), "0.0471");
        assert_eq!(format_number(12.345), "12.3");
        assert_eq!(format_number(0.0001), "1e-4");
        assert_eq!(format_number(-250000.0), "-2.5e5");
    }

    #[test]
    fn atomic_write_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("refshare-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.png");
        write_atomic(&p, b"abc").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"abc");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(write_atomic(&dir.join("missing").join("x.png"), b"x").is_err());
    }
}
