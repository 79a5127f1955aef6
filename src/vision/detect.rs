//! Sliding-window detection over an image region: OpenCV's `detect` (one scale) and
//! `detectMultiScale` (pyramid, then grouping), for several detectors over one feature pyramid.
//!
//! Per pyramid level, one gradient/histogram pass ([`hog::block_grid`]) serves every detector.
//! A window's score is a sum over its block rows of one contiguous dot product each: the weights
//! are re-laid out once per call so that the window's blocks of one grid row line up with them.

use serde::{Deserialize, Serialize};

use super::cpu;
use super::error::VisionError;
use super::grouping::{Detection, Grouping};
use super::hog::{self, BlockGrid, HogParams, HogScratch};
use super::image::{ImageBuf, ImageRef};
use super::pyramid::{self, ResizeScratch, cv_round};
use super::svm::LinearSvm;
use crate::geometry::PixelRect;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectOptions {
    /// A window is a hit when its score (w.x + bias) is at least this (OpenCV's hitThreshold).
    pub hit_threshold: f32,
    /// Window step in pixels at each level (OpenCV's winStride).
    pub win_stride: (usize, usize),
    /// Ratio between consecutive pyramid levels (OpenCV's `scale`, 1.05).
    pub scale_step: f64,
    /// At most this many levels (OpenCV's `nlevels`, 64).
    pub max_levels: usize,
    pub grouping: Grouping,
}

impl Default for DetectOptions {
    /// `detectMultiScale(img, 0, (8, 8), (0, 0), 1.05, 2)`.
    fn default() -> Self {
        Self {
            hit_threshold: 0.0,
            win_stride: (8, 8),
            scale_step: pyramid::OPENCV_SCALE_STEP,
            max_levels: pyramid::OPENCV_MAX_LEVELS,
            grouping: Grouping::OPENCV_DEFAULT,
        }
    }
}

impl DetectOptions {
    fn validate(&self, params: &HogParams) -> Result<(), VisionError> {
        params.validate()?;
        let (sx, sy) = self.win_stride;
        if sx == 0 || sy == 0 {
            return Err(VisionError::WindowStride(sx, sy));
        }
        if !self.hit_threshold.is_finite() && self.hit_threshold != f32::NEG_INFINITY {
            return Err(VisionError::DetectOptions(
                "hit_threshold must be a number".into(),
            ));
        }
        if !(self.scale_step.is_finite() && self.scale_step > 0.0) || self.max_levels == 0 {
            return Err(VisionError::DetectOptions(format!(
                "scale_step {} and max_levels {} must be positive",
                self.scale_step, self.max_levels
            )));
        }
        Ok(())
    }
}

/// A detector's weights re-laid out for the block grid: for each block row of the window, the
/// weights of its blocks left to right, contiguous.
#[derive(Debug, Clone, Default)]
struct PackedDetector {
    rows: Vec<f32>,
    bias: f32,
}

impl PackedDetector {
    /// Each block's weights are zero-padded like the grid's blocks.
    fn pack(&mut self, svm: &LinearSvm, params: &HogParams) {
        let (nbx, nby) = params.blocks_per_window();
        let len = params.block_len();
        let padded = hog::padded_block_len(len);
        self.rows.clear();
        for ky in 0..nby {
            for kx in 0..nbx {
                let start = (kx * nby + ky) * len;
                self.rows
                    .extend_from_slice(&svm.weights[start..start + len]);
                self.rows.resize(self.rows.len() + padded - len, 0.0);
            }
        }
        self.bias = svm.bias;
    }
}

/// Buffers for one worker: after the first frame of a given size, detection allocates nothing
/// but its results.
#[derive(Debug, Default)]
pub struct DetectScratch {
    hog: HogScratch,
    grid: BlockGrid,
    region: ImageBuf,
    /// A level's own part of the region, when the caller narrows levels.
    band: ImageBuf,
    level: ImageBuf,
    resize: ResizeScratch,
    packed: Vec<PackedDetector>,
    descriptor: Vec<f32>,
}

/// A raw hit at one level, in that level's pixels.
#[derive(Debug, Clone, Copy)]
struct LevelHit {
    detector: usize,
    x: usize,
    y: usize,
    score: f32,
}

