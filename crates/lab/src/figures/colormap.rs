//! Turning linear radiance and error magnitudes into 8-bit colours: the sRGB preview tone curve,
//! the viridis colormap (perceptually uniform, readable in grey and by colour-blind readers), and
//! error maps `|Î − I| / scale` with a matching colour bar.

use super::canvas::{Canvas, Rgb8, BLACK};

/// Linear value → 8-bit sRGB (IEC 61966-2-1 transfer curve), clamped to `[0, 1]` first (NaN → 0).
pub fn linear_to_srgb8(v: f32) -> u8 {
    refshare::capture::image_io::srgb8(v)
}

/// A linear radiance image → 8-bit sRGB preview, multiplied by `exposure` before the tone curve.
pub fn preview(pixels: &[[f32; 3]], exposure: f32) -> Vec<Rgb8> {
    pixels.iter().map(|p| p.map(|c| linear_to_srgb8(c * exposure))).collect()
}

/// Viridis at `t ∈ [0, 1]` (clamped), from a degree-6 polynomial fit to the matplotlib table
/// (Matt Zucker's fit; max error well under one 8-bit step for our purposes).
pub fn viridis(t: f32) -> Rgb8 {
    const C: [[f64; 3]; 7] = [
        [0.277_727_327_223_417_7, 0.005_407_344_544_966_578, 0.334_099_805_335_306_1],
        [0.105_093_043_108_577_4, 1.404_613_529_898_575, 1.384_590_162_594_685],
        [-0.330_861_828_725_556_3, 0.214_847_559_468_213, 0.095_095_163_028_236_59],
        [-4.634_230_498_983_486, -5.799_100_973_351_585, -19.332_440_956_279_87],
        [6.228_269_936_347_081, 14.179_933_366_805_09, 56.690_552_600_681_05],
        [4.776_384_997_670_288, -13.745_145_377_746_01, -65.353_032_633_372_34],
        [-5.435_455_855_934_631, 4.645_852_612_178_535, 26.312_435_249_583_2],
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) as f64 } else { 0.0 };
    let mut out = [0u8; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let v = C.iter().rev().fold(0.0, |acc, c| acc * t + c[k]);
        *o = (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    }
    out
}

/// Per-pixel error magnitude: the RMS over the three channels of `predicted − truth`
/// (0 outside `valid`).
pub fn error_magnitude(predicted: &[[f32; 3]], truth: &[[f32; 3]], valid: &[bool]) -> Vec<f32> {
    predicted
        .iter()
        .zip(truth)
        .zip(valid)
        .map(|((p, t), &ok)| {
            if !ok {
                return 0.0;
            }
            let s: f32 = (0..3).map(|c| (p[c] - t[c]) * (p[c] - t[c])).sum();
            (s / 3.0).sqrt()
        })
        .collect()
}

/// An error map: viridis of `log(1 + e/floor) / log(1 + scale/floor)` inside `valid` (errors
/// above `scale` saturate), black outside, with `floor = scale / 100`: a log scale, so that the
/// small errors of most of a photograph stay visible beside a few large ones at highlights and
/// shadows. Choose one `scale` for a whole set of maps ([`error_scale`]) so that they compare.
pub fn error_map(error: &[f32], valid: &[bool], scale: f32) -> Vec<Rgb8> {
    error
        .iter()
        .zip(valid)
        .map(|(&e, &ok)| if ok { viridis(log_position(e, scale)) } else { BLACK })
        .collect()
}

/// Where `e` falls on the log scale of [`error_map`] (0 at 0, 1 at `scale` and above).
pub fn log_position(e: f32, scale: f32) -> f32 {
    if !(scale > 0.0 && scale.is_finite()) {
        return 0.0;
    }
    let floor = scale / LOG_DECADES_RANGE;
    ((1.0 + e.max(0.0) / floor).ln() / (1.0 + scale / floor).ln()).min(1.0)
}

/// The ratio between the top of the error scale and its knee (two decades shown).
const LOG_DECADES_RANGE: f32 = 100.0;

/// The top of a set of error maps' scale: the 99th percentile of their errors over the counted
/// pixels (a few wild pixels do not darken the rest), or their largest error when it is smaller.
pub fn error_scale<'a>(maps: impl IntoIterator<Item = (&'a [f32], &'a [bool])>) -> f32 {
    let mut v: Vec<f32> = maps
        .into_iter()
        .flat_map(|(e, valid)| e.iter().zip(valid).filter(|(_, &ok)| ok).map(|(&x, _)| x))
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return 0.0;
    }
    let k = ((v.len() - 1) as f64 * 0.99).round() as usize;
    *v.select_nth_unstable_by(k, f32::total_cmp).1
}

/// The largest finite value of several error magnitude images (0 when there is none).
pub fn max_error<'a>(maps: impl IntoIterator<Item = &'a [f32]>) -> f32 {
    maps.into_iter().flatten().copied().filter(|v| v.is_finite()).fold(0.0, f32::max)
}

/// Width of the colour bar of [`colour_bar`] drawn `bar` pixels wide, with its labels for `scale`.
pub fn colour_bar_width(bar: usize, scale: f32) -> usize {
    let labels = [
        format!(">={}", super::format_number(scale as f64)),
        super::format_number((scale / LOG_DECADES_RANGE) as f64),
    ];
    bar + 4 + labels.iter().map(|l| Canvas::text_width(l, 1)).max().unwrap_or(0) + 4
}

