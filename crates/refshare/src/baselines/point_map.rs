//! Nearest-point lookup over surface coordinates, for the per-point baselines.
//!
//! A per-point model is fitted at the surface points that have samples (one per capture pixel)
//! and answers a query at `(x, y)` with the nearest fitted point. The points need not lie on a
//! regular grid (meshes, masks, captures of any size), so this is a uniform bucket grid over the
//! points' bounding box with about one point per cell, searched in growing rings.

/// Surface points `(x, y)` with a nearest-point query.
#[derive(Clone, Debug, PartialEq)]
pub struct PointMap {
    xy: Vec<[f32; 2]>,
    origin: [f32; 2],
    cell: f32,
    cols: usize,
    rows: usize,
    /// CSR over cells: points of cell `k` are `order[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    order: Vec<u32>,
}

impl PointMap {
    /// A map over `xy` (finite coordinates; callers filter). Point indices are positions in `xy`.
    pub fn new(xy: Vec<[f32; 2]>) -> PointMap {
        let n = xy.len();
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in &xy {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if n == 0 {
            lo = [0.0; 2];
            hi = [1.0; 2];
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-6);
        let side = (n as f64).sqrt().ceil().max(1.0) as f32;
        let cell = extent / side;
        let cols = (((hi[0] - lo[0]) / cell).floor() as usize + 1).max(1);
        let rows = (((hi[1] - lo[1]) / cell).floor() as usize + 1).max(1);
        let cell_of = |p: &[f32; 2]| -> usize {
            let c = (((p[0] - lo[0]) / cell) as usize).min(cols - 1);
            let r = (((p[1] - lo[1]) / cell) as usize).min(rows - 1);
            r * cols + c
        };
        let mut start = vec![0u32; cols * rows + 1];
        for p in &xy {
            start[cell_of(p) + 1] += 1;
        }
        for k in 0..cols * rows {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; n];
        for (i, p) in xy.iter().enumerate() {
            let k = cell_of(p);
            order[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        PointMap { xy, origin: lo, cell, cols, rows, start, order }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.xy.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.xy.is_empty()
    }

    /// The points' coordinates.
    pub fn points(&self) -> &[[f32; 2]] {
        &self.xy
    }

    /// Index of the point nearest to `q` (ties: the lowest index), `None` for an empty map or a
    /// non-finite query.
    pub fn nearest(&self, q: [f64; 2]) -> Option<usize> {
        if self.xy.is_empty() || !q[0].is_finite() || !q[1].is_finite() {
            return None;
        }
        let fx = ((q[0] as f32 - self.origin[0]) / self.cell).floor();
        let fy = ((q[1] as f32 - self.origin[1]) / self.cell).floor();
        let cx = (fx.max(0.0) as usize).min(self.cols - 1) as isize;
        let cy = (fy.max(0.0) as usize).min(self.rows - 1) as isize;
        let mut best: Option<(f64, usize)> = None;
        let max_ring = self.cols.max(self.rows) as isize;
        for ring in 0..=max_ring {
            // Every point outside rings 0..=ring is at least (ring − distance of q from its cell's
            // far edge) cells away; stop once that bound exceeds the best distance found.
            if let Some((d2, _)) = best {
                let reach = (ring - 1).max(0) as f64 * self.cell as f64;
                if reach * reach > d2 {
                    break;
                }
            }
            for dy in -ring..=ring {
                for dx in -ring..=ring {
                    if dx.abs() != ring && dy.abs() != ring {
                        continue;
                    }
                    let (x, y) = (cx + dx, cy + dy);
                    if x < 0 || y < 0 || x >= self.cols as isize || y >= self.rows as isize {
                        continue;
                    }
                    let k = y as usize * self.cols + x as usize;
                    for &i in &self.order[self.start[k] as usize..self.start[k + 1] as usize] {
                        let p = self.xy[i as usize];
                        let d2 = (p[0] as f64 - q[0]).powi(2) + (p[1] as f64 - q[1]).powi(2);
                        let better = match best {
                            None => true,
                            Some((bd, bi)) => d2 < bd || (d2 == bd && (i as usize) < bi),
                        };
                        if better {
                            best = Some((d2, i as usize));
                        }
                    }
                }
            }
        }
        best.map(|(_, i)| i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_force(points: &[[f32; 2]], q: [f64; 2]) -> usize {
        let d = |p: &[f32; 2]| (p[0] as f64 - q[0]).powi(2) + (p[1] as f64 - q[1]).powi(2);
        let mut best = 0;
        for i in 1..points.len() {
            if d(&points[i]) < d(&points[best]) {
                best = i;
            }
        }
        best
    }

    #[test]
    fn agrees_with_brute_force_on_scattered_points() {
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32
        };
        // A clustered set: most points in a corner, a few far away.
        let mut points = Vec::new();
        for i in 0..400 {
            let s = if i % 10 == 0 { 1.0 } else { 0.2 };
            points.push([next() * s, next() * s]);
        }
        let map = PointMap::new(points.clone());
        for _ in 0..500 {
            let q = [next() as f64 * 1.4 - 0.2, next() as f64 * 1.4 - 0.2];
            let got = map.nearest(q).unwrap();
            let want = brute_force(&points, q);
            let d = |i: usize| (points[i][0] as f64 - q[0]).powi(2) + (points[i][1] as f64 - q[1]).powi(2);
            assert_eq!(d(got), d(want), "query {q:?}");
        }
    }

    #[test]
    fn exact_hits_on_a_pixel_grid_and_empty_maps() {
        let points: Vec<[f32; 2]> = (0..12)
            .flat_map(|r| (0..9).map(move |c| [(c as f32 + 0.5) / 9.0, (r as f32 + 0.5) / 12.0]))
            .collect();
        let map = PointMap::new(points.clone());
        for (i, p) in points.iter().enumerate() {
            assert_eq!(map.nearest([p[0] as f64, p[1] as f64]), Some(i));
        }
        assert_eq!(PointMap::new(vec![]).nearest([0.5, 0.5]), None);
        assert_eq!(map.nearest([f64::NAN, 0.5]), None);
    }
}
