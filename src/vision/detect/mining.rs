//! Hard-negative mining: the windows a detector wrongly fires on, as training samples.

use super::scan::scan_pyramid;
use super::{DetectOptions, DetectScratch};
use crate::vision::error::VisionError;
use crate::vision::hog::HogParams;
use crate::vision::image::ImageRef;
use crate::vision::svm::LinearSvm;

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
    use crate::vision::detect::bar_image;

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
