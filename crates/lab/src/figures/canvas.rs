//! An 8-bit RGB raster with the few drawing operations figures need: rectangles, lines, text in
//! the embedded font, pasting images, and PNG output.

use super::font::{self, ADVANCE, GLYPH_HEIGHT, GLYPH_WIDTH};
use refshare_core::{Error, Result};
use std::path::Path;

/// An 8-bit sRGB colour.
pub type Rgb8 = [u8; 3];

/// White.
pub const WHITE: Rgb8 = [255, 255, 255];
/// Black.
pub const BLACK: Rgb8 = [0, 0, 0];
/// Light grey for grid lines.
pub const GRID_GREY: Rgb8 = [225, 225, 225];

/// An RGB raster, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height` pixels.
    pub pixels: Vec<Rgb8>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb8) -> Canvas {
        Canvas { width, height, pixels: vec![background; width * height] }
    }

    /// The pixel at column `x`, row `y` (`None` outside).
    pub fn get(&self, x: usize, y: usize) -> Option<Rgb8> {
        (x < self.width && y < self.height).then(|| self.pixels[y * self.width + x])
    }

    /// Set one pixel; coordinates outside the canvas are ignored (clipping).
    pub fn set(&mut self, x: i64, y: i64, c: Rgb8) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = c;
        }
    }

    /// Fill the rectangle with top-left corner `(x, y)`, clipped to the canvas.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: usize, h: usize, c: Rgb8) {
        for yy in y..y + h as i64 {
            for xx in x..x + w as i64 {
                self.set(xx, yy, c);
            }
        }
    }

    /// The outline of a rectangle, one pixel wide.
    pub fn stroke_rect(&mut self, x: i64, y: i64, w: usize, h: usize, c: Rgb8) {
        if w == 0 || h == 0 {
            return;
        }
        let (x1, y1) = (x + w as i64 - 1, y + h as i64 - 1);
        self.line(x, y, x1, y, c, 1);
        self.line(x, y1, x1, y1, c, 1);
        self.line(x, y, x, y1, c, 1);
        self.line(x1, y, x1, y1, c, 1);
    }

    /// A straight line (Bresenham) drawn with a square brush `thickness` pixels wide.
    pub fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb8, thickness: usize) {
        let t = thickness.max(1) as i64;
        let off = (t - 1) / 2;
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.fill_rect(x - off, y - off, t as usize, t as usize, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Width in pixels of `text` drawn at integer `scale`.
    pub fn text_width(text: &str, scale: usize) -> usize {
        let n = text.chars().count();
        if n == 0 {
            0
        } else {
            (n * ADVANCE - 1) * scale
        }
    }

    /// Height in pixels of one line of text at `scale`.
    pub fn text_height(scale: usize) -> usize {
        GLYPH_HEIGHT * scale
    }

    /// Draw `text` with its top-left corner at `(x, y)` in the embedded 5×7 font, each font pixel
    /// a `scale × scale` square.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: usize, c: Rgb8) {
        let s = scale.max(1);
        for (i, ch) in text.chars().enumerate() {
            let gx = x + (i * ADVANCE * s) as i64;
            for (row, bits) in font::glyph(ch).iter().enumerate() {
                for col in 0..GLYPH_WIDTH {
                    if bits & (1 << (GLYPH_WIDTH - 1 - col)) != 0 {
                        self.fill_rect(gx + (col * s) as i64, y + (row * s) as i64, s, s, c);
                    }
                }
            }
        }
    }

    /// Draw `text` rotated a quarter turn anticlockwise (reading bottom to top, as a y-axis
    /// label), its bounding box's top-left corner at `(x, y)`.
    pub fn text_vertical(&mut self, x: i64, y: i64, text: &str, scale: usize, c: Rgb8) {
        let s = scale.max(1);
        let len = Canvas::text_width(text, s) as i64;
        for (i, ch) in text.chars().enumerate() {
            for (row, bits) in font::glyph(ch).iter().enumerate() {
                for col in 0..GLYPH_WIDTH {
                    if bits & (1 << (GLYPH_WIDTH - 1 - col)) != 0 {
                        // Horizontal position along the text becomes the upward coordinate.
                        let along = (i * ADVANCE * s + col * s) as i64;
                        self.fill_rect(x + (row * s) as i64, y + len - along - s as i64, s, s, c);
                    }
                }
            }
        }
    }

    /// Paste a `w × h` image with its top-left corner at `(x, y)`, each source pixel enlarged to a
    /// `scale × scale` block (nearest neighbour), clipped to the canvas.
    pub fn blit(&mut self, x: i64, y: i64, w: usize, h: usize, pixels: &[Rgb8], scale: usize) {
        let s = scale.max(1);
        for r in 0..h {
            for col in 0..w {
                let p = pixels[r * w + col];
                self.fill_rect(x + (col * s) as i64, y + (r * s) as i64, s, s, p);
            }
        }
    }

    /// Encode as an 8-bit RGB PNG.
    pub fn encode_png(&self) -> Result<Vec<u8>> {
        let raw: Vec<u8> = self.pixels.iter().flatten().copied().collect();
        let img = image::RgbImage::from_raw(self.width as u32, self.height as u32, raw)
            .ok_or_else(|| Error::invalid("figure", "pixel buffer does not match its size"))?;
        let mut bytes = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .map_err(|e| Error::invalid("figure", format!("PNG encoding failed: {e}")))?;
        Ok(bytes)
    }

    /// Write as a PNG, atomically (a temporary file in the same folder, then a rename), so that
    /// a reader never sees half a figure.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let bytes = self.encode_png()?;
        super::write_atomic(path, &bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink(c: &Canvas) -> usize {
        c.pixels.iter().filter(|&&p| p != WHITE).count()
    }

    #[test]
    fn line_covers_both_end_points_and_diagonals() {
        let mut c = Canvas::new(10, 10, WHITE);
        c.line(1, 1, 8, 8, BLACK, 1);
        for i in 1..=8 {
            assert_eq!(c.get(i, i), Some(BLACK));
        }
        assert_eq!(ink(&c), 8);
        let mut c = Canvas::new(10, 10, WHITE);
        c.line(8, 2, 0, 2, BLACK, 1);
        assert_eq!(ink(&c), 9);
    }

    #[test]
    fn drawing_outside_is_clipped() {
        let mut c = Canvas::new(4, 4, WHITE);
        c.line(-10, -10, 20, 20, BLACK, 3);
        c.text(-3, 2, "Wide text", 2, BLACK);
        assert_eq!(c.pixels.len(), 16);
    }

    #[test]
    fn text_draws_the_glyph_bits_and_rotation_keeps_ink() {
        let mut c = Canvas::new(40, 20, WHITE);
        c.text(0, 0, "I", 1, BLACK);
        // 'I' = ".###." then four "..#.." then ".###.": 3 + 5 + 3 ink pixels.
        assert_eq!(ink(&c), 11);
        assert_eq!(c.get(2, 3), Some(BLACK));
        assert_eq!(c.get(0, 3), Some(WHITE));
        let mut h = Canvas::new(60, 60, WHITE);
        h.text(0, 0, "Err 12%", 2, BLACK);
        let mut v = Canvas::new(60, 60, WHITE);
        v.text_vertical(0, 0, "Err 12%", 2, BLACK);
        assert_eq!(ink(&h), ink(&v));
        assert_eq!(Canvas::text_width("ab", 2), 22);
    }

    #[test]
    fn png_round_trips_through_the_image_crate() {
        let mut c = Canvas::new(7, 5, [10, 20, 30]);
        c.set(3, 2, [200, 100, 50]);
        let bytes = c.encode_png().unwrap();
        let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
        assert_eq!((back.width(), back.height()), (7, 5));
        assert_eq!(back.get_pixel(3, 2).0, [200, 100, 50]);
        assert_eq!(back.get_pixel(0, 0).0, [10, 20, 30]);
    }
}