/// Where a level's windows and their blocks lie in the block grid, for the scoring kernels.
struct WindowLayout {
    /// The grid's cell step in pixels.
    step: (usize, usize),
    /// Blocks per window across and down.
    nbx: usize,
    nby: usize,
    /// Floats per (padded) block, and per block row of a window in a packed detector.
    len: usize,
    row_len: usize,
    /// Grid cells between a window's neighbouring blocks.
    col_step: usize,
    row_step: usize,
    /// Windows across and down the level.
    nx: usize,
    ny: usize,
}

impl WindowLayout {
    /// `None` when no window fits in the level.
    fn of(grid: &BlockGrid, params: &HogParams, win_stride: (usize, usize)) -> Option<Self> {
        let (width, height) = grid.image_size();
        if width < params.window.0 || height < params.window.1 {
            return None;
        }
        let step = grid.step();
        let (nbx, nby) = params.blocks_per_window();
        let len = grid.padded_len();
        Some(Self {
            step,
            nbx,
            nby,
            len,
            row_len: nbx * len,
            col_step: params.block_stride.0 / step.0,
            row_step: params.block_stride.1 / step.1,
            nx: (width - params.window.0) / win_stride.0 + 1,
            ny: (height - params.window.1) / win_stride.1 + 1,
        })
    }
}

/// Scores every window of a level with every detector.
fn score_windows(
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &[PackedDetector],
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    #[cfg(target_arch = "x86_64")]
    if cpu::has_avx2_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked just above).
        unsafe { score_windows_avx2(grid, params, win_stride, packed, threshold, hits) };
        return;
    }
    score_windows_impl::<cpu::Portable>(grid, params, win_stride, packed, threshold, hits);
}

/// [`score_windows_impl`] written with AVX2 intrinsics: the compiler does not vectorise the
/// two-detector accumulation well on its own.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn score_windows_avx2(
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &[PackedDetector],
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    use std::arch::x86_64::{_mm256_fmadd_ps, _mm256_loadu_ps, _mm256_setzero_ps};

    let Some(WindowLayout {
        step,
        nbx,
        nby,
        len,
        row_len,
        col_step,
        row_step,
        nx,
        ny,
    }) = WindowLayout::of(grid, params, win_stride)
    else {
        return;
    };
    // Features of block kx of the window's grid row `row`; weights at kx * len.
    let features = |col0: usize, row: usize, kx: usize| -> *const f32 {
        grid.blocks(col0 + kx * col_step, row, 1).as_ptr()
    };
    // Windows are scored two at a time (neighbours in a row), each weight vector then serving
    // two windows and each feature vector two detectors: one load per FMA instead of 1.5.
    let col_gap = win_stride.0 / step.0;
    let chunks = len / 8;
    for iy in 0..ny {
        let y = iy * win_stride.1;
        let row0 = y / step.1;
        let mut ix = 0;
        while ix < nx {
            let windows = (nx - ix).min(2);
            let (x, col0) = (ix * win_stride.0, ix * win_stride.0 / step.0);
            // A lone last window is scored against itself as its partner.
            let col1 = col0 + (windows - 1) * col_gap;
            let mut d = 0;
            while d < packed.len() {
                let pairs = (packed.len() - d).min(2);
                let a = &packed[d];
                let b = &packed[d + pairs - 1];
                let z = _mm256_setzero_ps();
                // (window, detector) accumulators, two sets alternating by chunk to hide the
                // FMA latency; named variables so that they stay in registers.
                let (mut p1a, mut p1b, mut p2a, mut p2b) = (z, z, z, z);
                let (mut q1a, mut q1b, mut q2a, mut q2b) = (z, z, z, z);
                for ky in 0..nby {
                    let row = row0 + ky * row_step;
                    for kx in 0..nbx {
                        let f1 = features(col0, row, kx);
                        let f2 = features(col1, row, kx);
                        let wa = a.rows[ky * row_len + kx * len..].as_ptr();
                        let wb = b.rows[ky * row_len + kx * len..].as_ptr();
                        let mut c = 0;
                        // SAFETY (both loops): both grid blocks and both packed weight rows
                        // hold `len` floats from these pointers (len is a multiple of 8).
                        while c + 2 <= chunks {
                            unsafe {
                                let o = 8 * c;
                                let (v1, v2) =
                                    (_mm256_loadu_ps(f1.add(o)), _mm256_loadu_ps(f2.add(o)));
                                let (xa, xb) =
                                    (_mm256_loadu_ps(wa.add(o)), _mm256_loadu_ps(wb.add(o)));
                                p1a = _mm256_fmadd_ps(v1, xa, p1a);
                                p1b = _mm256_fmadd_ps(v1, xb, p1b);
                                p2a = _mm256_fmadd_ps(v2, xa, p2a);
                                p2b = _mm256_fmadd_ps(v2, xb, p2b);
                                let o = o + 8;
                                let (v1, v2) =
                                    (_mm256_loadu_ps(f1.add(o)), _mm256_loadu_ps(f2.add(o)));
                                let (xa, xb) =
                                    (_mm256_loadu_ps(wa.add(o)), _mm256_loadu_ps(wb.add(o)));
                                q1a = _mm256_fmadd_ps(v1, xa, q1a);
                                q1b = _mm256_fmadd_ps(v1, xb, q1b);
                                q2a = _mm256_fmadd_ps(v2, xa, q2a);
                                q2b = _mm256_fmadd_ps(v2, xb, q2b);
                            }
                            c += 2;
                        }
                        if c < chunks {
                            unsafe {
                                let o = 8 * c;
                                let (v1, v2) =
                                    (_mm256_loadu_ps(f1.add(o)), _mm256_loadu_ps(f2.add(o)));
                                let (xa, xb) =
                                    (_mm256_loadu_ps(wa.add(o)), _mm256_loadu_ps(wb.add(o)));
                                // Swap the sets so that the odd chunk does not always land in
                                // the first one.
                                (p1a, q1a) = (q1a, _mm256_fmadd_ps(v1, xa, p1a));
                                (p1b, q1b) = (q1b, _mm256_fmadd_ps(v1, xb, p1b));
                                (p2a, q2a) = (q2a, _mm256_fmadd_ps(v2, xa, p2a));
                                (p2b, q2b) = (q2b, _mm256_fmadd_ps(v2, xb, p2b));
                            }
                        }
                    }
                }
                let scores = [
                    [a.bias + sum8(p1a, q1a), b.bias + sum8(p1b, q1b)],
                    [a.bias + sum8(p2a, q2a), b.bias + sum8(p2b, q2b)],
                ];
                for (w, window_scores) in scores[..windows].iter().enumerate() {
                    for (k, &score) in window_scores[..pairs].iter().enumerate() {
                        if score >= threshold {
                            hits(LevelHit {
                                detector: d + k,
                                x: x + w * win_stride.0,
                                y,
                                score,
                            });
                        }
                    }
                }
                d += pairs;
            }
            ix += windows;
        }
    }
}

