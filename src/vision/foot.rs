//! The image row where an upright object meets the floor, found from colour under a detector
//! window.
//!
//! Without depth, a fix is the floor point under the object's foot, and a window's bottom edge
//! is only as good as the detector's stride and scale step: on far objects (beyond the depth
//! sensor's range) it was 5 to 7 pixels off, a quarter of a metre of floor. The object's bottom
//! and the floor in front of it usually differ in colour, so the foot is where the rows under
//! the window's middle stop looking like the object and start looking like the floor.

use std::collections::HashMap;

use super::image::ImageRef;
use crate::geometry::PixelRect;

/// The foot is searched this share of the window's height above and below its bottom edge:
/// about a stride of the detector's grid.
pub const FOOT_SLACK_SHARE: f64 = 0.12;
/// How far from the window's bottom edge a second guess at the foot may widen the search, as a
/// share of the window's height: a window on the upper part of the object at the pyramid's
/// coarsest mistake (four steps of 1.05) ends a fifth of its height above the foot.
pub const MAX_SECOND_GUESS_SHARE: f64 = 0.3;
/// How far below a window's bottom edge the floor may begin when the window ends on the
/// object's body, as a share of the window's height: windows on a guitar's neck and upper bout
/// end up to half their height above its foot.
pub const MAX_CONTINUATION_SHARE: f64 = 0.6;
/// The share of a band's middle pixels that the floor beside the window must explain for the
/// band to be floor (the floor's texture lines and shading leave some out).
const MIN_FLOOR_SHARE: f64 = 0.75;
/// How much more floor-like the band under a step must be than the band above it for the step
/// to lead to the floor, when the floor's texture keeps it below [`MIN_FLOOR_SHARE`].
const MIN_FLOOR_STEP: f64 = 0.3;
/// The most of a band on the object's body that may look like the floor: the object stands
/// out.
const MAX_OBJECT_FLOOR_SHARE: f64 = 0.5;
/// A pixel is the strip's colour within this mean squared deviation per channel, in units of
/// the strip's variance.
const MAX_FLOOR_DEVIATION: f64 = 6.0;
/// The narrowest strip beside a window whose colours are taken as the floor's.
const MIN_STRIP_COLUMNS: i32 = 2;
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

    /// Whether `pixel` is this model's colour, within [`MAX_FLOOR_DEVIATION`].
    fn matches(&self, pixel: &[u8]) -> bool {
        self.cost(pixel) - self.log_spread <= MAX_FLOOR_DEVIATION * self.channels as f64
    }
}

