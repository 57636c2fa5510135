//! Per-texel maps over surface coordinates `[0, 1]²` (albedo maps, region labels): the one
//! texel convention every map and every sample set shares.
//!
//! Texel `(row, col)` of a `W × H` grid covers `x ∈ [col/W, (col+1)/W)` and
//! `y ∈ (1 − (row+1)/H, 1 − row/H]`: row 0 is at the top (`y = 1`), like a capture's pixel
//! grid, so for an image-plane capture texel `i` is pixel `i` (`row · W + col`).

use refshare_core::{Error, Result};

/// A `width × height` grid of texels (or pixels), row-major, row 0 at `y = 1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Grid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

impl Grid {
    /// A grid; empty grids are an error naming `what`.
    pub fn new(width: usize, height: usize, what: &str) -> Result<Grid> {
        if width == 0 || height == 0 {
            return Err(Error::invalid(what, format!("size {width}x{height} is empty")));
        }
        Ok(Grid { width, height })
    }

    /// Number of texels.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// True when the grid has no texel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The texel of surface coordinates `xy`, clamped into the grid (NaN lands in texel 0).
    #[inline]
    pub fn texel_of(&self, xy: [f64; 2]) -> usize {
        let col = ((xy[0] * self.width as f64).floor().max(0.0) as usize).min(self.width.saturating_sub(1));
        let row = (((1.0 - xy[1]) * self.height as f64).floor().max(0.0) as usize)
            .min(self.height.saturating_sub(1));
        row * self.width + col
    }

    /// `(row, col)` of texel `t`.
    #[inline]
    pub fn row_col(&self, t: usize) -> (usize, usize) {
        (t / self.width, t % self.width)
    }
}

/// A value per texel of a [`Grid`], looked up by nearest texel.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelMap<T> {
    /// The grid.
    pub grid: Grid,
    /// One value per texel, row-major.
    pub texels: Vec<T>,
}

impl<T: Copy> TexelMap<T> {
    /// A map filled with `value`.
    pub fn filled(grid: Grid, value: T) -> TexelMap<T> {
        TexelMap { grid, texels: vec![value; grid.len()] }
    }

    /// The value at surface coordinates `xy` (nearest texel).
    #[inline]
    pub fn lookup(&self, xy: [f64; 2]) -> T {
        self.texels[self.grid.texel_of(xy)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_centres_map_to_their_texel_and_edges_clamp() {
        let g = Grid::new(4, 3, "grid").unwrap();
        for t in 0..g.len() {
            let (r, c) = g.row_col(t);
            let xy = [(c as f64 + 0.5) / 4.0, 1.0 - (r as f64 + 0.5) / 3.0];
            assert_eq!(g.texel_of(xy), t);
        }
        assert_eq!(g.texel_of([-1.0, 2.0]), 0);
        assert_eq!(g.texel_of([1.0, 0.0]), g.len() - 1);
        assert_eq!(g.texel_of([f64::NAN, f64::NAN]), 0);
        assert!(Grid::new(0, 3, "grid").is_err());
    }
}
