//! Reading and writing the images of a capture.
//!
//! Readers turn any supported file into linear `f32` RGB, row-major, row 0 at the top:
//! - PNG 8/16-bit, TGA, JPEG and TIFF 8/16-bit: code value / 255 or / 65535, then sRGB-decoded
//!   if asked ([`Encoding::Srgb`]); 16-bit PNG is linear by default (docs/method.md §4); a JPEG's
//!   or TIFF's EXIF orientation is applied (the image as viewers show it);
//! - float TIFF: values as stored;
//! - OpenEXR half or f32: values as stored (EXR is linear by definition, so [`Encoding`] is
//!   ignored);
//! - grey images are replicated to RGB; an alpha channel is dropped.
//!
//! Writers are atomic (see [`crate::fsutil::atomic_write`]): radiance goes to f32 EXR; previews are
//! 8-bit sRGB PNG after an exposure scale; 16-bit linear PNG and plain 8-bit RGB PNG are there for
//! encoded normal maps and picture grids made elsewhere.

use crate::fsutil::atomic_write;
use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, Rgb};
use refshare_core::{Error, Result};
use std::path::Path;

/// How integer code values of an image relate to radiance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// Code value / max is linear radiance (the default; DiLiGenT's 16-bit PNGs are linear).
    #[default]
    Linear,
    /// Code values are sRGB-encoded (typical for 8-bit photographs): decoded with the sRGB curve.
    Srgb,
}

/// The sample type the file stored, kept so readers can derive a saturation level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BitDepth {
    /// 8-bit integer (PNG, JPEG, TIFF, TGA).
    U8,
    /// 16-bit integer (PNG, TIFF).
    U16,
    /// 16-bit float (OpenEXR half).
    F16,
    /// 32-bit float (OpenEXR).
    F32,
}

impl BitDepth {
    /// True for integer formats, whose largest code value (1.0 after scaling) means "clipped".
    pub fn is_integer(self) -> bool {
        matches!(self, BitDepth::U8 | BitDepth::U16)
    }

    /// The saturation level of an image of this depth, after scaling to `[0, 1]` (every reader's
    /// default): 16-bit at [`SATURATION_CODE_16`] / 65535 (a sensor's response flattens just
    /// below the clip), 8-bit at its top code 1.0; float images never saturate.
    pub fn default_saturation(self) -> Option<f32> {
        match self {
            BitDepth::U16 => Some(SATURATION_CODE_16 / 65535.0),
            BitDepth::U8 => Some(1.0),
            BitDepth::F16 | BitDepth::F32 => None,
        }
    }
}

/// 16-bit code value at or above which a channel counts as saturated: 99.5 % of full scale.
/// On the DiLiGenT ball the sensor clips at 65535 and the codes just below step by 256, so this
/// level catches the clipped highlights and nothing else.
pub const SATURATION_CODE_16: f32 = 65535.0 * 0.995;

/// A decoded image: linear RGB, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height` RGB values.
    pub pixels: Vec<[f32; 3]>,
    /// What the file stored.
    pub bit_depth: BitDepth,
}

/// sRGB transfer function, decoding: encoded value in `[0, 1]` → linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encoding: linear value (clamped to `[0, 1]`) → encoded value.
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit sRGB code of a linear value, `round(255 · linear_to_srgb(c))` (NaN → 0), by a
/// table of the 255 values where the code steps up: a preview of a 512² image costs 786,432 of
/// these, and `powf` made them a tenth of a batch render. Exactly the direct formula's codes
/// (tested at and around every step).
pub fn srgb8(c: f32) -> u8 {
    if c.is_nan() || c <= 0.0 {
        return 0;
    }
    srgb_steps().partition_point(|&t| t <= c) as u8
}

/// `steps[k]` = the smallest f32 in `(0, 1]` whose direct code is `k + 1` or more, found by
/// bisection over the bit patterns (ordered like the values for positive floats; the code is
/// monotone in the value).
fn srgb_steps() -> &'static [f32; 255] {
    static STEPS: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    STEPS.get_or_init(|| {
        std::array::from_fn(|k| {
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if srgb8_direct(f32::from_bits(mid)) as usize > k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            f32::from_bits(lo)
        })
    })
}

/// [`srgb8`] by the formula.
fn srgb8_direct(c: f32) -> u8 {
    (linear_to_srgb(c) * 255.0).round() as u8
}

