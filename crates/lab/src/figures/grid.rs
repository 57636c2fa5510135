//! Picture grids: rows of images (e.g. one row per test light) under column titles, with an
//! optional colour bar for the error-map column — the figure people look at first.

use super::canvas::{Canvas, Rgb8, BLACK, WHITE};
use super::colormap;
use refshare_core::{Error, Result};

/// One row of a [`PictureGrid`]: a label and one image per column.
#[derive(Clone, Debug)]
pub struct GridRow {
    /// Written to the left of the row (e.g. the light direction).
    pub label: String,
    /// One `width × height` image per column.
    pub cells: Vec<Vec<Rgb8>>,
}

/// A grid of same-sized images with column titles and row labels.
#[derive(Clone, Debug)]
pub struct PictureGrid {
    /// Width of every cell image in pixels (before enlargement).
    pub width: usize,
    /// Height of every cell image in pixels.
    pub height: usize,
    /// One title per column.
    pub column_titles: Vec<String>,
    /// The rows.
    pub rows: Vec<GridRow>,
    /// When set, a viridis colour bar from 0 to this value is drawn right of the last column.
    pub colour_bar_scale: Option<f32>,
    /// A line of text under the grid (e.g. the error of the whole set).
    pub caption: String,
}

const MARGIN: usize = 8;
const TITLE_SCALE: usize = 2;

impl PictureGrid {
    /// Integer enlargement so that small images (64 px) stay legible next to the text.
    fn zoom(&self) -> usize {
        (160 / self.width.max(self.height).max(1)).clamp(1, 4)
    }

    /// The column titles' text scale: large when every title fits over its column (and the gap
    /// beside it), else small, so that neighbouring titles never run into each other.
    fn title_scale(&self) -> usize {
        let room = self.width * self.zoom() + MARGIN;
        let fits = self.column_titles.iter().all(|t| Canvas::text_width(t, TITLE_SCALE) <= room);
        if fits {
            TITLE_SCALE
        } else {
            1
        }
    }

    /// Draw the grid. Errors when a row has the wrong number of cells or a cell the wrong size.
    pub fn render(&self) -> Result<Canvas> {
        let cols = self.column_titles.len();
        for (i, row) in self.rows.iter().enumerate() {
            if row.cells.len() != cols {
                return Err(Error::invalid(
                    "picture grid",
                    format!("row {i} has {} images for {cols} columns", row.cells.len()),
                ));
            }
            if let Some(c) = row.cells.iter().find(|c| c.len() != self.width * self.height) {
                return Err(Error::invalid(
                    "picture grid",
                    format!(
                        "row {i} has an image of {} pixels, expected {}",
                        c.len(),
                        self.width * self.height
                    ),
                ));
            }
        }
        let z = self.zoom();
        let (cw, ch) = (self.width * z, self.height * z);
        let label_w = self.rows.iter().map(|r| Canvas::text_width(&r.label, 1)).max().unwrap_or(0) + MARGIN;
        let title_scale = self.title_scale();
        let title_h = Canvas::text_height(title_scale) + 2 * MARGIN;
        let bar_w = self.colour_bar_scale.map_or(0, |scale| colormap::colour_bar_width(14, scale) + MARGIN);
        // A caption of several lines (`\n`) widens the canvas to its longest line.
        let lines: Vec<&str> =
            if self.caption.is_empty() { Vec::new() } else { self.caption.lines().collect() };
        let line_h = Canvas::text_height(1) + 3;
        let caption_h = if lines.is_empty() { 0 } else { lines.len() * line_h + MARGIN };
        let caption_w = lines.iter().map(|l| Canvas::text_width(l, 1)).max().unwrap_or(0) + 2 * MARGIN;
        let width = (MARGIN + label_w + cols * (cw + MARGIN) + bar_w).max(caption_w);
        let height = title_h + self.rows.len() * (ch + MARGIN) + caption_h + MARGIN;
        let mut canvas = Canvas::new(width, height, WHITE);
        let x0 = (MARGIN + label_w) as i64;
        for (c, title) in self.column_titles.iter().enumerate() {
            let tw = Canvas::text_width(title, title_scale) as i64;
            let cx = x0 + (c * (cw + MARGIN)) as i64 + (cw as i64 - tw) / 2;
            canvas.text(cx.max(0), MARGIN as i64, title, title_scale, BLACK);
        }
        for (r, row) in self.rows.iter().enumerate() {
            let y = (title_h + r * (ch + MARGIN)) as i64;
            canvas.text(MARGIN as i64, y + (ch / 2) as i64 - 3, &row.label, 1, BLACK);
            for (c, cell) in row.cells.iter().enumerate() {
                canvas.blit(x0 + (c * (cw + MARGIN)) as i64, y, self.width, self.height, cell, z);
            }
        }
        if let Some(scale) = self.colour_bar_scale {
            let bx = x0 + (cols * (cw + MARGIN)) as i64;
            let bh = (self.rows.len() * (ch + MARGIN)).saturating_sub(MARGIN).max(16);
            colormap::colour_bar(&mut canvas, bx, title_h as i64, 14, bh, scale, BLACK);
        }
        let y = title_h + self.rows.len() * (ch + MARGIN);
        for (i, line) in lines.iter().enumerate() {
            canvas.text(MARGIN as i64, (y + i * line_h) as i64, line, 1, BLACK);
        }
        Ok(canvas)
    }
}

