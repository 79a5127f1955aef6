//! The image row where an upright object meets the floor, found from colour under a detector
//! window.
//!
//! Without depth, a fix is the floor point under the object's foot, and a window's bottom edge
//! is only as good as the detector's stride and scale step: on far objects (beyond the depth
//! sensor's range) it was 5 to 7 pixels off, a quarter of a metre of floor. The object's bottom
//! and the floor in front of it usually differ in colour, so the foot is where the rows under
//! the window's middle stop looking like the object and start looking like the floor.

use super::image::ImageRef;
use crate::geometry::PixelRect;

/// The foot is searched this share of the window's height above and below its bottom edge:
/// about a stride of the detector's grid.
pub const FOOT_SLACK_SHARE: f64 = 0.12;
/// How far from the window's bottom edge a second guess at the foot may widen the search, as a
/// share of the window's height: a window on the upper part of the object at the pyramid's
/// coarsest mistake (four steps of 1.05) ends a fifth of its height above the foot.
pub const MAX_SECOND_GUESS_SHARE: f64 = 0.3;
/// Rows of the bands that teach what the object and the floor look like, as a share of the
/// window's height (and at least [`MIN_BAND_ROWS`]).
const BAND_SHARE: f64 = 0.06;
const MIN_BAND_ROWS: i32 = 3;
/// Each band's own pixels must be told apart this well by the two colour models, or the
/// object does not stand out from the floor and the window's edge stays.
const MIN_SELF_AGREEMENT: f64 = 0.85;
/// The step between the two looks must fit the rows this well (share of rows on the wrong side).
const MAX_STEP_MISFIT: f64 = 0.2;
/// Variance added to every channel, in squared 8-bit levels: flat colours (a uniform floor)
/// would otherwise make one level of noise a huge distance.
const VARIANCE_FLOOR: f64 = 16.0;

/// Per-channel mean and variance of a set of pixels.
#[derive(Debug, Clone, Copy)]
struct ColourModel {
    mean: [f64; 3],
    variance: [f64; 3],
    /// Sum of the channels' log-variances, the part of [`ColourModel::cost`] no pixel changes.
    log_spread: f64,
    channels: usize,
}

impl ColourModel {
    fn of(image: ImageRef<'_>, columns: (i32, i32), rows: (i32, i32)) -> Option<Self> {
        let channels = image.channels().min(3);
        let mut sum = [0.0; 3];
        let mut square = [0.0; 3];
        let mut n = 0usize;
        for v in rows.0..rows.1 {
            let row = image.row(v as usize);
            for u in columns.0..columns.1 {
                let pixel = &row[u as usize * image.channels()..];
                for c in 0..channels {
                    let x = f64::from(pixel[c]);
                    sum[c] += x;
                    square[c] += x * x;
                }
                n += 1;
            }
        }
        if n == 0 {
            return None;
        }
        let mut model = Self {
            mean: [0.0; 3],
            variance: [0.0; 3],
            log_spread: 0.0,
            channels,
        };
        for c in 0..channels {
            let mean = sum[c] / n as f64;
            model.mean[c] = mean;
            model.variance[c] = (square[c] / n as f64 - mean * mean).max(0.0) + VARIANCE_FLOOR;
            model.log_spread += model.variance[c].ln();
        }
        Some(model)
    }

    /// Squared distance of `pixel` in units of this model's spread, plus the log of its
    /// spread (a Gaussian's negative log-likelihood, up to constants).
    fn cost(&self, pixel: &[u8]) -> f64 {
        let distance: f64 = (0..self.channels)
            .map(|c| {
                let d = f64::from(pixel[c]) - self.mean[c];
                d * d / self.variance[c]
            })
            .sum();
        distance + self.log_spread
    }
}

/// The first row below the object whose foot `window` frames (its exclusive bottom edge, as
/// [`PixelRect::bottom`]), from the colours of the window's middle fifth of columns within
/// [`FOOT_SLACK_SHARE`] of its bottom edge. When nothing is found there and `second_guess` (a
/// foot row from other evidence) lies beyond that span, the search reaches down or up to it,
/// at most [`MAX_SECOND_GUESS_SHARE`] of the window's height from the edge. `None` when the
/// object and the floor cannot be told apart, or the window is too near the image's edge to
/// see the floor below it.
pub fn foot_row(image: ImageRef<'_>, window: PixelRect, second_guess: Option<i32>) -> Option<i32> {
    let h = f64::from(window.h);
    let slack = (FOOT_SLACK_SHARE * h).round().max(1.0) as i32;
    let reach = (MAX_SECOND_GUESS_SHARE * h).round() as i32;
    let bottom = window.bottom();
    let search = |first_row: i32, last_row: i32| {
        step_to_the_floor(image, window, (first_row, last_row), bottom - first_row)
    };
    search(bottom - slack, bottom + slack).or_else(|| {
        let guess = second_guess?.clamp(bottom - reach, bottom + reach);
        ((guess - bottom).abs() > slack)
            .then(|| search(bottom.min(guess) - slack, bottom.max(guess) + slack))
            .flatten()
    })
}