/// Draw a vertical colour bar of [`error_map`]'s log scale (`width × height`, bottom = 0, top =
/// `scale` and above) at `(x, y)` with its end values and the knee (`scale/100`) written beside it.
pub fn colour_bar(canvas: &mut Canvas, x: i64, y: i64, width: usize, height: usize, scale: f32, text: Rgb8) {
    for r in 0..height {
        let t = 1.0 - r as f32 / (height.max(2) - 1) as f32;
        canvas.fill_rect(x, y + r as i64, width, 1, viridis(t));
    }
    canvas.stroke_rect(x - 1, y - 1, width + 2, height + 2, text);
    let lx = x + width as i64 + 4;
    canvas.text(lx, y, &format!(">={}", super::format_number(scale as f64)), 1, text);
    let knee = scale / LOG_DECADES_RANGE;
    let at = 1.0 - log_position(knee, scale);
    canvas.text(lx, y + (at * (height as f32 - 1.0)) as i64 - 3, &super::format_number(knee as f64), 1, text);
    canvas.text(lx, y + height as i64 - Canvas::text_height(1) as i64, "0", 1, text);
}

/// One error map with its colour bar beside it ([`colour_bar`], white background), so a single
/// map says its scale: `width × height` map pixels at 1:1, the bar and its labels to the right.
pub fn error_map_with_bar(error: &[f32], valid: &[bool], width: usize, height: usize, scale: f32) -> Canvas {
    // Tall enough that the knee's label (15 % up) clears the 0 at the bottom.
    let bar_h = height.max(100);
    let mut canvas =
        Canvas::new(width + 8 + colour_bar_width(10, scale) + 6, bar_h + 12, super::canvas::WHITE);
    canvas.blit(6, 6, width, height, &error_map(error, valid, scale), 1);
    colour_bar(&mut canvas, (width + 14) as i64, 6, 10, bar_h, scale, super::canvas::BLACK);
    canvas
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_error_map_carries_its_colour_bar() {
        let (w, h) = (8, 4);
        let error = vec![0.5f32; w * h];
        let valid = vec![true; w * h];
        let canvas = error_map_with_bar(&error, &valid, w, h, 0.5);
        assert!(canvas.width > w + 40 && canvas.height >= 100);
        // The map at 1:1 (the top of the scale), and the bar's ends beside it.
        assert_eq!(canvas.get(6, 6), Some(viridis(1.0)));
        let bar_top = canvas.get(w + 14, 6).unwrap();
        let bar_bottom = canvas.get(w + 14, 6 + 99).unwrap();
        assert_eq!((bar_top, bar_bottom), (viridis(1.0), viridis(0.0)));
    }

    #[test]
    fn srgb_curve_end_points_and_monotone() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        // 18 % grey is about 118 in sRGB.
        assert!((linear_to_srgb8(0.18) as i32 - 118).abs() <= 1);
        let mut last = 0;
        for i in 0..=1000 {
            let v = linear_to_srgb8(i as f32 / 1000.0);
            assert!(v >= last);
            last = v;
        }
    }

    #[test]
    fn viridis_matches_matplotlib_end_points_and_brightens() {
        // matplotlib: viridis(0) = (68, 1, 84), viridis(0.5) = (33, 145, 140), viridis(1) = (253, 231, 37).
        for (t, want) in [(0.0, [68, 1, 84]), (0.5, [33, 145, 140]), (1.0, [253, 231, 37])] {
            let got = viridis(t);
            for k in 0..3 {
                assert!((got[k] as i32 - want[k]).abs() <= 6, "viridis({t}) = {got:?}, want {want:?}");
            }
        }
        let luma = |c: Rgb8| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut last = -1.0;
        for i in 0..=100 {
            let l = luma(viridis(i as f32 / 100.0));
            assert!(l > last - 0.5, "luminance drops at t = {}", i as f32 / 100.0);
            last = l;
        }
    }

    #[test]
    fn error_map_scales_and_masks() {
        let truth = [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [2.0, 2.0, 2.0]];
        let pred = [[1.0, 1.0, 1.0], [0.5, 0.5, 0.5], [3.0, 3.0, 3.0]];
        let valid = [true, true, false];
        let e = error_magnitude(&pred, &truth, &valid);
        assert_eq!(e, vec![0.0, 0.5, 0.0]);
        assert_eq!(max_error([e.as_slice()]), 0.5);
        assert_eq!(error_scale([(e.as_slice(), &valid[..])]), 0.5);
        let m = error_map(&e, &valid, 0.5);
        assert_eq!(m[0], viridis(0.0));
        assert_eq!(m[1], viridis(1.0));
        assert_eq!(m[2], BLACK);
        // The log scale: the knee (1 % of the top) sits about half way up, above it saturates.
        assert!((log_position(0.005, 0.5) - 0.15).abs() < 0.01, "{}", log_position(0.005, 0.5));
        assert!((log_position(0.05, 0.5) - 0.52).abs() < 0.01, "{}", log_position(0.05, 0.5));
        assert_eq!(log_position(5.0, 0.5), 1.0);
    }
}
