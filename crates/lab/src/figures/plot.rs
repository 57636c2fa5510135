//! A small line-plot renderer for error curves (error vs centres, error vs number of inputs):
//! axes, "nice" ticks (linear or log10), axis labels, a title and a legend, in the embedded font.

use super::canvas::{Canvas, Rgb8, BLACK, GRID_GREY, WHITE};
use super::format_number;
use refshare_core::{Error, Result};
use std::path::Path;

/// Colours for successive series (matplotlib's tab10).
pub const PALETTE: [Rgb8; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

/// One curve of a [`LinePlot`].
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// `(x, y)` points, drawn in the given order; non-finite points (and non-positive ones on a
    /// log axis) are skipped and break the line.
    pub points: Vec<(f64, f64)>,
    /// Line colour; `None` takes the next palette colour.
    pub colour: Option<Rgb8>,
    /// Draw a small square at every point.
    pub markers: bool,
}

/// A line plot; build it with [`LinePlot::new`] and [`LinePlot::series`], then
/// [`LinePlot::render`] or [`LinePlot::save_png`].
#[derive(Clone, Debug)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Force the y range to include 0 (linear axis only).
    pub y_from_zero: bool,
    /// Output width in pixels.
    pub width: usize,
    /// Output height in pixels.
    pub height: usize,
}

/// One axis: data range and the mapping to a pixel span.
#[derive(Clone, Copy, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    fn t(&self, v: f64) -> f64 {
        let (v, lo, hi) =
            if self.log { (v.log10(), self.lo.log10(), self.hi.log10()) } else { (v, self.lo, self.hi) };
        (v - lo) / (hi - lo)
    }
    fn accepts(&self, v: f64) -> bool {
        v.is_finite() && (!self.log || v > 0.0)
    }
}

/// "Nice" tick positions covering `[lo, hi]`: steps of 1, 2 or 5 × 10^k (linear), or the powers
/// of ten (log; with 2 and 5 in between when the range spans two decades, and more within one).
pub fn ticks(lo: f64, hi: f64, log: bool) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    if log {
        let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let mults: &[f64] = match b - a {
            ..=1 => &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0],
            2 => &[1.0, 2.0, 5.0],
            _ => &[1.0],
        };
        let mut out = Vec::new();
        for e in a..=b {
            for m in mults {
                let v = m * 10f64.powi(e);
                if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                    out.push(v);
                }
            }
        }
        return out;
    }
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).map(|v| if v.abs() < step * 1e-9 { 0.0 } else { v }).collect()
}

/// Extend `[lo, hi]` to nice round ends (linear: to the tick step; log: to powers of ten within
/// the data's decade), and make it non-empty.
fn nice_range(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log {
        let (lo, hi) = if hi <= lo { (lo / 2.0, hi * 2.0) } else { (lo, hi) };
        return (lo / 1.05, hi * 1.05);
    }
    let (lo, hi) = if hi <= lo {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, hi + d)
    } else {
        (lo, hi)
    };
    let t = ticks(lo, hi, false);
    let step = if t.len() >= 2 { t[1] - t[0] } else { hi - lo };
    ((lo / step).floor() * step, (hi / step).ceil() * step)
}

