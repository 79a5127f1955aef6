//! The window scores with AVX2 intrinsics.

use super::score::{LevelHit, PackedDetector, WindowLayout};
use crate::vision::cpu::Avx2Fma;
use crate::vision::hog::{BlockGrid, HogParams};

/// `score::score_windows_impl` written with AVX2 intrinsics: the compiler does not vectorise
/// the two-detector accumulation well on its own.
pub(super) fn score_windows(
    _cpu: Avx2Fma,
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &[PackedDetector],
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    // SAFETY: `_cpu` proves that this CPU has AVX2 and FMA, the callee's only requirement (it
    // checks the detectors' lengths itself).
    unsafe { score_windows_avx2(grid, params, win_stride, packed, threshold, hits) }
}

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
    for detector in packed {
        assert_eq!(
            detector.rows.len(),
            nby * row_len,
            "packed for another layout"
        );
    }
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
                        while c + 2 <= chunks {
                            // SAFETY: f1 and f2 start `len` floats of grid blocks (`blocks`
                            // slices them), wa and wb `len` floats of packed rows (lengths
                            // asserted above), and 8 * c + 16 <= 8 * chunks = len.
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
                            // SAFETY: as in the loop above, with 8 * c + 8 <= len.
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
