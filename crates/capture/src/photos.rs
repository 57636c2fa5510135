//! A folder of one's own photographs plus a lights table: the shortest route from photos taken
//! with a fixed, far-away camera (orthographic, looking down `−z`) to a [`Capture`].
//!
//! The **lights table** is a text file with one row per photograph:
//!
//! ```text
//! # file        x      y      z     [r     g     b]
//! img_001.png   0.10  -0.20   0.97   1.00  0.98  1.02
//! img_002.png  -0.35   0.05   0.94
//! ```
//!
//! Fields are separated by spaces, tabs or commas; `#` starts a comment. `x y z` is the direction
//! towards the light in refshare's frame (x right, y up, z towards the camera), unit length within
//! 1 % (then normalized); `r g b` is the light's intensity per channel (default 1). File names
//! are relative to the photo folder (absolute paths work too). As the DiLiGenT reader does, every
//! photo is divided channel by channel by its intensity, and an integer photo saturates at the
//! default level of its bit depth ([`BitDepth::default_saturation`]), divided likewise.
//!
//! The normal map is any format [`image_io::read_normal_map`] reads (EXR, 16-bit PNG, `.npy`,
//! `.mat`); the mask is a PNG (any channel non-zero = inside) or, when absent, every pixel whose
//! normal is finite and non-zero.

use crate::checks::check_images_usable;
use crate::image_io::{self, Encoding};
use crate::pairing::{self, PairedBy};
use crate::types::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light};
use refshare_core::{Error, Result, Vec3};
use std::path::{Path, PathBuf};

/// Where a folder of photos and its geometry are.
#[derive(Clone, Debug)]
pub struct PhotoFolder {
    /// The folder the table's file names are relative to.
    pub dir: PathBuf,
    /// The lights table (module docs).
    pub lights: PathBuf,
    /// The normal map.
    pub normals: PathBuf,
    /// The mask (`None`: where the normals are non-zero).
    pub mask: Option<PathBuf>,
    /// How the photos' code values map to linear radiance.
    pub encoding: Encoding,
}

/// One row of the lights table.
#[derive(Clone, Debug, PartialEq)]
pub struct LightRow {
    /// The photo's file name, as written.
    pub file: String,
    /// Unit direction towards the light.
    pub direction: Vec3,
    /// Intensity per channel.
    pub intensity: [f32; 3],
}

/// Parse a lights table (module docs); errors name the file and the line.
pub fn parse_lights_table(text: &str, path: &Path) -> Result<Vec<LightRow>> {
    let mut rows = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = |what: String| Error::format(path, format!("line {}: {what}", i + 1));
        let fields: Vec<&str> =
            line.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
        if fields.len() != 4 && fields.len() != 7 {
            return Err(bad(format!(
                "expected `file x y z [r g b]`, found {} fields in {line:?}",
                fields.len()
            )));
        }
        let num = |k: usize| -> Result<f64> {
            fields[k]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("field {} `{}` is not a finite number", k + 1, fields[k])))
        };
        let d = Vec3::new(num(1)?, num(2)?, num(3)?);
        let len = d.length();
        if (len - 1.0).abs() > 1e-2 {
            return Err(bad(format!("light direction has length {len:.4}, expected 1 (within 1 %)")));
        }
        let intensity = if fields.len() == 7 { [num(4)?, num(5)?, num(6)?] } else { [1.0; 3] };
        if intensity.iter().any(|&c| c <= 0.0 || !(c as f32).is_finite()) {
            return Err(bad(format!("light intensities must be > 0 and below 3e38, found {intensity:?}")));
        }
        rows.push(LightRow {
            file: fields[0].to_string(),
            direction: d / len,
            intensity: intensity.map(|c| c as f32),
        });
    }
    if rows.is_empty() {
        return Err(Error::format(path, "the lights table lists no photo"));
    }
    Ok(rows)
}

