//! Normal maps in MATLAB v5 files (DiLiGenT's `Normal_gt.mat`, and users' own), read with the
//! `matfile` crate. MATLAB stores arrays column-major: element `(i, j, k)` is at `i + H·(j + W·k)`.

use refshare_core::{Error, Result};
use std::path::Path;

/// Read a normal map from a MATLAB v5 file: `(width, height, normals)` in refshare's frame,
/// row-major. The variable is `Normal_gt` (DiLiGenT's name) or, failing that, the file's only
/// `rows × cols × 3` array.
pub fn read_normal_mat(path: &Path) -> Result<(usize, usize, Vec<[f32; 3]>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mat = matfile::MatFile::parse(std::io::BufReader::new(file))
        .map_err(|e| Error::format(path, format!("not a readable MATLAB v5 file: {e}")))?;
    let candidates: Vec<&matfile::Array> =
        mat.arrays().iter().filter(|a| a.size().len() == 3 && a.size()[2] == 3).collect();
    let array =
        match (mat.find_by_name("Normal_gt"), candidates.as_slice()) {
            (Some(a), _) => a,
            (None, [only]) => *only,
            (None, _) => return Err(Error::format(
                path,
                "no variable named Normal_gt and no single rows x cols x 3 array (is the file truncated, \
                 or the normals saved under another name beside other arrays?)",
            )),
        };
    let size = array.size();
    if size.len() != 3 || size[2] != 3 {
        return Err(Error::format(path, format!("Normal_gt has size {size:?}, expected [rows, cols, 3]")));
    }
    let (h, w) = (size[0], size[1]);
    let expected = h
        .checked_mul(w)
        .and_then(|n| n.checked_mul(3))
        .ok_or_else(|| Error::format(path, format!("Normal_gt has size {size:?}, too large for an image")))?;
    let real: Vec<f64> = match array.data() {
        matfile::NumericData::Double { real, .. } => real.clone(),
        matfile::NumericData::Single { real, .. } => real.iter().map(|&v| v as f64).collect(),
        _ => return Err(Error::format(path, "Normal_gt must hold double or single values")),
    };
    if real.len() != expected {
        return Err(Error::format(
            path,
            format!("Normal_gt holds {} values, expected {expected}", real.len()),
        ));
    }
    let at = |i: usize, j: usize, k: usize| real[i + h * (j + w * k)] as f32;
    let mut normals = Vec::with_capacity(w * h);
    for i in 0..h {
        for j in 0..w {
            normals.push([at(i, j, 0), at(i, j, 1), at(i, j, 2)]);
        }
    }
    Ok((w, h, normals))
}
