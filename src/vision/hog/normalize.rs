//! OpenCV's L2-Hys block normalisation.

/// OpenCV's `L2HysThreshold` default: normalised values are clipped here before renormalising.
const L2HYS_CLIP: f32 = 0.2;
/// OpenCV's `normalizeBlockHistogram` adds `0.1 * block length` to the first L2 norm.
const L2HYS_FIRST_EPS_PER_FEATURE: f32 = 0.1;
/// ... and `1e-3` to the second.
const L2HYS_SECOND_EPS: f32 = 1e-3;

/// OpenCV's L2-Hys: scale by 1 / (||v|| + 0.1 * len), clip at 0.2, scale by 1 / (||v|| + 1e-3).
/// `block` may carry zero padding after its `len` features (zeros stay zeros).
#[inline(always)]
pub(super) fn l2_hys(block: &mut [f32], len: usize) {
    let sum = sum_of_squares(block);
    let scale = 1.0 / (sum.sqrt() + L2HYS_FIRST_EPS_PER_FEATURE * len as f32);
    for v in block.iter_mut() {
        *v = (*v * scale).min(L2HYS_CLIP);
    }
    let scale = 1.0 / (sum_of_squares(block).sqrt() + L2HYS_SECOND_EPS);
    for v in block.iter_mut() {
        *v *= scale;
    }
}

/// Sum of squares with 8 partial sums (vectorisable).
#[inline(always)]
fn sum_of_squares(values: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let mut chunks = values.chunks_exact(8);
    for chunk in &mut chunks {
        for k in 0..8 {
            acc[k] += chunk[k] * chunk[k];
        }
    }
    let tail: f32 = chunks.remainder().iter().map(|v| v * v).sum();
    acc.iter().sum::<f32>() + tail
}
