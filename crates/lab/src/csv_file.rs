//! CSV files of the experiments, written with the `csv` crate (quoting, one record per row) and
//! atomically.

use refshare_core::{Error, Result};
use std::path::Path;

/// Write `header` and `records` to `path` atomically.
pub fn write<I, R>(path: &Path, header: &[&str], records: I) -> Result<()>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let bytes = to_bytes(header, records).map_err(|e| Error::io(path, std::io::Error::other(e)))?;
    refshare_capture::fsutil::atomic_write(path, |out| std::io::Write::write_all(out, &bytes))
}

/// The CSV text of `header` and `records`.
pub fn to_bytes<I, R>(header: &[&str], records: I) -> std::result::Result<Vec<u8>, csv::Error>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in records {
        w.write_record(r)?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}