/// The row in `rows` (first, last) where the window's middle columns turn from the object's
/// colours (taught by a band just above the span) to the floor's (a band just below it), ties
/// going to the row nearest `edge` rows into the span.
fn step_to_the_floor(
    image: ImageRef<'_>,
    window: PixelRect,
    (first_row, last_row): (i32, i32),
    edge: i32,
) -> Option<i32> {
    let band = ((BAND_SHARE * f64::from(window.h)).round() as i32).max(MIN_BAND_ROWS);
    let left = window.x + (0.4 * f64::from(window.w)).round() as i32;
    let right = (window.x + (0.6 * f64::from(window.w)).round() as i32).max(left + 1);
    let (object_rows, floor_rows) = ((first_row - band, first_row), (last_row, last_row + band));
    if left < 0
        || right > image.width() as i32
        || object_rows.0 < 0
        || floor_rows.1 > image.height() as i32
    {
        return None;
    }
    let columns = (left, right);
    let object = ColourModel::of(image, columns, object_rows)?;
    let floor = ColourModel::of(image, columns, floor_rows)?;

    // The share of each row's pixels that look more like the object than the floor.
    let object_share = |v: i32| {
        let row = image.row(v as usize);
        let like_object = (left..right)
            .filter(|&u| {
                let pixel = &row[u as usize * image.channels()..];
                object.cost(pixel) < floor.cost(pixel)
            })
            .count();
        like_object as f64 / f64::from(right - left)
    };
    let object_band: f64 = (object_rows.0..object_rows.1).map(object_share).sum();
    let floor_band: f64 = (floor_rows.0..floor_rows.1)
        .map(|v| 1.0 - object_share(v))
        .sum();
    if object_band < MIN_SELF_AGREEMENT * f64::from(band)
        || floor_band < MIN_SELF_AGREEMENT * f64::from(band)
    {
        return None;
    }

    // The step from object to floor that leaves the fewest rows' pixels on the wrong side.
    let shares: Vec<f64> = (object_rows.1..floor_rows.0).map(object_share).collect();
    // Boundary k: rows 0..k are the object, k.. the floor.
    let mut floor_like_above = 0.0;
    let mut object_like_below: f64 = shares.iter().sum();
    let mut best = (f64::INFINITY, 0usize);
    for k in 0..=shares.len() {
        let misfit = floor_like_above + object_like_below;
        let nearer_the_edge = (k as i32 - edge).abs() < (best.1 as i32 - edge).abs();
        if misfit < best.0 - 1e-9 || (misfit <= best.0 + 1e-9 && nearer_the_edge) {
            best = (misfit, k);
        }
        if let Some(share) = shares.get(k) {
            floor_like_above += 1.0 - share;
            object_like_below -= share;
        }
    }
    (best.0 <= MAX_STEP_MISFIT * shares.len() as f64).then_some(object_rows.1 + best.1 as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gray image: `object` level above row `foot`, `floor` level from it down, both with a
    /// checker of +-`texture`.
    fn scene(foot: usize, object: u8, floor: u8, texture: u8) -> Vec<u8> {
        let (w, h) = (64, 120);
        let mut data = vec![0u8; w * h];
        for v in 0..h {
            for u in 0..w {
                let level = if v < foot { object } else { floor };
                data[v * w + u] = if (u / 3 + v / 3) % 2 == 0 {
                    level.saturating_add(texture)
                } else {
                    level.saturating_sub(texture)
                };
            }
        }
        data
    }

    fn view(data: &[u8]) -> ImageRef<'_> {
        ImageRef::new(64, 120, 1, data).unwrap()
    }

    #[test]
    fn the_foot_is_where_the_object_gives_way_to_a_textured_floor() {
        let data = scene(83, 40, 150, 20);
        // The window's bottom edge is 6 rows low, its height 80: the slack is 10 rows.
        let window = PixelRect::new(12, 9, 40, 80);
        assert_eq!(foot_row(view(&data), window, None), Some(83));
        let high = PixelRect::new(12, -1, 40, 80);
        assert_eq!(foot_row(view(&data), high, None), Some(83));
    }

    #[test]
    fn a_second_guess_finds_the_foot_far_below_a_window_on_the_upper_part() {
        // The window (height 80, slack 10) ends 20 rows above the foot: around its edge alone
        // the rows are all object, so nothing is found; the guess at the foot finds it.
        let data = scene(103, 40, 150, 20);
        let upper = PixelRect::new(12, 3, 40, 80);
        assert_eq!(foot_row(view(&data), upper, None), None);
        assert_eq!(foot_row(view(&data), upper, Some(100)), Some(103));
        // A guess beyond the reach is held to it (24 rows), here so low that the floor band
        // would leave the image; one within the edge's own span (10 rows) adds nothing.
        assert_eq!(foot_row(view(&data), upper, Some(140)), None);
        assert_eq!(foot_row(view(&data), upper, Some(104)), Some(103));
        assert_eq!(foot_row(view(&data), upper, Some(90)), None);
        // Found at the edge, the foot is not looked for elsewhere.
        let edge = scene(83, 40, 150, 20);
        assert_eq!(
            foot_row(view(&edge), PixelRect::new(12, 3, 40, 80), Some(100)),
            Some(83)
        );
    }

    #[test]
    fn an_object_the_colour_of_the_floor_keeps_the_windows_edge() {
        let data = scene(83, 150, 150, 20);
        assert_eq!(
            foot_row(view(&data), PixelRect::new(12, 9, 40, 80), None),
            None
        );
    }

    #[test]
    fn a_window_whose_floor_band_leaves_the_image_is_not_refined() {
        let data = scene(110, 40, 150, 0);
        assert_eq!(
            foot_row(view(&data), PixelRect::new(12, 30, 40, 80), None),
            None
        );
    }
}