fn decode(path: &Path) -> Result<DynamicImage> {
    let reader = image::ImageReader::open(path).map_err(|e| Error::io(path, e))?;
    // Said plainly: the decoders' own words for an empty file ("reference to missing bytes") hide it.
    if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
        return Err(Error::format(path, "the image file is empty (0 bytes)"));
    }
    let reader = reader.with_guessed_format().map_err(|e| Error::io(path, e))?;
    let failed = |e: image::ImageError| match e {
        image::ImageError::IoError(io) => Error::io(path, io),
        other => Error::format(path, format!("cannot decode image: {other}")),
    };
    let mut decoder = reader.into_decoder().map_err(failed)?;
    // What `ImageReader::decode` checks and `from_decoder` does not: a header that claims a
    // huge image must not allocate it (the default limit is 512 MiB).
    let total = image::ImageDecoder::total_bytes(&decoder);
    image::Limits::default().reserve(total).map_err(failed)?;
    // A camera's JPEG or TIFF may be stored sideways with an EXIF orientation tag: turn it the
    // way every viewer (and the editor a mask was drawn in) shows it.
    let orientation = image::ImageDecoder::orientation(&mut decoder).map_err(failed)?;
    let mut img = DynamicImage::from_decoder(decoder).map_err(failed)?;
    img.apply_orientation(orientation);
    Ok(img)
}

/// The sample type of an EXR's channels (the `image` crate converts half to f32 silently).
fn exr_bit_depth(path: &Path) -> Result<BitDepth> {
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| Error::format(path, format!("cannot read OpenEXR header: {e}")))?;
    let any_f32 = meta
        .headers
        .iter()
        .flat_map(|h| h.channels.list.iter())
        .any(|c| c.sample_type == exr::meta::attribute::SampleType::F32);
    Ok(if any_f32 { BitDepth::F32 } else { BitDepth::F16 })
}

/// Read an image file as linear RGB (see the module documentation for the conversions).
/// Errors: the file is missing (I/O error naming it) or cannot be decoded, or has an unsupported
/// sample layout (format error naming it).
pub fn read_image(path: &Path, encoding: Encoding) -> Result<RgbImage> {
    let img = decode(path)?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    let n = width * height;
    let mut pixels = Vec::with_capacity(n);
    let bit_depth;
    match &img {
        DynamicImage::ImageLuma8(b) => {
            bit_depth = BitDepth::U8;
            pixels.extend(b.pixels().map(|p| [p.0[0] as f32 / 255.0; 3]));
        }
        DynamicImage::ImageLumaA8(b) => {
            bit_depth = BitDepth::U8;
            pixels.extend(b.pixels().map(|p| [p.0[0] as f32 / 255.0; 3]));
        }
        DynamicImage::ImageRgb8(b) => {
            bit_depth = BitDepth::U8;
            pixels.extend(b.pixels().map(|p| p.0.map(|c| c as f32 / 255.0)));
        }
        DynamicImage::ImageRgba8(b) => {
            bit_depth = BitDepth::U8;
            pixels.extend(b.pixels().map(|p| [p.0[0], p.0[1], p.0[2]].map(|c| c as f32 / 255.0)));
        }
        DynamicImage::ImageLuma16(b) => {
            bit_depth = BitDepth::U16;
            pixels.extend(b.pixels().map(|p| [p.0[0] as f32 / 65535.0; 3]));
        }
        DynamicImage::ImageLumaA16(b) => {
            bit_depth = BitDepth::U16;
            pixels.extend(b.pixels().map(|p| [p.0[0] as f32 / 65535.0; 3]));
        }
        DynamicImage::ImageRgb16(b) => {
            bit_depth = BitDepth::U16;
            pixels.extend(b.pixels().map(|p| p.0.map(|c| c as f32 / 65535.0)));
        }
        DynamicImage::ImageRgba16(b) => {
            bit_depth = BitDepth::U16;
            pixels.extend(b.pixels().map(|p| [p.0[0], p.0[1], p.0[2]].map(|c| c as f32 / 65535.0)));
        }
        DynamicImage::ImageRgb32F(b) => {
            bit_depth = exr_bit_depth(path).unwrap_or(BitDepth::F32);
            pixels.extend(b.pixels().map(|p| p.0));
        }
        DynamicImage::ImageRgba32F(b) => {
            bit_depth = exr_bit_depth(path).unwrap_or(BitDepth::F32);
            pixels.extend(b.pixels().map(|p| [p.0[0], p.0[1], p.0[2]]));
        }
        other => {
            return Err(Error::format(
                path,
                format!(
                    "unsupported pixel layout {:?}: expected grey, grey+alpha, RGB or RGBA",
                    other.color()
                ),
            ))
        }
    }
    if encoding == Encoding::Srgb && bit_depth.is_integer() {
        for p in &mut pixels {
            *p = p.map(srgb_to_linear);
        }
    }
    debug_assert_eq!(pixels.len(), n);
    Ok(RgbImage { width, height, pixels, bit_depth })
}

