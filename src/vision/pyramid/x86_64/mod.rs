//! The AVX2 build of the resize, its shuffled horizontal pass and its vertical pass.

use super::resize::{ResizeScratch, WindowGroup, resize_impl};
use crate::vision::cpu::Avx2Fma;
use crate::vision::image::{ImageBuf, ImageRef};

/// `resize_impl` compiled with AVX2 and FMA enabled: the horizontal pass shuffles.
pub(super) fn resize(
    cpu: Avx2Fma,
    src: ImageRef<'_>,
    width: usize,
    height: usize,
    dst: &mut ImageBuf,
    scratch: &mut ResizeScratch,
) {
    // SAFETY: `cpu` proves that this CPU has AVX2 and FMA, the features the callee enables.
    unsafe { resize_avx2(cpu, src, width, height, dst, scratch) }
}

#[target_feature(enable = "avx2,fma")]
fn resize_avx2(
    cpu: Avx2Fma,
    src: ImageRef<'_>,
    width: usize,
    height: usize,
    dst: &mut ImageBuf,
    scratch: &mut ResizeScratch,
) {
    resize_impl(cpu, src, width, height, dst, scratch);
}

/// The horizontal pass by [`WindowGroup`]s: per group, one 16-byte load of its window, a byte
/// shuffle into (left, right) pairs, widening to 16 bits and one `madd` with both weights
/// (each at most 256, products below 2^16). Each group stores all 8 lanes, so `line` needs
/// slack after the row (checked, as is each window's place in `src`).
#[inline(always)]
pub(super) fn shuffled_line(_cpu: Avx2Fma, src: &[u8], groups: &[WindowGroup], line: &mut [u32]) {
    // SAFETY: `_cpu` proves that this CPU has AVX2, the callee's only requirement (it checks
    // every access itself).
    unsafe { shuffled_line_avx2(src, groups, line) }
}

#[target_feature(enable = "avx2")]
fn shuffled_line_avx2(src: &[u8], groups: &[WindowGroup], line: &mut [u32]) {
    use std::arch::x86_64::{
        __m128i, __m256i, _mm_loadu_si128, _mm_shuffle_epi8, _mm256_cvtepu8_epi16,
        _mm256_loadu_si256, _mm256_madd_epi16, _mm256_storeu_si256,
    };
    for group in groups {
        let (base, start) = (group.base as usize, group.start as usize);
        assert!(base + 16 <= src.len() && start + 8 <= line.len());
        // SAFETY: the window's 16 bytes lie in `src` and the 8 stored values in `line`
        // (asserted above); the group's arrays hold 16 bytes and 16 i16s.
        unsafe {
            let window = _mm_loadu_si128(src.as_ptr().add(base) as *const __m128i);
            let shuffle = _mm_loadu_si128(group.shuffle.as_ptr() as *const __m128i);
            let pairs = _mm256_cvtepu8_epi16(_mm_shuffle_epi8(window, shuffle));
            let weights = _mm256_loadu_si256(group.weights.as_ptr() as *const __m256i);
            _mm256_storeu_si256(
                line.as_mut_ptr().add(start) as *mut __m256i,
                _mm256_madd_epi16(pairs, weights),
            );
        }
    }
}

/// `resize::vertical_line` for the leading values in whole groups of 32, returning how many
/// it wrote (the caller does the rest).
#[inline(always)]
pub(super) fn vertical_line(
    _cpu: Avx2Fma,
    top: &[u32],
    bottom: &[u32],
    w1: u32,
    out: &mut [u8],
) -> usize {
    // SAFETY: `_cpu` proves that this CPU has AVX2, the callee's only requirement (it checks
    // the lengths itself).
    unsafe { vertical_line_avx2(top, bottom, w1, out) }
}

/// The two lines' 8.8 values (at most 255 * 256, below 2^16) go into the two 16-bit halves of
/// one lane, offset by 2^15 into signed range, so that one `madd` applies both weights (each
/// at most 256): `(a - 2^15) * w0 + (b - 2^15) * w1` is the blend minus `2^15 * 256`, added
/// back with the rounding half before the shift. Exact, as the portable integer loop.
#[target_feature(enable = "avx2")]
fn vertical_line_avx2(top: &[u32], bottom: &[u32], w1: u32, out: &mut [u8]) -> usize {
    use std::arch::x86_64::{
        __m256i, _mm256_add_epi32, _mm256_loadu_si256, _mm256_madd_epi16, _mm256_or_si256,
        _mm256_packus_epi16, _mm256_packus_epi32, _mm256_permutevar8x32_epi32, _mm256_set1_epi32,
        _mm256_setr_epi32, _mm256_slli_epi32, _mm256_srli_epi32, _mm256_storeu_si256,
        _mm256_xor_si256,
    };
    assert!(w1 <= 256);
    let n = out.len().min(top.len()).min(bottom.len()) / 32 * 32;
    let weights = _mm256_set1_epi32(((256 - w1) | (w1 << 16)) as i32);
    let flip = _mm256_set1_epi32(0x8000_8000u32 as i32);
    let offset = _mm256_set1_epi32((1 << 23) + (1 << 15));
    // The packs interleave 4-value runs of the 4 groups by 128-bit lane.
    let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for k in (0..n).step_by(32) {
        let group = |i: usize| {
            // SAFETY: k + 8 * i + 8 <= n <= the lines' lengths.
            let (a, b) = unsafe {
                (
                    _mm256_loadu_si256(top.as_ptr().add(k + 8 * i) as *const __m256i),
                    _mm256_loadu_si256(bottom.as_ptr().add(k + 8 * i) as *const __m256i),
                )
            };
            let pairs = _mm256_xor_si256(_mm256_or_si256(a, _mm256_slli_epi32::<16>(b)), flip);
            _mm256_srli_epi32::<16>(_mm256_add_epi32(_mm256_madd_epi16(pairs, weights), offset))
        };
        let bytes = _mm256_packus_epi16(
            _mm256_packus_epi32(group(0), group(1)),
            _mm256_packus_epi32(group(2), group(3)),
        );
        // SAFETY: k + 32 <= n <= out.len().
        unsafe {
            _mm256_storeu_si256(
                out.as_mut_ptr().add(k) as *mut __m256i,
                _mm256_permutevar8x32_epi32(bytes, order),
            )
        };
    }
    n
}