/// Sum of the 16 lanes of two vectors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sum8(a: std::arch::x86_64::__m256, b: std::arch::x86_64::__m256) -> f32 {
    use std::arch::x86_64::{
        _mm_add_ps, _mm_add_ss, _mm_cvtss_f32, _mm_movehl_ps, _mm_shuffle_ps, _mm256_add_ps,
        _mm256_castps256_ps128, _mm256_extractf128_ps,
    };
    let v = _mm256_add_ps(a, b);
    let s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    let s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    _mm_cvtss_f32(_mm_add_ss(s, _mm_shuffle_ps(s, s, 1)))
}

#[inline(always)]
fn score_windows_impl<I: cpu::Isa>(
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &[PackedDetector],
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    let Some(WindowLayout {
        step,
        nbx,
        nby,
        len,
        row_len,
        col_step,
        row_step,
        nx,
        ny,
    }) = WindowLayout::of(grid, params, win_stride)
    else {
        return;
    };
    // The window's blocks of grid row `row`, as (features, offset into a packed weight row).
    let window_row = |col0: usize, row: usize, kx: usize| {
        if col_step == 1 {
            (grid.blocks(col0, row, nbx), 0)
        } else {
            (grid.blocks(col0 + kx * col_step, row, 1), kx * len)
        }
    };
    let pieces = if col_step == 1 { 1 } else { nbx };
    for iy in 0..ny {
        let y = iy * win_stride.1;
        let row0 = y / step.1;
        for ix in 0..nx {
            let x = ix * win_stride.0;
            let col0 = x / step.0;
            let mut d = 0;
            while d < packed.len() {
                // Two detectors at a time read the window's features once.
                let (scores, count) = if d + 1 < packed.len() {
                    let (a, b) = (&packed[d], &packed[d + 1]);
                    let (mut acc_a, mut acc_b) = ([0.0f32; 8], [0.0f32; 8]);
                    for ky in 0..nby {
                        let (wa, wb) = (
                            &a.rows[ky * row_len..(ky + 1) * row_len],
                            &b.rows[ky * row_len..(ky + 1) * row_len],
                        );
                        for kx in 0..pieces {
                            let (f, o) = window_row(col0, row0 + ky * row_step, kx);
                            let n = f.len();
                            cpu::dot2_acc::<I>(
                                &mut acc_a,
                                &mut acc_b,
                                f,
                                &wa[o..o + n],
                                &wb[o..o + n],
                            );
                        }
                    }
                    (
                        [a.bias + cpu::reduce(&acc_a), b.bias + cpu::reduce(&acc_b)],
                        2,
                    )
                } else {
                    let det = &packed[d];
                    let mut acc = [0.0f32; 8];
                    for ky in 0..nby {
                        let w = &det.rows[ky * row_len..(ky + 1) * row_len];
                        for kx in 0..pieces {
                            let (f, o) = window_row(col0, row0 + ky * row_step, kx);
                            cpu::dot_acc::<I>(&mut acc, f, &w[o..o + f.len()]);
                        }
                    }
                    ([det.bias + cpu::reduce(&acc), 0.0], 1)
                };
                for (k, &score) in scores[..count].iter().enumerate() {
                    if score >= threshold {
                        hits(LevelHit {
                            detector: d + k,
                            x,
                            y,
                            score,
                        });
                    }
                }
                d += count;
            }
        }
    }
}

