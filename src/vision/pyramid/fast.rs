//! Fast feature pyramids (Dollár, Appel, Belongie and Perona 2014): the block grid is computed
//! exactly once per octave, and the levels in between are resampled from the nearest octave's
//! grid and scaled by a power law, `f(s * r) ~ f(s) * r^-lambda`.
//!
//! The normalised blocks of a level at scale `s` are bilinear blends of the anchor grid's blocks
//! (at scale `2^o`, the power of two nearest `s` in log scale) whose centres are nearest the
//! level block's centre, times `(s / 2^o)^-lambda`. A blend of four 40-float blocks costs a few
//! vector multiply-adds, where the exact block costs gradients, atan, votes and two passes for
//! each of its pixels.

use super::{ResizeScratch, resize_linear_exact};
use crate::vision::error::VisionError;
use crate::vision::hog::{BlockGrid, HogParams, HogScratch, block_grid};
use crate::vision::image::{ImageBuf, ImageRef};

/// The power-law exponents of the normalised block features, fitted on our own images by
/// `examples/fit_pyramid_exponents.rs` (mean feature ratio between exactly computed levels and
/// levels resampled from an octave, least squares on log ratios against log scale ratios):
/// `DOWN` for levels coarser than their octave, `UP` for finer ones.
pub const LAMBDA_DOWN: f32 = -0.0926;
/// See [`LAMBDA_DOWN`].
pub const LAMBDA_UP: f32 = 0.2284;

/// Where a grid's image lies in the source image: its top-left corner and the source pixels per
/// pixel of the grid's image, per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub origin: (f64, f64),
    pub scale: (f64, f64),
}

/// The octave whose exact grid serves a level at `scale`: the power of two nearest in log scale,
/// at most `max_octave`.
pub fn octave_of(scale: f64, max_octave: u32) -> u32 {
    (scale.log2().round().max(0.0) as u32).min(max_octave)
}

/// The power-law factor for a level `ratio` times coarser than its anchor.
pub fn power_law(ratio: f64, (down, up): (f32, f32)) -> f32 {
    let lambda = if ratio >= 1.0 { down } else { up };
    (ratio as f32).powf(-lambda)
}

/// One axis of the resampling: per level block, the two anchor blocks and the second's weight.
#[derive(Debug, Clone, Default)]
struct AxisSamples {
    first: Vec<usize>,
    weight: Vec<f32>,
}

impl AxisSamples {
    /// Level block `i` covers `[i * step, i * step + block)` in level pixels; its centre is
    /// mapped through the source image into the anchor's block index space.
    #[allow(clippy::too_many_arguments)]
    fn build(
        &mut self,
        count: usize,
        anchor_count: usize,
        step: usize,
        block: usize,
        level_origin: f64,
        level_scale: f64,
        anchor_origin: f64,
        anchor_scale: f64,
    ) {
        self.first.clear();
        self.weight.clear();
        let half = block as f64 * 0.5;
        let last = anchor_count.saturating_sub(1);
        for i in 0..count {
            let centre = level_origin + (i * step) as f64 * level_scale + half * level_scale;
            let position = ((centre - anchor_origin) / anchor_scale - half) / step as f64;
            let position = position.clamp(0.0, last as f64);
            let first = (position.floor() as usize).min(last.saturating_sub(1));
            let weight = if last == 0 {
                0.0
            } else {
                (position - first as f64) as f32
            };
            self.first.push(first);
            self.weight.push(weight);
        }
    }
}

/// Buffers for [`approximate_grid`].
#[derive(Debug, Clone, Default)]
pub struct FastScratch {
    x: AxisSamples,
    y: AxisSamples,
}