/// Refuse a JPEG as a mask: its compression rings around every edge, so background pixels near
/// the object come back nonzero ("inside") and a ball's disc comes back ragged.
pub fn check_lossless_mask(path: &Path) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "jpg" || ext == "jpeg" {
        return Err(Error::format(
            path,
            "a mask must be lossless (PNG, TGA, TIFF or EXR): JPEG's compression smears its edges",
        ));
    }
    Ok(())
}

/// Read a mask: any channel nonzero means "inside". Returns `(width, height, mask)`. A JPEG is
/// refused ([`check_lossless_mask`]).
pub fn read_mask(path: &Path) -> Result<(usize, usize, Vec<bool>)> {
    check_lossless_mask(path)?;
    let img = read_image(path, Encoding::Linear)?;
    let mask = img.pixels.iter().map(|p| p.iter().any(|&c| c > 0.0)).collect();
    Ok((img.width, img.height, mask))
}

/// Read a label map (region labels): an 8-bit grey (or grey-valued RGB) PNG or TGA whose code
/// value is the label, `0..=255`. Returns `(width, height, labels)`; other bit depths and
/// coloured pixels are format errors naming the file.
pub fn read_labels(path: &Path) -> Result<(usize, usize, Vec<u8>)> {
    let img = read_image(path, Encoding::Linear)?;
    if img.bit_depth != BitDepth::U8 {
        return Err(Error::format(path, format!("a label map must be 8-bit (found {:?})", img.bit_depth)));
    }
    let code = |c: f32| (c * 255.0).round() as u8;
    let mut labels = Vec::with_capacity(img.pixels.len());
    for (i, p) in img.pixels.iter().enumerate() {
        let l = code(p[0]);
        if code(p[1]) != l || code(p[2]) != l {
            let (row, col) = (i / img.width, i % img.width);
            return Err(Error::format(
                path,
                format!("a label map must be grey: pixel (row {row}, column {col}) is coloured"),
            ));
        }
        labels.push(l);
    }
    Ok((img.width, img.height, labels))
}

/// Write a label map as an 8-bit grey PNG (code value = label), atomically.
pub fn write_labels_png(path: &Path, width: usize, height: usize, labels: &[u8]) -> Result<()> {
    check_size(path, width, height, labels.len())?;
    let buf = ImageBuffer::<Luma<u8>, _>::from_raw(width as u32, height as u32, labels.to_vec())
        .expect("length checked above");
    encode_to(path, DynamicImage::ImageLuma8(buf), ImageFormat::Png)
}

/// Read a normal map: OpenEXR (values are the normal's components), 16-bit PNG (each component
/// encoded as `c = (n + 1) / 2`, so `n = 2c − 1`), `.npy` of shape `H × W × 3`, `f32` or `f64`,
/// C or Fortran order, or a MATLAB v5 `.mat` ([`crate::normal_mat`]). Returns `(width, height, normals)`; normals are not renormalized (the capture's
/// validation rejects non-unit normals inside the mask).
pub fn read_normal_map(path: &Path) -> Result<(usize, usize, Vec<[f32; 3]>)> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "mat" {
        return crate::normal_mat::read_normal_mat(path);
    }
    if ext == "npy" {
        return read_npy_normals(path);
    }
    let img = read_image(path, Encoding::Linear)?;
    let normals = match img.bit_depth {
        BitDepth::F16 | BitDepth::F32 => img.pixels,
        BitDepth::U16 => img.pixels.iter().map(|p| p.map(|c| 2.0 * c - 1.0)).collect(),
        BitDepth::U8 => {
            return Err(Error::format(
                path,
                "8-bit normal map: its quantization (1/255) cannot hold unit normals to 1e-3; \
                 use OpenEXR, 16-bit PNG or .npy",
            ))
        }
    };
    Ok((img.width, img.height, normals))
}