/// Read the photos of `folder` (module docs) into a capture with every image unmarked.
pub fn read(folder: &PhotoFolder) -> Result<Capture> {
    read_with_lights(folder, &read_lights_table(&folder.lights)?)
}

/// [`read`] with the lights table's rows already at hand (`folder.lights` names their source in
/// errors).
pub fn read_with_lights(folder: &PhotoFolder, rows: &[LightRow]) -> Result<Capture> {
    let (w, h, normal) = image_io::read_normal_map(&folder.normals)?;
    let mask = match &folder.mask {
        Some(path) => read_mask_sized(path, (w, h), &folder.normals)?,
        None => {
            normal.iter().map(|n| n.iter().all(|c| c.is_finite()) && n.iter().any(|&c| c != 0.0)).collect()
        }
    };
    let normal = normal.into_iter().zip(&mask).map(|(n, &m)| if m { n } else { [0.0; 3] }).collect();
    let listed =
        read_listed_photos(&folder.dir, rows, &folder.lights, folder.encoding, Some(folder.mask.as_deref()))?;
    if listed.size != (w, h) {
        let (pw, ph) = listed.size;
        return Err(Error::format(&folder.normals, format!("normal map is {w}x{h}, the photos {pw}x{ph}")));
    }
    orthographic_capture(&folder.dir, Geometry::image_plane(w, h, mask, normal), listed.images)
}

/// Read and parse a lights table file.
pub fn read_lights_table(path: &Path) -> Result<Vec<LightRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_lights_table(&text, path)
}

/// A mask that must be `size` (the size of `size_of`).
pub fn read_mask_sized(path: &Path, size: (usize, usize), size_of: &Path) -> Result<Vec<bool>> {
    let (mw, mh, mask) = image_io::read_mask(path)?;
    if (mw, mh) != size {
        return Err(Error::format(
            path,
            format!("mask is {mw}x{mh}, {} is {}x{}", size_of.display(), size.0, size.1),
        ));
    }
    Ok(mask)
}

/// The photos a lights table lists, read, named and lit, all of one size.
#[derive(Clone, Debug)]
pub struct ListedPhotos {
    /// The photos in table order, unmarked, divided by their intensity.
    pub images: Vec<CaptureImage>,
    /// Their size `(width, height)`.
    pub size: (usize, usize),
    /// How rows were matched to photos.
    pub paired_by: PairedBy,
    /// `(row's file, photo's file)` per row, for the record.
    pub pairs: Vec<(String, String)>,
}

/// Read the photos of `dir` that `rows` (from `table`) light. A row names its photo when that
/// file exists in `dir`; when no row's file does (a table written for the mirror-ball frames),
/// rows pair with `dir`'s photos by the number in the file names, else by sorted order
/// ([`crate::pairing`]); when only some do, the first missing one is an error naming its row. `mask`: the folder's mask, left out of the photos (`Some(None)`: any
/// file named `*mask*`).
pub fn read_listed_photos(
    dir: &Path,
    rows: &[LightRow],
    table: &Path,
    encoding: Encoding,
    mask: Option<Option<&Path>>,
) -> Result<ListedPhotos> {
    let named: Vec<PathBuf> = rows.iter().map(|r| dir.join(&r.file)).collect();
    let found = named.iter().filter(|p| p.is_file()).count();
    let (paths, paired_by) = if found == named.len() {
        (named, PairedBy::Name)
    } else if found > 0 {
        // Some rows name photos here: the table is this folder's, and a missing one is a mistake
        // to report, not a reason to pair the rest by order.
        let (k, missing) = named.iter().enumerate().find(|(_, p)| !p.is_file()).expect("one is missing");
        return Err(Error::format(
            table,
            format!("row {} names {}, which does not exist", k + 1, missing.display()),
        ));
    } else {
        let photos = pairing::list_photos(dir, mask.flatten())?;
        let photo_names: Vec<String> = photos.iter().map(|p| pairing::file_name(p)).collect();
        let row_names: Vec<String> = rows.iter().map(|r| pairing::file_name(Path::new(&r.file))).collect();
        let what = table.display().to_string();
        let (pairs, by) = pairing::pair(&row_names, &photo_names, &what)?;
        (pairs.into_iter().map(|j| photos[j].clone()).collect(), by)
    };
    let mut images: Vec<CaptureImage> = Vec::with_capacity(rows.len());
    let mut size = None;
    for (row, path) in rows.iter().zip(&paths) {
        let first = images.first().map_or(String::new(), |im| im.path.display().to_string());
        let photo = read_photo_sized(path, encoding, size.map(|s| (s, first.as_str())), row.intensity)?;
        size.get_or_insert(photo.size);
        let mut image = photo.image;
        image.light = Light::directional(row.direction, [1.0; 3]);
        if images.iter().any(|im| im.name == image.name) {
            return Err(Error::format(table, format!("two rows name a photo called {}", image.name)));
        }
        images.push(image);
    }
    let pairs = rows.iter().zip(&paths).map(|(r, p)| (r.file.clone(), pairing::file_name(p))).collect();
    Ok(ListedPhotos { images, size: size.unwrap_or((0, 0)), paired_by, pairs })
}

