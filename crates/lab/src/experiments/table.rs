//! The measured series of an experiment: one row per (method, x) point, written as CSV and read
//! back, so that the verdicts and docs/RESULTS.md are computed from the files the run left.

use refshare_core::{Error, Result};
use std::path::Path;

/// One measured point: a method's error at one setting `x` (centres, inputs or view angle).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Method label (`rbf`, `ward`, `lafortune-6`, `no-sharing`...).
    pub method: String,
    /// The swept setting.
    pub x: f64,
    /// Relative RMS radiance error over the test images (docs/method.md §4).
    pub relative_rms: f64,
    /// PSNR in dB over the same pixels.
    pub psnr: f64,
    /// Seconds spent fitting the model.
    pub fit_seconds: f64,
}

/// The series of one experiment and the meaning of its `x` column.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Name of the `x` column (`centres`, `inputs`, `view_deg`).
    pub x_name: String,
    /// The rows, in the order they were measured.
    pub rows: Vec<Row>,
}

impl Table {
    /// An empty table whose swept setting is called `x_name`.
    pub fn new(x_name: &str) -> Table {
        Table { x_name: x_name.to_string(), rows: Vec::new() }
    }

    /// Add a row.
    pub fn push(&mut self, method: &str, x: f64, relative_rms: f64, psnr: f64, fit_seconds: f64) {
        self.rows.push(Row { method: method.to_string(), x, relative_rms, psnr, fit_seconds });
    }

    /// The methods, in order of first appearance.
    pub fn methods(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.rows {
            if !out.contains(&r.method) {
                out.push(r.method.clone());
            }
        }
        out
    }

    /// `(x, relative_rms)` of one method, in measured order.
    pub fn series(&self, method: &str) -> Vec<(f64, f64)> {
        self.rows.iter().filter(|r| r.method == method).map(|r| (r.x, r.relative_rms)).collect()
    }

    /// The error of `method` at `x`, if measured.
    pub fn error(&self, method: &str, x: f64) -> Option<f64> {
        self.rows.iter().find(|r| r.method == method && r.x == x).map(|r| r.relative_rms)
    }

    /// CSV text: header `method,<x_name>,relative_rms,psnr_db,fit_seconds`, one record per row.
    pub fn to_csv(&self) -> String {
        let header = ["method", self.x_name.as_str(), "relative_rms", "psnr_db", "fit_seconds"];
        let records = self.rows.iter().map(|r| {
            [
                r.method.clone(),
                r.x.to_string(),
                r.relative_rms.to_string(),
                r.psnr.to_string(),
                r.fit_seconds.to_string(),
            ]
        });
        let bytes = crate::csv_file::to_bytes(&header, records).unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }

    /// Parse [`Table::to_csv`]'s format; `path` names the source in errors.
    pub fn from_csv(text: &str, path: &Path) -> Result<Table> {
        let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(text.as_bytes());
        let bad = |what: String| Error::format(path, what);
        let header = reader.headers().map_err(|e| bad(format!("CSV header: {e}")))?.clone();
        if header.len() != 5 || &header[0] != "method" || &header[2] != "relative_rms" {
            return Err(bad(format!(
                "unexpected CSV header `{}`",
                header.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let mut table = Table::new(&header[1]);
        for (i, record) in reader.records().enumerate() {
            let line = i + 2;
            let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
            if record.len() != 5 {
                return Err(bad(format!("line {line}: expected 5 fields")));
            }
            let num = |k: usize| -> Result<f64> {
                record[k].trim().parse::<f64>().map_err(|_| {
                    bad(format!("line {line}: field {} is not a number: `{}`", k + 1, &record[k]))
                })
            };
            table.push(&record[0], num(1)?, num(2)?, num(3)?, num(4)?);
        }
        Ok(table)
    }

    /// Write the CSV to `path` atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_csv();
        refshare_capture::fsutil::atomic_write(path, |out| std::io::Write::write_all(out, text.as_bytes()))
    }

    /// Read a CSV written by [`Table::save`].
    pub fn load(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Table::from_csv(&text, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_keeps_every_value() {
        let mut t = Table::new("centres");
        t.push("rbf", 50.0, 0.123456789, 31.5, 1.25);
        t.push("lafortune-3", 1000.0, 0.2, f64::INFINITY, 0.0);
        let back = Table::from_csv(&t.to_csv(), Path::new("t.csv")).unwrap();
        assert_eq!(back.x_name, "centres");
        assert_eq!(back.rows[0].relative_rms, 0.123456789);
        assert_eq!(back.rows[1].psnr, f64::INFINITY);
        assert_eq!(back.methods(), vec!["rbf".to_string(), "lafortune-3".to_string()]);
        assert_eq!(back.error("rbf", 50.0), Some(0.123456789));
        assert!(Table::from_csv("a,b\n", Path::new("bad.csv")).unwrap_err().to_string().contains("bad.csv"));
    }
}