/// The block grid of a level of `level_size` pixels placed at `level` in the source image,
/// resampled from `anchor` (placed at `anchor_at`) and multiplied by `factor`.
#[allow(clippy::too_many_arguments)]
pub fn approximate_grid(
    anchor: &BlockGrid,
    anchor_at: Placement,
    level: Placement,
    level_size: (usize, usize),
    params: &HogParams,
    factor: f32,
    scratch: &mut FastScratch,
    out: &mut BlockGrid,
) {
    let step = anchor.step();
    let (bw, bh) = params.block;
    let dims = if level_size.0 >= bw && level_size.1 >= bh {
        (
            (level_size.0 - bw) / step.0 + 1,
            (level_size.1 - bh) / step.1 + 1,
        )
    } else {
        (0, 0)
    };
    let (anchor_cols, anchor_rows) = anchor.dims();
    if anchor_cols == 0 || anchor_rows == 0 {
        out.reset(step, (0, 0), anchor.block_len(), level_size);
        return;
    }
    out.reset(step, dims, anchor.block_len(), level_size);
    let s = scratch;
    s.x.build(
        dims.0,
        anchor_cols,
        step.0,
        bw,
        level.origin.0,
        level.scale.0,
        anchor_at.origin.0,
        anchor_at.scale.0,
    );
    s.y.build(
        dims.1,
        anchor_rows,
        step.1,
        bh,
        level.origin.1,
        level.scale.1,
        anchor_at.origin.1,
        anchor_at.scale.1,
    );
    let padded = anchor.padded_len();
    let single_col = anchor_cols == 1;
    let single_row = anchor_rows == 1;
    for row in 0..dims.1 {
        let (r0, fy) = (s.y.first[row], s.y.weight[row]);
        let r1 = if single_row { r0 } else { r0 + 1 };
        let top = anchor.blocks(0, r0, anchor_cols);
        let bottom = anchor.blocks(0, r1, anchor_cols);
        let out_row = out.row_mut(row);
        for (col, dst) in out_row.chunks_exact_mut(padded).enumerate() {
            let (c0, fx) = (s.x.first[col], s.x.weight[col]);
            let c1 = if single_col { c0 } else { c0 + 1 };
            let w11 = factor * fx * fy;
            let w10 = factor * fx * (1.0 - fy);
            let w01 = factor * (1.0 - fx) * fy;
            let w00 = factor * (1.0 - fx) * (1.0 - fy);
            let a = &top[c0 * padded..][..padded];
            let b = &top[c1 * padded..][..padded];
            let c = &bottom[c0 * padded..][..padded];
            let d = &bottom[c1 * padded..][..padded];
            for i in 0..padded {
                dst[i] = w00 * a[i] + w10 * b[i] + w01 * c[i] + w11 * d[i];
            }
        }
    }
}

/// Halves `image` `octave` times, each from the previous (an exact halving is a 2x2 average, so
/// no octave aliases), alternating between `buffers`; the index of the one holding the result,
/// `None` for octave 0 (the image itself).
pub fn octave_image(
    image: ImageRef<'_>,
    octave: u32,
    buffers: &mut [ImageBuf; 2],
    resize: &mut ResizeScratch,
) -> Option<usize> {
    let size = (image.width(), image.height());
    let mut current: Option<usize> = None;
    for k in 1..=octave {
        let (w, h) = super::level_size(size, f64::from(1u32 << k));
        let target = current.map_or(0, |i| 1 - i);
        let (lower, upper) = buffers.split_at_mut(1);
        let (from, to) = if target == 0 {
            (&upper[0], &mut lower[0])
        } else {
            (&lower[0], &mut upper[0])
        };
        let from = if current.is_some() {
            from.view()
        } else {
            image
        };
        resize_linear_exact(from, w, h, to, resize);
        current = Some(target);
    }
    current
}