/// The first row below the object whose foot `window` frames (its exclusive bottom edge, as
/// [`PixelRect::bottom`]), from the colours of the window's middle fifth of columns within
/// [`FOOT_SLACK_SHARE`] of its bottom edge. When nothing is found there and `second_guess` (a
/// foot row from other evidence) lies beyond that span, the search reaches down or up to it,
/// at most [`MAX_SECOND_GUESS_SHARE`] of the window's height from the edge. When what lies
/// under that step (or under the window's edge) is not the floor seen beside the window, the
/// foot is the first row below where it is, down to [`MAX_CONTINUATION_SHARE`] of the height.
/// `None` when the object and the floor cannot be told apart, or the window is too near the
/// image's edge to see the floor below it.
pub fn foot_row(image: ImageRef<'_>, window: PixelRect, second_guess: Option<i32>) -> Option<i32> {
    let h = f64::from(window.h);
    let slack = (FOOT_SLACK_SHARE * h).round().max(1.0) as i32;
    let reach = (MAX_SECOND_GUESS_SHARE * h).round() as i32;
    let bottom = window.bottom();
    let search = |first_row: i32, last_row: i32| {
        step_to_the_floor(image, window, (first_row, last_row), bottom - first_row)
    };
    let step = search(bottom - slack, bottom + slack).or_else(|| {
        let guess = second_guess?.clamp(bottom - reach, bottom + reach);
        ((guess - bottom).abs() > slack)
            .then(|| search(bottom.min(guess) - slack, bottom.max(guess) + slack))
            .flatten()
    });
    // A step onto something other than the floor beside the window is a step inside the
    // object (a window on its upper part ends on its body, a sound hole is a step from red to
    // black): the foot is then the first row further down where the floor begins.
    let Some(mut beside) = FloorBeside::new(image, window) else {
        return step;
    };
    let from = step.unwrap_or(bottom - slack);
    if beside.leads_to_floor(from) {
        return step;
    }
    // Down the object's body, while the rows above are still the object's, to the first row
    // where the floor begins.
    let band = beside.band;
    let mut first = None;
    for row in from + 1..=beside.lowest {
        if beside.floor_share(row - band) > MAX_OBJECT_FLOOR_SHARE {
            break;
        }
        if beside.floor_share(row) >= MIN_FLOOR_SHARE {
            first = Some(row);
            break;
        }
    }
    let Some(first) = first else {
        return step;
    };
    // A band that is mostly floor already passes a row above the foot; the foot is where the
    // floor below most outweighs the floor above, within a band of that first row.
    (first..first + band)
        .map(|row| (row, beside.step(row)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(row, _)| row)
}

/// The floor seen around a window: strips between half and one window width to its left and
/// right at the rows of a candidate foot, clear of an object up to twice the window's width (a
/// window on a guitar's neck is narrower than its body), and the window's middle at the lowest
/// row a foot may have. Either may show furniture instead; a pixel is floor-like when any of
/// them explains it.
struct FloorBeside<'a> {
    image: ImageRef<'a>,
    /// The window's middle fifth of columns, where the object stands whichever way it faces.
    middle: (i32, i32),
    strips: Vec<(i32, i32)>,
    /// The middle columns' colours at the lowest row a foot may have, floor in front of the
    /// object whether the window ends at its foot or on its body.
    below: Option<ColourModel>,
    /// Rows of a band, as the colour models' bands.
    band: i32,
    /// The lowest row a foot may have: [`MAX_CONTINUATION_SHARE`] of the height under the edge.
    lowest: i32,
    /// [`Self::floor_share`] by the band's first row: the walk down the body and the choice of
    /// the foot ask for the same bands several times.
    shares: HashMap<i32, f64>,
}

impl<'a> FloorBeside<'a> {
    /// `None` when neither strip nor the band below fits in the image: no floor is seen.
    fn new(image: ImageRef<'a>, window: PixelRect) -> Option<Self> {
        let w = f64::from(window.w);
        let at = |share: f64| window.x + (share * w).round() as i32;
        let width = image.width() as i32;
        let middle = (at(0.4), at(0.6).max(at(0.4) + 1));
        if middle.0 < 0 || middle.1 > width {
            return None;
        }
        let strips: Vec<(i32, i32)> = [(at(-1.0), at(-0.5)), (at(1.5), at(2.0))]
            .into_iter()
            .map(|(left, right)| (left.max(0), right.min(width)))
            .filter(|(left, right)| right - left >= MIN_STRIP_COLUMNS)
            .collect();
        let band = ((BAND_SHARE * f64::from(window.h)).round() as i32).max(MIN_BAND_ROWS);
        let lowest =
            window.bottom() + (MAX_CONTINUATION_SHARE * f64::from(window.h)).round() as i32;
        let below = (lowest >= 0 && lowest + band <= image.height() as i32)
            .then(|| ColourModel::of(image, middle, (lowest, lowest + band)))
            .flatten();
        if strips.is_empty() && below.is_none() {
            return None;
        }
        Some(Self {
            image,
            middle,
            strips,
            below,
            band,
            lowest,
            shares: HashMap::new(),
        })
    }