fn read_npy_normals(path: &Path) -> Result<(usize, usize, Vec<[f32; 3]>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let npy = npyz::NpyFile::new(std::io::BufReader::new(file))
        .map_err(|e| Error::format(path, format!("not a readable .npy file: {e}")))?;
    let shape = npy.shape().to_vec();
    if shape.len() != 3 || shape[2] != 3 {
        return Err(Error::format(
            path,
            format!("normal map has shape {shape:?}, expected [height, width, 3]"),
        ));
    }
    let fortran = npy.order() == npyz::Order::Fortran;
    let (height, width) = (shape[0] as usize, shape[1] as usize);
    // The header's shape is the file's word: bound it by the bytes that follow it before
    // anything is allocated (npyz's own product of the dimensions wraps, Cargo.toml).
    let bytes = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    let values_claimed = height.checked_mul(width).and_then(|n| n.checked_mul(3));
    if width == 0 || height == 0 || values_claimed.is_none_or(|n| n as u64 > bytes / 4) {
        return Err(Error::format(
            path,
            format!("normal map has shape {shape:?}, which a file of {bytes} bytes cannot hold"),
        ));
    }
    let type_size = match npy.dtype() {
        npyz::DType::Plain(ts) if ts.type_char() == npyz::TypeChar::Float => ts.size_field(),
        _ => 0, // not a float type: rejected below
    };
    let values: Vec<f64> = match type_size {
        4 => npy
            .into_vec::<f32>()
            .map_err(|e| Error::format(path, format!("cannot read f32 data: {e}")))?
            .into_iter()
            .map(f64::from)
            .collect(),
        8 => npy.into_vec::<f64>().map_err(|e| Error::format(path, format!("cannot read f64 data: {e}")))?,
        _ => return Err(Error::format(path, "normal map must hold f32 or f64 values")),
    };
    if values.len() != width * height * 3 {
        return Err(Error::format(
            path,
            format!("normal map holds {} values, expected {}", values.len(), width * height * 3),
        ));
    }
    // C order: (i, j, k) at 3·(i·W + j) + k; Fortran order: at i + H·(j + W·k).
    let at = |i: usize, j: usize, k: usize| {
        values[if fortran { i + height * (j + width * k) } else { 3 * (i * width + j) + k }] as f32
    };
    let normals = (0..height * width).map(|p| std::array::from_fn(|k| at(p / width, p % width, k))).collect();
    Ok((width, height, normals))
}

fn check_size(path: &Path, width: usize, height: usize, len: usize) -> Result<()> {
    if width == 0
        || height == 0
        || width * height != len
        || width > u32::MAX as usize
        || height > u32::MAX as usize
    {
        return Err(Error::invalid(
            path.display().to_string(),
            format!("cannot write a {width}x{height} image from {len} pixels"),
        ));
    }
    Ok(())
}

fn encode_to(path: &Path, img: DynamicImage, format: ImageFormat) -> Result<()> {
    atomic_write(path, |out| img.write_to(out, format).map_err(std::io::Error::other))
}

/// Write linear RGB radiance as a 32-bit float OpenEXR file (lossless), atomically.
pub fn write_exr(path: &Path, width: usize, height: usize, pixels: &[[f32; 3]]) -> Result<()> {
    check_size(path, width, height, pixels.len())?;
    let flat: Vec<f32> = pixels.iter().flatten().copied().collect();
    let buf = ImageBuffer::<Rgb<f32>, _>::from_raw(width as u32, height as u32, flat)
        .expect("length checked above");
    encode_to(path, DynamicImage::ImageRgb32F(buf), ImageFormat::OpenExr)
}

/// Write an 8-bit sRGB preview of linear radiance: each value is multiplied by `exposure`,
/// clamped to `[0, 1]` and sRGB-encoded. Atomic.
pub fn write_png_preview(
    path: &Path,
    width: usize,
    height: usize,
    pixels: &[[f32; 3]],
    exposure: f32,
) -> Result<()> {
    check_size(path, width, height, pixels.len())?;
    let rgb: Vec<[u8; 3]> = pixels.iter().map(|p| p.map(|c| srgb8(c * exposure))).collect();
    write_png_rgb8(path, width, height, &rgb)
}

/// The 8-bit sRGB preview of [`write_png_preview`] as PNG bytes in memory (for embedding).
pub fn png_preview_bytes(width: usize, height: usize, pixels: &[[f32; 3]], exposure: f32) -> Result<Vec<u8>> {
    check_size(Path::new("preview"), width, height, pixels.len())?;
    let flat: Vec<u8> = pixels.iter().flat_map(|p| p.map(|c| srgb8(c * exposure))).collect();
    let buf =
        ImageBuffer::<Rgb<u8>, _>::from_raw(width as u32, height as u32, flat).expect("length checked above");
    let mut bytes = std::io::Cursor::new(Vec::new());
    DynamicImage::ImageRgb8(buf)
        .write_to(&mut bytes, ImageFormat::Png)
        .map_err(|e| Error::invalid("preview", format!("PNG encoding failed: {e}")))?;
    Ok(bytes.into_inner())
}

