//! Small file-system helpers shared by every writer of refshare files.
//!
//! [`atomic_write`] makes a file appear whole or not at all: a crash or an error half-way leaves
//! the previous file (or no file) in place, never a truncated one. Readers of captures and model
//! files can therefore trust that a file they find is complete.

use crate::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written: `<name>.tmp-<pid>` in the same folder
/// (same folder so that the final rename stays on one file system and is atomic).
fn temporary_path(path: &Path) -> Result<PathBuf> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::invalid(path.display().to_string(), "output path has no file name"))?;
    let mut tmp = name.to_os_string();
    tmp.push(format!(".tmp-{}", std::process::id()));
    Ok(path.with_file_name(tmp))
}

/// Write `path` atomically: `write` fills a buffered temporary file next to it, which is flushed,
/// synced and renamed over `path` only when `write` succeeded. On any failure the temporary file
/// is removed and the error names `path`. The parent folder must exist.
///
/// `write` returns `std::io::Result` so that writers can use `?` on I/O, `serde_json` (its error
/// converts into `std::io::Error`) and encoders alike; wrap other errors with
/// `std::io::Error::other`.
pub fn atomic_write<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    let tmp = temporary_path(path)?;
    let result = (|| -> std::io::Result<()> {
        let file = File::create(&tmp)?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        // Best effort: the temporary file may not exist (creation failed); its removal error is not
        // the one the user needs to see.
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder for one test, unique to this process.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("refshare-fsutil-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_whole_file_and_leaves_no_temporary() {
        let dir = scratch("ok");
        let path = dir.join("a.txt");
        atomic_write(&path, |f| f.write_all(b"hello")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"hello");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "only the final file remains: {names:?}");
    }

    #[test]
    fn failure_keeps_previous_file_and_names_path() {
        let dir = scratch("fail");
        let path = dir.join("a.txt");
        std::fs::write(&path, b"old").unwrap();
        let err = atomic_write(&path, |f| {
            f.write_all(b"partial")?;
            Err(std::io::Error::other("encoder failed"))
        })
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("a.txt") && msg.contains("encoder failed"), "{msg}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "temporary file removed");
    }

    #[test]
    fn missing_folder_is_an_io_error_naming_the_file() {
        let path = std::env::temp_dir().join("refshare-no-such-dir-xyz").join("m.json");
        let msg = atomic_write(&path, |f| f.write_all(b"x")).unwrap_err().to_string();
        assert!(msg.contains("m.json"), "{msg}");
    }
}