/// Checks inputs and returns the region clipped to the image (None if no window fits).
fn prepare(
    image: ImageRef<'_>,
    region: PixelRect,
    detectors: &[&LinearSvm],
    params: &HogParams,
    options: &DetectOptions,
    scratch: &mut DetectScratch,
) -> Result<Option<PixelRect>, VisionError> {
    options.validate(params)?;
    let expected = params.descriptor_len();
    for svm in detectors {
        if svm.weights.len() != expected {
            return Err(VisionError::DetectorLength {
                expected,
                actual: svm.weights.len(),
            });
        }
    }
    scratch
        .packed
        .resize_with(detectors.len(), PackedDetector::default);
    for (packed, svm) in scratch.packed.iter_mut().zip(detectors) {
        packed.pack(svm, params);
    }
    let region = region.clip(image.width() as u32, image.height() as u32);
    if region.w < params.window.0 as i32 || region.h < params.window.1 as i32 {
        return Ok(None);
    }
    if region != image.bounds() {
        scratch.region.copy_from(image, region);
    }
    Ok(Some(region))
}

/// OpenCV's `detect(img[region], hitThreshold, winStride, padding=0)` for each detector: every
/// window at the original scale whose score reaches the threshold, in full-image coordinates,
/// row-major. Not grouped.
pub fn detect_single_scale(
    image: ImageRef<'_>,
    region: PixelRect,
    detectors: &[&LinearSvm],
    params: &HogParams,
    options: &DetectOptions,
    scratch: &mut DetectScratch,
) -> Result<Vec<Vec<Detection>>, VisionError> {
    let mut out = vec![Vec::new(); detectors.len()];
    let Some(region) = prepare(image, region, detectors, params, options, scratch)? else {
        return Ok(out);
    };
    let source = if region == image.bounds() {
        image
    } else {
        scratch.region.view()
    };
    let step = params.grid_step(options.win_stride);
    hog::block_grid(source, params, step, &mut scratch.hog, &mut scratch.grid)?;
    let (ww, wh) = (params.window.0 as i32, params.window.1 as i32);
    score_windows(
        &scratch.grid,
        params,
        options.win_stride,
        &scratch.packed,
        options.hit_threshold,
        &mut |hit| {
            out[hit.detector].push(Detection {
                rect: PixelRect::new(region.x + hit.x as i32, region.y + hit.y as i32, ww, wh),
                score: hit.score,
            })
        },
    );
    Ok(out)
}

