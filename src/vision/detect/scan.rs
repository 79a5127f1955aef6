//! Sliding the window: one scale (`detect`) and the pyramid (`detectMultiScale`).

use super::score::{LevelHit, PackedDetectors, score_windows};
use super::{DetectOptions, DetectScratch, PyramidMode, prepare};
use crate::geometry::PixelRect;
use crate::vision::error::VisionError;
use crate::vision::grouping::Detection;
use crate::vision::hog::{self, BlockGrid, HogParams};
use crate::vision::image::ImageRef;
use crate::vision::pyramid::{self, cv_round, fast};
use crate::vision::svm::LinearSvm;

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
        &mut scratch.packed,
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
pub(super) struct LevelContext<'a> {
    pub(super) grid: &'a BlockGrid,
    pub(super) x: usize,
    pub(super) y: usize,
}

/// Runs the pyramid and reports every raw hit as (detector index, detection in full-image
/// coordinates) along with its level. Returns the clipped region (None: nothing fits).
#[allow(clippy::too_many_arguments)]
pub(super) fn scan_pyramid(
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
        anchor_images,
        anchor,
        fast,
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
    // The levels searched: scale, the part of the region searched and the level's size.
    let mut levels = Vec::with_capacity(scales.len());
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
        let (w, h) = pyramid::level_size((part.w as usize, part.h as usize), scale);
        if w < params.window.0 || h < params.window.1 {
            continue;
        }
        levels.push(Level {
            scale,
            part,
            size: (w, h),
        });
    }
    let mut found = Vec::new();
    let mut report = |grid: &BlockGrid, level: &Level| {
        report_level(grid, level, params, options, packed, &mut found, on_hit)
    };
    match options.pyramid {
        PyramidMode::Exact => {
            for lv in &levels {
                let part_source = if lv.part == region {
                    source
                } else {
                    band.copy_from(image, lv.part);
                    band.view()
                };
                let level_image = if lv.size == (lv.part.w as usize, lv.part.h as usize) {
                    part_source
                } else {
                    pyramid::resize_linear_exact(part_source, lv.size.0, lv.size.1, level, resize);
                    level.view()
                };
                hog::block_grid(level_image, params, step, hog_scratch, grid)?;
                report(grid, lv);
            }
        }
        PyramidMode::Fast => {
            let octave = |lv: &Level| {
                // The deepest octave whose image still holds a block.
                let part = (lv.part.w as usize, lv.part.h as usize);
                let mut cap = 0;
                while {
                    let (w, h) = pyramid::level_size(part, f64::from(1u32 << (cap + 1)));
                    w >= params.block.0 && h >= params.block.1 && cap < 16
                } {
                    cap += 1;
                }
                fast::octave_of(lv.scale, cap)
            };
            let mut first = 0;
            while first < levels.len() {
                let o = octave(&levels[first]);
                let mut end = first + 1;
                let mut union = levels[first].part;
                while end < levels.len() && octave(&levels[end]) == o {
                    union = bounding(union, levels[end].part);
                    end += 1;
                }
                // The octave's image: the union of its levels' parts, halved `o` times.
                let union_source = if union == region {
                    source
                } else {
                    band.copy_from(image, union);
                    band.view()
                };
                let union_size = (union.w as usize, union.h as usize);
                let current = fast::octave_image(union_source, o, anchor_images, resize);
                let anchor_image = current.map_or(union_source, |i| anchor_images[i].view());
                let anchor_size = (anchor_image.width(), anchor_image.height());
                hog::block_grid(anchor_image, params, step, hog_scratch, anchor)?;
                let anchor_at = fast::Placement {
                    origin: (f64::from(union.x), f64::from(union.y)),
                    scale: (
                        union_size.0 as f64 / anchor_size.0 as f64,
                        union_size.1 as f64 / anchor_size.1 as f64,
                    ),
                };
                for lv in &levels[first..end] {
                    if lv.part == union && lv.size == anchor_size {
                        report(anchor, lv);
                        continue;
                    }
                    let level_at = fast::Placement {
                        origin: (f64::from(lv.part.x), f64::from(lv.part.y)),
                        scale: (
                            f64::from(lv.part.w) / lv.size.0 as f64,
                            f64::from(lv.part.h) / lv.size.1 as f64,
                        ),
                    };
                    let factor = fast::power_law(
                        lv.scale / f64::from(1u32 << o),
                        (fast::LAMBDA_DOWN, fast::LAMBDA_UP),
                    );
                    fast::approximate_grid(
                        anchor, anchor_at, level_at, lv.size, params, factor, fast, grid,
                    );
                    report(grid, lv);
                }
                first = end;
            }
        }
    }
    Ok(Some(region))
}

/// One pyramid level that is searched.
struct Level {
    scale: f64,
    /// The part of the region its windows lie in, full-image pixels.
    part: PixelRect,
    /// Its image's size.
    size: (usize, usize),
}

/// The smallest rectangle holding both.
fn bounding(a: PixelRect, b: PixelRect) -> PixelRect {
    let (x0, y0) = (a.x.min(b.x), a.y.min(b.y));
    let (x1, y1) = ((a.x + a.w).max(b.x + b.w), (a.y + a.h).max(b.y + b.h));
    PixelRect::new(x0, y0, x1 - x0, y1 - y0)
}

/// Scores one level's windows and reports its hits in full-image coordinates.
fn report_level(
    grid: &BlockGrid,
    level: &Level,
    params: &HogParams,
    options: &DetectOptions,
    packed: &mut PackedDetectors,
    found: &mut Vec<LevelHit>,
    on_hit: &mut dyn FnMut(&LevelContext<'_>, (usize, Detection)),
) {
    let (ww, wh) = (params.window.0 as f64, params.window.1 as f64);
    let scale = level.scale;
    let (sw, sh) = (cv_round(ww * scale) as i32, cv_round(wh * scale) as i32);
    found.clear();
    score_windows(
        grid,
        params,
        options.win_stride,
        packed,
        options.hit_threshold,
        &mut |hit| found.push(hit),
    );
    for hit in found.iter() {
        let rect = PixelRect::new(
            level.part.x + cv_round(hit.x as f64 * scale) as i32,
            level.part.y + cv_round(hit.y as f64 * scale) as i32,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::detect::bar_image;
    use crate::vision::grouping::Grouping;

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
}