/// Give each of `images` (read from a photo folder in the order of `rows`, as
/// [`read_listed_photos`] returns them; all `size`) its cross-polarized exposure from the photos
/// of `dir`, paired with the images by file name, else by the number in the names, else by sorted
/// order ([`crate::pairing`]). Each is read with `encoding` and divided by its row's intensity,
/// as its image was. Returns `pairs[i]`, the index in the listed cross photos (`names`) of image
/// `i`'s partner, with how they were paired.
pub fn add_cross_polarized(
    images: &mut [CaptureImage],
    rows: &[LightRow],
    size: (usize, usize),
    dir: &Path,
    encoding: Encoding,
) -> Result<CrossPairing> {
    let photos = pairing::list_photos(dir, None)?;
    let names: Vec<String> = photos.iter().map(|p| pairing::file_name(p)).collect();
    let image_names: Vec<String> = images.iter().map(|im| im.name.clone()).collect();
    let what = format!("cross-polarized photos in {}", dir.display());
    let (pairs, paired_by) = pairing::pair(&image_names, &names, &what)?;
    for ((im, row), &j) in images.iter_mut().zip(rows).zip(&pairs) {
        let size_of = im.path.display().to_string();
        let cross = read_photo(&photos[j], encoding, size, &size_of, row.intensity)?;
        im.cross_polarized = Some(cross.pixels);
    }
    Ok(CrossPairing { names, pairs, paired_by })
}

/// How [`add_cross_polarized`] paired the images with the cross-polarized photos.
#[derive(Clone, Debug)]
pub struct CrossPairing {
    /// The cross-polarized photos' file names.
    pub names: Vec<String>,
    /// Per image, the index in `names` of its partner.
    pub pairs: Vec<usize>,
    /// How.
    pub paired_by: PairedBy,
}

/// One photograph of a `w × h` capture (`size_of` names what fixed the size), divided channel by
/// channel by its light's intensity, the saturation level with it. Named after its file, lit from
/// `+z` until the caller sets its light.
pub(crate) fn read_photo(
    path: &Path,
    encoding: Encoding,
    size: (usize, usize),
    size_of: &str,
    intensity: [f32; 3],
) -> Result<CaptureImage> {
    Ok(read_photo_sized(path, encoding, Some((size, size_of)), intensity)?.image)
}

/// A photo read by [`read_photo_sized`], with its size.
pub(crate) struct SizedPhoto {
    pub(crate) image: CaptureImage,
    pub(crate) size: (usize, usize),
}

