//! Sliding the window: one scale (`detect`) and the pyramid (`detectMultiScale`).

use super::score::score_windows;
use super::{DetectOptions, DetectScratch, prepare};
use crate::geometry::PixelRect;
use crate::vision::error::VisionError;
use crate::vision::grouping::Detection;
use crate::vision::hog::{self, BlockGrid, HogParams};
use crate::vision::image::ImageRef;
use crate::vision::pyramid::{self, cv_round};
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