    /// The share of the middle columns' pixels in the band from row `first` down that the
    /// strips' colours at those rows, or the colours below, explain; zero when the band leaves
    /// the image.
    fn floor_share(&mut self, first: i32) -> f64 {
        if let Some(&share) = self.shares.get(&first) {
            return share;
        }
        let share = self.measure_floor_share(first, first + self.band);
        self.shares.insert(first, share);
        share
    }

    fn measure_floor_share(&self, first: i32, end: i32) -> f64 {
        if first < 0 || end > self.image.height() as i32 {
            return 0.0;
        }
        let models: Vec<ColourModel> = self
            .strips
            .iter()
            .filter_map(|&strip| ColourModel::of(self.image, strip, (first, end)))
            .chain(self.below)
            .collect();
        let channels = self.image.channels();
        let mut like_floor = 0usize;
        let mut total = 0usize;
        for v in first..end {
            let row = self.image.row(v as usize);
            for u in self.middle.0..self.middle.1 {
                let pixel = &row[u as usize * channels..];
                if models.iter().any(|m| m.matches(pixel)) {
                    like_floor += 1;
                }
                total += 1;
            }
        }
        like_floor as f64 / total.max(1) as f64
    }

    /// Whether `row` is a step onto the floor, or at least towards it: the band from it down
    /// is floor-like, or much more so than the band above it, or the band above is no more the
    /// object's than the floor's (the window does not frame the object's body there).
    fn leads_to_floor(&mut self, row: i32) -> bool {
        let (above, below) = (self.floor_share(row - self.band), self.floor_share(row));
        below >= MIN_FLOOR_SHARE
            || below - above >= MIN_FLOOR_STEP
            || above > MAX_OBJECT_FLOOR_SHARE
    }

    /// How much more the band from `row` down looks like the floor than the band above it.
    fn step(&mut self, row: i32) -> f64 {
        self.floor_share(row) - self.floor_share(row - self.band)
    }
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
        scene_sized(64, 120, foot, object, floor, texture)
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

    /// A 160x160 gray room: a textured floor (150) with a 20-column object (40) standing on
    /// row `foot` in the middle, its rows `hole` (first, end) black like a guitar's sound hole.
    fn room(foot: usize, hole: (usize, usize)) -> Vec<u8> {
        let size = 160;
        let mut data = scene_sized(size, size, size, 150, 150, 20);
        for v in 10..foot {
            for u in 70..90 {
                data[v * size + u] = if (hole.0..hole.1).contains(&v) { 0 } else { 40 };
            }
        }
        data
    }

    /// A `w` x `h` version of [`scene`].
    fn scene_sized(w: usize, h: usize, foot: usize, object: u8, floor: u8, texture: u8) -> Vec<u8> {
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

    #[test]
    fn a_window_ending_on_the_objects_body_finds_the_floor_further_down() {
        // The window (64..96, height 80) ends at row 60, on the object's body; a black band
        // just under its edge is a step to something that is not the floor beside it.
        let data = room(100, (62, 80));
        let image = ImageRef::new(160, 160, 1, &data).unwrap();
        let upper = PixelRect::new(64, -20, 32, 80);
        assert_eq!(foot_row(image, upper, None), Some(100));
        // Without the black band the rows below the edge are plainly the object's.
        let plain = room(100, (0, 0));
        let image = ImageRef::new(160, 160, 1, &plain).unwrap();
        assert_eq!(foot_row(image, upper, None), Some(100));
    }

    #[test]
    fn a_foot_onto_the_floor_beside_stays_and_the_floor_is_not_looked_for_past_the_reach() {
        let data = room(100, (0, 0));
        let image = ImageRef::new(160, 160, 1, &data).unwrap();
        // Six rows low: the step at the foot is onto the floor seen beside the window.
        assert_eq!(
            foot_row(image, PixelRect::new(64, 26, 32, 80), None),
            Some(100)
        );
        // Ending 60 rows above the foot, more than 0.6 of its height: nothing is made up.
        assert_eq!(foot_row(image, PixelRect::new(64, -40, 32, 80), None), None);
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
