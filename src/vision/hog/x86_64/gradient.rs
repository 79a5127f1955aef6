//! The RGB gradient's interior pixels with AVX2 byte shuffles and 16-bit integer arithmetic.

use crate::vision::cpu::Avx2Fma;

/// `gradient::rgb_interior_planes` straight from the interleaved bytes, 16 pixels at a time
/// (same results, OpenCV's 4-lane tie rule). Needs `interior_end > 16`, rows of at least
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

/// Each 128-bit lane holds 8 of the 16 pixels. Derivatives of 8-bit values and their squared
/// magnitudes (at most 2 * 255^2) are exact in 16- and 32-bit integers, as they are in f32, so
/// the channel is chosen in integers and only the winner is converted to f32. The last group
/// overlaps the one before it (the same pixels get the same values).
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
        __m128i, __m256i, _mm256_blendv_epi8, _mm256_cmpgt_epi32, _mm256_cvtepi32_ps,
        _mm256_loadu2_m128i, _mm256_madd_epi16, _mm256_maddubs_epi16, _mm256_or_si256,
        _mm256_permute2x128_si256, _mm256_set1_epi16, _mm256_setr_epi8, _mm256_setzero_si256,
        _mm256_shuffle_epi8, _mm256_slli_epi32, _mm256_srai_epi32, _mm256_storeu_ps,
        _mm256_unpackhi_epi8, _mm256_unpackhi_epi16, _mm256_unpacklo_epi8, _mm256_unpacklo_epi16,
    };
    assert!(interior_end > 16);
    assert!(row.len().min(prev.len()).min(next.len()) >= 3 * (interior_end + 1));
    assert!(dx.len().min(dy.len()) >= interior_end);
    // Per lane, bytes 0..16 (`lo`) and 8..24 (`hi`) of 8 RGB pixels to (red x8, green x8) and
    // (blue x8); -1 gives zero.
    #[rustfmt::skip]
    let (red_green_lo, red_green_hi, blue_lo, blue_hi) = (
        _mm256_setr_epi8(
            0, 3, 6, 9, 12, 15, -1, -1, 1, 4, 7, 10, 13, -1, -1, -1,
            0, 3, 6, 9, 12, 15, -1, -1, 1, 4, 7, 10, 13, -1, -1, -1,
        ),
        _mm256_setr_epi8(
            -1, -1, -1, -1, -1, -1, 10, 13, -1, -1, -1, -1, -1, 8, 11, 14,
            -1, -1, -1, -1, -1, -1, 10, 13, -1, -1, -1, -1, -1, 8, 11, 14,
        ),
        _mm256_setr_epi8(
            2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,
            2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,
        ),
        _mm256_setr_epi8(
            -1, -1, -1, -1, -1, 9, 12, 15, -1, -1, -1, -1, -1, -1, -1, -1,
            -1, -1, -1, -1, -1, 9, 12, 15, -1, -1, -1, -1, -1, -1, -1, -1,
        ),
    );
    // The 16 pixels whose 48 bytes start at `p`, as (red, green) and blue bytes: pixels 0..8
    // in the low lane, 8..16 in the high one. Every caller below passes 48 readable bytes.
    let channels = |p: *const u8| -> (__m256i, __m256i) {
        // SAFETY: `p` points to 48 readable bytes (see the callers); loads are unaligned.
        let (lo, hi) = unsafe {
            (
                _mm256_loadu2_m128i(p.add(24) as *const __m128i, p as *const __m128i),
                _mm256_loadu2_m128i(p.add(32) as *const __m128i, p.add(8) as *const __m128i),
            )
        };
        (
            _mm256_or_si256(
                _mm256_shuffle_epi8(lo, red_green_lo),
                _mm256_shuffle_epi8(hi, red_green_hi),
            ),
            _mm256_or_si256(
                _mm256_shuffle_epi8(lo, blue_lo),
                _mm256_shuffle_epi8(hi, blue_hi),
            ),
        )
    };
    // `plus - minus` of 16 byte pairs as 16-bit lanes: the bytes interleaved, times (1, -1).
    let signs = _mm256_set1_epi16(0xff01u16 as i16);
    let diff = |pairs: __m256i| _mm256_maddubs_epi16(pairs, signs);
    let mut x = 1;
    loop {
        let x0 = x.min(interior_end - 16);
        // SAFETY: the reads start at byte 3 * (x0 - 1) or later with x0 + 16 <= interior_end
        // and span 48 bytes, ending by 3 * (x0 + 17) <= 3 * (interior_end + 1) <= the rows'
        // lengths (asserted above).
        let (left, right, up, down) = unsafe {
            (
                channels(row.as_ptr().add(3 * (x0 - 1))),
                channels(row.as_ptr().add(3 * (x0 + 1))),
                channels(prev.as_ptr().add(3 * x0)),
                channels(next.as_ptr().add(3 * x0)),
            )
        };
        // Per channel: (dx, dy) pairs of pixels 0..4 and 8..12, and of 4..8 and 12..16, each
        // pair one 32-bit lane, with their squared magnitudes in the same lanes.
        let grad = |gx: __m256i, gy: __m256i| {
            let pairs = [_mm256_unpacklo_epi16(gx, gy), _mm256_unpackhi_epi16(gx, gy)];
            (pairs, pairs.map(|p| _mm256_madd_epi16(p, p)))
        };
        let red = grad(
            diff(_mm256_unpacklo_epi8(right.0, left.0)),
            diff(_mm256_unpacklo_epi8(down.0, up.0)),
        );
        let green = grad(
            diff(_mm256_unpackhi_epi8(right.0, left.0)),
            diff(_mm256_unpackhi_epi8(down.0, up.0)),
        );
        let blue = grad(
            diff(_mm256_unpacklo_epi8(right.1, left.1)),
            diff(_mm256_unpacklo_epi8(down.1, up.1)),
        );
        // As in the plane loop: red beats green only if strictly larger; blue wins ties. A
        // loop, not `[0, 1].map(..)`: that closure was not inlined and went through memory.
        let mut best = [_mm256_setzero_si256(); 2];
        for (h, best) in best.iter_mut().enumerate() {
            let pick_red = _mm256_cmpgt_epi32(red.1[h], green.1[h]);
            let magnitude = _mm256_blendv_epi8(green.1[h], red.1[h], pick_red);
            let pair = _mm256_blendv_epi8(green.0[h], red.0[h], pick_red);
            let keep = _mm256_cmpgt_epi32(magnitude, blue.1[h]);
            *best = _mm256_blendv_epi8(blue.0[h], pair, keep);
        }
        // Pixels 0..8 and 8..16 in order, then each pair's halves sign-extended to f32.
        let ordered = [
            _mm256_permute2x128_si256::<0x20>(best[0], best[1]),
            _mm256_permute2x128_si256::<0x31>(best[0], best[1]),
        ];
        for (k, pairs) in ordered.into_iter().enumerate() {
            let gx = _mm256_cvtepi32_ps(_mm256_srai_epi32::<16>(_mm256_slli_epi32::<16>(pairs)));
            let gy = _mm256_cvtepi32_ps(_mm256_srai_epi32::<16>(pairs));
            // SAFETY: x0 + 16 <= interior_end <= dx.len(), dy.len() (asserted above).
            unsafe {
                _mm256_storeu_ps(dx.as_mut_ptr().add(x0 + 8 * k), gx);
                _mm256_storeu_ps(dy.as_mut_ptr().add(x0 + 8 * k), gy);
            }
        }
        if x0 + 16 >= interior_end {
            break;
        }
        x += 16;
    }
}
