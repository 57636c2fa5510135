//! Which photo of one folder belongs to which of another: the k-th photo of an object was taken
//! under the k-th light, so it pairs with the k-th mirror-ball (or matte-ball) frame.
//!
//! Photos pair by the number in their file names (the last run of digits: `chrome.3.tga` ↔
//! `horse.3.tga`, `img_007.png` ↔ `ball-7.exr`) when every name has one and the numbers agree
//! one to one; otherwise by sorted order when the counts agree; otherwise it is an error. A
//! photo folder's photos are its PNG, JPEG, TIFF, TGA and EXR files whose names do not contain
//! `mask`.

use refshare_core::{Error, Result};
use std::path::{Path, PathBuf};

/// How two lists were paired.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairedBy {
    /// The same file names.
    Name,
    /// The numbers in the file names.
    Number,
    /// Sorted order.
    Order,
}

/// The file name endings of photos (compared in lower case).
pub const PHOTO_EXTENSIONS: [&str; 7] = [".png", ".jpg", ".jpeg", ".tif", ".tiff", ".tga", ".exr"];

/// The photos of `dir` (sorted by number, then name), leaving out masks and `extra_mask`.
pub fn list_photos(dir: &Path, extra_mask: Option<&Path>) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut photos = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let name = file_name(&path).to_ascii_lowercase();
        let is_image = PHOTO_EXTENSIONS.iter().any(|ext| name.ends_with(ext));
        let is_extra = extra_mask.is_some_and(|m| same_file(m, &path));
        if path.is_file() && is_image && !name.contains("mask") && !is_extra {
            photos.push(path);
        }
    }
    if photos.is_empty() {
        return Err(Error::format(
            dir,
            "holds no photos (PNG, JPEG, TIFF, TGA or EXR files not named *mask*)",
        ));
    }
    photos.sort_by(|a, b| {
        (number_in(&file_name(a)), file_name(a)).cmp(&(number_in(&file_name(b)), file_name(b)))
    });
    Ok(photos)
}

/// The mask of a photo folder: `given`, else its one file named `*mask*`; `None` when there is
/// none. Two candidate masks are an error.
pub fn find_mask(dir: &Path, given: Option<&Path>) -> Result<Option<PathBuf>> {
    if let Some(m) = given {
        return Ok(Some(m.to_path_buf()));
    }
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut masks: Vec<PathBuf> = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        if path.is_file() && file_name(&path).to_ascii_lowercase().contains("mask") {
            masks.push(path);
        }
    }
    masks.sort();
    match masks.len() {
        0 | 1 => Ok(masks.pop()),
        _ => Err(Error::invalid(
            "mask",
            format!("{} holds {} files named *mask*: name the one to use", dir.display(), masks.len()),
        )),
    }
}

/// Pair `a` with `b` (file names): `pairs[i]` is the index in `b` of `a[i]`'s partner.
pub fn pair(a: &[String], b: &[String], what: &str) -> Result<(Vec<usize>, PairedBy)> {
    if let Some(p) = pair_by(a, b, |s| Some(s.to_string())) {
        return Ok((p, PairedBy::Name));
    }
    if let Some(p) = pair_by(a, b, number_in) {
        return Ok((p, PairedBy::Number));
    }
    if a.len() == b.len() {
        let mut order_a: Vec<usize> = (0..a.len()).collect();
        let mut order_b: Vec<usize> = (0..b.len()).collect();
        order_a.sort_by(|&i, &j| a[i].cmp(&a[j]));
        order_b.sort_by(|&i, &j| b[i].cmp(&b[j]));
        let mut pairs = vec![0; a.len()];
        for (ia, ib) in order_a.into_iter().zip(order_b) {
            pairs[ia] = ib;
        }
        return Ok((pairs, PairedBy::Order));
    }
    Err(Error::invalid(
        what,
        format!(
            "cannot pair {} photos with {}: their file names carry no matching numbers and the counts differ",
            a.len(),
            b.len()
        ),
    ))
}

/// Pairs by a key every name has, unique on both sides and the same set; else `None`.
fn pair_by<K: Ord + Clone>(
    a: &[String],
    b: &[String],
    key: impl Fn(&str) -> Option<K>,
) -> Option<Vec<usize>> {
    if a.len() != b.len() {
        return None;
    }
    let keys_b: Vec<K> = b.iter().map(|s| key(s)).collect::<Option<_>>()?;
    let mut sorted = keys_b.clone();
    sorted.sort();
    sorted.dedup();
    if sorted.len() != b.len() {
        return None;
    }
    let mut used = vec![false; b.len()];
    let mut pairs = Vec::with_capacity(a.len());
    for s in a {
        let k = key(s)?;
        let j = keys_b.iter().position(|kb| *kb == k)?;
        if used[j] {
            return None;
        }
        used[j] = true;
        pairs.push(j);
    }
    Some(pairs)
}

/// The last run of ASCII digits in a file name's stem.
pub fn number_in(name: &str) -> Option<u64> {
    let stem = name.rsplit_once('.').map_or(name, |(s, _)| s);
    let bytes = stem.as_bytes();
    let end = bytes.iter().rposition(|b| b.is_ascii_digit())? + 1;
    let start = bytes[..end].iter().rposition(|b| !b.is_ascii_digit()).map_or(0, |p| p + 1);
    stem[start..end].parse().ok()
}

/// A path's file name as text.
pub fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn numbers_names_and_order() {
        assert_eq!(number_in("chrome.11.tga"), Some(11));
        assert_eq!(number_in("img_007.png"), Some(7));
        assert_eq!(number_in("ball.png"), None);
        let (p, by) =
            pair(&names(&["cat.10.tga", "cat.2.tga"]), &names(&["chrome.2.tga", "chrome.10.tga"]), "t")
                .unwrap();
        assert_eq!((p, by), (vec![1, 0], PairedBy::Number));
        let (p, by) = pair(&names(&["b.png", "a.png"]), &names(&["x.png", "y.png"]), "t").unwrap();
        assert_eq!((p, by), (vec![1, 0], PairedBy::Order));
        let (p, by) = pair(&names(&["a.png"]), &names(&["a.png"]), "t").unwrap();
        assert_eq!((p, by), (vec![0], PairedBy::Name));
        let e =
            pair(&names(&["a.png"]), &names(&["x.png", "y.png"]), "--mirror-ball").unwrap_err().to_string();
        assert!(e.contains("--mirror-ball") && e.contains("cannot pair"), "{e}");
    }
}