/// Write linear values in `[0, 1]` as 16-bit RGB PNG (clamped, rounded to the nearest code), atomically.
pub fn write_png16_linear(path: &Path, width: usize, height: usize, pixels: &[[f32; 3]]) -> Result<()> {
    check_size(path, width, height, pixels.len())?;
    let flat: Vec<u16> = pixels
        .iter()
        .flatten()
        .map(|&c| (if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) } * 65535.0).round() as u16)
        .collect();
    let buf = ImageBuffer::<Rgb<u16>, _>::from_raw(width as u32, height as u32, flat)
        .expect("length checked above");
    encode_to(path, DynamicImage::ImageRgb16(buf), ImageFormat::Png)
}

/// A normal map as a picture: `(n + 1) / 2` in R, G, B (8-bit), black outside `mask`.
pub fn write_normal_png(
    path: &Path,
    width: usize,
    height: usize,
    normal: &[[f32; 3]],
    mask: &[bool],
) -> Result<()> {
    let pixels: Vec<[u8; 3]> = normal
        .iter()
        .zip(mask)
        .map(|(n, &m)| if m { n.map(|c| ((c.clamp(-1.0, 1.0) + 1.0) * 127.5).round() as u8) } else { [0; 3] })
        .collect();
    write_png_rgb8(path, width, height, &pixels)
}

/// Write 8-bit RGB pixels as PNG (for picture grids made elsewhere), atomically.
pub fn write_png_rgb8(path: &Path, width: usize, height: usize, pixels: &[[u8; 3]]) -> Result<()> {
    check_size(path, width, height, pixels.len())?;
    let flat: Vec<u8> = pixels.iter().flatten().copied().collect();
    let buf =
        ImageBuffer::<Rgb<u8>, _>::from_raw(width as u32, height as u32, flat).expect("length checked above");
    encode_to(path, DynamicImage::ImageRgb8(buf), ImageFormat::Png)
}