/// OpenCV's `detectMultiScale(img[region], hitThreshold, winStride, padding=0, scale,
/// groupThreshold)` for each detector, all sharing one feature pyramid: the region is resized
/// (bit-exact bilinear, from the region itself at every level) while a window fits, hits are
/// mapped back with OpenCV's rounding, grouped per `options.grouping`, and clipped to the
/// region. Rectangles are in full-image coordinates.
pub fn detect_multiscale(
    image: ImageRef<'_>,
    region: PixelRect,
    detectors: &[&LinearSvm],
    params: &HogParams,
    options: &DetectOptions,
    scratch: &mut DetectScratch,
) -> Result<Vec<Vec<Detection>>, VisionError> {
    detect_multiscale_where(image, region, None, detectors, params, options, scratch)
}

/// Where the windows of one pyramid level may lie, given the level's scale (its windows are
/// `params.window` times the scale in image pixels): a part of the region, or `None` to skip
/// the level. A caller that knows the scene (an upright object of known height on a known
/// floor) searches each scale only where an object of that size can stand.
pub type LevelRegion<'a> = &'a dyn Fn(f64) -> Option<PixelRect>;

/// [`detect_multiscale`] with each level narrowed by `level_region` (`None`: the whole region
/// at every level, exactly `detect_multiscale`). A narrowed level is resized from its own part
/// of the image, as if that part were the region.
pub fn detect_multiscale_where(
    image: ImageRef<'_>,
    region: PixelRect,
    level_region: Option<LevelRegion<'_>>,
    detectors: &[&LinearSvm],
    params: &HogParams,
    options: &DetectOptions,
    scratch: &mut DetectScratch,
) -> Result<Vec<Vec<Detection>>, VisionError> {
    let mut raw = vec![Vec::new(); detectors.len()];
    let Some(region) = scan_pyramid(
        image,
        region,
        level_region,
        detectors,
        params,
        options,
        scratch,
        &mut |_, hit| {
            raw[hit.0].push(hit.1);
        },
    )?
    else {
        return Ok(raw);
    };
    Ok(raw
        .iter()
        .map(|hits| {
            options
                .grouping
                .apply(hits)
                .into_iter()
                .filter_map(|d| {
                    let rect = d.rect.intersect(&region);
                    (!rect.is_empty()).then_some(Detection { rect, ..d })
                })
                .collect()
        })
        .collect())
}

/// The level a hit was found on, for callers that need the window's features.
struct LevelContext<'a> {
    grid: &'a BlockGrid,
    x: usize,
    y: usize,
}