/// One row of a comparison: what to call it, the true image and the predicted one (linear RGB).
pub struct Comparison<'a> {
    /// Row label.
    pub label: String,
    /// The true radiance image.
    pub truth: &'a [[f32; 3]],
    /// The model's prediction.
    pub predicted: &'a [[f32; 3]],
    /// This row's counted pixels, when they differ from the grid's mask (e.g. pixels saturated
    /// in this test image left out: they show black in the error map and do not set its scale).
    pub valid: Option<&'a [bool]>,
}

impl<'a> Comparison<'a> {
    /// A row whose counted pixels are the grid's mask.
    pub fn new(label: impl Into<String>, truth: &'a [[f32; 3]], predicted: &'a [[f32; 3]]) -> Self {
        Comparison { label: label.into(), truth, predicted, valid: None }
    }
}

/// The standard comparison figure: columns "true", "predicted", "error" for each row, previews
/// at `exposure`, error maps `|Î − I|` (RMS over channels) on ONE log scale for all rows (its top
/// the 99th percentile of the errors shown), with its colour bar. `valid` marks the pixels that count (the mask), unless a
/// row brings its own [`Comparison::valid`].
pub fn comparison_grid(
    width: usize,
    height: usize,
    valid: &[bool],
    rows: &[Comparison<'_>],
    exposure: f32,
    caption: &str,
) -> Result<PictureGrid> {
    let n = width * height;
    if valid.len() != n {
        return Err(Error::invalid(
            "comparison grid",
            format!("mask has {} pixels, expected {n}", valid.len()),
        ));
    }
    for row in rows {
        if row.truth.len() != n || row.predicted.len() != n || row.valid.is_some_and(|v| v.len() != n) {
            return Err(Error::invalid(
                "comparison grid",
                format!("row {:?}: images must have {width}x{height} pixels", row.label),
            ));
        }
    }
    let errors: Vec<Vec<f32>> = rows
        .iter()
        .map(|r| colormap::error_magnitude(r.predicted, r.truth, r.valid.unwrap_or(valid)))
        .collect();
    let scale = colormap::error_scale(
        rows.iter().zip(&errors).map(|(r, e)| (e.as_slice(), r.valid.unwrap_or(valid))),
    );
    let grid_rows = rows
        .iter()
        .zip(&errors)
        .map(|(r, e)| GridRow {
            label: r.label.clone(),
            cells: vec![
                colormap::preview(r.truth, exposure),
                colormap::preview(r.predicted, exposure),
                colormap::error_map(e, r.valid.unwrap_or(valid), scale),
            ],
        })
        .collect();
    Ok(PictureGrid {
        width,
        height,
        column_titles: vec!["true".into(), "predicted".into(), "|error|".into()],
        rows: grid_rows,
        colour_bar_scale: Some(scale),
        caption: caption.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparison_grid_places_images_and_shares_one_error_scale() {
        let (w, h) = (4, 4);
        let valid = vec![true; 16];
        let truth = vec![[0.5f32; 3]; 16];
        let exact = truth.clone();
        let off: Vec<[f32; 3]> = truth.iter().map(|p| p.map(|c| c + 0.25)).collect();
        let rows = [Comparison::new("exact", &truth, &exact), Comparison::new("off", &truth, &off)];
        let grid = comparison_grid(w, h, &valid, &rows, 1.0, "caption").unwrap();
        assert_eq!(grid.colour_bar_scale, Some(0.25));
        // The exact row's error map is all viridis(0); the other all viridis(1).
        assert!(grid.rows[0].cells[2].iter().all(|&c| c == colormap::viridis(0.0)));
        assert!(grid.rows[1].cells[2].iter().all(|&c| c == colormap::viridis(1.0)));
        let canvas = grid.render().unwrap();
        assert!(canvas.width > 3 * w * grid.zoom() && canvas.height > 2 * h * grid.zoom());
        // The colour bar's labels fit: the right margin column is background.
        assert!((0..canvas.height).all(|y| canvas.get(canvas.width - 1, y) == Some(WHITE)));
        // The preview colour of the true image appears on the canvas.
        let grey = colormap::preview(&truth[..1], 1.0)[0];
        assert!(canvas.pixels.contains(&grey));
    }

    #[test]
    fn a_caption_of_several_lines_fits_on_the_canvas() {
        let (w, h) = (2, 2);
        let valid = vec![true; 4];
        let truth = vec![[0.5f32; 3]; 4];
        let rows = [Comparison::new("r", &truth, &truth)];
        let plain = comparison_grid(w, h, &valid, &rows, 1.0, "").unwrap().render().unwrap();
        let long = "a caption much longer than the three small pictures above it are wide";
        let two =
            comparison_grid(w, h, &valid, &rows, 1.0, &format!("{long}\nsecond")).unwrap().render().unwrap();
        assert!(two.width >= Canvas::text_width(long, 1) && two.width > plain.width);
        assert_eq!(two.height, plain.height + 2 * (Canvas::text_height(1) + 3) + MARGIN);
        // A long top label of the colour bar (the demo's `>=0.00239` was cut at the edge) fits.
        let off: Vec<[f32; 3]> = truth.iter().map(|p| p.map(|c| c + 0.00239)).collect();
        let rows = [Comparison::new("r", &truth, &off)];
        let canvas = comparison_grid(w, h, &valid, &rows, 1.0, "").unwrap().render().unwrap();
        assert!((0..canvas.height).all(|y| canvas.get(canvas.width - 1, y) == Some(WHITE)));
    }

    #[test]
    fn column_titles_too_wide_for_their_columns_shrink_instead_of_overlapping() {
        let cell = vec![WHITE; 128 * 128];
        let grid = |titles: &[&str]| PictureGrid {
            width: 128,
            height: 128,
            column_titles: titles.iter().map(|t| t.to_string()).collect(),
            rows: vec![GridRow { label: "r".into(), cells: vec![cell.clone(); titles.len()] }],
            colour_bar_scale: None,
            caption: String::new(),
        };
        assert_eq!(grid(&["truth", "sharing 10"]).title_scale(), TITLE_SCALE);
        // E6's strip: `no-sharing 150` at scale 2 is wider than a 128-px column.
        let e6 = grid(&["truth", "no-sharing 150"]);
        assert_eq!(e6.title_scale(), 1);
        assert!(Canvas::text_width("no-sharing 150", 1) <= 128);
        e6.render().unwrap();
    }

    #[test]
    fn mismatched_sizes_are_errors() {
        let valid = vec![true; 4];
        let a = vec![[0.0f32; 3]; 4];
        let b = vec![[0.0f32; 3]; 3];
        let rows = [Comparison::new("x", &a, &b)];
        assert!(comparison_grid(2, 2, &valid, &rows, 1.0, "").is_err());
        let grid = PictureGrid {
            width: 2,
            height: 2,
            column_titles: vec!["a".into(), "b".into()],
            rows: vec![GridRow { label: "r".into(), cells: vec![vec![WHITE; 4]] }],
            colour_bar_scale: None,
            caption: String::new(),
        };
        assert!(grid.render().unwrap_err().to_string().contains("1 images for 2 columns"));
    }

    #[test]
    fn a_row_mask_hides_its_pixels_and_keeps_them_out_of_the_scale() {
        let valid = vec![true; 4];
        let truth = vec![[1.0f32; 3]; 4];
        let mut pred = truth.clone();
        pred[0] = [9.0; 3]; // a saturated pixel's wild error
        pred[1] = [1.5; 3];
        let row_valid = [false, true, true, true];
        let rows = [Comparison { valid: Some(&row_valid), ..Comparison::new("sat", &truth, &pred) }];
        let grid = comparison_grid(2, 2, &valid, &rows, 1.0, "").unwrap();
        assert_eq!(grid.colour_bar_scale, Some(0.5));
        assert_eq!(grid.rows[0].cells[2][0], BLACK);
        assert_eq!(grid.rows[0].cells[2][1], colormap::viridis(1.0));
    }
}