/// Write a mask as an 8-bit grey PNG (255 inside, 0 outside), atomically.
pub fn write_mask_png(path: &Path, width: usize, height: usize, mask: &[bool]) -> Result<()> {
    check_size(path, width, height, mask.len())?;
    let flat: Vec<u8> = mask.iter().map(|&m| if m { 255 } else { 0 }).collect();
    let buf = ImageBuffer::<Luma<u8>, _>::from_raw(width as u32, height as u32, flat)
        .expect("length checked above");
    encode_to(path, DynamicImage::ImageLuma8(buf), ImageFormat::Png)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::scratch;

    #[test]
    fn srgb8_by_table_is_the_formula_at_and_around_every_step_and_across_the_range() {
        let near_steps = srgb_steps().iter().flat_map(|t| {
            let b = t.to_bits();
            (b.saturating_sub(64)..=b + 64).map(f32::from_bits)
        });
        let across = (0..=1.0f32.to_bits()).step_by(997).map(f32::from_bits);
        let special =
            [0.0, -0.0, -1.0, 1.0, 1.5, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, f32::MIN_POSITIVE];
        for c in near_steps.chain(across).chain(special) {
            assert_eq!(srgb8(c), srgb8_direct(c), "{c:e} ({:#x})", c.to_bits());
        }
        // The steps are where the codes change: 255 distinct, increasing values.
        assert!(srgb_steps().windows(2).all(|w| w[0] < w[1]));
    }

    /// A deterministic pseudo-random sequence in [0, 1) (no dependency needed for test data).
    fn values(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 40) as f32 / (1u64 << 24) as f32
            })
            .collect()
    }

    fn rgb(n: usize, seed: u64, scale: f32) -> Vec<[f32; 3]> {
        values(3 * n, seed).chunks_exact(3).map(|c| [c[0] * scale, c[1] * scale, c[2] * scale]).collect()
    }

    #[test]
    fn f32_exr_round_trips_exactly() {
        let dir = scratch("exr");
        let (w, h) = (7, 5);
        let mut px = rgb(w * h, 1, 40.0);
        px[3] = [1e-30, 3.4e38, 0.0];
        px[4] = [-2.5, 1.0 / 3.0, 12345.678];
        let path = dir.join("r.exr");
        write_exr(&path, w, h, &px).unwrap();
        let img = read_image(&path, Encoding::Srgb).unwrap(); // encoding is ignored for EXR
        assert_eq!((img.width, img.height, img.bit_depth), (w, h, BitDepth::F32));
        assert_eq!(img.pixels, px);
    }

    #[test]
    fn half_exr_reads_within_half_precision() {
        let dir = scratch("half");
        let (w, h) = (6, 4);
        let px = rgb(w * h, 2, 8.0);
        let path = dir.join("h.exr");
        exr::prelude::write_rgb_file(&path, w, h, |x, y| {
            let p = px[y * w + x];
            (half::f16::from_f32(p[0]), half::f16::from_f32(p[1]), half::f16::from_f32(p[2]))
        })
        .unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!((img.width, img.height, img.bit_depth), (w, h, BitDepth::F16));
        for (a, b) in img.pixels.iter().flatten().zip(px.iter().flatten()) {
            // half has an 11-bit significand: relative rounding error ≤ 2^-11.
            assert!((a - b).abs() <= b.abs() * 2f32.powi(-11) + 1e-7, "{a} vs {b}");
        }
    }

    #[test]
    fn png16_round_trips_exactly_on_code_values() {
        let dir = scratch("png16");
        let (w, h) = (9, 3);
        let px: Vec<[f32; 3]> =
            rgb(w * h, 3, 1.0).into_iter().map(|p| p.map(|c| (c * 65535.0).round() / 65535.0)).collect();
        let path = dir.join("a.png");
        write_png16_linear(&path, w, h, &px).unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!(img.bit_depth, BitDepth::U16);
        assert_eq!(img.pixels, px);
    }

    #[test]
    fn srgb_decode_inverts_encode() {
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            assert!((srgb_to_linear(linear_to_srgb(x)) - x).abs() < 1e-5, "{x}");
            assert!((linear_to_srgb(srgb_to_linear(x)) - x).abs() < 1e-5, "{x}");
        }
        // The curve's known anchors: 0 → 0, 1 → 1, mid-grey 0.5 encoded is ≈ 0.214 linear.
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
    }

    #[test]
    fn eight_bit_preview_decodes_to_the_exposed_radiance() {
        let dir = scratch("preview");
        let (w, h) = (8, 8);
        let px = rgb(w * h, 4, 2.0);
        let path = dir.join("p.png");
        write_png_preview(&path, w, h, &px, 0.5).unwrap();
        let img = read_image(&path, Encoding::Srgb).unwrap();
        assert_eq!(img.bit_depth, BitDepth::U8);
        for (a, b) in img.pixels.iter().flatten().zip(px.iter().flatten()) {
            let want = (b * 0.5).min(1.0);
            // One 8-bit sRGB code step is at most ≈ 0.0141 in linear units (at the top of the range).
            assert!((a - want).abs() < 0.0075 + 1e-6, "{a} vs {want}");
        }
        // The same file read as linear is the encoded value, not the radiance.
        let lin = read_image(&path, Encoding::Linear).unwrap();
        assert!((lin.pixels[0][0] - linear_to_srgb(px[0][0] * 0.5)).abs() < 0.5 / 255.0 + 1e-6);
    }

    #[test]
    fn grey_and_alpha_images_become_rgb() {
        let dir = scratch("grey");
        let path = dir.join("g.png");
        image::GrayAlphaImage::from_raw(2, 1, vec![0, 255, 51, 0]).unwrap().save(&path).unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!(img.pixels, vec![[0.0; 3], [0.2; 3]]);
        let path = dir.join("rgba.png");
        image::RgbaImage::from_raw(1, 1, vec![255, 0, 51, 7]).unwrap().save(&path).unwrap();
        assert_eq!(read_image(&path, Encoding::Linear).unwrap().pixels, vec![[1.0, 0.0, 0.2]]);
        let path = dir.join("t.tga");
        image::RgbImage::from_raw(1, 2, vec![255, 0, 51, 0, 0, 255]).unwrap().save(&path).unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!(img.pixels, vec![[1.0, 0.0, 0.2], [0.0, 0.0, 1.0]]);
    }

    #[test]
    fn tga_rows_follow_the_header_origin() {
        // Uncompressed 24-bit TGA, 1 × 2, pixels stored blue-green-red. With the origin bit
        // clear (bottom left, what most writers use, the UW photometric-stereo set among them)
        // the first stored row is the bottom one; with bit 5 set it is the top one.
        let dir = scratch("tga-origin");
        for (descriptor, top_first) in [(0u8, false), (0x20, true)] {
            let mut bytes = vec![0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 2, 0, 24, descriptor];
            bytes.extend([0, 0, 255, 255, 0, 0]); // stored rows: red, then blue
            let path = dir.join(format!("o{descriptor}.tga"));
            std::fs::write(&path, &bytes).unwrap();
            let img = read_image(&path, Encoding::Linear).unwrap();
            let (red, blue) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
            let want = if top_first { vec![red, blue] } else { vec![blue, red] };
            assert_eq!(img.pixels, want, "descriptor {descriptor:#x}");
        }
    }

    #[test]
    fn jpeg_and_16_bit_tiff_photos_read_like_png() {
        let dir = scratch("jpeg-tiff");
        let path = dir.join("p.tiff");
        let values: Vec<u16> = vec![65535, 0, 13107, 0, 0, 65535];
        image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(1, 2, values).unwrap().save(&path).unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!(
            (img.bit_depth, img.pixels.clone()),
            (BitDepth::U16, vec![[1.0, 0.0, 0.2], [0.0, 0.0, 1.0]])
        );
        let path = dir.join("p.jpg");
        image::RgbImage::from_pixel(8, 8, Rgb([200, 100, 50])).save(&path).unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!((img.width, img.height, img.bit_depth), (8, 8, BitDepth::U8));
        for (got, want) in img.pixels[27].iter().zip([200.0, 100.0, 50.0]) {
            assert!((got * 255.0 - want).abs() < 4.0, "{:?}", img.pixels[27]);
        }
    }

    #[test]
    fn a_jpeg_mask_is_refused_naming_the_file() {
        let dir = scratch("jpeg-mask");
        let path = dir.join("object.mask.jpg");
        image::RgbImage::from_pixel(8, 8, Rgb([255, 255, 255])).save(&path).unwrap();
        let msg = read_mask(&path).unwrap_err().to_string();
        assert!(msg.contains("object.mask.jpg") && msg.contains("lossless"), "{msg}");
    }

    #[test]
    fn a_jpeg_stored_sideways_is_turned_by_its_exif_orientation() {
        // Stored 16 × 8, left half red, right half blue, tagged orientation 6 (shown turned 90°
        // clockwise): seen 8 × 16, red on top.
        let stored =
            image::RgbImage::from_fn(16, 8, |x, _| if x < 8 { Rgb([255, 0, 0]) } else { Rgb([0, 0, 255]) });
        let mut jpeg = Vec::new();
        stored.write_to(&mut std::io::Cursor::new(&mut jpeg), ImageFormat::Jpeg).unwrap();
        // An APP1 EXIF segment after the SOI marker: a little-endian TIFF header and one IFD
        // entry, Orientation (0x0112), SHORT, 1 value: 6.
        let mut tiff = b"II*\0\x08\0\0\0\x01\0\x12\x01\x03\0\x01\0\0\0\x06\0\0\0\0\0\0\0".to_vec();
        let mut app1 = b"Exif\0\0".to_vec();
        app1.append(&mut tiff);
        let len = (app1.len() + 2) as u16;
        let mut file = vec![0xFF, 0xD8, 0xFF, 0xE1, (len >> 8) as u8, len as u8];
        file.extend(app1);
        file.extend(&jpeg[2..]);
        let dir = scratch("exif");
        let path = dir.join("sideways.jpg");
        std::fs::write(&path, file).unwrap();
        let img = read_image(&path, Encoding::Linear).unwrap();
        assert_eq!((img.width, img.height), (8, 16));
        let (top, bottom) = (img.pixels[4 * 8 + 4], img.pixels[12 * 8 + 4]);
        assert!(top[0] > 0.8 && top[2] < 0.2 && bottom[2] > 0.8 && bottom[0] < 0.2, "{top:?} {bottom:?}");
    }

    #[test]
    fn mask_reads_nonzero_as_inside() {
        let dir = scratch("mask");
        let path = dir.join("m.png");
        let mask = vec![true, false, false, true, true, false];
        write_mask_png(&path, 3, 2, &mask).unwrap();
        assert_eq!(read_mask(&path).unwrap(), (3, 2, mask));
    }

    #[test]
    fn normal_maps_from_exr_png16_and_npy_agree() {
        let dir = scratch("normals");
        let (w, h) = (4, 3);
        let normals: Vec<[f32; 3]> = rgb(w * h, 5, 2.0)
            .into_iter()
            .map(|p| {
                let v = [p[0] - 1.0, p[1] - 1.0, p[2] - 1.0];
                let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                v.map(|c| c / l)
            })
            .collect();
        let exr_path = dir.join("n.exr");
        write_exr(&exr_path, w, h, &normals).unwrap();
        assert_eq!(read_normal_map(&exr_path).unwrap(), (w, h, normals.clone()));

        let png_path = dir.join("n.png");
        let encoded: Vec<[f32; 3]> = normals.iter().map(|n| n.map(|c| (c + 1.0) / 2.0)).collect();
        write_png16_linear(&png_path, w, h, &encoded).unwrap();
        let (pw, ph, from_png) = read_normal_map(&png_path).unwrap();
        assert_eq!((pw, ph), (w, h));
        for (a, b) in from_png.iter().flatten().zip(normals.iter().flatten()) {
            assert!((a - b).abs() <= 1.0 / 65535.0 + 1e-6, "{a} vs {b}"); // half a code step × 2
        }

        let npy_path = dir.join("n.npy");
        write_npy_f64(&npy_path, &[h, w, 3], normals.iter().flatten().map(|&c| c as f64));
        assert_eq!(read_normal_map(&npy_path).unwrap(), (w, h, normals));
    }

    /// A minimal `.npy` (format 1.0) writer, written from the format's specification so that the
    /// reader is tested against a file it did not produce.
    fn write_npy_f64(path: &Path, shape: &[usize], data: impl Iterator<Item = f64>) {
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        let mut header =
            format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({}), }}", dims.join(", "));
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        bytes.extend((header.len() as u16).to_le_bytes());
        bytes.extend(header.as_bytes());
        for v in data {
            bytes.extend(v.to_le_bytes());
        }
        std::fs::write(path, bytes).unwrap();
    }

    #[test]
    fn npy_with_wrong_shape_is_a_format_error_naming_the_file() {
        let dir = scratch("npy-bad");
        let path = dir.join("bad.npy");
        write_npy_f64(&path, &[2, 2], (0..4).map(|i| i as f64));
        let msg = read_normal_map(&path).unwrap_err().to_string();
        assert!(msg.contains("bad.npy") && msg.contains("shape"), "{msg}");
    }

    #[test]
    fn npy_whose_shape_its_data_cannot_fill_is_refused_before_reading() {
        // A header claiming 2 × 2⁶² × 3 values over 48 bytes of data (fuzz/ image found a shape
        // whose product overflowed).
        let dir = scratch("npy-huge");
        let path = dir.join("huge.npy");
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 4611686018427387904, 3), }";
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        let padded = format!("{header:<117}\n");
        bytes.extend((padded.len() as u16).to_le_bytes());
        bytes.extend(padded.as_bytes());
        bytes.extend([0u8; 48]);
        std::fs::write(&path, bytes).unwrap();
        let msg = read_normal_map(&path).unwrap_err().to_string();
        assert!(msg.contains("huge.npy") && msg.contains("cannot hold"), "{msg}");
    }

    #[test]
    fn eight_bit_normal_map_is_rejected() {
        let dir = scratch("n8");
        let path = dir.join("n8.png");
        write_png_rgb8(&path, 1, 1, &[[128, 128, 255]]).unwrap();
        let msg = read_normal_map(&path).unwrap_err().to_string();
        assert!(msg.contains("n8.png") && msg.contains("8-bit"), "{msg}");
    }

    #[test]
    fn missing_and_undecodable_files_are_errors_naming_them() {
        let dir = scratch("bad");
        let missing = dir.join("missing.png");
        let msg = read_image(&missing, Encoding::Linear).unwrap_err().to_string();
        assert!(msg.contains("missing.png"), "{msg}");
        let garbage = dir.join("garbage.png");
        std::fs::write(&garbage, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
        let msg = read_image(&garbage, Encoding::Linear).unwrap_err().to_string();
        assert!(msg.contains("garbage.png") && msg.contains("decode"), "{msg}");
    }

    #[test]
    fn writers_reject_wrong_pixel_counts() {
        let dir = scratch("count");
        let msg = write_exr(&dir.join("x.exr"), 3, 3, &[[0.0; 3]; 8]).unwrap_err().to_string();
        assert!(msg.contains("x.exr") && msg.contains("3x3"), "{msg}");
    }
}