/// [`read_photo`], its size checked only when `expected` is given.
pub(crate) fn read_photo_sized(
    path: &Path,
    encoding: Encoding,
    expected: Option<((usize, usize), &str)>,
    intensity: [f32; 3],
) -> Result<SizedPhoto> {
    let img = image_io::read_image(path, encoding)?;
    if let Some(((w, h), size_of)) = expected.filter(|((w, h), _)| (img.width, img.height) != (*w, *h)) {
        return Err(Error::format(
            path,
            format!("image is {}x{}, expected {w}x{h} (the size of {size_of})", img.width, img.height),
        ));
    }
    let k = intensity;
    let size = (img.width, img.height);
    let image = CaptureImage {
        name: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        path: path.to_path_buf(),
        role: ImageRole::Unmarked,
        light: Light::directional(Vec3::Z, [1.0; 3]),
        pixels: img.pixels.iter().map(|p| [p[0] / k[0], p[1] / k[1], p[2] / k[2]]).collect(),
        saturation: img.bit_depth.default_saturation().map(|s| k.map(|c| s / c)),
        cross_polarized: None,
    };
    Ok(SizedPhoto { image, size })
}

/// A capture of photographs seen by the canonical orthographic camera, validated, its inputs
/// checked usable.
pub fn orthographic_capture(source: &Path, geometry: Geometry, images: Vec<CaptureImage>) -> Result<Capture> {
    let capture = Capture {
        source: source.to_path_buf(),
        camera: Camera::CANONICAL,
        geometry,
        images,
        notes: Vec::new(),
    };
    capture.validate()?;
    check_images_usable(&capture)?;
    Ok(capture)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_table_rows_comments_and_errors() {
        let p = Path::new("lights.txt");
        let rows =
            parse_lights_table("# header\na.png 0 0 1\nb.png, 0.6, 0, 0.8, 2, 2, 2 # note\n\n", p).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].intensity, [1.0; 3]);
        assert_eq!(rows[1].direction, Vec3::new(0.6, 0.0, 0.8));
        assert_eq!(rows[1].intensity, [2.0; 3]);
        for (text, expect) in [
            ("a.png 0 0", "fields"),
            ("a.png 0 0 2", "length"),
            ("a.png 0 0 x", "not a finite number"),
            ("a.png 0 0 1 1 0 1", "> 0"),
            ("a.png 0 0 1 1e308 1 1", "below 3e38"),
            ("# nothing\n", "no photo"),
        ] {
            let e = parse_lights_table(text, p).unwrap_err().to_string();
            assert!(e.contains("lights.txt") && e.contains(expect), "{text}: {e}");
        }
    }
}

#[cfg(test)]
mod listed_tests {
    use super::*;

    fn folder(name: &str, files: &[&str]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("refshare-listed-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in files {
            image_io::write_png_rgb8(&dir.join(f), 2, 2, &[[100, 100, 100]; 4]).unwrap();
        }
        dir
    }

    fn rows(files: &[&str]) -> Vec<LightRow> {
        files
            .iter()
            .map(|f| LightRow { file: f.to_string(), direction: Vec3::Z, intensity: [1.0; 3] })
            .collect()
    }

    #[test]
    fn rows_pair_by_name_or_number_and_a_missing_photo_names_its_row() {
        let dir = folder("pairs", &["obj.0.png", "obj.1.png", "obj.mask.png"]);
        let table = Path::new("lights.txt");
        let by_name =
            read_listed_photos(&dir, &rows(&["obj.1.png", "obj.0.png"]), table, Encoding::Linear, None)
                .unwrap();
        assert_eq!(by_name.paired_by, PairedBy::Name);
        assert_eq!(by_name.images[0].name, "obj.1.png");
        let by_number = read_listed_photos(
            &dir,
            &rows(&["chrome.1.tga", "chrome.0.tga"]),
            table,
            Encoding::Linear,
            Some(None),
        )
        .unwrap();
        assert_eq!(by_number.paired_by, PairedBy::Number);
        assert_eq!(by_number.images[0].name, "obj.1.png");
        let e = read_listed_photos(&dir, &rows(&["obj.0.png", "obj.7.png"]), table, Encoding::Linear, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("lights.txt") && e.contains("row 2") && e.contains("obj.7.png"), "{e}");
    }
}