/// Per scale ratio, the mean feature of exactly computed levels over that of levels resampled
/// from their octave (with no power law), over `images`: the data the exponents are fitted on.
/// Levels at scales `step^k` while a window fits, as the detector's pyramid.
pub fn scale_ratios(
    images: &[ImageRef<'_>],
    params: &HogParams,
    step: f64,
) -> Result<Vec<(f64, f64)>, VisionError> {
    let grid_step = params.block_stride;
    let mut sums: Vec<(f64, f64, f64)> = Vec::new();
    let (mut hog, mut resize) = (HogScratch::default(), ResizeScratch::default());
    let mut scratch = FastScratch::default();
    let (mut exact, mut approx, mut anchor) = Default::default();
    let (mut level, mut halves) = (
        ImageBuf::default(),
        [ImageBuf::default(), ImageBuf::default()],
    );
    for image in images {
        let size = (image.width(), image.height());
        let scales = super::level_scales(size, params.window, step, super::OPENCV_MAX_LEVELS);
        for (k, &scale) in scales.iter().enumerate() {
            let o = octave_of(scale, 16);
            let ratio = scale / f64::from(1u32 << o);
            if o == 0 && k == 0 {
                continue;
            }
            let current = match octave_image(*image, o, &mut halves, &mut resize) {
                Some(i) => halves[i].view(),
                None => *image,
            };
            block_grid(current, params, grid_step, &mut hog, &mut anchor)?;
            let (w, h) = super::level_size(size, scale);
            resize_linear_exact(*image, w, h, &mut level, &mut resize);
            block_grid(level.view(), params, grid_step, &mut hog, &mut exact)?;
            let at = |(gw, gh): (usize, usize)| Placement {
                origin: (0.0, 0.0),
                scale: (size.0 as f64 / gw as f64, size.1 as f64 / gh as f64),
            };
            approximate_grid(
                &anchor,
                at((current.width(), current.height())),
                at((w, h)),
                (w, h),
                params,
                1.0,
                &mut scratch,
                &mut approx,
            );
            let mean = |g: &BlockGrid| {
                let (cols, rows) = g.dims();
                let mut total = 0.0f64;
                for row in 0..rows {
                    for col in 0..cols {
                        total += g.block(col, row).iter().map(|&v| f64::from(v)).sum::<f64>();
                    }
                }
                total / (cols * rows).max(1) as f64
            };
            let entry = match sums.iter_mut().find(|e| (e.0 - ratio).abs() < 1e-9) {
                Some(entry) => entry,
                None => {
                    sums.push((ratio, 0.0, 0.0));
                    sums.last_mut().unwrap()
                }
            };
            entry.1 += mean(&exact);
            entry.2 += mean(&approx);
        }
    }
    Ok(sums
        .into_iter()
        .filter(|e| e.2 > 0.0)
        .map(|(ratio, exact, approx)| (ratio, exact / approx))
        .collect())
}

/// Least squares fit of `ln(mean ratio) = -lambda * ln(scale ratio)` through the origin, apart
/// for levels coarser (`down`) and finer (`up`) than their octave: (down, up).
pub fn fit_exponents(ratios: &[(f64, f64)]) -> (f32, f32) {
    let fit = |coarser: bool| {
        let (mut xy, mut xx) = (0.0, 0.0);
        for &(r, m) in ratios {
            if (r > 1.0) == coarser && r != 1.0 {
                xy += r.ln() * m.ln();
                xx += r.ln() * r.ln();
            }
        }
        if xx > 0.0 { (-xy / xx) as f32 } else { 0.0 }
    };
    (fit(true), fit(false))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octaves_round_in_log_scale_and_respect_the_cap() {
        assert_eq!(octave_of(1.0, 3), 0);
        assert_eq!(octave_of(1.41, 3), 0);
        assert_eq!(octave_of(1.42, 3), 1);
        assert_eq!(octave_of(2.9, 3), 2);
        assert_eq!(octave_of(5.8, 1), 1);
        assert_eq!(power_law(1.0, (0.3, 0.7)), 1.0);
        assert!((power_law(2.0, (1.0, 0.0)) - 0.5).abs() < 1e-6);
        assert!((power_law(0.5, (0.0, 1.0)) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn resampling_a_grid_onto_itself_is_the_identity() {
        let (w, h) = (64, 96);
        let data: Vec<u8> = (0..w * h).map(|i| ((i * 37) % 251) as u8).collect();
        let image = ImageRef::new(w, h, 1, &data).unwrap();
        let params = HogParams::PAPER;
        let mut grid = BlockGrid::default();
        block_grid(
            image,
            &params,
            (8, 8),
            &mut HogScratch::default(),
            &mut grid,
        )
        .unwrap();
        let at = Placement {
            origin: (0.0, 0.0),
            scale: (1.0, 1.0),
        };
        let mut out = BlockGrid::default();
        let mut scratch = FastScratch::default();
        approximate_grid(&grid, at, at, (w, h), &params, 1.0, &mut scratch, &mut out);
        assert_eq!(out.dims(), grid.dims());
        assert_eq!(out.image_size(), (w, h));
        let (cols, rows) = grid.dims();
        for row in 0..rows {
            for col in 0..cols {
                assert_eq!(out.block(col, row), grid.block(col, row));
            }
        }
    }

    #[test]
    fn a_level_between_two_blocks_blends_them() {
        // A 2x1 grid upsampled twice: level blocks land on, between and past the anchor's.
        let (w, h) = (24, 16);
        let data: Vec<u8> = (0..w * h)
            .map(|i| if i % w < 12 { 0 } else { 200 })
            .collect();
        let image = ImageRef::new(w, h, 1, &data).unwrap();
        let params = HogParams::PAPER;
        let mut grid = BlockGrid::default();
        block_grid(
            image,
            &params,
            (8, 8),
            &mut HogScratch::default(),
            &mut grid,
        )
        .unwrap();
        assert_eq!(grid.dims(), (2, 1));
        let anchor_at = Placement {
            origin: (0.0, 0.0),
            scale: (1.0, 1.0),
        };
        // Level pixels are half a source pixel: block i's centre is at source 4 * i + 4, which
        // is anchor block (4 * i + 4 - 8) / 8.
        let level = Placement {
            origin: (0.0, 0.0),
            scale: (0.5, 0.5),
        };
        let mut out = BlockGrid::default();
        approximate_grid(
            &grid,
            anchor_at,
            level,
            (48, 32),
            &params,
            2.0,
            &mut FastScratch::default(),
            &mut out,
        );
        assert_eq!(out.dims(), (5, 3));
        let (a, b) = (grid.block(0, 0), grid.block(1, 0));
        for (col, expected) in [(0, 0.0f32), (1, 0.0), (2, 0.5), (3, 1.0), (4, 1.0)] {
            for i in 0..a.len() {
                let want = 2.0 * ((1.0 - expected) * a[i] + expected * b[i]);
                assert!((out.block(col, 1)[i] - want).abs() < 1e-6, "col {col}");
            }
        }
    }
}