/// Runs the pyramid and reports every raw hit as (detector index, detection in full-image
/// coordinates) along with its level. Returns the clipped region (None: nothing fits).
#[allow(clippy::too_many_arguments)]
fn scan_pyramid(
    image: ImageRef<'_>,
    region: PixelRect,
    level_region: Option<LevelRegion<'_>>,
    detectors: &[&LinearSvm],
    params: &HogParams,
    options: &DetectOptions,
    scratch: &mut DetectScratch,
    on_hit: &mut dyn FnMut(&LevelContext<'_>, (usize, Detection)),
) -> Result<Option<PixelRect>, VisionError> {
    let Some(region) = prepare(image, region, detectors, params, options, scratch)? else {
        return Ok(None);
    };
    let DetectScratch {
        hog: hog_scratch,
        grid,
        region: region_buf,
        band,
        level,
        resize,
        packed,
        ..
    } = scratch;
    let source = if region == image.bounds() {
        image
    } else {
        region_buf.view()
    };
    let size = (region.w as usize, region.h as usize);
    let scales = pyramid::level_scales(size, params.window, options.scale_step, options.max_levels);
    let step = params.grid_step(options.win_stride);
    let (ww, wh) = (params.window.0 as f64, params.window.1 as f64);
    let mut hits = Vec::new();
    for &scale in &scales {
        let (sw, sh) = (cv_round(ww * scale) as i32, cv_round(wh * scale) as i32);
        let part = match level_region {
            None => region,
            Some(narrow) => match narrow(scale) {
                Some(part) => part.intersect(&region),
                None => continue,
            },
        };
        if part.w < sw || part.h < sh {
            continue;
        }
        let part_source = if part == region {
            source
        } else {
            band.copy_from(image, part);
            band.view()
        };
        let part_size = (part.w as usize, part.h as usize);
        let (w, h) = pyramid::level_size(part_size, scale);
        if w < params.window.0 || h < params.window.1 {
            continue;
        }
        let level_image = if (w, h) == part_size {
            part_source
        } else {
            pyramid::resize_linear_exact(part_source, w, h, level, resize);
            level.view()
        };
        hog::block_grid(level_image, params, step, hog_scratch, grid)?;
        hits.clear();
        score_windows(
            grid,
            params,
            options.win_stride,
            packed,
            options.hit_threshold,
            &mut |hit| hits.push(hit),
        );
        for hit in &hits {
            let rect = PixelRect::new(
                part.x + cv_round(hit.x as f64 * scale) as i32,
                part.y + cv_round(hit.y as f64 * scale) as i32,
                sw,
                sh,
            );
            let context = LevelContext {
                grid,
                x: hit.x,
                y: hit.y,
            };
            on_hit(
                &context,
                (
                    hit.detector,
                    Detection {
                        rect,
                        score: hit.score,
                    },
                ),
            );
        }
    }
    Ok(Some(region))
}

/// Hard-negative mining: the descriptors of the windows where `detector` fires (score at least
/// `options.hit_threshold`) anywhere in a scene that contains no object, strongest first, at
/// most `max_windows`. They are the features the detector actually saw (no re-cropping).
pub fn hard_negatives(
    image: ImageRef<'_>,
    detector: &LinearSvm,
    params: &HogParams,
    options: &DetectOptions,
    max_windows: usize,
    scratch: &mut DetectScratch,
) -> Result<Vec<(f32, Vec<f32>)>, VisionError> {
    let mut found: Vec<(f32, Vec<f32>)> = Vec::new();
    let mut descriptor = std::mem::take(&mut scratch.descriptor);
    let region = image.bounds();
    scan_pyramid(
        image,
        region,
        None,
        &[detector],
        params,
        options,
        scratch,
        &mut |level, (_, det)| {
            level
                .grid
                .window_descriptor(params, level.x, level.y, &mut descriptor);
            found.push((det.score, descriptor.clone()));
        },
    )?;
    scratch.descriptor = descriptor;
    found.sort_by(|a, b| b.0.total_cmp(&a.0));
    found.truncate(max_windows);
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simd_scores_match_the_portable_ones() {
        use rand::{Rng, SeedableRng};
        if !cpu::has_avx2_fma() {
            return;
        }
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let params = HogParams::PAPER;
        // Widths with an odd and an even number of windows per row, strides on and off the
        // block grid, one to three detectors (a detector pair and a lone one).
        for (w, h, stride) in [(88, 96, (8, 8)), (96, 104, (8, 8)), (61, 90, (4, 4))] {
            let data: Vec<u8> = (0..w * h).map(|_| rng.r#gen()).collect();
            let image = ImageRef::new(w, h, 1, &data).unwrap();
            let mut grid = BlockGrid::default();
            let step = params.grid_step(stride);
            hog::block_grid(image, &params, step, &mut HogScratch::default(), &mut grid).unwrap();
            for count in 1..=3 {
                let packed: Vec<PackedDetector> = (0..count)
                    .map(|_| {
                        let svm = LinearSvm {
                            weights: (0..972).map(|_| rng.gen_range(-1.0..1.0)).collect(),
                            bias: rng.gen_range(-1.0..1.0),
                        };
                        let mut p = PackedDetector::default();
                        p.pack(&svm, &params);
                        p
                    })
                    .collect();
                let run = |simd: bool| {
                    let mut out = Vec::new();
                    let mut push = |hit: LevelHit| out.push(hit);
                    if simd {
                        // SAFETY: the CPU supports AVX2 and FMA (checked above).
                        unsafe {
                            score_windows_avx2(&grid, &params, stride, &packed, f32::MIN, &mut push)
                        };
                    } else {
                        score_windows_impl::<cpu::Portable>(
                            &grid,
                            &params,
                            stride,
                            &packed,
                            f32::MIN,
                            &mut push,
                        );
                    }
                    out.sort_by_key(|hit| (hit.detector, hit.y, hit.x));
                    out
                };
                let (fast, portable) = (run(true), run(false));
                assert_eq!(fast.len(), portable.len());
                assert_eq!(
                    fast.len(),
                    count * params.window_positions(w, h, stride).len()
                );
                for (f, p) in fast.iter().zip(&portable) {
                    assert_eq!((f.detector, f.x, f.y), (p.detector, p.x, p.y));
                    assert!(
                        (f.score - p.score).abs() < 1e-4,
                        "{} vs {}",
                        f.score,
                        p.score
                    );
                }
            }
        }
    }

    /// A 96x160 gray image with a bright 32x80 bar whose edges give strong vertical gradients.
    fn bar_image() -> Vec<u8> {
        (0..160)
            .flat_map(|y| {
                (0..96).map(move |x| {
                    if (40..56).contains(&x) && (40..120).contains(&y) {
                        220
                    } else {
                        30
                    }
                })
            })
            .collect()
    }

    #[test]
    fn scores_equal_the_dot_product_with_the_dense_descriptor() {
        let data = bar_image();
        let image = ImageRef::new(96, 160, 1, &data).unwrap();
        let params = HogParams::PAPER;
        let svm = LinearSvm {
            weights: (0..972)
                .map(|i| ((i * 7919) % 13) as f32 / 13.0 - 0.5)
                .collect(),
            bias: -0.25,
        };
        let options = DetectOptions {
            hit_threshold: f32::NEG_INFINITY,
            ..DetectOptions::default()
        };
        let mut scratch = DetectScratch::default();
        let found = detect_single_scale(
            image,
            image.bounds(),
            &[&svm, &svm],
            &params,
            &options,
            &mut scratch,
        )
        .unwrap();
        let dense = hog::compute(image, &params, (8, 8)).unwrap();
        assert_eq!(found[0].len(), dense.len());
        assert_eq!(found[0], found[1]);
        for (det, (pos, descriptor)) in found[0].iter().zip(dense.iter()) {
            assert_eq!((det.rect.x as usize, det.rect.y as usize), pos);
            assert!((det.score - svm.score(descriptor)).abs() < 1e-4);
        }
    }

    #[test]
    fn region_offsets_results_and_rejects_bad_detectors() {
        let data = bar_image();
        let image = ImageRef::new(96, 160, 1, &data).unwrap();
        let params = HogParams::PAPER;
        let svm = LinearSvm {
            weights: vec![0.01; 972],
            bias: 0.0,
        };
        let options = DetectOptions {
            hit_threshold: f32::NEG_INFINITY,
            grouping: Grouping::None,
            ..DetectOptions::default()
        };
        let mut scratch = DetectScratch::default();
        let region = PixelRect::new(16, 24, 48, 96);
        let found =
            detect_single_scale(image, region, &[&svm], &params, &options, &mut scratch).unwrap();
        // (48 - 32) / 8 + 1 = 3 by (96 - 80) / 8 + 1 = 3 windows, starting at the region corner.
        assert_eq!(found[0].len(), 9);
        assert_eq!(found[0][0].rect, PixelRect::new(16, 24, 32, 80));
        // Multi-scale in the same region: every window stays inside it.
        let found =
            detect_multiscale(image, region, &[&svm], &params, &options, &mut scratch).unwrap();
        assert!(found[0].iter().all(|d| d.rect.intersect(&region) == d.rect));
        // A region too small for the window yields nothing.
        let tiny = PixelRect::new(0, 0, 20, 20);
        let found =
            detect_multiscale(image, tiny, &[&svm], &params, &options, &mut scratch).unwrap();
        assert!(found[0].is_empty());
        let short = LinearSvm {
            weights: vec![0.0; 10],
            bias: 0.0,
        };
        assert!(matches!(
            detect_multiscale(image, region, &[&short], &params, &options, &mut scratch),
            Err(VisionError::DetectorLength { .. })
        ));
    }

    #[test]
    fn hard_negatives_are_the_windows_that_fire() {
        let data = bar_image();
        let image = ImageRef::new(96, 160, 1, &data).unwrap();
        let params = HogParams::PAPER;
        let svm = LinearSvm {
            weights: (0..972)
                .map(|i| if i % 9 == 0 { 0.5 } else { -0.05 })
                .collect(),
            bias: 0.0,
        };
        let options = DetectOptions::default();
        let mut scratch = DetectScratch::default();
        let negatives = hard_negatives(image, &svm, &params, &options, 5, &mut scratch).unwrap();
        assert!(!negatives.is_empty() && negatives.len() <= 5);
        for pair in negatives.windows(2) {
            assert!(pair[0].0 >= pair[1].0);
        }
        for (score, descriptor) in &negatives {
            assert_eq!(descriptor.len(), 972);
            assert!((svm.score(descriptor) - score).abs() < 1e-4);
        }
    }
}
