//! The RGB gradient's interior pixels with AVX2 byte shuffles.

use crate::vision::cpu::Avx2Fma;

/// `gradient::rgb_interior_planes` straight from the interleaved bytes, 8 pixels at a time
/// (same results, OpenCV's 4-lane tie rule). Needs `interior_end > 8`, rows of at least
/// `3 * (interior_end + 1)` bytes and room for `interior_end` gradients (checked).
#[inline(always)]
pub(in crate::vision::hog) fn rgb_interior(
    _cpu: Avx2Fma,
    row: &[u8],
    prev: &[u8],
    next: &[u8],
    interior_end: usize,
    dx: &mut [f32],
    dy: &mut [f32],
) {
    // SAFETY: `_cpu` proves that this CPU has AVX2 and FMA, the callee's only requirement (it
    // checks the lengths itself).
    unsafe { rgb_interior_avx2(row, prev, next, interior_end, dx, dy) }
}

/// Each group of 8 pixels' 24 bytes is split into channels with byte shuffles and widened to
/// f32. The last group overlaps the one before it (the same pixels get the same values).
#[target_feature(enable = "avx2,fma")]
fn rgb_interior_avx2(
    row: &[u8],
    prev: &[u8],
    next: &[u8],
    interior_end: usize,
    dx: &mut [f32],
    dy: &mut [f32],
) {
    use std::arch::x86_64::{
        __m128i, __m256, _CMP_GT_OQ, _CMP_LE_OQ, _mm_loadl_epi64, _mm_loadu_si128, _mm_or_si128,
        _mm_setr_epi8, _mm_shuffle_epi8, _mm_srli_si128, _mm256_add_ps, _mm256_blendv_ps,
        _mm256_cmp_ps, _mm256_cvtepi32_ps, _mm256_cvtepu8_epi32, _mm256_mul_ps, _mm256_storeu_ps,
        _mm256_sub_ps,
    };
    assert!(interior_end > 8);
    assert!(row.len().min(prev.len()).min(next.len()) >= 3 * (interior_end + 1));
    assert!(dx.len().min(dy.len()) >= interior_end);
    // Bytes 0..16 and 16..24 of 8 RGB pixels to (red x8, green x8) and (blue x8); -1 is zero.
    let red_green_lo = _mm_setr_epi8(0, 3, 6, 9, 12, 15, -1, -1, 1, 4, 7, 10, 13, -1, -1, -1);
    let red_green_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, -1, 2, 5, -1, -1, -1, -1, -1, 0, 3, 6);
    let blue_lo = _mm_setr_epi8(2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    let blue_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, 1, 4, 7, -1, -1, -1, -1, -1, -1, -1, -1);
    // The 8 pixels whose 24 bytes start at `p`; every caller below passes a pointer to 24
    // readable bytes.
    let channels = |p: *const u8| -> [__m256; 3] {
        // SAFETY: `p` points to 24 readable bytes (see the callers); loads are unaligned.
        unsafe {
            let lo = _mm_loadu_si128(p as *const __m128i);
            let hi = _mm_loadl_epi64(p.add(16) as *const __m128i);
            let rg = _mm_or_si128(
                _mm_shuffle_epi8(lo, red_green_lo),
                _mm_shuffle_epi8(hi, red_green_hi),
            );
            let b = _mm_or_si128(_mm_shuffle_epi8(lo, blue_lo), _mm_shuffle_epi8(hi, blue_hi));
            [rg, _mm_srli_si128(rg, 8), b].map(|v| _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(v)))
        }
    };
    let mut x = 1;
    loop {
        let x0 = x.min(interior_end - 8);
        // SAFETY: the group reads start at byte 3 * (x0 - 1) or later with x0 + 8 <= interior_end
        // and span 24 bytes, ending by 3 * (x0 + 9) <= 3 * (interior_end + 1) <= the rows'
        // lengths (asserted above).
        let (left, right, up, down) = unsafe {
            (
                channels(row.as_ptr().add(3 * (x0 - 1))),
                channels(row.as_ptr().add(3 * (x0 + 1))),
                channels(prev.as_ptr().add(3 * x0)),
                channels(next.as_ptr().add(3 * x0)),
            )
        };
        let grad = |c: usize| {
            let gx = _mm256_sub_ps(right[c], left[c]);
            let gy = _mm256_sub_ps(down[c], up[c]);
            (
                gx,
                gy,
                _mm256_add_ps(_mm256_mul_ps(gx, gx), _mm256_mul_ps(gy, gy)),
            )
        };
        let (r, g, b) = (grad(0), grad(1), grad(2));
        // As in the plane loop: red beats green only if strictly larger; blue wins ties.
        let pick_red = _mm256_cmp_ps::<_CMP_GT_OQ>(r.2, g.2);
        let cx = _mm256_blendv_ps(g.0, r.0, pick_red);
        let cy = _mm256_blendv_ps(g.1, r.1, pick_red);
        let cm = _mm256_blendv_ps(g.2, r.2, pick_red);
        let pick_blue = _mm256_cmp_ps::<_CMP_LE_OQ>(cm, b.2);
        // SAFETY: x0 + 8 <= interior_end <= dx.len(), dy.len() (asserted above).
        unsafe {
            _mm256_storeu_ps(
                dx.as_mut_ptr().add(x0),
                _mm256_blendv_ps(cx, b.0, pick_blue),
            );
            _mm256_storeu_ps(
                dy.as_mut_ptr().add(x0),
                _mm256_blendv_ps(cy, b.1, pick_blue),
            );
        }
        if x0 + 8 >= interior_end {
            break;
        }
        x += 8;
    }
}