#[cfg(test)]
mod layout_tests {
    use super::*;
    use crate::test_support::scratch;

    #[test]
    fn exr_without_rgb_channels_is_a_format_error_naming_the_file() {
        let dir = scratch("exr-y");
        let path = dir.join("depth.exr");
        let channel = exr::prelude::AnyChannel::new("Z", exr::prelude::FlatSamples::F32(vec![1.0; 4]));
        let layer = exr::prelude::Layer::new(
            (2, 2),
            exr::prelude::LayerAttributes::named("depth"),
            exr::prelude::Encoding::UNCOMPRESSED,
            exr::prelude::AnyChannels::sort(smallvec_one(channel)),
        );
        exr::prelude::WritableImage::write(&exr::prelude::Image::from_layer(layer)).to_file(&path).unwrap();
        let msg = read_image(&path, Encoding::Linear).unwrap_err().to_string();
        assert!(msg.contains("depth.exr") && msg.contains("rgb"), "{msg}");
    }

    fn smallvec_one(
        c: exr::prelude::AnyChannel<exr::prelude::FlatSamples>,
    ) -> exr::prelude::SmallVec<[exr::prelude::AnyChannel<exr::prelude::FlatSamples>; 4]> {
        let mut v = exr::prelude::SmallVec::new();
        v.push(c);
        v
    }
}