impl LinePlot {
    /// An empty 640×420 plot with linear axes.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> LinePlot {
        LinePlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            log_x: false,
            log_y: false,
            y_from_zero: false,
            width: 640,
            height: 420,
        }
    }

    /// Add a series (palette colour, with markers).
    pub fn series(mut self, label: &str, points: Vec<(f64, f64)>) -> LinePlot {
        self.series.push(Series { label: label.into(), points, colour: None, markers: true });
        self
    }

    fn axes(&self) -> Result<(Axis, Axis)> {
        let probe_x = Axis { lo: 1.0, hi: 2.0, log: self.log_x };
        let probe_y = Axis { lo: 1.0, hi: 2.0, log: self.log_y };
        let pts: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|&(x, y)| probe_x.accepts(x) && probe_y.accepts(y))
            .collect();
        if pts.is_empty() {
            return Err(Error::invalid(format!("plot {:?}", self.title), "no finite points to draw"));
        }
        let fold = |f: fn(&(f64, f64)) -> f64| {
            pts.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
        };
        let (x0, x1) = fold(|p| p.0);
        let (mut y0, mut y1) = fold(|p| p.1);
        if self.y_from_zero && !self.log_y {
            y0 = y0.min(0.0);
            y1 = y1.max(0.0);
        }
        let (x0, x1) = nice_range(x0, x1, self.log_x);
        let (y0, y1) = nice_range(y0, y1, self.log_y);
        Ok((Axis { lo: x0, hi: x1, log: self.log_x }, Axis { lo: y0, hi: y1, log: self.log_y }))
    }

    /// Draw the plot. Errors when no series has a drawable point.
    pub fn render(&self) -> Result<Canvas> {
        let (ax, ay) = self.axes()?;
        let (w, h) = (self.width.max(200), self.height.max(150));
        let mut c = Canvas::new(w, h, WHITE);
        let th = Canvas::text_height(1) as i64;
        let y_ticks = ticks(ay.lo, ay.hi, ay.log);
        let tick_w =
            y_ticks.iter().map(|&v| Canvas::text_width(&format_number(v), 1)).max().unwrap_or(0) as i64;
        let left = 12 + th + 8 + tick_w + 6;
        let (right, top, bottom) = (w as i64 - 16, 12 + 2 * th + 8, h as i64 - (12 + th + 8 + th + 6));
        let px = |v: f64| left + (ax.t(v) * (right - left) as f64).round() as i64;
        let py = |v: f64| bottom - (ay.t(v) * (bottom - top) as f64).round() as i64;
        // Grid and ticks.
        for &v in &ticks(ax.lo, ax.hi, ax.log) {
            let x = px(v);
            c.line(x, top, x, bottom, GRID_GREY, 1);
            c.line(x, bottom, x, bottom + 4, BLACK, 1);
            let s = format_number(v);
            c.text(x - Canvas::text_width(&s, 1) as i64 / 2, bottom + 7, &s, 1, BLACK);
        }
        for &v in &y_ticks {
            let y = py(v);
            c.line(left, y, right, y, GRID_GREY, 1);
            c.line(left - 4, y, left, y, BLACK, 1);
            let s = format_number(v);
            c.text(left - 7 - Canvas::text_width(&s, 1) as i64, y - th / 2, &s, 1, BLACK);
        }
        c.stroke_rect(left, top, (right - left + 1) as usize, (bottom - top + 1) as usize, BLACK);
        // Labels and title.
        let tw = Canvas::text_width(&self.title, 2) as i64;
        c.text(((w as i64 - tw) / 2).max(0), 8, &self.title, 2, BLACK);
        let xw = Canvas::text_width(&self.x_label, 1) as i64;
        c.text((left + right - xw) / 2, h as i64 - 6 - th, &self.x_label, 1, BLACK);
        let yw = Canvas::text_width(&self.y_label, 1) as i64;
        c.text_vertical(10, ((top + bottom - yw) / 2).max(0), &self.y_label, 1, BLACK);
        // Curves, clipped to the plot area by construction of the ranges.
        for (i, s) in self.series.iter().enumerate() {
            let col = s.colour.unwrap_or(PALETTE[i % PALETTE.len()]);
            let mut prev: Option<(i64, i64)> = None;
            for &(x, y) in &s.points {
                if !(ax.accepts(x) && ay.accepts(y)) {
                    prev = None;
                    continue;
                }
                let p = (px(x), py(y));
                if let Some(q) = prev {
                    c.line(q.0, q.1, p.0, p.1, col, 2);
                }
                if s.markers {
                    c.fill_rect(p.0 - 2, p.1 - 2, 5, 5, col);
                }
                prev = Some(p);
            }
        }
        // Legend, top right inside the plot area.
        let named: Vec<(usize, &Series)> =
            self.series.iter().enumerate().filter(|(_, s)| !s.label.is_empty()).collect();
        if !named.is_empty() {
            let lw =
                named.iter().map(|(_, s)| Canvas::text_width(&s.label, 1)).max().unwrap_or(0) as i64 + 34;
            let lh = named.len() as i64 * (th + 5) + 6;
            let (lx, ly) = (right - lw - 6, top + 6);
            c.fill_rect(lx, ly, lw as usize, lh as usize, WHITE);
            c.stroke_rect(lx, ly, lw as usize, lh as usize, BLACK);
            for (row, (i, s)) in named.iter().enumerate() {
                let col = s.colour.unwrap_or(PALETTE[i % PALETTE.len()]);
                let y = ly + 5 + row as i64 * (th + 5);
                c.line(lx + 5, y + th / 2, lx + 23, y + th / 2, col, 2);
                c.text(lx + 28, y, &s.label, 1, BLACK);
            }
        }
        Ok(c)
    }

    /// Render and write as PNG (atomically).
    pub fn save_png(&self, path: &Path) -> Result<()> {
        self.render()?.save_png(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_round_and_cover_the_range() {
        let t = ticks(0.0, 1.0, false);
        assert_eq!(t, vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        let t = ticks(13.0, 987.0, false);
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 200.0).abs() < 1e-9), "{t:?}");
        assert!(t[0] >= 13.0 && *t.last().unwrap() <= 987.0);
        assert_eq!(ticks(1.0, 1.0, false), vec![1.0]);
    }

    #[test]
    fn log_ticks_are_powers_of_ten() {
        assert_eq!(ticks(0.001, 1.0, true).len(), 4);
        assert!(ticks(0.011, 0.09, true).contains(&0.02));
        // Within one decade there are still several labelled ticks.
        let t = ticks(0.15, 0.5, true);
        assert!(t.len() >= 4 && t.iter().all(|&v| (0.15..=0.5).contains(&v)), "{t:?}");
    }

    #[test]
    fn a_decreasing_curve_is_drawn_from_top_left_to_bottom_right() {
        let mut plot = LinePlot::new("error vs centres", "centres", "relative RMS");
        plot = plot.series("rbf", vec![(100.0, 0.5), (1000.0, 0.05)]);
        let c = plot.render().unwrap();
        let blue = PALETTE[0];
        let cols: Vec<(usize, usize)> = (0..c.height)
            .flat_map(|y| (0..c.width).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == Some(blue))
            .collect();
        assert!(!cols.is_empty());
        // The left end of the blue line is its highest point, the right end its lowest.
        let leftmost = cols.iter().min_by_key(|p| p.0).unwrap();
        let rightmost = cols.iter().max_by_key(|p| p.0).unwrap();
        assert!(leftmost.1 < rightmost.1);
    }

    #[test]
    fn nothing_to_draw_is_an_error() {
        let plot = LinePlot::new("t", "x", "y").series("nan", vec![(f64::NAN, 1.0)]);
        assert!(plot.render().is_err());
        let mut log = LinePlot::new("t", "x", "y").series("neg", vec![(1.0, -1.0)]);
        log.log_y = true;
        assert!(log.render().is_err());
    }
}
